//! Filter 3: the heading Kalman filter (ALGORITHM.md §6, eqs. 45–48).
//!
//! Prediction integrates the bias-corrected gyro through the ZYX Euler-rate
//! relation (eq. 46) with roll and pitch from filter 1 at the previous step.
//! Correction uses the GNSS course `atan2(v_e, v_n)` (eq. 48) while the
//! horizontal speed is above the gate, with the GNSS de-weighted by κ during
//! fast yaw. Optionally (off by default) a second state, the residual
//! z-gyro bias `b_z`, makes the heading offset `b̃_z/k_ψ` observable.

use crate::math::{wrap_pi, Vec3};
use crate::params::{Coefficients, Params, YawRateSource};
use crate::real::Real;

/// `|cos θ|` is kept at least this large (gimbal lock at θ = ±90°, §6.1).
const MIN_COS_PITCH: f64 = 1e-3;

/// Plain-data state of the heading filter.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct HeadingState<T> {
    /// Heading ψ, rad, in (−π, π], clockwise from North.
    pub yaw_rad: T,
    /// Residual z-gyro bias of the optional 2-state filter, rad/s (0 otherwise).
    pub bias_z_rad_s: T,
    /// Covariance of `[ψ, b_z]`: with the 1-state filter and `heading_bias_consider`,
    /// `b_z` is filter 2's z bias (a consider state, not estimated here): `[0][1]` is
    /// the heading's covariance with its error and `[1][1]` its `P_b,zz` at the last step.
    pub cov: [[T; 2]; 2],
    /// A GNSS course has initialised ψ.
    pub initialised: bool,
    /// Last gyro heading rate `ψ̇_gyro` (eq. 46), rad/s.
    pub yaw_rate_rad_s: T,
    /// Last bias-corrected body z rate, rad/s.
    pub body_rate_z_rad_s: T,
    /// Last GNSS innovation `wrap(ψ_GNSS − ψ⁻)`, rad.
    pub innovation_rad: T,
    /// Its predicted variance `P_ψ⁻ + R`, rad² (0 after an initialisation): the NIS of
    /// the update is `innovation_rad² / innovation_var_rad2`.
    pub innovation_var_rad2: T,
}

/// Why a GNSS fix was not used.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GnssReject {
    /// Horizontal speed below `gnss_min_speed_m_s` (course undefined or too noisy).
    SpeedBelowGate {
        /// The horizontal speed of the fix, m/s.
        speed_m_s: f64,
    },
    /// NaN or infinite velocity or time, or a speed no vehicle reaches (over 20 km/s).
    InvalidInput,
    /// No IMU sample has initialised the estimator yet.
    NotInitialised,
    /// The fix is older than the last fix used.
    OutOfOrder,
    /// The IMU says the unit is at rest (or, before the heading is known, has been
    /// still): a course then is receiver noise (`heading_rest_gate`).
    AtRest,
    /// Horizontal speed below 3× the receiver's speed accuracy.
    SpeedBelowAccuracy {
        /// The horizontal speed of the fix, m/s.
        speed_m_s: f64,
        /// The speed accuracy (1σ) given with it, m/s.
        accuracy_m_s: f64,
    },
    /// Before initialisation: the course is not yet confirmed by `heading_init_fixes`
    /// consistent fixes, or its velocity change is not one the IMU saw.
    Unconfirmed,
    /// `platform = air` with acceleration matching: after initialisation the course is
    /// not a heading measurement (crab); the fix served the matching only.
    NotHeading,
}

/// Result of [`crate::Estimator::update_gnss`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GnssOutcome {
    /// The fix corrected (or initialised) the heading.
    Used {
        /// This fix initialised the heading.
        initialised: bool,
        /// `R_ψ` was multiplied by κ because of fast yaw.
        deweighted: bool,
        /// Course minus predicted heading, rad (0 at initialisation).
        innovation_rad: f64,
    },
    /// The fix was not used.
    Rejected(GnssReject),
}

impl GnssOutcome {
    /// `true` for [`GnssOutcome::Used`].
    pub fn is_used(&self) -> bool {
        matches!(self, GnssOutcome::Used { .. })
    }
}

/// The heading filter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeadingFilter<T> {
    state: HeadingState<T>,
}

