//! In-motion alignment (extension, `motion_alignment`): roll, pitch and heading at a
//! start in motion, from the GNSS velocity changes and the specific force the gyro
//! carries into the present sensor frame.
//!
//! A unit that starts on a rolling ship or in a moving vehicle has no reading that is
//! gravity alone: its first reading may be tilted by `|a|/g` (a few m/s² of wave
//! acceleration: up to ~15°), and the heading the level residual and the acceleration
//! matching need is not known yet, so neither can correct the tilt. From the window's
//! first fix to each later one, though, the NED velocity change less gravity,
//! `β = v − v₀ − g e₃ (t − t₀)`, and the specific force integrated over the same span,
//! `α = ∫ f dt` (carried to the present by the bias-corrected gyro), are one vector in
//! two frames, `C α = β`, whatever the acceleration (the integrated-velocity form of
//! in-motion coarse alignment): the attitude `C` (sensor to NED) that best fits the
//! pairs of a few seconds solves Wahba's problem. Gravity fixes the tilt only up to a
//! rotation about `β`, which the horizontal velocity change tilts away from the
//! vertical; the change of that direction from one fix to the next fixes the rest,
//! heading included. Davenport's q-method gives `C`: the eigenvector of the largest
//! eigenvalue of the 4×4 matrix `K(B)`, `B = Σ β αᵀ`, found by inverse iteration.
//!
//! The fit is applied once per lost tilt (the start, a gap, saturation) while no rest
//! has anchored it, when its heading σ is within [`ALIGN_MAX_HEADING_SIGMA_RAD`] and its
//! residuals pass a χ² test (a spurious GNSS velocity or a wrong gyro fails it and
//! restarts the window). Its heading replaces the heading filter's only when surer.
//! Gravity fixes the tilt long before the heading: over the first window's first
//! [`ALIGN_MIN_SPAN_S`], each fit whose tilt σ is within the same bound is returned as
//! tilt-only (the window goes on), for the tilt filter to take as a gravity measurement:
//! a first reading 14° off in the waves is corrected within a second instead of two.

use crate::math::{rotation_exp, Mat3, Vec3};
use crate::real::Real;

/// Largest heading σ of a fit that is applied, rad (5°).
pub const ALIGN_MAX_HEADING_SIGMA_RAD: f64 = 5.0 * core::f64::consts::PI / 180.0;
/// Shortest span of a fit of the whole attitude, s: fewer intervals than that are too
/// easily consistent with a wrong heading (a spurious fix at the start); a shorter span
/// gives only the tilt.
const ALIGN_MIN_SPAN_S: f64 = 1.5;
/// Longest span of a window, s: the gyro's unlearnt bias turns the carried force by
/// `σ_b T`; a window that has not converged by then starts again.
const ALIGN_MAX_SPAN_S: f64 = 10.0;
/// Longest interval between two fixes that continues a window, s.
const ALIGN_MAX_FIX_GAP_S: f64 = 1.5;

/// Plain-data state of the alignment window.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct AlignmentState<T> {
    /// A window is open (it starts at a fix).
    pub active: bool,
    /// Time of the window's first fix, s.
    pub t0_s: f64,
    /// Time of the window's last fix, s.
    pub fix_t_s: f64,
    /// NED velocity of the window's first fix, m/s.
    pub fix_vel_m_s: Vec3<T>,
    /// Specific force integrated since the first fix, carried to the present sensor
    /// frame, m/s.
    pub force_int_m_s: Vec3<T>,
    /// `B = Σ β αᵀ` (rows NED, columns the present sensor frame), (m/s)².
    pub b: Mat3<T>,
    /// `Σ β βᵀ` (NED), (m/s)².
    pub beta_outer: Mat3<T>,
    /// `Σ (|β|² + |α|²)`, (m/s)².
    pub sum_sq: T,
    /// `Σ |β| |α|`, (m/s)²: the largest eigenvalue of a perfect fit.
    pub sum_norm: T,
    /// `Σ |α|²`, (m/s)².
    pub alpha_sq: T,
    /// Pairs in the window.
    pub pairs: u32,
    /// Windows opened since the alignment was last cleared (1: the window is the first).
    pub windows: u32,
    /// Mean specific force over about the last `gnss_latency_s`, carried to the present
    /// sensor frame, m/s² (kept only with a latency; see [`MotionAlignment::imu_step`]).
    pub recent_force_m_s2: Vec3<T>,
    /// `recent_force_m_s2` holds a reading (it starts at the first one).
    pub recent_force_set: bool,
}

