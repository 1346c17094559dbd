//! The cascade (ALGORITHM.md §7): detector → tilt → gyro bias → heading.

use crate::alignment::{AlignmentState, FitNoise, MotionAlignment};
use crate::detector::{AccelDetector, DetectorState};
use crate::diagnostics::{Counters, Flags, Internals, HEADING_VALID_MAX_SIGMA_RAD};
use crate::gyro_bias::{FixContext, GyroBiasFilter, GyroBiasState, MotionInput};
use crate::heading::{GnssOutcome, GnssReject, HeadingFilter, HeadingState};
use crate::heading_aid::{level_gravity, HeadingAid, HeadingAidState, ImuContext};
use crate::math::{nav_to_sensor, quat_from_euler, wrap_pi, Vec3};
use crate::params::{Coefficients, GyroInterpolation, ParamError, Params, Platform};
use crate::real::Real;
use crate::rest::{RestDetector, RestState};
use crate::tilt::{TiltFilter, TiltState};

/// GNSS acceleration is differenced only from fixes at most this far apart, s.
const GNSS_ACCEL_MAX_SPACING_S: f64 = 0.5;
/// ... and at least this far (no receiver reports faster than 1 kHz; closer stamps are
/// duplicates whose difference, divided by the spacing, would overflow), s.
const GNSS_ACCEL_MIN_SPACING_S: f64 = 1e-3;
/// ... and used for this long after the newer fix, s.
const GNSS_ACCEL_MAX_AGE_S: f64 = 0.5;

/// Heading variance added per second of a time gap, rad²/s² (the gyro is not
/// integrated across a gap; 0.5 rad/s 1σ of unknown rotation).
const GAP_YAW_RATE_SIGMA_RAD_S: f64 = 0.5;

/// A GNSS speed above this says the unit moves, m/s (10 × a typical 1σ velocity
/// noise): a rest that overlaps such a fix may be a smooth straight acceleration.
const GNSS_REST_MAX_SPEED_M_S: f64 = 0.5;
/// Margin for the GNSS latency when comparing fix times with a rest's span, s.
const GNSS_MOTION_MAX_AGE_S: f64 = 1.0;
/// GNSS velocities faster than this are corrupt, m/s: beyond Earth's escape velocity
/// (11.2 km/s), and receivers stop reporting at 515 m/s (the COCOM export limit). In f32
/// the square of a 1e15 m/s velocity is still finite, and its differences would swamp
/// gravity in the acceleration compensation.
const GNSS_MAX_SPEED_M_S: f64 = 2.0e4;

/// The turning part of the NED kinematic acceleration, `ψ̇ e3 × v = ψ̇ [−v_e, v_n, 0]`,
/// from the heading rate `ψ̇` (rad/s) and the GNSS velocity `v` (m/s) of a fix `age`
/// seconds old, first turned by `ψ̇ · age` to the current time.
fn turn_accel<T: Real>(v: &Vec3<T>, yaw_rate: T, age: T) -> Vec3<T> {
    let turn = yaw_rate * age;
    // second-order cos/sin: the turn since the fix is small (≤ 0.5 s of yaw)
    let (sn, cs) = (turn, T::ONE - T::HALF * turn * turn);
    let (vn, ve) = (cs * v.0[0] - sn * v.0[1], sn * v.0[0] + cs * v.0[1]);
    Vec3::new(-yaw_rate * ve, yaw_rate * vn, T::ZERO)
}

/// Slack `m` of the turn term's rate check against the gyro, rad/s (1.1 °/s: noise, bias).
const TURN_RATE_MARGIN_RAD_S: f64 = 0.02;

/// Fixes averaged by the power estimate of [`UnturnedAccel`] (5 s at 5 Hz).
const UNTURNED_POWER_FIXES: u32 = 25;

/// The horizontal GNSS acceleration that the turn term `ψ̇ e3 × v` does not explain, for the
/// platforms whose kinematic acceleration is not mostly a turn (waves: surge and sway;
/// aircraft: manoeuvres and gusts). Between consecutive fixes `j`, `k` the velocity is
/// turned by the gyro heading change `Δχ` and the rest of the change is kept:
/// `r = (v_k − Rz(Δχ) v_j)/Δt`. Its noise, `2σ_v²/Δt²` per axis, is that of a velocity
/// difference (0.35 m/s² at 5 Hz for 0.05 m/s), so it is scaled by the Wiener gain
/// `max(0, 1 − 2·2σ_v²/Δt² / mean |r|²)`, the mean square over the last
/// [`UNTURNED_POWER_FIXES`] fixes: it passes wave and manoeuvre accelerations that stand out
/// of the noise and little of the noise itself. Added to the turn term of the tilt's GNSS
/// acceleration compensation on those platforms; on every platform, what it leaves of `r`
/// is the adaptive noise's GNSS floor (`adaptive_noise_gnss_floor`).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct UnturnedAccel<T> {
    /// The gain-scaled acceleration of the last fix interval, NED (vertical 0), m/s².
    pub accel_m_s2: Vec3<T>,
    /// Mean square of the unscaled one, m²/s⁴.
    pub mean_sq_m2_s4: T,
    /// Fixes in that mean (up to [`UNTURNED_POWER_FIXES`]).
    pub n: u32,
    /// Gyro heading `χ` at the last fix, rad.
    pub chi_prev_rad: T,
    /// Squared norm of what the compensation leaves of the last interval's unturned
    /// acceleration (all of it where it is not compensated), m²/s⁴.
    pub left_sq_m2_s4: T,
}

impl<T: Real> UnturnedAccel<T> {
    fn new() -> Self {
        UnturnedAccel {
            accel_m_s2: Vec3::zero(),
            mean_sq_m2_s4: T::ZERO,
            n: 0,
            chi_prev_rad: T::ZERO,
            left_sq_m2_s4: T::ZERO,
        }
    }

    /// A fix `v` a time `dt` (s) after `vp`, gyro heading `chi` (rad) at the fix's time;
    /// `noise` is the per-axis variance of the velocity difference, m²/s⁴. With
    /// `compensate` (marine and air) the Wiener-scaled acceleration is removed from the
    /// reading; without (ground) none is, and all of it is left for the floor.
    fn update(&mut self, v: &Vec3<T>, vp: &Vec3<T>, chi: T, dt: f64, noise: T, compensate: bool) {
        let (sn, cs) = wrap_pi(chi - self.chi_prev_rad).sin_cos();
        let idt = T::from_f64(1.0 / dt);
        let r = Vec3::new(
            (v.0[0] - (cs * vp.0[0] - sn * vp.0[1])) * idt,
            (v.0[1] - (sn * vp.0[0] + cs * vp.0[1])) * idt,
            T::ZERO,
        );
        self.n = self.n.saturating_add(1);
        let n = T::from_f64(f64::from(self.n.min(UNTURNED_POWER_FIXES)));
        self.mean_sq_m2_s4 += (r.norm_sq() - self.mean_sq_m2_s4) / n;
        let gain = if self.mean_sq_m2_s4 > T::ZERO {
            (T::ONE - T::TWO * noise / self.mean_sq_m2_s4).max(T::ZERO)
        } else {
            T::ZERO
        };
        let gain = if compensate { gain } else { T::ZERO };
        self.accel_m_s2 = r.scale(gain);
        self.left_sq_m2_s4 = r.norm_sq() * (T::ONE - gain) * (T::ONE - gain);
    }
}

