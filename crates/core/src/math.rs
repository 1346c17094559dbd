//! Fixed-size 3-vector and 3×3-matrix arithmetic, rotations and angles.
//!
//! Only what the filters need, on the stack, no heap. Conventions are those of
//! `docs/conventions.md`: `C = Rz(ψ) Ry(θ) Rx(φ)` maps sensor (FRD) vectors to
//! the navigation frame (NED); quaternions are Hamilton `[w, x, y, z]` for the
//! same rotation.

use crate::real::Real;
use core::ops::{Add, AddAssign, Index, IndexMut, Mul, Neg, Sub, SubAssign};

/// A column 3-vector.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Vec3<T>(pub [T; 3]);

/// A 3×3 matrix stored row-major: `m.0[row][col]`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Mat3<T>(pub [[T; 3]; 3]);

impl<T: Real> Vec3<T> {
    /// The zero vector.
    pub const fn zero() -> Self {
        Vec3([T::ZERO; 3])
    }
    /// Build from components.
    pub const fn new(x: T, y: T, z: T) -> Self {
        Vec3([x, y, z])
    }
    /// Unit vector along NED down / body z: `e3 = [0, 0, 1]`.
    pub const fn e3() -> Self {
        Vec3([T::ZERO, T::ZERO, T::ONE])
    }
    /// Dot product.
    #[inline]
    pub fn dot(&self, o: &Self) -> T {
        self.0[0] * o.0[0] + self.0[1] * o.0[1] + self.0[2] * o.0[2]
    }
    /// Cross product `self × o`.
    #[inline]
    pub fn cross(&self, o: &Self) -> Self {
        let a = &self.0;
        let b = &o.0;
        Vec3([
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ])
    }
    /// Squared Euclidean norm.
    #[inline]
    pub fn norm_sq(&self) -> T {
        self.dot(self)
    }
    /// Euclidean norm.
    #[inline]
    pub fn norm(&self) -> T {
        self.norm_sq().sqrt()
    }
    /// Multiply by a scalar.
    #[inline]
    pub fn scale(&self, s: T) -> Self {
        Vec3([self.0[0] * s, self.0[1] * s, self.0[2] * s])
    }
    /// `self / |self|`, or `self` unchanged when its norm is zero.
    #[inline]
    pub fn normalized(&self) -> Self {
        let n = self.norm();
        if n > T::ZERO {
            self.scale(T::ONE / n)
        } else {
            *self
        }
    }
    /// `true` when every component is finite.
    #[inline]
    pub fn is_finite(&self) -> bool {
        self.0.iter().all(|v| v.is_finite())
    }
    /// Skew-symmetric matrix `[v×]` with `[v×] w = v × w` (ALGORITHM.md §1.2).
    #[inline]
    pub fn skew(&self) -> Mat3<T> {
        let [x, y, z] = self.0;
        let o = T::ZERO;
        Mat3([[o, -z, y], [z, o, -x], [-y, x, o]])
    }
    /// Outer product `self oᵀ`.
    #[inline]
    pub fn outer(&self, o: &Self) -> Mat3<T> {
        let mut m = Mat3::zero();
        for i in 0..3 {
            for j in 0..3 {
                m.0[i][j] = self.0[i] * o.0[j];
            }
        }
        m
    }
    /// Convert to another precision through `f64`.
    pub fn cast<U: Real>(&self) -> Vec3<U> {
        Vec3(self.0.map(|v| U::from_f64(v.to_f64())))
    }
}

impl<T: Real> Index<usize> for Vec3<T> {
    type Output = T;
    fn index(&self, i: usize) -> &T {
        &self.0[i]
    }
}
impl<T: Real> IndexMut<usize> for Vec3<T> {
    fn index_mut(&mut self, i: usize) -> &mut T {
        &mut self.0[i]
    }
}
impl<T: Real> Add for Vec3<T> {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Vec3([self.0[0] + o.0[0], self.0[1] + o.0[1], self.0[2] + o.0[2]])
    }
}
impl<T: Real> AddAssign for Vec3<T> {
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}
impl<T: Real> Sub for Vec3<T> {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        Vec3([self.0[0] - o.0[0], self.0[1] - o.0[1], self.0[2] - o.0[2]])
    }
}
impl<T: Real> SubAssign for Vec3<T> {
    fn sub_assign(&mut self, o: Self) {
        *self = *self - o;
    }
}
impl<T: Real> Neg for Vec3<T> {
    type Output = Self;
    fn neg(self) -> Self {
        Vec3([-self.0[0], -self.0[1], -self.0[2]])
    }
}
impl<T: Real> From<[T; 3]> for Vec3<T> {
    fn from(a: [T; 3]) -> Self {
        Vec3(a)
    }
}
impl<T: Real> From<Vec3<T>> for [T; 3] {
    fn from(v: Vec3<T>) -> Self {
        v.0
    }
}

