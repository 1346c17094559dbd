//! Frame and rotation helpers shared by the baselines and the peer adapters.
//!
//! Conventions (ALGORITHM.md §1): NED navigation frame, FRD sensor frame,
//! `C = Rz(ψ) Ry(θ) Rx(φ)` maps sensor vectors to NED, Hamilton quaternions
//! `[w, x, y, z]` of the same sensor→world rotation (`v_world = q v_sensor q*`).
//!
//! The peers use other world frames (ENU, NWU). A world frame is tied to NED by a
//! constant rotation `M` (`v_ned = M v_world`), so that `C_ned = M · R_world` and
//! `q_ned = q_M ⊗ q_world`. The down vector in the sensor frame is
//! `C_nedᵀ e3`, whatever the sensor axes are.

use cascade_ahrs::math::{
    dcm_from_quat, euler_from_dcm, quat_from_euler, roll_pitch_from_down, wrap_pi,
};
use cascade_ahrs::Vec3;

/// `1/√2`.
const FRAC_1_SQRT_2: f64 = core::f64::consts::FRAC_1_SQRT_2;

/// A world (earth-fixed, local-level) frame used by a filter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum World {
    /// North, East, Down (this project's navigation frame).
    Ned,
    /// North, West, Up (Madgwick/Mahony of the `ahrs` crate; Fusion option).
    Nwu,
    /// East, North, Up (VQF).
    Enu,
}

impl World {
    /// Quaternion `q_M` of the constant rotation world → NED (`v_ned = q_M v_world q_M*`).
    pub fn to_ned(self) -> [f64; 4] {
        match self {
            World::Ned => [1.0, 0.0, 0.0, 0.0],
            // NWU → NED: π about x (diag(1, −1, −1)).
            World::Nwu => [0.0, 1.0, 0.0, 0.0],
            // ENU → NED: π about (1, 1, 0)/√2 ([[0,1,0],[1,0,0],[0,0,−1]]).
            World::Enu => [0.0, FRAC_1_SQRT_2, FRAC_1_SQRT_2, 0.0],
        }
    }

    /// Sensor→world quaternion from a sensor→NED quaternion: `q_world = q_M* ⊗ q_ned`.
    pub fn from_ned_quat(self, q_ned: &[f64; 4]) -> [f64; 4] {
        quat_mul(&quat_conj(&self.to_ned()), q_ned)
    }

    /// Sensor→NED quaternion from a sensor→world quaternion: `q_ned = q_M ⊗ q_world`.
    pub fn to_ned_quat(self, q_world: &[f64; 4]) -> [f64; 4] {
        quat_mul(&self.to_ned(), q_world)
    }
}

/// Hamilton product `a ⊗ b` of `[w, x, y, z]` quaternions.
pub fn quat_mul(a: &[f64; 4], b: &[f64; 4]) -> [f64; 4] {
    let [aw, ax, ay, az] = *a;
    let [bw, bx, by, bz] = *b;
    [
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    ]
}

/// Conjugate (inverse of a unit quaternion).
pub fn quat_conj(q: &[f64; 4]) -> [f64; 4] {
    [q[0], -q[1], -q[2], -q[3]]
}

/// `q/|q|`, or the identity for a zero or non-finite `q`.
pub fn quat_normalize(q: &[f64; 4]) -> [f64; 4] {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    if n > 0.0 && n.is_finite() {
        q.map(|v| v / n)
    } else {
        [1.0, 0.0, 0.0, 0.0]
    }
}

/// Quaternion of the rotation vector `phi` (rad): `Exp(phi/2)`.
pub fn quat_exp(phi: &[f64; 3]) -> [f64; 4] {
    let th = (phi[0] * phi[0] + phi[1] * phi[1] + phi[2] * phi[2]).sqrt();
    let half = 0.5 * th;
    // sin(θ/2)/θ, with its Taylor series near 0
    let k = if th < 1e-6 {
        0.5 - th * th / 48.0
    } else {
        half.sin() / th
    };
    [half.cos(), k * phi[0], k * phi[1], k * phi[2]]
}

/// Unit down direction in the sensor frame of a sensor→NED quaternion: `Cᵀ e3`.
pub fn down_from_quat_ned(q_ned: &[f64; 4]) -> [f64; 3] {
    dcm_from_quat(q_ned).row(2).0
}

/// ZYX `[roll, pitch, yaw]` (rad) of a sensor→NED quaternion.
pub fn rpy_from_quat_ned(q_ned: &[f64; 4]) -> [f64; 3] {
    let (r, p, y) = euler_from_dcm(&dcm_from_quat(q_ned));
    [r, p, y]
}

/// Roll and pitch (rad) of a down vector in the sensor frame (eq. 2–3, any norm).
pub fn roll_pitch_of_down(down: &[f64; 3]) -> (f64, f64) {
    roll_pitch_from_down(&Vec3(*down))
}

