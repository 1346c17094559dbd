//! Metrics for recordings (real logs and independent simulations, `shared/data`).
//!
//! # Matching rule
//! Every truth row is paired with an estimate at the **truth row's time stamp**; estimate
//! stamps must be non-decreasing. Two rules are available ([`Matching`]):
//!
//! * [`Matching::Nearest`] (default, tolerance 1 ms): the estimate sample nearest in time,
//!   if it lies within the tolerance (ties go to the earlier sample). When the estimator
//!   runs on the IMU stamps and the truth shares them (all recordings in `shared/data`),
//!   this is an exact match.
//! * [`Matching::Linear`]: linear interpolation between the two estimate samples around the
//!   truth time (angles along the shorter arc, the gravity vector re-normalised, biases
//!   interpolated, flags from the nearer sample), if they are at most `max_gap_s` apart.
//!   Truth rows outside the estimate time span are not matched.
//!
//! Unmatched rows are counted in [`RecordingMetrics::n_unmatched`] and not scored.
//!
//! # Scored rows
//! A row is scored when its reference is valid (`q_wxyz` present and finite), it is matched,
//! and — with [`RecordingOptions::use_movement_mask`] (default) — its `movement` column is
//! not `Some(false)` (BROAD's official rule: only `movement == 1` rows count; recordings
//! without the column score every valid row).
//!
//! # Heading
//! With [`RecordingOptions::heading_absolute`] (a GNSS-aided run) the heading error is
//! wrap(estimate − truth). Otherwise heading is only relative: the constant offset is the
//! circular mean of the raw heading error over the first `heading_align_s` seconds of the
//! rows that have a valid reference, a match and a valid (non-NaN) heading estimate,
//! **regardless of the movement mask** (BROAD's trials start at rest). The reported error
//! is wrap(raw − offset). The drift (deg/min) is the least-squares slope of the unwrapped
//! (offset-removed) heading error of the scored rows versus time; unwrapping runs over all
//! rows with a heading error, in truth order, so masked gaps do not break continuity.

use crate::consistency::{ConsistencyMetrics, ConsistencyOptions, EstExtra};
use crate::geometry::{angle_between, norm3, TruthGeometry};
use crate::paper::{EstSample, TruthRef};
use crate::stats::{angle_diff, circular_mean, linear_fit, wrap_pi, Stats, StatsAccumulator};
use crate::EvalError;
use serde::{Deserialize, Serialize};

/// Default bias-convergence threshold on the bias error norm, °/s.
pub const DEFAULT_BIAS_THRESHOLD_DEG_S: f64 = 0.05;
/// Default heading-alignment window, s.
pub const DEFAULT_HEADING_ALIGN_S: f64 = 1.0;
/// Default tolerance of [`Matching::Nearest`], s.
pub const DEFAULT_MATCH_TOLERANCE_S: f64 = 1e-3;

/// The effective gyro bias seen by an estimator that ignores Earth rotation:
/// `bgyr + earth_rate` (both rad/s, sensor axes; the `bgyr_*` and `earth_rate_*` columns
/// of a simulated `truth.csv`). Result in rad/s.
pub fn effective_bias(bgyr: [f64; 3], earth_rate: [f64; 3]) -> [f64; 3] {
    [
        bgyr[0] + earth_rate[0],
        bgyr[1] + earth_rate[1],
        bgyr[2] + earth_rate[2],
    ]
}

/// How an estimate is found for a truth row's time stamp (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Matching {
    /// Nearest estimate sample within `tolerance_s` seconds.
    Nearest {
        /// Largest accepted |t_est − t_truth|, s.
        tolerance_s: f64,
    },
    /// Linear interpolation between neighbouring estimate samples at most `max_gap_s` apart.
    Linear {
        /// Largest accepted spacing of the two estimate samples, s.
        max_gap_s: f64,
    },
}

impl Default for Matching {
    fn default() -> Self {
        Matching::Nearest {
            tolerance_s: DEFAULT_MATCH_TOLERANCE_S,
        }
    }
}