impl<T: Real> AlignmentState<T> {
    /// No window.
    pub fn closed() -> Self {
        AlignmentState {
            active: false,
            t0_s: 0.0,
            fix_t_s: 0.0,
            fix_vel_m_s: Vec3::zero(),
            force_int_m_s: Vec3::zero(),
            b: Mat3::zero(),
            beta_outer: Mat3::zero(),
            sum_sq: T::ZERO,
            sum_norm: T::ZERO,
            alpha_sq: T::ZERO,
            pairs: 0,
            windows: 0,
            recent_force_m_s2: Vec3::zero(),
            recent_force_set: false,
        }
    }
}

/// An applied fit: the attitude and its variances.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Alignment<T> {
    /// Sensor-to-NED rotation now.
    pub dcm: Mat3<T>,
    /// Variance of the tilt (about the worse level axis), rad².
    pub tilt_var: T,
    /// Variance of the heading, rad².
    pub heading_var: T,
    /// The fit's window is the first since the alignment was cleared (the tilt was lost):
    /// it covers every fix since.
    pub first_window: bool,
    /// An early fit of the first window (shorter than [`ALIGN_MIN_SPAN_S`]): only its
    /// tilt is used (as a gravity measurement), and the window goes on.
    pub tilt_only: bool,
}

/// The noise of one pair and the state the fit needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FitNoise<T> {
    /// Per-axis variance of a GNSS velocity, (m/s)².
    pub vel_var: T,
    /// Per-axis variance of the integrated specific force per second of it, (m/s)²/s.
    pub force_var_per_s: T,
    /// Variance of each gyro-bias axis, (rad/s)².
    pub bias_var: T,
    /// Gravity, m/s².
    pub g: T,
}

/// The in-motion alignment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotionAlignment<T> {
    state: AlignmentState<T>,
}

impl<T: Real> Default for MotionAlignment<T> {
    fn default() -> Self {
        MotionAlignment {
            state: AlignmentState::closed(),
        }
    }
}

impl<T: Real> MotionAlignment<T> {
    /// Plain-data state.
    pub fn state(&self) -> &AlignmentState<T> {
        &self.state
    }

    /// Replace the state.
    pub fn set_state(&mut self, s: AlignmentState<T>) {
        self.state = s;
    }

    /// Close the window (a gap, saturation, a rest, an aligned or anchored tilt). Called
    /// on every sample of a rest and every fix once aligned: it writes the state only when
    /// there is something to close.
    pub fn clear(&mut self) {
        if self.state.active || self.state.windows != 0 {
            self.state = AlignmentState::closed();
        }
    }

