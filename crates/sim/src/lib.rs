//! Seeded, deterministic simulator of the cascade-ahrs scenarios (SCENARIO.md).
//!
//! # Purpose
//!
//! Generates IMU (gyro, accelerometer, magnetometer), GNSS (velocity, position) and exact truth
//! for the paper's scenario S2, its coordinated-turn variant S1 and a vehicle-like scenario,
//! with the sensor error profiles of SCENARIO.md §5, and writes them in the recording layout
//! of `shared/data/README.md`.
//!
//! Beyond SCENARIO.md (issues 10 and 16), see [`Scenario`] for the details of each:
//!
//! | name | what | length |
//! |---|---|---|
//! | `ship` | wave motion (roll/pitch multi-sine, heave, surge/sway), 0.5–1.5 m/s, wandering heading, per-seed turn-on bias 0.3–0.5 °/s | 1800 s, 100 Hz |
//! | `road` | car 5–25 m/s with stops, ±3–5° grades, corners up to 4 m/s², 10–40 Hz vibration | 600 s, 100 Hz |
//! | `aerobatic` | aircraft at 20 m/s along its body x axis: banked turns, two loops, dives to pitch −75° (one with a half roll there), an axial roll, a climb to +60° | 240 s, 100 Hz |
//! | `shock` | rest, 0.5 s of saturated samples at 20 s, rest at the same attitude | 60 s |
//! | `gap-turn` | rest, 20 s logging gap (20–40 s) turning to roll 60°, pitch −30°, rest | 80 s |
//! | `spin-start` | starts spinning at 2 rev/s, at rest from 5.25 s | 60 s |
//! | `tumble` | full turns about x, y, z and combined axes through pitch ±90°, up to 360 °/s | 60 s |
//!
//! The fault scenarios (the last four) have no GNSS by default and a fault window
//! ([`Scenario::fault`], `fault` in `meta.json`) from whose end recovery is measured.
//!
//! Options on [`SimConfig`] for every scenario:
//!
//! * `gyro_range_rad_s`, `accel_range_m_s2`: sensor saturation, outputs clipped at ±range
//!   (defaults 2000 °/s and 16 g, [`DEFAULT_GYRO_RANGE_DPS`], [`DEFAULT_ACCEL_RANGE_G`]).
//! * `crab_deg`: on the air scenarios (S1, S2) a constant wind of speed
//!   `20 m/s · sin(crab)` blowing towards heading₀ + 90°, so the GNSS (ground) velocity
//!   is the air velocity along the heading plus the wind and the course differs from the
//!   heading by up to `crab_deg`; the truth heading is the body heading. On the other
//!   scenarios a mount yaw: the IMU (sensor frame) is rotated by `crab_deg` about the
//!   body z axis, `C_s^n = C_b^n Rz(crab)`, IMU outputs and truth (attitude, bias axes) are
//!   those of the sensor, so on a straight level road truth heading − course = mount yaw
//!   (`mount_yaw_deg` in `meta.json`).
//! * `gnss_spurious_start_s`: during the first seconds every GNSS fix reports the true
//!   velocity plus a spurious horizontal velocity of U(2, 4) m/s in a random direction
//!   (a receiver's start-up glitch while the unit is at rest).
//!
//! # Conventions
//!
//! * Navigation frame NED, body/sensor frame FRD (x forward, y right, z down).
//! * `C = C_s^n = Rz(yaw) Ry(pitch) Rx(roll)` maps body vectors to NED; the truth quaternion is
//!   the Hamilton `[w, x, y, z]` of the same rotation (see [`rotation`]).
//! * The accelerometer outputs specific force `f = Cᵀ (a^n − [0, 0, g])`: a level unit at rest
//!   reads `[0, 0, −g]`. The filter input of ALGORITHM.md is `y = −f`.
//! * SI units inside (rad, rad/s, m/s²); degrees only in CSV columns named `_deg` and in
//!   fields whose name ends in `_deg`.
//! * Truth is exact at every sample: Euler-angle rates and speed rate are piecewise constant,
//!   body rates follow from the Euler rates, `a^n` from the analytic formula of §2, and the
//!   position by midpoint integration at ≤ 1 ms. The ship's angles and wave displacements are
//!   sums of sinusoids (rates and `a^n` differentiated analytically); the fault scenarios
//!   rotate about fixed body axes with closed-form angle profiles (quaternion truth, no
//!   Euler singularity) and closed-form positions.
//! * Sensor saturation: gyro and accelerometer outputs are clipped at ±range after noise,
//!   bias and vibration are added (the truth is not clipped).
//!
//! # Random numbers
//!
//! Every stream is `ChaCha8Rng::seed_from_u64(seed)`, on a different ChaCha stream number:
//!
//! | stream | use | draws |
//! |---|---|---|
//! | 0 ([`RNG_STREAM_IMU`]) | IMU white noise | per IMU sample: 3 gyro, 3 accel, 3 magnetometer normals |
//! | 1 ([`RNG_STREAM_GNSS`]) | GNSS noise | per nominal fix: 3 velocity, 3 position normals (also during outages) |
//! | 2 ([`RNG_STREAM_VIBRATION`]) | vibration | per IMU sample: 3 gyro, 3 accel normals (also when stopped) |
//! | 3 ([`RNG_STREAM_BIAS_RW`]) | gyro bias random walk | per IMU sample: 3 normals (only if enabled) |
//! | 4 ([`RNG_STREAM_SCENARIO`]) | ship motion parameters | once: amplitudes, frequencies, phases, speed |
//! | 5 ([`RNG_STREAM_FAULT`]) | shock burst | per burst sample: 3 gyro, 3 accel uniforms |
//! | 6 ([`RNG_STREAM_SPURIOUS`]) | spurious GNSS start | per nominal fix in the window: speed, direction |
//! | 7 ([`RNG_STREAM_BIAS_DRAW`]) | ship turn-on bias | once: 2 signs, 3 uniforms |
//!
//! So enabling vibration or a random walk never changes the white noise, and an outage never
//! changes the noise of the other fixes. Same config ⇒ identical output. The noise is drawn
//! for every nominal sample, also inside a logging gap.
//!
//! # Choices the spec leaves open (documented here once)
//!
//! * Segments include their start and exclude their end; knot times are snapped to 1 ns so
//!   that they coincide with the sample times `k / rate`.
//! * S1: the yaw rate `g·tanφ/V` is integrated in closed form (V is constant in every turn).
//! * Vehicle (§8): 10 s stop, 2 m/s² to 12 m/s, ten straights of 20–30 s between nine 90°
//!   turns at 15 °/s, first braking 12→6 m/s at −3 m/s² at 80 s and back up at +2 m/s²,
//!   a ±2° hill, final braking 12→0 m/s at 316 s, 10 s stop. Body roll outward
//!   0.5°/(m/s²)·V·ψ̇ ≈ 1.57°, ramped linearly over 0.5 s from the start and from the end of
//!   each turn. Vibration only while moving (engine off when stationary).
//! * GNSS: outages are half-open `[start, end)`; noise is drawn for every nominal fix so an
//!   outage leaves the other fixes unchanged; with latency, a fix before `latency_s` reports
//!   the steady initial state extrapolated backwards. Position and lat/lon/alt use a
//!   flat-earth conversion about [`GeoOrigin`] (see there).
//!
//! # Example
//!
//! ```
//! use cascade_ahrs_sim::{simulate, Profile, Scenario, SimConfig};
//! let mut config = SimConfig::new(Scenario::S2, Profile::Consumer, 1);
//! config.gnss_outages = vec![(200.0, 230.0)];
//! let run = simulate(&config);
//! assert_eq!(run.imu.len(), 45_001);
//! assert!((run.truth[0].yaw_rad.to_degrees() - 30.0).abs() < 1e-9);
//! ```

