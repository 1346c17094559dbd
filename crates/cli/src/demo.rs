//! `cascade-ahrs demo`: the paper's simulation tables reproduced beside ours.

use crate::progress;
use crate::simrun;
use anyhow::{Context, Result};
use cascade_ahrs::Mode;
use cascade_ahrs_eval::paper_tables::{table2, table3, table4};
use cascade_ahrs_eval::{PaperMetrics, Stats, Table};
use cascade_ahrs_sim::{simulate, Profile, Scenario, SimConfig};
use serde::Serialize;
use std::path::PathBuf;

/// Options of the demo.
pub struct DemoOptions {
    pub seeds: Vec<u64>,
    pub profiles: Vec<Profile>,
    pub scenario: Scenario,
    pub json: bool,
    pub out: Option<PathBuf>,
}

/// Three statistics per axis, as in the JSON output.
#[derive(Serialize, Clone, Copy, Debug)]
pub struct Axes {
    pub roll: Option<f64>,
    pub pitch: Option<f64>,
    pub yaw: Option<f64>,
}

/// Bias statistics per axis.
#[derive(Serialize, Clone, Copy, Debug)]
pub struct BiasAxes {
    pub x: Option<f64>,
    pub y: Option<f64>,
    pub z: Option<f64>,
}

/// One row of `demo --json`.
#[derive(Serialize, Clone, Debug)]
pub struct DemoRecord {
    pub scenario: String,
    pub profile: String,
    pub seed: u64,
    pub mode: String,
    pub rmse_deg: Axes,
    pub mean_deg: Axes,
    pub bias_rmse_deg_s: BiasAxes,
    pub bias_mean_deg_s: BiasAxes,
    pub straight_yaw_rmse_deg: Option<f64>,
    pub straight_yaw_mean_deg: Option<f64>,
    pub accel_duty: f64,
}

fn pick(s: &Option<Stats>, f: impl Fn(&Stats) -> f64) -> Option<f64> {
    s.as_ref().map(f).filter(|v| v.is_finite())
}

fn record(
    scenario: Scenario,
    profile: Profile,
    seed: u64,
    mode: Mode,
    m: &PaperMetrics,
) -> DemoRecord {
    let a = &m.all;
    let rmse = |s: &Option<Stats>| pick(s, |s| s.rmse);
    let mean = |s: &Option<Stats>| pick(s, |s| s.mean);
    DemoRecord {
        scenario: scenario.to_string(),
        profile: profile.to_string(),
        seed,
        mode: mode.name().to_string(),
        rmse_deg: Axes {
            roll: rmse(&a.roll_deg),
            pitch: rmse(&a.pitch_deg),
            yaw: rmse(&a.yaw_deg),
        },
        mean_deg: Axes {
            roll: mean(&a.roll_deg),
            pitch: mean(&a.pitch_deg),
            yaw: mean(&a.yaw_deg),
        },
        bias_rmse_deg_s: BiasAxes {
            x: rmse(&m.bias_x_deg_s),
            y: rmse(&m.bias_y_deg_s),
            z: rmse(&m.bias_z_deg_s),
        },
        bias_mean_deg_s: BiasAxes {
            x: mean(&m.bias_x_deg_s),
            y: mean(&m.bias_y_deg_s),
            z: mean(&m.bias_z_deg_s),
        },
        straight_yaw_rmse_deg: rmse(&m.straight.yaw_deg),
        straight_yaw_mean_deg: mean(&m.straight.yaw_deg),
        accel_duty: m.accel_duty,
    }
}

/// Run every (profile, seed, mode) and collect the records (and the scored runs
/// when figures are wanted).
pub fn run_all(opts: &DemoOptions) -> Result<Vec<DemoRecord>> {
    let modes = [Mode::Recommended, Mode::Paper];
    let total = (opts.seeds.len() * opts.profiles.len() * modes.len()) as u64;
    let bar = progress::bar(total, "simulating and estimating");
    let mut records = Vec::new();
    for &profile in &opts.profiles {
        for &seed in &opts.seeds {
            let run = simulate(&SimConfig::new(opts.scenario, profile, seed));
            for mode in modes {
                bar.set_message(format!(
                    "{} {profile} seed {seed} {}",
                    opts.scenario,
                    mode.name()
                ));
                let scored = simrun::run_and_score(&run, simrun::params_for(&run, mode))?;
                records.push(record(opts.scenario, profile, seed, mode, &scored.metrics));
                if let Some(dir) = &opts.out {
                    let name = format!("{}-{profile}-seed{seed}-{}", opts.scenario, mode.name());
                    crate::figures::write_run(&dir.join(&name), &run, &scored)
                        .with_context(|| format!("writing the figures of {name}"))?;
                }
                bar.inc(1);
            }
        }
    }
    bar.finish_and_clear();
    Ok(records)
}