/// Options of [`recording_metrics`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RecordingOptions {
    /// Time matching of estimate to truth rows.
    pub matching: Matching,
    /// The sensor frame is FRD-like (z down when level), so roll and pitch errors are
    /// meaningful and reported; for z-up sensors (BROAD) leave `false` and use inclination.
    pub frd_like: bool,
    /// Score absolute heading (GNSS present); `false` removes the initial offset.
    pub heading_absolute: bool,
    /// Length of the heading-alignment window, s (default 1 s).
    pub heading_align_s: f64,
    /// Bias-convergence threshold on the bias error norm, °/s (default 0.05).
    pub bias_threshold_deg_s: f64,
    /// Score only rows with `movement != Some(false)` (default `true`, BROAD's rule).
    pub use_movement_mask: bool,
}

impl Default for RecordingOptions {
    fn default() -> Self {
        Self {
            matching: Matching::default(),
            frd_like: false,
            heading_absolute: false,
            heading_align_s: DEFAULT_HEADING_ALIGN_S,
            bias_threshold_deg_s: DEFAULT_BIAS_THRESHOLD_DEG_S,
            use_movement_mask: true,
        }
    }
}

/// Metrics of one recording. Angles in degrees, rates in °/s, times in s; `None`
/// (JSON `null`) where a metric is not available.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RecordingMetrics {
    /// Number of truth rows.
    pub n_truth_rows: usize,
    /// Rows with an invalid reference (no quaternion).
    pub n_truth_invalid: usize,
    /// Valid rows without a matching estimate.
    pub n_unmatched: usize,
    /// Valid, matched rows excluded by the movement mask.
    pub n_not_moving: usize,
    /// Rows scored.
    pub n_scored: usize,
    /// Scored rows that also have a valid heading estimate.
    pub n_heading_scored: usize,
    /// Inclination error: angle between estimated and true down vector in the sensor
    /// frame, deg, in [0, 180] (BROAD's definition).
    pub inclination_deg: Option<Stats>,
    /// Roll error (wrapped estimate − truth), deg; only with `frd_like`.
    pub roll_deg: Option<Stats>,
    /// Pitch error, deg; only with `frd_like`.
    pub pitch_deg: Option<Stats>,
    /// Whether the heading error is absolute (`true`) or offset-removed (`false`).
    pub heading_absolute: bool,
    /// Heading error, deg, wrapped to (−180°, 180°] (offset removed unless absolute).
    pub heading_deg: Option<Stats>,
    /// Removed constant heading offset (circular mean of the alignment window), deg;
    /// `None` for absolute heading.
    pub heading_offset_deg: Option<f64>,
    /// Heading drift: least-squares slope of the unwrapped heading error, deg/min.
    pub heading_drift_deg_min: Option<f64>,
    /// Gyro-bias error (estimate − truth), x axis, °/s.
    pub bias_x_deg_s: Option<Stats>,
    /// Gyro-bias error, y axis, °/s.
    pub bias_y_deg_s: Option<Stats>,
    /// Gyro-bias error, z axis, °/s.
    pub bias_z_deg_s: Option<Stats>,
    /// Norm of the gyro-bias error vector, °/s.
    pub bias_norm_deg_s: Option<Stats>,
    /// Threshold used for the convergence time, °/s.
    pub bias_threshold_deg_s: f64,
    /// Bias convergence time: the truth time stamp (s) from which the bias error norm stays
    /// below the threshold until the end of the scored rows; `None` if it never does (or
    /// no bias is available).
    pub bias_convergence_t_s: Option<f64>,
}

