//! Per-run metrics of the paper's simulation tables (SCENARIO.md §6).

use crate::geometry::{down_in_sensor_from_roll_pitch, quat_to_euler_zyx};
use crate::stats::{angle_diff, Stats, StatsAccumulator};
use crate::EvalError;
use serde::{Deserialize, Serialize};

/// Truth yaw rates with `|ψ̇| <` this value (rad/s) count as "straight" segments.
pub const STRAIGHT_YAW_RATE_RAD_S: f64 = 1e-6;

/// Time tolerance of [`paper_metrics`]: estimate and truth stamps must agree to within
/// `1e-6 s + 1e-9·|t|`.
pub const SAME_TIME_TOL_S: f64 = 1e-6;

/// One estimator output sample. All angles in radians, rates in rad/s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EstSample {
    /// Time stamp, s.
    pub t_s: f64,
    /// Roll estimate, rad.
    pub roll_rad: f64,
    /// Pitch estimate, rad.
    pub pitch_rad: f64,
    /// Heading (yaw) estimate, rad; NaN means "heading not valid yet".
    pub yaw_rad: f64,
    /// Gyro-bias estimate in sensor axes, rad/s, if the estimator has one.
    pub bias_rad_s: Option<[f64; 3]>,
    /// Estimated unit down (gravity-direction) vector in the sensor frame, `Cᵀ·[0,0,1]`.
    /// When `None`, it is derived from roll and pitch.
    pub grav_sensor: Option<[f64; 3]>,
    /// Acceleration (disturbance) detector flag α of the estimator.
    pub accel_flag: bool,
    /// Whether a GNSS update was used at this sample.
    pub gnss_used: bool,
}

impl EstSample {
    /// A sample with the given time and angles (rad) and no bias, gravity or flags.
    pub fn new(t_s: f64, roll_rad: f64, pitch_rad: f64, yaw_rad: f64) -> Self {
        Self {
            t_s,
            roll_rad,
            pitch_rad,
            yaw_rad,
            bias_rad_s: None,
            grav_sensor: None,
            accel_flag: false,
            gnss_used: false,
        }
    }

    /// Estimated unit down vector in the sensor frame: `grav_sensor` normalised if given,
    /// else `[−sin θ, sin φ cos θ, cos φ cos θ]` from roll and pitch.
    pub fn down_in_sensor(&self) -> [f64; 3] {
        match self.grav_sensor {
            Some(g) => {
                let n = crate::geometry::norm3(g);
                [g[0] / n, g[1] / n, g[2] / n]
            }
            None => down_in_sensor_from_roll_pitch(self.roll_rad, self.pitch_rad),
        }
    }
}

/// One reference ("truth") row.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TruthRef {
    /// Time stamp, s.
    pub t_s: f64,
    /// Sensor→NED Hamilton quaternion `[w, x, y, z]`; `None` = invalid row (e.g. tracking lost).
    pub q_wxyz: Option<[f64; 4]>,
    /// True (effective) gyro bias in sensor axes, rad/s, where known
    /// (see [`crate::effective_bias`]).
    pub bias_rad_s: Option<[f64; 3]>,
    /// True yaw rate ψ̇, rad/s, where known (splits straight and turning segments).
    pub yaw_rate_rad_s: Option<f64>,
    /// BROAD's scoring mask (`true` = scored); `None` when the recording has no such column.
    pub movement: Option<bool>,
}

impl TruthRef {
    /// A row with the given time and quaternion and no optional columns.
    pub fn from_quat(t_s: f64, q_wxyz: [f64; 4]) -> Self {
        Self {
            t_s,
            q_wxyz: Some(q_wxyz),
            bias_rad_s: None,
            yaw_rate_rad_s: None,
            movement: None,
        }
    }

    /// An invalid row (no reference attitude) at time `t_s`.
    pub fn invalid(t_s: f64) -> Self {
        Self {
            t_s,
            q_wxyz: None,
            bias_rad_s: None,
            yaw_rate_rad_s: None,
            movement: None,
        }
    }

    /// ZYX Euler angles `[roll, pitch, yaw]` (rad) of the reference, if the row is valid.
    pub fn euler_rad(&self) -> Option<[f64; 3]> {
        self.q_wxyz.and_then(quat_to_euler_zyx)
    }
}

/// Roll, pitch and heading error statistics of a subset of samples, degrees.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AngleStats {
    /// Number of samples in the subset (with a valid reference).
    pub n: usize,
    /// Roll error (estimate − truth, wrapped), deg; `None` if the subset is empty.
    pub roll_deg: Option<Stats>,
    /// Pitch error (estimate − truth), deg; `None` if the subset is empty.
    pub pitch_deg: Option<Stats>,
    /// Heading error (estimate − truth, wrapped to (−180°, 180°]), deg, over samples
    /// with a valid heading estimate; `None` if there are none.
    pub yaw_deg: Option<Stats>,
}

