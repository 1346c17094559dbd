//! Smooth analytic trajectories of the scenarios that the Euler-rate segment model of
//! [`crate::scenario`] does not fit: the ship's wave motion (sums of sinusoids in the Euler
//! angles and the position) and the fault scenarios' rotations about fixed body axes
//! (quaternion form, so that pitch ±90° and full turns pose no singularity).
//!
//! Both give the attitude, the body rate, `v^n` and `a^n` in closed form at any time, so
//! the truth is exact at every sample.

use std::f64::consts::{PI, TAU};

use crate::rotation::{body_rate_from_euler_rates, dcm_from_quat, euler_from_dcm, Mat3, Vec3};

/// One sinusoid `amp · sin(omega·t + phase)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Sine {
    /// Amplitude (rad or m).
    pub amp: f64,
    /// Angular frequency, rad/s.
    pub omega: f64,
    /// Phase, rad.
    pub phase: f64,
}

impl Sine {
    /// A sinusoid of frequency `f_hz`.
    pub fn new(amp: f64, f_hz: f64, phase: f64) -> Self {
        Sine {
            amp,
            omega: TAU * f_hz,
            phase,
        }
    }
}

/// Value, first and second derivative of a sum of sinusoids at `t`.
pub(crate) fn sum_sines(s: &[Sine], t: f64) -> [f64; 3] {
    let mut out = [0.0; 3];
    for c in s {
        let (sn, cs) = (c.omega * t + c.phase).sin_cos();
        out[0] += c.amp * sn;
        out[1] += c.amp * c.omega * cs;
        out[2] -= c.amp * c.omega * c.omega * sn;
    }
    out
}

/// Full kinematic truth at one instant (body = the vehicle or unit, before any mount).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct State {
    /// Body→NED rotation matrix.
    pub c: Mat3,
    /// Body→NED Hamilton quaternion `[w, x, y, z]`, sign continuous in time.
    pub q: [f64; 4],
    /// ZYX roll, rad.
    pub roll_rad: f64,
    /// ZYX pitch, rad.
    pub pitch_rad: f64,
    /// ZYX yaw, rad (may be unwrapped).
    pub yaw_rad: f64,
    /// Euler-angle rates, rad/s (NaN where undefined, at pitch ±90°).
    pub euler_rate_rad_s: Vec3,
    /// Body rate (FRD), rad/s.
    pub w_body_rad_s: Vec3,
    /// NED kinematic acceleration, m/s².
    pub acc_ned_m_s2: Vec3,
    /// NED velocity, m/s.
    pub vel_ned_m_s: Vec3,
    /// Speed along the path, m/s.
    pub speed_m_s: f64,
    /// True while the body moves (vibration is on only then).
    pub moving: bool,
}

/// Euler-angle rates from the body rate, the inverse of
/// [`body_rate_from_euler_rates`]; NaN where `|cos θ|` is below 1e-9 (gimbal lock).
pub(crate) fn euler_rates_from_body_rate(roll: f64, pitch: f64, w: Vec3) -> Vec3 {
    /// Below this |cos θ| the yaw and roll rates are undefined.
    const GIMBAL_COS: f64 = 1e-9;
    let (sf, cf) = roll.sin_cos();
    let (st, ct) = pitch.sin_cos();
    let pitch_rate = w[1] * cf - w[2] * sf;
    if ct.abs() < GIMBAL_COS {
        return [f64::NAN, pitch_rate, f64::NAN];
    }
    let a = w[1] * sf + w[2] * cf;
    [w[0] + a * st / ct, pitch_rate, a / ct]
}

/// Hamilton product `a ⊗ b`.
pub(crate) fn quat_mul(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ]
}

/// Quaternion of a rotation by `angle` (rad) about the unit `axis`.
pub(crate) fn quat_axis_angle(axis: Vec3, angle: f64) -> [f64; 4] {
    let (s, c) = (0.5 * angle).sin_cos();
    [c, axis[0] * s, axis[1] * s, axis[2] * s]
}

/// Unit vector of `v` (v must not be zero).
pub(crate) fn unit(v: Vec3) -> Vec3 {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    [v[0] / n, v[1] / n, v[2] / n]
}

/// Ship wave motion: roll, pitch and yaw wander as sums of sinusoids, a constant forward
/// speed along the heading, and heave, surge and sway as sums of sinusoids in NED.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ShipMotion {
    pub roll: Vec<Sine>,
    pub pitch: Vec<Sine>,
    pub yaw0_rad: f64,
    pub yaw: Vec<Sine>,
    /// Wave displacement north, east, down, m.
    pub wave: [Vec<Sine>; 3],
    /// Forward speed along the heading, m/s.
    pub speed_m_s: f64,
}