#![warn(missing_docs)]

pub mod format;
pub mod gnss;
mod motion;
pub mod profile;
pub mod rotation;
pub mod scenario;
pub mod vibration;
pub mod writer;

use std::path::PathBuf;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

pub use gnss::{GeoOrigin, GnssSample};
pub use profile::{Profile, SensorProfile};
pub use scenario::{Fault, Scenario};
pub use vibration::Vibration;
pub use writer::write_recording;

use motion::{quat_mul, State};
use rotation::{add, dcm_from_euler, euler_from_dcm, mat_mul, mat_t_vec, scale, wrap_pi, Vec3};
use scenario::Motion;

/// Gravity used by default, m/s² (standard gravity).
pub const DEFAULT_GRAVITY_M_S2: f64 = 9.80665;
/// Magnetic inclination, deg (SCENARIO.md §5.3).
pub const MAG_INCLINATION_DEG: f64 = 52.0;
/// Magnetic declination, deg, east positive (SCENARIO.md §5.3).
pub const MAG_DECLINATION_DEG: f64 = 4.5;
/// Magnetometer white-noise σ per sample and axis, unit-field units (SCENARIO.md §5.3).
pub const MAG_NOISE_STD: f64 = 0.005;
/// Longest step of the midpoint position integration, s (SCENARIO.md §2).
pub const POSITION_STEP_S: f64 = 1e-3;
/// ChaCha stream of the IMU white noise.
pub const RNG_STREAM_IMU: u64 = 0;
/// ChaCha stream of the GNSS noise.
pub const RNG_STREAM_GNSS: u64 = 1;
/// ChaCha stream of the vibration.
pub const RNG_STREAM_VIBRATION: u64 = 2;
/// ChaCha stream of the gyro bias random walk.
pub const RNG_STREAM_BIAS_RW: u64 = 3;
/// ChaCha stream of the per-seed motion parameters (ship).
pub const RNG_STREAM_SCENARIO: u64 = 4;
/// ChaCha stream of the shock burst.
pub const RNG_STREAM_FAULT: u64 = 5;
/// ChaCha stream of the spurious GNSS start.
pub const RNG_STREAM_SPURIOUS: u64 = 6;
/// ChaCha stream of the per-seed turn-on bias (ship).
pub const RNG_STREAM_BIAS_DRAW: u64 = 7;
/// Default gyro range (saturation), °/s.
pub const DEFAULT_GYRO_RANGE_DPS: f64 = 2000.0;
/// Default accelerometer range (saturation), g (of [`profile::STANDARD_GRAVITY_M_S2`]).
pub const DEFAULT_ACCEL_RANGE_G: f64 = 16.0;
/// Spurious GNSS start: speed range of the spurious velocity, m/s.
pub const SPURIOUS_SPEED_M_S: (f64, f64) = (2.0, 4.0);
/// Speed of S1/S2 used to turn `crab_deg` into a wind speed, `W = V0 sin(crab)`, m/s.
pub const CRAB_REFERENCE_SPEED_M_S: f64 = scenario::S2_SPEED0_M_S;

