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
/// Largest covariance element kept (numerical guard for diverging runs).
const COV_CEILING: f64 = 1e6;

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

fn cap<T: Real>(p: &Params, m: Mat3<T>) -> Mat3<T> {
    if p.normalize_tilt {
        // a unit state keeps P bounded: the guard is only needed without normalisation
        return m;
    }
    let c = T::from_f64(COV_CEILING);
    Mat3(m.0.map(|r| r.map(|v| v.clamp(-c, c))))
}

/// Plain-data state of the tilt filter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TiltState<T> {
    /// Posterior down vector `x⁺` in the sensor frame.
    pub down: Vec3<T>,
    /// Its covariance `P1⁺`.
    pub cov: Mat3<T>,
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
    /// Blend factor `β = Δt/(τ + Δt)` of the last step.
    pub accel_lowpass_beta: T,
    /// Butterworth filter memory (transposed direct form II), in the current sensor
    /// frame, m/s².
    pub accel_lowpass_memory_m_s2: [Vec3<T>; 2],
}

impl<T: Real> TiltState<T> {
    /// Level (`x = e3`) with the initial covariance.
    pub fn new(init_var: T) -> Self {
        TiltState {
            down: Vec3::e3(),
            cov: Mat3::diag(init_var),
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
        }
    }
}

/// The tilt filter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TiltFilter<T> {
    state: TiltState<T>,
}