impl ShipMotion {
    pub fn at(&self, t: f64) -> State {
        let [roll, droll, _] = sum_sines(&self.roll, t);
        let [pitch, dpitch, _] = sum_sines(&self.pitch, t);
        let [y, dyaw, _] = sum_sines(&self.yaw, t);
        let yaw = self.yaw0_rad + y;
        let rates = [droll, dpitch, dyaw];
        let (sp, cp) = yaw.sin_cos();
        let u = self.speed_m_s;
        let mut vel = [u * cp, u * sp, 0.0];
        // d/dt (U [cψ, sψ, 0]) = U ψ̇ [−sψ, cψ, 0]
        let mut acc = [-u * dyaw * sp, u * dyaw * cp, 0.0];
        for (i, w) in self.wave.iter().enumerate() {
            let [_, v, a] = sum_sines(w, t);
            vel[i] += v;
            acc[i] += a;
        }
        State {
            c: crate::rotation::dcm_from_euler(roll, pitch, yaw),
            q: crate::rotation::quat_from_euler(roll, pitch, yaw),
            roll_rad: roll,
            pitch_rad: pitch,
            yaw_rad: yaw,
            euler_rate_rad_s: rates,
            w_body_rad_s: body_rate_from_euler_rates(roll, pitch, rates),
            acc_ned_m_s2: acc,
            vel_ned_m_s: vel,
            speed_m_s: (vel[0] * vel[0] + vel[1] * vel[1] + vel[2] * vel[2]).sqrt(),
            moving: true,
        }
    }
}

/// Angle profile of one rotation segment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum RotProfile {
    /// Rest to rest: `θ(τ) = Θ (τ/T − sin(2πτ/T)/(2π))`, rate `Θ/T (1 − cos(2πτ/T))`,
    /// peak rate `2Θ/T` at mid-segment, zero rate and angular acceleration at both ends.
    Smooth { angle_rad: f64 },
    /// Spinning at `rate_rad_s` for `hold_s`, then a raised-cosine deceleration to rest
    /// over the rest of the segment: `θ̇ = ω0 (1 + cos(π s/D))/2`, s = τ − hold.
    SpinDown { rate_rad_s: f64, hold_s: f64 },
}

/// Rotation about a fixed body axis over `[t0_s, t1_s)`, with a small out-and-back
/// translation `p = shift · sin²(πτ/T)` (T the segment length): zero velocity at both
/// ends, acceleration `2·shift·(π/T)² cos(2πτ/T)` (it steps at the ends, as the rate steps
/// of the Euler-rate scenarios do).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct RotSegment {
    pub t0_s: f64,
    pub t1_s: f64,
    /// Unit axis in the body frame.
    pub axis: Vec3,
    pub profile: RotProfile,
    /// Peak displacement of the translation, NED, m.
    pub shift_ned_m: Vec3,
}

impl RotSegment {
    /// Angle (rad) and rate (rad/s) at `tau = t − t0`, clamped to the segment.
    fn angle_rate(&self, tau: f64) -> (f64, f64) {
        let len = self.t1_s - self.t0_s;
        let tau = tau.clamp(0.0, len);
        match self.profile {
            RotProfile::Smooth { angle_rad } => {
                let x = TAU * tau / len;
                (
                    angle_rad * (tau / len - x.sin() / TAU),
                    angle_rad / len * (1.0 - x.cos()),
                )
            }
            RotProfile::SpinDown { rate_rad_s, hold_s } => {
                if tau < hold_s {
                    (rate_rad_s * tau, rate_rad_s)
                } else {
                    let d = len - hold_s;
                    let s = tau - hold_s;
                    let x = PI * s / d;
                    (
                        rate_rad_s * hold_s + 0.5 * rate_rad_s * (s + d / PI * x.sin()),
                        0.5 * rate_rad_s * (1.0 + x.cos()),
                    )
                }
            }
        }
    }
}

/// Rotations about fixed body axes with rests in between (each with its small translation).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct RotMotion {
    /// Attitude at the start of each segment and (last entry) after the last one.
    q_knots: Vec<[f64; 4]>,
    segments: Vec<RotSegment>,
    /// Airspeed along the body x axis, m/s (0: the segments' own small translations).
    flight_speed_m_s: f64,
}