/// Errors of this crate.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// A configuration value is out of range.
    #[error("invalid simulation config: {0}")]
    InvalidConfig(String),
    /// A scenario or profile name was not recognised.
    #[error("unknown {kind} {name:?} (expected one of: {expected})")]
    UnknownName {
        /// "scenario" or "profile".
        kind: &'static str,
        /// The name given.
        name: String,
        /// The accepted names.
        expected: &'static str,
    },
    /// Creating or writing a file or folder failed.
    #[error("cannot write {}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Serialising `meta.json` failed.
    #[error("cannot serialise {}: {source}", path.display())]
    Json {
        /// The file.
        path: PathBuf,
        /// The serde error.
        source: serde_json::Error,
    },
}

/// Everything that defines a run. Build with [`SimConfig::new`] and override fields.
///
/// To change individual sensor numbers, start from the effective sensor:
///
/// ```
/// use cascade_ahrs_sim::{Profile, Scenario, SensorProfile, SimConfig};
/// let mut c = SimConfig::new(Scenario::S2, Profile::Consumer, 1);
/// c.sensor_override = Some(SensorProfile { gyro_bias_rw_rad_s_sqrt_s: 1e-5, ..c.sensor() });
/// assert_eq!(c.sensor().gyro_bias_rw_rad_s_sqrt_s, 1e-5);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimConfig {
    /// The motion.
    pub scenario: Scenario,
    /// The IMU grade (ignored where `sensor_override` is set).
    pub profile: Profile,
    /// Seed of all random streams.
    pub seed: u64,
    /// Gravity magnitude g, m/s² (default 9.80665). Use the same value in the filters.
    pub gravity_m_s2: f64,
    /// IMU and truth rate, Hz (vehicle: 200, the other scenarios: 100).
    pub imu_rate_hz: f64,
    /// GNSS rate, Hz (default 5, fault scenarios 0; fixes at t = 0, 1/rate, …). 0 = no GNSS.
    pub gnss_rate_hz: f64,
    /// GNSS latency, s: each fix reports the truth of `latency_s` earlier (default 0).
    pub gnss_latency_s: f64,
    /// Intervals `[start, end)` in s without GNSS fixes (default none).
    pub gnss_outages: Vec<(f64, f64)>,
    /// GNSS velocity noise σ (N, E, D), m/s (default [0.05, 0.05, 0.10]).
    pub gnss_vel_std_m_s: [f64; 3],
    /// GNSS position noise σ (N, E, D), m (default [1.5, 1.5, 3.0]).
    pub gnss_pos_std_m: [f64; 3],
    /// Geodetic origin of the NED frame for `lat_deg`, `lon_deg`, `alt_m`.
    pub origin: GeoOrigin,
    /// Replaces `profile.sensor()` when set.
    pub sensor_override: Option<SensorProfile>,
    /// Vibration of the scenario (vehicle: on by default). When `Some`, it replaces the
    /// sensor profile's own `vibration`; set `None` (and no vibration in the sensor) for none.
    pub vibration: Option<Vibration>,
    /// Initial heading, deg, replacing the scenario's: rotates the whole scenario about the
    /// vertical (only yaw, horizontal position/velocity and the magnetometer change).
    pub yaw0_deg_override: Option<f64>,
    /// Magnetic inclination I, deg (default 52).
    pub mag_inclination_deg: f64,
    /// Magnetic declination D, deg, east positive (default 4.5).
    pub mag_declination_deg: f64,
    /// Magnetometer noise σ per axis and sample, unit-field units (default 0.005).
    pub mag_noise_std: f64,
    /// Turn-on gyro bias replacing the profile's, rad/s (ship: drawn per seed in
    /// [`SimConfig::new`]); ignored where `sensor_override` is set.
    #[serde(default)]
    pub turn_on_bias_rad_s: Option<[f64; 3]>,
    /// Gyro range, rad/s: outputs are clipped at ±range (default 2000 °/s).
    #[serde(default = "default_gyro_range_rad_s")]
    pub gyro_range_rad_s: f64,
    /// Accelerometer range, m/s²: outputs are clipped at ±range (default 16 g).
    #[serde(default = "default_accel_range_m_s2")]
    pub accel_range_m_s2: f64,
    /// Crab angle, deg (default 0): wind on S1/S2, IMU mount yaw on the other scenarios
    /// (see the crate docs).
    #[serde(default)]
    pub crab_deg: f64,
    /// Length of the spurious GNSS start, s (default 0 = none; see the crate docs).
    #[serde(default)]
    pub gnss_spurious_start_s: f64,
    /// The gyro outputs the mean body rate over each sample interval (Simpson's rule over
    /// the interval) instead of the rate at the sample instant (default:
    /// [`Scenario::gyro_interval_mean`]).
    #[serde(default)]
    pub gyro_interval_mean: bool,
}

