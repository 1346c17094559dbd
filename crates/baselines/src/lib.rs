//! # cascade-ahrs-baselines
//!
//! The comparison filters of the project, behind one trait ([`AttitudeFilter`]),
//! so that the evaluation feeds every filter the same sensor stream and reads the
//! same outputs:
//!
//! * the project's own estimator ([`Cascade`], Recommended and Paper modes);
//! * the baselines of `docs/paper/BASELINES.md`, implemented here:
//!   Lee 2012 model-based (A1) and switching (A2) ([`Lee2012`]), the
//!   **reconstructed** Javed-like cascade ([`JavedLike`]), the DCM-IMU filter of
//!   Hyyti & Visala 2015 ([`DcmImu`]), raw and bias-corrected gyro integration
//!   ([`GyroIntegration`]) and the gyro + magnetometer heading KF of the seed's
//!   Table 4 ([`MagHeadingKf`]);
//! * peers from crates.io, adapted to the project's conventions ([`peers`]):
//!   VQF (`vqf-rs`), Fusion (`fusion-ahrs`), Madgwick and Mahony (`ahrs`) and
//!   DCM-IMU (`dcmimu`);
//! * the heavy alternative: the 15-state INS/GNSS error-state Kalman filter of
//!   `fusion-nav` ([`ins`]), fed GNSS velocity (`ins-gnss`) and also position
//!   (`ins-gnss-pos`).
//!
//! [`all_filters`] builds all of them with defaults for a sample period.
//!
//! ## Conventions
//!
//! Inputs ([`Sample`]) are those of the core estimator: gyro in rad/s and
//! accelerometer **specific force** in m/s² in the sensor frame (FRD for the
//! angle outputs; a level unit at rest reads `[0, 0, −g]`), magnetometer in any
//! unit in the same axes, GNSS velocity in NED, m/s. Outputs: the unit down
//! (gravity) direction in the sensor frame, ZYX roll/pitch/yaw in rad of
//! `C = Rz(ψ) Ry(θ) Rx(φ)` (sensor → NED), gyro bias in rad/s. The down vector is
//! meaningful for any sensor axes; roll/pitch/yaw assume FRD axes.
//!
//! The baselines implemented here propagate with the gyro of the previous sample
//! over the step to the current one (forward Euler, as the paper's `t−1`
//! indices); the peers use the current sample's gyro, as their crates do.
//!
//! ## Example
//!
//! ```
//! use cascade_ahrs_baselines::{all_filters, FilterOptions, Sample};
//! let dt = 0.01;
//! let mut filters = all_filters(dt, &FilterOptions::default()).expect("valid period");
//! for k in 0..100 {
//!     let s = Sample::new(k as f64 * dt, [0.0; 3], [0.0, 0.0, -9.80665]);
//!     for f in filters.iter_mut() {
//!         f.update(&s);
//!     }
//! }
//! for f in &filters {
//!     let d = f.down_sensor();
//!     assert!((d[2] - 1.0).abs() < 1e-3, "{}: {:?}", f.name(), d);
//! }
//! ```
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod cascade;
pub mod dcm_imu;
pub mod frames;
pub mod gyro_integration;
pub mod ins;
pub mod javed;
pub mod lee;
pub mod mag_heading;
pub mod peers;
mod timing;

pub use cascade::Cascade;
pub use cascade_ahrs::ParamError;
pub use dcm_imu::{DcmImu, DcmImuParams};
pub use gyro_integration::GyroIntegration;
pub use ins::{InsAiding, InsGnssPeer, InsHeadingInit};
pub use javed::{JavedLike, JavedParams};
pub use lee::{Lee2012, LeeParams, LeeVariant};
pub use mag_heading::MagHeadingKf;
pub use peers::{DcmImuCrate, FusionPeer, MadgwickPeer, MahonyPeer, VqfPeer};

use cascade_ahrs::params::STANDARD_GRAVITY_M_S2;
use cascade_ahrs::Mode;

/// One IMU sample, in the conventions of the core estimator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Time, s (strictly increasing).
    pub t_s: f64,
    /// Raw gyro, rad/s, sensor axes.
    pub gyr_rad_s: [f64; 3],
    /// Accelerometer specific force, m/s², sensor axes (level FRD at rest: `[0, 0, −g]`).
    pub acc_m_s2: [f64; 3],
    /// Magnetometer, any unit (normalised by the filters), sensor axes; `None` if absent.
    pub mag: Option<[f64; 3]>,
}

impl Sample {
    /// A sample without magnetometer.
    pub fn new(t_s: f64, gyr_rad_s: [f64; 3], acc_m_s2: [f64; 3]) -> Self {
        Sample {
            t_s,
            gyr_rad_s,
            acc_m_s2,
            mag: None,
        }
    }

