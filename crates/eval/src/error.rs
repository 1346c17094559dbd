//! Error type of the metric functions.

/// Why a metric could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EvalError {
    /// Estimate and truth series of [`crate::paper_metrics`] differ in length.
    #[error("length mismatch: {est} estimate samples, {truth} truth samples")]
    LengthMismatch {
        /// Number of estimate samples.
        est: usize,
        /// Number of truth samples.
        truth: usize,
    },
    /// Estimate and truth time stamps of [`crate::paper_metrics`] differ at a sample.
    #[error("time mismatch at sample {index}: estimate t = {t_est_s} s, truth t = {t_truth_s} s")]
    TimeMismatch {
        /// Sample index.
        index: usize,
        /// Estimate time stamp, s.
        t_est_s: f64,
        /// Truth time stamp, s.
        t_truth_s: f64,
    },
    /// No estimate samples, or no valid truth row to score.
    #[error("no samples to score")]
    Empty,
    /// Estimate time stamps of [`crate::recording_metrics`] decrease (or are NaN) at `index`.
    #[error("estimate time stamps are not non-decreasing at sample {index}")]
    NonMonotonicEstimate {
        /// Index of the first sample whose time is smaller than its predecessor's.
        index: usize,
    },
    /// An option is out of range (e.g. a negative tolerance).
    #[error("invalid option: {0}")]
    InvalidOption(&'static str),
}