impl<T: Real> Mat3<T> {
    /// The zero matrix.
    pub const fn zero() -> Self {
        Mat3([[T::ZERO; 3]; 3])
    }
    /// The identity.
    pub const fn identity() -> Self {
        let (o, l) = (T::ZERO, T::ONE);
        Mat3([[l, o, o], [o, l, o], [o, o, l]])
    }
    /// `s·I`.
    pub fn diag(s: T) -> Self {
        Self::identity().scale(s)
    }
    /// Diagonal matrix from a vector.
    pub fn from_diag(d: &Vec3<T>) -> Self {
        let mut m = Self::zero();
        for i in 0..3 {
            m.0[i][i] = d.0[i];
        }
        m
    }
    /// Transpose.
    #[inline]
    pub fn transpose(&self) -> Self {
        let mut m = Self::zero();
        for i in 0..3 {
            for j in 0..3 {
                m.0[i][j] = self.0[j][i];
            }
        }
        m
    }
    /// Multiply every element by a scalar.
    #[inline]
    pub fn scale(&self, s: T) -> Self {
        let mut m = *self;
        for r in m.0.iter_mut() {
            for v in r.iter_mut() {
                *v *= s;
            }
        }
        m
    }
    /// Matrix–vector product.
    #[inline]
    pub fn mul_vec(&self, v: &Vec3<T>) -> Vec3<T> {
        let m = &self.0;
        Vec3([
            m[0][0] * v.0[0] + m[0][1] * v.0[1] + m[0][2] * v.0[2],
            m[1][0] * v.0[0] + m[1][1] * v.0[1] + m[1][2] * v.0[2],
            m[2][0] * v.0[0] + m[2][1] * v.0[1] + m[2][2] * v.0[2],
        ])
    }
    /// Matrix–matrix product.
    #[inline]
    pub fn mul_mat(&self, o: &Self) -> Self {
        let mut m = Self::zero();
        for i in 0..3 {
            for j in 0..3 {
                m.0[i][j] =
                    self.0[i][0] * o.0[0][j] + self.0[i][1] * o.0[1][j] + self.0[i][2] * o.0[2][j];
            }
        }
        m
    }
    /// `self · o · selfᵀ` (covariance congruence); the result is exactly symmetric
    /// when `o` is symmetric (only its upper triangle is computed and mirrored).
    #[inline]
    pub fn congruence(&self, o: &Self) -> Self {
        let b = self.mul_mat(o);
        let a = &self.0;
        let mut m = Mat3::zero();
        for i in 0..3 {
            for j in i..3 {
                let v = b.0[i][0] * a[j][0] + b.0[i][1] * a[j][1] + b.0[i][2] * a[j][2];
                m.0[i][j] = v;
                m.0[j][i] = v;
            }
        }
        m
    }
    /// Trace.
    #[inline]
    pub fn trace(&self) -> T {
        self.0[0][0] + self.0[1][1] + self.0[2][2]
    }
    /// `(self + selfᵀ)/2`.
    #[inline]
    pub fn symmetrize(&self) -> Self {
        let mut m = *self;
        for i in 0..3 {
            for j in (i + 1)..3 {
                let v = (self.0[i][j] + self.0[j][i]) * T::HALF;
                m.0[i][j] = v;
                m.0[j][i] = v;
            }
        }
        m
    }
    /// Symmetrise and clamp the diagonal to at least `floor` (ALGORITHM.md §12).
    pub fn condition_covariance(&self, floor: T) -> Self {
        let mut m = self.symmetrize();
        for i in 0..3 {
            if !(m.0[i][i] >= floor) {
                m.0[i][i] = floor;
            }
        }
        m
    }
    /// `self · o` for two symmetric matrices that commute, so that the product is
    /// symmetric: only the upper triangle is computed, then mirrored.
    #[inline]
    pub fn mul_sym(&self, o: &Self) -> Self {
        let a = &self.0;
        let b = &o.0;
        let mut m = Mat3::zero();
        for i in 0..3 {
            for j in i..3 {
                let v = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
                m.0[i][j] = v;
                m.0[j][i] = v;
            }
        }
        m
    }
    /// Raise diagonal elements below `floor` (or NaN) to `floor`, for a matrix that is
    /// already exactly symmetric.
    #[inline]
    pub fn floor_diag(&self, floor: T) -> Self {
        let mut m = *self;
        for i in 0..3 {
            if !(m.0[i][i] >= floor) {
                m.0[i][i] = floor;
            }
        }
        m
    }
    /// `true` when the diagonal is finite.
    #[inline]
    pub fn diag_finite(&self) -> bool {
        self.0[0][0].is_finite() && self.0[1][1].is_finite() && self.0[2][2].is_finite()
    }
    /// Column `j`.
    pub fn col(&self, j: usize) -> Vec3<T> {
        Vec3([self.0[0][j], self.0[1][j], self.0[2][j]])
    }
    /// Row `i`.
    pub fn row(&self, i: usize) -> Vec3<T> {
        Vec3(self.0[i])
    }
    /// `true` when every element is finite.
    pub fn is_finite(&self) -> bool {
        self.0.iter().all(|r| r.iter().all(|v| v.is_finite()))
    }
    /// Inverse of a symmetric positive-definite matrix through its Cholesky
    /// factor `L Lᵀ`. Returns `None` when the matrix is not numerically SPD.
    pub fn inverse_spd(&self) -> Option<Self> {
        let a = &self.0;
        let l00 = a[0][0];
        if !(l00 > T::ZERO) {
            return None;
        }
        let l00 = l00.sqrt();
        let l10 = a[1][0] / l00;
        let l20 = a[2][0] / l00;
        let d1 = a[1][1] - l10 * l10;
        if !(d1 > T::ZERO) {
            return None;
        }
        let l11 = d1.sqrt();
        let l21 = (a[2][1] - l20 * l10) / l11;
        let d2 = a[2][2] - l20 * l20 - l21 * l21;
        if !(d2 > T::ZERO) {
            return None;
        }
        let l22 = d2.sqrt();
        // Inverse of the lower-triangular factor.
        let i00 = T::ONE / l00;
        let i11 = T::ONE / l11;
        let i22 = T::ONE / l22;
        let i10 = -l10 * i00 * i11;
        let i21 = -l21 * i11 * i22;
        let i20 = -(l20 * i00 + l21 * i10) * i22;
        let li = Mat3([
            [i00, T::ZERO, T::ZERO],
            [i10, i11, T::ZERO],
            [i20, i21, i22],
        ]);
        // A⁻¹ = L⁻ᵀ L⁻¹.
        Some(li.transpose().mul_mat(&li))
    }
    /// Inverse of a symmetric positive-definite matrix by its adjugate (no square
    /// roots). Returns `None` unless the determinant and the leading minors are
    /// positive and the result is finite.
    pub fn inverse_sym(&self) -> Option<Self> {
        let a = &self.0;
        let c00 = a[1][1] * a[2][2] - a[1][2] * a[2][1];
        let c01 = a[1][2] * a[2][0] - a[1][0] * a[2][2];
        let c02 = a[1][0] * a[2][1] - a[1][1] * a[2][0];
        let det = a[0][0] * c00 + a[0][1] * c01 + a[0][2] * c02;
        if !(a[0][0] > T::ZERO && c00 > T::ZERO && det > T::ZERO) {
            return None;
        }
        let id = T::ONE / det;
        let c11 = a[0][0] * a[2][2] - a[0][2] * a[2][0];
        let c12 = a[0][1] * a[2][0] - a[0][0] * a[2][1];
        let c22 = a[0][0] * a[1][1] - a[0][1] * a[1][0];
        let m = Mat3([
            [c00 * id, c01 * id, c02 * id],
            [c01 * id, c11 * id, c12 * id],
            [c02 * id, c12 * id, c22 * id],
        ]);
        m.is_finite().then_some(m)
    }