    /// One IMU step: the bias-corrected rate `w` (rad/s) over `dt` (s) carries the sums
    /// into the new sensor frame, and the specific force `f` (m/s², FRD) is integrated.
    ///
    /// With a GNSS latency `latency` (s) a fix's velocity is that of `latency` before it
    /// arrives, and its pair must end there too: the force of the last `latency`, `∫ f dt`
    /// over it carried to the present, is taken as `latency · m`, `m` the mean of `f` with
    /// the time constant `latency/2` (the boxcar's mean age; exact for a force steady in the
    /// sensor frame, as a turn's or a loop's is), carried by the gyro as the sums are.
    pub fn imu_step(&mut self, w: &Vec3<T>, dt: T, f: &Vec3<T>, latency: T) {
        let s = &mut self.state;
        let lagged = latency > T::ZERO;
        if !s.active && !lagged {
            return;
        }
        // a vector of the previous frame in the present one: `Φ v`, `Φ = exp(−[ω Δt ×])`
        let phi = rotation_exp(&w.scale(-dt));
        if lagged {
            let m = phi.mul_vec(&s.recent_force_m_s2);
            // the first reading starts the mean (a steady force, until more are read); a
            // window opened before it (at the first fix, with the first reading) starts
            // with this reading's force over the latency
            let b = if s.recent_force_set {
                (T::TWO * dt / latency).min(T::ONE)
            } else {
                if s.active {
                    s.force_int_m_s += f.scale(latency);
                }
                T::ONE
            };
            s.recent_force_m_s2 = m + (*f - m).scale(b);
            s.recent_force_set = true;
        }
        if !s.active {
            return;
        }
        s.force_int_m_s = phi.mul_vec(&s.force_int_m_s) + f.scale(dt);
        // the columns of B are sensor-frame vectors: B Φᵀ
        s.b = s.b.mul_mat(&phi.transpose());
    }

    /// A GNSS fix `(t_s, v)` (NED, m/s), `t_s` the time its velocity is of (its stamp
    /// less the latency `latency`, s): it opens a window or adds its pair (the velocity
    /// change and the force integrated between the two velocities' times), and returns the
    /// fit when it is good enough to apply (the window then closes).
    pub fn on_fix(
        &mut self,
        t_s: f64,
        v: &Vec3<T>,
        n: &FitNoise<T>,
        latency: T,
    ) -> Option<Alignment<T>> {
        let s = &mut self.state;
        // the force since the velocity's time, not yet in the velocity (imu_step)
        let lag = s.recent_force_m_s2.scale(latency);
        if !s.active || !(t_s - s.fix_t_s <= ALIGN_MAX_FIX_GAP_S) || t_s - s.t0_s > ALIGN_MAX_SPAN_S
        {
            self.open(t_s, v, lag);
            return None;
        }
        if !(t_s > s.fix_t_s) {
            return None;
        }
        s.fix_t_s = t_s;
        let span_s = t_s - s.t0_s;
        // β = v − v₀ − g e₃ (t − t₀), α = ∫ f dt over the same span, C α = β
        let beta = (*v - s.fix_vel_m_s) - Vec3::e3().scale(n.g * T::from_f64(span_s));
        let alpha = s.force_int_m_s - lag;
        s.b = s.b + beta.outer(&alpha);
        s.beta_outer = s.beta_outer + beta.outer(&beta);
        let (bb, aa) = (beta.norm_sq(), alpha.norm_sq());
        s.sum_sq += bb + aa;
        s.sum_norm += (bb * aa).sqrt();
        s.alpha_sq += aa;
        s.pairs += 1;
        // over an early span only the first window gives a fit (of the tilt)
        let early = span_s < ALIGN_MIN_SPAN_S;
        if s.pairs < 3 || early && s.windows != 1 {
            return None;
        }
        let fit = self.fit(n, T::from_f64(span_s), early);
        if fit.is_none() && !self.state.active {
            // inconsistent: start again from this fix
            self.open(t_s, v, lag);
        }
        fit
    }

    /// Open a window at the fix `(t_s, v)`; its integral starts with the force `lag` of
    /// the latency, integrated since the velocity's time.
    fn open(&mut self, t_s: f64, v: &Vec3<T>, lag: Vec3<T>) {
        self.state = AlignmentState {
            active: true,
            windows: self.state.windows.saturating_add(1),
            t0_s: t_s,
            fix_t_s: t_s,
            fix_vel_m_s: *v,
            force_int_m_s: lag,
            recent_force_m_s2: self.state.recent_force_m_s2,
            recent_force_set: self.state.recent_force_set,
            ..AlignmentState::closed()
        };
    }