/// Per-truth-row errors of a recording (same length and order as the truth slice);
/// NaN where a quantity is not available.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RecordingSeries {
    /// Truth time stamps, s.
    pub t_s: Vec<f64>,
    /// Whether the row is scored (valid, matched, moving).
    pub scored: Vec<bool>,
    /// Inclination error, deg (valid and matched rows).
    pub inclination_deg: Vec<f64>,
    /// Roll error, deg (NaN unless `frd_like`).
    pub roll_deg: Vec<f64>,
    /// Pitch error, deg (NaN unless `frd_like`).
    pub pitch_deg: Vec<f64>,
    /// Heading error, deg, wrapped, offset removed unless absolute.
    pub heading_deg: Vec<f64>,
    /// Heading error unwrapped (continuous), deg.
    pub heading_unwrapped_deg: Vec<f64>,
    /// Gyro-bias error per axis, °/s.
    pub bias_deg_s: [Vec<f64>; 3],
    /// Norm of the gyro-bias error, °/s.
    pub bias_norm_deg_s: Vec<f64>,
}

fn validate(
    est: &[EstSample],
    truth: &[TruthRef],
    opts: &RecordingOptions,
) -> Result<(), EvalError> {
    if est.is_empty() || truth.is_empty() {
        return Err(EvalError::Empty);
    }
    match opts.matching {
        Matching::Nearest { tolerance_s: v } | Matching::Linear { max_gap_s: v } => {
            if v.is_nan() || v < 0.0 {
                return Err(EvalError::InvalidOption("matching tolerance must be >= 0"));
            }
        }
    }
    if opts.heading_align_s.is_nan() || opts.heading_align_s < 0.0 {
        return Err(EvalError::InvalidOption("heading_align_s must be >= 0"));
    }
    if opts.bias_threshold_deg_s.is_nan() || opts.bias_threshold_deg_s <= 0.0 {
        return Err(EvalError::InvalidOption("bias_threshold_deg_s must be > 0"));
    }
    if est[0].t_s.is_nan() {
        return Err(EvalError::NonMonotonicEstimate { index: 0 });
    }
    for (i, w) in est.windows(2).enumerate() {
        if w[1].t_s.is_nan() || w[1].t_s < w[0].t_s {
            return Err(EvalError::NonMonotonicEstimate { index: i + 1 });
        }
    }
    Ok(())
}

fn lerp3(a: [f64; 3], b: [f64; 3], w: f64) -> [f64; 3] {
    [
        a[0] + w * (b[0] - a[0]),
        a[1] + w * (b[1] - a[1]),
        a[2] + w * (b[2] - a[2]),
    ]
}

fn lerp_angle(a: f64, b: f64, w: f64) -> f64 {
    wrap_pi(a + w * angle_diff(b, a))
}

fn interpolate(a: &EstSample, b: &EstSample, t: f64) -> EstSample {
    let dt = b.t_s - a.t_s;
    let w = if dt > 0.0 { (t - a.t_s) / dt } else { 0.0 };
    let near = if w < 0.5 { a } else { b };
    let grav = match (a.grav_sensor, b.grav_sensor) {
        (Some(ga), Some(gb)) => {
            let g = lerp3(ga, gb, w);
            let n = norm3(g);
            Some([g[0] / n, g[1] / n, g[2] / n])
        }
        _ => None,
    };
    EstSample {
        t_s: t,
        roll_rad: lerp_angle(a.roll_rad, b.roll_rad, w),
        pitch_rad: a.pitch_rad + w * (b.pitch_rad - a.pitch_rad),
        yaw_rad: lerp_angle(a.yaw_rad, b.yaw_rad, w),
        bias_rad_s: match (a.bias_rad_s, b.bias_rad_s) {
            (Some(ba), Some(bb)) => Some(lerp3(ba, bb, w)),
            _ => None,
        },
        grav_sensor: grav,
        accel_flag: near.accel_flag,
        gnss_used: near.gnss_used,
    }
}

