//! Consistency, fault-recovery and heading-validity metrics (issues 10 and 16).
//!
//! These need what [`EstSample`] does not carry: the estimate's 1σ, its heading-valid flag
//! and an optional mount-yaw estimate, given per sample as [`EstExtra`] (same length and
//! order as the estimate), and the fault window of a scenario.
//!
//! # Rows
//! Every truth row is paired with the estimate sample nearest in time within
//! [`ConsistencyOptions::tolerance_s`] (the rule of [`crate::Matching::Nearest`]). A row is
//! scored when its reference is valid, it is matched and — with `use_movement_mask` — its
//! `movement` column is not `Some(false)`, as in [`crate::recording_metrics`].
//!
//! # Definitions (errors estimate − truth, wrapped; σ the estimate's 1σ)
//! * `nees_*` = mean of `(err/σ)²` over scored rows with a finite σ > 0; for a consistent
//!   estimator ≈ 1. `coverage_2sigma_*` = fraction of those rows with `|err| ≤ 2σ` (≈ 0.954
//!   for Gaussian errors). Roll and pitch only for an FRD-like sensor frame; heading only
//!   for an absolute heading and rows with a heading estimate.
//! * `recovery_time_s` (fault scenarios) = the last truth time at or after the fault end at
//!   which the inclination error exceeds [`RECOVERY_THRESHOLD_DEG`], minus the fault end;
//!   0 if it never does. `recovered` says whether the last scored row is within it.
//! * `overconfidence` = fraction of scored rows from [`OVERCONFIDENCE_DELAY_S`] after the
//!   fault end whose inclination error exceeds `3σ_incl + 0.5°`, with
//!   `σ_incl² = σ_roll² cos²θ + σ_pitch²` (θ the true pitch: a small tilt error δ gives a roll
//!   error δ_x/cos θ and a pitch error δ_y, and inclination |δ|).
//! * `max_inclination_error_deg`: largest inclination error from the fault end on;
//!   `max_inclination_error_fault_deg`: inside the fault window (tumble: during the motion).
//! * Heading validity: `heading_valid_fraction` = fraction of scored rows whose estimate
//!   claims a valid heading (any run with the flag); with an absolute heading also
//!   `yaw_rmse_valid_deg`, the heading RMSE over those rows, `yaw_rmse_all_deg` over every
//!   scored row with a heading estimate, `heading_invalid_claims` the number of rows
//!   claiming a valid heading with `|err| >` [`INVALID_CLAIM_DEG`] (or without a heading
//!   estimate) and `heading_invalid_claim_fraction` their share of the rows claiming
//!   validity. The same two over the heading error free of the Euler singularity, the
//!   down component of the attitude error rotation (`geometry::rotation_error`; equal
//!   to the yaw error when level, bounded where the ZYX yaw is not, near ±90° pitch):
//!   `heading_vertical_rmse_valid_deg` and `heading_vertical_invalid_claims` (FRD-like
//!   sensor frames only).
//! * `mount_yaw_deg`, `mount_yaw_sigma_deg`: the last finite mount-yaw estimate and the 1σ
//!   of that sample (what the estimate says at its end, no truth needed);
//!   `mount_yaw_final_error_deg` = that estimate − the true mount yaw.

use crate::geometry::{angle_between, matrix_from_euler_zyx, rotation_error, TruthGeometry};
use crate::paper::{EstSample, TruthRef};
use crate::recording::truth_geometry;
use crate::stats::{angle_diff, StatsAccumulator};
use crate::EvalError;
use serde::{Deserialize, Serialize};

/// Inclination error above which a row counts as not recovered, deg.
pub const RECOVERY_THRESHOLD_DEG: f64 = 1.0;
/// Overconfidence: error above this many σ …
pub const OVERCONFIDENCE_SIGMAS: f64 = 3.0;
/// … plus this margin, deg (absorbs the reference's own error and round-off).
pub const OVERCONFIDENCE_MARGIN_DEG: f64 = 0.5;
/// Overconfidence is counted from this long after the fault end, s.
pub const OVERCONFIDENCE_DELAY_S: f64 = 1.0;
/// A heading claimed valid with a larger error is an invalid claim, deg.
pub const INVALID_CLAIM_DEG: f64 = 20.0;
/// Coverage is counted within this many σ.
pub const COVERAGE_SIGMAS: f64 = 2.0;

