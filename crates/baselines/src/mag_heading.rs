//! The gyro + magnetometer heading KF (seed Table 4's comparator, BASELINES.md §2.2
//! item 4), and the heading stage it shares with the Javed-like reconstruction.
//!
//! One state ψ. Prediction as ALGORITHM.md §6.1 (eq. 46) with the bias-corrected
//! gyro and the previous step's roll/pitch; measurement the tilt-compensated
//! magnetic heading plus the declination D, `R = (σ_m/|m_h|)²`, innovation
//! wrapped, no speed gate, no yaw-rate weighting.

use crate::frames::{down_of_roll_pitch, magnetic_heading, magnetic_horizontal_fraction, wrap};
use crate::timing::{usable_mag, Clock, Step};
use crate::{cascade_params, check_period, AttitudeFilter, FilterOptions, Sample};
use cascade_ahrs::{Estimator, Mode, ParamError};

/// `|cos θ|` is kept at least this large in eq. 46 (gimbal lock).
const MIN_COS_PITCH: f64 = 1e-3;
/// Below this horizontal fraction of the field the heading is not observable.
const MIN_HORIZONTAL_FRACTION: f64 = 0.05;

/// The heading filter proper (no tilt source).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct MagHeadingCore {
    /// Heading ψ, rad, (−π, π].
    pub(crate) yaw: f64,
    /// Its variance, rad².
    pub(crate) var: f64,
    /// A magnetometer heading has initialised ψ.
    pub(crate) initialised: bool,
    /// Declination D, rad, east positive.
    declination: f64,
    /// Magnetometer noise relative to the field norm, per sample.
    mag_sigma_rel: f64,
    /// Gyro PSD `N_g²`, (rad/s)²/Hz.
    gyro_psd: f64,
}

impl MagHeadingCore {
    /// Heading `yaw0` with variance π² until the first magnetometer heading.
    pub(crate) fn new(yaw0: f64, declination: f64, mag_sigma_rel: f64, gyro_psd: f64) -> Self {
        MagHeadingCore {
            yaw: wrap(yaw0),
            var: core::f64::consts::PI.powi(2),
            initialised: false,
            declination,
            mag_sigma_rel,
            gyro_psd,
        }
    }

    /// Eq. 45–46: `ψ⁻ = ψ + Δt (ω_y sin φ + ω_z cos φ)/cos θ`, with
    /// `Q = (N_g² Δt + Δt² P_b,zz)/cos²θ` (ALGORITHM.md §6.1).
    pub(crate) fn predict(&mut self, w_hat: &[f64; 3], roll: f64, pitch: f64, dt: f64, pbzz: f64) {
        let (sf, cf) = roll.sin_cos();
        let mut ct = pitch.cos();
        if ct.abs() < MIN_COS_PITCH {
            ct = MIN_COS_PITCH.copysign(ct);
        }
        let rate = (w_hat[1] * sf + w_hat[2] * cf) / ct;
        let q = (self.gyro_psd * dt + dt * dt * pbzz.max(0.0)) / (ct * ct);
        self.yaw = wrap(self.yaw + dt * rate);
        self.var = (self.var + q).min(core::f64::consts::PI.powi(2));
    }

    /// Correction with a magnetometer reading (sensor axes, any unit) and the
    /// current roll/pitch. Returns whether it was used.
    pub(crate) fn correct(&mut self, mag: &[f64; 3], roll: f64, pitch: f64) -> bool {
        let h = magnetic_horizontal_fraction(mag, roll, pitch);
        if h.is_nan() || h <= MIN_HORIZONTAL_FRACTION {
            return false;
        }
        let psi_mag = wrap(magnetic_heading(mag, roll, pitch) + self.declination);
        let sigma = self.mag_sigma_rel / h; // σ_ψm ≈ σ_m/|m_h|
        let r = sigma * sigma;
        if !self.initialised {
            self.yaw = psi_mag;
            self.var = r;
            self.initialised = true;
            return true;
        }
        let nu = wrap(psi_mag - self.yaw);
        let k = self.var / (self.var + r);
        self.yaw = wrap(self.yaw + k * nu);
        self.var *= 1.0 - k;
        true
    }
}

/// Where [`MagHeadingKf`] takes roll, pitch and the gyro bias from.
#[derive(Clone, Debug)]
enum TiltSource {
    /// Given by the caller with `set_roll_pitch` / `set_gyro_bias` before each sample.
    External,
    /// An internal cascade estimator fed the same samples.
    Cascade(Box<Estimator<f64>>),
}

/// Gyro + magnetometer heading KF (`gyro-mag-heading-kf`), Table 4's comparator.
///
/// Roll/pitch and the gyro bias come from a tilt source: either set per sample
/// by the caller ([`MagHeadingKf::external`], then [`MagHeadingKf::set_roll_pitch`]
/// and [`MagHeadingKf::set_gyro_bias`] before each [`AttitudeFilter::update`], e.g.
/// with the truth or the cascade's values), or an internal cascade in
/// Recommended mode ([`MagHeadingKf::with_cascade_tilt`]). Roll/pitch/down are
/// those of the tilt source. Until the first magnetometer sample, ψ is the gyro
/// integration from the initial heading.
#[derive(Clone, Debug)]
pub struct MagHeadingKf {
    name: String,
    core: MagHeadingCore,
    source: TiltSource,
    clock: Clock,
    last_gyr: [f64; 3],
    roll_pitch: (f64, f64),
    prev_roll_pitch: (f64, f64),
    bias: [f64; 3],
    bias_var_z: f64,
}

