//! Filter 2: the gyro-bias Kalman filter (ALGORITHM.md §5, eqs. 30–44).
//!
//! The state is the total gyro bias `b` (rad/s, sensor axes). The observation
//! compares the accelerometer at the end of a window with the accelerometer
//! at its start carried forward by the **raw** gyro (eq. 32–35): a bias makes
//! the carried vector drift away from the measured one, at a rate
//! `−[y0×] b`. Only the components of `b` perpendicular to gravity are
//! observable in any one window (§5.5).

use crate::math::{rotation_exp, Mat3, Vec3};
use crate::params::{BiasNoiseModel, BiasUpdate, Coefficients, Params, WindowPropagation};
use crate::real::Real;

const COV_FLOOR: f64 = 1e-20;

/// Plain-data state of the bias window (§5.4).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct BiasWindow<T> {
    /// A window is open.
    pub active: bool,
    /// `y_{t0}`, the gravity reading at the window start, m/s².
    pub y0: Vec3<T>,
    /// `v`: `y0` carried forward by the raw gyro (exact propagation, R-18; first-order
    /// windows compute it at the update), m/s².
    pub v: Vec3<T>,
    /// `J = ∂v/∂b`, m/s² per rad/s.
    pub jac: Mat3<T>,
    /// `Σ Δt ω_G` since the window start (first-order U, eq. 35), rad.
    pub rot_sum: Vec3<T>,
    /// Samples integrated, `L = k − k0`.
    pub samples: usize,
    /// Time integrated, `T_w = Σ Δt`, s.
    pub elapsed_s: T,
    /// A motion window (opened during detected acceleration, extension): it ends after
    /// `bias_motion_window_s` and carries the external-acceleration variance below.
    pub motion: bool,
    /// External-acceleration variance at the motion window's start, (m/s²)² per axis.
    pub motion_var_m2_s4: T,
}

impl<T: Real> BiasWindow<T> {
    /// A closed window.
    pub fn closed() -> Self {
        BiasWindow {
            active: false,
            y0: Vec3::zero(),
            v: Vec3::zero(),
            jac: Mat3::zero(),
            rot_sum: Vec3::zero(),
            samples: 0,
            elapsed_s: T::ZERO,
            motion: false,
            motion_var_m2_s4: T::ZERO,
        }
    }
}

/// The motion-window input of one sample: the gravity reading to use (vibration
/// low-passed) and the external-acceleration variance the tilt filter assumes now.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotionInput<T> {
    /// Gravity reading, m/s².
    pub y_m_s2: Vec3<T>,
    /// External-acceleration variance per axis, (m/s²)².
    pub var_m2_s4: T,
}

/// Plain-data state of a GNSS mean window (extension, `bias_gnss_window_s`): two halves
/// between three GNSS fixes, each half's gravity readings summed in the current sensor
/// frame (carried by the gyro less the bias `b0` of the window's start).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MeanWindow<T> {
    /// 0 closed, 1 first half, 2 second half.
    pub phase: u8,
    /// Bias estimate at the window's start, removed from the gyro that carries the sums,
    /// rad/s.
    pub b0_rad_s: Vec3<T>,
    /// Sum of the first half's readings, carried to the current frame, m/s².
    pub sum_a: Vec3<T>,
    /// `−∂ sum_a / ∂b`, m/s² per rad/s.
    pub jac_a: Mat3<T>,
    /// Readings in the first half.
    pub n_a: u32,
    /// Sum of the second half's readings, carried to the current frame, m/s².
    pub sum_b: Vec3<T>,
    /// `−∂ sum_b / ∂b`, m/s² per rad/s.
    pub jac_b: Mat3<T>,
    /// Readings in the second half.
    pub n_b: u32,
    /// Sum of `(|y| − g)²` over the window, (m/s²)².
    pub dev_sq: T,
    /// Time since the window's start, s.
    pub elapsed_s: T,
    /// GNSS fixes at the starts of the halves `(t_s, NED velocity m/s)`.
    pub fix0: (f64, Vec3<T>),
    /// See `fix0`.
    pub fix1: (f64, Vec3<T>),
    /// Sum of the window's gravity readings as read (not carried), m/s²: its direction
    /// is the window's mean down vector in the sensor frame.
    pub sum_raw: Vec3<T>,
}

impl<T: Real> MeanWindow<T> {
    /// A closed window.
    pub fn closed() -> Self {
        MeanWindow {
            phase: 0,
            b0_rad_s: Vec3::zero(),
            sum_a: Vec3::zero(),
            jac_a: Mat3::zero(),
            n_a: 0,
            sum_b: Vec3::zero(),
            jac_b: Mat3::zero(),
            n_b: 0,
            dev_sq: T::ZERO,
            elapsed_s: T::ZERO,
            fix0: (f64::NEG_INFINITY, Vec3::zero()),
            fix1: (f64::NEG_INFINITY, Vec3::zero()),
            sum_raw: Vec3::zero(),
        }
    }
}