fn default_gyro_range_rad_s() -> f64 {
    DEFAULT_GYRO_RANGE_DPS.to_radians()
}

fn default_accel_range_m_s2() -> f64 {
    DEFAULT_ACCEL_RANGE_G * profile::STANDARD_GRAVITY_M_S2
}

impl SimConfig {
    /// Defaults of `scenario` (SCENARIO.md): S1/S2 at 100 Hz, the vehicle at 200 Hz with
    /// [`Vibration::vehicle`] on; GNSS 5 Hz without latency or outages; g = 9.80665.
    /// The new scenarios run at 100 Hz; road with [`Vibration::road`]; the ship's turn-on
    /// bias is drawn from `seed`; the fault scenarios have no GNSS (rate 0).
    #[must_use]
    pub fn new(scenario: Scenario, profile: Profile, seed: u64) -> Self {
        SimConfig {
            scenario,
            profile,
            seed,
            gravity_m_s2: DEFAULT_GRAVITY_M_S2,
            imu_rate_hz: scenario.default_imu_rate_hz(),
            gnss_rate_hz: scenario.default_gnss_rate_hz(),
            gnss_latency_s: 0.0,
            gnss_outages: Vec::new(),
            gnss_vel_std_m_s: gnss::GNSS_VEL_STD_M_S,
            gnss_pos_std_m: gnss::GNSS_POS_STD_M,
            origin: GeoOrigin::default(),
            sensor_override: None,
            vibration: match scenario {
                Scenario::Vehicle => Some(Vibration::vehicle()),
                Scenario::Road => Some(Vibration::road()),
                _ => None,
            },
            yaw0_deg_override: None,
            mag_inclination_deg: MAG_INCLINATION_DEG,
            mag_declination_deg: MAG_DECLINATION_DEG,
            mag_noise_std: MAG_NOISE_STD,
            turn_on_bias_rad_s: match scenario {
                Scenario::Ship => Some(scenario::ship_turn_on_bias_rad_s(seed)),
                _ => None,
            },
            gyro_range_rad_s: default_gyro_range_rad_s(),
            accel_range_m_s2: default_accel_range_m_s2(),
            crab_deg: 0.0,
            gnss_spurious_start_s: 0.0,
            gyro_interval_mean: scenario.gyro_interval_mean(),
        }
    }

    /// Wind (NED, m/s) of the crab option on S1/S2; zero otherwise.
    #[must_use]
    pub fn wind_ned_m_s(&self) -> Vec3 {
        if !self.scenario.is_air() || self.crab_deg == 0.0 {
            return [0.0; 3];
        }
        let w = CRAB_REFERENCE_SPEED_M_S * self.crab_deg.to_radians().sin();
        let dir = self.yaw0_deg().to_radians() + std::f64::consts::FRAC_PI_2;
        [w * dir.cos(), w * dir.sin(), 0.0]
    }

    /// Mount yaw of the IMU relative to the body, rad (the crab option on scenarios other
    /// than S1/S2; 0 otherwise).
    #[must_use]
    pub fn mount_yaw_rad(&self) -> f64 {
        if self.scenario.is_air() {
            0.0
        } else {
            self.crab_deg.to_radians()
        }
    }

    /// The sensor model actually used: `sensor_override` or `profile.sensor()`, with
    /// `vibration` replacing its vibration when set.
    #[must_use]
    pub fn sensor(&self) -> SensorProfile {
        let mut s = self.sensor_override.unwrap_or_else(|| {
            let mut p = self.profile.sensor();
            if let Some(b) = self.turn_on_bias_rad_s {
                p.gyro_bias_rad_s = b;
            }
            p
        });
        if self.vibration.is_some() {
            s.vibration = self.vibration;
        }
        s
    }

    /// Initial heading actually used, deg.
    #[must_use]
    pub fn yaw0_deg(&self) -> f64 {
        self.yaw0_deg_override
            .unwrap_or_else(|| self.scenario.default_yaw0_deg())
    }