impl<T: Real> HeadingFilter<T> {
    /// Heading held at 0 with `P = π²` until the first GNSS course (§8).
    pub fn new(c: &Coefficients<T>) -> Self {
        HeadingFilter {
            state: HeadingState {
                yaw_rad: T::ZERO,
                bias_z_rad_s: T::ZERO,
                cov: [[T::PI * T::PI, T::ZERO], [T::ZERO, c.heading_bias_init_var]],
                initialised: false,
                yaw_rate_rad_s: T::ZERO,
                body_rate_z_rad_s: T::ZERO,
                innovation_rad: T::ZERO,
                innovation_var_rad2: T::ZERO,
            },
        }
    }

    /// Plain-data state.
    pub fn state(&self) -> &HeadingState<T> {
        &self.state
    }

    /// Replace the state.
    pub fn set_state(&mut self, s: HeadingState<T>) {
        self.state = s;
    }

    /// Heading, rad.
    pub fn yaw(&self) -> T {
        self.state.yaw_rad
    }

    /// Heading variance, rad².
    pub fn variance(&self) -> T {
        self.state.cov[0][0]
    }

    /// Heading 1σ, rad (at most π).
    pub fn sigma(&self) -> T {
        self.state.cov[0][0].max(T::ZERO).sqrt().min(T::PI)
    }

    /// Re-open the heading variance by `var` rad² (after a gap), capped at π².
    #[inline(never)] // fewer instructions and less flash (firmware/README.md)
    pub fn inflate(&mut self, var: T) {
        let cov = &mut self.state.cov;
        cov[0][0] += var;
        cap_yaw_variance(cov);
    }

    /// Prediction, eqs. 45–46: `ψ⁻ = wrap(ψ⁺ + Δt ψ̇_gyro)` with
    /// `ψ̇_gyro = (ω̂_y sin φ + ω̂_z cos φ)/cos θ`, φ and θ of the previous step.
    /// `bias_var_z` is `P_b,zz` of filter 2 (process noise of §6.1).
    #[allow(clippy::too_many_arguments)] // the inputs of one step, each named in §7
    pub fn predict(
        &mut self,
        p: &Params,
        c: &Coefficients<T>,
        w_hat: &Vec3<T>,
        roll: T,
        pitch: T,
        dt: T,
        bias_var_z: T,
    ) {
        self.predict_trig(
            p,
            c,
            w_hat,
            roll.sin(),
            roll.cos(),
            pitch.cos(),
            dt,
            bias_var_z,
            None,
        );
    }

    /// [`HeadingFilter::predict`] with φ and θ given by the previous down vector
    /// `x = [−sin θ, cos θ sin φ, cos θ cos φ]` (no trigonometric function needed).
    /// With `heading_attitude_propagation` and the tilt filter's present down vector
    /// `new_down`, the heading is instead that of the attitude carried by the gyro step
    /// and brought onto `new_down` by the least rotation
    /// ([`crate::math::yaw_increment`]); the covariance is propagated as before.
    #[allow(clippy::too_many_arguments)] // the inputs of one step
    pub fn predict_from_down(
        &mut self,
        p: &Params,
        c: &Coefficients<T>,
        w_hat: &Vec3<T>,
        down: &Vec3<T>,
        new_down: Option<&Vec3<T>>,
        dt: T,
        bias_var_z: T,
    ) {
        let h = (down.0[1] * down.0[1] + down.0[2] * down.0[2]).sqrt();
        // a normalised state has |x| = 1, so cos θ = h
        let n = if p.normalize_tilt {
            T::ONE
        } else {
            down.norm()
        };
        let (sf, cf, ct) = if h > T::ZERO && n > T::ZERO {
            let ih = T::ONE / h;
            (down.0[1] * ih, down.0[2] * ih, h / n)
        } else {
            (T::ZERO, T::ONE, T::ZERO)
        };
        let exact = new_down
            .filter(|_| p.heading_attitude_propagation && dt > T::ZERO)
            .and_then(|d1| {
                let mut w = *w_hat;
                if p.heading_bias_state {
                    w.0[2] -= self.state.bias_z_rad_s;
                }
                crate::math::yaw_increment(down, &w.scale(dt), d1)
            });
        self.predict_trig(p, c, w_hat, sf, cf, ct, dt, bias_var_z, exact);
    }