/// The estimate for time `t` under `matching`; `est` is non-empty and non-decreasing.
/// The search starts from `cursor` (the index found for the
/// previous, earlier truth row): truth rows are time-ordered, so this is a short forward
/// walk; it falls back to a binary search when time goes backwards.
fn match_estimate_from(
    est: &[EstSample],
    t: f64,
    matching: Matching,
    cursor: &mut usize,
) -> Option<EstSample> {
    if !t.is_finite() {
        return None;
    }
    let mut j = (*cursor).min(est.len());
    if j > 0 && est[j - 1].t_s >= t {
        j = est.partition_point(|e| e.t_s < t);
    } else {
        while j < est.len() && est[j].t_s < t {
            j += 1;
        }
    }
    *cursor = j; // est[j].t_s >= t
    match matching {
        Matching::Nearest { tolerance_s } => {
            let after = est.get(j).map(|e| (e.t_s - t, e));
            let before = j
                .checked_sub(1)
                .and_then(|i| est.get(i))
                .map(|e| (t - e.t_s, e));
            let best = match (before, after) {
                (Some(b), Some(a)) => Some(if b.0 <= a.0 { b } else { a }),
                (b, a) => b.or(a),
            };
            best.filter(|(d, _)| *d <= tolerance_s).map(|(_, e)| *e)
        }
        Matching::Linear { max_gap_s } => {
            let b = est.get(j)?;
            if b.t_s == t {
                return Some(*b);
            }
            let a = est.get(j.checked_sub(1)?)?;
            if b.t_s - a.t_s > max_gap_s {
                return None;
            }
            Some(interpolate(a, b, t))
        }
    }
}

struct Evaluation {
    metrics: RecordingMetrics,
    series: Option<RecordingSeries>,
}