/// What the estimate says about itself at one sample, beside [`EstSample`].
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct EstExtra {
    /// 1σ of roll, pitch and yaw, rad (`None`: the filter gives no sigmas; NaN entries are
    /// unknown).
    pub sigma_rpy_rad: Option<[f64; 3]>,
    /// The estimator claims a valid heading (`None`: it has no such flag).
    pub heading_valid: Option<bool>,
    /// Estimated mount yaw of the sensor relative to the direction of travel, rad.
    pub mount_yaw_rad: Option<f64>,
    /// Its 1σ, rad.
    pub mount_yaw_sigma_rad: Option<f64>,
}

/// A fault window, s (from `meta.json` `fault`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FaultWindow {
    /// Start of the fault, s.
    pub start_s: f64,
    /// End of the fault, s.
    pub end_s: f64,
}

impl FaultWindow {
    /// The window of a `meta.json` document's `fault` object (`start_s`, `end_s`), if any.
    pub fn from_meta(meta: &serde_json::Value) -> Option<Self> {
        let f = meta.get("fault")?;
        let start_s = f.get("start_s")?.as_f64()?;
        let end_s = f.get("end_s")?.as_f64()?;
        (start_s.is_finite() && end_s.is_finite() && start_s <= end_s)
            .then_some(FaultWindow { start_s, end_s })
    }
}

/// Options of [`consistency_metrics`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConsistencyOptions {
    /// Largest time difference between a truth row and its estimate sample, s (1 ms).
    pub tolerance_s: f64,
    /// Roll and pitch are meaningful (FRD-like sensor frame).
    pub frd_like: bool,
    /// The heading is absolute (GNSS-aided or simulated truth): heading metrics only then.
    pub heading_absolute: bool,
    /// Skip rows whose `movement` is `Some(false)`.
    pub use_movement_mask: bool,
    /// The fault window, for the recovery metrics.
    pub fault: Option<FaultWindow>,
    /// True mount yaw, rad (`mount_yaw_deg` of `meta.json`).
    pub true_mount_yaw_rad: Option<f64>,
}

impl Default for ConsistencyOptions {
    fn default() -> Self {
        ConsistencyOptions {
            tolerance_s: 1e-3,
            frd_like: true,
            heading_absolute: true,
            use_movement_mask: true,
            fault: None,
            true_mount_yaw_rad: None,
        }
    }
}