/// χ²₁ 99.9 % gate of the heading against an in-motion alignment's: beyond it the
/// heading (a course taken for it, say) is lost and the fit's replaces it.
const ALIGN_HEADING_GATE: f64 = 10.83;

/// Everything the estimator remembers, as plain data (save/restore with
/// [`Estimator::state`] and [`Estimator::set_state`]).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct State<T> {
    /// Detector window and `k_a`.
    pub detector: DetectorState<T>,
    /// Filter 1.
    pub tilt: TiltState<T>,
    /// Filter 2.
    pub gyro_bias: GyroBiasState<T>,
    /// Filter 3.
    pub heading: HeadingState<T>,
    /// Rest detector (extension).
    pub rest: RestState<T>,
    /// A first valid IMU sample has been seen.
    pub initialised: bool,
    /// Time of the last accepted IMU sample, s.
    pub last_t_s: f64,
    /// Raw gyro of the last accepted sample (held over the next step), rad/s.
    pub last_gyr_rad_s: Vec3<T>,
    /// Down vector of the last accepted sample (roll and pitch for eq. 46).
    pub last_down: Vec3<T>,
    /// Time of the last GNSS fix used, s.
    pub last_gnss_t_s: f64,
    /// Flags of the last sample.
    pub flags: Flags,
    /// Running totals.
    pub counters: Counters,
    /// Last valid GNSS fix `(t_s, NED velocity)`, for the acceleration estimate.
    pub gnss_prev: Option<(f64, Vec3<T>)>,
    /// NED acceleration from the last two fixes `(t_s of the newer fix, m/s²)`.
    pub gnss_accel: Option<(f64, Vec3<T>)>,
    /// Time of the last GNSS fix that reported motion, s.
    pub last_gnss_motion_t_s: f64,
    /// Bound of the adaptive noise from the GNSS acceleration `(t_s, (m/s²)²)`.
    pub gnss_accel_cap: Option<(f64, T)>,
    /// Per-axis variance of that acceleration's velocity-difference noise, (m/s²)².
    pub gnss_accel_noise: T,
    /// Mean of the adaptive noise's GNSS floor over about `bias_motion_window_s`: the
    /// external-acceleration variance a motion window's end readings carry, (m/s²)².
    pub floor_mean: T,
    /// The GNSS acceleration the turn term does not explain (removed from the reading on
    /// the marine and air platforms; what is left of it is the adaptive noise's floor).
    pub gnss_unturned: UnturnedAccel<T>,
    /// The tilt was initialised or re-opened (gap, saturation) and no rest has
    /// confirmed it since.
    pub tilt_lost: bool,
    /// A rest is re-anchoring a lost tilt.
    pub rest_anchored: bool,
    /// Heading aiding (extension, `heading_aid.rs`).
    pub heading_aid: HeadingAidState<T>,
    /// In-motion alignment window (extension, `alignment.rs`).
    pub alignment: AlignmentState<T>,
    /// The in-motion alignment has set the attitude since the tilt was last lost.
    pub aligned: bool,
}

/// The three-filter cascade, generic over `f32`/`f64`.
///
/// ```
/// use cascade_ahrs::{Estimator, Params};
/// let mut est = Estimator::<f64>::new(Params::default(), 0.01).unwrap();
/// for k in 0..200 {
///     // level and at rest: specific force [0, 0, -g] in FRD
///     est.update_imu(k as f64 * 0.01, [0.0; 3], [0.0, 0.0, -9.80665]);
/// }
/// assert!(est.roll_rad().abs() < 1e-6);
/// ```
#[derive(Clone, Debug)]
pub struct Estimator<T: Real> {
    params: Params,
    coeffs: Coefficients<T>,
    detector: AccelDetector<T>,
    tilt: TiltFilter<T>,
    gyro_bias: GyroBiasFilter<T>,
    heading: HeadingFilter<T>,
    rest: RestDetector<T>,
    initialised: bool,
    last_t_s: f64,
    last_gyr: Vec3<T>,
    last_down: Vec3<T>,
    last_gnss_t_s: f64,
    flags: Flags,
    counters: Counters,
    gnss_prev: Option<(f64, Vec3<T>)>,
    gnss_accel: Option<(f64, Vec3<T>)>,
    last_gnss_motion_t_s: f64,
    gnss_accel_cap: Option<(f64, T)>,
    gnss_accel_noise: T,
    floor_mean: T,
    gnss_unturned: UnturnedAccel<T>,
    tilt_lost: bool,
    rest_anchored: bool,
    // heading aiding (extension, heading_aid.rs)
    aid: HeadingAid<T>,
    // in-motion alignment (extension, alignment.rs)
    align: MotionAlignment<T>,
    aligned: bool,
}

impl<T: Real> Estimator<T> {
    /// Validate `params` and convert them for the nominal `sample_period_s` (s).
    ///
    /// The actual step of each sample is taken from its timestamp; the nominal
    /// period sets the per-sample noise, the detector window and the bias window.
    pub fn new(params: Params, sample_period_s: f64) -> Result<Self, ParamError> {
        let coeffs = params.coefficients::<T>(sample_period_s)?;
        let tilt = TiltFilter::new(&params, &coeffs);
        Ok(Estimator {
            params,
            detector: AccelDetector::new(&coeffs),
            tilt,
            gyro_bias: GyroBiasFilter::new(&coeffs),
            heading: HeadingFilter::new(&coeffs),
            rest: RestDetector::default(),
            coeffs,
            initialised: false,
            last_t_s: f64::NEG_INFINITY,
            last_gyr: Vec3::zero(),
            last_down: Vec3::e3(),
            last_gnss_t_s: f64::NEG_INFINITY,
            flags: Flags::empty(),
            counters: Counters::default(),
            gnss_prev: None,
            gnss_accel: None,
            last_gnss_motion_t_s: f64::NEG_INFINITY,
            gnss_accel_cap: None,
            gnss_accel_noise: T::ZERO,
            floor_mean: T::ZERO,
            gnss_unturned: UnturnedAccel::new(),
            tilt_lost: false,
            rest_anchored: false,
            aid: HeadingAid::new(&params),
            align: MotionAlignment::default(),
            aligned: false,
        })
    }

    /// Back to the state right after [`Estimator::new`].
    pub fn reset(&mut self) {
        let c = &self.coeffs;
        self.detector = AccelDetector::new(c);
        self.tilt = TiltFilter::new(&self.params, c);
        self.gyro_bias = GyroBiasFilter::new(c);
        self.heading = HeadingFilter::new(c);
        self.rest = RestDetector::default();
        self.initialised = false;
        self.last_t_s = f64::NEG_INFINITY;
        self.last_gyr = Vec3::zero();
        self.last_down = Vec3::e3();
        self.last_gnss_t_s = f64::NEG_INFINITY;
        self.flags = Flags::empty();
        self.counters = Counters::default();
        self.gnss_prev = None;
        self.gnss_accel = None;
        self.last_gnss_motion_t_s = f64::NEG_INFINITY;
        self.gnss_accel_cap = None;
        self.gnss_accel_noise = T::ZERO;
        self.floor_mean = T::ZERO;
        self.gnss_unturned = UnturnedAccel::new();
        self.tilt_lost = false;
        self.rest_anchored = false;
        self.aid = HeadingAid::new(&self.params);
        self.align.clear();
        self.aligned = false;
    }

    /// The parameters in use.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The converted coefficients in use.
    pub fn coefficients(&self) -> &Coefficients<T> {
        &self.coeffs
    }