    /// Solve the window; `Some` when the fit is applied (the window closes), `None` when
    /// it is not yet good enough (the window stays open) or inconsistent (it closes).
    /// Over an `early` span (shorter than [`ALIGN_MIN_SPAN_S`], first window only) the fit
    /// is of the tilt alone, and the window stays open either way.
    #[inline(never)] // less flash (firmware/README.md)
    fn fit(&mut self, n: &FitNoise<T>, span: T, early: bool) -> Option<Alignment<T>> {
        let s = &self.state;
        let pairs = T::from_f64(f64::from(s.pairs));
        // The noise of one pair per axis (taken as independent; the pairs share the first
        // fix): two velocities, the force integrated over the span, and the turn the
        // unlearnt bias gave the carried force. A reading of age τ is turned by `δb τ`;
        // the fit takes up the mean turn (an attitude error of `δb T/2` now, added to its
        // covariance below) and leaves `δb (τ − τ̄)` as residual, of RMS `σ_b T/√12`.
        let mean_alpha_sq = s.alpha_sq / pairs;
        let span_sq = span * span;
        let var = T::TWO * n.vel_var
            + n.force_var_per_s * span
            + mean_alpha_sq * n.bias_var * span_sq / T::from_f64(12.0);
        let bias_turn_var = n.bias_var * span_sq / T::from_f64(4.0);
        // Fisher information of the rotation (NED frame): Σ (|β|² I − β βᵀ) / σ²; the
        // heading must be known well enough before the fit is worth solving
        let m = s.beta_outer;
        let info = (Mat3::diag(m.trace()) - m).scale(T::ONE / var);
        let cov = info.inverse_spd()?;
        let heading_var = cov.0[2][2] + bias_turn_var;
        let max_var = T::from_f64(ALIGN_MAX_HEADING_SIGMA_RAD * ALIGN_MAX_HEADING_SIGMA_RAD);
        if !early && !(heading_var <= max_var) {
            return None;
        }
        // the larger eigenvalue of the level block (whatever the heading)
        let (a, bb, d) = (cov.0[0][0], cov.0[0][1], cov.0[1][1]);
        let half_diff = (a - d) * T::HALF;
        let level = (a + d) * T::HALF + (half_diff * half_diff + bb * bb).sqrt();
        let tilt_var = level + bias_turn_var;
        if early && !(tilt_var <= max_var) {
            return None;
        }
        let q = davenport(&s.b, s.sum_norm)?;
        let c = attitude_from_quat(&q);
        // Σ |β − C α|² = Σ |β|² + |α|² − 2 tr(Cᵀ B)
        let fit = (c.transpose().mul_mat(&s.b)).trace();
        let chi2 = (s.sum_sq - T::TWO * fit).max(T::ZERO) / var;
        let dof = T::from_f64(3.0) * pairs - T::from_f64(3.0);
        // a χ² far above its degrees of freedom (a 4σ bound of its spread)
        if !(chi2 <= dof + T::from_f64(4.0) * (T::TWO * dof).sqrt()) {
            // (an early span is too short to condemn the window)
            if !early {
                self.state.active = false;
            }
            return None;
        }
        if !(tilt_var.is_finite() && c.is_finite()) {
            return None;
        }
        let first_window = self.state.windows == 1;
        if !early {
            self.state = AlignmentState::closed();
        }
        Some(Alignment {
            dcm: c,
            tilt_var,
            heading_var,
            first_window,
            tilt_only: early,
        })
    }
}

