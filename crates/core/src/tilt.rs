//! Filter 1: the adaptive tilt Kalman filter (ALGORITHM.md §3).
//!
//! State: `x = Cᵀe3 = [C31, C32, C33]ᵀ`, the unit down vector in the sensor
//! frame (eq. 10), with covariance `P1`. Roll and pitch follow from eq. 2–3.
//! The measurement is the gravity-reading accelerometer `y = −f` minus the
//! predicted external acceleration `k_a a⁺` (eq. 20), with a measurement
//! covariance that adapts to the innovation (eq. 25–27).

use crate::math::{rotation_exp, Mat3, Vec3};
use crate::params::{AccelLowpass, Coefficients, Params, TiltPropagation, INNOVATION_CAPACITY};
use crate::real::Real;

/// Smallest diagonal element kept in a covariance (§12).
const COV_FLOOR: f64 = 1e-15;
/// Without normalisation (Paper mode) the state norm is renormalised only when it
/// leaves `[1/NORM_GUARD, NORM_GUARD]`: a numerical guard that keeps a diverging run finite.
const NORM_GUARD: f64 = 1e3;
/// The structured covariance's extra direction joins the tangent part once `|u|²` falls
/// below this fraction of it.
const EXTRA_FLUSH: f64 = 1e-2;
/// Largest covariance element kept (numerical guard for diverging runs).
#[cfg(feature = "full-covariance")]
const COV_CEILING: f64 = 1e6;
/// Variance per component of a down vector about which nothing is known (a unit vector
/// in any direction): the ceiling of [`TiltFilter::reopen`].
pub const LOST_VAR: f64 = 1.0;
/// χ² gate (3 degrees of freedom, 99.9 %) of the rest consistency test: an innovation
/// whose `eᵀe` exceeds this many times its predicted variance re-opens the covariance.
const REST_GATE: f64 = 16.27;
/// ... and only when it is also larger than this angle, rad (0.5°): smaller
/// disagreements at rest are left to the ordinary update.
const REST_MIN_ANGLE_RAD: f64 = 0.5 * core::f64::consts::PI / 180.0;

/// What a tilt update did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TiltUpdate {
    /// The update was applied (false: innovation covariance not SPD, prior kept).
    pub applied: bool,
    /// The rest consistency test re-opened the covariance first.
    pub reopened: bool,
}

fn guard<T: Real>(p: &Params, x: Vec3<T>) -> Vec3<T> {
    if p.normalize_tilt {
        return x.normalized();
    }
    let n = x.norm();
    let g = T::from_f64(NORM_GUARD);
    if n > g || n < T::ONE / g {
        x.normalized()
    } else {
        x
    }
}

/// One step of a second-order low-pass of a vector, transposed direct form II with
/// `b1 = 2 b0`, `b2 = b0` and coefficients `[b0, a1, a2]`: the output, the memory updated.
#[inline]
fn butterworth_step<T: Real>(y: &Vec3<T>, ba: &[T; 3], memory: &mut [Vec3<T>; 2]) -> Vec3<T> {
    let [b0, a1, a2] = *ba;
    let [m1, m2] = *memory;
    let out = y.scale(b0) + m1;
    *memory = [
        y.scale(T::TWO * b0) - out.scale(a1) + m2,
        y.scale(b0) - out.scale(a2),
    ];
    out
}

/// The memory of [`butterworth_step`] in steady state on the reading `y` (the filter
/// starts from its first reading).
#[inline]
fn butterworth_start<T: Real>(y: &Vec3<T>, ba: &[T; 3]) -> [Vec3<T>; 2] {
    let [b0, _, a2] = *ba;
    [y.scale(T::ONE - b0), y.scale(b0 - a2)]
}

#[cfg(feature = "full-covariance")]
fn cap<T: Real>(p: &Params, m: Mat3<T>) -> Mat3<T> {
    if p.normalize_tilt {
        // a unit state keeps P bounded: the guard is only needed without normalisation
        return m;
    }
    let c = T::from_f64(COV_CEILING);
    Mat3(m.0.map(|r| r.map(|v| v.clamp(-c, c))))
}

/// χ²₂ 99.9 % gate of a long-window gravity innovation across the state (as the rest
/// test uses χ²₃ 99.9 %).
const GRAVITY_GATE: f64 = 13.82;

/// The tilt covariance `P1`, kept in one of two forms.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum TiltCovariance<T> {
    /// The full symmetric matrix: first-order propagation (eq. 14, not a rotation),
    /// the R-07 bias term or an unnormalised state make `P1` a general matrix (only with
    /// the `full-covariance` feature, on by default: builds without it take only the
    /// parameters that keep the structured form, see `Params::validate`).
    #[cfg(feature = "full-covariance")]
    Full(Mat3<T>),
    /// `P1 = tangent · (I − x xᵀ) + u uᵀ + along · x xᵀ` about the state `x`, with `u ⊥ x`.
    /// The form is kept whenever `A` is a rotation (`A P Aᵀ` keeps it about `A x` with
    /// `A u`), the process noise is `q (I − x xᵀ)` (eq. 17 plus the scale-factor term)
    /// and `R1 = r I`: the update then has a closed form (Sherman–Morrison). It follows
    /// the state when an update moves it (the full matrix stays put), which is where the
    /// two forms differ (5e−5 rad over 30 s of fast rotation, the test
    /// `structured_covariance_matches_the_full_matrix`). A few scalars and one vector
    /// replace the 3×3 products and the inverse (docs/extensions.md).
    Structured {
        /// Variance across the state, in every tangent direction.
        tangent: T,
        /// Extra variance `u uᵀ` in one tangent direction (from bias changes).
        extra: Vec3<T>,
        /// Variance along the state.
        along: T,
    },
}

impl<T: Real> TiltCovariance<T> {
    /// The matrix about the state `x`.
    pub fn matrix(&self, x: &Vec3<T>) -> Mat3<T> {
        match *self {
            #[cfg(feature = "full-covariance")]
            TiltCovariance::Full(m) => m,
            TiltCovariance::Structured {
                tangent,
                extra,
                along,
            } => {
                crate::math::perp_projector(x, tangent)
                    + extra.outer(&extra)
                    + x.outer(x).scale(along)
            }
        }
    }

    /// `tr P1`.
    pub fn trace(&self) -> T {
        match self {
            #[cfg(feature = "full-covariance")]
            TiltCovariance::Full(m) => m.trace(),
            TiltCovariance::Structured {
                tangent,
                extra,
                along,
            } => *tangent + *tangent + extra.norm_sq() + *along,
        }
    }

    /// Trace of the part across the state `x`: `tr((I − x xᵀ) P1)`.
    #[cfg_attr(not(feature = "full-covariance"), allow(unused_variables))]
    fn trace_across(&self, x: &Vec3<T>) -> T {
        match self {
            #[cfg(feature = "full-covariance")]
            TiltCovariance::Full(m) => m.trace() - x.dot(&m.mul_vec(x)),
            TiltCovariance::Structured { tangent, extra, .. } => {
                *tangent + *tangent + extra.norm_sq()
            }
        }
    }