    #[allow(clippy::too_many_arguments)]
    fn predict_trig(
        &mut self,
        p: &Params,
        c: &Coefficients<T>,
        w_hat: &Vec3<T>,
        sf: T,
        cf: T,
        cos_pitch: T,
        dt: T,
        bias_var_z: T,
        exact_dyaw: Option<T>,
    ) {
        let s = &mut self.state;
        let mut ct = cos_pitch;
        let min_c = T::from_f64(MIN_COS_PITCH);
        if ct.abs() < min_c {
            ct = if ct < T::ZERO { -min_c } else { min_c };
        }
        let ict = T::ONE / ct;
        let mut rate = match exact_dyaw {
            // the attitude's own yaw change (its bias term included)
            Some(d) => d / dt,
            None => (w_hat.0[1] * sf + w_hat.0[2] * cf) * ict, // eq. 46
        };
        s.yaw_rate_rad_s = rate;
        s.body_rate_z_rad_s = w_hat.0[2];
        // Q_ψ = Δt²(σ_g² + P_b,zz)/cos²θ, σ_g² = N_g²/Δt (§6.1)
        let q_psi = (c.gyro_psd * dt + dt * dt * bias_var_z.max(T::ZERO)) * ict * ict;
        let p0 = s.cov;
        if p.heading_bias_state {
            // ψ̇ = ψ̇_gyro − b_z cos φ / cos θ; F = [[1, −Δt cos φ/cos θ], [0, 1]]
            let f01 = -dt * cf * ict;
            if exact_dyaw.is_none() {
                rate -= s.bias_z_rad_s * cf * ict;
            }
            let a = p0[0][0] + f01 * (p0[1][0] + p0[0][1]) + f01 * f01 * p0[1][1];
            let b = p0[0][1] + f01 * p0[1][1];
            s.cov = [[a + q_psi, b], [b, p0[1][1] + c.heading_bias_rw_psd * dt]];
        } else if p.heading_bias_consider {
            // Consider term: filter 2's z-bias error is constant over the heading's
            // memory, so the heading error it causes is correlated in time. With
            // c = Cov(δψ, δb_z) and g = −Δt cos φ/cos θ: δψ' = δψ + g δb_z, so
            // c' = c + g P_b,zz and P' = P + 2 g c + g² P_b,zz (the last term is in
            // q_psi). A bias update that shrinks P_b,zz by a factor shrinks c by it
            // (cov[1][1] holds the P_b,zz of the last step); a course shrinks c by 1 − K.
            let pbzz = bias_var_z.max(T::ZERO);
            let old = p0[1][1];
            let mut cr = p0[0][1];
            if pbzz < old && old > T::ZERO {
                cr *= pbzz / old;
            }
            let g = -dt * cf * ict;
            let pp = p0[0][0] + q_psi + T::TWO * g * cr;
            cr += g * pbzz;
            // |c| ≤ √(P_ψ P_b,zz) (a covariance); the square root only when it binds
            let lim2 = pp.max(T::ZERO) * pbzz;
            if cr * cr > lim2 {
                let lim = lim2.sqrt();
                cr = if cr < T::ZERO { -lim } else { lim };
            }
            s.cov = [[pp.max(T::from_f64(YAW_VAR_FLOOR)), cr], [cr, pbzz]];
        } else {
            s.cov[0][0] = p0[0][0] + q_psi;
        }
        cap_yaw_variance(&mut s.cov);
        // one step moves the heading by far less than 2π: wrap by one turn when it
        // leaves (−π, π] (the same value wrap_pi gives), wrap_pi otherwise
        let mut yaw = s.yaw_rad + exact_dyaw.unwrap_or(dt * rate);
        let two_pi = T::TWO * T::PI;
        if yaw > T::PI {
            yaw -= two_pi;
        } else if yaw <= -T::PI {
            yaw += two_pi;
        }
        if !(yaw > -T::PI && yaw <= T::PI) {
            yaw = wrap_pi(yaw);
        }
        s.yaw_rad = yaw;
    }