    /// One IMU sample at time `t_s` (s): raw gyro `gyr_rad_s` (rad/s) and
    /// accelerometer **specific force** `acc_m_s2` (m/s²), both in the FRD sensor
    /// frame (a level unit at rest reads `[0, 0, −g]`; the estimator negates it, §1.3).
    ///
    /// Never fails: a NaN/infinite value, an all-zero accelerometer or a time not
    /// after the previous sample skips the sample (state untouched) and sets
    /// [`Flags::SAMPLE_SKIPPED`] with the reason. Order of operations: §7.
    pub fn update_imu(&mut self, t_s: f64, gyr_rad_s: [T; 3], acc_m_s2: [T; 3]) -> Flags {
        let gyr = Vec3(gyr_rad_s);
        let acc = Vec3(acc_m_s2);
        let mut flags = self.flags;
        // per-sample bits start cleared; the state bits carry over
        let per_sample = [
            Flags::GNSS_USED,
            Flags::GNSS_DEWEIGHTED,
            Flags::GNSS_REJECTED,
            Flags::SAMPLE_SKIPPED,
            Flags::GAP,
            Flags::BIAS_UPDATED,
            Flags::BIAS_UPDATE_GATED,
            Flags::TILT_UPDATE_REJECTED,
            Flags::SKIP_NON_FINITE,
            Flags::SKIP_ZERO_ACCEL,
            Flags::SKIP_NON_INCREASING_TIME,
            Flags::SATURATED,
            Flags::TILT_REOPENED,
            Flags::HEADING_REINIT,
            Flags::MOTION_ALIGNED,
        ]
        .iter()
        .fold(0u32, |m, f| m | f.0);
        flags.0 &= !per_sample;
        // |acc|² must neither overflow (counted as non-finite) nor underflow to zero
        // (counted as zero): either would normalise the down vector to 0 or NaN.
        let acc_sq = acc.norm_sq();
        // So must |gyr|² (with the range check disabled, a huge rate made the step NaN).
        let skip = if !t_s.is_finite() || !gyr.norm_sq().is_finite() || !acc_sq.is_finite() {
            self.counters.skipped_non_finite += 1;
            Some(Flags::SKIP_NON_FINITE)
        } else if acc_sq == T::ZERO {
            self.counters.skipped_zero_accel += 1;
            Some(Flags::SKIP_ZERO_ACCEL)
        } else if self.initialised && !(t_s > self.last_t_s) {
            self.counters.skipped_non_increasing_time += 1;
            Some(Flags::SKIP_NON_INCREASING_TIME)
        } else {
            None
        };
        if let Some(reason) = skip {
            flags = flags | Flags::SAMPLE_SKIPPED | reason;
            self.flags = flags;
            return flags;
        }
        self.counters.imu_used += 1;
        let c = &self.coeffs;
        let p = &self.params;
        let y = -acc; // §1.3: y = −f

        // saturation: |v_i| ≥ range on any axis (an infinite range never matches)
        let gyro_saturated = gyr.0.iter().any(|v| v.abs() >= c.gyro_range);
        let accel_saturated = acc.0.iter().any(|v| v.abs() >= c.accel_range);
        if gyro_saturated || accel_saturated {
            self.counters.saturated += 1;
            flags.set(Flags::SATURATED, true);
        }
        // A saturated axis is taken at the range, as the sensor itself reports it: a
        // corrupt, huge (finite) value would overflow the step's rotation to NaN.
        let gyr = if gyro_saturated {
            let r = c.gyro_range;
            Vec3(gyr.0.map(|v| v.clamp(-r, r)))
        } else {
            gyr
        };

        if !self.initialised {
            // §8: x⁺_0 = y/|y|, P1_0, a⁺_0 = 0, b⁺_0 = 0, ψ held at 0 until GNSS.
            self.tilt.initialise(p, c, &y);
            // one reading need not be gravity (a start in motion): the first rest anchors it
            self.tilt_lost = true;
            let alpha = self.detector.update(c, t_s, y.norm());
            self.detector.ka(c, p.ka_rule);
            let ev =
                self.gyro_bias
                    .step(p, c, T::ZERO, &Vec3::zero(), &y, &Vec3::zero(), alpha, None);
            let _ = ev;
            self.initialised = true;
            self.last_t_s = t_s;
            self.last_gyr = gyr;
            self.last_down = self.tilt.down();
            flags.set(Flags::TILT_INITIALISED, true);
            flags.set(Flags::ACCEL_DETECTED, alpha);
            flags.set(
                Flags::BIAS_WINDOW_ACTIVE,
                self.gyro_bias.state().window.active,
            );
            self.flags = flags;
            return flags;
        }

        let dt_s = t_s - self.last_t_s;
        let gap = dt_s > c.max_gap_s;
        let dt = T::from_f64(dt_s);
        // A gap or a saturated gyro: the rotation over the step is unknown (up to the
        // gap's plausible rate, or the range over the step), so the covariances open by
        // that angle and the windows that assumed a known rotation restart.
        let lost_angle = if gap {
            self.counters.gaps += 1;
            flags.set(Flags::GAP, true);
            self.detector.clear_window();
            Some(GAP_YAW_RATE_SIGMA_RAD_S * dt_s)
        } else if gyro_saturated {
            Some(c.gyro_range.to_f64() * dt_s)
        } else {
            None
        };
        if let Some(angle) = lost_angle {
            // (a gap is not integrated: the held gyro says nothing about its rotation)
            let var = T::from_f64(angle * angle);
            if !self.flags.contains(Flags::SATURATED) || gap {
                self.counters.tilt_reopened += 1;
            }
            flags.set(Flags::TILT_REOPENED, true);
            self.tilt.reopen(var.max(c.tilt_init_var));
            self.tilt_lost = true;
            self.gyro_bias.abandon_window();
            self.rest.clear();
            self.heading.inflate(var);
            // lost again: a new alignment may set it
            self.align.clear();
            self.aligned = false;
        }
        if accel_saturated {
            self.gyro_bias.abandon_window();
            self.rest.clear();
            self.align.clear();
        }

        // The rate over the step: ω_{k−1} held (paper), the midpoint of ω_{k−1} and ω_k, or ω_k.
        let w_step = match p.gyro_interpolation {
            GyroInterpolation::Previous => self.last_gyr,
            GyroInterpolation::Midpoint => (self.last_gyr + gyr).scale(T::HALF),
            GyroInterpolation::Current => gyr,
            // rotation vector of a linearly varying rate over the step, divided by Δt:
            // (ω₀ + ω₁)/2 + Δt (ω₀ × ω₁)/12 (the second-order "coning" term)
            GyroInterpolation::Coning => {
                (self.last_gyr + gyr).scale(T::HALF)
                    + self.last_gyr.cross(&gyr).scale(dt / T::from_f64(12.0))
            }
        };
        // 1–2. detector and k_a (§4, eq. 28)
        let alpha = self.detector.update(c, t_s, y.norm());
        let ka = self.detector.ka(c, p.ka_rule);
        // 3. filter 1 predict with ω̂ = ω_G,k−1 − b̂_{k−1} (R-06); b̂ includes the
        //    heading filter's residual z bias when the 2-state heading filter is on.
        let b_prev = Vec3(self.gyro_bias_rad_s());
        if !gap {
            let w_hat = w_step - b_prev;
            self.tilt.predict(p, c, &w_hat, dt, &self.gyro_bias.cov());
        }
        // 4–5. filter 1 update, a⁺, roll/pitch (eqs. 20–29, 2, 3)
        // Optional GNSS acceleration compensation (extension): y + Cᵀaⁿ = g x.
        let compensated = p.gnss_accel_compensation
            && self.heading.state().initialised
            && matches!(self.gnss_accel, Some((ta, _)) if t_s - ta < GNSS_ACCEL_MAX_AGE_S);
        // The age of a fix's velocity: that of its stamp plus `gnss_latency_s`, and only
        // for a fix no later than now and no older than the acceleration may be (a fix
        // stamped 8e14 s ahead turned the velocity into NaN; found by fuzzing).
        let latency = p.gnss_latency_s;
        let turn_age_ok =
            |tv: f64| (0.0..=GNSS_ACCEL_MAX_AGE_S + latency).contains(&(t_s - tv + latency));
        // A body-fixed velocity turns no faster than the body: a heading rate beyond twice
        // the gyro's (`ψ̇² > 4|ω̂|² + m²`, no square root) is the ZYX yaw flipping through
        // pitch ±90° (by π in one step), not a turn, and the turn term is left out for
        // that step
        let yaw_rate = self.heading.state().yaw_rate_rad_s;
        let margin = T::from_f64(TURN_RATE_MARGIN_RAD_S);
        let turning =
            yaw_rate * yaw_rate <= T::from_f64(4.0) * (w_step - b_prev).norm_sq() + margin * margin;
        let y_tilt = match self.gnss_accel {
            Some((_, an)) if compensated => {
                let an = match self.gnss_prev {
                    // the velocity is that of `gnss_latency_s` before its stamp: turned
                    // over that age too
                    Some((tv, v)) if p.gnss_accel_turn_rate && turn_age_ok(tv) && turning => {
                        turn_accel(&v, yaw_rate, T::from_f64(t_s - tv + p.gnss_latency_s))
                            + self.gnss_unturned.accel_m_s2
                    }
                    _ => an,
                };
                y + nav_to_sensor(&self.tilt.down(), self.heading.yaw(), &an)
            }
            _ => y,
        };
        // With GNSS velocity arriving, the low-pass is bypassed unless configured
        // otherwise: a vehicle's sustained accelerations are better handled by the
        // adaptive noise reacting to the raw innovation (docs/extensions.md).
        let gnss_aided = matches!(self.gnss_prev, Some((tg, _)) if t_s - tg < GNSS_ACCEL_MAX_AGE_S);
        let use_lowpass = p.accel_lowpass_with_gnss || !gnss_aided;
        // A confirmed rest is gravity alone only where something tells it from a smooth
        // straight acceleration, which the gyro and the accelerometer cannot (a level
        // aircraft speeding up reads as a rest): GNSS fixes arriving that reported no
        // motion during the rest, or a tilt already lost (re-opened after a gap or
        // saturation), which any reading improves. (GNSS lags: a fix may describe up to
        // GNSS_MOTION_MAX_AGE_S ago.)
        let gnss_moving = t_s - self.last_gnss_motion_t_s
            < self.rest.span_s(c.dt).to_f64() + GNSS_MOTION_MAX_AGE_S;
        let rest_reading = if p.rest_tilt_trust
            && (gnss_aided || self.tilt_lost)
            && !gnss_moving
            && self.rest.continues(c, &gyr, &self.gyro_bias.bias(), &y)
        {
            self.rest.mean_reading()
        } else {
            None
        };
        let at_rest = rest_reading.is_some();
        if self.rest_anchored && !at_rest {
            // the rest that re-anchored a lost tilt has ended
            self.rest_anchored = false;
            self.tilt_lost = false;
        }
        // The kinematic acceleration GNSS saw bounds the external acceleration the
        // adaptive noise may assume: its magnitude needs no heading. Beyond it, the
        // innovation is the state's own error and must not raise the noise.
        let noise_cap = match self.gnss_accel_cap {
            Some((ta, cap)) if p.adaptive_noise_gnss_cap && t_s - ta < GNSS_ACCEL_MAX_AGE_S => cap,
            _ => T::from_f64(f64::INFINITY),
        };
        // The GNSS acceleration that is not removed from the reading (all of it without a
        // heading; with one, what the turn term does not explain) is external
        // acceleration the reading surely holds: its magnitude (per axis) is also the
        // adaptive noise's floor.
        let noise_floor = match self.gnss_accel {
            Some((ta, an)) if p.adaptive_noise_gnss_floor && t_s - ta < GNSS_ACCEL_MAX_AGE_S => {
                // with the turn term: what no turn explains, from the fix interval itself
                // (the gyro's heading change over it), less what the compensation removes
                let left_sq = match (compensated, self.gnss_prev) {
                    (true, Some((tv, _))) if p.gnss_accel_turn_rate && turn_age_ok(tv) => {
                        self.gnss_unturned.left_sq_m2_s4
                    }
                    (true, _) => T::ZERO,
                    (false, _) => an.norm_sq(),
                };
                // less what the velocity noise alone would give (per axis)
                (left_sq * T::from_f64(1.0 / 3.0) - self.gnss_accel_noise)
                    .max(T::ZERO)
                    .min(noise_cap)
            }
            _ => T::ZERO,
        };
        if noise_cap.is_finite() && p.bias_motion_window_s > 0.0 {
            // the mean over about a motion window of the GNSS acceleration (per axis, less
            // the velocity noise's): the external acceleration a reading at any one instant
            // of the motion holds (the window's two ends). All of it, compensated or not:
            // the motion windows read the uncompensated reading (with the compensation's
            // remainder instead, the marine platform's windows were sure of a 10 s wave
            // window and took the bias 1 °/s off).
            let raw_floor = match self.gnss_accel {
                Some((ta, an)) if t_s - ta < GNSS_ACCEL_MAX_AGE_S => {
                    (an.norm_sq() * T::from_f64(1.0 / 3.0) - self.gnss_accel_noise)
                        .max(T::ZERO)
                        .min(noise_cap)
                }
                _ => T::ZERO,
            };
            let b = (dt_s / p.bias_motion_window_s).min(1.0);
            self.floor_mean += (raw_floor - self.floor_mean) * T::from_f64(b);
        }
        if !accel_saturated {
            let up = self.tilt.update(
                p,
                c,
                &rest_reading.unwrap_or(y_tilt),
                ka,
                alpha,
                use_lowpass,
                at_rest,
                noise_cap,
                noise_floor,
            );
            flags.set(Flags::TILT_UPDATE_REJECTED, !up.applied);
            if at_rest && up.applied {
                // the rest re-anchors the tilt; it stays trusted until it ends
                self.rest_anchored = true;
            }
            if up.reopened {
                if !self.flags.contains(Flags::TILT_REOPENED) {
                    self.counters.tilt_reopened += 1;
                }
                flags.set(Flags::TILT_REOPENED, true);
            }
        }
        // 6. filter 2 (§5)
        let dt_bias = if gap { T::ZERO } else { dt };
        let bias_before = self.gyro_bias.bias();
        // motion windows: the vibration low-passed reading and the tilt filter's
        // external-acceleration variance (bounded by GNSS where it is present), at least
        // the mean GNSS floor (the variance now may be that of a quiet instant, or of a
        // start before any fix)
        let ts = self.tilt.state();
        let motion =
            (!gap && !gyro_saturated && !accel_saturated && !at_rest).then_some(MotionInput {
                y_m_s2: if ts.accel_vibration_valid {
                    ts.accel_vibration_m_s2
                } else {
                    y
                },
                var_m2_s4: ts.adaptive_noise.max(self.floor_mean),
            });
        // (after a gap or a saturated reading the mean window was abandoned above)
        if !gap && !accel_saturated {
            self.gyro_bias.step_mean(c, dt, &w_step, &y);
        }
        let ev = self.gyro_bias.step(
            p,
            c,
            dt_bias,
            &w_step,
            &y,
            &self.tilt.state().accel_ext_m_s2,
            // a saturated reading neither ends nor opens a window as if it were gravity
            alpha || accel_saturated,
            motion,
        );
        if ev.updated {
            self.counters.bias_updates += 1;
            if c.tilt_bias_horizon_s > T::ZERO {
                let delta = self.gyro_bias.bias() - bias_before;
                self.tilt
                    .inflate_for_bias_change(&delta, c.tilt_bias_horizon_s);
            }
        }
        if ev.skipped {
            self.counters.bias_windows_skipped += 1;
        }
        if ev.gated {
            self.counters.bias_updates_gated += 1;
        }
        // 6b. rest detection feeding filter 2 (extension, rest.rs)
        let mut rest_updated = false;
        if p.rest_detection && !gap && !gyro_saturated && !accel_saturated {
            let b = self.gyro_bias.bias();
            if let Some(m) = self.rest.update(c, &gyr, &b, &y, dt) {
                rest_updated = self
                    .gyro_bias
                    .rest_update(c, &m.mean_gyr_rad_s, m.duration_s);
                if rest_updated {
                    self.counters.rest_updates += 1;
                }
            }
        }
        // 6c. in-motion alignment: the specific force carried by the corrected gyro
        // (alignment.rs); a rest holds no horizontal acceleration and anchors the tilt
        if self.rest.at_rest() {
            self.align.clear();
        } else if !gap && !gyro_saturated && !accel_saturated {
            let w_hat = w_step - self.gyro_bias.bias();
            // the mean force of the latency, only while an alignment may run
            let latency = if p.gnss_latency_s > 0.0 && self.aligning() {
                T::from_f64(p.gnss_latency_s)
            } else {
                T::ZERO
            };
            self.align.imu_step(&w_hat, dt, &acc, latency);
        }
        // 7. filter 3 predict with ω̂' = ω_G,k−1 − b̂_k and φ_{k−1}, θ_{k−1} (eq. 46)
        if !gap {
            let w_hat = w_step - self.gyro_bias.bias();
            let pbzz = self.gyro_bias.cov().0[2][2];
            self.heading.predict_from_down(
                p,
                c,
                &w_hat,
                &self.last_down,
                Some(&self.tilt.down()),
                dt,
                pbzz,
            );
        }
        // 7b. heading aiding: gyro heading and integrated level specific force (heading_aid.rs)
        if gap {
            self.aid.clear_history();
        } else {
            let rate = self.heading.state().yaw_rate_rad_s;
            self.aid.imu_step(t_s, rate, dt, &self.tilt.down(), &acc);
        }
        self.last_down = self.tilt.down();
        self.last_t_s = t_s;
        self.last_gyr = gyr;
        flags.set(Flags::ACCEL_DETECTED, alpha);
        flags.set(Flags::BIAS_UPDATED, ev.updated || rest_updated);
        flags.set(Flags::AT_REST, self.rest.at_rest());
        flags.set(Flags::BIAS_UPDATE_GATED, ev.gated);
        flags.set(
            Flags::BIAS_WINDOW_ACTIVE,
            self.gyro_bias.state().window.active,
        );
        self.set_heading_flags(&mut flags);
        self.flags = flags;
        flags
    }