/// Unit down vector `[−sin θ, cos θ sin φ, cos θ cos φ]` of roll φ and pitch θ (rad).
pub fn down_of_roll_pitch(roll: f64, pitch: f64) -> [f64; 3] {
    [
        -pitch.sin(),
        pitch.cos() * roll.sin(),
        pitch.cos() * roll.cos(),
    ]
}

/// Down direction from an accelerometer specific force (`d = −f/|f|`), or `None`
/// for a zero or non-finite input.
pub fn down_of_specific_force(acc_m_s2: &[f64; 3]) -> Option<[f64; 3]> {
    let n = Vec3(*acc_m_s2).norm();
    if n > 0.0 && n.is_finite() {
        Some(acc_m_s2.map(|v| -v / n))
    } else {
        None
    }
}

/// Sensor→NED quaternion whose down vector is `down` and whose yaw is `yaw_rad`.
///
/// Built from roll and pitch of `down` (eq. 2–3), so it is a valid rotation for any
/// sensor axes (for a z-up sensor lying flat, roll is π).
pub fn quat_ned_from_down_yaw(down: &[f64; 3], yaw_rad: f64) -> [f64; 4] {
    let (roll, pitch) = roll_pitch_of_down(down);
    quat_from_euler(roll, pitch, yaw_rad)
}

/// Tilt-compensated magnetic heading (rad, from magnetic North, clockwise), without
/// declination (BASELINES.md §2.2 item 4): `atan2(−m_yh, m_xh)`.
///
/// `mag` is in the FRD sensor frame, any unit; `roll`, `pitch` in rad.
pub fn magnetic_heading(mag: &[f64; 3], roll: f64, pitch: f64) -> f64 {
    let (sf, cf) = roll.sin_cos();
    let (st, ct) = pitch.sin_cos();
    let [mx, my, mz] = *mag;
    let mxh = mx * ct + my * sf * st + mz * cf * st;
    let myh = my * cf - mz * sf;
    (-myh).atan2(mxh)
}

/// Horizontal part of the magnetometer after tilt compensation, in units of `|m|`.
pub fn magnetic_horizontal_fraction(mag: &[f64; 3], roll: f64, pitch: f64) -> f64 {
    let n = Vec3(*mag).norm();
    if n.is_nan() || n <= 0.0 {
        return 0.0;
    }
    let (sf, cf) = roll.sin_cos();
    let (st, ct) = pitch.sin_cos();
    let [mx, my, mz] = *mag;
    let mxh = mx * ct + my * sf * st + mz * cf * st;
    let myh = my * cf - mz * sf;
    mxh.hypot(myh) / n
}

/// Wrap an angle to `(−π, π]`.
pub fn wrap(a: f64) -> f64 {
    wrap_pi(a)
}

/// `true` when all three components are finite.
pub fn finite3(v: &[f64; 3]) -> bool {
    v.iter().all(|x| x.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;
    use cascade_ahrs::math::dcm_from_euler;

    #[test]
    fn world_round_trip_and_down() {
        let q = quat_from_euler(0.2, -0.1, 0.7);
        for w in [World::Ned, World::Nwu, World::Enu] {
            let qw = w.from_ned_quat(&q);
            let back = w.to_ned_quat(&qw);
            let d0 = down_from_quat_ned(&q);
            let d1 = down_from_quat_ned(&back);
            for i in 0..3 {
                assert!((d0[i] - d1[i]).abs() < 1e-12);
            }
        }
        // ENU: a level sensor facing North (FRD) has world-up = −down.
        let q_enu = World::Enu.from_ned_quat(&[1.0, 0.0, 0.0, 0.0]);
        let r = dcm_from_quat(&q_enu);
        // FRD forward (x) maps to ENU North (y).
        assert!((r.0[1][0] - 1.0).abs() < 1e-12);
        // FRD down (z) maps to ENU −Up.
        assert!((r.0[2][2] + 1.0).abs() < 1e-12);
    }

    #[test]
    fn magnetic_heading_inverts_field_model() {
        let (inc, dec) = (52f64.to_radians(), 4.5f64.to_radians());
        let mn = Vec3::new(inc.cos() * dec.cos(), inc.cos() * dec.sin(), inc.sin());
        let (r, p, y) = (0.3, -0.2, 1.1);
        let c = dcm_from_euler(r, p, y);
        let ms = c.transpose().mul_vec(&mn);
        let h = magnetic_heading(&ms.0, r, p);
        assert!((wrap(h + dec) - y).abs() < 1e-12);
        assert!((magnetic_horizontal_fraction(&ms.0, r, p) - inc.cos()).abs() < 1e-12);
    }
}