/// The metrics and, with `keep_series`, the per-row error series (for plots). Statistics
/// are accumulated row by row; only the heading needs a second pass (offset, unwrapping).
fn evaluate(
    est: &[EstSample],
    truth: &[TruthRef],
    geom: &[Option<TruthGeometry>],
    opts: &RecordingOptions,
    keep_series: bool,
) -> Result<Evaluation, EvalError> {
    validate(est, truth, opts)?;
    let n = truth.len();
    let nan = || vec![f64::NAN; if keep_series { n } else { 0 }];
    let mut s = RecordingSeries {
        t_s: if keep_series {
            truth.iter().map(|r| r.t_s).collect()
        } else {
            Vec::new()
        },
        scored: vec![false; n],
        inclination_deg: nan(),
        roll_deg: nan(),
        pitch_deg: nan(),
        heading_deg: nan(),
        heading_unwrapped_deg: nan(),
        bias_deg_s: [nan(), nan(), nan()],
        bias_norm_deg_s: nan(),
    };
    let (mut n_invalid, mut n_unmatched, mut n_not_moving) = (0usize, 0usize, 0usize);
    // Raw heading error (rad) per row, where available (valid + matched + yaw estimate).
    let mut raw_heading = vec![f64::NAN; n];
    let mut incl = StatsAccumulator::new();
    let mut roll = StatsAccumulator::new();
    let mut pitch = StatsAccumulator::new();
    let mut bias = [StatsAccumulator::new(); 3];
    let mut bias_norm = StatsAccumulator::new();
    // (reserved: growing a vector of every row copies it over and over)
    let with_bias = est[0].bias_rad_s.is_some() && truth[0].bias_rad_s.is_some();
    let mut bias_rows: Vec<(f64, f64)> = Vec::with_capacity(if with_bias { n } else { 0 });

    let mut cursor = 0usize;
    for (i, r) in truth.iter().enumerate() {
        // R(q) and its angles, once per row (shared with the consistency metrics)
        let Some(g) = geom.get(i).copied().flatten() else {
            n_invalid += 1;
            continue;
        };
        let d_true = g.down();
        let Some(e) = match_estimate_from(est, r.t_s, opts.matching, &mut cursor) else {
            n_unmatched += 1;
            continue;
        };
        let moving_ok = !opts.use_movement_mask || r.movement != Some(false);
        if !moving_ok {
            n_not_moving += 1;
        }
        s.scored[i] = moving_ok;
        let inc = angle_between(e.down_in_sensor(), d_true).to_degrees();
        if moving_ok {
            incl.push(inc);
        }
        if keep_series {
            s.inclination_deg[i] = inc;
        }
        if opts.frd_like {
            let [roll_t, pitch_t] = g.roll_pitch_rad;
            let (er, ep) = (
                angle_diff(e.roll_rad, roll_t).to_degrees(),
                angle_diff(e.pitch_rad, pitch_t).to_degrees(),
            );
            if moving_ok {
                roll.push(er);
                pitch.push(ep);
            }
            if keep_series {
                s.roll_deg[i] = er;
                s.pitch_deg[i] = ep;
            }
        }
        if !e.yaw_rad.is_nan() {
            raw_heading[i] = angle_diff(e.yaw_rad, g.yaw_rad);
        }
        if let (Some(be), Some(bt)) = (e.bias_rad_s, r.bias_rad_s) {
            let err = [
                (be[0] - bt[0]).to_degrees(),
                (be[1] - bt[1]).to_degrees(),
                (be[2] - bt[2]).to_degrees(),
            ];
            let norm = norm3(err);
            if moving_ok {
                for (acc, e_k) in bias.iter_mut().zip(err) {
                    acc.push(e_k);
                }
                bias_norm.push(norm);
                bias_rows.push((r.t_s, norm));
            }
            if keep_series {
                for (col, e_k) in s.bias_deg_s.iter_mut().zip(err) {
                    col[i] = e_k;
                }
                s.bias_norm_deg_s[i] = norm;
            }
        }
    }

    // Heading offset (relative mode): circular mean over the alignment window.
    let heading_offset = if opts.heading_absolute {
        None
    } else {
        let first = truth
            .iter()
            .zip(&raw_heading)
            .find(|(_, h)| h.is_finite())
            .map(|(r, _)| r.t_s);
        first.map(|t0| {
            let window = truth
                .iter()
                .zip(&raw_heading)
                .filter(|(r, h)| h.is_finite() && r.t_s >= t0 && r.t_s - t0 < opts.heading_align_s)
                .map(|(_, h)| *h);
            let fallback = raw_heading.iter().copied().find(|h| h.is_finite());
            circular_mean(window).or(fallback).unwrap_or(0.0)
        })
    };
    let offset = heading_offset.unwrap_or(0.0);
    let mut heading = StatsAccumulator::new();
    let rows = raw_heading.iter().filter(|h| h.is_finite()).count();
    let (mut fit_t, mut fit_h) = (Vec::with_capacity(rows), Vec::with_capacity(rows));
    // each row's error wrapped, and unwrapped along the finite ones (as
    // `unwrap_in_place`), in one pass without per-row vectors
    let mut prev: Option<(f64, f64)> = None; // (wrapped, unwrapped) of the last finite row
    for i in 0..n {
        let wrapped = wrap_pi(raw_heading[i] - offset);
        let unwrapped = if wrapped.is_finite() {
            let u = match prev {
                None => wrapped,
                Some((w0, u0)) => u0 + angle_diff(wrapped, w0),
            };
            prev = Some((wrapped, u));
            u
        } else {
            wrapped
        };
        if s.scored[i] && raw_heading[i].is_finite() {
            heading.push(wrapped.to_degrees());
            fit_t.push(truth[i].t_s / 60.0);
            fit_h.push(unwrapped.to_degrees());
        }
        if keep_series {
            s.heading_deg[i] = wrapped.to_degrees();
            s.heading_unwrapped_deg[i] = unwrapped.to_degrees();
        }
    }
    let n_scored = s.scored.iter().filter(|&&b| b).count();
    let bias_convergence_t_s = convergence_time(&bias_rows, opts.bias_threshold_deg_s);

    let metrics = RecordingMetrics {
        n_truth_rows: n,
        n_truth_invalid: n_invalid,
        n_unmatched,
        n_not_moving,
        n_scored,
        n_heading_scored: heading.count(),
        inclination_deg: incl.stats().non_empty(),
        roll_deg: roll.stats().non_empty(),
        pitch_deg: pitch.stats().non_empty(),
        heading_absolute: opts.heading_absolute,
        heading_deg: heading.stats().non_empty(),
        heading_offset_deg: heading_offset.map(f64::to_degrees),
        heading_drift_deg_min: linear_fit(&fit_t, &fit_h).map(|(slope, _)| slope),
        bias_x_deg_s: bias[0].stats().non_empty(),
        bias_y_deg_s: bias[1].stats().non_empty(),
        bias_z_deg_s: bias[2].stats().non_empty(),
        bias_norm_deg_s: bias_norm.stats().non_empty(),
        bias_threshold_deg_s: opts.bias_threshold_deg_s,
        bias_convergence_t_s,
    };
    Ok(Evaluation {
        metrics,
        series: keep_series.then_some(s),
    })
}

