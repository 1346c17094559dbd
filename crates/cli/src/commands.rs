//! The `run` and `eval` commands: the pipeline's [`evaluate`] with printing and plots.

use crate::evaluate::{self, EvalOptions, Scored};
use crate::logs::{self, Loaded, Source};
use crate::progress;
use crate::replay::EstOut;
use anyhow::{bail, Context, Result};
use cascade_ahrs::{Flags, Params};
use cascade_ahrs_eval::plot::{plot_angles, plot_band, plot_flags, Band, Series};
use cascade_ahrs_eval::RecordingSeries;
use cascade_ahrs_io::ReadReport;
use std::path::Path;

fn print_reports(reports: &[ReadReport]) {
    for r in reports {
        eprintln!("{r}");
    }
}

fn print_notes(notes: &[String]) {
    for n in notes {
        eprintln!("{n}");
    }
}

/// `cascade-ahrs run`: stream a log through the estimator into an estimate CSV.
pub fn run(src: &Source, params: Params, out: &Path) -> Result<()> {
    let r = evaluate::run(src, params, out)?;
    print_notes(&r.notes);
    print_reports(&r.reports);
    let s = r.summary;
    // the final mount yaw once the heading aid has estimated one (else it is the prior)
    let mount = s.mount_yaw_rad.map_or_else(String::new, |[m, sigma]| {
        format!(
            ", mount yaw {:.2}° ± {:.2}° (1σ)",
            m.to_degrees(),
            sigma.to_degrees()
        )
    });
    // the fixes not used, by reason: a parked vehicle's fixes are below the speed gate
    let why = s.gnss_rejections.describe();
    let why = if why.is_empty() {
        why
    } else {
        format!(": {why}")
    };
    eprintln!(
        "{} IMU samples ({} skipped, {} gaps over max_gap_s = {} s), {} GNSS fixes used, {} not used{why}; {} bias updates{mount} -> {}",
        s.imu_samples,
        s.skipped,
        s.gaps,
        params.max_gap_s,
        s.gnss_used,
        s.gnss_rejected,
        s.bias_updates,
        out.display()
    );
    Ok(())
}

/// `cascade-ahrs eval`: the recordings scored in parallel (all cores; `RAYON_NUM_THREADS`
/// to change), printed in the order given.
pub fn eval(opts: &EvalOptions, params: Params) -> Result<()> {
    let dirs = evaluate::expand_recordings(&opts.recordings)?;
    if opts.est.is_some() && dirs.len() != 1 {
        bail!("--est gives the estimate of one recording: name exactly one recording");
    }
    let bar = progress::bar(dirs.len() as u64, "evaluating");
    let start = std::time::Instant::now();
    let several = dirs.len() > 1;
    let plots = |ev: &evaluate::Evaluated| -> cascade_ahrs_pipeline::Result<()> {
        if let (Some(pdir), Some(series)) = (&opts.plot, &ev.series) {
            let d = if several {
                pdir.join(&ev.loaded.name)
            } else {
                pdir.clone()
            };
            write_eval_plots(&d, &ev.loaded, &ev.out, series)
                .with_context(|| format!("writing plots for {}", ev.loaded.name))
                .map_err(cascade_ahrs_pipeline::Error::from)?;
        }
        Ok(())
    };
    let scored: Vec<Scored<()>> =
        evaluate::eval_many(opts, &dirs, params, opts.plot.is_some(), plots, |_| {
            bar.inc(1)
        })?;
    bar.finish_and_clear();
    let secs = start.elapsed().as_secs_f64();
    let imu_rows: usize = scored.iter().map(|s| s.imu_rows).sum();
    if opts.json {
        let js: Vec<&serde_json::Value> = scored.iter().map(|s| &s.json).collect();
        println!("{}", serde_json::to_string_pretty(&js)?);
    } else {
        for s in &scored {
            print_reports(&s.reports);
            print_notes(&s.notes);
        }
        let records: Vec<_> = scored.into_iter().map(|s| s.record).collect();
        println!("{}", evaluate::eval_table(&records).render());
        // the reading-cost figure of the README (plots excluded when --plot is given)
        let threads = rayon::current_num_threads().min(dirs.len().max(1));
        eprintln!(
            "read, estimated and scored {imu_rows} IMU rows in {secs:.3} s ({:.2} M rows/s, {}{})",
            imu_rows as f64 / secs.max(1e-9) / 1e6,
            if threads == 1 {
                "one thread".to_string()
            } else {
                format!("{threads} threads")
            },
            if opts.plot.is_some() {
                ", including plots"
            } else {
                ""
            }
        );
    }
    Ok(())
}

