//! Baseline A — Lee, Park & Robinovitch (2012), BASELINES.md §1.
//!
//! Linear KF on the down vector `x` in the sensor frame (the third row of `C` as
//! a column), no bias state. Two ways of handling external acceleration:
//!
//! * **A1, model-based** (§1.2): the measurement subtracts the predicted
//!   acceleration `c_a a⁺_{k−1}` and its noise grows with `|a⁺_{k−1}|²`;
//! * **A2, switching** (§1.3): the accelerometer is used only while
//!   `| |y| − g | < ε`, otherwise the update is skipped.
//!
//! The 2012 paper itself could not be read; the structure follows the public
//! code of the same author's 2016 tilt KF and the seed paper's restatement
//! (see BASELINES.md §1.1 for what is confirmed and what is not).

use crate::frames::{roll_pitch_of_down, wrap};
use crate::timing::{Clock, Step};
use crate::{check_period, AttitudeFilter, FilterOptions, Sample};
use cascade_ahrs::{Mat3, ParamError, Vec3};

/// Smallest diagonal element kept in a covariance (numerical floor).
const COV_FLOOR: f64 = 1e-15;

/// How a Lee-type filter handles external acceleration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LeeVariant {
    /// A1 (§1.2): `z = y − c_a a⁺`, `R = Σ_A + (1/3) c_a² |a⁺|² I`.
    ModelBased {
        /// Acceleration-model gain `c_a`, in `[0, 1)`. Default 0.1 (sweep 0.1/0.2/0.5).
        ca: f64,
        /// `true`: `|a⁺|²` (dimensionally consistent, default); `false`: the
        /// unsquared `|a⁺|` of the public 2016 code (units mixed; flagged in §1.1).
        squared_norm: bool,
    },
    /// A2 (§1.3): `z = y`, `R = Σ_A` while `| |y| − g | < ε`, else no update.
    Switching {
        /// Threshold ε on `| |y| − g |`, m/s². Default 0.2 `[U]`.
        threshold_m_s2: f64,
    },
}

/// Parameters of [`Lee2012`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LeeParams {
    /// A1 or A2.
    pub variant: LeeVariant,
    /// Gravity magnitude g, m/s² (`H = g I`).
    pub gravity_m_s2: f64,
    /// Per-sample gyro variance `σ_g²` (`Σ_G = σ_g² I`), (rad/s)².
    pub gyro_var: f64,
    /// Per-sample accelerometer variance `σ_a²` (`Σ_A = σ_a² I`), (m/s²)².
    pub accel_var: f64,
    /// Initial covariance of each component of `x` (`P0 = p0 I`). Default 1e−4.
    pub init_var: f64,
    /// Static gyro calibration `b_cal` subtracted from the gyro, rad/s. Default 0
    /// (the filter has no bias state; report which was used).
    pub gyro_calibration_rad_s: [f64; 3],
}

impl LeeParams {
    /// A1 with `c_a = 0.1`, squared norm, sensor noise from `opts` for period `dt_s`.
    pub fn model_based(dt_s: f64, opts: &FilterOptions) -> Self {
        LeeParams {
            variant: LeeVariant::ModelBased {
                ca: 0.1,
                squared_norm: true,
            },
            gravity_m_s2: opts.gravity_m_s2,
            gyro_var: opts.gyro_var(dt_s),
            accel_var: opts.accel_var(dt_s),
            init_var: 1e-4,
            gyro_calibration_rad_s: [0.0; 3],
        }
    }

    /// A2 with `ε = 0.2 m/s²`, sensor noise from `opts` for period `dt_s`.
    pub fn switching(dt_s: f64, opts: &FilterOptions) -> Self {
        LeeParams {
            variant: LeeVariant::Switching {
                threshold_m_s2: 0.2,
            },
            ..Self::model_based(dt_s, opts)
        }
    }