fn f4(v: Option<f64>) -> String {
    v.map_or_else(|| "-".to_string(), |v| format!("{v:.4}"))
}

/// Print Tables 2, 3 and the GNSS part of Table 4 beside the paper's numbers.
pub fn print_tables(records: &[DemoRecord]) {
    println!("Table 2: Euler-angle error (deg), estimate - truth, whole run");
    let mut t = Table::new([
        "source",
        "profile",
        "seed",
        "mode",
        "roll mean",
        "roll RMSE",
        "pitch mean",
        "pitch RMSE",
        "yaw mean",
        "yaw RMSE",
    ]);
    t.add_row([
        "paper".to_string(),
        "-".into(),
        "-".into(),
        "-".into(),
        format!("{:.4}", table2::ROLL_DEG.mean),
        format!("{:.4}", table2::ROLL_DEG.rmse),
        format!("{:.4}", table2::PITCH_DEG.mean),
        format!("{:.4}", table2::PITCH_DEG.rmse),
        format!("{:.4}", table2::HEADING_DEG.mean),
        format!("{:.4}", table2::HEADING_DEG.rmse),
    ]);
    for r in records {
        t.add_row([
            "ours".to_string(),
            r.profile.clone(),
            r.seed.to_string(),
            r.mode.clone(),
            f4(r.mean_deg.roll),
            f4(r.rmse_deg.roll),
            f4(r.mean_deg.pitch),
            f4(r.rmse_deg.pitch),
            f4(r.mean_deg.yaw),
            f4(r.rmse_deg.yaw),
        ]);
    }
    println!("{}", t.render());

    println!("Table 3: gyro-bias error (deg/s; the paper's unit is not stated), whole run");
    let mut t = Table::new([
        "source", "profile", "seed", "mode", "bx mean", "bx RMSE", "by mean", "by RMSE", "bz mean",
        "bz RMSE",
    ]);
    t.add_row([
        "paper".to_string(),
        "-".into(),
        "-".into(),
        "-".into(),
        format!("{:.4}", table3::BIAS_X.mean),
        format!("{:.4}", table3::BIAS_X.rmse),
        format!("{:.4}", table3::BIAS_Y.mean),
        format!("{:.4}", table3::BIAS_Y.rmse),
        format!("{:.4}", table3::BIAS_Z.mean),
        format!("{:.4}", table3::BIAS_Z.rmse),
    ]);
    for r in records {
        t.add_row([
            "ours".to_string(),
            r.profile.clone(),
            r.seed.to_string(),
            r.mode.clone(),
            f4(r.bias_mean_deg_s.x),
            f4(r.bias_rmse_deg_s.x),
            f4(r.bias_mean_deg_s.y),
            f4(r.bias_rmse_deg_s.y),
            f4(r.bias_mean_deg_s.z),
            f4(r.bias_rmse_deg_s.z),
        ]);
    }
    println!("{}", t.render());

    println!("Table 4: heading error on straight segments (deg), gyro + GNSS");
    let mut t = Table::new(["source", "profile", "seed", "mode", "mean", "RMSE"]);
    t.add_row([
        "paper".to_string(),
        "-".into(),
        "-".into(),
        "-".into(),
        format!("{:.4}", table4::GNSS_HEADING_DEG.mean),
        format!("{:.4}", table4::GNSS_HEADING_DEG.rmse),
    ]);
    for r in records {
        t.add_row([
            "ours".to_string(),
            r.profile.clone(),
            r.seed.to_string(),
            r.mode.clone(),
            f4(r.straight_yaw_mean_deg),
            f4(r.straight_yaw_rmse_deg),
        ]);
    }
    println!("{}", t.render());
    println!(
        "Mode `paper` is the paper as printed: it diverges (docs/paper-mode.md). \
         Acceleration flag duty cycle: {}",
        records
            .iter()
            .find(|r| r.mode == "recommended")
            .map_or_else(|| "-".to_string(), |r| format!("{:.2}", r.accel_duty))
    );
}

/// The demo command.
pub fn demo(opts: &DemoOptions) -> Result<()> {
    let records = run_all(opts)?;
    if opts.json {
        println!("{}", serde_json::to_string_pretty(&records)?);
    } else {
        print_tables(&records);
        if let Some(dir) = &opts.out {
            println!("estimates and figures written to {}", dir.display());
        }
    }
    Ok(())
}