/// First time from which `norm < threshold` holds for every later row; rows are
/// `(t_s, norm)` in order. `None` if the last row violates it or there are no rows.
/// A NaN norm counts as a violation.
pub fn convergence_time(rows: &[(f64, f64)], threshold: f64) -> Option<f64> {
    let last_bad = rows
        .iter()
        .rposition(|(_, v)| v.is_nan() || *v >= threshold);
    match last_bad {
        None => rows.first().map(|(t, _)| *t),
        Some(k) => rows.get(k + 1).map(|(t, _)| *t),
    }
}

/// Metrics of one recording; see the module docs for the matching, scoring and heading
/// rules. `est` must have non-decreasing time stamps; `truth` rows may have any stamps.
///
/// # Errors
/// [`EvalError::Empty`] if either slice is empty, [`EvalError::NonMonotonicEstimate`] if
/// the estimate stamps decrease or are NaN, [`EvalError::InvalidOption`] for a negative
/// tolerance or window or a non-positive bias threshold.
pub fn recording_metrics(
    est: &[EstSample],
    truth: &[TruthRef],
    opts: &RecordingOptions,
) -> Result<RecordingMetrics, EvalError> {
    evaluate(
        est,
        truth,
        &truth_geometry(truth, opts.frd_like),
        opts,
        false,
    )
    .map(|e| e.metrics)
}

/// The geometry of every truth row (`None` for an invalid reference row), roll and pitch
/// only where a metric uses them (else NaN).
pub(crate) fn truth_geometry(truth: &[TruthRef], frd_like: bool) -> Vec<Option<TruthGeometry>> {
    truth
        .iter()
        .map(|r| r.q_wxyz.and_then(|q| TruthGeometry::of_quat(q, frd_like)))
        .collect()
}

/// [`recording_metrics`] (or [`recording_evaluation`], with `keep_series`) and
/// [`consistency_metrics`](crate::consistency_metrics) of one recording in one call: each truth
/// row's rotation and angles are computed once for both. The results equal those of the
/// separate calls.
///
/// # Errors
/// As the two functions.
pub fn score_recording(
    est: &[EstSample],
    extra: &[EstExtra],
    truth: &[TruthRef],
    opts: &RecordingOptions,
    consistency: &ConsistencyOptions,
    keep_series: bool,
) -> Result<
    (
        RecordingMetrics,
        Option<RecordingSeries>,
        ConsistencyMetrics,
    ),
    EvalError,
> {
    let roll_pitch = opts.frd_like || crate::consistency::needs_roll_pitch(consistency);
    let geom = truth_geometry(truth, roll_pitch);
    let e = evaluate(est, truth, &geom, opts, keep_series)?;
    let c = crate::consistency::consistency_with(est, extra, truth, &geom, consistency)?;
    Ok((e.metrics, e.series, c))
}

/// Metrics together with the per-row error series (for plots); same rules as
/// [`recording_metrics`].
///
/// # Errors
/// As [`recording_metrics`].
pub fn recording_evaluation(
    est: &[EstSample],
    truth: &[TruthRef],
    opts: &RecordingOptions,
) -> Result<(RecordingMetrics, RecordingSeries), EvalError> {
    let e = evaluate(
        est,
        truth,
        &truth_geometry(truth, opts.frd_like),
        opts,
        true,
    )?;
    Ok((e.metrics, e.series.unwrap_or_default()))
}
