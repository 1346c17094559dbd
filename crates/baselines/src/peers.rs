//! Peers: attitude filters from crates.io, fed in the conventions their crates
//! document and converted back to this project's outputs.
//!
//! | Peer | Crate | Inputs it expects | World frame | Our conversion |
//! |---|---|---|---|---|
//! | [`VqfPeer`] `vqf` | `vqf-rs` 0.3 (f64) | gyro rad/s, acc m/s² specific force (+g up at rest), mag any unit | ENU, quaternion sensor→ENU | inputs as they are; `q_ned = q_ENU→NED ⊗ q` |
//! | [`FusionPeer`] `fusion` | `fusion-ahrs` 1 (f32) | gyro °/s, acc in g (specific force), mag any unit | NED (`Convention::Ned`) | gyro ×180/π, acc ÷ g; quaternion is sensor→NED |
//! | [`MadgwickPeer`] `madgwick` | `ahrs` 0.8 (nalgebra 0.34, f64) | gyro rad/s, acc any unit (normalised; specific force, +up at rest), mag any unit | z up, x = magnetic North: NWU | inputs as they are; `q_ned = q_NWU→NED ⊗ q` |
//! | [`MahonyPeer`] `mahony` | `ahrs` 0.8 | as Madgwick | NWU | as Madgwick |
//! | [`DcmImuCrate`] `dcmimu-crate` | `dcmimu` 0.3 (f32) | gyro rad/s, acc m/s² **gravity reading** (+g on the down axis at rest, `g0 = 9.81` fixed) | z down; outputs Euler angles only | acc → `y = −f · 9.81/g`; down vector rebuilt from roll/pitch |
//!
//! Madgwick's normalised gradient step makes it chatter by about `2β·Δt` around
//! the truth even on perfect data (0.1° at β = 0.1, 100 Hz).
//!
//! Every peer except `dcmimu` (whose state cannot be set) starts from the tilt of
//! the first accelerometer sample and the initial heading: the magnetic heading
//! of the first magnetometer sample in 9-D mode, else
//! [`FilterOptions::initial_yaw_rad`] (as BASELINES.md §5 asks: same initial
//! conditions for all). With the magnetometer the peers' heading is magnetic, so
//! the declination D is added to their yaw output. The peers integrate the gyro
//! of the current sample over the time since the previous one (the nominal
//! period for the first sample).

use crate::frames::{
    down_from_quat_ned, down_of_roll_pitch, down_of_specific_force, magnetic_heading,
    quat_ned_from_down_yaw, roll_pitch_of_down, rpy_from_quat_ned, wrap, World,
};
use crate::timing::{usable_mag, Clock, Step};
use crate::{AttitudeFilter, FilterOptions, Sample};
use std::fmt;

/// Shared bookkeeping of the peer adapters: timing, initial attitude, declination.
#[derive(Clone, Copy, Debug)]
struct PeerCommon {
    clock: Clock,
    nominal_dt: f64,
    use_mag: bool,
    declination: f64,
    initial_yaw: f64,
    gravity: f64,
}

impl PeerCommon {
    fn new(dt_s: f64, opts: &FilterOptions) -> Self {
        PeerCommon {
            clock: Clock::default(),
            nominal_dt: dt_s,
            use_mag: opts.use_magnetometer,
            declination: opts.declination_rad,
            initial_yaw: opts.initial_yaw_rad,
            gravity: opts.gravity_m_s2,
        }
    }

    /// The step to integrate over, and on the first sample the initial
    /// sensor→NED quaternion in the peer's (magnetic) heading reference.
    fn advance(&mut self, s: &Sample) -> Option<(f64, Option<[f64; 4]>)> {
        match self.clock.advance(s) {
            Step::Skip => None,
            Step::Dt(dt) => Some((dt, None)),
            Step::First => {
                let down = down_of_specific_force(&s.acc_m_s2)?;
                let yaw = match usable_mag(s, self.use_mag) {
                    Some(m) => {
                        let (r, p) = roll_pitch_of_down(&down);
                        magnetic_heading(&m, r, p)
                    }
                    None => self.initial_yaw,
                };
                Some((self.nominal_dt, Some(quat_ned_from_down_yaw(&down, yaw))))
            }
        }
    }

    /// `[roll, pitch, yaw]` of a sensor→NED quaternion, yaw + D when magnetic.
    fn rpy(&self, q_ned: &[f64; 4]) -> [f64; 3] {
        let mut rpy = rpy_from_quat_ned(q_ned);
        if self.use_mag {
            rpy[2] = wrap(rpy[2] + self.declination);
        }
        rpy
    }
}

// ------------------------------------------------------------------------------------------------

