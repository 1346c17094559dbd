//! The project's own estimator behind [`AttitudeFilter`].

use crate::{cascade_params, AttitudeFilter, FilterOptions, Sample};
use cascade_ahrs::{Estimator, Mode, ParamError, Params};

/// The three-filter cascade of the core crate (`cascade_ahrs::Estimator<f64>`).
///
/// Names: `cascade-recommended`, `cascade-paper`, or the one given to
/// [`Cascade::with_params`]. GNSS fixes go to `Estimator::update_gnss`; the
/// magnetometer is not used.
#[derive(Clone, Debug)]
pub struct Cascade {
    name: String,
    /// The estimator (public: read its flags, sigmas, internals).
    pub est: Estimator<f64>,
}

impl Cascade {
    /// The estimator in `mode` with the data options (gravity, noise densities) applied.
    pub fn new(mode: Mode, dt_s: f64, opts: &FilterOptions) -> Result<Self, ParamError> {
        Self::with_params(
            format!("cascade-{}", mode.name()),
            cascade_params(mode, opts),
            dt_s,
        )
    }

    /// The estimator with explicit parameters, under `name`.
    pub fn with_params(name: String, params: Params, dt_s: f64) -> Result<Self, ParamError> {
        Ok(Cascade {
            name,
            est: Estimator::new(params, dt_s)?,
        })
    }
}

impl AttitudeFilter for Cascade {
    fn name(&self) -> &str {
        &self.name
    }
    fn update(&mut self, s: &Sample) {
        // Never fails: bad samples are skipped and flagged by the estimator.
        let _flags = self.est.update_imu(s.t_s, s.gyr_rad_s, s.acc_m_s2);
    }
    fn update_gnss(&mut self, t_s: f64, vel_ned_m_s: [f64; 3]) {
        let _outcome = self.est.update_gnss(t_s, vel_ned_m_s);
    }
    fn down_sensor(&self) -> [f64; 3] {
        self.est.down_sensor()
    }
    fn roll_pitch_yaw_rad(&self) -> [f64; 3] {
        [
            self.est.roll_rad(),
            self.est.pitch_rad(),
            self.est.yaw_rad(),
        ]
    }
    fn gyro_bias_rad_s(&self) -> Option<[f64; 3]> {
        Some(self.est.gyro_bias_rad_s())
    }
}