    /// Whether the in-motion alignment may set the attitude: on, and the tilt lost and
    /// not aligned since (a fix clears its window otherwise).
    fn aligning(&self) -> bool {
        self.params.motion_alignment && self.tilt_lost && !self.aligned
    }

    /// The in-motion alignment's fix (alignment.rs): while the tilt is lost (not anchored
    /// by a rest) and not aligned since, add the fix's interval and apply a fit that is
    /// good enough: roll and pitch, and the heading unless it is surer already and agrees.
    fn motion_align(&mut self, t_s: f64, v: &Vec3<T>, flags: &mut Flags) {
        if !self.aligning() {
            self.align.clear();
            return;
        }
        let c = &self.coeffs;
        let noise = FitNoise {
            vel_var: c.gnss_vel_var,
            // N_a² = (N_a²/Δt) Δt
            force_var_per_s: c.accel_var * c.dt,
            bias_var: self.gyro_bias.cov().trace() / T::from_f64(3.0),
            g: c.g,
        };
        // the fix's velocity is that of `gnss_latency_s` before its stamp
        let latency = self.params.gnss_latency_s;
        let Some(fit) = self
            .align
            .on_fix(t_s - latency, v, &noise, T::from_f64(latency))
        else {
            return;
        };
        let d = fit.dcm.0;
        // the down vector in the sensor frame is the third row of C (sensor → NED)
        let down = Vec3(d[2]);
        // A fit of the window that opened at the first fix since the tilt was lost covers
        // all the GNSS has seen since; the state holds only readings that each include an
        // unknown acceleration (the first of them its start): it starts again from the
        // fit. After a window that restarted, the state has had other GNSS measurements
        // too: it keeps its memory and takes the fit as a gravity measurement (which
        // opens its covariance if they disagree); so it takes an early fit of the tilt
        // alone, which gravity has fixed before the velocity changes fix the heading.
        if fit.first_window && !fit.tilt_only {
            self.tilt.align(&self.params, &down, fit.tilt_var);
        } else {
            let g = self.coeffs.g;
            self.tilt.update_gravity(
                &self.params,
                &self.coeffs,
                &down.scale(g),
                g * g * fit.tilt_var,
            );
        }
        self.last_down = self.tilt.down();
        if fit.tilt_only {
            return;
        }
        let yaw = d[1][0].atan2(d[0][0]);
        let hv = self.heading.variance();
        let miss = wrap_pi(yaw - self.heading.yaw());
        if !self.heading.state().initialised
            || fit.heading_var < hv
            || miss * miss > T::from_f64(ALIGN_HEADING_GATE) * (fit.heading_var + hv)
        {
            self.heading.initialise_at(yaw, fit.heading_var);
        }
        self.aligned = true;
        self.counters.motion_alignments += 1;
        flags.set(Flags::MOTION_ALIGNED, true);
    }