impl MagHeadingKf {
    fn build(source: TiltSource, dt_s: f64, opts: &FilterOptions) -> Self {
        let _ = dt_s;
        MagHeadingKf {
            name: "gyro-mag-heading-kf".to_owned(),
            core: MagHeadingCore::new(
                opts.initial_yaw_rad,
                opts.declination_rad,
                opts.mag_noise_relative,
                opts.gyro_noise_density_rad_s_sqrt_hz.powi(2),
            ),
            source,
            clock: Clock::default(),
            last_gyr: [0.0; 3],
            roll_pitch: (0.0, 0.0),
            prev_roll_pitch: (0.0, 0.0),
            bias: [0.0; 3],
            bias_var_z: 0.0,
        }
    }

    /// Roll/pitch and bias given by the caller per sample.
    pub fn external(dt_s: f64, opts: &FilterOptions) -> Result<Self, ParamError> {
        check_period(dt_s)?;
        Ok(Self::build(TiltSource::External, dt_s, opts))
    }

    /// Roll/pitch and bias from an internal cascade (Recommended mode, options applied).
    pub fn with_cascade_tilt(dt_s: f64, opts: &FilterOptions) -> Result<Self, ParamError> {
        let est = Estimator::new(cascade_params(Mode::Recommended, opts), dt_s)?;
        Ok(Self::build(TiltSource::Cascade(Box::new(est)), dt_s, opts))
    }

    /// Rename.
    pub fn with_name(mut self, name: &str) -> Self {
        name.clone_into(&mut self.name);
        self
    }

    /// Roll and pitch (rad) of the coming sample (external source only; ignored otherwise).
    pub fn set_roll_pitch(&mut self, roll_rad: f64, pitch_rad: f64) {
        if matches!(self.source, TiltSource::External)
            && roll_rad.is_finite()
            && pitch_rad.is_finite()
        {
            self.roll_pitch = (roll_rad, pitch_rad);
        }
    }

    /// Gyro bias (rad/s) and the variance of its z component ((rad/s)², for the
    /// process noise) of the coming sample (external source only).
    pub fn set_gyro_bias(&mut self, bias_rad_s: [f64; 3], var_z: f64) {
        if matches!(self.source, TiltSource::External) && bias_rad_s.iter().all(|v| v.is_finite()) {
            self.bias = bias_rad_s;
            self.bias_var_z = if var_z.is_finite() {
                var_z.max(0.0)
            } else {
                0.0
            };
        }
    }

    /// Heading 1σ, rad.
    pub fn yaw_sigma_rad(&self) -> f64 {
        self.core.var.max(0.0).sqrt()
    }

    /// A magnetometer heading has initialised ψ.
    pub fn heading_initialised(&self) -> bool {
        self.core.initialised
    }
}

impl AttitudeFilter for MagHeadingKf {
    fn name(&self) -> &str {
        &self.name
    }

    fn update(&mut self, s: &Sample) {
        if let TiltSource::Cascade(est) = &mut self.source {
            let _ = est.update_imu(s.t_s, s.gyr_rad_s, s.acc_m_s2);
        }
        let step = self.clock.advance(s);
        if step == Step::Skip {
            return;
        }
        if let TiltSource::Cascade(est) = &self.source {
            self.roll_pitch = (est.roll_rad(), est.pitch_rad());
            self.bias = est.gyro_bias_rad_s();
            self.bias_var_z = est.gyro_bias_covariance()[2][2];
        }
        if let Step::Dt(dt) = step {
            let w = [0, 1, 2].map(|i| self.last_gyr[i] - self.bias[i]);
            let (r0, p0) = self.prev_roll_pitch;
            self.core.predict(&w, r0, p0, dt, self.bias_var_z);
        }
        let (roll, pitch) = self.roll_pitch;
        if let Some(m) = usable_mag(s, true) {
            self.core.correct(&m, roll, pitch);
        }
        self.prev_roll_pitch = self.roll_pitch;
        self.last_gyr = s.gyr_rad_s;
    }

    fn down_sensor(&self) -> [f64; 3] {
        match &self.source {
            TiltSource::Cascade(est) => est.down_sensor(),
            TiltSource::External => {
                let (r, p) = self.roll_pitch;
                down_of_roll_pitch(r, p)
            }
        }
    }

    fn roll_pitch_yaw_rad(&self) -> [f64; 3] {
        let (r, p) = self.roll_pitch;
        [r, p, self.core.yaw]
    }

    fn gyro_bias_rad_s(&self) -> Option<[f64; 3]> {
        Some(self.bias)
    }
}
