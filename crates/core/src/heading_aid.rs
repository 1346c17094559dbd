//! Heading aiding around filter 3 (extension, issue 16; docs/extensions.md "Heading aiding").
//!
//! The paper's only heading measurement is the GNSS course (eq. 48), which is the heading
//! only without crab, sideslip or mount yaw, and which a receiver's start-up velocity can
//! make up while the unit stands. This module adds, around the scalar filter of §6:
//!
//! * a **start-up gate**: no course while the IMU says the unit is at rest, or below the
//!   receiver's speed accuracy; the first heading only from `heading_init_fixes`
//!   consecutive fixes that agree (after the gyro's heading change) and whose velocity
//!   change the IMU saw;
//! * **acceleration matching**: over the interval `[t_j, t_k]` of two fixes,
//!   `Δv/Δt = Rz(ψ) f̄_L` horizontally (kinematic acceleration = specific force + gravity,
//!   gravity vertical), with `f̄_L` the specific force rotated to the level frame by the
//!   tilt and averaged in a frame that turns with the gyro heading `χ`. With
//!   `ψ(t) = χ(t) + δ`, `δ = atan2(Δv_e, Δv_n) − atan2(F̄_y, F̄_x)` and `ψ_k = χ_k + δ`,
//!   independent of crab or sideslip, variance `σ_a²/|a|² + σ_f²/|f̄|²`,
//!   `σ_a = √2 σ_v/Δt`, `σ_f² = g² σ_tilt² + floor² + excess`, where the excess is the
//!   mean square of `|a| − |f̄|` beyond the modelled variance over the last
//!   [`MATCH_EXCESS_N`] intervals (covariance matching: what the model leaves out);
//! * a **course-to-heading offset** `m = ψ − course` (the mount yaw of a ground vehicle,
//!   leeway, crab) observed by `ψ_AM − course`, a random walk per [`Platform`], with a
//!   covariance-matching inflation when the offset changes faster than that;
//! * **latency**: a fix stamped `t` is the state of `t − L`: the course is carried to the
//!   present by the gyro heading change `χ(now) − χ(t − L)` and the matching uses the
//!   specific force of `[t_j − L, t_k − L]`, from a fixed ring of recent samples (no alloc).

use crate::heading::{GnssOutcome, GnssReject, HeadingFilter};
use crate::math::{nav_to_sensor, tilt_sin_cos, wrap_pi, Vec3};
use crate::params::{Coefficients, Params, Platform, YawRateSource};
use crate::real::Real;

/// Samples of the integrated specific force kept (2.56 s at the spacing below: the
/// longest matching interval plus the largest latency fit).
pub const HISTORY_LEN: usize = 128;
/// Smallest time between two stored samples, s.
const HISTORY_SPACING_S: f64 = 0.02;
/// GNSS fixes kept for the velocity differences.
pub const FIX_LEN: usize = 16;
/// Before the heading is known, a course is not taken while the IMU has been still this
/// long, s (a constant velocity cannot be told from rest, a start-up velocity can).
const STILL_BEFORE_INIT_S: f64 = 0.5;
/// Course candidates agree when within this of each other, rad (or 3σ).
const INIT_TOLERANCE_RAD: f64 = 10.0 * core::f64::consts::PI / 180.0;
/// The course is refused below this many times the receiver's speed accuracy.
const SPEED_ACCURACY_RATIO: f64 = 3.0;
/// An acceleration-matching innovation beyond this many σ disagrees with the heading.
const MATCH_GATE_SIGMA: f64 = 4.0;
/// Matchings noisier than this (1σ, rad) are not used (the angle of a vector whose noise
/// is comparable to its length is not Gaussian).
const MATCH_MAX_SIGMA_RAD: f64 = 30.0 * core::f64::consts::PI / 180.0;
/// Only matchings better than this (1σ, rad) initialise or re-initialise the heading.
const MATCH_INIT_MAX_SIGMA_RAD: f64 = 5.0 * core::f64::consts::PI / 180.0;
/// Matching intervals (and courses, `course_adaptive_noise`) averaged by the estimates of
/// the unmodelled error variance (about 30 s at the default matching interval, 6 s of 5 Hz
/// courses: it follows a change of the motion).
pub const MATCH_EXCESS_N: u32 = 30;
/// A known offset is not believed better than this, rad (0.1°).
const MIN_OFFSET_SIGMA_RAD: f64 = 0.1 * core::f64::consts::PI / 180.0;

/// Course error model of a platform: extra 1σ of the course as a heading measurement
/// (rad) and the random walk of the course-to-heading offset (rad/√s).
fn platform_model(p: Platform) -> (f64, f64) {
    let d = core::f64::consts::PI / 180.0;
    match p {
        // tyre slip at a few m/s² of lateral acceleration: tenths of a degree
        Platform::Ground => (0.2 * d, 0.002 * d),
        // leeway and current: degrees, changing with speed and heading
        Platform::Marine => (2.0 * d, 0.05 * d),
        // crab (wind/airspeed, up to 15° and more) and sideslip, changing in every turn
        Platform::Air => (5.0 * d, 0.3 * d),
    }
}

/// One stored sample: time, gyro heading `χ` (rad, wrapped) and the time integral of the
/// horizontal level-frame specific force turned by `χ`, `∫ Rz(χ) f_L dt` (m/s).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ForceSample<T> {
    /// Time, s.
    pub t_s: f64,
    /// Gyro-integrated heading `χ`, rad, in (−π, π].
    pub chi_rad: T,
    /// `∫ Rz(χ) f_L,h dt`, m/s (north-like, east-like in the χ frame).
    pub force_int_m_s: [T; 2],
}