/// Davenport's q-method: the unit quaternion `[x, y, z, w]` (scalar last, the attitude
/// matrix of [`attitude_from_quat`]) that maximises `tr(Cᵀ B)`, the eigenvector of the
/// largest eigenvalue of `K = [[S − σ I, z], [zᵀ, σ]]`, `S = B + Bᵀ`, `σ = tr B`,
/// `z = (B₂₃ − B₃₂, B₃₁ − B₁₃, B₁₂ − B₂₁)`. Inverse iteration, first with the shift
/// `upper` (`Σ |β||α|`, at or above the largest eigenvalue, so that no other eigenvector
/// can win), then with the Rayleigh quotient (to round-off: the fit does not depend on
/// the frame it starts from).
#[inline(never)] // less flash (firmware/README.md)
fn davenport<T: Real>(b: &Mat3<T>, upper: T) -> Option<[T; 4]> {
    let m = &b.0;
    let sigma = m[0][0] + m[1][1] + m[2][2];
    let z = [m[1][2] - m[2][1], m[2][0] - m[0][2], m[0][1] - m[1][0]];
    let mut k = [[T::ZERO; 4]; 4];
    for i in 0..3 {
        for j in 0..3 {
            k[i][j] = m[i][j] + m[j][i];
        }
        k[i][i] -= sigma;
        k[i][3] = z[i];
        k[3][i] = z[i];
    }
    k[3][3] = sigma;
    let rayleigh = |q: &[T; 4]| {
        let mut r = T::ZERO;
        for i in 0..4 {
            for j in 0..4 {
                r += q[i] * k[i][j] * q[j];
            }
        }
        r
    };
    // the shift a little above the bound, so that `shift I − K` is definite
    let bound = upper * (T::ONE + T::from_f64(1e-9)) + T::from_f64(1e-12);
    // two starts (one may be orthogonal to the answer): keep the larger quotient
    let mut best: Option<([T; 4], T)> = None;
    for start in [
        [T::ZERO, T::ZERO, T::ZERO, T::ONE],
        [T::ONE, T::ONE, T::ONE, T::ZERO],
    ] {
        let mut q = start;
        let mut shift = bound;
        for it in 0..7 {
            if it >= 5 {
                shift = rayleigh(&q);
            }
            let Some(y) = solve4(&k, shift, &q) else {
                break; // singular at the shift: q is the eigenvector already
            };
            let norm = (y[0] * y[0] + y[1] * y[1] + y[2] * y[2] + y[3] * y[3]).sqrt();
            if !(norm > T::ZERO && norm.is_finite()) {
                break;
            }
            q = y.map(|v| v / norm);
        }
        let r = rayleigh(&q);
        if q.iter().all(|v| v.is_finite()) && best.map_or(true, |(_, b)| r > b) {
            best = Some((q, r));
        }
    }
    best.map(|(q, _)| q)
}

/// `x` with `(shift I − k) x = r`, by Gaussian elimination with partial pivoting; `None`
/// when a pivot vanishes.
fn solve4<T: Real>(k: &[[T; 4]; 4], shift: T, r: &[T; 4]) -> Option<[T; 4]> {
    let mut a = [[T::ZERO; 5]; 4];
    for i in 0..4 {
        for j in 0..4 {
            a[i][j] = -k[i][j];
        }
        a[i][i] += shift;
        a[i][4] = r[i];
    }
    for col in 0..4 {
        let mut piv = col;
        for row in col + 1..4 {
            if a[row][col].abs() > a[piv][col].abs() {
                piv = row;
            }
        }
        a.swap(col, piv);
        let d = a[col][col];
        if !(d.abs() > T::ZERO) {
            return None;
        }
        for row in col + 1..4 {
            let f = a[row][col] / d;
            for j in col..5 {
                let v = a[col][j];
                a[row][j] -= f * v;
            }
        }
    }
    let mut x = [T::ZERO; 4];
    for i in (0..4).rev() {
        let mut s = a[i][4];
        for j in i + 1..4 {
            s -= a[i][j] * x[j];
        }
        x[i] = s / a[i][i];
    }
    Some(x)
}