    /// Convert to another precision through `f64`.
    pub fn cast<U: Real>(&self) -> Mat3<U> {
        Mat3(self.0.map(|r| r.map(|v| U::from_f64(v.to_f64()))))
    }
}

impl<T: Real> Add for Mat3<T> {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        let mut m = self;
        for i in 0..3 {
            for j in 0..3 {
                m.0[i][j] += o.0[i][j];
            }
        }
        m
    }
}
impl<T: Real> Sub for Mat3<T> {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        let mut m = self;
        for i in 0..3 {
            for j in 0..3 {
                m.0[i][j] -= o.0[i][j];
            }
        }
        m
    }
}
impl<T: Real> Mul for Mat3<T> {
    type Output = Self;
    fn mul(self, o: Self) -> Self {
        self.mul_mat(&o)
    }
}

/// Below this squared angle (0.05 rad, i.e. 570 °/s at 100 Hz per step) [`rotation_exp`]
/// uses its Taylor series instead of `sin`/`cos` (same result to f64 round-off, cheaper).
const ROTATION_SERIES_MAX_ANGLE_SQ: f64 = 0.05 * 0.05;

/// Rotation matrix of the rotation vector `phi` (Rodrigues' formula): `Exp([phi×])`.
#[inline]
pub fn rotation_exp<T: Real>(phi: &Vec3<T>) -> Mat3<T> {
    let th2 = phi.norm_sq();
    let (a, b) = if th2 < T::from_f64(ROTATION_SERIES_MAX_ANGLE_SQ) {
        // Taylor series to θ⁴: sin θ/θ = 1 − θ²/6 + θ⁴/120, (1 − cos θ)/θ² = 1/2 − θ²/24 + θ⁴/720.
        // The first omitted terms (θ⁶/5040, θ⁶/40320) are below 5e−16 for θ ≤ 0.05 rad.
        // (products with the reciprocals: a division by a constant stays a division)
        let th4 = th2 * th2;
        (
            T::ONE - th2 * T::from_f64(1.0 / 6.0) + th4 * T::from_f64(1.0 / 120.0),
            T::HALF - th2 * T::from_f64(1.0 / 24.0) + th4 * T::from_f64(1.0 / 720.0),
        )
    } else {
        let th = th2.sqrt();
        (th.sin() / th, (T::ONE - th.cos()) / th2)
    };
    // I + a[φ×] + b[φ×]², with [φ×]² = φφᵀ − |φ|² I (no matrix product needed)
    let [x, y, z] = phi.0;
    let (ax, ay, az) = (a * x, a * y, a * z);
    let d = T::ONE - b * th2;
    Mat3([
        [d + b * x * x, b * x * y - az, b * x * z + ay],
        [b * x * y + az, d + b * y * y, b * y * z - ax],
        [b * x * z - ay, b * y * z + ax, d + b * z * z],
    ])
}