impl<T: Real> ForceSample<T> {
    fn zero() -> Self {
        ForceSample {
            t_s: f64::NEG_INFINITY,
            chi_rad: T::ZERO,
            force_int_m_s: [T::ZERO; 2],
        }
    }
}

/// Plain-data state of the heading aiding.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct HeadingAidState<T> {
    /// Ring of stored samples, oldest at `(head + HISTORY_LEN − len) % HISTORY_LEN`.
    #[cfg_attr(feature = "serde", serde(with = "serde_big_array::BigArray"))]
    pub history: [ForceSample<T>; HISTORY_LEN],
    /// Samples in the ring.
    pub history_len: usize,
    /// Next write position.
    pub history_head: usize,
    /// The running sample (latest IMU step).
    pub now: ForceSample<T>,
    /// Ring of fixes `(validity time t − L, [v_n, v_e])`.
    pub fixes: [(f64, [T; 2]); FIX_LEN],
    /// Fixes in the ring.
    pub fixes_len: usize,
    /// Next write position.
    pub fixes_head: usize,
    /// Course-to-heading offset `m = ψ − course` (mount yaw), rad.
    pub offset_rad: T,
    /// Its variance, rad².
    pub offset_var: T,
    /// Time of the last offset propagation, s.
    pub offset_t_s: f64,
    /// Consecutive consistent course candidates before initialisation.
    pub course_count: usize,
    /// Their offset from the gyro heading, rad.
    pub course_ref_rad: T,
    /// Consecutive consistent matching candidates (initialisation) or disagreements.
    pub match_count: usize,
    /// Their offset from the heading, rad.
    pub match_ref_rad: T,
    /// Acceleration-matching updates applied.
    pub match_updates: u64,
    /// Re-initialisations by acceleration matching.
    pub reinits: u64,
    /// The last fix re-initialised the heading.
    pub reinit_last: bool,
    /// Ground: the estimated mount yaw differs from its prior by more than 3σ and is
    /// applied to the course (tested at every fix: a latch is certain to trip on a
    /// zero mount yaw over a long run).
    pub offset_applied: bool,
    /// Consecutive offset observations beyond 4σ.
    pub offset_outliers: usize,
    /// `Rz(χ) f_L,h` of the last IMU sample, m/s² (trapezoidal integration).
    pub last_force_m_s2: [T; 2],
    /// Acceleration-matching error variance beyond the modelled one, per axis, m²/s⁴
    /// (covariance matching, see [`HeadingAid::on_fix`]); added to `σ_f²`.
    pub match_excess_var: T,
    /// Magnitude residuals averaged in it so far (up to [`MATCH_EXCESS_N`]).
    pub match_excess_n: u32,
    /// Course innovation variance beyond the predicted `P_ψ + R_ψ`, rad²
    /// (`course_adaptive_noise`; the mean of `ν² − P_ψ − R_ψ`, may be negative), added to
    /// `R_ψ` when positive.
    pub course_excess_var: T,
    /// Course innovations averaged in it so far (up to [`MATCH_EXCESS_N`]).
    pub course_excess_n: u32,
    /// Validity time of the end of the last interval whose level residual went to the
    /// tilt filter (`tilt_accel_match`; the next starts at or after it), s.
    pub level_t_s: f64,
}

/// What the IMU side says at a fix.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuContext<T> {
    /// The rest detector holds a rest.
    pub at_rest: bool,
    /// Time the IMU has been still (rest candidate, confirmed or not), s.
    pub still_s: T,
    /// Tilt variance (roll + pitch), rad².
    pub tilt_var: T,
}

/// One matching interval: GNSS horizontal acceleration (m/s²), mean level specific force
/// in the χ frame (m/s²), their variances (m²/s⁴) and `χ` at the interval's end (rad).
type Interval<T> = ([T; 2], [T; 2], T, T, T);

/// The heading aiding.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeadingAid<T> {
    state: HeadingAidState<T>,
    prior_rad: T,
    floor_var: T,
}

fn level_horizontal<T: Real>(down: &Vec3<T>, f: &Vec3<T>) -> [T; 2] {
    // first two rows of Ry(θ)Rx(φ) from x = [−sθ, cθ sφ, cθ cφ] (eq. 1 with ψ = 0)
    let ((st, ct, sf, cf), _) = tilt_sin_cos(down);
    [
        ct * f.0[0] + st * sf * f.0[1] + st * cf * f.0[2],
        cf * f.0[1] - sf * f.0[2],
    ]
}

/// The gravity measurement of a level residual `r` (NED horizontal, m/s², from
/// [`HeadingAid::level_residual`]): `g x̂ + Ĉᵀ [r, 0]`, with `Ĉ` from the down vector
/// `down` and the heading `yaw` (rad). Its innovation `Ĉᵀ [r, 0]` lies across the state.
pub fn level_gravity<T: Real>(down: &Vec3<T>, yaw: T, g: T, r: [T; 2]) -> Vec3<T> {
    down.scale(g) + nav_to_sensor(down, yaw, &Vec3::new(r[0], r[1], T::ZERO))
}