    /// `P1 + v (I − x xᵀ)`.
    #[cfg_attr(not(feature = "full-covariance"), allow(unused_variables))]
    fn add_across(&self, x: &Vec3<T>, v: T) -> Self {
        match *self {
            #[cfg(feature = "full-covariance")]
            TiltCovariance::Full(m) => TiltCovariance::Full(m + crate::math::perp_projector(x, v)),
            TiltCovariance::Structured {
                tangent,
                extra,
                along,
            } => TiltCovariance::Structured {
                tangent: tangent + v,
                extra,
                along,
            },
        }
    }

    /// `P1 + v I`.
    fn add_identity(&self, v: T) -> Self {
        match *self {
            #[cfg(feature = "full-covariance")]
            TiltCovariance::Full(m) => TiltCovariance::Full(m + Mat3::diag(v)),
            TiltCovariance::Structured {
                tangent,
                extra,
                along,
            } => TiltCovariance::Structured {
                tangent: tangent + v,
                extra,
                along: along + v,
            },
        }
    }
}

/// `u uᵀ + d dᵀ` (both vectors ⊥ x) as `w wᵀ + λ₂ (I − x xᵀ)`: `w` the principal
/// direction with the larger eigenvalue, the smaller eigenvalue `λ₂` spread over the
/// tangent plane (which covers its own direction: conservative). Returns `(w, λ₂)`.
fn merge_rank_one<T: Real>(u: &Vec3<T>, d: &Vec3<T>) -> (Vec3<T>, T) {
    // eigen-decomposition of the Gram matrix G = [[u·u, u·d], [u·d, d·d]]: an
    // eigenvector (p, q) of G gives the eigenvector p u + q d of u uᵀ + d dᵀ
    let (a, b, c) = (u.norm_sq(), u.dot(d), d.norm_sq());
    let m = (a + c) * T::HALF;
    let h = (a - c) * T::HALF;
    let r = (h * h + b * b).sqrt();
    let (l1, l2) = (m + r, (m - r).max(T::ZERO));
    // the better conditioned of the two forms of the eigenvector of λ₁
    let (p1, q1) = (b, l1 - a);
    let (p2, q2) = (l1 - c, b);
    let (p, q) = if p1 * p1 + q1 * q1 >= p2 * p2 + q2 * q2 {
        (p1, q1)
    } else {
        (p2, q2)
    };
    let n = (p * p + q * q).sqrt();
    if !(n > T::ZERO) {
        // u and d both zero, or G a multiple of I (any direction is principal)
        return if a >= c { (*u, l2) } else { (*d, l2) };
    }
    // |p u + q d|² = λ₁ (p² + q²): unit (p, q) gives w with w wᵀ = λ₁ ŵ ŵᵀ
    (u.scale(p / n) + d.scale(q / n), l2)
}

/// `init_var · I` in the form the parameters allow.
fn initial_covariance<T: Real>(p: &Params, init_var: T) -> TiltCovariance<T> {
    #[cfg(feature = "full-covariance")]
    if !structured(p) {
        return TiltCovariance::Full(Mat3::diag(init_var));
    }
    // (without the feature, `Params::validate` takes only parameters that keep this form)
    let _ = p;
    TiltCovariance::Structured {
        tangent: init_var,
        extra: Vec3::zero(),
        along: init_var,
    }
}

/// The covariance form the parameters allow (see [`TiltCovariance`]).
#[cfg(feature = "full-covariance")]
fn structured(p: &Params) -> bool {
    p.tilt_propagation == TiltPropagation::Exact && !p.tilt_bias_uncertainty && p.normalize_tilt
}

/// Plain-data state of the tilt filter.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct TiltState<T> {
    /// Posterior down vector `x⁺` in the sensor frame.
    pub down: Vec3<T>,
    /// Its covariance `P1⁺`.
    pub cov: TiltCovariance<T>,
    /// Posterior external acceleration `a⁺ = y − g x⁺` (eq. 29), paper sign, m/s².
    pub accel_ext_m_s2: Vec3<T>,
    /// Last adaptive noise `S_t` (eq. 27), (m/s²)².
    pub adaptive_noise: T,
    /// Last innovation `e = z − g x⁻`, m/s².
    pub innovation_m_s2: Vec3<T>,
    /// Ring of recent `eᵀe` for the optional averaging.
    pub innovation_sq_ring: [T; INNOVATION_CAPACITY],
    /// Entries used in the ring.
    pub innovation_sq_filled: usize,
    /// Next ring slot.
    pub innovation_sq_head: usize,
    /// Low-passed gravity reading in the current sensor frame, m/s² (when enabled).
    pub accel_lowpass_m_s2: Vec3<T>,
    /// The low-pass holds a value (false after initialisation or a gap).
    pub accel_lowpass_valid: bool,
    /// Blend factor `β = Δt/(τ + Δt)` of the last step (first-order low-pass).
    pub accel_lowpass_beta: T,
    /// Butterworth filter memory (transposed direct form II), in the current sensor
    /// frame, m/s².
    pub accel_lowpass_memory_m_s2: [Vec3<T>; 2],
    /// Output of the short (vibration) low-pass measured while GNSS-aided, m/s².
    pub accel_vibration_m_s2: Vec3<T>,
    /// Its Butterworth memory, in the current sensor frame, m/s².
    pub accel_vibration_memory_m_s2: [Vec3<T>; 2],
    /// The vibration low-pass holds a value.
    pub accel_vibration_valid: bool,
    /// Consistency monitor (`tilt_sigma_monitor`): the innovation across the state
    /// averaged at the filter's own gain, m/s².
    pub monitor_mean_m_s2: Vec3<T>,
    /// The variance per axis that average would have were the innovations white, (m/s²)².
    pub monitor_var: T,
    /// Running mean of `|mean|² / (2 var)`: about 1 for white innovations, about the
    /// number of samples over which they stay correlated otherwise (or more, for a state
    /// off by more than `P1` says); it scales the reported covariance when above 1.
    pub monitor_ratio: T,
    /// Monitor steps since the start or the last re-opening (the ratio's running mean is
    /// a plain mean over its first steps).
    pub monitor_steps: u32,
}

impl<T: Real> TiltState<T> {
    /// Start the consistency monitor again (its average was formed against a state that
    /// is no longer held).
    fn forget_monitor(&mut self) {
        self.monitor_mean_m_s2 = Vec3::zero();
        self.monitor_var = T::ZERO;
        self.monitor_ratio = T::ONE;
        self.monitor_steps = 0;
    }