/// VQF (Laidig & Seel 2023) through `vqf-rs`: `vqf` (6-D) or `vqf-9d` (with magnetometer).
///
/// Default VQF parameters (rest and motion bias estimation on, magnetic
/// disturbance rejection on). Inputs unchanged (its convention is ours in units
/// and sign); the ENU world is converted to NED.
pub struct VqfPeer {
    name: String,
    vqf: vqf_rs::VQF,
    common: PeerCommon,
}

impl fmt::Debug for VqfPeer {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("VqfPeer")
            .field("name", &self.name)
            .field("common", &self.common)
            .finish_non_exhaustive()
    }
}

impl VqfPeer {
    /// VQF for the nominal period `dt_s` with default parameters.
    pub fn new(dt_s: f64, opts: &FilterOptions) -> Self {
        Self::with_params(dt_s, opts, vqf_rs::Params::default())
    }

    /// VQF with explicit `vqf-rs` parameters.
    pub fn with_params(dt_s: f64, opts: &FilterOptions, params: vqf_rs::Params) -> Self {
        VqfPeer {
            name: if opts.use_magnetometer {
                "vqf-9d"
            } else {
                "vqf"
            }
            .to_owned(),
            vqf: vqf_rs::VQF::new(dt_s, None, None, Some(params)),
            common: PeerCommon::new(dt_s, opts),
        }
    }

    fn q_ned(&self) -> [f64; 4] {
        let q = if self.common.use_mag {
            self.vqf.quat_9d()
        } else {
            self.vqf.quat_6d()
        };
        World::Enu.to_ned_quat(&[q.0, q.1, q.2, q.3])
    }
}

impl AttitudeFilter for VqfPeer {
    fn name(&self) -> &str {
        &self.name
    }
    fn update(&mut self, s: &Sample) {
        let Some((dt, init)) = self.common.advance(s) else {
            return;
        };
        if let Some(q0) = init {
            let q = World::Enu.from_ned_quat(&q0);
            self.vqf.state_mut().gyr_quat = vqf_rs::Quaternion(q[0], q[1], q[2], q[3]);
        }
        self.vqf.update_gyr_with_ts(s.gyr_rad_s, dt);
        self.vqf.update_acc(s.acc_m_s2);
        if let Some(m) = usable_mag(s, self.common.use_mag) {
            self.vqf.update_mag(m);
        }
    }
    fn down_sensor(&self) -> [f64; 3] {
        down_from_quat_ned(&self.q_ned())
    }
    fn roll_pitch_yaw_rad(&self) -> [f64; 3] {
        self.common.rpy(&self.q_ned())
    }
    fn gyro_bias_rad_s(&self) -> Option<[f64; 3]> {
        Some(self.vqf.bias_estimate().0)
    }
}

// ------------------------------------------------------------------------------------------------

/// Fusion (x-io Technologies) through `fusion-ahrs`: `fusion` or `fusion-9d`.
///
/// Settings of the Fusion C library's example: gain 0.5, gyroscope range
/// 2000 °/s, acceleration and magnetic rejection 10°, recovery timeout 5 s, with
/// its gyro offset corrector (`Bias`, default settings). NED convention. The
/// start-up gain ramp is skipped because the attitude is initialised from the
/// first sample. Computes in f32.
#[derive(Debug, Clone)]
pub struct FusionPeer {
    name: String,
    ahrs: fusion_ahrs::Ahrs,
    bias: fusion_ahrs::Bias,
    common: PeerCommon,
}

impl FusionPeer {
    /// Fusion for the nominal period `dt_s`.
    pub fn new(dt_s: f64, opts: &FilterOptions) -> Self {
        let rate = (1.0 / dt_s) as f32;
        let settings = fusion_ahrs::AhrsSettings {
            sample_rate: rate,
            convention: fusion_ahrs::Convention::Ned,
            gain: 0.5,
            gyroscope_range: 2000.0,
            acceleration_rejection: 10.0,
            magnetic_rejection: 10.0,
            rejection_timeout: 5.0,
        };
        let bias_settings = fusion_ahrs::BiasSettings {
            sample_rate: rate,
            ..Default::default()
        };
        FusionPeer {
            name: if opts.use_magnetometer {
                "fusion-9d"
            } else {
                "fusion"
            }
            .to_owned(),
            ahrs: fusion_ahrs::Ahrs::with_settings(settings),
            bias: fusion_ahrs::Bias::with_settings(bias_settings),
            common: PeerCommon::new(dt_s, opts),
        }
    }

    fn q_ned(&self) -> [f64; 4] {
        let q = self.ahrs.quaternion();
        [q.w as f64, q.x as f64, q.y as f64, q.z as f64]
    }
}