impl<T: Real> HeadingAid<T> {
    /// Empty history, offset at the `mount_yaw_deg` prior.
    pub fn new(p: &Params) -> Self {
        let d = core::f64::consts::PI / 180.0;
        // the prior of the offset: a mount yaw (ground) as given; leeway (marine) and
        // crab (air) are at least a few and fifteen degrees before anything measured them
        let least = match p.platform {
            Platform::Ground => MIN_OFFSET_SIGMA_RAD,
            Platform::Marine => 5.0 * d,
            Platform::Air => 15.0 * d,
        };
        let sigma = if p.accel_match {
            (p.mount_yaw_sigma_deg * d).max(least)
        } else {
            p.mount_yaw_sigma_deg * d
        };
        HeadingAid {
            state: HeadingAidState {
                history: [ForceSample::zero(); HISTORY_LEN],
                history_len: 0,
                history_head: 0,
                now: ForceSample::zero(),
                fixes: [(f64::NEG_INFINITY, [T::ZERO; 2]); FIX_LEN],
                fixes_len: 0,
                fixes_head: 0,
                offset_rad: T::from_f64(wrap_pi(p.mount_yaw_deg * d)),
                offset_var: T::from_f64(sigma * sigma),
                offset_t_s: f64::NEG_INFINITY,
                course_count: 0,
                course_ref_rad: T::ZERO,
                match_count: 0,
                match_ref_rad: T::ZERO,
                match_updates: 0,
                reinits: 0,
                reinit_last: false,
                last_force_m_s2: [T::ZERO; 2],
                offset_applied: p.mount_yaw_deg != 0.0,
                offset_outliers: 0,
                match_excess_var: T::ZERO,
                match_excess_n: 0,
                course_excess_var: T::ZERO,
                course_excess_n: 0,
                level_t_s: f64::NEG_INFINITY,
            },
            prior_rad: T::from_f64(wrap_pi(p.mount_yaw_deg * d)),
            floor_var: T::from_f64(p.accel_match_noise_m_s2 * p.accel_match_noise_m_s2),
        }
    }

    /// Plain-data state.
    pub fn state(&self) -> &HeadingAidState<T> {
        &self.state
    }

    /// Replace the state.
    pub fn set_state(&mut self, s: HeadingAidState<T>) {
        self.state = s;
    }

    /// Course-to-heading offset (mount yaw) and its 1σ, rad.
    pub fn offset(&self) -> (T, T) {
        (
            self.state.offset_rad,
            self.state.offset_var.max(T::ZERO).sqrt(),
        )
    }

    /// Forget the history and the fixes (after a gap: the rotation over it is unknown).
    pub fn clear_history(&mut self) {
        let s = &mut self.state;
        s.history_len = 0;
        s.history_head = 0;
        s.fixes_len = 0;
        s.fixes_head = 0;
        s.now.t_s = f64::NEG_INFINITY;
        s.course_count = 0;
        s.match_count = 0;
    }

    /// One IMU step ending at `t_s`: gyro heading rate `yaw_rate` (eq. 46, rad/s), step
    /// `dt` (s), down vector, specific force `f` (m/s², sensor frame).
    pub fn imu_step(&mut self, t_s: f64, yaw_rate: T, dt: T, down: &Vec3<T>, f: &Vec3<T>) {
        let s = &mut self.state;
        let fl = level_horizontal(down, f);
        let chi = wrap_pi(s.now.chi_rad + yaw_rate * dt);
        let (sc, cc) = chi.sin_cos();
        let fx = cc * fl[0] - sc * fl[1];
        let fy = sc * fl[0] + cc * fl[1];
        let first = !s.now.t_s.is_finite();
        // trapezoidal rule: the samples are the specific force at the step's ends
        let [px, py] = if first { [fx, fy] } else { s.last_force_m_s2 };
        let hdt = T::HALF * dt;
        s.now = ForceSample {
            t_s,
            chi_rad: chi,
            force_int_m_s: if first {
                [T::ZERO; 2]
            } else {
                [
                    s.now.force_int_m_s[0] + (px + fx) * hdt,
                    s.now.force_int_m_s[1] + (py + fy) * hdt,
                ]
            },
        };
        s.last_force_m_s2 = [fx, fy];
        let last_t = if s.history_len == 0 {
            f64::NEG_INFINITY
        } else {
            s.history[(s.history_head % HISTORY_LEN + HISTORY_LEN - 1) % HISTORY_LEN].t_s
        };
        if t_s - last_t >= HISTORY_SPACING_S {
            // `% HISTORY_LEN` keeps a restored (set_state) head inside the ring: no panic
            let head = s.history_head % HISTORY_LEN;
            s.history[head] = s.now;
            s.history_head = (head + 1) % HISTORY_LEN;
            s.history_len = (s.history_len + 1).min(HISTORY_LEN);
        }
    }

    /// The stored sample at time `t` (linear interpolation; the running sample for
    /// `t` at or after it), `None` before the oldest sample.
    pub fn at(&self, t: f64) -> Option<ForceSample<T>> {
        let s = &self.state;
        if !s.now.t_s.is_finite() {
            return None;
        }
        if t >= s.now.t_s {
            return Some(s.now);
        }
        let mut newer = s.now;
        for i in 0..s.history_len.min(HISTORY_LEN) {
            let older =
                s.history[(s.history_head % HISTORY_LEN + 2 * HISTORY_LEN - 1 - i % HISTORY_LEN)
                    % HISTORY_LEN];
            if older.t_s <= t {
                let span = newer.t_s - older.t_s;
                let w = if span > 0.0 {
                    T::from_f64((t - older.t_s) / span)
                } else {
                    T::ZERO
                };
                let dchi = wrap_pi(newer.chi_rad - older.chi_rad);
                return Some(ForceSample {
                    t_s: t,
                    chi_rad: wrap_pi(older.chi_rad + w * dchi),
                    force_int_m_s: [
                        older.force_int_m_s[0]
                            + w * (newer.force_int_m_s[0] - older.force_int_m_s[0]),
                        older.force_int_m_s[1]
                            + w * (newer.force_int_m_s[1] - older.force_int_m_s[1]),
                    ],
                });
            }
            newer = older;
        }
        None
    }