    /// Unit Earth field in NED, `m^n = [cos I cos D, cos I sin D, sin I]` (SCENARIO.md §5.3).
    #[must_use]
    pub fn mag_field_ned(&self) -> Vec3 {
        let (si, ci) = self.mag_inclination_deg.to_radians().sin_cos();
        let (sd, cd) = self.mag_declination_deg.to_radians().sin_cos();
        [ci * cd, ci * sd, si]
    }

    /// Check every value. [`try_simulate`] calls this.
    ///
    /// # Errors
    /// [`SimError::InvalidConfig`] naming the first bad field.
    pub fn validate(&self) -> Result<(), SimError> {
        let bad = |msg: String| Err(SimError::InvalidConfig(msg));
        if !(self.gravity_m_s2.is_finite() && self.gravity_m_s2 > 0.0) {
            return bad(format!(
                "gravity_m_s2 must be > 0, got {}",
                self.gravity_m_s2
            ));
        }
        if !(self.imu_rate_hz.is_finite() && self.imu_rate_hz > 0.0) {
            return bad(format!("imu_rate_hz must be > 0, got {}", self.imu_rate_hz));
        }
        if !(self.gnss_rate_hz.is_finite() && self.gnss_rate_hz >= 0.0) {
            return bad(format!(
                "gnss_rate_hz must be >= 0, got {}",
                self.gnss_rate_hz
            ));
        }
        if !(self.gnss_latency_s.is_finite() && self.gnss_latency_s >= 0.0) {
            return bad(format!(
                "gnss_latency_s must be >= 0, got {}",
                self.gnss_latency_s
            ));
        }
        if let Some(&(a, b)) = self
            .gnss_outages
            .iter()
            .find(|(a, b)| !(a.is_finite() && b.is_finite() && a <= b))
        {
            return bad(format!(
                "gnss outage ({a}, {b}) must be finite with start <= end"
            ));
        }
        if self
            .gnss_vel_std_m_s
            .iter()
            .chain(self.gnss_pos_std_m.iter())
            .any(|s| !(s.is_finite() && *s >= 0.0))
        {
            return bad("gnss_vel_std_m_s and gnss_pos_std_m must be finite and >= 0".to_owned());
        }
        if !(self.mag_noise_std.is_finite() && self.mag_noise_std >= 0.0) {
            return bad(format!(
                "mag_noise_std must be >= 0, got {}",
                self.mag_noise_std
            ));
        }
        let angles = [
            self.mag_inclination_deg,
            self.mag_declination_deg,
            self.origin.lat_deg,
            self.origin.lon_deg,
            self.origin.alt_m,
            self.yaw0_deg(),
        ];
        if angles.iter().any(|x| !x.is_finite()) {
            return bad("magnetic angles, origin and yaw0 must be finite".to_owned());
        }
        for (name, v) in [
            ("gyro_range_rad_s", self.gyro_range_rad_s),
            ("accel_range_m_s2", self.accel_range_m_s2),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(format!("{name} must be finite and > 0, got {v}"));
            }
        }
        if !(self.crab_deg.is_finite() && self.crab_deg.abs() < 90.0) {
            return bad(format!(
                "crab_deg must be inside (-90, 90), got {}",
                self.crab_deg
            ));
        }
        if !(self.gnss_spurious_start_s.is_finite() && self.gnss_spurious_start_s >= 0.0) {
            return bad(format!(
                "gnss_spurious_start_s must be >= 0, got {}",
                self.gnss_spurious_start_s
            ));
        }
        if self
            .turn_on_bias_rad_s
            .is_some_and(|b| b.iter().any(|x| !x.is_finite()))
        {
            return bad("turn_on_bias_rad_s must be finite".to_owned());
        }
        if self.origin.lat_deg.abs() >= 90.0 {
            return bad(format!(
                "origin.lat_deg must be inside (-90, 90), got {}",
                self.origin.lat_deg
            ));
        }
        self.sensor().validate()
    }
}

/// One IMU sample (FRD).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ImuSample {
    /// Time, s (`k / imu_rate_hz`).
    pub t_s: f64,
    /// Gyro, rad/s: true body rate + bias + white noise (+ vibration), clipped at ±range.
    pub gyr_rad_s: [f64; 3],
    /// Accelerometer specific force, m/s²: `Cᵀ(a^n − [0,0,g])` + bias + white noise
    /// (+ vibration), clipped at ±range.
    pub acc_m_s2: [f64; 3],
    /// Magnetometer, unit-field units: `Cᵀ m^n` + white noise (no bias, no disturbance).
    pub mag: [f64; 3],
}

