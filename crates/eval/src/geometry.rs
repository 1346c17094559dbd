//! Rotation helpers for the conventions of the project.
//!
//! NED navigation frame, sensor→NED rotation `C = Rz(yaw)·Ry(pitch)·Rx(roll)`, Hamilton
//! quaternion `[w, x, y, z]` with `v_ned = R(q)·v_sensor`. All angles in radians.

/// Unit quaternion `q / |q|`; `None` if any component is non-finite or the norm is ~0.
pub fn normalize_quat(q: [f64; 4]) -> Option<[f64; 4]> {
    if q.iter().any(|c| !c.is_finite()) {
        return None;
    }
    let n = q.iter().map(|c| c * c).sum::<f64>().sqrt();
    if n < 1e-12 {
        return None;
    }
    Some([q[0] / n, q[1] / n, q[2] / n, q[3] / n])
}

/// Rotation matrix `R(q)` (sensor→NED, row-major) of a Hamilton quaternion `[w, x, y, z]`.
/// The quaternion is normalised first; `None` if it is invalid (see [`normalize_quat`]).
pub fn quat_to_matrix(q: [f64; 4]) -> Option<[[f64; 3]; 3]> {
    let [w, x, y, z] = normalize_quat(q)?;
    Some([
        [
            w * w + x * x - y * y - z * z,
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
        ],
        [
            2.0 * (x * y + w * z),
            w * w - x * x + y * y - z * z,
            2.0 * (y * z - w * x),
        ],
        [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            w * w - x * x - y * y + z * z,
        ],
    ])
}

/// ZYX Euler angles `[roll, pitch, yaw]` in radians of the rotation `R(q)`, such that
/// `R(q) = Rz(yaw)·Ry(pitch)·Rx(roll)`; roll and yaw in (−π, π], pitch in [−π/2, π/2].
pub fn quat_to_euler_zyx(q: [f64; 4]) -> Option<[f64; 3]> {
    let r = quat_to_matrix(q)?;
    let [roll, pitch] = roll_pitch_from_matrix(&r);
    Some([roll, pitch, yaw_from_matrix(&r)])
}

/// ZYX roll in (−π, π] and pitch in [−π/2, π/2] of a rotation matrix (as
/// [`quat_to_euler_zyx`]).
pub fn roll_pitch_from_matrix(r: &[[f64; 3]; 3]) -> [f64; 2] {
    [
        crate::stats::wrap_pi(r[2][1].atan2(r[2][2])),
        -(r[2][0].clamp(-1.0, 1.0)).asin(),
    ]
}

/// ZYX yaw in (−π, π] of a rotation matrix (as [`quat_to_euler_zyx`]).
pub fn yaw_from_matrix(r: &[[f64; 3]; 3]) -> f64 {
    crate::stats::wrap_pi(r[1][0].atan2(r[0][0]))
}

/// Unit "down" vector of the NED frame expressed in the sensor frame,
/// `d = R(q)ᵀ·[0, 0, 1]` (the gravity direction in sensor axes).
pub fn down_in_sensor_from_quat(q: [f64; 4]) -> Option<[f64; 3]> {
    let r = quat_to_matrix(q)?;
    Some([r[2][0], r[2][1], r[2][2]])
}

/// Unit down vector in the sensor frame from roll and pitch in radians:
/// `Cᵀ·[0, 0, 1] = [−sin θ, sin φ cos θ, cos φ cos θ]` (independent of yaw).
pub fn down_in_sensor_from_roll_pitch(roll: f64, pitch: f64) -> [f64; 3] {
    [
        -pitch.sin(),
        roll.sin() * pitch.cos(),
        roll.cos() * pitch.cos(),
    ]
}

/// Angle in radians, in [0, π], between two 3-vectors (they need not be unit vectors),
/// computed as `atan2(|a×b|, a·b)` (equal to `acos(â·b̂)` but accurate at small angles).
/// NaN if either vector is zero or non-finite.
pub fn angle_between(a: [f64; 3], b: [f64; 3]) -> f64 {
    let na = norm3(a);
    let nb = norm3(b);
    if !(na.is_finite() && nb.is_finite()) || na == 0.0 || nb == 0.0 {
        return f64::NAN;
    }
    let c = [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ];
    let dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    norm3(c).atan2(dot)
}