/// What a GNSS fix did to the mean window.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeanOutcome<T> {
    /// The bias update, if any.
    pub event: BiasEvent,
    /// A half ended: its gravity measurement `(y, r)` for the tilt filter, m/s² and
    /// (m/s²)² per axis.
    pub gravity: Option<(Vec3<T>, T)>,
}

/// What the estimator knows at a GNSS fix, for the mean windows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FixContext<T> {
    /// Down vector (sensor frame).
    pub down: Vec3<T>,
    /// GNSS velocity noise variance per axis, (m/s)².
    pub vel_var: T,
    /// The heading (rad) and its variance (rad²) when it is known well enough to carry
    /// the GNSS accelerations' horizontal part into the sensor frame; `None` otherwise.
    pub heading: Option<(T, T)>,
}

/// What is known of the NED acceleration `a` (m/s²) in the sensor frame of the down vector
/// `down`, and the variance per horizontal axis of the rest: with the `heading` (rad, and
/// its variance, rad²), the whole of it, its horizontal part off by the heading error
/// (`|a_h|² σ_ψ²`); without, the vertical part alone, the horizontal part noise of its
/// magnitude, half on each horizontal axis.
fn kinematic<T: Real>(down: &Vec3<T>, heading: Option<(T, T)>, a: &Vec3<T>) -> (Vec3<T>, T) {
    let h2 = a.0[0] * a.0[0] + a.0[1] * a.0[1];
    match heading {
        Some((yaw, var)) => (crate::math::nav_to_sensor(down, yaw, a), h2 * var),
        None => (down.scale(a.0[2]), h2 * T::HALF),
    }
}

/// Plain-data state of the gyro-bias filter.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct GyroBiasState<T> {
    /// Bias estimate `b̂`, rad/s.
    pub bias_rad_s: Vec3<T>,
    /// Its covariance `P_b`, (rad/s)².
    pub cov: Mat3<T>,
    /// The observation window.
    pub window: BiasWindow<T>,
    /// Last observation residual `z_b − H_b b⁻`, m/s².
    pub innovation_m_s2: Vec3<T>,
    /// Number of measurement updates so far.
    pub updates: u32,
    /// The GNSS mean window (extension).
    pub mean: MeanWindow<T>,
    /// GNSS mean windows that ended (their halves grow from a quarter of
    /// `bias_gnss_window_s` to all of it over the first ones).
    pub mean_windows: u32,
}

/// What the bias filter did on one sample.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BiasEvent {
    /// A measurement update was applied.
    pub updated: bool,
    /// A window reached its end with acceleration detected and was discarded.
    pub skipped: bool,
    /// A first-order window exceeded `Θ_max` and was abandoned.
    pub abandoned: bool,
    /// A new window was opened.
    pub started: bool,
    /// An update was rejected by the innovation gate.
    pub gated: bool,
}

enum Update {
    Applied,
    Gated,
    Failed,
}

/// The gyro-bias filter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GyroBiasFilter<T> {
    state: GyroBiasState<T>,
}

impl<T: Real> GyroBiasFilter<T> {
    /// Zero bias with `P_b,0` (§8), no window.
    pub fn new(c: &Coefficients<T>) -> Self {
        GyroBiasFilter {
            state: GyroBiasState {
                bias_rad_s: Vec3::zero(),
                cov: Mat3::diag(c.bias_init_var),
                window: BiasWindow::closed(),
                innovation_m_s2: Vec3::zero(),
                updates: 0,
                mean: MeanWindow::closed(),
                mean_windows: 0,
            },
        }
    }

    /// Plain-data state.
    pub fn state(&self) -> &GyroBiasState<T> {
        &self.state
    }

    /// Replace the state.
    pub fn set_state(&mut self, s: GyroBiasState<T>) {
        self.state = s;
    }

    /// Bias estimate, rad/s.
    pub fn bias(&self) -> Vec3<T> {
        self.state.bias_rad_s
    }

    /// Bias covariance, (rad/s)².
    pub fn cov(&self) -> Mat3<T> {
        self.state.cov
    }