    /// The heading and its variance for filter 2's GNSS mean windows, when it says more
    /// than nothing. A horizontal acceleration of unknown direction is noise of variance
    /// `|a|²/2` per axis, one turned by a heading of variance `σ²` leaves `|a|² σ²`: the
    /// heading is given while `σ² < 1/2` rad². On the ground the course is taken for the
    /// heading itself, so a course-born heading may be off by what the courses scatter
    /// beyond their noise (sway, sideslip: the course noise's measured excess), which its
    /// variance is given; on a vessel or an aircraft the course only measures the heading
    /// less its estimated offset.
    fn mean_window_heading(&self) -> Option<(T, T)> {
        let excess = match self.params.platform {
            Platform::Ground => self.aid.state().course_excess_var.max(T::ZERO),
            Platform::Marine | Platform::Air => T::ZERO,
        };
        let var = self.heading.variance() + excess;
        (self.heading.state().initialised && var < T::HALF).then(|| (self.heading.yaw(), var))
    }

    fn set_heading_flags(&self, flags: &mut Flags) {
        let hs = self.heading.state();
        flags.set(Flags::HEADING_INITIALISED, hs.initialised);
        flags.set(
            Flags::HEADING_VALID,
            hs.initialised
                && self.heading.variance().to_f64()
                    < HEADING_VALID_MAX_SIGMA_RAD * HEADING_VALID_MAX_SIGMA_RAD,
        );
    }