/// Wrap an angle to `(−π, π]` (the one place angles are wrapped, R-22).
///
/// Out of line: inlined at each of its calls it cost the Cortex-M7 build 6 KB of flash
/// and more instructions, not fewer (firmware/README.md).
#[inline(never)]
pub fn wrap_pi<T: Real>(a: T) -> T {
    if !a.is_finite() {
        return a;
    }
    // already in (−π, π] (most calls): what the formula returns for it, bit for bit
    if a > -T::PI && a <= T::PI {
        return a;
    }
    wrap_formula(a)
}

/// The wrapping of [`wrap_pi`] for any finite angle.
#[inline]
fn wrap_formula<T: Real>(a: T) -> T {
    let two_pi = T::TWO * T::PI;
    let mut w = a - two_pi * ((a + T::PI) / two_pi).floor();
    // `w` is in [−π, π); map −π to +π.
    if w <= -T::PI {
        w += two_pi;
    }
    if w > T::PI {
        w -= two_pi;
    }
    w
}

/// `C = Rz(yaw) Ry(pitch) Rx(roll)` (eq. 1 with the (2,2) element corrected, R-03).
pub fn dcm_from_euler<T: Real>(roll: T, pitch: T, yaw: T) -> Mat3<T> {
    let (sf, cf) = roll.sin_cos();
    let (st, ct) = pitch.sin_cos();
    let (sp, cp) = yaw.sin_cos();
    Mat3([
        [cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf],
        [sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf],
        [-st, ct * sf, ct * cf],
    ])
}

/// `s (|x|² I − x xᵀ)`: the rotation-noise covariance `−s [x×][x×]` of eq. 17 in closed form.
pub fn perp_projector<T: Real>(x: &Vec3<T>, s: T) -> Mat3<T> {
    let n2 = x.norm_sq();
    let mut m = Mat3::zero();
    for i in 0..3 {
        for j in 0..3 {
            let d = if i == j { n2 } else { T::ZERO };
            m.0[i][j] = s * (d - x.0[i] * x.0[j]);
        }
    }
    m
}

