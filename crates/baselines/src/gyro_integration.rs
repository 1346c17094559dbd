//! Baseline D — gyro integration (BASELINES.md §4; the curves of the seed's
//! figures 4–6 and 16–18).
//!
//! `C_k = C_{k−1} Exp(Δt (ω_G,k−1 − b))`, kept as a unit quaternion (the
//! normalisation is the re-orthonormalisation). The start attitude is the tilt of
//! the first accelerometer sample with the initial heading of the options, or an
//! attitude set by the caller ([`GyroIntegration::set_attitude_quat`], e.g. the truth).
//!
//! Variants: raw (`b = 0`), corrected by a bias fed per sample
//! ([`GyroIntegration::set_bias`]), or corrected by the bias of an internal
//! cascade estimator fed the same samples.

use crate::frames::{
    down_from_quat_ned, down_of_specific_force, quat_exp, quat_mul, quat_ned_from_down_yaw,
    quat_normalize, rpy_from_quat_ned,
};
use crate::timing::{Clock, Step};
use crate::{cascade_params, AttitudeFilter, FilterOptions, Sample};
use cascade_ahrs::{Estimator, Mode, ParamError};

/// Where the bias subtracted from the gyro comes from.
#[derive(Clone, Debug)]
enum BiasSource {
    /// None: raw integration.
    Raw,
    /// The value last given to `set_bias`.
    External,
    /// An internal cascade's `b̂_k`, updated with each sample before integrating.
    Cascade(Box<Estimator<f64>>),
}

/// Strapdown gyro integration: `gyro-raw`, `gyro-corrected` or `gyro-corrected-cascade`.
#[derive(Clone, Debug)]
pub struct GyroIntegration {
    name: String,
    source: BiasSource,
    bias: [f64; 3],
    q_ned: [f64; 4],
    attitude_set: bool,
    initial_yaw_rad: f64,
    clock: Clock,
    last_gyr: [f64; 3],
}

impl GyroIntegration {
    fn build(name: &str, source: BiasSource, opts: &FilterOptions) -> Self {
        GyroIntegration {
            name: name.to_owned(),
            source,
            bias: [0.0; 3],
            q_ned: [1.0, 0.0, 0.0, 0.0],
            attitude_set: false,
            initial_yaw_rad: opts.initial_yaw_rad,
            clock: Clock::default(),
            last_gyr: [0.0; 3],
        }
    }

    /// Raw (uncorrected) gyro integration, `gyro-raw`.
    pub fn raw(opts: &FilterOptions) -> Self {
        Self::build("gyro-raw", BiasSource::Raw, opts)
    }

    /// Integration of the gyro minus a bias the caller sets with
    /// [`GyroIntegration::set_bias`] (before each sample, or once for a fixed
    /// value), `gyro-corrected`.
    pub fn corrected(initial_bias_rad_s: [f64; 3], opts: &FilterOptions) -> Self {
        let mut g = Self::build("gyro-corrected", BiasSource::External, opts);
        g.bias = initial_bias_rad_s;
        g
    }

    /// Integration of the gyro minus the bias of an internal cascade
    /// (Recommended mode, options applied), `gyro-corrected-cascade`.
    pub fn corrected_by_cascade(dt_s: f64, opts: &FilterOptions) -> Result<Self, ParamError> {
        let est = Estimator::new(cascade_params(Mode::Recommended, opts), dt_s)?;
        Ok(Self::build(
            "gyro-corrected-cascade",
            BiasSource::Cascade(Box::new(est)),
            opts,
        ))
    }

    /// Rename.
    pub fn with_name(mut self, name: &str) -> Self {
        name.clone_into(&mut self.name);
        self
    }

    /// Bias (rad/s) subtracted from the coming samples (external source only;
    /// ignored for the raw and cascade variants and for non-finite values).
    pub fn set_bias(&mut self, bias_rad_s: [f64; 3]) {
        if matches!(self.source, BiasSource::External) && bias_rad_s.iter().all(|v| v.is_finite()) {
            self.bias = bias_rad_s;
        }
    }

    /// Set the attitude (sensor→NED Hamilton quaternion `[w, x, y, z]`), e.g. the
    /// true initial attitude before the first sample. Integration continues from it.
    pub fn set_attitude_quat(&mut self, q_ned: [f64; 4]) {
        if q_ned.iter().all(|v| v.is_finite()) {
            self.q_ned = quat_normalize(&q_ned);
            self.attitude_set = true;
        }
    }

    /// The attitude, sensor→NED quaternion `[w, x, y, z]`.
    pub fn quaternion(&self) -> [f64; 4] {
        self.q_ned
    }
}

impl AttitudeFilter for GyroIntegration {
    fn name(&self) -> &str {
        &self.name
    }

    fn update(&mut self, s: &Sample) {
        if let BiasSource::Cascade(est) = &mut self.source {
            let _ = est.update_imu(s.t_s, s.gyr_rad_s, s.acc_m_s2);
            self.bias = est.gyro_bias_rad_s();
        }
        match self.clock.advance(s) {
            Step::Skip => return,
            Step::First => {
                if !self.attitude_set {
                    if let Some(d) = down_of_specific_force(&s.acc_m_s2) {
                        self.q_ned = quat_ned_from_down_yaw(&d, self.initial_yaw_rad);
                    }
                }
            }
            Step::Dt(dt) => {
                let phi = [0, 1, 2].map(|i| (self.last_gyr[i] - self.bias[i]) * dt);
                self.q_ned = quat_normalize(&quat_mul(&self.q_ned, &quat_exp(&phi)));
            }
        }
        self.last_gyr = s.gyr_rad_s;
    }

    fn down_sensor(&self) -> [f64; 3] {
        down_from_quat_ned(&self.q_ned)
    }

    fn roll_pitch_yaw_rad(&self) -> [f64; 3] {
        rpy_from_quat_ned(&self.q_ned)
    }

    fn gyro_bias_rad_s(&self) -> Option<[f64; 3]> {
        match self.source {
            BiasSource::Raw => None,
            _ => Some(self.bias),
        }
    }
}