fn write_eval_plots(dir: &Path, l: &Loaded, out: &[EstOut], s: &RecordingSeries) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let t: Vec<f64> = out.iter().map(|o| o.t_s).collect();
    let deg =
        |f: fn(&EstOut) -> f64| -> Vec<f64> { out.iter().map(|o| f(o).to_degrees()).collect() };
    // truth angles at the estimate times (truth is per IMU row in shared/data; use its own t)
    let truth_rows = l.truth.as_deref().unwrap_or(&[]);
    let tt: Vec<f64> = truth_rows.iter().map(|r| r.t_s).collect();
    let refs = logs::truth_refs(truth_rows, &l.mount);
    let te: Vec<[f64; 3]> = refs
        .iter()
        .map(|r| r.euler_rad().unwrap_or([f64::NAN; 3]))
        .collect();
    // raw gyro integration from the first valid truth attitude
    let gyr: Vec<[f64; 3]> = l.imu.iter().map(|s| s.gyr_rad_s).collect();
    let timu: Vec<f64> = l.imu.iter().map(|s| s.t_s).collect();
    let c0 = refs
        .iter()
        .find_map(|r| r.q_wxyz)
        .map_or_else(cascade_ahrs::Mat3::identity, |q| {
            cascade_ahrs::math::dcm_from_quat(&q)
        });
    let raw = crate::figures::integrate_gyro(&timu, &gyr, None, c0);
    let names = ["roll", "pitch", "yaw"];
    let est_angles = [
        deg(|o| o.roll_rad),
        deg(|o| o.pitch_rad),
        deg(|o| o.yaw_rad),
    ];
    for (i, name) in names.iter().enumerate() {
        let truth_i: Vec<f64> = te.iter().map(|e| e[i].to_degrees()).collect();
        let raw_i: Vec<f64> = raw.iter().map(|e| e[i].to_degrees()).collect();
        // put every curve on the estimate's time axis when the lengths agree (same stamps)
        let series = if tt.len() == t.len() && raw_i.len() == t.len() {
            vec![
                Series::new("truth", &truth_i, 0).dashed(),
                Series::new("cascade", &est_angles[i], 1),
                Series::new("raw gyro integration", &raw_i, 2),
            ]
        } else {
            vec![Series::new("cascade", &est_angles[i], 1)]
        };
        plot_angles(
            &dir.join(format!("{name}.svg")),
            &format!("{}: {name}", l.name),
            &format!("{name} [deg]"),
            &t,
            &series,
        )?;
    }
    plot_angles(
        &dir.join("errors.svg"),
        &format!("{}: errors (scored rows)", l.name),
        "error [deg]",
        &s.t_s,
        &[
            Series::new("inclination", &s.inclination_deg, 0),
            Series::new("roll", &s.roll_deg, 1),
            Series::new("pitch", &s.pitch_deg, 2),
            Series::new("heading", &s.heading_deg, 3),
        ],
    )?;
    let est_b: Vec<Vec<f64>> = (0..3)
        .map(|i| out.iter().map(|o| o.bias_rad_s[i].to_degrees()).collect())
        .collect();
    let sig_b: Vec<Vec<f64>> = (0..3)
        .map(|i| {
            out.iter()
                .map(|o| o.bias_sigma_rad_s[i].to_degrees())
                .collect()
        })
        .collect();
    let true_b: Vec<Vec<f64>> = (0..3)
        .map(|i| {
            refs.iter()
                .map(|r| r.bias_rad_s.map_or(f64::NAN, |b| b[i].to_degrees()))
                .collect()
        })
        .collect();
    let have_truth_bias =
        tt.len() == t.len() && true_b.iter().any(|v| v.iter().any(|x| x.is_finite()));
    let labels = ["b_x", "b_y", "b_z"];
    let tlabels = ["true b_x", "true b_y", "true b_z"];
    let bands: Vec<Band<'_>> = (0..3)
        .map(|i| Band {
            label: labels[i],
            estimate: &est_b[i],
            sigma: &sig_b[i],
            truth: have_truth_bias.then_some(true_b[i].as_slice()),
            truth_label: tlabels[i],
            style: i,
        })
        .collect();
    plot_band(
        &dir.join("gyro_bias.svg"),
        &format!("{}: gyro bias ±1σ", l.name),
        "bias [deg/s]",
        &t,
        &bands,
    )?;
    let fa: Vec<bool> = out.iter().map(|o| o.has(Flags::ACCEL_DETECTED)).collect();
    let fg: Vec<bool> = out.iter().map(|o| o.has(Flags::GNSS_USED)).collect();
    let fb: Vec<bool> = out.iter().map(|o| o.has(Flags::BIAS_UPDATED)).collect();
    plot_flags(
        &dir.join("flags.svg"),
        &format!("{}: detector, GNSS, bias updates", l.name),
        &t,
        &[
            ("acceleration detected", &fa),
            ("GNSS course used", &fg),
            ("bias update", &fb),
        ],
    )?;
    Ok(())
}