impl AttitudeFilter for FusionPeer {
    fn name(&self) -> &str {
        &self.name
    }
    fn update(&mut self, s: &Sample) {
        let Some((dt, init)) = self.common.advance(s) else {
            return;
        };
        if let Some(q0) = init {
            self.ahrs.set_quaternion(fusion_ahrs::Quaternion {
                w: q0[0] as f32,
                x: q0[1] as f32,
                y: q0[2] as f32,
                z: q0[3] as f32,
            });
            self.ahrs.skip_startup();
        }
        self.ahrs.set_sample_period(dt as f32);
        let deg = s.gyr_rad_s.map(|v| v.to_degrees() as f32);
        let gyr = self
            .bias
            .update(fusion_ahrs::Vector::new(deg[0], deg[1], deg[2]));
        let a = s.acc_m_s2.map(|v| (v / self.common.gravity) as f32);
        let acc = fusion_ahrs::Vector::new(a[0], a[1], a[2]);
        match usable_mag(s, self.common.use_mag) {
            Some(m) => {
                let m = m.map(|v| v as f32);
                self.ahrs
                    .update(gyr, acc, fusion_ahrs::Vector::new(m[0], m[1], m[2]));
            }
            None => self.ahrs.update_no_magnetometer(gyr, acc),
        }
    }
    fn down_sensor(&self) -> [f64; 3] {
        down_from_quat_ned(&self.q_ned())
    }
    fn roll_pitch_yaw_rad(&self) -> [f64; 3] {
        self.common.rpy(&self.q_ned())
    }
    fn gyro_bias_rad_s(&self) -> Option<[f64; 3]> {
        let o = self.bias.offset();
        Some([o.x, o.y, o.z].map(|v| (v as f64).to_radians()))
    }
}

// ------------------------------------------------------------------------------------------------

type NaQuat = nalgebra::UnitQuaternion<f64>;

fn na_from_ned(q_ned: &[f64; 4]) -> NaQuat {
    let q = World::Nwu.from_ned_quat(q_ned);
    NaQuat::from_quaternion(nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]))
}

fn ned_from_na(q: &NaQuat) -> [f64; 4] {
    let q = q.quaternion();
    World::Nwu.to_ned_quat(&[q.w, q.i, q.j, q.k])
}

fn na_vec(v: &[f64; 3]) -> nalgebra::Vector3<f64> {
    nalgebra::Vector3::new(v[0], v[1], v[2])
}

/// One `ahrs`-crate step: 9-D when a magnetometer is given, falling back to 6-D
/// and then to gyro-only when a vector is zero.
fn ahrs_step<A: ahrs::Ahrs<f64>>(f: &mut A, gyr: &[f64; 3], acc: &[f64; 3], mag: Option<[f64; 3]>) {
    let (g, a) = (na_vec(gyr), na_vec(acc));
    let done = match mag {
        Some(m) => f.update(&g, &a, &na_vec(&m)).is_ok(),
        None => false,
    };
    if !done && f.update_imu(&g, &a).is_err() {
        let _ = f.update_gyro(&g);
    }
}

/// Madgwick's gradient-descent filter through the `ahrs` crate: `madgwick` or `madgwick-9d`.
///
/// The crate's default gain β = 0.1; no bias estimate.
#[derive(Debug, Clone)]
pub struct MadgwickPeer {
    name: String,
    filter: ahrs::Madgwick<f64>,
    common: PeerCommon,
}

impl MadgwickPeer {
    /// Madgwick with β = 0.1 for the nominal period `dt_s`.
    pub fn new(dt_s: f64, opts: &FilterOptions) -> Self {
        Self::with_beta(dt_s, opts, 0.1)
    }

    /// Madgwick with gain `beta`.
    pub fn with_beta(dt_s: f64, opts: &FilterOptions, beta: f64) -> Self {
        MadgwickPeer {
            name: if opts.use_magnetometer {
                "madgwick-9d"
            } else {
                "madgwick"
            }
            .to_owned(),
            filter: ahrs::Madgwick::new(dt_s, beta),
            common: PeerCommon::new(dt_s, opts),
        }
    }
}

/// The [`AttitudeFilter`] methods shared by the two `ahrs`-crate peers (fields `name`,
/// `filter`, `common`); only the bias differs.
macro_rules! ahrs_peer_impl {
    ($peer:ty, |$this:ident| $bias:expr) => {
        impl AttitudeFilter for $peer {
            fn name(&self) -> &str {
                &self.name
            }
            fn update(&mut self, s: &Sample) {
                let Some((dt, init)) = self.common.advance(s) else {
                    return;
                };
                if let Some(q0) = init {
                    self.filter.quat = na_from_ned(&q0);
                }
                *self.filter.sample_period_mut() = dt;
                let mag = usable_mag(s, self.common.use_mag);
                ahrs_step(&mut self.filter, &s.gyr_rad_s, &s.acc_m_s2, mag);
            }
            fn down_sensor(&self) -> [f64; 3] {
                down_from_quat_ned(&ned_from_na(&self.filter.quat))
            }
            fn roll_pitch_yaw_rad(&self) -> [f64; 3] {
                self.common.rpy(&ned_from_na(&self.filter.quat))
            }
            fn gyro_bias_rad_s(&self) -> Option<[f64; 3]> {
                let $this = self;
                $bias
            }
        }
    };
}