    /// Correction with a GNSS NED velocity (eq. 47–48, R-22). Inputs checked by the caller.
    pub fn correct(&mut self, p: &Params, c: &Coefficients<T>, vel_ned: &Vec3<T>) -> GnssOutcome {
        let s = &mut self.state;
        let (vn, ve) = (vel_ned.0[0], vel_ned.0[1]);
        let vh = vn.hypot(ve);
        if !(vh >= c.gnss_min_speed) {
            return GnssOutcome::Rejected(GnssReject::SpeedBelowGate {
                speed_m_s: vh.to_f64(),
            });
        }
        let course = ve.atan2(vn); // eq. 48
        let mut r = c.gnss_vel_var / (vh * vh); // R_ψ = (σ_v/v_h)²
        let rate = match p.yaw_rate_source {
            YawRateSource::EulerRate => s.yaw_rate_rad_s,
            YawRateSource::BodyZ => s.body_rate_z_rad_s,
        };
        let deweighted = rate.abs() > c.yaw_rate_threshold;
        if deweighted {
            r *= c.gnss_deweight;
        }
        if !s.initialised {
            // §8: ψ_0 = first valid course, P_ψ,0 = R_ψ
            s.yaw_rad = wrap_pi(course);
            s.cov[0][0] = r;
            s.cov[0][1] = T::ZERO;
            s.cov[1][0] = T::ZERO;
            s.initialised = true;
            s.innovation_rad = T::ZERO;
            s.innovation_var_rad2 = T::ZERO;
            return GnssOutcome::Used {
                initialised: true,
                deweighted,
                innovation_rad: 0.0,
            };
        }
        let nu = self.correct_heading(c, p.heading_bias_state, course, r);
        GnssOutcome::Used {
            initialised: false,
            deweighted,
            innovation_rad: nu.to_f64(),
        }
    }
}

impl<T: Real> HeadingFilter<T> {
    /// Scalar correction `ψ⁺ = wrap(ψ⁻ + K ν)` with a heading measurement `meas` (rad)
    /// of variance `r` (rad²), eqs. 47–48 with `H = [1, 0]` (also the 2-state filter).
    /// Returns the innovation `ν = wrap(meas − ψ⁻)`.
    pub fn correct_heading(&mut self, c: &Coefficients<T>, bias_state: bool, meas: T, r: T) -> T {
        let s = &mut self.state;
        let nu = wrap_pi(meas - s.yaw_rad);
        let p0 = s.cov;
        let sv = p0[0][0] + r;
        let k0 = p0[0][0] / sv;
        let k1 = p0[1][0] / sv;
        s.yaw_rad = wrap_pi(s.yaw_rad + k0 * nu);
        if bias_state {
            s.bias_z_rad_s = (s.bias_z_rad_s + k1 * nu).clamp(-c.bias_limit, c.bias_limit);
            let a = (T::ONE - k0) * (T::ONE - k0) * p0[0][0] + k0 * k0 * r;
            let b = (T::ONE - k0) * (p0[0][1] - k1 * p0[0][0]) + k0 * k1 * r;
            let d = p0[1][1] - T::TWO * k1 * p0[0][1] + k1 * k1 * p0[0][0] + k1 * k1 * r;
            s.cov = [
                [a.max(T::from_f64(YAW_VAR_FLOOR)), b],
                [b, d.max(T::from_f64(1e-20))],
            ];
        } else {
            // a measurement far surer than the state rounds 1 − k to 0: the floor keeps a
            // positive variance (found by fuzzing: a 1e-9 m/s velocity noise)
            s.cov[0][0] = ((T::ONE - k0) * p0[0][0]).max(T::from_f64(YAW_VAR_FLOOR));
            s.cov[0][1] = (T::ONE - k0) * p0[0][1];
            s.cov[1][0] = s.cov[0][1];
        }
        s.innovation_rad = nu;
        s.innovation_var_rad2 = sv;
        nu
    }