impl RotMotion {
    /// Start at `q0`; `segments` must be time-ordered and not overlap.
    pub fn new(q0: [f64; 4], segments: Vec<RotSegment>) -> Self {
        let mut q_knots = vec![q0];
        let mut q = q0;
        for s in &segments {
            let (angle, _) = s.angle_rate(s.t1_s - s.t0_s);
            q = quat_mul(q, quat_axis_angle(s.axis, angle));
            q_knots.push(q);
        }
        RotMotion {
            q_knots,
            segments,
            flight_speed_m_s: 0.0,
        }
    }

    /// The same rotations flown by an aircraft at `speed_m_s` along its body x axis:
    /// `vⁿ = V C e_x`, `aⁿ = V C (ω × e_x)` (the segments' translations are not used).
    #[must_use]
    pub fn flying(mut self, speed_m_s: f64) -> Self {
        self.flight_speed_m_s = speed_m_s;
        self
    }

    /// True when the body flies along its x axis ([`RotMotion::flying`]).
    pub fn is_flying(&self) -> bool {
        self.flight_speed_m_s > 0.0
    }

    /// Time of the end of the last segment, s (0 without segments).
    #[cfg(test)]
    pub fn motion_end_s(&self) -> f64 {
        self.segments.last().map_or(0.0, |s| s.t1_s)
    }

    pub fn at(&self, t: f64) -> State {
        // the last segment starting at or before t
        let idx = self.segments.partition_point(|s| s.t0_s <= t);
        let (mut vel, mut acc) = ([0.0; 3], [0.0; 3]);
        let (q, w) = match idx.checked_sub(1).and_then(|i| self.segments.get(i)) {
            Some(s) if t < s.t1_s => {
                let (angle, rate) = s.angle_rate(t - s.t0_s);
                let len = s.t1_s - s.t0_s;
                let x = TAU * (t - s.t0_s) / len;
                for i in 0..3 {
                    // p = shift sin²(πτ/T) = shift (1 − cos x)/2
                    vel[i] = s.shift_ned_m[i] * PI / len * x.sin();
                    acc[i] = s.shift_ned_m[i] * 2.0 * (PI / len).powi(2) * x.cos();
                }
                (
                    quat_mul(self.q_knots[idx - 1], quat_axis_angle(s.axis, angle)),
                    s.axis.map(|a| a * rate),
                )
            }
            _ => (self.q_knots[idx], [0.0; 3]),
        };
        let c = dcm_from_quat(q);
        let v = self.flight_speed_m_s;
        if v > 0.0 {
            // vⁿ = V C e_x; aⁿ = V C (ω × e_x) = V C [0, ω_z, −ω_y]
            let body_acc = [0.0, v * w[2], -v * w[1]];
            for i in 0..3 {
                vel[i] = v * c[i][0];
                acc[i] = c[i][0] * body_acc[0] + c[i][1] * body_acc[1] + c[i][2] * body_acc[2];
            }
        }
        let (roll, pitch, yaw) = euler_from_dcm(&c);
        State {
            c,
            q,
            roll_rad: roll,
            pitch_rad: pitch,
            yaw_rad: yaw,
            euler_rate_rad_s: euler_rates_from_body_rate(roll, pitch, w),
            w_body_rad_s: w,
            acc_ned_m_s2: acc,
            vel_ned_m_s: vel,
            speed_m_s: (vel[0] * vel[0] + vel[1] * vel[1] + vel[2] * vel[2]).sqrt(),
            moving: v > 0.0 || w != [0.0; 3],
        }
    }