/// The attitude matrix of Davenport's quaternion `[x, y, z, w]`:
/// `(w² − |v|²) I + 2 v vᵀ − 2 w [v×]`; it maps the columns' frame (the sensor) to the
/// rows' (NED), as `B` does.
fn attitude_from_quat<T: Real>(q: &[T; 4]) -> Mat3<T> {
    let v = Vec3([q[0], q[1], q[2]]);
    let w = q[3];
    Mat3::diag(w * w - v.norm_sq()) + v.outer(&v).scale(T::TWO) - v.skew().scale(T::TWO * w)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::dcm_from_euler;

    fn noise() -> FitNoise<f64> {
        FitNoise {
            vel_var: 0.05 * 0.05,
            force_var_per_s: 1e-6,
            bias_var: 1e-10,
            g: 9.80665,
        }
    }

    // GIVEN a unit at a fixed attitude under a horizontal acceleration that turns,
    // WHEN the pairs of 3 s of 5 Hz fixes are fitted, THEN the tilt is recovered from the
    // first 1.5 s (before the heading can be), and the whole attitude within 3 s
    #[test]
    fn fit_recovers_the_attitude_of_a_turning_acceleration() {
        for (r, p, y) in [
            (10.0f64, -5.0f64, 40.0f64),
            (-3.0, 2.0, -150.0),
            (0.5, 0.5, 179.0),
        ] {
            let c = dcm_from_euler(r.to_radians(), p.to_radians(), y.to_radians());
            let mut a = MotionAlignment::<f64>::default();
            let dt = 0.01;
            let g = 9.80665;
            let mut v = Vec3([1.0, 0.0, 0.0]);
            let mut out = None;
            let mut early = None;
            a.on_fix(0.0, &v, &noise(), 0.0);
            for k in 1..=600 {
                let t = k as f64 * dt;
                let acc_ned = Vec3([(0.7 * t).cos(), (0.7 * t).sin(), 0.2 * (1.3 * t).sin()]);
                v += acc_ned.scale(dt);
                // specific force in the sensor frame: Cᵀ (a − g e₃)
                let f = c.transpose().mul_vec(&(acc_ned - Vec3::e3().scale(g)));
                a.imu_step(&Vec3::zero(), dt, &f, 0.0);
                if k % 20 == 0 {
                    match a.on_fix(t, &v, &noise(), 0.0) {
                        Some(fit) if fit.tilt_only => {
                            assert!(t < ALIGN_MIN_SPAN_S, "{t}");
                            // each early fit of the window supersedes the last
                            early = Some(fit);
                        }
                        Some(fit) => {
                            out = Some((t, fit));
                            break;
                        }
                        None => {}
                    }
                }
            }
            let tilt = early.expect("an early fit of the tilt");
            let tilt_err = Vec3(tilt.dcm.0[2])
                .dot(&Vec3(c.0[2]))
                .clamp(-1.0, 1.0)
                .acos();
            assert!(
                tilt_err < 3.0 * tilt.tilt_var.sqrt(),
                "({r}, {p}, {y}): {tilt_err} rad"
            );
            assert!(
                tilt.tilt_var.sqrt() < 2f64.to_radians(),
                "{}",
                tilt.tilt_var
            );
            let (t, fit) = out.expect("a fit");
            assert!(!fit.tilt_only);
            assert!((1.5..=3.0).contains(&t), "{t}");
            let d = fit.dcm.transpose().mul_mat(&c);
            let angle = ((d.trace() - 1.0) / 2.0)
                .clamp(-1.0, 1.0)
                .acos()
                .to_degrees();
            assert!(angle < 0.05, "({r}, {p}, {y}): {angle}°");
            assert!(fit.heading_var.sqrt() < ALIGN_MAX_HEADING_SIGMA_RAD);
        }
    }

    // GIVEN a unit at rest (no horizontal acceleration), WHEN fixes arrive, THEN no fit
    // is applied: the heading is not observable
    #[test]
    fn no_fit_without_horizontal_acceleration() {
        let c = dcm_from_euler(0.1, -0.05, 0.3);
        let mut a = MotionAlignment::<f64>::default();
        let f = c.transpose().mul_vec(&Vec3([0.0, 0.0, -9.80665]));
        let v = Vec3::zero();
        a.on_fix(0.0, &v, &noise(), 0.0);
        for k in 1..=1000 {
            a.imu_step(&Vec3::zero(), 0.01, &f, 0.0);
            if k % 20 == 0 {
                assert!(a.on_fix(k as f64 * 0.01, &v, &noise(), 0.0).is_none());
            }
        }
    }

    // GIVEN GNSS velocities that jump by metres per second while the IMU reads gravity
    // alone (a receiver's spurious start), WHEN fitted, THEN no fit is applied
    #[test]
    fn spurious_velocities_fail_the_fit() {
        let mut a = MotionAlignment::<f64>::default();
        let f = Vec3([0.0, 0.0, -9.80665]);
        let mut rng = 12345u64;
        let mut next = || {
            rng = rng
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((rng >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        for k in 0..=1000 {
            if k > 0 {
                a.imu_step(&Vec3::zero(), 0.01, &f, 0.0);
            }
            if k % 20 == 0 {
                let v = Vec3([3.0 * next(), 3.0 * next(), 0.0]);
                assert!(
                    a.on_fix(k as f64 * 0.01, &v, &noise(), 0.0).is_none(),
                    "{k}"
                );
            }
        }
    }

    /// The attitude error (deg) of the first whole-attitude fit of a steady banked turn
    /// (45° of bank, 20 °/s at 20 m/s: 7 m/s² towards the turn's centre, steady in the
    /// sensor frame) from 5 Hz fixes that report the velocity of `lag` s before their
    /// stamp, the alignment told the latency `told` s.
    fn banked_turn_fit_error_deg(lag: f64, told: f64) -> f64 {
        let (omega, speed, g, dt) = (20f64.to_radians(), 20.0, 9.80665, 0.005);
        let c0 = dcm_from_euler(45f64.to_radians(), 0.0, 30f64.to_radians());
        let attitude =
            |t: f64| crate::math::rotation_exp(&Vec3([0.0, 0.0, omega * t])).mul_mat(&c0);
        let vel = |t: f64| {
            let chi = 30f64.to_radians() + omega * t;
            Vec3([speed * chi.cos(), speed * chi.sin(), 0.0])
        };
        // the sensor turns with the body: a steady rate and specific force in its frame
        let w = c0.transpose().mul_vec(&Vec3([0.0, 0.0, omega]));
        let accel0 = Vec3([
            -omega * speed * 30f64.to_radians().sin(),
            omega * speed * 30f64.to_radians().cos(),
            0.0,
        ]);
        let f = c0.transpose().mul_vec(&(accel0 - Vec3::e3().scale(g)));
        let mut a = MotionAlignment::<f64>::default();
        for k in 1..=2000 {
            let t = k as f64 * dt;
            a.imu_step(&w, dt, &f, told);
            // fixes from t = 1 s (the force's mean has settled), every 0.2 s
            if k >= 200 && k % 40 == 0 {
                if let Some(fit) = a.on_fix(t - told, &vel(t - lag), &noise(), told) {
                    if fit.tilt_only {
                        continue;
                    }
                    let d = fit.dcm.transpose().mul_mat(&attitude(t));
                    return ((d.trace() - 1.0) / 2.0)
                        .clamp(-1.0, 1.0)
                        .acos()
                        .to_degrees();
                }
            }
        }
        f64::INFINITY
    }

    // GIVEN a steady banked turn and fixes whose velocity is 0.3 s older than their stamp
    // (a receiver's latency), WHEN the alignment is told the latency, THEN its fit is
    // within 0.15°; told none, the pairs' force ends 0.3 s after their velocity (2 m/s of
    // the turn's acceleration) and the fit is degrees off, or fails its χ² test
    #[test]
    fn fit_takes_the_gnss_latency() {
        let none = banked_turn_fit_error_deg(0.0, 0.0);
        let told = banked_turn_fit_error_deg(0.3, 0.3);
        let untold = banked_turn_fit_error_deg(0.3, 0.0);
        std::eprintln!("no latency {none}°, told {told}°, untold {untold}°");
        // (0.05° with no latency: the half step, 20 °/s × 2.5 ms, of the rectangle rule)
        assert!(none < 0.1, "{none}");
        assert!(told < 0.15, "{told}");
        assert!(untold > 1.0, "{untold}");
    }
}
