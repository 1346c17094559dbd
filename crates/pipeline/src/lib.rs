//! The pipeline of `cascade-ahrs` shared by the command line (`crates/cli`) and the Python
//! package (`python/`): both front ends call these functions, so that `run_batch` /
//! `evaluate` cannot drift from `cascade-ahrs run` / `eval`.
//!
//! - [`replay`]: the replay loop (IMU and GNSS merged by time through the estimator);
//! - [`logs`], [`reallogs`]: reading recordings, user CSVs and ULog / UBX / NMEA logs;
//! - [`evaluate`]: `run` into an estimate CSV, the per-recording records of `eval --json`,
//!   many recordings in parallel;
//! - [`compare`]: the comparison runs of every baseline and peer filter;
//! - [`params_file`]: the parameter file of `cascade-ahrs params` / `--params`;
//! - [`output`]: estimate CSV rows; [`simrun`]: simulated runs.

pub mod compare;
mod error;
pub mod evaluate;
pub mod logs;
pub mod output;
pub mod parallel;
pub mod params_file;
pub mod progress;
pub mod reallogs;
pub mod replay;
pub mod simrun;

pub use error::{Error, Result};