    /// Level (`x = e3`) with the initial covariance `init_var · I`, kept in the form
    /// `p` allows.
    pub fn new(p: &Params, init_var: T) -> Self {
        TiltState {
            down: Vec3::e3(),
            cov: initial_covariance(p, init_var),
            accel_ext_m_s2: Vec3::zero(),
            adaptive_noise: T::ZERO,
            innovation_m_s2: Vec3::zero(),
            innovation_sq_ring: [T::ZERO; INNOVATION_CAPACITY],
            innovation_sq_filled: 0,
            innovation_sq_head: 0,
            accel_lowpass_m_s2: Vec3::zero(),
            accel_lowpass_valid: false,
            accel_lowpass_beta: T::ONE,
            accel_lowpass_memory_m_s2: [Vec3::zero(); 2],
            accel_vibration_m_s2: Vec3::zero(),
            accel_vibration_memory_m_s2: [Vec3::zero(); 2],
            accel_vibration_valid: false,
            monitor_mean_m_s2: Vec3::zero(),
            monitor_var: T::ZERO,
            monitor_ratio: T::ONE,
            monitor_steps: 0,
        }
    }
}

/// Samples of the filter's memory (`1/k`) over which the monitor's ratio is averaged.
const MONITOR_MEMORIES: f64 = 8.0;
/// Longest averaging time of the monitor's ratio, s.
const MONITOR_MAX_S: f64 = 60.0;
/// Largest scale of the reported covariance.
const MONITOR_MAX_RATIO: f64 = 1e4;

/// One step of the consistency monitor (extension, `tilt_sigma_monitor`): the filter
/// takes each innovation for white noise of variance `S = g² P1 + r1` per axis; averaged
/// at the filter's own gain `k = g² P1 / S` (the memory over which the state averages the
/// readings), white innovations would give a mean of variance `V = Σ (1 − k)^{2i} k² S`.
/// Wave or vehicle accelerations that stay correlated over `n` samples make it about
/// `n V`, and the state's error is then about `n` times `P1` too (the state averages
/// `n`-fold fewer independent readings than it counts); so does a state off by more than
/// `P1` says. The running mean of `|mean|² / (2 V)` scales the reported covariance.
fn monitor_step<T: Real>(s: &mut TiltState<T>, e: &Vec3<T>, r1: T, g: T, dt: T) {
    let x = s.down;
    let ep = *e - x.scale(x.dot(e));
    let hph = g * g * s.cov.trace_across(&x) * T::HALF;
    let sv = hph + r1;
    if !(sv > T::ZERO) || !ep.is_finite() {
        return;
    }
    let k = hph / sv;
    let keep = T::ONE - k;
    let mean = s.monitor_mean_m_s2.scale(keep) + ep.scale(k);
    let var = s.monitor_var * keep * keep + k * k * sv;
    let q = mean.norm_sq() / (T::TWO * var);
    if !(var > T::ZERO && var.is_finite() && q.is_finite()) {
        if !(var.is_finite() && mean.is_finite()) {
            // beyond the float range (an infinite S gave k² S = 0·∞; huge f32 readings
            // overflowed the variance, then ∞·(1 − k)² = NaN): start the average again
            // (both found by fuzzing)
            s.monitor_mean_m_s2 = Vec3::zero();
            s.monitor_var = T::ZERO;
        } else {
            s.monitor_mean_m_s2 = mean;
            s.monitor_var = var;
        }
        return;
    }
    s.monitor_mean_m_s2 = mean;
    s.monitor_var = var;
    let q = q.min(T::from_f64(MONITOR_MAX_RATIO));
    s.monitor_steps = s.monitor_steps.saturating_add(1);
    let b = (k / T::from_f64(MONITOR_MEMORIES))
        .max(dt / T::from_f64(MONITOR_MAX_S))
        .max(T::ONE / T::from_f64(f64::from(s.monitor_steps)))
        .min(T::ONE);
    s.monitor_ratio += (q - s.monitor_ratio) * b;
}

/// The tilt filter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TiltFilter<T> {
    state: TiltState<T>,
}

impl<T: Real> TiltFilter<T> {
    /// A level filter with `P1_0` from the coefficients.
    pub fn new(p: &Params, c: &Coefficients<T>) -> Self {
        TiltFilter {
            state: TiltState::new(p, c.tilt_init_var),
        }
    }

    /// Plain-data state.
    pub fn state(&self) -> &TiltState<T> {
        &self.state
    }

    /// Replace the state.
    pub fn set_state(&mut self, s: TiltState<T>) {
        self.state = s;
    }

    /// Initialise from one gravity reading: `x⁺_0 = y/|y|`, `P1_0`, `a⁺_0 = 0` (§8).
    pub fn initialise(&mut self, p: &Params, c: &Coefficients<T>, y: &Vec3<T>) {
        self.state = TiltState::new(p, c.tilt_init_var);
        self.state.down = y.normalized();
    }

    /// Start again from the down vector `down` (unit) of an in-motion alignment with the
    /// variance `var` per component (rad²). The adaptive noise and the readings'
    /// low-passes stay (they describe the motion, not the state); the external
    /// acceleration `a⁺` and the consistency monitor, formed against the old state, are
    /// forgotten.
    pub fn align(&mut self, p: &Params, down: &Vec3<T>, var: T) {
        let s = &mut self.state;
        s.down = down.normalized();
        s.cov = initial_covariance(p, var.max(T::from_f64(COV_FLOOR)));
        s.accel_ext_m_s2 = Vec3::zero();
        s.forget_monitor();
    }

    /// Re-open the covariance by `var` (capped at [`LOST_VAR`]: any direction) without
    /// moving the state, when the attitude may be lost (a gap, a saturated gyro). The
    /// low-pass restarts and the external-acceleration estimate `a⁺` is forgotten: both
    /// were formed in a sensor frame the state no longer knows.
    pub fn reopen(&mut self, var: T) {
        let lost = T::from_f64(LOST_VAR);
        let room = (lost - self.state.cov.trace() * T::HALF).max(T::ZERO);
        self.state.cov = self.state.cov.add_identity(var.min(room));
        self.state.accel_lowpass_valid = false;
        self.state.accel_vibration_valid = false;
        self.state.accel_ext_m_s2 = Vec3::zero();
        self.state.innovation_sq_filled = 0;
        self.state.forget_monitor();
    }

    /// Add the tilt error that a change `delta_bias` (rad/s) of the gyro-bias estimate
    /// implies: the old bias was integrated for about `horizon_s` seconds of the
    /// filter's memory, a tilt error of `d = T (x × Δb)`; `P1 += d dᵀ`, so the
    /// accelerometer pulls the state back at once in that direction instead of at the
    /// slow rate a small `P1` allows.
    pub fn inflate_for_bias_change(&mut self, delta_bias: &Vec3<T>, horizon_s: T) {
        let x = self.state.down;
        let d = x.cross(delta_bias).scale(horizon_s);
        self.state.cov = match self.state.cov {
            #[cfg(feature = "full-covariance")]
            TiltCovariance::Full(m) => TiltCovariance::Full(m + d.outer(&d)),
            TiltCovariance::Structured {
                tangent,
                extra,
                along,
            } => {
                let (w, spill) = merge_rank_one(&extra, &d);
                TiltCovariance::Structured {
                    tangent: tangent + spill,
                    extra: w,
                    along,
                }
            }
        };
    }