    /// One GNSS velocity fix at time `t_s` (s), NED velocity `vel_ned_m_s` (m/s).
    ///
    /// Call it after the [`Estimator::update_imu`] of the first IMU sample whose
    /// time is at or after the fix time (§7, multirate). Returns whether the fix
    /// was used and, if not, why.
    pub fn update_gnss(&mut self, t_s: f64, vel_ned_m_s: [T; 3]) -> GnssOutcome {
        self.update_gnss_with_accuracy(t_s, vel_ned_m_s, T::from_f64(f64::NAN))
    }

    /// [`Estimator::update_gnss`] with the receiver's speed accuracy (1σ, m/s; NaN or
    /// ≤ 0 when unknown): no course below 3× it, and `σ_v = max(σ_v, accuracy)`.
    pub fn update_gnss_with_accuracy(
        &mut self,
        t_s: f64,
        vel_ned_m_s: [T; 3],
        speed_acc_m_s: T,
    ) -> GnssOutcome {
        let v = Vec3(vel_ned_m_s);
        // A speed whose square overflows is as invalid as a non-finite one (it would turn
        // the course noise and the velocity differences into 0·∞ = NaN), and so is one
        // no vehicle reaches.
        let max_speed = T::from_f64(GNSS_MAX_SPEED_M_S);
        let valid = t_s.is_finite() && v.norm_sq() <= max_speed * max_speed;
        let out = if !valid {
            GnssOutcome::Rejected(GnssReject::InvalidInput)
        } else if !self.initialised {
            GnssOutcome::Rejected(GnssReject::NotInitialised)
        } else if t_s <= self.last_gnss_t_s {
            GnssOutcome::Rejected(GnssReject::OutOfOrder)
        } else {
            // heading aiding: gates, acceleration matching, offset, latency (heading_aid.rs);
            // the filter's own tilt variance (that of the per-sample gains)
            let (_, (sr, sp)) = self
                .tilt
                .roll_pitch_with_filter_sigma(self.coeffs.accel_bias_tilt_var);
            let imu = ImuContext {
                at_rest: self.rest.at_rest(),
                still_s: self.rest.span_s(self.coeffs.dt),
                tilt_var: sr * sr + sp * sp,
            };
            let out = self.aid.on_fix(
                &self.params,
                &self.coeffs,
                &mut self.heading,
                t_s,
                &v,
                Some(speed_acc_m_s),
                &imu,
            );
            self.counters.accel_match_updates = self.aid.state().match_updates;
            self.counters.heading_reinits = self.aid.state().reinits;
            out
        };
        // a fix newer than the last valid one (the mean windows' halves end at fixes)
        let in_order = self.gnss_prev.map_or(true, |(tp, _)| t_s > tp);
        // An older fix must not become the previous one: a fix stamped −1.8e308 s made the
        // turn term's age overflow to NaN (found by fuzzing).
        if valid && in_order {
            let still = T::from_f64(GNSS_REST_MAX_SPEED_M_S);
            if v.norm_sq() > still * still {
                self.last_gnss_motion_t_s = t_s;
            }
            // the gyro heading at the fix's own time (stamp less latency, from the heading
            // aid's history), not at the sample it is applied after: a fix applied a
            // sample later must not see that sample's turn as unturned acceleration
            let chi = self
                .aid
                .at(t_s - self.params.gnss_latency_s)
                .map_or(self.aid.state().now.chi_rad, |f| f.chi_rad);
            if let Some((tp, vp)) = self.gnss_prev {
                let dt = t_s - tp;
                if (GNSS_ACCEL_MIN_SPACING_S..=GNSS_ACCEL_MAX_SPACING_S).contains(&dt) {
                    let a = (v - vp).scale(T::ONE / T::from_f64(dt));
                    // per-axis variance of the acceleration GNSS allows: the larger of the
                    // last two differences (an onset lags by up to a fix interval), spread
                    // over three axes, plus the differencing noise 2 σ_v²/Δt² (σ_v per axis)
                    let last = match self.gnss_accel {
                        Some((tl, al)) if t_s - tl <= 2.0 * GNSS_ACCEL_MAX_SPACING_S => {
                            al.norm_sq()
                        }
                        _ => T::ZERO,
                    };
                    let noise = T::TWO * self.coeffs.gnss_vel_var / T::from_f64(dt * dt);
                    let cap = a.norm_sq().max(last) * T::from_f64(1.0 / 3.0) + noise;
                    self.gnss_accel_cap = Some((t_s, cap));
                    self.gnss_accel_noise = noise;
                    self.gnss_accel = Some((t_s, a));
                    let compensate = self.params.platform != Platform::Ground;
                    self.gnss_unturned
                        .update(&v, &vp, chi, dt, noise, compensate);
                }
            }
            self.gnss_prev = Some((t_s, v));
            self.gnss_unturned.chi_prev_rad = chi;
        }
        let mut flags = self.flags;
        if self.initialised && in_order && valid {
            self.motion_align(t_s, &v, &mut flags);
            // filter 2's GNSS mean windows (gyro_bias.rs)
            let ctx = FixContext {
                down: self.tilt.down(),
                vel_var: self.coeffs.gnss_vel_var,
                heading: self.mean_window_heading(),
            };
            let bias_before = self.gyro_bias.bias();
            let out = self
                .gyro_bias
                .mean_fix(&self.params, &self.coeffs, t_s, &v, &ctx);
            let ev = out.event;
            if let Some((y, r)) = out.gravity {
                if self.params.tilt_gnss_window {
                    self.tilt.update_gravity(&self.params, &self.coeffs, &y, r);
                }
            }
            // the level error of the last acceleration-matching interval (heading_aid.rs)
            let hv = self.heading.variance();
            if self.params.tilt_accel_match
                && self.heading.state().initialised
                && hv.to_f64() < HEADING_VALID_MAX_SIGMA_RAD * HEADING_VALID_MAX_SIGMA_RAD
            {
                let yaw = self.heading.yaw();
                let offset = wrap_pi(yaw - self.aid.state().now.chi_rad);
                let vel_var = self.coeffs.gnss_vel_var;
                if let Some((r, var)) =
                    self.aid
                        .level_residual(&self.params, &self.coeffs, vel_var, offset, hv)
                {
                    let y = level_gravity(&self.tilt.down(), yaw, self.coeffs.g, r);
                    self.tilt.update_level(&self.params, &self.coeffs, &y, var);
                }
            }
            if ev.updated {
                self.counters.bias_updates += 1;
                flags.set(Flags::BIAS_UPDATED, true);
                if self.coeffs.tilt_bias_horizon_s > T::ZERO {
                    let delta = self.gyro_bias.bias() - bias_before;
                    self.tilt
                        .inflate_for_bias_change(&delta, self.coeffs.tilt_bias_horizon_s);
                }
            }
            if ev.gated {
                self.counters.bias_updates_gated += 1;
                flags.set(Flags::BIAS_UPDATE_GATED, true);
            }
        }
        if self.aid.state().reinit_last {
            flags.set(Flags::HEADING_REINIT, true);
        }
        match out {
            GnssOutcome::Used { deweighted, .. } => {
                self.last_gnss_t_s = t_s;
                self.counters.gnss_used += 1;
                flags.set(Flags::GNSS_USED, true);
                flags.set(Flags::GNSS_DEWEIGHTED, deweighted);
            }
            GnssOutcome::Rejected(_) => {
                self.counters.gnss_rejected += 1;
                flags.set(Flags::GNSS_REJECTED, true);
            }
        }
        self.set_heading_flags(&mut flags);
        self.flags = flags;
        out
    }