    /// Direct bias measurement from a rest (`rest.rs`): `z = mean raw gyro`, `H = I`,
    /// `R = (N_g²/T + σ_floor²) I`, with the same innovation gate. Returns whether it
    /// was applied.
    pub fn rest_update(&mut self, c: &Coefficients<T>, mean_gyr: &Vec3<T>, duration_s: T) -> bool {
        let s = &mut self.state;
        let r = Mat3::diag(c.gyro_psd / duration_s.max(T::EPSILON) + c.rest_floor_var);
        let innov = *mean_gyr - s.bias_rad_s;
        let sm = s.cov + r;
        let Some(sm_inv) = sm.symmetrize().inverse_spd() else {
            return false;
        };
        if !(innov.dot(&sm_inv.mul_vec(&innov)) <= c.bias_gate) {
            return false;
        }
        let k = s.cov.mul_mat(&sm_inv);
        let ik = Mat3::identity() - k;
        let mut b = s.bias_rad_s + k.mul_vec(&innov);
        for v in b.0.iter_mut() {
            *v = v.clamp(-c.bias_limit, c.bias_limit);
        }
        let cov = ik.congruence(&s.cov) + k.congruence(&r);
        if !b.is_finite() || !cov.is_finite() {
            return false;
        }
        s.bias_rad_s = b;
        s.cov = cov.condition_covariance(T::from_f64(COV_FLOOR));
        s.updates = s.updates.saturating_add(1);
        true
    }

    /// Close the window without using it (after a gap).
    pub fn abandon_window(&mut self) {
        self.state.window = BiasWindow::closed();
        self.state.mean = MeanWindow::closed();
    }

    /// One IMU step of the GNSS mean window: carry its sums by the gyro less `b0`
    /// (exact propagation as R-18) and add the reading `y` to the current half.
    pub fn step_mean(&mut self, c: &Coefficients<T>, dt: T, w_raw: &Vec3<T>, y: &Vec3<T>) {
        let m = &mut self.state.mean;
        if m.phase == 0 {
            return;
        }
        let phi = rotation_exp(&(*w_raw - m.b0_rad_s).scale(-dt));
        m.jac_a = phi.mul_mat(&m.jac_a) - m.sum_a.skew().scale(dt);
        m.sum_a = phi.mul_vec(&m.sum_a);
        if m.phase == 2 {
            m.jac_b = phi.mul_mat(&m.jac_b) - m.sum_b.skew().scale(dt);
            m.sum_b = phi.mul_vec(&m.sum_b) + *y;
            m.n_b += 1;
        } else {
            m.sum_a += *y;
            m.n_a += 1;
        }
        m.sum_raw += *y;
        let dev = y.norm() - c.g;
        m.dev_sq += dev * dev;
        m.elapsed_s += dt;
    }

    /// A GNSS fix `(t_s, v)` for the mean window: it opens a window, starts its second
    /// half, or ends it (each half at least `bias_gnss_window_s`) with a measurement
    /// update, and opens the next. Returns what was done and, when a half has just
    /// ended, the gravity measurement of that half for the tilt filter.
    pub fn mean_fix(
        &mut self,
        p: &Params,
        c: &Coefficients<T>,
        t_s: f64,
        v: &Vec3<T>,
        ctx: &FixContext<T>,
    ) -> MeanOutcome<T> {
        let mut out = MeanOutcome {
            event: BiasEvent::default(),
            gravity: None,
        };
        if p.bias_gnss_window_s <= 0.0 {
            return out;
        }
        // The first windows are short: while the bias is unlearnt the tilt drifts by
        // `σ_b T` over a half, and a short window, though noisier (its own `R` says by how
        // much), learns most of it at once; the halves then double to their full length,
        // whose mean averages out more motion.
        let half = p.bias_gnss_window_s / f64::from(1u32 << (2 - self.state.mean_windows.min(2)));
        let fix = (t_s, *v);
        match self.state.mean.phase {
            1 if t_s - self.state.mean.fix0.0 >= half => {
                let m = self.state.mean;
                out.gravity =
                    self.half_gravity(c, ctx, (m.sum_a, m.jac_a, m.n_a), m.fix0, fix, m.n_a);
                let m = &mut self.state.mean;
                m.phase = 2;
                m.fix1 = fix;
            }
            2 if t_s - self.state.mean.fix1.0 >= half => {
                match self.update_mean(c, t_s, v, ctx) {
                    Update::Applied => out.event.updated = true,
                    Update::Gated => out.event.gated = true,
                    Update::Failed => {}
                }
                let m = self.state.mean;
                out.gravity = self.half_gravity(
                    c,
                    ctx,
                    (m.sum_b, m.jac_b, m.n_b),
                    m.fix1,
                    fix,
                    m.n_a + m.n_b,
                );
                self.open_mean(fix);
                self.state.mean_windows = self.state.mean_windows.saturating_add(1);
                out.event.started = true;
            }
            0 => {
                self.open_mean(fix);
                out.event.started = true;
            }
            _ => {}
        }
        out
    }