    /// The same sample with a magnetometer reading.
    pub fn with_mag(mut self, mag: [f64; 3]) -> Self {
        self.mag = Some(mag);
        self
    }
}

/// A roll/pitch(/heading) estimator fed one IMU sample at a time.
///
/// Every implementation skips (leaves its state untouched on) a sample with a
/// non-finite value, an all-zero accelerometer or a time not after the previous
/// sample.
pub trait AttitudeFilter: Send {
    /// Short machine-friendly name, e.g. `"lee2012-model"`, `"madgwick"`.
    fn name(&self) -> &str;
    /// Feed one IMU sample.
    fn update(&mut self, s: &Sample);
    /// Feed one GNSS NED velocity fix (m/s) at `t_s` (s), after the IMU sample at
    /// or after the fix time. Ignored by filters without GNSS.
    fn update_gnss(&mut self, t_s: f64, vel_ned_m_s: [f64; 3]) {
        let _ = (t_s, vel_ned_m_s);
    }
    /// Feed the position of the same GNSS fix, WGS-84 `[latitude deg, longitude deg,
    /// altitude m]`, right after [`update_gnss`](Self::update_gnss) for that fix. Ignored by
    /// filters without GNSS position.
    fn update_gnss_position(&mut self, t_s: f64, lat_lon_alt: [f64; 3]) {
        let _ = (t_s, lat_lon_alt);
    }
    /// For a filter with its own absolute heading reference (GNSS) that reports its yaw as
    /// NaN until it has one: whether it has one yet. `None` (the default) for the other
    /// filters, whose yaw is relative to the start heading they were given.
    fn heading_established(&self) -> Option<bool> {
        None
    }
    /// Unit down (gravity) direction in the sensor frame.
    fn down_sensor(&self) -> [f64; 3];
    /// ZYX `[roll, pitch, yaw]`, rad, yaw in (−π, π]; yaw is NaN if the filter has none.
    fn roll_pitch_yaw_rad(&self) -> [f64; 3];
    /// Gyro bias estimate, rad/s, for the filters that estimate one.
    fn gyro_bias_rad_s(&self) -> Option<[f64; 3]>;
}

/// Options shared by the filters built by [`all_filters`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FilterOptions {
    /// Use the magnetometer where a filter can (peers in 9-D mode, Javed-like
    /// heading, and the gyro + magnetometer heading KF, which is built only then).
    /// Default false.
    pub use_magnetometer: bool,
    /// Gravity magnitude of the data, m/s². Default 9.80665. Overrides the
    /// value in both cascade modes (the paper's 9.8 included).
    pub gravity_m_s2: f64,
    /// Magnetic declination D, rad, east positive, added to magnetic headings.
    /// Default +4.5° (SCENARIO.md §5.3).
    pub declination_rad: f64,
    /// Heading (rad) given to filters without an absolute heading reference at
    /// start (gyro-only headings). Default 0.
    pub initial_yaw_rad: f64,
    /// Gyro white-noise density, rad/s/√Hz. Default 0.01 °/s/√Hz (consumer MEMS).
    pub gyro_noise_density_rad_s_sqrt_hz: f64,
    /// Accelerometer white-noise density, m/s²/√Hz. Default 300 µg/√Hz.
    pub accel_noise_density_m_s2_sqrt_hz: f64,
    /// Magnetometer white noise per sample relative to the field norm. Default
    /// 0.005 (SCENARIO.md §5.3).
    pub mag_noise_relative: f64,
    /// GNSS velocity noise σ (N, E, D), m/s, for the filters that weigh fixes by it (the
    /// INS). Default `[0.05, 0.05, 0.10]` (the simulator's receiver, SCENARIO.md §5.2; 0.05 is
    /// also the cascade's default horizontal σ).
    pub gnss_vel_sigma_m_s: [f64; 3],
    /// GNSS position noise σ (N, E, D), m (the INS with position). Default `[1.5, 1.5, 3.0]`
    /// (the simulator's receiver).
    pub gnss_pos_sigma_m: [f64; 3],
    /// The cascade's unestimated accelerometer bias 1σ, m/s² (`accel_bias_sigma_m_s2`),
    /// where the sensor states it; `None` keeps the mode's default.
    pub accel_bias_sigma_m_s2: Option<f64>,
}

impl Default for FilterOptions {
    fn default() -> Self {
        FilterOptions {
            use_magnetometer: false,
            gravity_m_s2: STANDARD_GRAVITY_M_S2,
            declination_rad: 4.5f64.to_radians(),
            initial_yaw_rad: 0.0,
            gyro_noise_density_rad_s_sqrt_hz: 0.01f64.to_radians(),
            accel_noise_density_m_s2_sqrt_hz: 300e-6 * STANDARD_GRAVITY_M_S2,
            mag_noise_relative: 0.005,
            gnss_vel_sigma_m_s: [0.05, 0.05, 0.10],
            gnss_pos_sigma_m: [1.5, 1.5, 3.0],
            accel_bias_sigma_m_s2: None,
        }
    }
}

