//! Baseline C — the DCM-IMU filter of Hyyti & Visala (2015), BASELINES.md §3,
//! implemented from the specification (the `dcmimu` crate is a separate peer,
//! [`crate::peers::DcmImuCrate`]).
//!
//! Joint EKF on `[x; b]`: the down vector in the sensor frame (gravity reading
//! direction) and the gyro bias. Measurement `z = y/g0` with an
//! acceleration-adaptive `R = (r_acc² + |a| r_a²)/g0² I`, `|a| = g0 |ν|`
//! (unsquared, as the public code). After the update `x` is normalised and the
//! covariance transformed by the Jacobian of the normalisation.

use crate::frames::{roll_pitch_of_down, wrap};
use crate::timing::{Clock, Step};
use crate::{check_period, AttitudeFilter, Sample};
use cascade_ahrs::ParamError;
use nalgebra::{Matrix3, SMatrix, Vector3};

type M6 = SMatrix<f64, 6, 6>;
type M63 = SMatrix<f64, 6, 3>;
type V6 = SMatrix<f64, 6, 1>;

/// Variance floor of the covariance diagonal, `(1e−4)²` (§3).
const VAR_FLOOR: f64 = 1e-8;

/// Parameters of [`DcmImu`] (defaults of the public code, §3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DcmImuParams {
    /// Gravity `g0`, m/s². Code default 9.8189; [`DcmImuParams::with_gravity`] sets the data's.
    pub gravity_m_s2: f64,
    /// `q_dcm²` (process noise of x per s², `Q = h² q_dcm² I`). Default 0.1².
    pub q_dcm2: f64,
    /// `q_bias²`, (rad/s)² per s² of step. Default (1e−4)².
    pub q_bias2: f64,
    /// `r_acc²`, (m/s²)². Default 0.5².
    pub r_acc2: f64,
    /// `r_a²`, (m/s²) per (m/s²) of innovation (multiplies the unsquared |a|). Default 10².
    pub r_a2: f64,
    /// Initial variance of x. Default 1².
    pub init_var_dcm: f64,
    /// Initial variance of b, (rad/s)². Default 0.1².
    pub init_var_bias: f64,
    /// Start from the first accelerometer sample (comparison protocol,
    /// BASELINES.md §5; default) instead of the code's `x0 = [0, 0, 1]`.
    pub init_from_first_sample: bool,
}

impl Default for DcmImuParams {
    fn default() -> Self {
        DcmImuParams {
            gravity_m_s2: 9.8189,
            q_dcm2: 0.1 * 0.1,
            q_bias2: 1e-4 * 1e-4,
            r_acc2: 0.5 * 0.5,
            r_a2: 10.0 * 10.0,
            init_var_dcm: 1.0,
            init_var_bias: 0.1 * 0.1,
            init_from_first_sample: true,
        }
    }
}

impl DcmImuParams {
    /// Code defaults with the data's gravity.
    pub fn with_gravity(gravity_m_s2: f64) -> Self {
        DcmImuParams {
            gravity_m_s2,
            ..Self::default()
        }
    }

    fn validate(&self) -> Result<(), ParamError> {
        for (field, v) in [
            ("gravity_m_s2", self.gravity_m_s2),
            ("q_dcm2", self.q_dcm2),
            ("q_bias2", self.q_bias2),
            ("r_acc2", self.r_acc2),
            ("init_var_dcm", self.init_var_dcm),
            ("init_var_bias", self.init_var_bias),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(ParamError {
                    field,
                    value: v,
                    allowed: "a finite value > 0",
                });
            }
        }
        if !(self.r_a2.is_finite() && self.r_a2 >= 0.0) {
            return Err(ParamError {
                field: "r_a2",
                value: self.r_a2,
                allowed: "a finite value >= 0",
            });
        }
        Ok(())
    }
}

fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// DCM-IMU (`dcm-imu-hyyti2015`): roll, pitch and a joint gyro-bias estimate; no yaw.
#[derive(Clone, Debug)]
pub struct DcmImu {
    name: String,
    params: DcmImuParams,
    x: V6,
    p: M6,
    clock: Clock,
    last_gyr: Vector3<f64>,
}

impl DcmImu {
    /// The filter with `params`; `dt_s` is only checked (time stamps are used).
    pub fn new(params: DcmImuParams, dt_s: f64) -> Result<Self, ParamError> {
        check_period(dt_s)?;
        params.validate()?;
        let mut p = M6::zeros();
        for i in 0..3 {
            p[(i, i)] = params.init_var_dcm;
            p[(i + 3, i + 3)] = params.init_var_bias;
        }
        let mut x = V6::zeros();
        x[2] = 1.0;
        Ok(DcmImu {
            name: "dcm-imu-hyyti2015".to_owned(),
            params,
            x,
            p,
            clock: Clock::default(),
            last_gyr: Vector3::zeros(),
        })
    }