ahrs_peer_impl!(MadgwickPeer, |_this| None);

/// Mahony's complementary filter through the `ahrs` crate: `mahony` or `mahony-9d`.
///
/// The crate's defaults `k_p = 0.5`, `k_i = 0`; the bias estimate reported is
/// the integral feedback `−k_i e_int` (zero with the default `k_i`).
#[derive(Debug, Clone)]
pub struct MahonyPeer {
    name: String,
    filter: ahrs::Mahony<f64>,
    common: PeerCommon,
}

impl MahonyPeer {
    /// Mahony with `k_p = 0.5`, `k_i = 0` for the nominal period `dt_s`.
    pub fn new(dt_s: f64, opts: &FilterOptions) -> Self {
        Self::with_gains(dt_s, opts, 0.5, 0.0)
    }

    /// Mahony with gains `kp`, `ki`.
    pub fn with_gains(dt_s: f64, opts: &FilterOptions, kp: f64, ki: f64) -> Self {
        MahonyPeer {
            name: if opts.use_magnetometer {
                "mahony-9d"
            } else {
                "mahony"
            }
            .to_owned(),
            filter: ahrs::Mahony::new(dt_s, kp, ki),
            common: PeerCommon::new(dt_s, opts),
        }
    }
}

ahrs_peer_impl!(MahonyPeer, |this| {
    let e = this.filter.e_int();
    let ki = this.filter.ki();
    Some([-ki * e.x, -ki * e.y, -ki * e.z])
});

// ------------------------------------------------------------------------------------------------

/// The `dcmimu` crate (a port of Hyyti & Visala's DCM-IMU): `dcmimu-crate`.
///
/// Its gravity is fixed at 9.81 and it expects the gravity reading (`+g` on the
/// down axis at rest), so it is fed `y = −f · 9.81/g`. Its state cannot be set:
/// it starts from `x = [0, 0, 1]` with its own `P0` (so a sensor whose gravity
/// reading points along −z, e.g. a z-up unit lying flat, stays stuck at the
/// antipode: the normalised linear update cannot rotate by 180°). It exposes Euler angles
/// only; the down vector is rebuilt from roll/pitch, and its yaw (integrated from
/// 0) is offset by the initial heading. Computes in f32. No magnetometer.
pub struct DcmImuCrate {
    name: String,
    filter: dcmimu::DCMIMU,
    common: PeerCommon,
}

impl fmt::Debug for DcmImuCrate {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("DcmImuCrate")
            .field("name", &self.name)
            .field("angles", &self.filter.to_euler_angles())
            .field("common", &self.common)
            .finish_non_exhaustive()
    }
}

impl DcmImuCrate {
    /// The crate's filter with its defaults.
    pub fn new(dt_s: f64, opts: &FilterOptions) -> Self {
        DcmImuCrate {
            name: "dcmimu-crate".to_owned(),
            filter: dcmimu::DCMIMU::new(),
            common: PeerCommon {
                use_mag: false,
                ..PeerCommon::new(dt_s, opts)
            },
        }
    }
}

impl AttitudeFilter for DcmImuCrate {
    fn name(&self) -> &str {
        &self.name
    }
    fn update(&mut self, s: &Sample) {
        let Some((dt, _init)) = self.common.advance(s) else {
            return;
        };
        let k = f64::from(dcmimu::GRAVITY) / self.common.gravity;
        let y = s.acc_m_s2.map(|v| (-v * k) as f32);
        let w = s.gyr_rad_s.map(|v| v as f32);
        self.filter
            .update_only((w[0], w[1], w[2]), (y[0], y[1], y[2]), dt as f32);
    }
    fn down_sensor(&self) -> [f64; 3] {
        let e = self.filter.to_euler_angles();
        down_of_roll_pitch(f64::from(e.roll), f64::from(e.pitch))
    }
    fn roll_pitch_yaw_rad(&self) -> [f64; 3] {
        let e = self.filter.to_euler_angles();
        [
            f64::from(e.roll),
            f64::from(e.pitch),
            wrap(f64::from(e.yaw) + self.common.initial_yaw),
        ]
    }
    fn gyro_bias_rad_s(&self) -> Option<[f64; 3]> {
        let b = self.filter.gyro_biases();
        Some([b.x, b.y, b.z].map(f64::from))
    }
}