/// Exact truth at one IMU sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TruthSample {
    /// Time, s.
    pub t_s: f64,
    /// Body→NED Hamilton quaternion `[w, x, y, z]`, sign continuous.
    pub q_wxyz: [f64; 4],
    /// Roll φ, rad.
    pub roll_rad: f64,
    /// Pitch θ, rad.
    pub pitch_rad: f64,
    /// Yaw ψ, rad, wrapped to (−π, π].
    pub yaw_rad: f64,
    /// Euler-angle rates `[φ̇, θ̇, ψ̇]`, rad/s (of the body, also with a mount yaw; NaN at
    /// pitch ±90°).
    pub euler_rate_rad_s: [f64; 3],
    /// True body rate (FRD), rad/s.
    pub gyr_true_rad_s: [f64; 3],
    /// Gyro bias added to this sample, rad/s (turn-on bias + random walk; no noise/vibration).
    pub bgyr_rad_s: [f64; 3],
    /// NED velocity, m/s.
    pub vel_ned_m_s: [f64; 3],
    /// NED position relative to the start, m.
    pub pos_ned_m: [f64; 3],
    /// NED kinematic acceleration a^n, m/s².
    pub acc_ned_m_s2: [f64; 3],
    /// Noise-free, bias-free specific force `Cᵀ(a^n − [0,0,g])` (FRD), m/s².
    pub f_true_m_s2: [f64; 3],
    /// Speed along the path (body x for the Euler-rate scenarios; |v^n| for the ship and
    /// the fault scenarios), m/s.
    pub speed_m_s: f64,
    /// True while the body moves (speed > 0 or speed changing); vibration is on only then.
    pub moving: bool,
}

/// The output of [`simulate`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimRun {
    /// The configuration that produced the run.
    pub config: SimConfig,
    /// IMU samples at `imu_rate_hz`, from t = 0 to `duration_s` inclusive (without the rows
    /// of a logging gap, [`Scenario::imu_gap_s`]).
    pub imu: Vec<ImuSample>,
    /// GNSS fixes (outages removed).
    pub gnss: Vec<GnssSample>,
    /// Truth, one per IMU sample (same time stamps).
    pub truth: Vec<TruthSample>,
    /// IMU sample period, s.
    pub dt_s: f64,
    /// Run length, s.
    pub duration_s: f64,
}

/// Below this |ψ̇| (rad/s) a sample is on a straight segment (SCENARIO.md §6).
pub const STRAIGHT_YAW_RATE_RAD_S: f64 = 1e-9;

impl SimRun {
    /// True if sample `i` lies on a straight segment, `|ψ̇_true| < 1e-9 rad/s` (SCENARIO.md §6).
    /// False for an index out of range.
    #[must_use]
    pub fn is_straight(&self, i: usize) -> bool {
        self.truth
            .get(i)
            .is_some_and(|s| s.euler_rate_rad_s[2].abs() < STRAIGHT_YAW_RATE_RAD_S)
    }

    /// IMU rate, Hz.
    #[must_use]
    pub fn imu_rate_hz(&self) -> f64 {
        self.config.imu_rate_hz
    }
}

/// Run the simulation.
///
/// # Panics
/// If the configuration is invalid (see [`SimConfig::validate`]); use [`try_simulate`] to get
/// the error instead.
#[must_use]
pub fn simulate(config: &SimConfig) -> SimRun {
    match try_simulate(config) {
        Ok(run) => run,
        Err(e) => panic!("{e}"),
    }
}

pub(crate) fn stream(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(stream);
    rng
}

fn normals3<R: Rng>(rng: &mut R) -> Vec3 {
    let x: f64 = rng.sample(StandardNormal);
    let y: f64 = rng.sample(StandardNormal);
    let z: f64 = rng.sample(StandardNormal);
    [x, y, z]
}

fn mul3(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] * b[0], a[1] * b[1], a[2] * b[2]]
}

/// ∫ v^n dt from `t0` to `t1` added to `p`, midpoint rule with steps ≤ [`POSITION_STEP_S`].
fn integrate_position(m: &Motion, mut p: Vec3, t0: f64, t1: f64) -> Vec3 {
    /// Keeps e.g. 0.01/0.001 = 10.000000000000002 from becoming 11 steps.
    const STEP_COUNT_SLACK: f64 = 1e-9;
    let len = t1 - t0;
    if len <= 0.0 {
        return p;
    }
    let n = (len / POSITION_STEP_S - STEP_COUNT_SLACK).ceil().max(1.0);
    let h = len / n;
    let mut j = 0.0;
    while j < n {
        let v = m.vel_ned(t0 + (j + 0.5) * h);
        p = add(p, scale(v, h));
        j += 1.0;
    }
    p
}

/// Motion position at an arbitrary time `t` (s), from the positions at the nominal sample
/// times `grid[k] = p(k / rate)` (without wind).
fn position_at(m: &Motion, grid: &[Vec3], rate_hz: f64, t: f64) -> Vec3 {
    /// Absorbs the round-off of `t·rate` for `t` on the sample grid.
    const GRID_SLACK: f64 = 1e-6;
    if let Some(p) = m.analytic_pos_ned(t) {
        return p;
    }
    let Some(first) = grid.first() else {
        return [0.0; 3];
    };
    if t < 0.0 {
        // before the start the initial state holds: straight line at the initial velocity
        return add(*first, scale(m.vel_ned(0.0), t));
    }
    let mut k = ((t * rate_hz + GRID_SLACK).floor().max(0.0) as usize).min(grid.len() - 1);
    while k > 0 && k as f64 / rate_hz > t {
        k -= 1;
    }
    integrate_position(m, grid[k], k as f64 / rate_hz, t)
}

