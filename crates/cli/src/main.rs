//! `cascade-ahrs`: the command line of the cascade attitude estimator.

/// mimalloc keeps freed pages for reuse: `eval` allocates and frees a few large vectors
/// per recording, which the system allocator maps and unmaps afresh each time.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

mod allan;
mod commands;
mod demo;
mod figures;
mod latency;

use anyhow::{Context, Result};
use cascade_ahrs::Mode;
use cascade_ahrs_pipeline::{
    compare, evaluate, logs, output, params_file, progress, replay, simrun,
};
use cascade_ahrs_sim::{try_simulate, write_recording, Profile, Scenario};
use clap::{Parser, Subcommand};
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "cascade-ahrs",
    version,
    about = "Cascade-of-Kalman-filters attitude estimator: roll, pitch, heading and gyro bias from gyro, accelerometer and GNSS velocity"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Reproduce the paper's simulation tables (S2, paper-like and consumer profiles, seeds 1-3, both modes)
    Demo {
        /// Seeds to run
        #[arg(long, value_delimiter = ',', default_value = "1,2,3")]
        seeds: Vec<u64>,
        /// Sensor profiles to run (consumer, adis16488, paper)
        #[arg(long, value_delimiter = ',', default_value = "paper,consumer")]
        profiles: Vec<Profile>,
        /// Scenario (s2, s1, vehicle, ship, road, shock, gap-turn, spin-start, tumble, aerobatic)
        #[arg(long, default_value = "s2")]
        scenario: Scenario,
        /// Print every figure of the tables as JSON instead of tables
        #[arg(long)]
        json: bool,
        /// Write estimate CSVs and SVG figures into this folder
        #[arg(long)]
        out: Option<PathBuf>,
        #[command(flatten)]
        sim: simrun::SimArgs,
    },
    /// Run the estimator over a recording or a user log and write the estimate CSV
    Run {
        /// Recording folder (imu.csv, gnss.csv, truth.csv, meta.json; plain or .csv.gz)
        recording: Option<PathBuf>,
        /// IMU file (recording layout, or a user CSV described by --layout)
        #[arg(long)]
        imu: Option<PathBuf>,
        /// GNSS file (recording layout)
        #[arg(long)]
        gnss: Option<PathBuf>,
        /// TOML description of a user CSV (see `crates/io/examples/*.toml`)
        #[arg(long)]
        layout: Option<PathBuf>,
        /// Sensor-to-body mount preset for recording-layout data (identity, z_up_to_frd, rfu_to_frd)
        #[arg(long)]
        mount: Option<String>,
        /// Parameter file (see `cascade-ahrs params`)
        #[arg(long)]
        params: Option<PathBuf>,
        /// Mode: recommended or paper
        #[arg(long, default_value = "recommended", value_parser = parse_mode)]
        mode: Mode,
        /// Estimate CSV to write (.csv or .csv.gz)
        #[arg(long)]
        out: PathBuf,
        #[command(flatten)]
        log: logs::LogArgs,
    },
    /// Score the estimator against truth.csv on one or more recordings (or folders of them)
    Eval {
        /// Recording folders, folders holding recordings (e.g. data/ of the repository), or log files (.ulg)
        recordings: Vec<PathBuf>,
        /// Score this estimate CSV instead of running the estimator (one recording)
        #[arg(long)]
        est: Option<PathBuf>,
        /// Print one JSON object per recording
        #[arg(long)]
        json: bool,
        /// Write SVG figures into this folder
        #[arg(long)]
        plot: Option<PathBuf>,
        /// Sensor-to-body mount preset (makes roll/pitch of a non-FRD sensor meaningful)
        #[arg(long)]
        mount: Option<String>,
        /// Parameter file (see `cascade-ahrs params`)
        #[arg(long)]
        params: Option<PathBuf>,
        /// Mode: recommended or paper
        #[arg(long, default_value = "recommended", value_parser = parse_mode)]
        mode: Mode,
        #[command(flatten)]
        log: logs::LogArgs,
    },
    /// Print the default parameter file (every field with meaning, unit and default)
    Params {
        /// Mode whose defaults to print: recommended or paper
        #[arg(long, default_value = "recommended", value_parser = parse_mode)]
        mode: Mode,
    },
    /// Run every baseline and peer filter on scenarios or recordings and compare their errors and cost
    Compare {
        /// Scenario names (s2, s1, vehicle, ship, road, shock, gap-turn, spin-start, tumble, aerobatic) or recording folders / folders holding recordings (e.g. data/)
        inputs: Vec<String>,
        /// Print one JSON object per input instead of tables
        #[arg(long)]
        json: bool,
        /// Write SVG figures (inclination and heading errors of every filter) into this folder
        #[arg(long)]
        plot: Option<PathBuf>,
        /// Random seed of simulated scenarios
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Sensor profile of simulated scenarios (default: adis16488 for vehicle, consumer otherwise)
        #[arg(long)]
        profile: Option<Profile>,
        #[command(flatten)]
        sim: simrun::SimArgs,
    },
    /// Noise figures of a static log by the overlapping Allan deviation (gyro and accelerometer axes)
    Allan {
        /// Recording folder or log file (.ulg); or give --imu (and --layout)
        input: Option<PathBuf>,
        /// IMU file (recording layout, or a user CSV described by --layout)
        #[arg(long)]
        imu: Option<PathBuf>,
        /// TOML description of a user CSV
        #[arg(long)]
        layout: Option<PathBuf>,
        /// Print the figures and curves as JSON
        #[arg(long)]
        json: bool,
        /// Write the Allan deviation plot with the fitted lines (SVG)
        #[arg(long)]
        plot: Option<PathBuf>,
        /// Write the estimator's noise parameters identified from the log (parameter file)
        #[arg(long)]
        params_out: Option<PathBuf>,
        #[command(flatten)]
        log: logs::LogArgs,
    },
    /// Estimate the GNSS latency from the data (GNSS course changes against the gyro's yaw changes)
    Latency {
        /// Recording folder or log file (.ulg); or give --imu (and --layout) and --gnss
        input: Option<PathBuf>,
        /// IMU file (recording layout, or a user CSV described by --layout)
        #[arg(long)]
        imu: Option<PathBuf>,
        /// GNSS file (recording layout, or .ulg / .ubx / .nmea)
        #[arg(long)]
        gnss: Option<PathBuf>,
        /// TOML description of a user CSV
        #[arg(long)]
        layout: Option<PathBuf>,
        /// Sensor-to-body mount preset for recording-layout data
        #[arg(long)]
        mount: Option<String>,
        /// Largest latency searched [s]
        #[arg(long, default_value_t = 1.0)]
        max_latency_s: f64,
        /// Smallest horizontal speed of the GNSS fixes used [m/s]
        #[arg(long, default_value_t = 3.0)]
        min_speed_m_s: f64,
        /// Method: accel (GNSS velocity change vs specific force in NED, with the reference's or the estimator's attitude) or course (GNSS course change vs gyro yaw change, no heading needed)
        #[arg(long, value_enum, default_value = "accel")]
        method: latency::Method,
        /// Print gnss_latency_s and gnss_latency_sigma_s as JSON
        #[arg(long)]
        json: bool,
        /// Parameter file (see `cascade-ahrs params`)
        #[arg(long)]
        params: Option<PathBuf>,
        #[command(flatten)]
        log: logs::LogArgs,
    },
    /// Simulate a scenario and write it in the layout of ../shared/data (imu.csv, gnss.csv, truth.csv, meta.json)
    Simulate {
        /// Scenario (s2, s1, vehicle, ship, road, shock, gap-turn, spin-start, tumble, aerobatic)
        #[arg(long, default_value = "s2")]
        scenario: Scenario,
        /// Sensor profile (consumer, adis16488, paper)
        #[arg(long, default_value = "consumer")]
        profile: Profile,
        /// Random seed
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Keep only the first this many seconds of the scenario (default: all of it)
        #[arg(long)]
        duration_s: Option<f64>,
        /// Output folder
        #[arg(long)]
        out: PathBuf,
        #[command(flatten)]
        sim: simrun::SimArgs,
    },
}