    /// Roll φ, rad (eq. 2).
    pub fn roll_rad(&self) -> T {
        crate::math::roll_pitch_from_down(&self.tilt.down()).0
    }
    /// Pitch θ, rad (eq. 3, R-05).
    pub fn pitch_rad(&self) -> T {
        crate::math::roll_pitch_from_down(&self.tilt.down()).1
    }
    /// Heading ψ, rad, clockwise from North in (−π, π]. Before the first GNSS
    /// course it is the gyro integration from 0 (see [`Flags::HEADING_INITIALISED`]).
    pub fn yaw_rad(&self) -> T {
        self.heading.yaw()
    }
    /// `((roll, pitch), (σ_roll, σ_pitch))`, rad. The σ include the unestimated
    /// accelerometer bias (`accel_bias_sigma_m_s2`) besides the filter covariance.
    pub fn roll_pitch_with_sigma_rad(&self) -> ((T, T), (T, T)) {
        self.tilt
            .roll_pitch_with_sigma(self.coeffs.accel_bias_tilt_var)
    }
    /// Course-to-heading offset `ψ − course` (for a ground vehicle the IMU's mount yaw)
    /// and its 1σ, rad (extension, `heading_aid.rs`; the prior while not estimated).
    pub fn mount_yaw_rad(&self) -> (T, T) {
        self.aid.offset()
    }
    /// 1σ of the ZYX yaw [`Estimator::yaw_rad`], rad (π before initialisation, at most π): the heading
    /// filter's σ (the attitude's rotation about the vertical) and the roll's through
    /// `δψ = ε_D + sin θ δφ`, `σ² = P_ψ + sin²θ σ_φ²`. Near pitch ±90° the roll, and with it
    /// the ZYX yaw, is ill-defined and this σ says so; [`Flags::HEADING_VALID`] says whether
    /// the rotation about the vertical is known (the heading filter's σ alone).
    pub fn yaw_sigma_rad(&self) -> T {
        self.yaw_sigma_with(|| self.roll_pitch_with_sigma_rad().1 .0)
    }
    /// `((roll, pitch), (σ_roll, σ_pitch, σ_yaw))`, rad: [`Estimator::roll_pitch_with_sigma_rad`]
    /// and [`Estimator::yaw_sigma_rad`] together, the roll σ formed once (an output row's).
    pub fn roll_pitch_with_sigmas_rad(&self) -> ((T, T), (T, T, T)) {
        let (angles, (sr, sp)) = self.roll_pitch_with_sigma_rad();
        (angles, (sr, sp, self.yaw_sigma_with(|| sr)))
    }
    /// [`Estimator::yaw_sigma_rad`] with the roll σ from `roll_sigma` (called only once the
    /// heading is initialised).
    fn yaw_sigma_with(&self, roll_sigma: impl FnOnce() -> T) -> T {
        let s = self.heading.sigma();
        let d = self.tilt.down();
        let n2 = d.norm_sq();
        if !(self.heading.state().initialised && n2 > T::ZERO) {
            return s;
        }
        let s2_theta = d.0[0] * d.0[0] / n2;
        let sr = roll_sigma();
        // no angle is less known than a σ of π
        let v = (s * s + s2_theta * sr * sr).min(T::PI * T::PI);
        if v.is_finite() {
            v.sqrt()
        } else {
            s
        }
    }
    /// Hamilton quaternion `[w, x, y, z]` of the sensor→NED rotation.
    pub fn quaternion(&self) -> [T; 4] {
        let (roll, pitch) = crate::math::roll_pitch_from_down(&self.tilt.down());
        quat_from_euler(roll, pitch, self.yaw_rad())
    }
    /// Unit down direction in the sensor frame, `x = Cᵀe3` (the tilt state).
    /// Independent of the sensor mounting: valid for any sensor frame.
    pub fn down_sensor(&self) -> [T; 3] {
        self.tilt.down().0
    }
    /// Gyro bias estimate, rad/s, sensor axes: filter 2's estimate plus, with the
    /// 2-state heading filter, its residual z bias learnt from the GNSS course.
    pub fn gyro_bias_rad_s(&self) -> [T; 3] {
        let mut b = self.gyro_bias.bias().0;
        b[2] += self.heading.state().bias_z_rad_s;
        b
    }
    /// Gyro bias 1σ per axis, rad/s (for z, the heading filter's residual σ once a
    /// GNSS course has initialised it with the 2-state heading filter).
    pub fn gyro_bias_sigma_rad_s(&self) -> [T; 3] {
        let p = self.gyro_bias.cov();
        let mut s = [0, 1, 2].map(|i| p.0[i][i].max(T::ZERO).sqrt());
        let hs = self.heading.state();
        if self.params.heading_bias_state && hs.initialised {
            s[2] = s[2].min(hs.cov[1][1].max(T::ZERO).sqrt());
        }
        s
    }
    /// Estimated kinematic acceleration in the sensor frame, `Cᵀaⁿ = −a⁺`, m/s².
    pub fn external_accel_m_s2(&self) -> [T; 3] {
        (-self.tilt.state().accel_ext_m_s2).0
    }
    /// Flags of the last sample.
    pub fn flags(&self) -> Flags {
        self.flags
    }
    /// Running totals.
    pub fn counters(&self) -> &Counters {
        &self.counters
    }
    /// Internal signals for plots.
    pub fn internals(&self) -> Internals<T> {
        let ts = self.tilt.state();
        let bs = self.gyro_bias.state();
        let hs = self.heading.state();
        Internals {
            adaptive_noise_m2_s4: ts.adaptive_noise,
            tilt_innovation_m_s2: ts.innovation_m_s2,
            detector_rms_m_s2: self.detector.rms_m_s2(),
            ka: self.detector.state().ka,
            bias_window_active: bs.window.active,
            bias_window_elapsed_s: bs.window.elapsed_s,
            bias_innovation_m_s2: bs.innovation_m_s2,
            heading_innovation_rad: hs.innovation_rad,
            heading_innovation_var_rad2: hs.innovation_var_rad2,
            yaw_rate_rad_s: hs.yaw_rate_rad_s,
            heading_bias_z_rad_s: hs.bias_z_rad_s,
            accel_match_excess_m2_s4: self.aid.state().match_excess_var.max(T::ZERO),
            course_excess_rad2: self.aid.state().course_excess_var.max(T::ZERO),
        }
    }
    /// Covariance of the tilt state `P1` (row-major).
    pub fn tilt_covariance(&self) -> [[T; 3]; 3] {
        self.tilt.state().cov.matrix(&self.tilt.down()).0
    }
    /// Covariance of the gyro bias `P_b`, (rad/s)² (row-major).
    pub fn gyro_bias_covariance(&self) -> [[T; 3]; 3] {
        self.gyro_bias.cov().0
    }
    /// Set a known gyro bias (rad/s) and its 1σ (rad/s), e.g. from a static calibration.
    pub fn set_gyro_bias(&mut self, bias_rad_s: [T; 3], sigma_rad_s: T) {
        self.gyro_bias
            .set_bias(Vec3(bias_rad_s), sigma_rad_s * sigma_rad_s);
    }