impl<T: Real> TiltFilter<T> {
    /// A level filter with `P1_0` from the coefficients.
    pub fn new(c: &Coefficients<T>) -> Self {
        TiltFilter {
            state: TiltState::new(c.tilt_init_var),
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
    pub fn initialise(&mut self, c: &Coefficients<T>, y: &Vec3<T>) {
        self.state = TiltState::new(c.tilt_init_var);
        self.state.down = y.normalized();
    }

    /// Re-open the covariance (after a gap) without moving the state.
    pub fn reopen(&mut self, c: &Coefficients<T>) {
        self.state.cov = self.state.cov + Mat3::diag(c.tilt_init_var);
        self.state.accel_lowpass_valid = false;
    }

    /// Add the tilt error that a change `delta_bias` (rad/s) of the gyro-bias estimate
    /// implies: the old bias was integrated for about `horizon_s` seconds of the
    /// filter's memory, `P1 += T² x̃ Δb Δbᵀ x̃ᵀ`, so the accelerometer pulls the state
    /// back at once instead of at the slow rate its small covariance allows.
    pub fn inflate_for_bias_change(&mut self, delta_bias: &Vec3<T>, horizon_s: T) {
        let d = self.state.down.cross(delta_bias).scale(horizon_s);
        self.state.cov = self.state.cov + d.outer(&d);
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
        let rate_var = c.gyro_psd * dt + c.gyro_scale_var * w_hat.norm_sq() * dt * dt;
        let mut q = crate::math::perp_projector(&x, rate_var);
        if p.tilt_bias_uncertainty {
            // + Δt² x̃ P_b x̃ᵀ
            q = q + x.skew().congruence(&bias_cov.scale(dt * dt));
        }
        s.down = guard(p, a.mul_vec(&x)); // R-08 normalisation in Recommended mode
        if c.accel_lowpass_s > T::ZERO {
            // carry the low-passed reading into the new sensor frame like any NED-fixed vector
            s.accel_lowpass_m_s2 = a.mul_vec(&s.accel_lowpass_m_s2);
            s.accel_lowpass_beta = dt / (c.accel_lowpass_s + dt);
            if p.accel_lowpass_filter == AccelLowpass::Butterworth {
                s.accel_lowpass_memory_m_s2 = s.accel_lowpass_memory_m_s2.map(|m| a.mul_vec(&m));
            }
        }
        s.cov = cap(p, a.congruence(&s.cov) + q).floor_diag(T::from_f64(COV_FLOOR));
    }

    /// Update, eqs. 20–29, with the gravity reading `y` (m/s²), the model gain `k_a`
    /// (eq. 28) and the detector flag (for the optional α inflation). With
    /// `use_lowpass` false the low-pass (when configured) keeps filtering but the
    /// measurement is the unfiltered reading. Returns
    /// `false` (and leaves the prior) if the innovation covariance is not SPD.
    pub fn update(
        &mut self,
        p: &Params,
        c: &Coefficients<T>,
        y: &Vec3<T>,
        ka: T,
        accel_detected: bool,
        use_lowpass: bool,
    ) -> bool {
        let s = &mut self.state;
        let g = c.g;
        let three = T::from_f64(3.0);
        // Optional low-pass of the gravity reading (extension, docs/extensions.md).
        let mut accel_var = c.accel_var;
        let y_raw = *y;
        let y = if c.accel_lowpass_s > T::ZERO {
            let [b0, a1, a2] = c.accel_lowpass_ba;
            // the variance of white noise through the low-pass
            let var_gain = if !s.accel_lowpass_valid {
                // start in steady state on the first reading
                s.accel_lowpass_m_s2 = *y;
                s.accel_lowpass_memory_m_s2 = [y.scale(T::ONE - b0), y.scale(b0 - a2)];
                s.accel_lowpass_valid = true;
                T::ONE
            } else if p.accel_lowpass_filter == AccelLowpass::Butterworth {
                // transposed direct form II, b1 = 2 b0, b2 = b0
                let [m1, m2] = s.accel_lowpass_memory_m_s2;
                let out = y.scale(b0) + m1;
                s.accel_lowpass_memory_m_s2 = [
                    y.scale(T::TWO * b0) - out.scale(a1) + m2,
                    y.scale(b0) - out.scale(a2),
                ];
                s.accel_lowpass_m_s2 = out;
                c.accel_lowpass_noise_gain
            } else {
                let b = s.accel_lowpass_beta;
                s.accel_lowpass_m_s2 += (*y - s.accel_lowpass_m_s2).scale(b);
                b / (T::TWO - b)
            };
            if use_lowpass {
                accel_var *= var_gain;
                s.accel_lowpass_m_s2
            } else {
                *y
            }
        } else {
            *y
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
        let s_raw = if p.adaptive_noise_literal_sign {
            (ee_avg - tr_hph + tr_ra) / three // as printed
        } else {
            (ee_avg - tr_hph - tr_ra) / three
        };
        s.adaptive_noise = s_raw.max(T::ZERO).min(c.adaptive_noise_max);
        // eq. 23 with R_acc = S I (eq. 25), optional α inflation (§4.3).
        let mut r1 = accel_var + s.adaptive_noise;
        if accel_detected {
            r1 += c.tilt_accel_inflation;
        }
        // Sm = g² P1⁻ + R1, K = g P1⁻ Sm⁻¹.
        let sm = s.cov.scale(g * g) + Mat3::diag(r1);
        let Some(sm_inv) = sm.inverse_sym() else {
            return false;
        };
        // R1 = r1·I commutes with P1⁻, so I − gK = r1 Sm⁻¹ and the Joseph form
        // (I − gK) P⁻ (I − gK)ᵀ + K R1 Kᵀ reduces exactly to P⁺ = r1 Sm⁻¹ P⁻, which is
        // symmetric positive definite by construction; then K = (g / r1) P⁺.
        let cov = sm_inv.mul_sym(&s.cov).scale(r1);
        let xp = guard(p, s.down + cov.mul_vec(&e).scale(g / r1)); // K e, R-08
        if !xp.is_finite() || !cov.diag_finite() {
            return false;
        }
        s.down = xp;
        s.cov = cap(p, cov).floor_diag(T::from_f64(COV_FLOOR));
        // eq. 29: a⁺ = y − g x⁺
        s.accel_ext_m_s2 = *y - s.down.scale(g);
        true
    }

    /// Posterior down vector `x⁺` (unit in Recommended mode).
    pub fn down(&self) -> Vec3<T> {
        self.state.down
    }

    /// Roll and pitch (rad) with their 1σ (rad), by first-order propagation of `P1`.
    pub fn roll_pitch_with_sigma(&self) -> ((T, T), (T, T)) {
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
        let p = &self.state.cov;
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
        let mut f = TiltFilter::new(&c);
        let rate = 5f64.to_radians();
        let w = Vec3::new(rate, 0.0, 0.0);
        let g = c.g;
        f.initialise(&c, &Vec3::new(0.0, 0.0, g));
        let dt = 0.01;
        for k in 1..=600 {
            let roll = rate * k as f64 * dt;
            let y = dcm_from_euler(roll, 0.0, 0.0).row(2).scale(g);
            f.predict(&p, &c, &w, dt, &Mat3::zero());
            assert!(f.update(&p, &c, &y, 0.15, false, true));
        }
        let ((roll, pitch), (sr, sp)) = f.roll_pitch_with_sigma();
        assert!((roll - 30f64.to_radians()).abs() < 0.05f64.to_radians());
        assert!(pitch.abs() < 0.05f64.to_radians());
        assert!(sr > 0.0 && sp > 0.0 && sr < 0.01);
    }

    #[test]
    fn static_converges_to_measured_gravity() {
        let (p, c) = setup();
        let mut f = TiltFilter::new(&c);
        let y = Vec3::new(0.5, -1.0, 9.7);
        f.initialise(&c, &Vec3::new(0.0, 0.0, 9.8));
        for _ in 0..3000 {
            f.predict(&p, &c, &Vec3::zero(), 0.01, &Mat3::zero());
            f.update(&p, &c, &y, 0.15, false, true);
        }
        assert!((f.down() - y.normalized()).norm() < 1e-4);
    }
}