    /// Analytic position, m (zero outside the segments).
    pub fn pos_ned(&self, t: f64) -> Vec3 {
        let idx = self.segments.partition_point(|s| s.t0_s <= t);
        match idx.checked_sub(1).and_then(|i| self.segments.get(i)) {
            Some(s) if t < s.t1_s => {
                let x = TAU * (t - s.t0_s) / (s.t1_s - s.t0_s);
                s.shift_ned_m.map(|d| d * 0.5 * (1.0 - x.cos()))
            }
            _ => [0.0; 3],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotation::{mat_mul, transpose};

    /// Central differences with h = 1e-5 s: truncation ~h²|ω|³ (|ω| ≤ 13 rad/s) plus
    /// round-off ~1e-16/h.
    const DIFF_TOL: f64 = 1e-6;

    // GIVEN the aerobatic flight, WHEN sampled inside and between its manoeuvres, THEN the
    // body rate is the attitude's derivative, the acceleration the velocity's, and the
    // velocity 20 m/s along the body x axis
    #[test]
    fn aerobatic_flight_is_consistent() {
        let crate::scenario::Motion::Rot(m) =
            crate::scenario::motion(crate::Scenario::Aerobatic, 60.0, 9.80665, 1)
        else {
            panic!("aerobatic is a rotation motion");
        };
        assert!(m.is_flying());
        for t in [
            10.0, 31.0, 36.0, 55.0, 57.5, 67.5, 70.0, 82.0, 95.0, 116.0, 137.0, 171.0,
        ] {
            check_rates(|s| m.at(s), t);
            let st = m.at(t);
            for i in 0..3 {
                assert!(
                    (st.vel_ned_m_s[i] - 20.0 * st.c[i][0]).abs() < 1e-12,
                    "t={t}"
                );
            }
            assert!(st.moving);
        }
    }

    fn check_rates(at: impl Fn(f64) -> State, t: f64) {
        let h = 1e-5;
        let (a, b, c) = (at(t - h), at(t), at(t + h));
        let mut dc = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                dc[i][j] = (c.c[i][j] - a.c[i][j]) / (2.0 * h);
            }
        }
        let w = mat_mul(&transpose(&b.c), &dc);
        let omega = [w[2][1], w[0][2], w[1][0]];
        for i in 0..3 {
            assert!(
                (omega[i] - b.w_body_rad_s[i]).abs() < DIFF_TOL * (1.0 + omega[i].abs()),
                "t={t} axis {i}: {omega:?} vs {:?}",
                b.w_body_rad_s
            );
            let dv = (c.vel_ned_m_s[i] - a.vel_ned_m_s[i]) / (2.0 * h);
            assert!((dv - b.acc_ned_m_s2[i]).abs() < DIFF_TOL, "t={t} acc {i}");
        }
    }

    #[test]
    fn ship_rates_and_acceleration_are_derivatives() {
        let m = ShipMotion {
            roll: vec![Sine::new(0.1, 0.1, 0.3), Sine::new(0.05, 0.3, 1.0)],
            pitch: vec![Sine::new(0.06, 0.13, 2.0)],
            yaw0_rad: 1.0,
            yaw: vec![Sine::new(0.4, 0.003, 0.0), Sine::new(0.03, 0.1, 0.5)],
            wave: [
                vec![Sine::new(0.8, 0.1, 0.1)],
                vec![Sine::new(0.4, 0.25, 0.2)],
                vec![Sine::new(1.0, 0.09, 0.3)],
            ],
            speed_m_s: 1.0,
        };
        for t in [0.0, 3.7, 100.0, 1234.5] {
            check_rates(|s| m.at(s), t);
        }
    }

    #[test]
    fn rotation_segments_are_continuous_with_exact_rates() {
        let q0 = crate::rotation::quat_from_euler(0.1, -0.05, 0.5);
        let m = RotMotion::new(
            q0,
            vec![
                RotSegment {
                    t0_s: 0.0,
                    t1_s: 5.0,
                    axis: unit([0.3, 0.0, 1.0]),
                    profile: RotProfile::SpinDown {
                        rate_rad_s: 4.0 * PI,
                        hold_s: 1.0,
                    },
                    shift_ned_m: [0.0; 3],
                },
                RotSegment {
                    t0_s: 6.0,
                    t1_s: 8.0,
                    axis: [0.0, 1.0, 0.0],
                    profile: RotProfile::Smooth { angle_rad: TAU },
                    shift_ned_m: [0.05, -0.02, 0.01],
                },
            ],
        );
        for t in [0.5, 1.0, 2.3, 4.99, 6.5, 7.0, 7.9] {
            check_rates(|s| m.at(s), t);
        }
        // continuity at the segment ends
        let eps = 1e-9;
        for t in [5.0, 6.0, 8.0] {
            let (a, b) = (m.at(t - eps), m.at(t));
            for i in 0..4 {
                assert!((a.q[i] - b.q[i]).abs() < 1e-7, "t={t}");
            }
        }
        // a full turn about y returns to the start attitude (quaternion sign flips)
        let (a, b) = (m.at(5.5), m.at(8.5));
        for i in 0..4 {
            assert!((a.q[i] + b.q[i]).abs() < 1e-12);
        }
        // peak rate of the smooth full turn is 2·2π/2 s
        assert!((m.at(7.0).w_body_rad_s[1] - TAU).abs() < 1e-12);
    }

    #[test]
    fn euler_rates_invert_body_rates() {
        let (r, p) = (0.4, -0.7);
        let e = [0.1, -0.2, 0.3];
        let w = body_rate_from_euler_rates(r, p, e);
        let back = euler_rates_from_body_rate(r, p, w);
        for i in 0..3 {
            assert!((back[i] - e[i]).abs() < 1e-12);
        }
    }
}