/// Roll and pitch from the third row `x = Cᵀe3` (eq. 2 with R-04, eq. 3 with R-05).
///
/// Never NaN for a finite, non-zero `x`, whatever its norm. Out of line, as
/// [`wrap_pi`] (−0.3 KB of flash in f64, −1 KB in f32, the same instructions).
#[inline(never)]
pub fn roll_pitch_from_down<T: Real>(x: &Vec3<T>) -> (T, T) {
    let roll = x.0[1].atan2(x.0[2]);
    let pitch = (-x.0[0]).atan2(x.0[1].hypot(x.0[2]));
    (roll, pitch)
}

/// The change of the ZYX yaw over one gyro step, from the attitude itself: the rotation
/// `C` whose third row is `prev_down` is carried by the body rotation `Exp([φ×])`, then
/// turned by the least body rotation that brings its third row onto `new_down` (the tilt
/// filter's, after its own prediction and correction); returns the yaw of that rotation
/// less the yaw of `C`, in (−π, π]. A turn about the vertical commutes with all of it, so
/// the yaw of `C` itself is not needed (`C = Rz(ψ) Ry(θ) Rx(φ)`, computed with ψ = 0). No
/// Euler rate is formed, so nothing is singular at pitch ±90° (where eq. 46's `1/cos θ`
/// is), and a tilt correction does not turn the attitude about the vertical (with the yaw
/// held, a roll change `δφ` turns it by `−sin θ δφ`). `None` if an input is not finite or
/// a down vector is zero.
pub fn yaw_increment<T: Real>(prev_down: &Vec3<T>, phi: &Vec3<T>, new_down: &Vec3<T>) -> Option<T> {
    let (n0, n1) = (prev_down.norm(), new_down.norm());
    if !(n0 > T::ZERO && n1 > T::ZERO && n0.is_finite() && n1.is_finite() && phi.is_finite()) {
        return None;
    }
    let d0 = prev_down.scale(T::ONE / n0);
    let d1 = new_down.scale(T::ONE / n1);
    // carried third row r = Eᵀ d0 (the rows of C E are Eᵀ times those of C)
    let e = rotation_exp(phi);
    let r = e.transpose().mul_vec(&d0);
    // the least rotation M with M d1 = r, about a = d1 × r (|a| = sin α, d1·r = cos α):
    // its first column M e_x = (cos α, a_z, −a_y) + a a_x/(1 + cos α)
    let a = d1.cross(&r);
    let k = T::ONE + d1.dot(&r);
    if !(k > T::ZERO) {
        return None;
    }
    let kx = a.0[0] / k;
    let mx = Vec3([
        k - T::ONE + a.0[0] * kx,
        a.0[2] + a.0[1] * kx,
        a.0[2] * kx - a.0[1],
    ]);
    // the yaw of C E M with C = Ry(θ) Rx(φ): rows (cos θ, sin θ sin φ, sin θ cos φ) and
    // (0, cos φ, −sin φ) of C dotted with E M e_x, from d0 = [−sin θ, cos θ sin φ, cos θ cos φ]
    let w = e.mul_vec(&mx);
    let ct = (d0.0[1] * d0.0[1] + d0.0[2] * d0.0[2]).sqrt();
    let (x, y) = if ct > T::ZERO {
        let ic = T::ONE / ct;
        let (sf, cf) = (d0.0[1] * ic, d0.0[2] * ic);
        let st = -d0.0[0];
        (
            ct * w.0[0] + st * (sf * w.0[1] + cf * w.0[2]),
            cf * w.0[1] - sf * w.0[2],
        )
    } else {
        // at the vertical itself: φ = 0
        (-d0.0[0] * w.0[2], w.0[1])
    };
    // one step turns the yaw by little (|ω|Δt): atan(z) = z − z³/3 + z⁵/5 − z⁷/7 for
    // |z| ≤ 1/20 leaves less than z⁹/9 < 3e−13 rad; atan2 for the rest (the pass through
    // pitch ±90° turns the yaw by up to π in one step)
    let out = if x > T::ZERO && y.abs() <= T::from_f64(ATAN_SERIES_MAX) * x {
        let z = y / x;
        let z2 = z * z;
        z * (T::ONE
            - z2 * (T::from_f64(1.0 / 3.0)
                - z2 * (T::from_f64(1.0 / 5.0) - z2 * T::from_f64(1.0 / 7.0))))
    } else {
        y.atan2(x)
    };
    out.is_finite().then_some(out)
}

