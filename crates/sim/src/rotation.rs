//! Small `f64` vector and rotation helpers (ALGORITHM.md §1).
//!
//! Conventions, fixed for the whole project:
//!
//! * navigation frame **NED**, body/sensor frame **FRD**;
//! * `C = C_s^n = Rz(yaw) Ry(pitch) Rx(roll)` maps body vectors to NED (`v^n = C v^s`);
//! * quaternions are Hamilton, scalar first `[w, x, y, z]`, of the same body→NED rotation;
//! * matrices are row-major `[[f64; 3]; 3]` (`m[row][col]`);
//! * all angles in radians.

use std::f64::consts::{PI, TAU};

/// A 3-vector (units depend on use).
pub type Vec3 = [f64; 3];
/// A row-major 3×3 matrix, `m[row][col]`.
pub type Mat3 = [[f64; 3]; 3];

/// `a + b`.
#[must_use]
pub fn add(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// `a − b`.
#[must_use]
pub fn sub(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// `s · a`.
#[must_use]
pub fn scale(a: Vec3, s: f64) -> Vec3 {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// Dot product `a · b`.
#[must_use]
pub fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Euclidean norm `|a|`.
#[must_use]
pub fn norm(a: Vec3) -> f64 {
    dot(a, a).sqrt()
}

/// Skew-symmetric matrix `[v×]` with `[v×] w = v × w` (ALGORITHM.md §1.2).
#[must_use]
pub fn skew(v: Vec3) -> Mat3 {
    [[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]]
}

/// Matrix transpose `mᵀ`.
#[must_use]
pub fn transpose(m: &Mat3) -> Mat3 {
    let mut t = [[0.0; 3]; 3];
    for (r, row) in m.iter().enumerate() {
        for (c, x) in row.iter().enumerate() {
            t[c][r] = *x;
        }
    }
    t
}

/// Matrix product `a b`.
#[must_use]
pub fn mat_mul(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut p = [[0.0; 3]; 3];
    for (r, prow) in p.iter_mut().enumerate() {
        for (c, x) in prow.iter_mut().enumerate() {
            *x = a[r][0] * b[0][c] + a[r][1] * b[1][c] + a[r][2] * b[2][c];
        }
    }
    p
}

/// Matrix–vector product `m v`.
#[must_use]
pub fn mat_vec(m: &Mat3, v: Vec3) -> Vec3 {
    [dot(m[0], v), dot(m[1], v), dot(m[2], v)]
}

/// Transposed matrix–vector product `mᵀ v` (e.g. NED → body with `m = C`).
#[must_use]
pub fn mat_t_vec(m: &Mat3, v: Vec3) -> Vec3 {
    [
        m[0][0] * v[0] + m[1][0] * v[1] + m[2][0] * v[2],
        m[0][1] * v[0] + m[1][1] * v[1] + m[2][1] * v[2],
        m[0][2] * v[0] + m[1][2] * v[1] + m[2][2] * v[2],
    ]
}

/// Body→NED rotation matrix `C = Rz(yaw) Ry(pitch) Rx(roll)` (ALGORITHM.md eq 1, corrected).
/// Angles in rad.
#[must_use]
pub fn dcm_from_euler(roll_rad: f64, pitch_rad: f64, yaw_rad: f64) -> Mat3 {
    let (sf, cf) = roll_rad.sin_cos();
    let (st, ct) = pitch_rad.sin_cos();
    let (sp, cp) = yaw_rad.sin_cos();
    [
        [cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf],
        [sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf],
        [-st, ct * sf, ct * cf],
    ]
}

/// ZYX Euler angles `(roll, pitch, yaw)` in rad of a body→NED rotation matrix;
/// yaw in (−π, π], pitch in [−π/2, π/2].
#[must_use]
pub fn euler_from_dcm(c: &Mat3) -> (f64, f64, f64) {
    let roll = c[2][1].atan2(c[2][2]);
    let pitch = -c[2][0].clamp(-1.0, 1.0).asin();
    let yaw = wrap_pi(c[1][0].atan2(c[0][0]));
    (roll, pitch, yaw)
}

/// Hamilton quaternion `[w, x, y, z]` of `Rz(yaw) Ry(pitch) Rx(roll)`, i.e. `qz ⊗ qy ⊗ qx`.
///
/// The result is a continuous function of the (unwrapped) angles, so feeding it an unwrapped
/// yaw keeps the quaternion sign continuous. Angles in rad.
#[must_use]
pub fn quat_from_euler(roll_rad: f64, pitch_rad: f64, yaw_rad: f64) -> [f64; 4] {
    let (sf, cf) = (0.5 * roll_rad).sin_cos();
    let (st, ct) = (0.5 * pitch_rad).sin_cos();
    let (sp, cp) = (0.5 * yaw_rad).sin_cos();
    [
        cf * ct * cp + sf * st * sp,
        sf * ct * cp - cf * st * sp,
        cf * st * cp + sf * ct * sp,
        cf * ct * sp - sf * st * cp,
    ]
}

/// Rotation matrix of a unit Hamilton quaternion `[w, x, y, z]` (`v^n = R(q) v^s`).
#[must_use]
pub fn dcm_from_quat(q: [f64; 4]) -> Mat3 {
    let [w, x, y, z] = q;
    [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
        ],
        [
            2.0 * (x * y + w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - w * x),
        ],
        [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ]
}

/// Body angular rate (rad/s, FRD) from ZYX Euler angles (rad) and Euler-angle rates
/// `[roll_rate, pitch_rate, yaw_rate]` (rad/s), exactly SCENARIO.md §2:
///
/// `ω_b = [φ̇ − ψ̇ sθ, θ̇ cφ + ψ̇ cθ sφ, −θ̇ sφ + ψ̇ cθ cφ]`.
#[must_use]
pub fn body_rate_from_euler_rates(roll_rad: f64, pitch_rad: f64, euler_rate_rad_s: Vec3) -> Vec3 {
    let [droll, dpitch, dyaw] = euler_rate_rad_s;
    let (sf, cf) = roll_rad.sin_cos();
    let (st, ct) = pitch_rad.sin_cos();
    [
        droll - dyaw * st,
        dpitch * cf + dyaw * ct * sf,
        -dpitch * sf + dyaw * ct * cf,
    ]
}

/// Wrap an angle (rad) to (−π, π].
#[must_use]
pub fn wrap_pi(angle_rad: f64) -> f64 {
    let mut a = angle_rad.rem_euclid(TAU);
    if a > PI {
        a -= TAU;
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Round-off bound for products of a few rotation matrices / trig evaluations.
    const ROUNDOFF: f64 = 1e-12;

    fn max_abs_diff(a: &Mat3, b: &Mat3) -> f64 {
        let mut m: f64 = 0.0;
        for r in 0..3 {
            for c in 0..3 {
                m = m.max((a[r][c] - b[r][c]).abs());
            }
        }
        m
    }

    const ANGLES: [(f64, f64, f64); 5] = [
        (0.0, 0.0, 0.0),
        (0.3, -0.2, 2.5),
        (-1.2, 0.7, -3.0),
        (0.01, 1.5, 0.4),
        (3.0, -0.1, 1.0),
    ];

    #[test]
    fn dcm_is_zyx_product() {
        for &(r, p, y) in &ANGLES {
            let rx = dcm_from_euler(r, 0.0, 0.0);
            let ry = dcm_from_euler(0.0, p, 0.0);
            let rz = dcm_from_euler(0.0, 0.0, y);
            let prod = mat_mul(&rz, &mat_mul(&ry, &rx));
            assert!(max_abs_diff(&prod, &dcm_from_euler(r, p, y)) < ROUNDOFF);
            // elementary rotations have the right sense: yaw +90° maps body x (forward) to East
            let east = mat_vec(&dcm_from_euler(0.0, 0.0, PI / 2.0), [1.0, 0.0, 0.0]);
            assert!(norm(sub(east, [0.0, 1.0, 0.0])) < ROUNDOFF);
        }
    }

    #[test]
    fn quaternion_matches_dcm_and_euler_roundtrip() {
        for &(r, p, y) in &ANGLES {
            let q = quat_from_euler(r, p, y);
            let qn = (q.iter().map(|x| x * x).sum::<f64>()).sqrt();
            assert!((qn - 1.0).abs() < ROUNDOFF);
            let c = dcm_from_euler(r, p, y);
            assert!(max_abs_diff(&dcm_from_quat(q), &c) < ROUNDOFF);
            let (r2, p2, y2) = euler_from_dcm(&c);
            assert!((r2 - wrap_pi(r)).abs() < 1e-9);
            assert!((p2 - p).abs() < 1e-9);
            assert!(wrap_pi(y2 - y).abs() < 1e-9);
        }
    }

    #[test]
    fn body_rate_formula_is_ct_times_dcm_derivative() {
        // Central difference with h = 1e-5 s: truncation ~h²|ω|³ and round-off ~1e-16/h.
        const DIFF_TOL: f64 = 1e-8;
        let h = 1e-5;
        let rates = [[0.2, -0.1, 0.3], [-0.05, 0.4, -0.25], [0.0, 0.0, 1.0]];
        for &(r, p, y) in &ANGLES[1..] {
            for d in rates {
                let at = |s: f64| dcm_from_euler(r + d[0] * s, p + d[1] * s, y + d[2] * s);
                let (cp, cm) = (at(h), at(-h));
                let mut dc = [[0.0; 3]; 3];
                for i in 0..3 {
                    for j in 0..3 {
                        dc[i][j] = (cp[i][j] - cm[i][j]) / (2.0 * h);
                    }
                }
                let w = mat_mul(&transpose(&at(0.0)), &dc);
                let omega = body_rate_from_euler_rates(r, p, d);
                let want = skew(omega);
                assert!(max_abs_diff(&w, &want) < DIFF_TOL, "{r} {p} {y} {d:?}");
            }
        }
    }

    #[test]
    fn skew_is_cross_product() {
        let v = [0.3, -1.0, 2.0];
        let w = [1.5, 0.2, -0.7];
        let cross = [
            v[1] * w[2] - v[2] * w[1],
            v[2] * w[0] - v[0] * w[2],
            v[0] * w[1] - v[1] * w[0],
        ];
        assert!(norm(sub(mat_vec(&skew(v), w), cross)) < ROUNDOFF);
        let c = dcm_from_euler(0.3, -0.2, 2.5);
        let ct = transpose(&c);
        assert!(norm(sub(mat_vec(&ct, w), mat_t_vec(&c, w))) < ROUNDOFF);
    }

    #[test]
    fn wrap_pi_range() {
        assert_eq!(wrap_pi(PI), PI);
        assert!((wrap_pi(-PI) - PI).abs() < ROUNDOFF);
        assert!((wrap_pi(3.0 * PI / 2.0) + PI / 2.0).abs() < ROUNDOFF);
        assert!((wrap_pi(480f64.to_radians()) - 120f64.to_radians()).abs() < ROUNDOFF);
        assert_eq!(wrap_pi(0.0), 0.0);
    }
}