    fn open_mean(&mut self, fix: (f64, Vec3<T>)) {
        let m = &mut self.state.mean;
        *m = MeanWindow::closed();
        m.phase = 1;
        m.b0_rad_s = self.state.bias_rad_s;
        m.fix0 = fix;
    }

    /// Gravity in the current frame from one half: its mean reading (carried here, less
    /// the drift of the bias estimated since `b0`) plus the GNSS mean acceleration,
    /// `g x = ȳ + Cᵀ ā` (its vertical part alone while no heading is given); what
    /// is not known of `ā` and the remaining bias uncertainty carried over the half are
    /// its noise (variance per axis).
    fn half_gravity(
        &self,
        c: &Coefficients<T>,
        ctx: &FixContext<T>,
        (sum, jac, n): (Vec3<T>, Mat3<T>, u32),
        (ts, vs): (f64, Vec3<T>),
        (te, ve): (f64, Vec3<T>),
        n_dev: u32,
    ) -> Option<(Vec3<T>, T)> {
        let s = &self.state;
        let m = &s.mean;
        if n == 0 || n_dev == 0 || !(te > ts) {
            return None;
        }
        let span = T::from_f64(te - ts);
        let inv_n = T::ONE / T::from_f64(n as f64);
        let a = (ve - vs).scale(T::ONE / span);
        let h = jac.scale(inv_n);
        let (known, kin) = kinematic(&ctx.down, ctx.heading, &a);
        let y = sum.scale(inv_n) + h.mul_vec(&(s.bias_rad_s - m.b0_rad_s)) + known;
        let vel = T::TWO * ctx.vel_var / (span * span);
        let dev = m.dev_sq / T::from_f64(n_dev as f64);
        let bias = h.congruence(&s.cov).trace() * T::HALF;
        let gyro = c.g * c.g * m.elapsed_s * c.gyro_psd;
        let r = kin + vel + (c.accel_var + dev) * inv_n + bias + gyro + c.bias_floor_var;
        (y.is_finite() && r.is_finite()).then_some((y, r))
    }

    /// The mean window's measurement: `z = ȳ_B − ȳ_A − Cᵀ(ā_A − ā_B) = (H_A − H_B)(b − b0)`
    /// with `ā` the GNSS mean accelerations of the halves (the horizontal part only when
    /// a heading is given, `FixContext::heading`).
    fn update_mean(
        &mut self,
        c: &Coefficients<T>,
        t2: f64,
        v2: &Vec3<T>,
        ctx: &FixContext<T>,
    ) -> Update {
        let s = &mut self.state;
        let m = &s.mean;
        if m.n_a == 0 || m.n_b == 0 {
            return Update::Failed;
        }
        let (t0, v0) = m.fix0;
        let (t1, v1) = m.fix1;
        let ta = T::from_f64(t1 - t0);
        let tb = T::from_f64(t2 - t1);
        let (na, nb) = (T::from_f64(m.n_a as f64), T::from_f64(m.n_b as f64));
        // kinematic: ȳ_B − ȳ_A = Cᵀ(ā_A − ā_B) (y = Cᵀ(gⁿ − a))
        let da = (v1 - v0).scale(T::ONE / ta) - (*v2 - v1).scale(T::ONE / tb);
        let x = ctx.down;
        // the vertical part is removed; the horizontal part too once a heading is given
        // (`FixContext::heading`); before, its direction is unknown and it is noise of its
        // magnitude, half on each horizontal axis (the heading's own start may need the
        // bias)
        let dz = m.sum_b.scale(T::ONE / nb) - m.sum_a.scale(T::ONE / na);
        // The bias along the window's mean down vector (in the sensor frame, where the
        // bias is fixed) turns each reading about itself: it acts only at second order,
        // where the model is least exact (the readings' spread, a scale error), so the
        // observation is given no first-order sensitivity to it. The present down vector
        // would not do for a unit that rolls and pitches: the readings were taken at
        // other attitudes, and two windows at different attitudes would claim the
        // vertical bias between them (docs/extensions.md, `bias_gnss_window_s`).
        let s2 = m.sum_raw.norm_sq();
        let along = if s2 > T::ZERO {
            m.sum_raw.outer(&m.sum_raw).scale(T::ONE / s2)
        } else {
            x.outer(&x)
        };
        let jac = m.jac_a.scale(T::ONE / na) - m.jac_b.scale(T::ONE / nb);
        let h = jac.mul_mat(&(Mat3::identity() - along));
        // R: GNSS velocity noise of ā_A − ā_B, the horizontal part not known, the
        // readings' noise and departure from g averaged over each half, the gyro's
        // angle random walk carrying the sums, and the floor
        let ia = T::ONE / ta;
        let ib = T::ONE / tb;
        let vel = ctx.vel_var * (ia * ia + (ia + ib) * (ia + ib) + ib * ib);
        let n = na + nb;
        let dev = m.dev_sq / n;
        let avg = (c.accel_var + dev) * (T::ONE / na + T::ONE / nb);
        let g2 = c.g * c.g;
        let horiz = Mat3::diag(T::ONE) - x.outer(&x);
        let gyro = horiz.scale(g2 * m.elapsed_s * c.gyro_psd);
        // along gravity the bias acts only at second order, (g θ²/2 for a carried angle θ:
        // 0.3 m/s² at 15°), while the readings' departure from g shows there: that
        // component is left out (its variance g²)
        let (known, kin_var_h) = kinematic(&x, ctx.heading, &da);
        let mut r = Mat3::diag(vel + avg + c.bias_floor_var)
            + horiz.scale(kin_var_h)
            + gyro
            + x.outer(&x).scale(g2);
        // With the heading, the whole of ā_A − ā_B is removed (what is left is the
        // heading's error); the bias along the mean down vector, left out of `h`, then
        // turns the readings' horizontal accelerations against the GNSS's at first order,
        // and its uncertainty is noise of the measurement.
        if ctx.heading.is_some() {
            r = r + jac.mul_mat(&along).congruence(&s.cov);
        }
        let predicted = h.mul_vec(&(s.bias_rad_s - m.b0_rad_s));
        self.apply(c, &h, &r, dz - known - predicted)
    }