    /// Prediction, eqs. 13–17, with the bias-corrected rate `ω̂ = ω_G − b̂`
    /// over the step `dt` (s). `bias_cov` is `P_b` for the optional R-07 term.
    pub fn predict(
        &mut self,
        p: &Params,
        c: &Coefficients<T>,
        w_hat: &Vec3<T>,
        dt: T,
        bias_cov: &Mat3<T>,
    ) {
        let s = &mut self.state;
        // eq. 14: A = I − Δt[ω̂×]; exact variant: A = Exp(−Δt ω̂).
        let a = match p.tilt_propagation {
            TiltPropagation::FirstOrder => Mat3::identity() - w_hat.skew().scale(dt),
            TiltPropagation::Exact => rotation_exp(&w_hat.scale(-dt)),
        };
        // eq. 17: Q = −Δt² x̃ Q_G x̃ = Δt² σ_g² (|x|² I − x xᵀ), σ_g² = N_g²/Δt.
        let x = s.down;
        // plus the scale-factor term (σ_sf |ω̂| Δt)² (extension, docs/extensions.md)
        let mut rate_var = c.gyro_psd * dt + c.gyro_scale_var * w_hat.norm_sq() * dt * dt;
        if p.tilt_bias_drift {
            // A bias error δb is constant over the filter's memory: the tilt error it
            // causes grows linearly, σ(t) = σ_b⊥ t, not as a random walk. Grow the
            // tangent σ at the rate σ_b⊥ (the bias σ across the down vector):
            // d(σ²) = 2 σ σ_b⊥ Δt + (σ_b⊥ Δt)².
            let pb = bias_cov;
            let xpx = x.dot(&pb.mul_vec(&x)) / x.norm_sq().max(T::EPSILON);
            let sb2 = ((pb.trace() - xpx) * T::HALF).max(T::ZERO);
            let sigma = s.cov.trace() * T::HALF;
            rate_var += T::TWO * (sigma.max(T::ZERO) * sb2).sqrt() * dt + sb2 * dt * dt;
        }
        // R-08 normalisation in Recommended mode; an exact rotation keeps the norm (to
        // rounding, which the update's normalisation removes)
        s.down = match p.tilt_propagation {
            TiltPropagation::Exact if p.normalize_tilt => a.mul_vec(&x),
            _ => guard(p, a.mul_vec(&x)),
        };
        // Carries NED-fixed vectors into the new sensor frame. I − Δt[ω̂×] is no rotation:
        // it stretches by up to √(1 + θ²) a step, θ = |ω̂|Δt, which a fast spin compounds
        // to overflow; divided by that it stretches nothing (a change of order θ²).
        let carry = match p.tilt_propagation {
            TiltPropagation::FirstOrder
                if c.accel_lowpass_s > T::ZERO || c.accel_vibration_s > T::ZERO =>
            {
                a.scale(T::ONE / (T::ONE + w_hat.norm_sq() * dt * dt).sqrt())
            }
            _ => a,
        };
        if c.accel_lowpass_s > T::ZERO {
            // carry the low-passed reading into the new sensor frame like any NED-fixed vector
            s.accel_lowpass_m_s2 = carry.mul_vec(&s.accel_lowpass_m_s2);
            match p.accel_lowpass_filter {
                AccelLowpass::Butterworth => {
                    s.accel_lowpass_memory_m_s2 =
                        s.accel_lowpass_memory_m_s2.map(|m| carry.mul_vec(&m));
                }
                AccelLowpass::FirstOrder => {
                    s.accel_lowpass_beta = dt / (c.accel_lowpass_s + dt);
                }
            }
        }
        if c.accel_vibration_s > T::ZERO {
            s.accel_vibration_m_s2 = carry.mul_vec(&s.accel_vibration_m_s2);
            s.accel_vibration_memory_m_s2 =
                s.accel_vibration_memory_m_s2.map(|m| carry.mul_vec(&m));
        }
        let floor = T::from_f64(COV_FLOOR);
        s.cov = match s.cov {
            // A P Aᵀ keeps the form about A x with A u: only the tangent part gains Q
            TiltCovariance::Structured {
                tangent,
                extra,
                along,
            } => {
                let mut tangent = tangent + rate_var;
                let mut u = Vec3::zero();
                let u2 = extra.norm_sq();
                if u2 > T::from_f64(EXTRA_FLUSH) * tangent {
                    u = a.mul_vec(&extra);
                    // keep u ⊥ x against rounding
                    u -= s.down.scale(u.dot(&s.down));
                } else {
                    // a small extra direction joins the tangent part (conservative)
                    tangent += u2;
                }
                TiltCovariance::Structured {
                    tangent: tangent.max(floor),
                    extra: u,
                    along: along.max(floor),
                }
            }
            #[cfg(feature = "full-covariance")]
            TiltCovariance::Full(m) => {
                let mut q = crate::math::perp_projector(&x, rate_var);
                if p.tilt_bias_uncertainty {
                    // + Δt² x̃ P_b x̃ᵀ
                    q = q + x.skew().congruence(&bias_cov.scale(dt * dt));
                }
                let mut pa = a.congruence(&m);
                if p.normalize_tilt && p.tilt_propagation == TiltPropagation::FirstOrder {
                    // I − Δt[ω̂×] stretches the plane ⊥ ω̂ by √(1 + θ²), θ = |ω̂|Δt, where a
                    // rotation keeps it: divided by 1 + θ² (a change of order θ², as the
                    // step's own error) P cannot grow by the rotation alone, whichever
                    // its rate. Without normalisation eq. 14 is kept as printed.
                    let th2 = w_hat.norm_sq() * dt * dt;
                    pa = pa.scale(T::ONE / (T::ONE + th2));
                }
                TiltCovariance::Full(cap(p, pa + q).floor_diag(floor))
            }
        };
    }