/// The paper's simulation metrics for one run (Tables 2–4 and SCENARIO.md §6).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PaperMetrics {
    /// Number of samples in the run.
    pub n_samples: usize,
    /// Samples whose truth row is invalid (`q_wxyz == None`); excluded from all angle stats.
    pub n_truth_invalid: usize,
    /// Samples with a valid reference but NaN heading estimate; excluded from yaw stats.
    pub n_yaw_invalid: usize,
    /// Errors over all samples with a valid reference (Table 2 analogue).
    pub all: AngleStats,
    /// Errors over straight segments, `|ψ̇_true| < 1e-6 rad/s` (Table 4 analogue: `yaw_deg`).
    pub straight: AngleStats,
    /// Errors over turning segments, `|ψ̇_true| >= 1e-6 rad/s`.
    pub turn: AngleStats,
    /// Gyro-bias error (estimate − truth), x axis, °/s; `None` without bias on both sides.
    pub bias_x_deg_s: Option<Stats>,
    /// Gyro-bias error, y axis, °/s.
    pub bias_y_deg_s: Option<Stats>,
    /// Gyro-bias error, z axis, °/s.
    pub bias_z_deg_s: Option<Stats>,
    /// Inclination (tilt) error: angle between estimated and true down vector in the
    /// sensor frame, deg, over samples with a valid reference.
    pub inclination_deg: Option<Stats>,
    /// Fraction of all samples with `accel_flag` set (duty cycle of α), 0..1.
    pub accel_duty: f64,
    /// Fraction of all samples with `gnss_used` set, 0..1.
    pub gnss_used_fraction: f64,
    /// Fraction of samples with a valid reference whose heading estimate is valid (not NaN), 0..1.
    pub yaw_valid_fraction: f64,
}

#[derive(Default)]
struct AngleAcc {
    n: usize,
    roll: StatsAccumulator,
    pitch: StatsAccumulator,
    yaw: StatsAccumulator,
}

impl AngleAcc {
    fn push(&mut self, e: &AngleErr) {
        self.n += 1;
        self.roll.push(e.roll_deg);
        self.pitch.push(e.pitch_deg);
        if let Some(y) = e.yaw_deg {
            self.yaw.push(y);
        }
    }
    fn finish(&self) -> AngleStats {
        AngleStats {
            n: self.n,
            roll_deg: self.roll.stats().non_empty(),
            pitch_deg: self.pitch.stats().non_empty(),
            yaw_deg: self.yaw.stats().non_empty(),
        }
    }
}

struct AngleErr {
    roll_deg: f64,
    pitch_deg: f64,
    yaw_deg: Option<f64>,
}

fn angle_err(est: &EstSample, truth_euler: [f64; 3]) -> AngleErr {
    AngleErr {
        roll_deg: angle_diff(est.roll_rad, truth_euler[0]).to_degrees(),
        pitch_deg: angle_diff(est.pitch_rad, truth_euler[1]).to_degrees(),
        yaw_deg: (!est.yaw_rad.is_nan())
            .then(|| angle_diff(est.yaw_rad, truth_euler[2]).to_degrees()),
    }
}

fn check_same_time(est: &[EstSample], truth: &[TruthRef]) -> Result<(), EvalError> {
    if est.len() != truth.len() {
        return Err(EvalError::LengthMismatch {
            est: est.len(),
            truth: truth.len(),
        });
    }
    if est.is_empty() {
        return Err(EvalError::Empty);
    }
    for (index, (e, r)) in est.iter().zip(truth).enumerate() {
        let tol = SAME_TIME_TOL_S + 1e-9 * r.t_s.abs();
        let dt = (e.t_s - r.t_s).abs();
        if dt.is_nan() || dt > tol {
            return Err(EvalError::TimeMismatch {
                index,
                t_est_s: e.t_s,
                t_truth_s: r.t_s,
            });
        }
    }
    Ok(())
}