    /// (Re-)initialise the heading at `meas` (rad) with variance `var` (rad², §8).
    pub fn initialise_at(&mut self, meas: T, var: T) {
        let s = &mut self.state;
        s.yaw_rad = wrap_pi(meas);
        s.cov[0][0] = var.min(T::PI * T::PI).max(T::from_f64(YAW_VAR_FLOOR));
        s.cov[0][1] = T::ZERO;
        s.cov[1][0] = T::ZERO;
        s.initialised = true;
        s.innovation_rad = T::ZERO;
        s.innovation_var_rad2 = T::ZERO;
    }
}

/// Smallest heading variance, rad² ((1e-9 rad)², far below any measurement's): keeps σ
/// positive after an update by a measurement whose variance rounds the gain to 1.
const YAW_VAR_FLOOR: f64 = 1e-18;

/// Cap the yaw variance at π² (a heading unknown to within a turn), scaling the yaw–bias
/// covariance with it: capping the variance alone let the 2-state covariance become
/// indefinite once the bias random walk had grown `P_bb` (a tumbling unit without GNSS
/// reached a zero yaw σ within seconds at 1 rad/s/√s; found by the property tests).
fn cap_yaw_variance<T: Real>(cov: &mut [[T; 2]; 2]) {
    let cap = T::PI * T::PI;
    if cov[0][0] > cap {
        // p01² ≤ p00 p11 holds again after p00 → cap when p01 scales by √(cap/p00)
        let k = (cap / cov[0][0]).sqrt();
        cov[0][1] *= k;
        cov[1][0] *= k;
    }
    cov[0][0] = cov[0][0].min(cap);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn setup(bias_state: bool) -> (Params, Coefficients<f64>) {
        let p = Params {
            heading_bias_state: bias_state,
            ..Params::default()
        };
        let c = p.coefficients(0.01).unwrap_or_else(|e| panic!("{e}"));
        (p, c)
    }

    // ALGORITHM.md §12 test 6: heading wrap across ±180°.
    #[test]
    fn correction_wraps_across_180() {
        let (p, c) = setup(false);
        let mut h = HeadingFilter::new(&c);
        // initialise at course 179°
        let v = |deg: f64| {
            let r = deg.to_radians();
            Vec3::new(10.0 * r.cos(), 10.0 * r.sin(), 0.0)
        };
        assert!(h.correct(&p, &c, &v(179.0)).is_used());
        for _ in 0..200 {
            h.correct(&p, &c, &v(-179.0));
        }
        let err = wrap_pi(h.yaw() - (-179f64).to_radians());
        assert!(err.abs() < 0.01f64.to_radians(), "{}", err.to_degrees());
    }

    #[test]
    fn speed_gate_rejects_slow_fixes() {
        let (p, c) = setup(false);
        let mut h = HeadingFilter::new(&c);
        let out = h.correct(&p, &c, &Vec3::new(1.0, 1.0, 0.0));
        assert!(matches!(
            out,
            GnssOutcome::Rejected(GnssReject::SpeedBelowGate { .. })
        ));
        assert!(!h.state().initialised);
    }

    #[test]
    fn prediction_integrates_yaw_rate_and_grows_sigma() {
        let (p, c) = setup(false);
        let mut h = HeadingFilter::new(&c);
        h.correct(&p, &c, &Vec3::new(20.0, 0.0, 0.0));
        let s0 = h.sigma();
        let w = Vec3::new(0.0, 0.0, 10f64.to_radians());
        for _ in 0..100 {
            h.predict(&p, &c, &w, 0.0, 0.0, 0.01, 0.0);
        }
        assert!((h.yaw() - 10f64.to_radians()).abs() < 1e-9);
        assert!(h.sigma() > s0);
    }

    #[test]
    fn two_state_filter_learns_residual_bias() {
        let (p, c) = setup(true);
        let mut h = HeadingFilter::new(&c);
        let true_bias = 0.1f64.to_radians();
        let w = Vec3::new(0.0, 0.0, true_bias); // vehicle goes straight North
        h.correct(&p, &c, &Vec3::new(20.0, 0.0, 0.0));
        for k in 1..=60_000 {
            h.predict(&p, &c, &w, 0.0, 0.0, 0.01, 0.0);
            if k % 20 == 0 {
                h.correct(&p, &c, &Vec3::new(20.0, 0.0, 0.0));
            }
        }
        assert!((h.state().bias_z_rad_s - true_bias).abs() < 0.2 * true_bias);
    }
}