/// Largest `|y/x|` for which [`yaw_increment`] takes the arctangent's series.
const ATAN_SERIES_MAX: f64 = 0.05;

/// ZYX Euler angles `(roll, pitch, yaw)` of a rotation matrix.
pub fn euler_from_dcm<T: Real>(c: &Mat3<T>) -> (T, T, T) {
    let (roll, pitch) = roll_pitch_from_down(&c.row(2));
    let yaw = c.0[1][0].atan2(c.0[0][0]);
    (roll, pitch, yaw)
}

/// Hamilton quaternion `[w, x, y, z]` of `Rz(yaw) Ry(pitch) Rx(roll)`, with `w ≥ 0`.
pub fn quat_from_euler<T: Real>(roll: T, pitch: T, yaw: T) -> [T; 4] {
    let (sr, cr) = (roll * T::HALF).sin_cos();
    let (sp, cp) = (pitch * T::HALF).sin_cos();
    let (sy, cy) = (yaw * T::HALF).sin_cos();
    let q = [
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ];
    if q[0] < T::ZERO {
        q.map(|v| -v)
    } else {
        q
    }
}

/// Rotation matrix of a Hamilton quaternion `[w, x, y, z]` (normalised first).
pub fn dcm_from_quat<T: Real>(q: &[T; 4]) -> Mat3<T> {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    let [w, x, y, z] = if n > T::ZERO {
        q.map(|v| v / n)
    } else {
        [T::ONE, T::ZERO, T::ZERO, T::ZERO]
    };
    let t = T::TWO;
    Mat3([
        [
            T::ONE - t * (y * y + z * z),
            t * (x * y - w * z),
            t * (x * z + w * y),
        ],
        [
            t * (x * y + w * z),
            T::ONE - t * (x * x + z * z),
            t * (y * z - w * x),
        ],
        [
            t * (x * z - w * y),
            t * (y * z + w * x),
            T::ONE - t * (x * x + y * y),
        ],
    ])
}

/// `(sin θ, cos θ, sin φ, cos φ)` from the down vector
/// `x = [−sin θ, cos θ sin φ, cos θ cos φ]` (no inverse trigonometry), and `x` normalised.
/// At pitch ±90° the roll is taken as 0.
pub(crate) fn tilt_sin_cos<T: Real>(down: &Vec3<T>) -> ((T, T, T, T), Vec3<T>) {
    let x = down.normalized();
    let st = -x.0[0];
    let ct = (x.0[1] * x.0[1] + x.0[2] * x.0[2]).sqrt();
    let (sf, cf) = if ct > T::ZERO {
        (x.0[1] / ct, x.0[2] / ct)
    } else {
        (T::ZERO, T::ONE)
    };
    ((st, ct, sf, cf), x)
}

/// `Cᵀ v` for a NED vector `v`, with `C = Rz(ψ) Ry(θ) Rx(φ)` built from the down vector
/// `x = Cᵀe3 = [−sin θ, cos θ sin φ, cos θ cos φ]` and the heading (no inverse trigonometry).
pub(crate) fn nav_to_sensor<T: Real>(down: &Vec3<T>, yaw: T, v: &Vec3<T>) -> Vec3<T> {
    let ((st, ct, sf, cf), x) = tilt_sin_cos(down);
    let (sp, cp) = yaw.sin_cos();
    // first and second rows of C (eq. 1), i.e. Cᵀe1 and Cᵀe2
    let r1 = Vec3::new(cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf);
    let r2 = Vec3::new(sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf);
    r1.scale(v.0[0]) + r2.scale(v.0[1]) + x.scale(v.0[2])
}

#[cfg(test)]
mod tests {
    use super::*;

    const TOL: f64 = 1e-12; // f64 round-off on O(1) quantities