/// Rotation matrix about z by `a` rad (`Rz(a)`).
fn rz(a: f64) -> rotation::Mat3 {
    dcm_from_euler(0.0, 0.0, a)
}

/// The state of the sensor mounted with yaw `mount` on the body: `C_s^n = C_b^n Rz(m)`,
/// `q_s = q_b ⊗ q_z(m)`, `ω_s = Rz(m)ᵀ ω_b`; Euler angles from `C_s^n` (yaw continuous
/// with the body's). The Euler rates stay the body's (they mark the straight segments).
fn mounted(st: &State, mount: f64) -> State {
    if mount == 0.0 {
        return *st;
    }
    let c = mat_mul(&st.c, &rz(mount));
    let (roll, pitch, yaw) = euler_from_dcm(&c);
    // keep the yaw unwrapped like the body's, so the quaternion and yaw stay continuous
    let yaw = st.yaw_rad + wrap_pi(yaw - st.yaw_rad - mount) + mount;
    let (s, co) = (0.5 * mount).sin_cos();
    State {
        c,
        q: quat_mul(st.q, [co, 0.0, 0.0, s]),
        roll_rad: roll,
        pitch_rad: pitch,
        yaw_rad: yaw,
        w_body_rad_s: mat_t_vec(&rz(mount), st.w_body_rad_s),
        ..*st
    }
}

fn clip3(v: Vec3, range: f64) -> Vec3 {
    v.map(|x| x.clamp(-range, range))
}

/// Run the simulation.
///
/// # Errors
/// [`SimError::InvalidConfig`] if `config` fails [`SimConfig::validate`] or the vibration band
/// does not fit below the Nyquist frequency.
pub fn try_simulate(config: &SimConfig) -> Result<SimRun, SimError> {
    config.validate()?;
    let sensor = config.sensor();
    let g = config.gravity_m_s2;
    let rate = config.imu_rate_hz;
    let dt = 1.0 / rate;
    let duration = config.scenario.duration_s();
    /// Absorbs the round-off of `duration·rate` when counting samples.
    const COUNT_SLACK: f64 = 1e-6;
    let n = (duration * rate + COUNT_SLACK).floor() as usize + 1;
    let motion = scenario::motion(config.scenario, config.yaw0_deg(), g, config.seed);
    let mount = config.mount_yaw_rad();
    let wind = config.wind_ned_m_s();
    let gap = config.scenario.imu_gap_s();
    let burst = config.scenario.shock_burst_s();

    let sigma_g = sensor.gyro_sigma_rad_s(dt);
    let sigma_a = sensor.accel_sigma_m_s2(dt);
    let sigma_m = config.mag_noise_std;
    let rw_step = sensor.gyro_bias_rw_rad_s_sqrt_s * dt.sqrt();
    let m_n = config.mag_field_ned();
    let (range_g, range_a) = (config.gyro_range_rad_s, config.accel_range_m_s2);

    let mut rng = stream(config.seed, RNG_STREAM_IMU);
    let mut rng_rw = stream(config.seed, RNG_STREAM_BIAS_RW);
    let mut rng_vib = stream(config.seed, RNG_STREAM_VIBRATION);
    let mut rng_fault = stream(config.seed, RNG_STREAM_FAULT);
    let mut vib = match &sensor.vibration {
        Some(v) => Some(vibration::VibrationSource::new(v, rate)?),
        None => None,
    };

    let mut imu = Vec::with_capacity(n);
    let mut truth: Vec<TruthSample> = Vec::with_capacity(n);
    let mut grid: Vec<Vec3> = Vec::with_capacity(n);
    let mut bias = sensor.gyro_bias_rad_s;
    let mut pos = [0.0; 3];
    let mut t_prev = 0.0;
    for k in 0..n {
        let t = k as f64 / rate;
        pos = match motion.analytic_pos_ned(t) {
            Some(p) => p,
            None if k > 0 => integrate_position(&motion, pos, t_prev, t),
            None => pos,
        };
        grid.push(pos);
        t_prev = t;
        let st = mounted(&motion.at(t), mount);
        let c = st.c;
        let w = if config.gyro_interval_mean && k > 0 {
            // mean over [t − Δt, t] by Simpson's rule
            let w0 = mounted(&motion.at(t - dt), mount).w_body_rad_s;
            let wm = mounted(&motion.at(t - 0.5 * dt), mount).w_body_rad_s;
            let w1 = st.w_body_rad_s;
            [0, 1, 2].map(|i| (w0[i] + 4.0 * wm[i] + w1[i]) / 6.0)
        } else {
            st.w_body_rad_s
        };
        let a_n = st.acc_ned_m_s2;
        let f = mat_t_vec(&c, [a_n[0], a_n[1], a_n[2] - g]);
        let moving = st.moving;

        // draw order per sample: 3 gyro, 3 accel, 3 magnetometer normals
        let n_g = normals3(&mut rng);
        let n_a = normals3(&mut rng);
        let n_m = normals3(&mut rng);
        let (vib_g, vib_a) = match vib.as_mut() {
            Some(v) => {
                let (vg, va) = v.step(&mut rng_vib);
                if moving {
                    (vg, va)
                } else {
                    // engine off while stationary
                    ([0.0; 3], [0.0; 3])
                }
            }
            None => ([0.0; 3], [0.0; 3]),
        };
        let in_gap = gap.is_some_and(|(a, b)| a <= t && t < b);

        if !in_gap {
            let mut gyr = add(add(add(w, bias), scale(n_g, sigma_g)), vib_g);
            let mut acc = add(
                add(add(f, sensor.accel_bias_m_s2), scale(n_a, sigma_a)),
                vib_a,
            );
            if burst.is_some_and(|(a, b)| a <= t && t < b) {
                // saturated shock: uniform in ±1.25·range, clipped below
                let over = scenario::SHOCK_OVERRANGE_FACTOR;
                gyr = [0; 3].map(|_| over * range_g * (2.0 * rng_fault.gen::<f64>() - 1.0));
                acc = [0; 3].map(|_| over * range_a * (2.0 * rng_fault.gen::<f64>() - 1.0));
            }
            let mag = add(mat_t_vec(&c, m_n), scale(n_m, sigma_m));
            imu.push(ImuSample {
                t_s: t,
                gyr_rad_s: clip3(gyr, range_g),
                acc_m_s2: clip3(acc, range_a),
                mag,
            });
            truth.push(TruthSample {
                t_s: t,
                q_wxyz: st.q,
                roll_rad: st.roll_rad,
                pitch_rad: st.pitch_rad,
                yaw_rad: wrap_pi(st.yaw_rad),
                euler_rate_rad_s: st.euler_rate_rad_s,
                gyr_true_rad_s: st.w_body_rad_s,
                bgyr_rad_s: bias,
                vel_ned_m_s: add(st.vel_ned_m_s, wind),
                pos_ned_m: add(pos, scale(wind, t)),
                acc_ned_m_s2: a_n,
                f_true_m_s2: f,
                speed_m_s: st.speed_m_s,
                moving,
            });
        }
        if rw_step > 0.0 {
            bias = add(bias, scale(normals3(&mut rng_rw), rw_step));
        }
    }

    let gnss = simulate_gnss(config, &motion, &grid, duration);
    Ok(SimRun {
        config: config.clone(),
        imu,
        gnss,
        truth,
        dt_s: dt,
        duration_s: duration,
    })
}