impl FilterOptions {
    /// Per-sample gyro variance `σ_g² = N_g²/Δt`, (rad/s)².
    pub fn gyro_var(&self, dt_s: f64) -> f64 {
        self.gyro_noise_density_rad_s_sqrt_hz.powi(2) / dt_s
    }
    /// Per-sample accelerometer variance `σ_a² = N_a²/Δt`, (m/s²)².
    pub fn accel_var(&self, dt_s: f64) -> f64 {
        self.accel_noise_density_m_s2_sqrt_hz.powi(2) / dt_s
    }
}

/// Check a nominal sample period: finite, in (0, 1] s.
pub fn check_period(dt_s: f64) -> Result<(), ParamError> {
    if dt_s.is_finite() && dt_s > 0.0 && dt_s <= 1.0 {
        Ok(())
    } else {
        Err(ParamError {
            field: "sample_period_s",
            value: dt_s,
            allowed: "(0, 1] s",
        })
    }
}

/// Every baseline and peer with defaults for the nominal sample period `dt_s` (s).
///
/// Order and names: `cascade-recommended`, `cascade-paper`, `lee2012-model`,
/// `lee2012-switching`, `javed-like-reconstruction`, `dcm-imu-hyyti2015`,
/// `gyro-raw`, `gyro-corrected-cascade`, `gyro-mag-heading-kf` (only with
/// [`FilterOptions::use_magnetometer`]), `vqf`, `fusion`, `madgwick`, `mahony`,
/// `dcmimu-crate`, `ins-gnss`, `ins-gnss-pos`. Fails only for an invalid period or options
/// (for the INS: gravity outside 9.7–9.9 m/s² or a noise density that is not positive).
pub fn all_filters(
    dt_s: f64,
    opts: &FilterOptions,
) -> Result<Vec<Box<dyn AttitudeFilter>>, ParamError> {
    check_period(dt_s)?;
    let mut v: Vec<Box<dyn AttitudeFilter>> = vec![
        Box::new(Cascade::new(Mode::Recommended, dt_s, opts)?),
        Box::new(Cascade::new(Mode::Paper, dt_s, opts)?),
        Box::new(Lee2012::new(LeeParams::model_based(dt_s, opts), dt_s)?),
        Box::new(Lee2012::new(LeeParams::switching(dt_s, opts), dt_s)?),
        Box::new(JavedLike::new(JavedParams::new(dt_s, opts), dt_s)?),
        Box::new(DcmImu::new(
            DcmImuParams::with_gravity(opts.gravity_m_s2),
            dt_s,
        )?),
        Box::new(GyroIntegration::raw(opts)),
        Box::new(GyroIntegration::corrected_by_cascade(dt_s, opts)?),
    ];
    if opts.use_magnetometer {
        v.push(Box::new(MagHeadingKf::with_cascade_tilt(dt_s, opts)?));
    }
    v.push(Box::new(VqfPeer::new(dt_s, opts)));
    v.push(Box::new(FusionPeer::new(dt_s, opts)));
    v.push(Box::new(MadgwickPeer::new(dt_s, opts)));
    v.push(Box::new(MahonyPeer::new(dt_s, opts)));
    v.push(Box::new(DcmImuCrate::new(dt_s, opts)));
    v.push(Box::new(InsGnssPeer::new(InsAiding::Velocity, dt_s, opts)?));
    v.push(Box::new(InsGnssPeer::new(
        InsAiding::VelocityPosition,
        dt_s,
        opts,
    )?));
    Ok(v)
}

/// The cascade parameters of a mode with the data options applied (gravity, noise densities).
pub fn cascade_params(mode: Mode, opts: &FilterOptions) -> cascade_ahrs::Params {
    let base = cascade_ahrs::Params::for_mode(mode);
    cascade_ahrs::Params {
        gravity_m_s2: opts.gravity_m_s2,
        gyro_noise_density_rad_s_sqrt_hz: opts.gyro_noise_density_rad_s_sqrt_hz,
        accel_noise_density_m_s2_sqrt_hz: opts.accel_noise_density_m_s2_sqrt_hz,
        // Paper mode reports its covariance alone
        accel_bias_sigma_m_s2: match mode {
            Mode::Recommended => opts
                .accel_bias_sigma_m_s2
                .unwrap_or(base.accel_bias_sigma_m_s2),
            Mode::Paper => base.accel_bias_sigma_m_s2,
        },
        ..base
    }
}