    fn validate(&self) -> Result<(), ParamError> {
        let pos = |field: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(ParamError {
                    field,
                    value: v,
                    allowed: "a finite value > 0",
                })
            }
        };
        pos("gravity_m_s2", self.gravity_m_s2)?;
        pos("gyro_var", self.gyro_var)?;
        pos("accel_var", self.accel_var)?;
        pos("init_var", self.init_var)?;
        match self.variant {
            LeeVariant::ModelBased { ca, .. } if !(0.0..1.0).contains(&ca) => Err(ParamError {
                field: "ca",
                value: ca,
                allowed: "[0, 1)",
            }),
            LeeVariant::Switching { threshold_m_s2 } => pos("threshold_m_s2", threshold_m_s2),
            _ => Ok(()),
        }
    }
}

/// The tilt KF shared by Lee A1/A2 and the Javed-like attitude filter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct LeeCore {
    /// Posterior down vector `x⁺` (unit).
    pub(crate) x: Vec3<f64>,
    /// Its covariance.
    pub(crate) p: Mat3<f64>,
    /// Posterior acceleration `a⁺ = y − g x⁺`, paper sign, m/s².
    pub(crate) a_prev: Vec3<f64>,
}

impl LeeCore {
    /// `x0 = y0/|y0|`, `P0 = p0 I`, `a⁺_0 = 0`.
    pub(crate) fn new(y0: &Vec3<f64>, init_var: f64) -> Self {
        LeeCore {
            x: y0.normalized(),
            p: Mat3::diag(init_var),
            a_prev: Vec3::zero(),
        }
    }

    /// Prediction with the (calibrated) rate `w` over `dt`:
    /// `Φ = I − Δt[ω×]`, `x⁻ = Φx⁺/|Φx⁺|`, `P⁻ = ΦPΦᵀ − Δt²[x⁺×]Σ_G[x⁺×]`.
    pub(crate) fn predict(&mut self, w: &Vec3<f64>, dt: f64, gyro_var: f64) {
        let phi = Mat3::identity() - w.skew().scale(dt);
        // −[x×]Σ_G[x×] = [x×]Σ_G[x×]ᵀ for Σ_G = σ_g² I
        let q = self.x.skew().congruence(&Mat3::diag(gyro_var * dt * dt));
        self.x = phi.mul_vec(&self.x).normalized();
        self.p = (phi.congruence(&self.p) + q).condition_covariance(COV_FLOOR);
    }

    /// Update with `z` and `R = r I`: `K = gP⁻(g²P⁻ + R)⁻¹`, `x⁺ = x⁻ + K(z − gx⁻)`
    /// normalised, Joseph form for `P⁺`, then `a⁺ = y − g x⁺`. Returns `false`
    /// (state kept) if the innovation covariance is not SPD or the result not finite.
    pub(crate) fn update(&mut self, y: &Vec3<f64>, z: &Vec3<f64>, r: f64, g: f64) -> bool {
        let rm = Mat3::diag(r);
        let sm = self.p.scale(g * g) + rm;
        let Some(sm_inv) = sm.inverse_spd() else {
            return false;
        };
        let k = self.p.scale(g).mul_mat(&sm_inv);
        let e = *z - self.x.scale(g);
        let x = (self.x + k.mul_vec(&e)).normalized();
        let ikh = Mat3::identity() - k.scale(g);
        let p = ikh.congruence(&self.p) + k.congruence(&rm);
        if !x.is_finite() || !p.is_finite() {
            return false;
        }
        self.x = x;
        self.p = p.condition_covariance(COV_FLOOR);
        self.a_prev = *y - self.x.scale(g);
        true
    }

    /// Keep the prior as posterior (no update), refreshing `a⁺ = y − g x⁺`.
    pub(crate) fn no_update(&mut self, y: &Vec3<f64>, g: f64) {
        self.a_prev = *y - self.x.scale(g);
    }
}

/// Lee 2012 tilt KF, variant A1 (`lee2012-model`) or A2 (`lee2012-switching`).
///
/// Roll and pitch only (yaw is NaN), no bias estimate. Input `y = −f`
/// (ALGORITHM.md §1.3); the down vector is valid for any sensor axes.
#[derive(Clone, Debug)]
pub struct Lee2012 {
    name: String,
    params: LeeParams,
    core: Option<LeeCore>,
    clock: Clock,
    last_gyr: Vec3<f64>,
    last_update_used: bool,
}