    // GIVEN attitudes up to 0.01° from the vertical and a gyro step, WHEN the yaw is carried
    // with the attitude and the new down vector is the carried one, THEN it is the yaw of
    // C Exp([φ×]); WHEN the new down vector is the carried one turned about a horizontal
    // axis (a tilt correction), THEN the yaw is that of the turned attitude, whose rotation
    // about the vertical is the same
    #[test]
    fn yaw_increment_follows_the_attitude_to_the_vertical() {
        let phi = v(0.012, -0.021, 0.034);
        let e = rotation_exp(&phi);
        for (roll, pitch, yaw) in [
            (20.0f64, 10.0f64, 30.0f64),
            (-120.0, 80.0, -100.0),
            (45.0, -89.99, 170.0),
            (175.0, 89.99, -5.0),
        ] {
            let c = dcm_from_euler(roll.to_radians(), pitch.to_radians(), yaw.to_radians());
            let d0 = c.row(2);
            let carried = c.mul_mat(&e);
            let (_, _, want) = euler_from_dcm(&carried);
            let inc = yaw_increment(&d0, &phi, &carried.row(2)).expect("finite");
            let got = yaw.to_radians() + inc;
            assert!(
                wrap_pi(got - want).abs() < 1e-9,
                "{roll} {pitch}: {got} {want}"
            );
            // a tilt correction: 0.5° about the horizontal nav axis [0.6, 0.8, 0]
            let turn = rotation_exp(&v(0.6, 0.8, 0.0).scale(0.5f64.to_radians()));
            let corrected = turn.mul_mat(&carried);
            let (_, _, want) = euler_from_dcm(&corrected);
            let inc = yaw_increment(&d0, &phi, &corrected.row(2)).expect("finite");
            let got = yaw.to_radians() + inc;
            assert!(
                wrap_pi(got - want).abs() < 1e-7,
                "{roll} {pitch}: {got} {want}"
            );
        }
        assert!(yaw_increment(&v(0.0, 0.0, 0.0), &phi, &v(0.0, 0.0, 1.0)).is_none());
    }

    fn v(a: f64, b: f64, c: f64) -> Vec3<f64> {
        Vec3::new(a, b, c)
    }

    fn mat_close(a: &Mat3<f64>, b: &Mat3<f64>, tol: f64) -> bool {
        (0..3).all(|i| (0..3).all(|j| (a.0[i][j] - b.0[i][j]).abs() < tol))
    }

    // ALGORITHM.md §12 test 1: skew identities of §1.2 and eq. 40.
    #[test]
    fn skew_identities() {
        let a = v(0.3, -1.2, 2.0);
        let b = v(-0.7, 0.4, 1.1);
        let (sa, sb) = (a.skew(), b.skew());
        assert!(mat_close(&sa.transpose(), &sa.scale(-1.0), TOL));
        assert!((sa.mul_vec(&b) - a.cross(&b)).norm() < TOL);
        assert!((sa.mul_vec(&b) + sb.mul_vec(&a)).norm() < TOL);
        // b̃ᵀ a = a × b = ã b
        assert!((sb.transpose().mul_vec(&a) - a.cross(&b)).norm() < TOL);
        // −ṽṽ = |v|² I − v vᵀ
        let lhs = sa.mul_mat(&sa).scale(-1.0);
        let rhs = Mat3::diag(a.norm_sq()) - a.outer(&a);
        assert!(mat_close(&lhs, &rhs, TOL));
        // eq. 40: b̃ᵀ y = ỹ b
        let y = v(0.1, 0.2, 9.8);
        assert!((sb.transpose().mul_vec(&y) - y.skew().mul_vec(&b)).norm() < 1e-11);
    }