/// The metrics of the module docs; `None` (JSON `null`) where not available.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ConsistencyMetrics {
    /// Mean normalised squared roll error.
    pub nees_roll: Option<f64>,
    /// Mean normalised squared pitch error.
    pub nees_pitch: Option<f64>,
    /// Mean normalised squared heading error.
    pub nees_heading: Option<f64>,
    /// Fraction of rows with |roll error| ≤ 2σ.
    pub coverage_2sigma_roll: Option<f64>,
    /// Fraction of rows with |pitch error| ≤ 2σ.
    pub coverage_2sigma_pitch: Option<f64>,
    /// Fraction of rows with |heading error| ≤ 2σ.
    pub coverage_2sigma_heading: Option<f64>,
    /// Time from the fault end to the last inclination error > 1°, s.
    pub recovery_time_s: Option<f64>,
    /// The last scored row after the fault is within 1° inclination.
    pub recovered: Option<bool>,
    /// Fraction of rows from 1 s after the fault end with inclination error > 3σ + 0.5°.
    pub overconfidence: Option<f64>,
    /// Largest inclination error from the fault end on, deg.
    pub max_inclination_error_deg: Option<f64>,
    /// Largest inclination error inside the fault window, deg.
    pub max_inclination_error_fault_deg: Option<f64>,
    /// Fraction of scored rows claiming a valid heading.
    pub heading_valid_fraction: Option<f64>,
    /// Heading RMSE over the rows claiming a valid heading, deg.
    pub yaw_rmse_valid_deg: Option<f64>,
    /// Heading RMSE over every scored row with a heading estimate, deg.
    pub yaw_rmse_all_deg: Option<f64>,
    /// Rows claiming a valid heading with |error| > 20°.
    pub heading_invalid_claims: Option<usize>,
    /// Their fraction of the rows claiming a valid heading.
    pub heading_invalid_claim_fraction: Option<f64>,
    /// RMS over the rows claiming a valid heading of the down component of the attitude
    /// error rotation (the heading error free of the Euler singularity), deg.
    pub heading_vertical_rmse_valid_deg: Option<f64>,
    /// Rows claiming a valid heading whose down attitude error exceeds 20°.
    pub heading_vertical_invalid_claims: Option<usize>,
    /// Final mount-yaw estimate − true mount yaw, deg.
    pub mount_yaw_final_error_deg: Option<f64>,
    /// Final mount-yaw estimate (the last finite one), deg.
    pub mount_yaw_deg: Option<f64>,
    /// Its 1σ, deg.
    pub mount_yaw_sigma_deg: Option<f64>,
}

/// Running NEES and coverage of one angle.
#[derive(Default)]
struct Nees {
    n: usize,
    sum: f64,
    inside: usize,
}

impl Nees {
    fn push(&mut self, err: f64, sigma: f64) {
        if !(err.is_finite() && sigma.is_finite() && sigma > 0.0) {
            return;
        }
        let z = err / sigma;
        self.n += 1;
        self.sum += z * z;
        self.inside += usize::from(z.abs() <= COVERAGE_SIGMAS);
    }
    fn nees(&self) -> Option<f64> {
        (self.n > 0).then(|| self.sum / self.n as f64)
    }
    fn coverage(&self) -> Option<f64> {
        (self.n > 0).then(|| self.inside as f64 / self.n as f64)
    }
}

/// Index of the estimate nearest to `t` within `tol`; `cursor` walks forward.
fn nearest(est: &[EstSample], t: f64, tol: f64, cursor: &mut usize) -> Option<usize> {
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
    *cursor = j;
    let after = est.get(j).map(|e| (e.t_s - t, j));
    let before = j
        .checked_sub(1)
        .and_then(|i| est.get(i).map(|e| (t - e.t_s, i)));
    let best = match (before, after) {
        (Some(b), Some(a)) => Some(if b.0 <= a.0 { b } else { a }),
        (b, a) => b.or(a),
    };
    best.filter(|(d, _)| *d <= tol).map(|(_, i)| i)
}

fn rmse(acc: &StatsAccumulator) -> Option<f64> {
    acc.stats()
        .non_empty()
        .map(|s| s.rmse)
        .filter(|v| v.is_finite())
}

/// The metrics of the module docs.
///
/// # Errors
/// [`EvalError::Empty`] without estimate or truth rows, [`EvalError::LengthMismatch`] if
/// `extra` is neither empty nor as long as `est`, [`EvalError::NonMonotonicEstimate`] for
/// decreasing estimate stamps, [`EvalError::InvalidOption`] for a negative tolerance.
pub fn consistency_metrics(
    est: &[EstSample],
    extra: &[EstExtra],
    truth: &[TruthRef],
    opts: &ConsistencyOptions,
) -> Result<ConsistencyMetrics, EvalError> {
    consistency_with(
        est,
        extra,
        truth,
        &truth_geometry(truth, needs_roll_pitch(opts)),
        opts,
    )
}

/// Whether the metrics use the truth's roll and pitch: the NEES of an FRD-like frame, and
/// the overconfidence after a fault (its σ of the inclination takes the true pitch).
pub(crate) fn needs_roll_pitch(opts: &ConsistencyOptions) -> bool {
    opts.frd_like || opts.fault.is_some()
}

