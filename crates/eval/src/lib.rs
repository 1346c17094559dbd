#![warn(missing_docs)]
//! Evaluation tools for the cascade AHRS: error statistics, the paper's metrics
//! (SCENARIO.md §6), metrics for recordings (`shared/data`, BROAD rules), consistency
//! (NEES, 2σ coverage), fault recovery and heading validity ([`consistency`]), the paper's
//! published tables, a plain-text table formatter and SVG plots.
//!
//! Conventions: NED navigation frame, sensor→NED rotation `C = Rz(yaw)·Ry(pitch)·Rx(roll)`,
//! Hamilton quaternions `[w, x, y, z]` sensor→NED. Inputs are SI (rad, rad/s, s); reported
//! metrics are in degrees and °/s (fields named `_deg`, `_deg_s`, `_deg_min`).
//! Errors are always estimate − truth.

pub mod consistency;
mod error;
pub mod geometry;
pub mod paper;
pub mod paper_tables;
pub mod plot;
pub mod recording;
pub mod stats;
pub mod table;

pub use consistency::{
    consistency_metrics, ConsistencyMetrics, ConsistencyOptions, EstExtra, FaultWindow,
};
pub use error::EvalError;
pub use paper::{
    paper_error_series, paper_metrics, AngleStats, EstSample, PaperErrorSeries, PaperMetrics,
    TruthRef,
};
pub use recording::{
    convergence_time, effective_bias, recording_evaluation, recording_metrics, score_recording,
    Matching, RecordingMetrics, RecordingOptions, RecordingSeries,
};
pub use stats::{angle_diff, wrap_pi, Stats, StatsAccumulator};
pub use table::{comparison_table, ComparisonRow, Table};