    fn rx(a: f64) -> Mat3<f64> {
        let (s, c) = (a.sin(), a.cos());
        Mat3([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
    }
    fn ry(a: f64) -> Mat3<f64> {
        let (s, c) = (a.sin(), a.cos());
        Mat3([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    }
    fn rz(a: f64) -> Mat3<f64> {
        let (s, c) = (a.sin(), a.cos());
        Mat3([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    }

    // ALGORITHM.md §12 test 2: eq. 1 reproduces Rz Ry Rx and eqs. 2/3 invert it.
    #[test]
    fn euler_round_trip() {
        for &(r, p, y) in &[
            (0.1, -0.2, 0.3),
            (3.0, 1.2, -2.9),
            (-1.5, -1.4, 3.1),
            (0.0, 0.0, 0.0),
        ] {
            let c = dcm_from_euler(r, p, y);
            let reference = rz(y).mul_mat(&ry(p)).mul_mat(&rx(r));
            assert!(mat_close(&c, &reference, TOL));
            let (r2, p2, y2) = euler_from_dcm(&c);
            assert!((r2 - r).abs() < 1e-9 && (p2 - p).abs() < 1e-9);
            assert!(wrap_pi(y2 - y).abs() < 1e-9);
            let cq = dcm_from_quat(&quat_from_euler(r, p, y));
            assert!(mat_close(&c, &cq, 1e-12));
        }
        assert!(mat_close(
            &dcm_from_euler(0.0, 0.0, 0.0),
            &Mat3::identity(),
            1e-15
        ));
    }

    #[test]
    fn non_unit_down_vector_gives_same_angles() {
        let x = dcm_from_euler(0.4, -0.3, 0.0).row(2);
        let (r1, p1) = roll_pitch_from_down(&x);
        let (r2, p2) = roll_pitch_from_down(&x.scale(1.7));
        assert!((r1 - r2).abs() < TOL && (p1 - p2).abs() < TOL);
        assert!((r1 - 0.4).abs() < 1e-12 && (p1 + 0.3).abs() < 1e-12);
    }

    // ALGORITHM.md §12 test 6: heading wrap across ±180°.
    #[test]
    fn wrap_across_pi() {
        let pi = core::f64::consts::PI;
        assert!((wrap_pi(pi) - pi).abs() < TOL);
        assert!((wrap_pi(-pi) - pi).abs() < TOL);
        assert!((wrap_pi(3.0 * pi + 0.1) - (-pi + 0.1)).abs() < 1e-12);
        let a = 179f64.to_radians();
        let b = -179f64.to_radians();
        assert!((wrap_pi(a - b) - (-2f64.to_radians())).abs() < 1e-12);
        assert!((wrap_pi(b + 2f64.to_radians()) - (-177f64).to_radians()).abs() < 1e-12);
    }

    /// The early return for an angle already in (−π, π] gives what the wrapping formula
    /// gives, bit for bit, in f64 and f32: next to ±π and 0, and over a sweep.
    #[test]
    fn wrap_shortcut_equals_the_formula() {
        let formula = wrap_formula::<f64>;
        let formula32 = wrap_formula::<f32>;
        let pi = core::f64::consts::PI;
        let pf = core::f32::consts::PI;
        let check = |a: f64| {
            if a > -pi && a <= pi {
                assert_eq!(wrap_pi(a).to_bits(), formula(a).to_bits(), "{a:e}");
            }
            let a32 = a as f32;
            if a32 > -pf && a32 <= pf {
                assert_eq!(wrap_pi(a32).to_bits(), formula32(a32).to_bits(), "{a32:e}");
            }
        };
        for a in [pi, -pi, 0.0, -0.0, 1e-300, -1e-300] {
            check(a);
        }
        for k in 1..64u64 {
            check(f64::from_bits(pi.to_bits() - k));
            check(-f64::from_bits(pi.to_bits() - k));
        }
        for i in 0..200_000 {
            check(-pi + 2.0 * pi * (i as f64 + 0.5) / 200_000.0);
        }
        for k in 1..64u32 {
            for a in [
                f32::from_bits(pf.to_bits() - k),
                -f32::from_bits(pf.to_bits() - k),
                pf,
            ] {
                assert_eq!(wrap_pi(a).to_bits(), formula32(a).to_bits(), "{a:e}");
            }
        }
    }

    #[test]
    fn rodrigues_matches_composition() {
        let phi = v(0.2, -0.1, 0.4);
        let r = rotation_exp(&phi);
        let rt_r = r.transpose().mul_mat(&r);
        assert!(mat_close(&rt_r, &Mat3::identity(), 1e-12));
        // a small rotation is I + [phi×]
        let small = v(1e-6, 2e-6, -1e-6);
        assert!(mat_close(
            &rotation_exp(&small),
            &(Mat3::identity() + small.skew()),
            1e-11
        ));
        // rotation about z by 90°
        let rz90 = rotation_exp(&v(0.0, 0.0, core::f64::consts::FRAC_PI_2));
        assert!(mat_close(&rz90, &rz(core::f64::consts::FRAC_PI_2), 1e-12));
    }

    #[test]
    fn spd_inverse() {
        let a = Mat3([[4.0, 1.0, 0.5], [1.0, 3.0, 0.2], [0.5, 0.2, 2.0]]);
        let ai = a.inverse_spd().unwrap_or_else(Mat3::zero);
        assert!(mat_close(&a.mul_mat(&ai), &Mat3::identity(), 1e-12));
        let not_spd = Mat3([[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
        assert!(not_spd.inverse_spd().is_none());
        let ai2 = a.inverse_sym().unwrap_or_else(Mat3::zero);
        assert!(mat_close(&a.mul_mat(&ai2), &Mat3::identity(), 1e-12));
        assert!(not_spd.inverse_sym().is_none());
    }
}