fn validate(
    est: &[EstSample],
    extra: &[EstExtra],
    truth: &[TruthRef],
    opts: &ConsistencyOptions,
) -> Result<(), EvalError> {
    if est.is_empty() || truth.is_empty() {
        return Err(EvalError::Empty);
    }
    if !extra.is_empty() && extra.len() != est.len() {
        return Err(EvalError::LengthMismatch {
            est: est.len(),
            truth: extra.len(),
        });
    }
    if opts.tolerance_s.is_nan() || opts.tolerance_s < 0.0 {
        return Err(EvalError::InvalidOption("tolerance_s must be >= 0"));
    }
    if let Some(i) = est
        .windows(2)
        .position(|w| w[1].t_s.is_nan() || w[1].t_s < w[0].t_s)
    {
        return Err(EvalError::NonMonotonicEstimate { index: i + 1 });
    }
    Ok(())
}

/// [`consistency_metrics`] with the truth rows' geometry given (`geom[i]` of `truth[i]`);
/// validates the inputs as it does.
pub(crate) fn consistency_with(
    est: &[EstSample],
    extra: &[EstExtra],
    truth: &[TruthRef],
    geom: &[Option<TruthGeometry>],
    opts: &ConsistencyOptions,
) -> Result<ConsistencyMetrics, EvalError> {
    validate(est, extra, truth, opts)?;
    let no_extra = EstExtra::default();
    let (mut roll, mut pitch, mut heading) = (Nees::default(), Nees::default(), Nees::default());
    let fault = opts.fault;
    // (t, inclination error deg) from the fault end on
    let mut after: Vec<(f64, f64)> = Vec::new();
    let (mut max_fault, mut n_over, mut n_over_rows) = (None::<f64>, 0usize, 0usize);
    let (mut n_scored, mut n_valid_claims, mut n_flagged, mut n_bad_claims) = (0, 0, 0, 0);
    let (mut yaw_valid, mut yaw_all) = (StatsAccumulator::new(), StatsAccumulator::new());
    let (mut vertical_valid, mut n_bad_vertical) = (StatsAccumulator::new(), 0usize);
    let mut cursor = 0usize;
    for (r, g) in truth.iter().zip(geom) {
        let Some(g) = g else {
            continue;
        };
        let m = &g.r;
        let Some(i) = nearest(est, r.t_s, opts.tolerance_s, &mut cursor) else {
            continue;
        };
        if opts.use_movement_mask && r.movement == Some(false) {
            continue;
        }
        n_scored += 1;
        let e = &est[i];
        let x = extra.get(i).unwrap_or(&no_extra);
        let sigma = x.sigma_rpy_rad.unwrap_or([f64::NAN; 3]);
        let [roll_t, pitch_t] = g.roll_pitch_rad;
        if opts.frd_like {
            roll.push(angle_diff(e.roll_rad, roll_t), sigma[0]);
            pitch.push(angle_diff(e.pitch_rad, pitch_t), sigma[1]);
        }
        let incl = angle_between(e.down_in_sensor(), g.down()).to_degrees();
        if let Some(f) = fault {
            if r.t_s >= f.end_s {
                after.push((r.t_s, incl));
                if r.t_s >= f.end_s + OVERCONFIDENCE_DELAY_S && x.sigma_rpy_rad.is_some() {
                    let s_incl = (sigma[0] * sigma[0] * pitch_t.cos().powi(2)
                        + sigma[1] * sigma[1])
                        .sqrt()
                        .to_degrees();
                    if s_incl.is_finite() && incl.is_finite() {
                        n_over_rows += 1;
                        n_over += usize::from(
                            incl > OVERCONFIDENCE_SIGMAS * s_incl + OVERCONFIDENCE_MARGIN_DEG,
                        );
                    }
                }
            } else if r.t_s >= f.start_s && incl.is_finite() {
                max_fault = Some(max_fault.map_or(incl, |v| v.max(incl)));
            }
        }
        // claims are counted on every scored row (a property of the output alone);
        // their errors only with an absolute heading
        let claims_valid = x.heading_valid == Some(true);
        if x.heading_valid.is_some() {
            n_flagged += 1;
            n_valid_claims += usize::from(claims_valid);
        }
        if opts.heading_absolute {
            if e.yaw_rad.is_nan() {
                // a valid claim without a heading estimate is an invalid claim
                n_bad_claims += usize::from(claims_valid);
            } else {
                let err_rad = angle_diff(e.yaw_rad, g.yaw_rad);
                heading.push(err_rad, sigma[2]);
                let err = err_rad.to_degrees();
                yaw_all.push(err);
                if claims_valid {
                    yaw_valid.push(err);
                    n_bad_claims += usize::from(err.abs() > INVALID_CLAIM_DEG);
                    if opts.frd_like {
                        let est = matrix_from_euler_zyx(e.roll_rad, e.pitch_rad, e.yaw_rad);
                        let down = rotation_error(&est, m)[2].to_degrees();
                        vertical_valid.push(down);
                        n_bad_vertical += usize::from(down.abs() > INVALID_CLAIM_DEG);
                    }
                }
            }
        }
    }
    if n_scored == 0 {
        return Err(EvalError::Empty);
    }
    let (recovery_time_s, recovered, max_after) = match fault {
        Some(f) if !after.is_empty() => {
            let last_bad = after
                .iter()
                .rev()
                .find(|(_, v)| v.is_nan() || *v > RECOVERY_THRESHOLD_DEG)
                .map(|(t, _)| *t);
            let last_ok = after
                .last()
                .is_some_and(|(_, v)| *v <= RECOVERY_THRESHOLD_DEG);
            let max = after
                .iter()
                .map(|(_, v)| *v)
                .fold(f64::NEG_INFINITY, f64::max);
            (
                Some(last_bad.map_or(0.0, |t| t - f.end_s)),
                Some(last_ok),
                max.is_finite().then_some(max),
            )
        }
        _ => (None, None, None),
    };
    let flagged = n_flagged > 0;
    let final_mount_yaw = extra.iter().rev().find_map(|x| {
        x.mount_yaw_rad
            .filter(|v| v.is_finite())
            .map(|m| (m, x.mount_yaw_sigma_rad.filter(|s| s.is_finite())))
    });
    let mount_yaw_final_error_deg = opts
        .true_mount_yaw_rad
        .and_then(|truth_m| final_mount_yaw.map(|(m, _)| angle_diff(m, truth_m).to_degrees()));
    Ok(ConsistencyMetrics {
        nees_roll: roll.nees(),
        nees_pitch: pitch.nees(),
        nees_heading: heading.nees(),
        coverage_2sigma_roll: roll.coverage(),
        coverage_2sigma_pitch: pitch.coverage(),
        coverage_2sigma_heading: heading.coverage(),
        recovery_time_s,
        recovered,
        overconfidence: (n_over_rows > 0).then(|| n_over as f64 / n_over_rows as f64),
        max_inclination_error_deg: max_after,
        max_inclination_error_fault_deg: max_fault,
        heading_valid_fraction: flagged.then(|| n_valid_claims as f64 / n_scored as f64),
        yaw_rmse_valid_deg: rmse(&yaw_valid),
        yaw_rmse_all_deg: rmse(&yaw_all),
        heading_invalid_claims: (flagged && opts.heading_absolute).then_some(n_bad_claims),
        heading_invalid_claim_fraction: (opts.heading_absolute && n_valid_claims > 0)
            .then(|| n_bad_claims as f64 / n_valid_claims as f64),
        heading_vertical_rmse_valid_deg: rmse(&vertical_valid),
        heading_vertical_invalid_claims: (flagged && opts.heading_absolute && opts.frd_like)
            .then_some(n_bad_vertical),
        mount_yaw_final_error_deg,
        mount_yaw_deg: final_mount_yaw.map(|(m, _)| m.to_degrees()),
        mount_yaw_sigma_deg: final_mount_yaw.and_then(|(_, s)| s).map(f64::to_degrees),
    })
}