    /// The Kalman update of filter 2 with observation matrix `h`, noise `r` and innovation
    /// `innov` (m/s²), behind the χ² gate (not in the paper); the bias is clamped at the
    /// numerical guard and the covariance takes the Joseph form.
    fn apply(&mut self, c: &Coefficients<T>, h: &Mat3<T>, r: &Mat3<T>, innov: Vec3<T>) -> Update {
        let s = &mut self.state;
        let pm = s.cov;
        let sm = h.congruence(&pm) + *r;
        let Some(sm_inv) = sm.symmetrize().inverse_spd() else {
            return Update::Failed;
        };
        s.innovation_m_s2 = innov;
        // Innovation gate (χ², not in the paper): νᵀ S⁻¹ ν.
        let d2 = innov.dot(&sm_inv.mul_vec(&innov));
        if !(d2 <= c.bias_gate) {
            return Update::Gated;
        }
        let k = pm.mul_mat(&h.transpose()).mul_mat(&sm_inv);
        let mut b = s.bias_rad_s + k.mul_vec(&innov);
        for v in b.0.iter_mut() {
            *v = v.clamp(-c.bias_limit, c.bias_limit); // numerical guard
        }
        let ikh = Mat3::identity() - k.mul_mat(h);
        let cov = ikh.congruence(&pm) + k.congruence(r);
        if !b.is_finite() || !cov.is_finite() {
            return Update::Failed;
        }
        s.bias_rad_s = b;
        s.cov = cov.condition_covariance(T::from_f64(COV_FLOOR));
        s.updates = s.updates.saturating_add(1);
        Update::Applied
    }

    /// Set a known bias (e.g. from a static calibration) with its variance.
    pub fn set_bias(&mut self, bias_rad_s: Vec3<T>, var: T) {
        self.state.bias_rad_s = bias_rad_s;
        self.state.cov = Mat3::diag(var);
    }

    /// Process model, eq. 30 with R-15: `b⁻ = k_b b⁺`, `P⁻ = k_b² P⁺ + q_b I`.
    fn predict(&mut self, c: &Coefficients<T>, dt: T) {
        let s = &mut self.state;
        if c.bias_inv_tau > T::ZERO {
            let kb = (-dt * c.bias_inv_tau).exp();
            s.bias_rad_s = s.bias_rad_s.scale(kb);
            s.cov = s.cov.scale(kb * kb);
        }
        s.cov = s.cov + Mat3::diag(c.bias_rw_psd * dt);
    }

    fn open_window(&mut self, y: &Vec3<T>) {
        let w = &mut self.state.window;
        *w = BiasWindow::closed();
        w.active = true;
        w.y0 = *y;
        w.v = *y;
    }