impl Lee2012 {
    /// A filter with `params`; named `lee2012-model` or `lee2012-switching`.
    /// `dt_s` is only checked (the filter uses the time stamps).
    pub fn new(params: LeeParams, dt_s: f64) -> Result<Self, ParamError> {
        check_period(dt_s)?;
        params.validate()?;
        let name = match params.variant {
            LeeVariant::ModelBased { .. } => "lee2012-model",
            LeeVariant::Switching { .. } => "lee2012-switching",
        };
        Ok(Lee2012 {
            name: name.to_owned(),
            params,
            core: None,
            clock: Clock::default(),
            last_gyr: Vec3::zero(),
            last_update_used: false,
        })
    }

    /// Rename (e.g. for a `c_a` sweep).
    pub fn with_name(mut self, name: &str) -> Self {
        name.clone_into(&mut self.name);
        self
    }

    /// The parameters in use.
    pub fn params(&self) -> &LeeParams {
        &self.params
    }

    /// Whether the last sample's accelerometer was used in an update
    /// (A2: false while the threshold is exceeded).
    pub fn last_update_used(&self) -> bool {
        self.last_update_used
    }

    /// Posterior external acceleration `a⁺ = y − g x⁺` (paper sign), m/s².
    pub fn accel_ext_m_s2(&self) -> [f64; 3] {
        self.core.map_or([0.0; 3], |c| c.a_prev.0)
    }

    /// Covariance of `x` (row-major).
    pub fn covariance(&self) -> [[f64; 3]; 3] {
        self.core.map_or([[0.0; 3]; 3], |c| c.p.0)
    }
}

impl AttitudeFilter for Lee2012 {
    fn name(&self) -> &str {
        &self.name
    }

    fn update(&mut self, s: &Sample) {
        let step = self.clock.advance(s);
        let y = -Vec3(s.acc_m_s2);
        let prm = self.params;
        let g = prm.gravity_m_s2;
        match (step, self.core.as_mut()) {
            (Step::Skip, _) => return,
            (Step::First, _) | (Step::Dt(_), None) => {
                self.core = Some(LeeCore::new(&y, prm.init_var));
                self.last_update_used = true;
            }
            (Step::Dt(dt), Some(core)) => {
                // ω = ω_G,k−1 − b_cal
                let w = self.last_gyr - Vec3(prm.gyro_calibration_rad_s);
                core.predict(&w, dt, prm.gyro_var);
                self.last_update_used = match prm.variant {
                    LeeVariant::ModelBased { ca, squared_norm } => {
                        let z = y - core.a_prev.scale(ca);
                        let an = core.a_prev.norm();
                        let an = if squared_norm { an * an } else { an };
                        let r = prm.accel_var + ca * ca * an / 3.0;
                        let ok = core.update(&y, &z, r, g);
                        if !ok {
                            core.no_update(&y, g);
                        }
                        ok
                    }
                    LeeVariant::Switching { threshold_m_s2 } => {
                        if (y.norm() - g).abs() < threshold_m_s2 {
                            let ok = core.update(&y, &y, prm.accel_var, g);
                            if !ok {
                                core.no_update(&y, g);
                            }
                            ok
                        } else {
                            core.no_update(&y, g);
                            false
                        }
                    }
                };
            }
        }
        self.last_gyr = Vec3(s.gyr_rad_s);
    }

    fn down_sensor(&self) -> [f64; 3] {
        self.core.map_or([0.0, 0.0, 1.0], |c| c.x.0)
    }

    fn roll_pitch_yaw_rad(&self) -> [f64; 3] {
        let (r, p) = roll_pitch_of_down(&self.down_sensor());
        [wrap(r), p, f64::NAN]
    }

    fn gyro_bias_rad_s(&self) -> Option<[f64; 3]> {
        None
    }
}