fn parse_mode(s: &str) -> Result<Mode, String> {
    match s {
        "recommended" => Ok(Mode::Recommended),
        "paper" => Ok(Mode::Paper),
        other => Err(format!(
            "unknown mode `{other}`: expected recommended or paper"
        )),
    }
}

/// What `eval` / `compare` print when given nothing to score: where recordings are.
fn missing_input_hint(command: &str) -> String {
    let what = if command == "compare" {
        "a scenario (s2, s1, vehicle) or a recording folder"
    } else {
        "a recording folder"
    };
    format!(
        "error: `cascade-ahrs {command}` needs {what}, or a folder of recordings.\n\
         \n\
         The repository ships sample recordings in data/ (see data/README.md); from its root:\n\
         \x20 cascade-ahrs {command} data/gis-drive-seed1   # one recording\n\
         \x20 cascade-ahrs {command} data                   # every recording in data/\n\
         \x20 cascade-ahrs {command} ../shared/data         # any folder of recordings in that layout\n\
         \n\
         For more information, try 'cascade-ahrs {command} --help'."
    )
}

/// `cascade-ahrs compare`: the inputs compared in parallel, printed in the order given.
fn print_compare(opts: &compare::CompareOptions) -> Result<()> {
    let all = compare::compare_all(opts)?;
    if opts.json {
        let records: Vec<_> = all.iter().map(|c| &c.record).collect();
        println!("{}", serde_json::to_string_pretty(&records)?);
        return Ok(());
    }
    for c in &all {
        println!("{}", c.header);
        println!("{}", compare::compare_table(&c.record).render());
    }
    println!("{}", compare::COMPARE_NOTE);
    if let Some(dir) = &opts.plot {
        println!("figures written to {}", dir.display());
    }
    Ok(())
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    let missing = match &cli.command {
        Command::Eval { recordings, .. } if recordings.is_empty() => Some("eval"),
        Command::Compare { inputs, .. } if inputs.is_empty() => Some("compare"),
        _ => None,
    };
    if let Some(command) = missing {
        eprintln!("{}", missing_input_hint(command));
        std::process::exit(2);
    }
    match cli.command {
        Command::Run {
            recording,
            imu,
            gnss,
            layout,
            mount,
            params,
            mode,
            out,
            log,
        } => {
            let p = evaluate::params(mode, params.as_deref())?;
            let src = logs::Source {
                recording,
                imu,
                gnss,
                layout,
                mount,
                ..log.source()
            };
            commands::run(&src, p, &out)
        }
        Command::Eval {
            recordings,
            est,
            json,
            plot,
            mount,
            params,
            mode,
            log,
        } => {
            let p = evaluate::params(mode, params.as_deref())?;
            commands::eval(
                &evaluate::EvalOptions {
                    recordings,
                    est,
                    json,
                    plot,
                    mount,
                    logs: log.source(),
                },
                p,
            )
        }
        Command::Params { mode } => {
            print!("{}", params_file::default_file(mode));
            Ok(())
        }
        Command::Demo {
            seeds,
            profiles,
            scenario,
            json,
            out,
            sim,
        } => demo::demo(&demo::DemoOptions {
            seeds,
            profiles,
            scenario,
            json,
            out,
            sim,
        }),
        Command::Compare {
            inputs,
            json,
            plot,
            seed,
            profile,
            sim,
        } => print_compare(&compare::CompareOptions {
            inputs,
            json,
            plot,
            seed,
            profile,
            sim,
        }),
        Command::Allan {
            input,
            imu,
            layout,
            json,
            plot,
            params_out,
            log,
        } => allan::allan(&allan::AllanOptions {
            src: logs::Source {
                recording: input,
                imu,
                layout,
                ..log.source()
            },
            json,
            plot,
            params_out,
        }),
        Command::Latency {
            input,
            imu,
            gnss,
            layout,
            mount,
            max_latency_s,
            min_speed_m_s,
            method,
            json,
            params,
            log,
        } => {
            let p = evaluate::params(Mode::Recommended, params.as_deref())?;
            latency::latency(
                &logs::Source {
                    recording: input,
                    imu,
                    gnss,
                    layout,
                    mount,
                    ..log.source()
                },
                p,
                &latency::LatencyOptions {
                    max_latency_s,
                    min_speed_m_s,
                },
                method,
                json,
            )
        }
        Command::Simulate {
            scenario,
            profile,
            seed,
            duration_s,
            out,
            sim,
        } => {
            let mut run = try_simulate(&sim.config(scenario, profile, seed))
                .with_context(|| format!("simulating {scenario}"))?;
            if let Some(d) = duration_s {
                simrun::truncate(&mut run, d)?;
            }
            write_recording(&run, &out)
                .with_context(|| format!("writing the recording to {}", out.display()))?;
            if duration_s.is_some() {
                simrun::note_truncation(&run, &out)?;
            }
            println!(
                "{scenario} / {profile} / seed {seed}: {} IMU samples, {} GNSS fixes written to {}",
                run.imu.len(),
                run.gnss.len(),
                out.display()
            );
            Ok(())
        }
    }
}