/// GNSS fixes at `j / gnss_rate_hz` (SCENARIO.md §5.2), with the wind of the crab option
/// and the spurious start.
fn simulate_gnss(
    config: &SimConfig,
    motion: &Motion,
    grid: &[Vec3],
    duration: f64,
) -> Vec<GnssSample> {
    /// Absorbs the round-off of `duration·rate` when counting fixes.
    const COUNT_SLACK: f64 = 1e-6;
    if config.gnss_rate_hz <= 0.0 {
        return Vec::new();
    }
    let n_fix = (duration * config.gnss_rate_hz + COUNT_SLACK).floor() as usize + 1;
    let mut rng = stream(config.seed, RNG_STREAM_GNSS);
    let mut rng_spurious = stream(config.seed, RNG_STREAM_SPURIOUS);
    let wind = config.wind_ned_m_s();
    let mut out = Vec::with_capacity(n_fix);
    for j in 0..n_fix {
        let t = j as f64 / config.gnss_rate_hz;
        // draw for every nominal fix so that outages do not shift the other fixes' noise
        let n_v = normals3(&mut rng);
        let n_p = normals3(&mut rng);
        let spurious = if t < config.gnss_spurious_start_s {
            let (lo, hi) = SPURIOUS_SPEED_M_S;
            let speed = lo + (hi - lo) * rng_spurious.gen::<f64>();
            let dir = std::f64::consts::TAU * rng_spurious.gen::<f64>();
            [speed * dir.cos(), speed * dir.sin(), 0.0]
        } else {
            [0.0; 3]
        };
        if gnss::in_outage(t, &config.gnss_outages) {
            continue;
        }
        let t_ref = t - config.gnss_latency_s;
        let v = add(
            add(add(motion.vel_ned(t_ref), wind), spurious),
            mul3(n_v, config.gnss_vel_std_m_s),
        );
        let p = add(
            add(
                position_at(motion, grid, config.imu_rate_hz, t_ref),
                scale(wind, t_ref),
            ),
            mul3(n_p, config.gnss_pos_std_m),
        );
        let (lat, lon, alt) = config.origin.ned_to_lla(p);
        out.push(GnssSample {
            t_s: t,
            vel_ned_m_s: v,
            lat_deg: lat,
            lon_deg: lon,
            alt_m: alt,
            pos_ned_m: p,
        });
    }
    out
}