    /// Update, eqs. 20–29, with the gravity reading `y` (m/s²), the model gain `k_a`
    /// (eq. 28) and the detector flag (for the optional α inflation). With
    /// `use_lowpass` false the low-pass (when configured) keeps filtering but the
    /// measurement is the unfiltered reading. With `at_rest` (a confirmed rest, see
    /// `rest_tilt_trust`) the reading is gravity alone: no `k_a a⁺`, no adaptive noise,
    /// and an innovation beyond [`REST_GATE`] times its predicted variance first re-opens
    /// the covariance by `eᵀe/g²`, so the state cannot hold an attitude the accelerometer
    /// contradicts. `noise_cap` bounds the adaptive noise `S_t` ((m/s²)², infinite for
    /// none): the external acceleration an independent sensor (GNSS) allows. An update
    /// whose innovation covariance is not SPD leaves the prior.
    #[allow(clippy::too_many_arguments)] // the inputs of one step, each named in §7
    pub fn update(
        &mut self,
        p: &Params,
        c: &Coefficients<T>,
        y: &Vec3<T>,
        ka: T,
        accel_detected: bool,
        use_lowpass: bool,
        at_rest: bool,
        noise_cap: T,
        noise_floor: T,
    ) -> TiltUpdate {
        let mut out = TiltUpdate::default();
        let ka = if at_rest { T::ZERO } else { ka };
        let s = &mut self.state;
        let g = c.g;
        let three = T::from_f64(3.0);
        // Optional low-pass of the gravity reading (extension, docs/extensions.md).
        let mut accel_var = c.accel_var;
        // white-noise variance gain of the measurement's low-pass (1: raw reading)
        let mut lp_gain = T::ONE;
        let y_raw = *y;
        if at_rest {
            // at rest the raw reading is the best gravity measurement; the low-pass
            // restarts from it (it may still hold what came before the rest)
            s.accel_lowpass_valid = false;
            s.accel_vibration_valid = false;
        }
        // The short vibration low-pass (extension): with GNSS the measurement is the
        // reading with its vibration band (above the cut-off) removed, not the raw one.
        let vibration_gain = if c.accel_vibration_s > T::ZERO {
            if s.accel_vibration_valid {
                s.accel_vibration_m_s2 =
                    butterworth_step(y, &c.accel_vibration_ba, &mut s.accel_vibration_memory_m_s2);
                c.accel_vibration_noise_gain
            } else {
                s.accel_vibration_m_s2 = *y;
                s.accel_vibration_memory_m_s2 = butterworth_start(y, &c.accel_vibration_ba);
                s.accel_vibration_valid = true;
                T::ONE
            }
        } else {
            T::ONE
        };
        let y_unfiltered = if !use_lowpass && !at_rest && c.accel_vibration_s > T::ZERO {
            accel_var *= vibration_gain;
            s.accel_vibration_m_s2
        } else {
            *y
        };
        let y = if c.accel_lowpass_s > T::ZERO {
            // the variance of white noise through the low-pass
            let var_gain = if !s.accel_lowpass_valid {
                s.accel_lowpass_m_s2 = *y;
                s.accel_lowpass_memory_m_s2 = butterworth_start(y, &c.accel_lowpass_ba);
                s.accel_lowpass_valid = true;
                T::ONE
            } else if p.accel_lowpass_filter == AccelLowpass::Butterworth {
                s.accel_lowpass_m_s2 =
                    butterworth_step(y, &c.accel_lowpass_ba, &mut s.accel_lowpass_memory_m_s2);
                c.accel_lowpass_noise_gain
            } else {
                let b = s.accel_lowpass_beta;
                s.accel_lowpass_m_s2 += (*y - s.accel_lowpass_m_s2).scale(b);
                b / (T::TWO - b)
            };
            if use_lowpass && !at_rest {
                accel_var *= var_gain;
                lp_gain = var_gain;
                s.accel_lowpass_m_s2
            } else {
                y_unfiltered
            }
        } else {
            y_unfiltered
        };
        let y = &y;
        // eq. 20: z = y − k_a a⁺_{t−1}
        let z = *y - s.accel_ext_m_s2.scale(ka);
        // innovation e = z − H x⁻, H = g I (eq. 21)
        let e = z - s.down.scale(g);
        s.innovation_m_s2 = e;

        // average eᵀe over the last N_S samples. With the low-pass and
        // `adaptive_noise_from_raw`, S_t sees the unfiltered innovation: it reacts at
        // once to the onset of a sustained acceleration.
        let ee_now = if p.adaptive_noise_from_raw && use_lowpass && c.accel_lowpass_s > T::ZERO {
            let er = y_raw - s.accel_ext_m_s2.scale(ka) - s.down.scale(g);
            // the low-pass passes a sustained acceleration whole but averages white noise
            e.norm_sq()
                .max(er.norm_sq() * T::from_f64(p.adaptive_noise_raw_weight))
        } else {
            e.norm_sq()
        };
        let n_avg = c.innovation_average.clamp(1, INNOVATION_CAPACITY);
        let ee_avg = if n_avg == 1 {
            ee_now
        } else {
            // A state restored with `set_state` may hold any head: keep it in the ring.
            if s.innovation_sq_head >= n_avg {
                s.innovation_sq_head = 0;
            }
            s.innovation_sq_ring[s.innovation_sq_head] = ee_now;
            s.innovation_sq_head = (s.innovation_sq_head + 1) % n_avg;
            if s.innovation_sq_filled < n_avg {
                s.innovation_sq_filled += 1;
            }
            let mut sum = T::ZERO;
            for v in s.innovation_sq_ring.iter().take(s.innovation_sq_filled) {
                sum += *v;
            }
            sum / T::from_f64(s.innovation_sq_filled as f64)
        };

        // eq. 26–27: S = (eᵀe − g² tr P1⁻ − tr R_A)/3 (R-09 sign), clamped ≥ 0.
        let tr_hph = g * g * s.cov.trace();
        let tr_ra = three * accel_var;
        let third = T::from_f64(1.0 / 3.0);
        let s_raw = if p.adaptive_noise_literal_sign {
            (ee_avg - tr_hph + tr_ra) * third // as printed
        } else {
            (ee_avg - tr_hph - tr_ra) * third
        };
        s.adaptive_noise = if at_rest {
            T::ZERO
        } else if p.adaptive_noise_from_motion && lp_gain < T::ONE {
            // the reading's departure from its own low-pass is the motion the low-pass
            // removes; unlike the innovation it does not grow with the state's error, so
            // a drifting state cannot raise its own measurement noise and starve itself
            let m = y_raw - *y;
            let s_motion = (m.norm_sq() - three * c.accel_var) * third;
            (s_motion.max(T::ZERO) * lp_gain).min(c.adaptive_noise_max)
        } else {
            s_raw
                .max(T::ZERO)
                .min(c.adaptive_noise_max)
                .min(noise_cap)
                .max(noise_floor)
        };
        let ee = e.norm_sq();
        let min_angle = T::from_f64(REST_MIN_ANGLE_RAD) * g;
        if at_rest && ee > T::from_f64(REST_GATE) * (tr_hph + tr_ra) && ee > min_angle * min_angle {
            // at most to a direction about which nothing is known, as `reopen` (f32
            // readings of 1e15 m/s² at rest opened it to 1e28 and the first-order step then
            // to ∞; found by fuzzing)
            let room = (T::from_f64(LOST_VAR) - s.cov.trace() * T::HALF).max(T::ZERO);
            s.cov = s.cov.add_identity((ee / (g * g)).min(room));
            out.reopened = true;
        }
        // eq. 23 with R_acc = S I (eq. 25), optional α inflation (§4.3).
        let mut r1 = accel_var + s.adaptive_noise;
        if accel_detected {
            r1 += c.tilt_accel_inflation;
        }
        if p.tilt_sigma_monitor && !at_rest {
            monitor_step(s, &e, r1, g, c.dt);
        }
        if !self.correct(p, &e, r1, g) {
            return out;
        }
        let s = &mut self.state;
        // eq. 29: a⁺ = y − g x⁺
        s.accel_ext_m_s2 = *y - s.down.scale(g);
        out.applied = true;
        out
    }