    /// The state covariance (6×6, row-major: x then b).
    pub fn covariance(&self) -> [[f64; 6]; 6] {
        let mut out = [[0.0; 6]; 6];
        for (i, row) in out.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = self.p[(i, j)];
            }
        }
        out
    }

    fn down(&self) -> Vector3<f64> {
        Vector3::new(self.x[0], self.x[1], self.x[2])
    }

    fn bias(&self) -> Vector3<f64> {
        Vector3::new(self.x[3], self.x[4], self.x[5])
    }

    /// `x⁻ = x − h (ω − b) × x`, `b⁻ = b`, `P⁻ = F P Fᵀ + h² diag(q_dcm² I, q_bias² I)`.
    fn predict(&mut self, gyr: &Vector3<f64>, h: f64) {
        let x = self.down();
        let w = gyr - self.bias();
        let xm = x - (w.cross(&x)) * h;
        let mut f = M6::identity();
        // ∂x⁻/∂x = I − h[ω̂×], ∂x⁻/∂b = −h[x×]
        f.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Matrix3::identity() - skew(&w) * h));
        f.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-skew(&x) * h));
        let mut q = M6::zeros();
        for i in 0..3 {
            q[(i, i)] = h * h * self.params.q_dcm2;
            q[(i + 3, i + 3)] = h * h * self.params.q_bias2;
        }
        let p = f * self.p * f.transpose() + q;
        self.x.fixed_rows_mut::<3>(0).copy_from(&xm);
        self.p = p;
    }

    /// Update with `z = y/g0`, `H = [I 0]`, then normalisation of `x`.
    fn correct(&mut self, y: &Vector3<f64>) -> bool {
        let g0 = self.params.gravity_m_s2;
        let z = y / g0;
        let nu = z - self.down();
        let a_norm = g0 * nu.norm();
        let r = (self.params.r_acc2 + a_norm * self.params.r_a2) / (g0 * g0);
        let rm = Matrix3::identity() * r;
        let pxx: Matrix3<f64> = self.p.fixed_view::<3, 3>(0, 0).into_owned();
        let s = pxx + rm;
        let Some(s_inv) = s.try_inverse() else {
            return false;
        };
        let pht: M63 = self.p.fixed_view::<6, 3>(0, 0).into_owned();
        let k: M63 = pht * s_inv;
        let x_new = self.x + k * nu;
        let mut h = SMatrix::<f64, 3, 6>::zeros();
        h.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&Matrix3::identity());
        let ikh = M6::identity() - k * h;
        let p_new = ikh * self.p * ikh.transpose() + k * rm * k.transpose();
        // normalisation x ← x/|x| and its Jacobian (I − x̂x̂ᵀ)/|x|
        let xv = Vector3::new(x_new[0], x_new[1], x_new[2]);
        let len = xv.norm();
        if len.is_nan() || len <= 0.0 || !x_new.iter().all(|v| v.is_finite()) {
            return false;
        }
        let xh = xv / len;
        let jn = (Matrix3::identity() - xh * xh.transpose()) / len;
        let mut t = M6::identity();
        t.fixed_view_mut::<3, 3>(0, 0).copy_from(&jn);
        let mut p = t * p_new * t.transpose();
        p = (p + p.transpose()) * 0.5;
        for i in 0..6 {
            if p[(i, i)].is_nan() || p[(i, i)] < VAR_FLOOR {
                p[(i, i)] = VAR_FLOOR;
            }
        }
        if !p.iter().all(|v| v.is_finite()) {
            return false;
        }
        self.x = x_new;
        self.x.fixed_rows_mut::<3>(0).copy_from(&xh);
        self.p = p;
        true
    }
}

impl AttitudeFilter for DcmImu {
    fn name(&self) -> &str {
        &self.name
    }

    fn update(&mut self, s: &Sample) {
        let step = self.clock.advance(s);
        let y = -Vector3::from(s.acc_m_s2);
        match step {
            Step::Skip => return,
            Step::First => {
                if self.params.init_from_first_sample {
                    let n = y.norm();
                    if n > 0.0 {
                        self.x.fixed_rows_mut::<3>(0).copy_from(&(y / n));
                    }
                } else {
                    let _ = self.correct(&y);
                }
            }
            Step::Dt(h) => {
                let w = self.last_gyr;
                let saved = (self.x, self.p);
                self.predict(&w, h);
                if !self.correct(&y) {
                    // keep the prior, normalised
                    let d = self.down();
                    let n = d.norm();
                    if n > 0.0 && n.is_finite() {
                        self.x.fixed_rows_mut::<3>(0).copy_from(&(d / n));
                    } else {
                        (self.x, self.p) = saved;
                    }
                }
            }
        }
        self.last_gyr = Vector3::from(s.gyr_rad_s);
    }

    fn down_sensor(&self) -> [f64; 3] {
        [self.x[0], self.x[1], self.x[2]]
    }

    fn roll_pitch_yaw_rad(&self) -> [f64; 3] {
        let (r, p) = roll_pitch_of_down(&self.down_sensor());
        [wrap(r), p, f64::NAN]
    }

    fn gyro_bias_rad_s(&self) -> Option<[f64; 3]> {
        Some([self.x[3], self.x[4], self.x[5]])
    }
}