    /// One IMU sample (ALGORITHM.md §5.4 and §7 step 6): predict; advance the open
    /// window with the raw gyro `w_raw` held over `dt`; update at the window end
    /// (or every sample in [`BiasUpdate::PerSample`]); open a new window at a quiet
    /// sample. `y` is the gravity reading of this sample, `accel_ext` filter 1's
    /// `a⁺` (used only by eq. 41 as printed), `alpha` the detector flag.
    ///
    /// With `motion` (extension, `bias_motion_window_s`), a window also opens while
    /// acceleration is detected: a motion window, `bias_motion_window_s` long, whose
    /// readings at both ends carry the external-acceleration variance of `motion` (the
    /// larger of the start's and the end's). Its signal `g |b⊥| T` grows with its length
    /// while that noise does not, so sustained motion no longer starves the bias.
    #[allow(clippy::too_many_arguments)] // the inputs of one step, each named in §7
    pub fn step(
        &mut self,
        p: &Params,
        c: &Coefficients<T>,
        dt: T,
        w_raw: &Vec3<T>,
        y: &Vec3<T>,
        accel_ext: &Vec3<T>,
        alpha: bool,
        motion: Option<MotionInput<T>>,
    ) -> BiasEvent {
        let mut ev = BiasEvent::default();
        if self.state.window.active && self.state.window.motion {
            self.predict(c, dt);
            self.step_motion_window(p, c, dt, w_raw, motion, &mut ev);
            if !self.state.window.active && !alpha {
                self.open_window(y);
                ev.started = true;
            }
            return ev;
        }
        self.predict(c, dt);
        if self.state.window.active {
            let w = &mut self.state.window;
            w.samples += 1;
            w.elapsed_s += dt;
            match p.bias_window_propagation {
                WindowPropagation::Exact => {
                    // Φ = Exp(−Δt ω), J ← Φ J − Δt [v×], v ← Φ v
                    let phi = rotation_exp(&w_raw.scale(-dt));
                    w.jac = phi.mul_mat(&w.jac) - w.v.skew().scale(dt);
                    w.v = phi.mul_vec(&w.v);
                }
                WindowPropagation::FirstOrder => {
                    // eq. 35: U = I + Δt Σ[ω×]; v and H_b follow from Σ when needed
                    w.rot_sum += w_raw.scale(dt);
                }
            }
            let abandon = p.bias_window_propagation == WindowPropagation::FirstOrder
                && w.rot_sum.norm() > c.bias_max_rotation;
            let at_end = w.samples >= c.bias_window_samples;
            if abandon {
                ev.abandoned = true;
                self.state.window.active = false;
            } else {
                let due = match p.bias_update {
                    BiasUpdate::PerWindow => at_end,
                    BiasUpdate::PerSample => true,
                };
                if due {
                    let inflate_inf = !(c.bias_accel_inflation.is_finite());
                    if alpha && inflate_inf {
                        ev.skipped = true;
                    } else {
                        match self.update_with(p, c, y, accel_ext, alpha, T::ZERO) {
                            Update::Applied => ev.updated = true,
                            Update::Gated => ev.gated = true,
                            Update::Failed => {}
                        }
                    }
                }
                if at_end {
                    self.state.window.active = false;
                }
            }
        }
        if !self.state.window.active && !alpha {
            self.open_window(y);
            ev.started = true;
        } else if !self.state.window.active && c.bias_motion_window_samples > 0 {
            if let Some(m) = motion {
                self.open_window(&m.y_m_s2);
                self.state.window.motion = true;
                self.state.window.motion_var_m2_s4 = m.var_m2_s4;
                ev.started = true;
            }
        }
        ev
    }

    /// Advance an open motion window (exact propagation) and update at its end.
    fn step_motion_window(
        &mut self,
        p: &Params,
        c: &Coefficients<T>,
        dt: T,
        w_raw: &Vec3<T>,
        motion: Option<MotionInput<T>>,
        ev: &mut BiasEvent,
    ) {
        let w = &mut self.state.window;
        w.samples += 1;
        w.elapsed_s += dt;
        let phi = rotation_exp(&w_raw.scale(-dt));
        w.jac = phi.mul_mat(&w.jac) - w.v.skew().scale(dt);
        w.v = phi.mul_vec(&w.v);
        if w.samples < c.bias_motion_window_samples {
            return;
        }
        let start_var = w.motion_var_m2_s4;
        self.state.window.active = false;
        // without the tilt filter's noise at the end (a gap, a saturated reading), drop it
        let Some(m) = motion else {
            ev.skipped = true;
            return;
        };
        let extra = T::TWO * start_var.max(m.var_m2_s4);
        match self.update_with(p, c, &m.y_m_s2, &Vec3::zero(), false, extra) {
            Update::Applied => ev.updated = true,
            Update::Gated => ev.gated = true,
            Update::Failed => {}
        }
    }