    /// A copy of the whole state as plain data.
    pub fn state(&self) -> State<T> {
        State {
            detector: *self.detector.state(),
            tilt: *self.tilt.state(),
            gyro_bias: *self.gyro_bias.state(),
            heading: *self.heading.state(),
            rest: *self.rest.state(),
            initialised: self.initialised,
            last_t_s: self.last_t_s,
            last_gyr_rad_s: self.last_gyr,
            last_down: self.last_down,
            last_gnss_t_s: self.last_gnss_t_s,
            flags: self.flags,
            counters: self.counters,
            gnss_prev: self.gnss_prev,
            gnss_accel: self.gnss_accel,
            last_gnss_motion_t_s: self.last_gnss_motion_t_s,
            gnss_accel_cap: self.gnss_accel_cap,
            gnss_accel_noise: self.gnss_accel_noise,
            floor_mean: self.floor_mean,
            gnss_unturned: self.gnss_unturned,
            tilt_lost: self.tilt_lost,
            rest_anchored: self.rest_anchored,
            heading_aid: *self.aid.state(),
            alignment: *self.align.state(),
            aligned: self.aligned,
        }
    }

    /// Restore a state saved with [`Estimator::state`] (same parameters assumed).
    pub fn set_state(&mut self, s: State<T>) {
        self.detector.set_state(s.detector);
        self.tilt.set_state(s.tilt);
        self.gyro_bias.set_state(s.gyro_bias);
        self.heading.set_state(s.heading);
        self.rest.set_state(s.rest);
        self.initialised = s.initialised;
        self.last_t_s = s.last_t_s;
        self.last_gyr = s.last_gyr_rad_s;
        self.last_down = s.last_down;
        self.last_gnss_t_s = s.last_gnss_t_s;
        self.flags = s.flags;
        self.counters = s.counters;
        self.gnss_prev = s.gnss_prev;
        self.gnss_accel = s.gnss_accel;
        self.last_gnss_motion_t_s = s.last_gnss_motion_t_s;
        self.gnss_accel_cap = s.gnss_accel_cap;
        self.gnss_accel_noise = s.gnss_accel_noise;
        self.floor_mean = s.floor_mean;
        self.gnss_unturned = s.gnss_unturned;
        self.tilt_lost = s.tilt_lost;
        self.rest_anchored = s.rest_anchored;
        self.aid.set_state(s.heading_aid);
        self.align.set_state(s.alignment);
        self.aligned = s.aligned;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::dcm_from_euler;

    /// A velocity that only turns (by the gyro's heading change) has nothing unturned; a
    /// speed change far above the velocity noise passes almost whole; velocity noise alone
    /// is scaled away.
    #[test]
    fn unturned_acceleration_keeps_what_no_turn_explains() {
        let noise = 2.0 * 0.05f64.powi(2) / 0.04; // 2 σ_v²/Δt², σ_v 0.05 m/s, Δt 0.2 s
        let mut u = UnturnedAccel::<f64>::new();
        let (mut chi, mut v) = (0.0f64, Vec3::new(10.0, 0.0, 0.0));
        for _ in 0..30 {
            let vp = v;
            u.chi_prev_rad = chi;
            chi += 0.02; // 0.1 rad/s turn
            v = Vec3::new(10.0 * chi.cos(), 10.0 * chi.sin(), 0.0);
            u.update(&v, &vp, chi, 0.2, noise, true);
            assert!(u.accel_m_s2.norm() < 1e-9, "{:?}", u.accel_m_s2);
            // nor anything left for the adaptive noise's floor (like with like: no lag)
            assert!(u.left_sq_m2_s4 < 1e-18, "{}", u.left_sq_m2_s4);
        }
        // then a surge of 2 m/s² along the track: about 2 m/s² kept
        for _ in 0..30 {
            let vp = v;
            u.chi_prev_rad = chi;
            v = v.scale((v.norm() + 0.4) / v.norm());
            u.update(&v, &vp, chi, 0.2, noise, true);
        }
        let a = u.accel_m_s2.norm();
        assert!(a > 1.8 && a < 2.0, "{a}");
        // what the compensation leaves: the rest of the 2 m/s²
        let left = u.left_sq_m2_s4.sqrt();
        assert!((a + left - 2.0).abs() < 1e-9, "{a} + {left}");
        // a ground vehicle does not compensate it: all of it is left, none removed
        let mut g = u;
        let vp = v;
        g.chi_prev_rad = chi;
        v = v.scale((v.norm() + 0.4) / v.norm());
        g.update(&v, &vp, chi, 0.2, noise, false);
        assert_eq!(g.accel_m_s2, Vec3::zero());
        assert!((g.left_sq_m2_s4 - 4.0).abs() < 1e-9, "{}", g.left_sq_m2_s4);
        // velocity noise alone (±0.05 m/s alternating): scaled to almost nothing
        let mut w = UnturnedAccel::<f64>::new();
        for k in 0..60 {
            let e = if k % 2 == 0 { 0.05 } else { -0.05 };
            let (vp, v) = (Vec3::new(10.0 - e, 0.0, 0.0), Vec3::new(10.0 + e, 0.0, 0.0));
            w.update(&v, &vp, 0.0, 0.2, noise, true);
        }
        assert!(w.accel_m_s2.norm() < 0.05, "{:?}", w.accel_m_s2);
    }

    #[test]
    fn nav_to_sensor_is_the_transposed_dcm() {
        for &(r, p, y) in &[(0.1, -0.2, 0.3), (2.5, 1.0, -2.0), (-1.2, -0.7, 3.0)] {
            let c = dcm_from_euler(r, p, y);
            let v = Vec3::new(1.5, -2.0, 0.7);
            let want = c.transpose().mul_vec(&v);
            let got = nav_to_sensor(&c.row(2), y, &v);
            assert!((want - got).norm() < 1e-12, "{want:?} {got:?}");
        }
    }

    /// GIVEN a level unit at rest, WHEN a fix reports 1e15 m/s (finite when squared in
    /// f32) or a non-finite velocity, THEN it is rejected as invalid input and the down
    /// vector stays level; a fix at 500 m/s is not rejected as invalid.
    #[test]
    fn implausible_gnss_velocities_are_invalid_input() {
        let mut e =
            Estimator::<f32>::new(Params::default(), 0.01).unwrap_or_else(|e| panic!("{e}"));
        let mut t = 0.0;
        let fix = |e: &mut Estimator<f32>, t: f64, v: [f32; 3]| {
            e.update_imu(t, [0.0; 3], [0.0, 0.0, -9.80665]);
            e.update_gnss(t, v)
        };
        for v in [
            [1e15, 0.0, 0.0],
            [0.0, f32::INFINITY, 0.0],
            [0.0, 0.0, -3e4],
        ] {
            t += 0.2;
            assert_eq!(
                fix(&mut e, t, v),
                GnssOutcome::Rejected(GnssReject::InvalidInput)
            );
        }
        t += 0.2;
        assert_ne!(
            fix(&mut e, t, [500.0, 0.0, 0.0]),
            GnssOutcome::Rejected(GnssReject::InvalidInput)
        );
        let d = e.down_sensor();
        assert!(d[2] > 0.999_99, "{d:?}");
    }
}