    #[inline(never)] // less flash, fewer instructions (firmware/README.md)
    fn push_fix(&mut self, t: f64, v: [T; 2]) {
        let s = &mut self.state;
        if s.fixes_len > 0 && t <= s.fixes[(s.fixes_head % FIX_LEN + FIX_LEN - 1) % FIX_LEN].0 {
            return;
        }
        let head = s.fixes_head % FIX_LEN;
        s.fixes[head] = (t, v);
        s.fixes_head = (head + 1) % FIX_LEN;
        s.fixes_len = (s.fixes_len + 1).min(FIX_LEN);
    }

    /// The stored fix furthest back from `t` within `max_dt` (and at least `min_dt`).
    fn fix_before(&self, t: f64, min_dt: f64, max_dt: f64) -> Option<(f64, [T; 2])> {
        let s = &self.state;
        let mut best = None;
        for i in 0..s.fixes_len.min(FIX_LEN) {
            let f = s.fixes[(s.fixes_head % FIX_LEN + 2 * FIX_LEN - 1 - i % FIX_LEN) % FIX_LEN];
            let dt = t - f.0;
            if dt > max_dt {
                break;
            }
            if dt >= min_dt {
                best = Some(f);
            }
        }
        best
    }

    /// GNSS horizontal acceleration and level specific force over `[tj, tk]` (validity
    /// times), with their variances: `(a, F̄ in the χ frame, var_a, var_f, χ(t_k))`.
    fn interval(
        &self,
        c: &Coefficients<T>,
        vel_var: T,
        tilt_var: T,
        (tj, vj): (f64, [T; 2]),
        (tk, vk): (f64, [T; 2]),
    ) -> Option<Interval<T>> {
        let (hj, hk) = (self.at(tj)?, self.at(tk)?);
        let dt = tk - tj;
        if !(dt > 0.0) {
            return None;
        }
        let idt = T::from_f64(1.0 / dt);
        let a = [(vk[0] - vj[0]) * idt, (vk[1] - vj[1]) * idt];
        let fbar = [
            (hk.force_int_m_s[0] - hj.force_int_m_s[0]) * idt,
            (hk.force_int_m_s[1] - hj.force_int_m_s[1]) * idt,
        ];
        // σ_a² = 2σ_v²/Δt²; σ_f² takes the configured floor plus the error the residuals
        // showed beyond the model
        let var_a = T::TWO * vel_var * idt * idt;
        let floor = self.floor_var + self.state.match_excess_var.max(T::ZERO);
        let var_f = c.g * c.g * tilt_var + floor;
        Some((a, fbar, var_a, var_f, hk.chi_rad))
    }

    /// The level error the acceleration matching sees (extension, `tilt_accel_match`):
    /// over the matching interval that ends at the newest fix and starts at or after the
    /// end of the last one used (the intervals do not overlap: each velocity change is
    /// used once), the GNSS horizontal acceleration less the level specific force turned
    /// to north, `r = a − Rz(ψ − χ) F̄` (NED, m/s²), and its variance per axis: the
    /// velocity differences' `2σ_v²/Δt²`, the heading's `σ_ψ² |F̄|²`, the matching's
    /// floor and excess. A tilt error `ε` leaks gravity into `F̄`, `|r| ≈ g |ε|`: `r` is
    /// the horizontal part of `Ĉ ȳ + ā`, in which `ȳ` is the mean gravity reading
    /// (`g x = ȳ + Cᵀ ā`, as the GNSS mean windows' halves, with the horizontal part
    /// that needs the heading). `psi_minus_chi` is the heading less the gyro heading `χ`
    /// now (rad), `psi_var` the heading variance (rad²).
    pub fn level_residual(
        &mut self,
        p: &Params,
        c: &Coefficients<T>,
        vel_var: T,
        psi_minus_chi: T,
        psi_var: T,
    ) -> Option<([T; 2], T)> {
        let s = &self.state;
        if s.fixes_len == 0 {
            return None;
        }
        let k = s.fixes[(s.fixes_head % FIX_LEN + FIX_LEN - 1) % FIX_LEN];
        let interval = p.accel_match_interval_s;
        let j = self
            .fix_before(k.0, 0.8 * interval, 1.05 * interval)
            .filter(|j| j.0 >= s.level_t_s)?;
        let (a, fbar, var_a, var_f, _) = self.interval(c, vel_var, T::ZERO, j, k)?;
        let (so, co) = psi_minus_chi.sin_cos();
        let f_n = [co * fbar[0] - so * fbar[1], so * fbar[0] + co * fbar[1]];
        let r = [a[0] - f_n[0], a[1] - f_n[1]];
        let var = var_a + var_f + psi_var * (fbar[0] * fbar[0] + fbar[1] * fbar[1]);
        self.state.level_t_s = k.0;
        (r[0].is_finite() && r[1].is_finite() && var.is_finite() && var > T::ZERO)
            .then_some((r, var))
    }