/// The rotation `Rz(yaw)·Ry(pitch)·Rx(roll)` (angles in radians).
pub fn matrix_from_euler_zyx(roll: f64, pitch: f64, yaw: f64) -> [[f64; 3]; 3] {
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let (sy, cy) = yaw.sin_cos();
    [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
}

/// The rotation vector (axis times angle, rad, in the navigation frame) of `a·bᵀ`: the
/// rotation that takes attitude `b` to attitude `a`. Its third (down) component is the
/// heading error free of the Euler singularity: for a small error rotation `ε`,
/// `δψ_ZYX = ε_D + tan θ (ε_N cos ψ + ε_E sin ψ)`, which grows without bound as the pitch
/// θ nears ±90° while `ε_D` does not.
pub fn rotation_error(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [f64; 3] {
    // e = a bᵀ
    let e = |i: usize, j: usize| (0..3).map(|k| a[i][k] * b[j][k]).sum::<f64>();
    let c = ((e(0, 0) + e(1, 1) + e(2, 2) - 1.0) * 0.5).clamp(-1.0, 1.0);
    let v = [e(2, 1) - e(1, 2), e(0, 2) - e(2, 0), e(1, 0) - e(0, 1)];
    let angle = c.acos();
    let s = angle.sin();
    if c < 0.0 && s < 1e-6 {
        // near a half turn `v = 2 sin(angle) axis` vanishes: the axis from the symmetric part,
        // (e + eᵀ)/2 = c I + (1 − c) n nᵀ, its largest diagonal for the best conditioning,
        // and the sign from `v` where it still says one
        let d = [0, 1, 2].map(|i| ((e(i, i) - c) / (1.0 - c)).max(0.0));
        let i = (0..3).fold(0, |b, k| if d[k] > d[b] { k } else { b });
        let ni = d[i].sqrt();
        let mut n = [0, 1, 2].map(|j| {
            if j == i {
                ni
            } else {
                (e(i, j) + e(j, i)) * 0.5 / ((1.0 - c) * ni)
            }
        });
        if n[0] * v[0] + n[1] * v[1] + n[2] * v[2] < 0.0 {
            n = n.map(|x| -x);
        }
        return n.map(|x| x * angle);
    }
    // v = 2 sin(angle) axis; near 0 the ratio tends to 1/2
    let k = if s > 1e-12 { angle / (2.0 * s) } else { 0.5 };
    v.map(|x| x * k)
}

/// Euclidean norm of a 3-vector.
pub fn norm3(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// A truth row's rotation and its ZYX angles, computed once for all the metrics of a
/// recording (the accuracy and the consistency metrics use the same ones).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TruthGeometry {
    /// `R(q)`, sensor → NED.
    pub r: [[f64; 3]; 3],
    /// Roll and pitch of `r` ([`roll_pitch_from_matrix`]), rad.
    pub roll_pitch_rad: [f64; 2],
    /// Yaw of `r` ([`yaw_from_matrix`]), rad.
    pub yaw_rad: f64,
}

impl TruthGeometry {
    /// The geometry of a quaternion `[w, x, y, z]`; `None` where [`quat_to_matrix`] has none.
    /// Without `roll_pitch` (a sensor frame whose roll and pitch mean nothing), those are NaN.
    pub fn of_quat(q: [f64; 4], roll_pitch: bool) -> Option<Self> {
        let r = quat_to_matrix(q)?;
        Some(Self {
            r,
            roll_pitch_rad: if roll_pitch {
                roll_pitch_from_matrix(&r)
            } else {
                [f64::NAN; 2]
            },
            yaw_rad: yaw_from_matrix(&r),
        })
    }

    /// The true down vector in the sensor frame (third row of `r`).
    pub fn down(&self) -> [f64; 3] {
        self.r[2]
    }
}