    /// Measurement update with eqs. 41–44 (Paper) or R-17/R-19 (Recommended), plus
    /// `extra_var` (m/s²)² on the diagonal of `R_b` (a motion window's acceleration).
    fn update_with(
        &mut self,
        p: &Params,
        c: &Coefficients<T>,
        y: &Vec3<T>,
        accel_ext: &Vec3<T>,
        alpha: bool,
        extra_var: T,
    ) -> Update {
        let s = &mut self.state;
        if p.bias_window_propagation == WindowPropagation::FirstOrder {
            let w = &mut s.window;
            // Uᵀ y0 = y0 − (Σ Δt ω) × y0 (eq. 35); H_b = −L Δt [y0×] (eq. 42)
            w.v = w.y0 - w.rot_sum.cross(&w.y0);
            w.jac = w.y0.skew().scale(-w.elapsed_s);
        }
        let w = &s.window;
        // eq. 41 (Paper: minus a⁺) / R-17: z_b = y_t − v
        let mut z = *y - w.v;
        if p.bias_subtract_accel_estimate {
            z -= *accel_ext;
        }
        let h = w.jac;
        // R_b: eq. 44 or R-19.
        let mut r = match p.bias_noise_model {
            BiasNoiseModel::Paper => Mat3::diag(c.accel_var),
            BiasNoiseModel::Propagated => {
                let y0 = w.y0;
                let gyro =
                    (Mat3::diag(y0.norm_sq()) - y0.outer(&y0)).scale(w.elapsed_s * c.gyro_psd);
                Mat3::diag(T::TWO * c.accel_var + c.bias_floor_var) + gyro
            }
        };
        if alpha && c.bias_accel_inflation.is_finite() {
            r = r + Mat3::diag(c.bias_accel_inflation);
        }
        if extra_var > T::ZERO {
            r = r + Mat3::diag(extra_var);
        }
        let innov = z - h.mul_vec(&s.bias_rad_s);
        self.apply(c, &h, &r, innov)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::dcm_from_euler;

    // GIVEN a NED acceleration and a tilted attitude, WHEN the heading is given, THEN the
    // whole acceleration is carried into the sensor frame (Cᵀ a) and what is left is the
    // heading's error, |a_h|² σ²; WHEN it is not, THEN only the vertical part is known and
    // the horizontal part is noise of half its square per axis
    #[test]
    fn kinematic_part_with_and_without_the_heading() {
        let (roll, pitch, yaw) = (0.2f64, -0.1f64, 2.5f64);
        let c = dcm_from_euler(roll, pitch, yaw);
        let down = c.row(2);
        let a = Vec3::new(1.5, -2.0, 0.4);
        let (known, var) = kinematic(&down, Some((yaw, 1e-4)), &a);
        assert!((known - c.transpose().mul_vec(&a)).norm() < 1e-12);
        assert!((var - 6.25 * 1e-4).abs() < 1e-15);
        let (known, var) = kinematic(&down, None, &a);
        assert!((known - down.scale(0.4)).norm() < 1e-15);
        assert!((var - 6.25 / 2.0).abs() < 1e-15);
    }

    // ALGORITHM.md §12 test 5 (second part): during a pure rotation about body x
    // at 5 °/s, a 1 s window gives z_b ≈ H_b b, checked against the exact Jacobian.
    // GNSS mean window (extension): under a rocking rotation with a gyro bias and no
    // acceleration, the window's z equals H (b − b0) to first order.
    #[test]
    fn mean_window_observation_matches_jacobian() {
        let p = Params::default();
        let c: Coefficients<f64> = p.coefficients(0.01).unwrap_or_else(|e| panic!("{e}"));
        let g = c.g;
        let d = core::f64::consts::PI / 180.0;
        let axis = Vec3::new(1.0f64, 0.5, 0.2).normalized();
        let amp = 9.0 * d;
        let om = 2.0 * core::f64::consts::PI * 0.15;
        let bias = Vec3::new(0.1, -0.12, 0.05).scale(d);
        let rot = |t: f64| rotation_exp(&axis.scale(amp * (om * t).sin()));
        let reading = |t: f64| rot(t).transpose().mul_vec(&Vec3::new(0.0, 0.0, g));
        let mut f = GyroBiasFilter::new(&c);
        let ctx = FixContext {
            down: reading(0.0).normalized(),
            vel_var: 1e-6,
            heading: None,
        };
        let dt = 0.01;
        let n = 3001;
        f.mean_fix(&p, &c, 0.0, &Vec3::zero(), &ctx);
        for k in 1..n {
            let t = k as f64 * dt;
            // mean rate over the step (constant axis: exact)
            let rate = axis.scale(amp * ((om * t).sin() - (om * (t - dt)).sin()) / dt);
            f.step_mean(&c, dt, &(rate + bias), &reading(t));
            if k == 1500 {
                f.mean_fix(&p, &c, t, &Vec3::zero(), &ctx);
            }
        }
        let m = f.state.mean;
        assert_eq!(m.phase, 2);
        let z = m.sum_b.scale(1.0 / m.n_b as f64) - m.sum_a.scale(1.0 / m.n_a as f64);
        let h = m.jac_a.scale(1.0 / m.n_a as f64) - m.jac_b.scale(1.0 / m.n_b as f64);
        let hb = h.mul_vec(&bias);
        let err = (z - hb).norm();
        assert!(err < 0.05 * hb.norm(), "z {z:?} Hb {hb:?}");
    }

    #[test]
    fn window_observation_matches_jacobian() {
        let p = Params {
            bias_window_propagation: WindowPropagation::Exact,
            ..Params::default()
        };
        let c: Coefficients<f64> = p.coefficients(0.01).unwrap_or_else(|e| panic!("{e}"));
        let g = c.g;
        let rate = 5f64.to_radians();
        let bias = Vec3::new(0.2f64, -0.3, 0.25).scale(core::f64::consts::PI / 180.0);
        let mut f = GyroBiasFilter::new(&c);
        let dt = 0.01;
        let y_at = |k: usize| {
            dcm_from_euler(rate * k as f64 * dt, 0.3, 0.0)
                .row(2)
                .scale(g)
        };
        // open the window at k = 0
        let ev = f.step(
            &p,
            &c,
            dt,
            &Vec3::zero(),
            &y_at(0),
            &Vec3::zero(),
            false,
            None,
        );
        assert!(ev.started);
        // advance 99 samples (no update yet), then inspect before the 100th
        let w_meas = Vec3::new(rate, 0.0, 0.0) + bias;
        for k in 1..100 {
            let ev = f.step(&p, &c, dt, &w_meas, &y_at(k), &Vec3::zero(), false, None);
            assert!(!ev.updated);
        }
        let win = f.state().window;
        // integrate one more step by hand to compare with the exact window result
        let phi = rotation_exp(&w_meas.scale(-dt));
        let v = phi.mul_vec(&win.v);
        let jac = phi.mul_mat(&win.jac) - win.v.skew().scale(dt);
        let z = y_at(100) - v;
        let hb = jac.mul_vec(&bias);
        // The residual is second order in the bias, ≈ |J b|·|b|·T_w = 0.07 · 0.0063 · 1
        // ≈ 4e-4 m/s²; 1e-3 leaves margin while still failing for a wrong Jacobian (0.05).
        assert!((z - hb).norm() < 1e-3, "z {:?} hb {:?}", z, hb);
        // and the first-order H_b = −T[y0×] is close for this small rotation
        let h1 = y_at(0).skew().scale(-1.0).mul_vec(&bias);
        assert!((hb - h1).norm() < 0.1 * hb.norm());
        let ev = f.step(&p, &c, dt, &w_meas, &y_at(100), &Vec3::zero(), false, None);
        assert!(ev.updated && ev.started);
    }

    /// GIVEN first-order windows (eq. 35/42) on a level, static unit with an x/y gyro bias,
    /// WHEN windows close, THEN the estimate converges to the bias (v and H_b are formed
    /// at the update from Σ Δt ω).
    #[test]
    fn first_order_windows_estimate_the_bias() {
        let p = Params {
            bias_window_propagation: WindowPropagation::FirstOrder,
            ..Params::default()
        };
        // (the filter alone: no rest detector is involved at this level)
        let c: Coefficients<f64> = p.coefficients(0.01).unwrap_or_else(|e| panic!("{e}"));
        let y = Vec3::new(0.0, 0.0, c.g);
        let bias = Vec3::new(0.003, -0.004, 0.0);
        let mut f = GyroBiasFilter::new(&c);
        f.step(&p, &c, 0.01, &Vec3::zero(), &y, &Vec3::zero(), false, None);
        for _ in 0..3000 {
            f.step(&p, &c, 0.01, &bias, &y, &Vec3::zero(), false, None);
        }
        assert!((f.bias() - bias).norm() < 1e-4, "{:?}", f.bias());
    }

    #[test]
    fn skipped_when_accelerating_at_window_end() {
        let p = Params::default();
        let c: Coefficients<f64> = p.coefficients(0.01).unwrap_or_else(|e| panic!("{e}"));
        let y = Vec3::new(0.0, 0.0, c.g);
        let mut f = GyroBiasFilter::new(&c);
        f.step(&p, &c, 0.01, &Vec3::zero(), &y, &Vec3::zero(), false, None);
        let mut skipped = false;
        for k in 1..=100 {
            let ev = f.step(
                &p,
                &c,
                0.01,
                &Vec3::zero(),
                &y,
                &Vec3::zero(),
                k == 100,
                None,
            );
            skipped |= ev.skipped;
            assert!(!ev.updated);
        }
        assert!(skipped);
        assert!(
            !f.state().window.active,
            "no window opens on an accelerated sample"
        );
    }
}