    /// The measurement update of `y = g x + noise(r1 I)` with innovation `e = y − g x⁻`
    /// (eqs. 22–24, R-08, R-12): moves the state and its covariance. Returns whether it
    /// was applied.
    fn correct(&mut self, p: &Params, e: &Vec3<T>, r1: T, g: T) -> bool {
        let e = *e;
        let s = &mut self.state;
        // Sm = g² P1⁻ + R1, K = g P1⁻ Sm⁻¹.
        // R1 = r1·I commutes with P1⁻, so I − gK = r1 Sm⁻¹ and the Joseph form
        // (I − gK) P⁻ (I − gK)ᵀ + K R1 Kᵀ reduces exactly to P⁺ = r1 Sm⁻¹ P⁻, which is
        // symmetric positive definite by construction; then K = (g / r1) P⁺.
        let floor = T::from_f64(COV_FLOOR);
        let (xp, cov) = match s.cov {
            TiltCovariance::Structured {
                tangent,
                extra,
                along,
            } => {
                // P⁺ = r1 Sm⁻¹ P part by part: c = g² tangent + r1 scales the tangent
                // part by r1/c, u by r1/√(c (c + g²|u|²)) (Sherman–Morrison), the part
                // along x by r1/(g² along + r1); then K e = (g/r1) P⁺ e.
                let g2 = g * g;
                let (ct, ca) = (g2 * tangent + r1, g2 * along + r1);
                let cu = ct * (ct + g2 * extra.norm_sq());
                if !(ct > T::ZERO && ca > T::ZERO && cu > T::ZERO) {
                    return false;
                }
                // independent divisions (each part's 1/c), the rest products
                let (inv_ct, inv_ca) = (T::ONE / ct, T::ONE / ca);
                let x = s.down;
                let ex = x.dot(&e);
                // K e = (g/r1) P⁺ e with the r1 of P⁺ cancelled
                let mut ke = (e - x.scale(ex)).scale(g * tangent * inv_ct)
                    + x.scale(ex * g * along * inv_ca);
                let mut extra_post = extra;
                if extra != Vec3::zero() {
                    ke += extra.scale(extra.dot(&e) * g * r1 / cu);
                    extra_post = extra.scale(r1 / cu.sqrt());
                }
                let cov = TiltCovariance::Structured {
                    tangent: (tangent * r1 * inv_ct).max(floor),
                    extra: extra_post,
                    along: (along * r1 * inv_ca).max(floor),
                };
                (guard(p, x + ke), cov)
            }
            #[cfg(feature = "full-covariance")]
            TiltCovariance::Full(m) => {
                let sm = m.scale(g * g) + Mat3::diag(r1);
                let Some(sm_inv) = sm.inverse_sym() else {
                    return false;
                };
                let cov = sm_inv.mul_sym(&m).scale(r1);
                if !cov.diag_finite() {
                    return false;
                }
                let xp = guard(p, s.down + cov.mul_vec(&e).scale(g / r1)); // K e, R-08
                (xp, TiltCovariance::Full(cap(p, cov).floor_diag(floor)))
            }
        };
        // A reading of no specific force (free fall, |y| ≪ g) against a wide-open
        // covariance gives K ≈ I/g and x⁻ + K e = x⁻ − x⁻ = 0 to rounding (exactly 0 in
        // f32): the update then says nothing about the direction, and is not applied.
        if !xp.is_finite() || xp.norm_sq() == T::ZERO {
            return false;
        }
        s.down = xp;
        s.cov = cov;
        true
    }

    /// A gravity measurement `y = g x + noise(r1 I)` from outside the per-sample update
    /// (the gyro-bias filter's GNSS mean windows): no low-pass, no adaptive noise, no
    /// `a⁺` change. Returns whether it was applied.
    ///
    /// A long mean is the better evidence: when its innovation across the state exceeds
    /// the χ²₂ 99.9 % gate of what the covariance and `r1` predict, the covariance across
    /// the state first opens to match it (the per-sample updates had made it overconfident).
    pub fn update_gravity(&mut self, p: &Params, c: &Coefficients<T>, y: &Vec3<T>, r1: T) -> bool {
        self.update_external(p, c, y, r1, true)
    }

    /// A level measurement `y = g x + noise(r1 I)` (the acceleration matching's level
    /// residual, `tilt_accel_match`), as [`TiltFilter::update_gravity`] but refused
    /// (returns false) beyond the gate: one interval is not better evidence than the
    /// state, and a heading error or a velocity the receiver filtered shows there first.
    pub fn update_level(&mut self, p: &Params, c: &Coefficients<T>, y: &Vec3<T>, r1: T) -> bool {
        self.update_external(p, c, y, r1, false)
    }

    /// The two above: beyond the gate, open the covariance (`open`) or refuse.
    fn update_external(
        &mut self,
        p: &Params,
        c: &Coefficients<T>,
        y: &Vec3<T>,
        r1: T,
        open: bool,
    ) -> bool {
        if !(r1 > T::ZERO) {
            return false;
        }
        let g = c.g;
        let x = self.state.down;
        let e = *y - x.scale(g);
        let ep = e - x.scale(x.dot(&e));
        // weighed against the monitored covariance `m P1` (`m` the monitor's ratio, 1
        // when it is off): the per-sample updates' correlated errors leave the state `m`
        // times less certain than `P1`, an independent measurement is not. `m P1` against
        // `r1` is `P1` against `r1 / m`: the gain and the posterior follow from that.
        let m = self.state.monitor_ratio.max(T::ONE);
        let r1 = r1 / m;
        let predicted = g * g * self.state.cov.trace_across(&x) + T::TWO * r1;
        let seen = ep.norm_sq();
        // per axis the predicted variance is `predicted / 2`: the χ²₂ statistic is `2 seen / predicted`
        let gate = T::from_f64(GRAVITY_GATE) * predicted * m;
        if !open && !(T::TWO * seen <= gate) {
            return false;
        }
        if T::TWO * seen > gate {
            // at most to a direction about which nothing is known, as `reopen` (a reading
            // of 1e14 m/s² in f32 opened it to ∞; found by fuzzing)
            let room = (T::from_f64(LOST_VAR) - self.state.cov.trace() * T::HALF).max(T::ZERO);
            let by = ((seen / m - predicted) / (T::TWO * g * g)).min(room);
            self.state.cov = match self.state.cov.add_across(&x, by) {
                #[cfg(feature = "full-covariance")]
                TiltCovariance::Full(m) => TiltCovariance::Full(cap(p, m)),
                structured => structured,
            };
        }
        self.correct(p, &e, r1, g)
    }

    /// Posterior down vector `x⁺` (unit in Recommended mode).
    pub fn down(&self) -> Vec3<T> {
        self.state.down
    }