/// Paper metrics of one run whose estimate and truth are sampled at the same instants.
///
/// Errors are estimate − truth; truth Euler angles come from `q_wxyz` (ZYX); every angle
/// error is wrapped to (−180°, 180°]. Mean/RMSE are over all samples (transients included,
/// SCENARIO.md §6). Samples with an invalid truth row are skipped; samples with NaN yaw are
/// skipped for heading only. Straight/turn subsets use `yaw_rate_rad_s` (rows without it
/// belong to neither). Bias errors use samples where both sides have a bias.
///
/// # Errors
/// [`EvalError::LengthMismatch`] if the slices differ in length, [`EvalError::TimeMismatch`]
/// if the stamps differ by more than [`SAME_TIME_TOL_S`], [`EvalError::Empty`] if there is no
/// sample or no valid truth row.
pub fn paper_metrics(est: &[EstSample], truth: &[TruthRef]) -> Result<PaperMetrics, EvalError> {
    check_same_time(est, truth)?;
    let mut all = AngleAcc::default();
    let mut straight = AngleAcc::default();
    let mut turn = AngleAcc::default();
    let mut bias = [StatsAccumulator::new(); 3];
    let mut incl = StatsAccumulator::new();
    let (mut n_truth_invalid, mut n_yaw_invalid) = (0usize, 0usize);
    let (mut n_accel, mut n_gnss) = (0usize, 0usize);

    for (e, r) in est.iter().zip(truth) {
        n_accel += usize::from(e.accel_flag);
        n_gnss += usize::from(e.gnss_used);
        if let (Some(be), Some(bt)) = (e.bias_rad_s, r.bias_rad_s) {
            for k in 0..3 {
                bias[k].push((be[k] - bt[k]).to_degrees());
            }
        }
        let (Some(q), Some(eul)) = (r.q_wxyz, r.euler_rad()) else {
            n_truth_invalid += 1;
            continue;
        };
        let err = angle_err(e, eul);
        if err.yaw_deg.is_none() {
            n_yaw_invalid += 1;
        }
        all.push(&err);
        match r.yaw_rate_rad_s {
            Some(w) if w.abs() < STRAIGHT_YAW_RATE_RAD_S => straight.push(&err),
            Some(w) if !w.is_nan() => turn.push(&err),
            _ => {}
        }
        if let Some(d) = crate::geometry::down_in_sensor_from_quat(q) {
            incl.push(crate::geometry::angle_between(e.down_in_sensor(), d).to_degrees());
        }
    }
    if all.n == 0 {
        return Err(EvalError::Empty);
    }
    let n = est.len() as f64;
    Ok(PaperMetrics {
        n_samples: est.len(),
        n_truth_invalid,
        n_yaw_invalid,
        all: all.finish(),
        straight: straight.finish(),
        turn: turn.finish(),
        bias_x_deg_s: bias[0].stats().non_empty(),
        bias_y_deg_s: bias[1].stats().non_empty(),
        bias_z_deg_s: bias[2].stats().non_empty(),
        inclination_deg: incl.stats().non_empty(),
        accel_duty: n_accel as f64 / n,
        gnss_used_fraction: n_gnss as f64 / n,
        yaw_valid_fraction: (all.n - n_yaw_invalid) as f64 / all.n as f64,
    })
}

/// Per-sample errors for plotting (same length and order as the inputs, NaN where a
/// quantity is not available).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PaperErrorSeries {
    /// Time stamps, s.
    pub t_s: Vec<f64>,
    /// Roll error (wrapped), deg.
    pub roll_deg: Vec<f64>,
    /// Pitch error, deg.
    pub pitch_deg: Vec<f64>,
    /// Heading error (wrapped), deg; NaN where the heading estimate is not valid.
    pub yaw_deg: Vec<f64>,
    /// Gyro-bias error per axis, °/s.
    pub bias_deg_s: [Vec<f64>; 3],
}

/// Per-sample errors of a same-time run (see [`paper_metrics`] for the rules).
///
/// # Errors
/// As [`paper_metrics`], except that a run without valid truth rows is not an error.
pub fn paper_error_series(
    est: &[EstSample],
    truth: &[TruthRef],
) -> Result<PaperErrorSeries, EvalError> {
    check_same_time(est, truth)?;
    let mut s = PaperErrorSeries::default();
    for (e, r) in est.iter().zip(truth) {
        s.t_s.push(r.t_s);
        match r.euler_rad() {
            Some(eul) => {
                let err = angle_err(e, eul);
                s.roll_deg.push(err.roll_deg);
                s.pitch_deg.push(err.pitch_deg);
                s.yaw_deg.push(err.yaw_deg.unwrap_or(f64::NAN));
            }
            None => {
                s.roll_deg.push(f64::NAN);
                s.pitch_deg.push(f64::NAN);
                s.yaw_deg.push(f64::NAN);
            }
        }
        for (k, v) in s.bias_deg_s.iter_mut().enumerate() {
            v.push(match (e.bias_rad_s, r.bias_rad_s) {
                (Some(be), Some(bt)) => (be[k] - bt[k]).to_degrees(),
                _ => f64::NAN,
            });
        }
    }
    Ok(s)
}