    #[inline(never)] // less flash, fewer instructions (firmware/README.md)
    fn propagate_offset(&mut self, p: &Params, t: f64) {
        let s = &mut self.state;
        if s.offset_t_s.is_finite() && t > s.offset_t_s {
            let q = platform_model(p.platform).1;
            s.offset_var =
                (s.offset_var + T::from_f64(q * q * (t - s.offset_t_s))).min(T::PI * T::PI);
        }
        s.offset_t_s = t;
    }

    /// One GNSS fix stamped `t_s` with NED velocity `v` and optional speed accuracy
    /// (1σ, m/s): acceleration matching, then the course (eq. 48) through the gates.
    #[allow(clippy::too_many_arguments)] // the inputs of one fix, each documented
    pub fn on_fix(
        &mut self,
        p: &Params,
        c: &Coefficients<T>,
        h: &mut HeadingFilter<T>,
        t_s: f64,
        v: &Vec3<T>,
        speed_acc: Option<T>,
        imu: &ImuContext<T>,
    ) -> GnssOutcome {
        self.state.reinit_last = false;
        let tv = t_s - p.gnss_latency_s;
        let vk = [v.0[0], v.0[1]];
        let sacc = speed_acc.filter(|s| s.is_finite() && *s > T::ZERO);
        let vel_var = match sacc {
            Some(s) => c.gnss_vel_var.max(s * s),
            None => c.gnss_vel_var,
        };
        let resting = p.heading_rest_gate && imu.at_rest;
        let vh = vk[0].hypot(vk[1]);
        let course = vk[1].atan2(vk[0]); // eq. 48
        let (plat_sigma, _) = platform_model(p.platform);
        let course_var_raw = vel_var / (vh * vh).max(T::EPSILON);
        let course_ok = vh >= c.gnss_min_speed
            && sacc.map_or(true, |s| vh >= T::from_f64(SPEED_ACCURACY_RATIO) * s)
            && !resting;
        if p.accel_match {
            self.propagate_offset(p, tv);
        }
        // An IMU at rest cannot tell rest from a constant velocity: a still IMU with a
        // steady GNSS velocity (no change beyond 3σ over the matching interval) moves
        // straight; a still IMU with a wandering velocity stands with a noisy receiver.
        let steady = self
            .fix_before(
                tv,
                0.8 * p.accel_match_interval_s,
                1.05 * p.accel_match_interval_s,
            )
            .is_some_and(|(tj, vj)| {
                let dt = T::from_f64(tv - tj);
                let dv = (vk[0] - vj[0]).hypot(vk[1] - vj[1]);
                dv <= T::from_f64(3.0) * (T::TWO * vel_var).sqrt() + T::from_f64(0.1) * dt
            });
        let resting = resting && !steady;

        // ---- acceleration matching ----
        if p.accel_match && !resting {
            let dmax = p.accel_match_interval_s * 1.05;
            let prev = self.fix_before(tv, 0.5 * p.accel_match_interval_s.min(0.4), dmax);
            if let Some(iv) =
                prev.and_then(|fj| self.interval(c, vel_var, imu.tilt_var, fj, (tv, vk)))
            {
                let (a, fbar, var_a, var_f, chi_k) = iv;
                let an = a[0].hypot(a[1]);
                let fnorm = fbar[0].hypot(fbar[1]);
                let sig = (var_a + var_f).sqrt();
                // The model's errors (GNSS velocity noise, tilt) leave out what the sensors
                // and the platform add (lever arm, scale factor, vibration, timing): the
                // difference of the two magnitudes, which needs no heading, measures all
                // of them. Its mean square beyond the modelled variance is the excess
                // (covariance matching, one axis of an isotropic error), added to σ_f².
                let excess = self.state.match_excess_var.max(T::ZERO);
                let sig_model = (var_a + var_f - excess).max(T::ZERO).sqrt();
                // an acceleration is there when it stands out of the sensors' own noise
                let min_a = T::from_f64(p.accel_match_min_m_s2).max(T::from_f64(3.0) * sig_model);
                if an >= min_a || fnorm >= min_a {
                    let s = &mut self.state;
                    let d = an - fnorm;
                    let sample = d * d - (var_a + var_f - excess);
                    s.match_excess_n = s.match_excess_n.saturating_add(1);
                    let n = s.match_excess_n.min(MATCH_EXCESS_N);
                    s.match_excess_var += (sample - s.match_excess_var) / T::from_f64(f64::from(n));
                }
                // the IMU must see the acceleration the GNSS reports (not a velocity jump)
                let agree = (an - fnorm).abs() <= T::from_f64(3.0) * sig + T::from_f64(0.1) * an;
                let r_ok = |r: T| r <= T::from_f64(MATCH_MAX_SIGMA_RAD * MATCH_MAX_SIGMA_RAD);
                if an >= min_a && agree {
                    let delta = wrap_pi(a[1].atan2(a[0]) - fbar[1].atan2(fbar[0]));
                    let r = var_a / (an * an) + var_f / (fnorm * fnorm).max(T::EPSILON);
                    let psi_now = wrap_pi(self.state.now.chi_rad + delta);
                    if r_ok(r) {
                        self.apply_match(p, c, h, psi_now, r);
                    }
                    if course_ok && r_ok(r) {
                        // offset m = ψ − course at the fix's validity time
                        let m_obs = wrap_pi(chi_k + delta - course);
                        let rm = r + course_var_raw + T::from_f64(plat_sigma * plat_sigma);
                        self.update_offset(m_obs, rm, p.heading_init_fixes);
                    }
                }
            }
        }
        self.push_fix(tv, vk);

        // ---- course (eq. 48) through the gates ----
        if !(vh >= c.gnss_min_speed) {
            return GnssOutcome::Rejected(GnssReject::SpeedBelowGate {
                speed_m_s: vh.to_f64(),
            });
        }
        if let Some(s) = sacc {
            if !(vh >= T::from_f64(SPEED_ACCURACY_RATIO) * s) {
                return GnssOutcome::Rejected(GnssReject::SpeedBelowAccuracy {
                    speed_m_s: vh.to_f64(),
                    accuracy_m_s: s.to_f64(),
                });
            }
        }
        let hs = *h.state();
        if p.heading_rest_gate
            && !steady
            && (imu.at_rest || (!hs.initialised && imu.still_s >= T::from_f64(STILL_BEFORE_INIT_S)))
        {
            self.state.course_count = 0;
            return GnssOutcome::Rejected(GnssReject::AtRest);
        }
        let mut r = course_var_raw; // R_ψ = (σ_v/v_h)²
        let rate = match p.yaw_rate_source {
            YawRateSource::EulerRate => hs.yaw_rate_rad_s,
            YawRateSource::BodyZ => hs.body_rate_z_rad_s,
        };
        let deweighted = rate.abs() > c.yaw_rate_threshold;
        if deweighted {
            r *= c.gnss_deweight;
        }
        let mut meas = course;
        if p.accel_match {
            r += T::from_f64(plat_sigma * plat_sigma);
            let s = &mut self.state;
            if p.platform == Platform::Ground {
                // a mount yaw is a constant: its error is a bias of every course, not
                // noise (it is reported with the offset's σ); the estimate replaces the
                // prior while it differs from it by more than 3σ
                let d = wrap_pi(s.offset_rad - self.prior_rad);
                s.offset_applied = d * d > T::from_f64(9.0) * s.offset_var;
                meas = course
                    + if s.offset_applied {
                        s.offset_rad
                    } else {
                        self.prior_rad
                    };
            } else {
                // leeway and crab change with the motion: their uncertainty is noise
                meas = course + s.offset_rad;
                r += s.offset_var;
            }
        }
        if p.gnss_latency_s > 0.0 {
            // the course is the heading of t − L: add the gyro heading change since then
            if let Some(hv) = self.at(tv) {
                meas += wrap_pi(self.state.now.chi_rad - hv.chi_rad);
            }
        }
        let meas = wrap_pi(meas);
        if !hs.initialised {
            return self.course_candidate(p, c, h, meas, r, vel_var, imu, deweighted);
        }
        if p.accel_match && p.platform == Platform::Air {
            // crab changes in every turn: after initialisation the heading comes from the
            // gyro and the acceleration matching alone
            return GnssOutcome::Rejected(GnssReject::NotHeading);
        }
        let p_prior = hs.cov[0][0];
        let nu = if p.course_adaptive_noise {
            // covariance matching: what the course innovations hold beyond P_ψ + R_ψ
            // (sway, sideslip) raises R_ψ, from the courses before this one
            let excess = self.state.course_excess_var.max(T::ZERO);
            let nu = h.correct_heading(c, p.heading_bias_state, meas, r + excess);
            let s = &mut self.state;
            let sample = nu * nu - (p_prior + r);
            s.course_excess_n = s.course_excess_n.saturating_add(1);
            let n = s.course_excess_n.min(MATCH_EXCESS_N);
            s.course_excess_var += (sample - s.course_excess_var) / T::from_f64(f64::from(n));
            nu
        } else {
            h.correct_heading(c, p.heading_bias_state, meas, r)
        };
        if p.accel_match && p.platform != Platform::Ground {
            // the offset's error is common to every course (a bias, not noise): courses
            // alone cannot make the heading surer than the offset (consider bound)
            let floor = p_prior.min(self.state.offset_var);
            if h.variance() < floor {
                h.inflate(floor - h.variance());
            }
        }
        GnssOutcome::Used {
            initialised: false,
            deweighted,
            innovation_rad: nu.to_f64(),
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn course_candidate(
        &mut self,
        p: &Params,
        c: &Coefficients<T>,
        h: &mut HeadingFilter<T>,
        meas: T,
        r: T,
        vel_var: T,
        imu: &ImuContext<T>,
        deweighted: bool,
    ) -> GnssOutcome {
        let n = p.heading_init_fixes;
        if n > 1 {
            // the velocity change since the previous fix must be one the IMU saw
            let s = &self.state;
            if s.fixes_len >= 2 {
                let k = s.fixes[(s.fixes_head % FIX_LEN + FIX_LEN - 1) % FIX_LEN];
                let j = s.fixes[(s.fixes_head % FIX_LEN + FIX_LEN - 2) % FIX_LEN];
                if k.0 - j.0 <= 1.0 {
                    if let Some((a, fbar, var_a, var_f, _)) =
                        self.interval(c, vel_var, imu.tilt_var, j, k)
                    {
                        let an = a[0].hypot(a[1]);
                        let fnorm = fbar[0].hypot(fbar[1]);
                        let sig = (var_a + var_f).sqrt();
                        if (an - fnorm).abs() > T::from_f64(3.0) * sig + T::from_f64(0.5) {
                            self.state.course_count = 0;
                            return GnssOutcome::Rejected(GnssReject::Unconfirmed);
                        }
                    }
                }
            }
        }
        let s = &mut self.state;
        let off = wrap_pi(meas - h.yaw());
        let tol = T::from_f64(INIT_TOLERANCE_RAD).max(T::from_f64(3.0) * r.sqrt());
        if count_agreeing(&mut s.course_count, &mut s.course_ref_rad, off, tol) < n {
            return GnssOutcome::Rejected(GnssReject::Unconfirmed);
        }
        // §8: ψ_0 = the course, P_ψ,0 = R_ψ
        h.initialise_at(meas, r);
        s.course_count = 0;
        s.match_count = 0;
        GnssOutcome::Used {
            initialised: true,
            deweighted,
            innovation_rad: 0.0,
        }
    }

    pub(crate) fn apply_match(
        &mut self,
        p: &Params,
        c: &Coefficients<T>,
        h: &mut HeadingFilter<T>,
        psi: T,
        r: T,
    ) {
        let n = p.heading_init_fixes;
        let s = &mut self.state;
        let tol = T::from_f64(INIT_TOLERANCE_RAD);
        // only a precise matching may (re-)initialise
        let precise = r <= T::from_f64(MATCH_INIT_MAX_SIGMA_RAD * MATCH_INIT_MAX_SIGMA_RAD);
        if !h.state().initialised {
            if !precise {
                return;
            }
            let off = wrap_pi(psi - h.yaw());
            if count_agreeing(&mut s.match_count, &mut s.match_ref_rad, off, tol) >= n {
                h.initialise_at(psi, r);
                s.match_count = 0;
                s.course_count = 0;
            }
            return;
        }
        let nu = wrap_pi(psi - h.yaw());
        let sv = h.variance() + r;
        let gate = T::from_f64(MATCH_GATE_SIGMA * MATCH_GATE_SIGMA);
        if nu * nu <= gate * sv || n <= 1 {
            h.correct_heading(c, p.heading_bias_state, psi, r);
            s.match_updates += 1;
            s.match_count = 0;
            return;
        }
        // a disagreement. An imprecise one says the heading's σ is too small for what
        // the matching sees: open it by ν²/n (n of them open it to about ν²). Precise
        // ones are counted: `n` consecutive ones that agree with each other
        // re-initialise the heading at the matching.
        if !precise {
            h.inflate(nu * nu / T::from_f64(n as f64));
            return;
        }
        if count_agreeing(&mut s.match_count, &mut s.match_ref_rad, nu, tol) >= n {
            h.initialise_at(psi, r);
            s.match_count = 0;
            s.reinits += 1;
            s.reinit_last = true;
        }
    }

    /// Scalar update of the offset. One observation beyond 4σ is an outlier and
    /// skipped; `n` consecutive ones say the offset moved faster than its random walk
    /// (a new mount, a change of wind): the variance opens to the innovation (covariance
    /// matching) and the update is applied.
    fn update_offset(&mut self, m_obs: T, rm: T, n: usize) {
        let s = &mut self.state;
        let nu = wrap_pi(m_obs - s.offset_rad);
        let mut sv = s.offset_var + rm;
        if nu * nu > T::from_f64(16.0) * sv {
            s.offset_outliers += 1;
            if s.offset_outliers < n {
                return;
            }
            s.offset_var = (s.offset_var + nu * nu - sv).min(T::PI * T::PI);
            sv = s.offset_var + rm;
        }
        s.offset_outliers = 0;
        let k = s.offset_var / sv;
        s.offset_rad = wrap_pi(s.offset_rad + k * nu);
        s.offset_var = (T::ONE - k) * s.offset_var;
    }
}

/// Count consecutive values that agree (within `tol`, angles wrapped) with the first of
/// the run, kept in `reference`; a disagreeing value starts a new run. Returns the run's
/// length.
fn count_agreeing<T: Real>(count: &mut usize, reference: &mut T, value: T, tol: T) -> usize {
    if *count == 0 || wrap_pi(value - *reference).abs() > tol {
        *reference = value;
        *count = 1;
    } else {
        *count += 1;
    }
    *count
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Default parameters at 100 Hz, a heading filter initialised at 0 (σ 0.57°) and a
    /// fresh aid.
    fn setup() -> (
        Params,
        Coefficients<f64>,
        HeadingFilter<f64>,
        HeadingAid<f64>,
    ) {
        let p = Params::default();
        let c = p
            .coefficients::<f64>(0.01)
            .unwrap_or_else(|e| panic!("{e}"));
        let mut h = HeadingFilter::new(&c);
        h.initialise_at(0.0, 1e-4);
        let aid = HeadingAid::<f64>::new(&p);
        (p, c, h, aid)
    }

    /// GIVEN a unit level at heading 30° accelerating at (1.0, 0.5) m/s² north/east, whose
    /// tilt estimate is off by roll 2°, pitch −1° (heading right, gyro heading χ = 0),
    /// WHEN one second of specific force and 5 Hz fixes go through the aid,
    /// THEN the level residual's gravity measurement is the true down vector within 0.2°
    /// (the error 2.2° leaked `g ε` into the levelled force; what is left is the
    /// acceleration levelled by the wrong tilt, `|a| ε`), and the next interval starts
    /// where this one ended.
    #[test]
    fn level_residual_measures_the_tilt_error() {
        let (p, c, _, mut aid) = setup();
        let (psi, g) = (30f64.to_radians(), c.g);
        let a = Vec3::new(1.0, 0.5, 0.0);
        let truth = crate::math::dcm_from_euler(0.0, 0.0, psi);
        // specific force in the sensor frame, f = Cᵀ (a − gⁿ)
        let f = truth.transpose().mul_vec(&(a - Vec3::new(0.0, 0.0, g)));
        let wrong = crate::math::dcm_from_euler(2f64.to_radians(), -1f64.to_radians(), psi).row(2);
        for k in 0..=120 {
            let t = k as f64 * 0.01;
            aid.imu_step(t, 0.0, 0.01, &wrong, &f);
            if k % 20 == 0 {
                aid.push_fix(t, [a.0[0] * t, a.0[1] * t]);
            }
        }
        let (r, var) = aid
            .level_residual(&p, &c, c.gnss_vel_var, psi, 1e-6)
            .unwrap_or_else(|| panic!("no residual"));
        assert!(var > 0.0 && var.is_finite());
        let y = level_gravity(&wrong, psi, g, r);
        let angle = |u: Vec3<f64>| {
            u.normalized()
                .dot(&Vec3::new(0.0, 0.0, 1.0))
                .acos()
                .to_degrees()
        };
        assert!(angle(wrong) > 2.0, "{}", angle(wrong));
        assert!(angle(y) < 0.2, "{} (r {r:?})", angle(y));
        assert_eq!(aid.state().level_t_s, 1.2);
        // the same interval is not used twice
        assert!(aid
            .level_residual(&p, &c, c.gnss_vel_var, psi, 1e-6)
            .is_none());
    }

    #[test]
    fn consecutive_precise_disagreements_reinitialise() {
        let (p, c, mut h, mut aid) = setup();
        let r = 2f64.to_radians().powi(2);
        for k in 0..p.heading_init_fixes {
            aid.apply_match(&p, &c, &mut h, 1.5, r);
            let last = k + 1 == p.heading_init_fixes;
            assert_eq!(aid.state().reinit_last, last, "{k}");
        }
        assert!((h.yaw() - 1.5).abs() < 1e-12);
        assert_eq!(aid.state().reinits, 1);
        // an agreeing matching is an ordinary update
        aid.apply_match(&p, &c, &mut h, 1.51, r);
        assert_eq!(aid.state().match_updates, 1);
    }

    /// A level drive north with surges of ±1.5 m/s² (2 s each), IMU at 100 Hz, fixes at
    /// 5 Hz. `gnss_error` scales the GNSS acceleration (the IMU's specific force is the
    /// truth). Returns the excess estimate and the matching updates.
    fn drive_with_gnss_error(gnss_error: f64) -> (f64, u64) {
        let (p, c, mut h, mut aid) = setup();
        let down = Vec3::new(0.0, 0.0, 1.0);
        let imu = ImuContext {
            at_rest: false,
            still_s: 0.0,
            tilt_var: 1e-6,
        };
        let (mut v_true, mut v_gnss) = (10.0, 10.0);
        for k in 0..12_000 {
            let t = k as f64 * 0.01;
            let a = if (t / 2.0) as u64 % 2 == 0 { 1.5 } else { -1.5 };
            aid.imu_step(t, 0.0, 0.01, &down, &Vec3::new(a, 0.0, -9.8));
            v_true += a * 0.01;
            // an error that changes sign every 1.3 s: as often too large as too small
            let e = if (t / 1.3) as u64 % 2 == 0 {
                gnss_error
            } else {
                -gnss_error
            };
            v_gnss += a * (1.0 + e) * 0.01;
            if k % 20 == 0 && k > 0 {
                let v = Vec3::new(v_gnss, 0.0, 0.0);
                let _ = aid.on_fix(&p, &c, &mut h, t, &v, None, &imu);
            }
        }
        assert!((v_true - 10.0).abs() < 1.0);
        (aid.state().match_excess_var, aid.state().match_updates)
    }

    /// GIVEN matchings whose magnitudes agree within the modelled noise, THEN no excess;
    /// GIVEN a GNSS acceleration 30 % off the IMU's (an error the model leaves out), THEN
    /// the excess estimates it (about (0.3 · 1.5)² per axis) and the matching, weaker,
    /// is still used: the excess does not raise the detection threshold.
    #[test]
    fn the_excess_measures_what_the_model_leaves_out() {
        let (clean, n_clean) = drive_with_gnss_error(0.0);
        assert!(clean < 0.005, "{clean}"); // (negative: less than modelled; used as 0)
        let (noisy, n_noisy) = drive_with_gnss_error(0.3);
        let expected = (0.3f64 * 1.5).powi(2);
        assert!(
            noisy > 0.3 * expected && noisy < 2.0 * expected,
            "{noisy} vs {expected}"
        );
        assert!(
            n_clean > 100 && n_noisy > n_clean / 2,
            "{n_clean} {n_noisy}"
        );
    }

    #[test]
    fn history_interpolates_and_forgets() {
        let p = Params::default();
        let mut aid = HeadingAid::<f64>::new(&p);
        let down = Vec3::new(0.0, 0.0, 1.0);
        let f = Vec3::new(1.0, 0.0, -9.8); // 1 m/s² forward, level
        for k in 0..=100 {
            aid.imu_step(k as f64 * 0.01, 0.0, 0.01, &down, &f);
        }
        let (a, b) = (aid.at(0.2), aid.at(0.7));
        let (a, b) = (a.map(|s| s.force_int_m_s[0]), b.map(|s| s.force_int_m_s[0]));
        let d = b.unwrap_or(f64::NAN) - a.unwrap_or(f64::NAN);
        assert!((d - 0.5).abs() < 1e-9, "{d}");
        assert!(aid.at(-1.0).is_none());
        aid.clear_history();
        assert!(aid.at(0.5).is_none());
    }
}