    /// Roll and pitch (rad) with their 1σ (rad), by first-order propagation of `P1`
    /// plus `consider_var (I − x xᵀ)`, a tilt variance (rad²) the filter does not carry
    /// (the unestimated accelerometer bias, `accel_bias_sigma_m_s2`).
    /// The covariance is the filter's scaled by the consistency monitor's ratio when it
    /// exceeds 1 (`tilt_sigma_monitor`; the ratio stays 1 when it is off).
    pub fn roll_pitch_with_sigma(&self, consider_var: T) -> ((T, T), (T, T)) {
        self.roll_pitch_with_sigma_scaled(consider_var, self.state.monitor_ratio.max(T::ONE))
    }

    /// [`TiltFilter::roll_pitch_with_sigma`] with the filter's own covariance (no monitor
    /// scale): what the gains assume, for the heading aiding's matching noise.
    pub fn roll_pitch_with_filter_sigma(&self, consider_var: T) -> ((T, T), (T, T)) {
        self.roll_pitch_with_sigma_scaled(consider_var, T::ONE)
    }

    fn roll_pitch_with_sigma_scaled(&self, consider_var: T, scale: T) -> ((T, T), (T, T)) {
        let x = self.state.down;
        let (roll, pitch) = crate::math::roll_pitch_from_down(&x);
        let (x1, x2, x3) = (x.0[0], x.0[1], x.0[2]);
        let h2 = x2 * x2 + x3 * x3;
        let tiny = T::from_f64(1e-30);
        let h = h2.sqrt().max(tiny);
        let r2 = (x1 * x1 + h2).max(tiny);
        let h2s = h2.max(tiny);
        // ∂φ/∂x and ∂θ/∂x of eq. 2–3.
        let jr = Vec3::new(T::ZERO, x3 / h2s, -x2 / h2s);
        let jp = Vec3::new(-h / r2, x1 * x2 / (h * r2), x1 * x3 / (h * r2));
        let p = &(self.state.cov.matrix(&x).scale(scale)
            + crate::math::perp_projector(&x, consider_var));
        let var_r = jr.dot(&p.mul_vec(&jr)).max(T::ZERO);
        let var_p = jp.dot(&p.mul_vec(&jp)).max(T::ZERO);
        ((roll, pitch), (var_r.sqrt(), var_p.sqrt()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::dcm_from_euler;

    fn setup() -> (Params, Coefficients<f64>) {
        let p = Params::default();
        let c = p.coefficients(0.01).unwrap_or_else(|e| panic!("{e}"));
        (p, c)
    }

    // ALGORITHM.md §12 test 3: Q of eq. 17 is PSD with its null space along x.
    #[test]
    fn process_noise_is_psd_with_null_space_along_x() {
        let x = Vec3::new(0.2, -0.3, 0.9).normalized();
        let xs = x.skew();
        let q = xs.mul_mat(&Mat3::diag(1e-6)).mul_mat(&xs).scale(-1.0);
        assert!(q.mul_vec(&x).norm() < 1e-18);
        for v in [
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.3, 1.0, -0.2),
            Vec3::new(-1.0, 2.0, 0.5),
        ] {
            assert!(v.dot(&q.mul_vec(&v)) >= -1e-20);
        }
        // equals Δt² σ_g² (|x|² I − x xᵀ)
        let reference = Mat3::diag(1e-6 * x.norm_sq()) - x.outer(&x).scale(1e-6);
        for i in 0..3 {
            for j in 0..3 {
                assert!((q.0[i][j] - reference.0[i][j]).abs() < 1e-18);
            }
        }
    }

    // ALGORITHM.md §12 test 5 (first part): pure rotation about body x at 5 °/s.
    #[test]
    fn tracks_pure_roll_rotation() {
        let (p, c) = setup();
        let mut f = TiltFilter::new(&p, &c);
        let rate = 5f64.to_radians();
        let w = Vec3::new(rate, 0.0, 0.0);
        let g = c.g;
        f.initialise(&p, &c, &Vec3::new(0.0, 0.0, g));
        let dt = 0.01;
        for k in 1..=600 {
            let roll = rate * k as f64 * dt;
            let y = dcm_from_euler(roll, 0.0, 0.0).row(2).scale(g);
            f.predict(&p, &c, &w, dt, &Mat3::zero());
            assert!(
                f.update(&p, &c, &y, 0.15, false, true, false, f64::INFINITY, 0.0)
                    .applied
            );
        }
        let ((roll, pitch), (sr, sp)) = f.roll_pitch_with_sigma(0.0);
        assert!((roll - 30f64.to_radians()).abs() < 0.05f64.to_radians());
        assert!(pitch.abs() < 0.05f64.to_radians());
        assert!(sr > 0.0 && sp > 0.0 && sr < 0.01);
    }

    // The structured covariance is the full one in fewer numbers: run both forms side by
    // side on a consistent rotation (gyro and accelerometer agree, plus a disturbance),
    // with bias-change inflations and a reopen. They differ in where Q is added (about x
    // before the rotation in the full form, after it in the structured one), in the
    // structured form following x when the update moves it (the full matrix stays put),
    // and, after an inflation onto an existing extra direction, by the spread of the
    // smaller eigenvalue over the tangent plane. Measured: 5e-5 rad, 0.4 % of tr P.
    #[cfg(feature = "full-covariance")]
    #[test]
    fn structured_covariance_matches_the_full_matrix() {
        let (p, c) = setup();
        let mut st = TiltFilter::new(&p, &c);
        assert!(matches!(st.state().cov, TiltCovariance::Structured { .. }));
        let mut truth = dcm_from_euler(0.3, -0.2, 0.0);
        st.initialise(&p, &c, &truth.row(2).scale(c.g));
        let mut full = st;
        let mut s = *full.state();
        s.cov = TiltCovariance::Full(s.cov.matrix(&s.down));
        full.set_state(s);
        let (mut worst, mut worst_p): (f64, f64) = (0.0, 0.0);
        let dt = 0.01;
        for k in 0..3000 {
            let t = k as f64 * dt;
            let w = Vec3::new(0.8 * (1.3 * t).sin(), 0.5 * (0.7 * t).cos(), 0.3);
            // body rates: C_k = C_{k-1} Exp(ω Δt), down = third row of C
            truth = truth.mul_mat(&rotation_exp(&w.scale(dt)));
            let y = truth.row(2).scale(c.g) + Vec3::new(0.3 * (5.0 * t).sin(), 0.0, 0.1);
            for f in [&mut st, &mut full] {
                f.predict(&p, &c, &w, dt, &Mat3::zero());
                assert!(
                    f.update(&p, &c, &y, 0.15, false, true, false, f64::INFINITY, 0.0)
                        .applied
                );
                if k == 500 || k == 1000 || k == 1700 {
                    f.inflate_for_bias_change(&Vec3::new(1e-3, -2e-3, 5e-4), 2.0);
                }
                if k == 1500 {
                    f.reopen(c.tilt_init_var);
                }
            }
            let (a, b) = (st.state(), full.state());
            worst = worst.max((a.down - b.down).norm());
            let (ma, mb) = (a.cov.matrix(&a.down), b.cov.matrix(&b.down));
            let scale = mb.trace();
            for i in 0..3 {
                for j in 0..3 {
                    worst_p = worst_p.max((ma.0[i][j] - mb.0[i][j]).abs() / scale);
                }
            }
        }
        std::println!("largest differences: state {worst:e}, covariance {worst_p:e} of tr P");
        assert!(worst < 2e-4, "largest state difference {worst:e}");
        assert!(
            worst_p < 1e-2,
            "largest covariance difference {worst_p:e} of tr P"
        );
    }

    // u uᵀ + d dᵀ = w wᵀ + λ₂ ê êᵀ with ê ⊥ w: the remainder is rank one, PSD, of trace λ₂.
    #[test]
    fn merge_rank_one_keeps_the_principal_direction() {
        let x = Vec3::new(0.2, -0.3, 0.9).normalized();
        let perp = |v: Vec3<f64>| v - x.scale(v.dot(&x));
        for (u, d) in [
            (Vec3::new(1e-3, 2e-3, 0.0), Vec3::new(-5e-4, 1e-3, 3e-4)),
            (Vec3::zero(), Vec3::new(1e-3, 0.0, 0.0)),
            (Vec3::new(2e-3, 0.0, 1e-3), Vec3::zero()),
            (Vec3::new(1e-3, 1e-3, 0.0), Vec3::new(1e-3, 1e-3, 0.0)),
        ] {
            let (u, d) = (perp(u), perp(d));
            let (w, l2) = merge_rank_one(&u, &d);
            let rest = u.outer(&u) + d.outer(&d) - w.outer(&w);
            let frob = rest.0.iter().flatten().map(|v| v * v).sum::<f64>().sqrt();
            assert!(l2 >= 0.0);
            assert!((rest.trace() - l2).abs() < 1e-15, "{u:?} {d:?}");
            assert!((frob - l2).abs() < 1e-12, "{u:?} {d:?}: {frob} vs {l2}");
            assert!(w.norm_sq() + 1e-18 >= l2);
        }
    }

    /// A static unit read with `noise` added per sample (`vibration_lowpass`: the default
    /// 0.1 s low-pass of the GNSS-aided path, else the raw reading); returns the monitor's
    /// ratio at the end and the mean of `err² / σ²` over the second half (roll and pitch
    /// summed) with the monitored and with the filter's own σ.
    fn monitored_static_run(
        vibration_lowpass: bool,
        mut noise: impl FnMut() -> Vec3<f64>,
    ) -> (f64, f64, f64) {
        let (mut p, _) = setup();
        if !vibration_lowpass {
            p.accel_vibration_lowpass_s = 0.0;
        }
        let c = p.coefficients(0.01).unwrap_or_else(|e| panic!("{e}"));
        let mut f = TiltFilter::new(&p, &c);
        f.initialise(&p, &c, &Vec3::new(0.0, 0.0, c.g));
        let (n, mut with, mut without) = (60_000, 0.0, 0.0);
        for k in 0..n {
            f.predict(&p, &c, &Vec3::zero(), 0.01, &Mat3::zero());
            let y = Vec3::new(0.0, 0.0, c.g) + noise();
            f.update(&p, &c, &y, 0.0, false, false, false, f64::INFINITY, 0.0);
            if k >= n / 2 {
                let ((r, pi), (sr, sp)) = f.roll_pitch_with_sigma(0.0);
                let (_, (fr, fp)) = f.roll_pitch_with_filter_sigma(0.0);
                with += (r * r + pi * pi) / (sr * sr + sp * sp);
                without += (r * r + pi * pi) / (fr * fr + fp * fp);
            }
        }
        let m = (n / 2) as f64;
        (f.state().monitor_ratio, with / m, without / m)
    }

    /// Gaussian samples from a fixed linear congruential generator (Box–Muller).
    fn gauss(seed: &mut u64) -> f64 {
        let mut uniform = || {
            *seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((*seed >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        let (u, v) = (uniform(), uniform());
        (-2.0 * u.ln()).sqrt() * (core::f64::consts::TAU * v).cos()
    }

    fn white(seed: &mut u64) -> Vec3<f64> {
        Vec3::new(gauss(seed), gauss(seed), gauss(seed)).scale(0.03)
    }

    /// GIVEN a static unit whose readings carry white noise of the modelled variance,
    /// WHEN the tilt filter measures the raw reading, THEN the consistency monitor's ratio
    /// stays below 1.6 and the σ is not inflated (measured: ratio 0.32, `err²/σ²` 0.34, the
    /// adaptive noise's own margin); WHEN it measures the 0.1 s vibration low-pass (the
    /// GNSS-aided path, whose output is correlated over about ten samples but counted as
    /// white with the low-pass's smaller variance), THEN the filter's own σ is
    /// overconfident and the monitored σ is not (7.1 → 1.2); WHEN the readings carry a
    /// horizontal acceleration correlated over 2 s (as waves), THEN the ratio is large and
    /// the monitored σ covers most of the error the filter's own σ does not (ratio 134,
    /// `err²/σ²` 419 → 3.0).
    #[test]
    fn monitor_tells_white_from_correlated_innovations() {
        let mut seed = 7u64;
        let (ratio, with, without) = monitored_static_run(false, || white(&mut seed));
        assert!(ratio < 1.6, "white: ratio {ratio}");
        assert!(with < 2.0, "white: err²/σ² {with} ({without})");
        let (ratio, with, without) = monitored_static_run(true, || white(&mut seed));
        assert!(ratio > 3.0, "low-passed: ratio {ratio}");
        assert!(
            (0.5..2.0).contains(&with) && without > 3.0,
            "low-passed: {with} {without}"
        );
        let (mut seed, mut a) = (11u64, Vec3::zero());
        let rho = (-0.01f64 / 2.0).exp();
        let (ratio, with, without) = monitored_static_run(false, || {
            let w = Vec3::new(gauss(&mut seed), gauss(&mut seed), 0.0);
            a = a.scale(rho) + w.scale(0.3 * (1.0 - rho * rho).sqrt());
            a + white(&mut seed)
        });
        assert!(ratio > 10.0, "correlated: ratio {ratio}");
        assert!(
            with < 5.0 && without > 30.0 * with,
            "correlated: {with} {without}"
        );
    }

    #[test]
    fn static_converges_to_measured_gravity() {
        let (p, c) = setup();
        let mut f = TiltFilter::new(&p, &c);
        let y = Vec3::new(0.5, -1.0, 9.7);
        f.initialise(&p, &c, &Vec3::new(0.0, 0.0, 9.8));
        for _ in 0..3000 {
            f.predict(&p, &c, &Vec3::zero(), 0.01, &Mat3::zero());
            f.update(&p, &c, &y, 0.15, false, true, false, f64::INFINITY, 0.0);
        }
        assert!((f.down() - y.normalized()).norm() < 1e-4);
    }
}
