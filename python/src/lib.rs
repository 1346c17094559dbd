//! `cascade_ahrs._native`: the Rust side of the Python package. The Python layer
//! (`python/cascade_ahrs/__init__.py`) wraps these in the documented API; every computation
//! is a call into `cascade-ahrs-pipeline`, the crate behind the command line.

use cascade_ahrs::{Estimator, GnssOutcome, Mode, Params, Real, State};
use cascade_ahrs_io::TruthRow;
use cascade_ahrs_pipeline::evaluate::{self, EvalOptions};
use cascade_ahrs_pipeline::logs::{self, Loaded, Source};
use cascade_ahrs_pipeline::params_file;
use cascade_ahrs_pipeline::replay::{self, GnssIn, ImuIn};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyDict, PyFloat, PyInt, PyString};
use pyo3::IntoPyObjectExt;
use std::path::PathBuf;

fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// anyhow errors with their chain, as the command line prints them on one line.
fn chain_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(format!("{e:#}"))
}

fn mode_of(s: &str) -> PyResult<Mode> {
    match s {
        "recommended" => Ok(Mode::Recommended),
        "paper" => Ok(Mode::Paper),
        other => Err(value_error(format!(
            "unknown mode `{other}`: expected recommended or paper"
        ))),
    }
}

/// A nominal period for the range checks that do not depend on it (the estimator checks
/// again with its own period).
const CHECK_DT_S: f64 = 0.01;

fn validate(p: &Params) -> PyResult<()> {
    p.coefficients::<f64>(CHECK_DT_S)
        .map(|_| ())
        .map_err(value_error)
}

fn toml_of(v: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    if v.is_instance_of::<PyBool>() {
        Ok(toml::Value::Boolean(v.extract()?))
    } else if v.is_instance_of::<PyInt>() {
        Ok(toml::Value::Integer(v.extract()?))
    } else if v.is_instance_of::<PyString>() {
        Ok(toml::Value::String(v.extract()?))
    } else if v.is_instance_of::<PyFloat>() || v.hasattr("__float__")? {
        Ok(toml::Value::Float(v.extract()?))
    } else {
        Err(value_error(format!(
            "expected a number, true/false or a string, found {}",
            v.get_type().name()?
        )))
    }
}

fn py_of(py: Python<'_>, v: &toml::Value) -> PyResult<Py<PyAny>> {
    match v {
        toml::Value::Boolean(b) => b.into_py_any(py),
        toml::Value::Integer(i) => i.into_py_any(py),
        toml::Value::Float(f) => f.into_py_any(py),
        toml::Value::String(s) => s.into_py_any(py),
        other => other.to_string().into_py_any(py),
    }
}

/// The estimator parameters (`cascade_ahrs.Params` wraps this).
#[pyclass(name = "_Params", module = "cascade_ahrs._native")]
#[derive(Debug)]
struct PyParams {
    p: Params,
    mode: Mode,
}

#[pymethods]
impl PyParams {
    #[new]
    fn new(mode: &str) -> PyResult<Self> {
        let mode = mode_of(mode)?;
        Ok(PyParams {
            p: Params::for_mode(mode),
            mode,
        })
    }

    /// Set one parameter (validated with every other one; unchanged on error).
    fn set(&mut self, key: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let mut p = self.p;
        params_file::set(&mut p, key, &toml_of(value)?).map_err(value_error)?;
        validate(&p)?;
        self.p = p;
        Ok(())
    }

    /// Set several parameters at once (validated together; unchanged on error).
    fn update(&mut self, values: &Bound<'_, PyDict>) -> PyResult<()> {
        let mut p = self.p;
        for (k, v) in values.iter() {
            let key: String = k.extract()?;
            params_file::set(&mut p, &key, &toml_of(&v)?).map_err(value_error)?;
        }
        validate(&p)?;
        self.p = p;
        Ok(())
    }

    fn get(&self, py: Python<'_>, key: &str) -> PyResult<Py<PyAny>> {
        match params_file::value(&self.p, key) {
            Some(v) => py_of(py, &v),
            None => Err(value_error(format!("unknown parameter `{key}`"))),
        }
    }

    fn mode(&self) -> &'static str {
        self.mode.name()
    }

    fn to_toml(&self) -> String {
        params_file::file_of(&self.p, self.mode)
    }

    fn copy(&self) -> Self {
        PyParams {
            p: self.p,
            mode: self.mode,
        }
    }

    fn equals(&self, other: PyRef<'_, PyParams>) -> bool {
        self.p == other.p
    }

    /// Read a parameter file onto the defaults of `mode` (the errors of `--params FILE`).
    #[staticmethod]
    fn from_toml(path: PathBuf, mode: &str) -> PyResult<Self> {
        let m = mode_of(mode)?;
        let p = params_file::read(&path, m).map_err(chain_error)?;
        validate(&p)?;
        Ok(PyParams { p, mode: m })
    }

    /// Parse parameter-file text onto the defaults of `mode`.
    #[staticmethod]
    fn from_toml_text(text: &str, mode: &str) -> PyResult<Self> {
        let m = mode_of(mode)?;
        let p = params_file::apply(text, "<params>", Params::for_mode(m)).map_err(chain_error)?;
        validate(&p)?;
        Ok(PyParams { p, mode: m })
    }

    /// `(key, documentation)` of every parameter, in the order of the parameter file.
    #[staticmethod]
    fn entries() -> Vec<(&'static str, &'static str)> {
        params_file::keys()
    }
}

#[derive(Debug)]
enum Est {
    F64(Box<Estimator<f64>>),
    F32(Box<Estimator<f32>>),
}

/// The saved state of an estimator ([`Estimator::state`]).
#[pyclass(name = "_State", module = "cascade_ahrs._native")]
#[derive(Debug, Clone)]
struct PyState {
    s: StateOf,
}

#[derive(Debug, Clone)]
enum StateOf {
    F64(Box<State<f64>>),
    F32(Box<State<f32>>),
}

// The serialised form of a `_State` (what its pickle holds), in this order:
// `STATE_TAG`, the format version (1 byte), the precision (1 byte: the size of the scalar,
// 8 = f64, 4 = f32), the layout check (4 bytes, little endian), then the core's `State<T>`
// in postcard (through the feature `serde` of `cascade-ahrs`). postcard is not self-describing:
// the bytes are only readable by a build whose `State` has the same fields in the same
// order, hence the version and the layout check.
const STATE_TAG: &[u8; 4] = b"CAST";
/// Bump on any change of `State<T>` or of a type inside it (the layout check below is a
/// second line that catches most such changes by itself, not all).
const STATE_FORMAT_VERSION: u8 = 8;
const STATE_HEADER_LEN: usize = STATE_TAG.len() + 1 + 1 + 4;

fn precision_name(size: u8) -> &'static str {
    match size {
        8 => "f64",
        4 => "f32",
        _ => "unknown",
    }
}

/// The scalars of a state that serialises (both precisions).
trait StateScalar: Real + serde::Serialize + serde::de::DeserializeOwned {}
impl StateScalar for f64 {}
impl StateScalar for f32 {}

/// The layout check: the length of the encoding of a fresh estimator's state with the
/// default parameters. A field added, removed or changed in size anywhere in `State<T>`
/// changes it (a change between integer types of the same value does not, nor does it
/// matter: postcard writes both as the same varint).
fn state_layout<T: StateScalar>() -> PyResult<u32> {
    let fresh = Estimator::<T>::new(Params::default(), CHECK_DT_S).map_err(value_error)?;
    let bytes = postcard::to_allocvec(&fresh.state()).map_err(value_error)?;
    u32::try_from(bytes.len()).map_err(value_error)
}

fn encode_state<T: StateScalar>(s: &State<T>) -> PyResult<Vec<u8>> {
    let mut out = Vec::with_capacity(STATE_HEADER_LEN + 8192);
    out.extend_from_slice(STATE_TAG);
    out.push(STATE_FORMAT_VERSION);
    out.push(core::mem::size_of::<T>() as u8);
    out.extend_from_slice(&state_layout::<T>()?.to_le_bytes());
    postcard::to_extend(s, out).map_err(value_error)
}

fn decode_state<T: StateScalar>(layout: u32, body: &[u8]) -> PyResult<Box<State<T>>> {
    let name = precision_name(core::mem::size_of::<T>() as u8);
    let want = state_layout::<T>()?;
    if layout != want {
        return Err(value_error(format!(
            "cannot restore this {name} estimator state: its layout ({layout}) is not this \
             build's {name} layout ({want}); it was saved by another version of cascade_ahrs, \
             or is corrupt"
        )));
    }
    let (s, rest) = postcard::take_from_bytes::<State<T>>(body).map_err(|e| {
        value_error(format!(
            "cannot restore this {name} estimator state: corrupt or truncated ({e})"
        ))
    })?;
    if !rest.is_empty() {
        return Err(value_error(format!(
            "cannot restore this {name} estimator state: corrupt ({} bytes after its end)",
            rest.len()
        )));
    }
    Ok(Box::new(s))
}

impl StateOf {
    fn to_bytes(&self) -> PyResult<Vec<u8>> {
        match self {
            StateOf::F64(s) => encode_state(&**s),
            StateOf::F32(s) => encode_state(&**s),
        }
    }

    fn from_bytes(b: &[u8]) -> PyResult<Self> {
        if b.len() < STATE_HEADER_LEN || &b[..STATE_TAG.len()] != STATE_TAG {
            return Err(value_error(
                "not a saved cascade_ahrs estimator state (the bytes lack its header)",
            ));
        }
        let (version, size) = (b[4], b[5]);
        if version != STATE_FORMAT_VERSION {
            return Err(value_error(format!(
                "cannot restore an estimator state of format version {version}: this \
                 cascade_ahrs reads version {STATE_FORMAT_VERSION} (save and restore with the \
                 same version)"
            )));
        }
        let layout = u32::from_le_bytes([b[6], b[7], b[8], b[9]]);
        let body = &b[STATE_HEADER_LEN..];
        match size {
            8 => Ok(StateOf::F64(decode_state(layout, body)?)),
            4 => Ok(StateOf::F32(decode_state(layout, body)?)),
            other => Err(value_error(format!(
                "not a saved cascade_ahrs estimator state (precision tag {other}, expected 8 \
                 for f64 or 4 for f32)"
            ))),
        }
    }

    fn precision(&self) -> &'static str {
        match self {
            StateOf::F64(_) => "f64",
            StateOf::F32(_) => "f32",
        }
    }
}

#[pymethods]
impl PyState {
    fn precision(&self) -> &'static str {
        self.s.precision()
    }

    /// The serialised form (header + postcard), what the pickle holds.
    fn to_bytes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        Ok(PyBytes::new(py, &self.s.to_bytes()?))
    }

    /// The state of [`PyState::to_bytes`]'s bytes; ValueError when they are not one (of this
    /// version).
    #[staticmethod]
    fn from_bytes(data: &[u8]) -> PyResult<Self> {
        Ok(PyState {
            s: StateOf::from_bytes(data)?,
        })
    }

    /// pickle: `_State.from_bytes(self.to_bytes())`.
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyBytes>,))> {
        let bytes = slf.borrow().s.to_bytes()?;
        Ok((
            slf.get_type().getattr("from_bytes")?,
            (PyBytes::new(slf.py(), &bytes),),
        ))
    }

    fn __copy__(&self) -> Self {
        self.clone()
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
        self.clone()
    }
}

/// One estimator (`cascade_ahrs.Estimator` wraps this).
#[pyclass(name = "_Estimator", module = "cascade_ahrs._native")]
#[derive(Debug)]
struct PyEstimator {
    e: Est,
}

fn outcome_name(o: GnssOutcome) -> String {
    match o {
        GnssOutcome::Used {
            initialised: true, ..
        } => "initialised".into(),
        GnssOutcome::Used { .. } => "used".into(),
        GnssOutcome::Rejected(r) => format!("rejected: {r:?}"),
    }
}

macro_rules! with_est {
    ($self:expr, $e:ident => $body:expr) => {
        match &$self.e {
            Est::F64($e) => $body,
            Est::F32($e) => $body,
        }
    };
}

fn f3<T: Real>(a: [T; 3]) -> [f64; 3] {
    a.map(|v| v.to_f64())
}

#[pymethods]
impl PyEstimator {
    #[new]
    fn new(params: PyRef<'_, PyParams>, dt: f64, precision: &str) -> PyResult<Self> {
        let e = match precision {
            "f64" => Est::F64(Box::new(Estimator::new(params.p, dt).map_err(value_error)?)),
            "f32" => Est::F32(Box::new(Estimator::new(params.p, dt).map_err(value_error)?)),
            other => {
                return Err(value_error(format!(
                    "unknown precision `{other}`: expected f64 or f32"
                )))
            }
        };
        Ok(PyEstimator { e })
    }

    fn update_imu(&mut self, t: f64, gyr: [f64; 3], acc: [f64; 3]) -> u32 {
        match &mut self.e {
            Est::F64(e) => e.update_imu(t, gyr, acc).bits(),
            Est::F32(e) => e
                .update_imu(t, gyr.map(f32::from_f64), acc.map(f32::from_f64))
                .bits(),
        }
    }

    fn update_gnss(&mut self, t: f64, vel_ned: [f64; 3]) -> String {
        outcome_name(match &mut self.e {
            Est::F64(e) => e.update_gnss(t, vel_ned),
            Est::F32(e) => e.update_gnss(t, vel_ned.map(f32::from_f64)),
        })
    }

    fn reset(&mut self) {
        match &mut self.e {
            Est::F64(e) => e.reset(),
            Est::F32(e) => e.reset(),
        }
    }

    fn precision(&self) -> &'static str {
        match self.e {
            Est::F64(_) => "f64",
            Est::F32(_) => "f32",
        }
    }

    fn roll_rad(&self) -> f64 {
        with_est!(self, e => e.roll_rad().to_f64())
    }
    fn pitch_rad(&self) -> f64 {
        with_est!(self, e => e.pitch_rad().to_f64())
    }
    fn yaw_rad(&self) -> f64 {
        with_est!(self, e => e.yaw_rad().to_f64())
    }
    fn roll_pitch_with_sigma_rad(&self) -> ((f64, f64), (f64, f64)) {
        with_est!(self, e => {
            let ((r, p), (sr, sp)) = e.roll_pitch_with_sigma_rad();
            ((r.to_f64(), p.to_f64()), (sr.to_f64(), sp.to_f64()))
        })
    }
    fn yaw_sigma_rad(&self) -> f64 {
        with_est!(self, e => e.yaw_sigma_rad().to_f64())
    }
    fn mount_yaw_rad(&self) -> (f64, f64) {
        with_est!(self, e => {
            let (m, s) = e.mount_yaw_rad();
            (m.to_f64(), s.to_f64())
        })
    }
    fn quaternion(&self) -> [f64; 4] {
        with_est!(self, e => e.quaternion().map(|v| v.to_f64()))
    }
    fn down_sensor(&self) -> [f64; 3] {
        with_est!(self, e => f3(e.down_sensor()))
    }
    fn gyro_bias_rad_s(&self) -> [f64; 3] {
        with_est!(self, e => f3(e.gyro_bias_rad_s()))
    }
    fn gyro_bias_sigma_rad_s(&self) -> [f64; 3] {
        with_est!(self, e => f3(e.gyro_bias_sigma_rad_s()))
    }
    fn external_accel_m_s2(&self) -> [f64; 3] {
        with_est!(self, e => f3(e.external_accel_m_s2()))
    }
    fn flags(&self) -> u32 {
        with_est!(self, e => e.flags().bits())
    }
    fn tilt_covariance(&self) -> [[f64; 3]; 3] {
        with_est!(self, e => e.tilt_covariance().map(f3))
    }
    fn gyro_bias_covariance(&self) -> [[f64; 3]; 3] {
        with_est!(self, e => e.gyro_bias_covariance().map(f3))
    }
    fn adaptive_noise_m2_s4(&self) -> f64 {
        with_est!(self, e => e.internals().adaptive_noise_m2_s4.to_f64())
    }
    fn counters(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let k = with_est!(self, e => *e.counters());
        let d = PyDict::new(py);
        d.set_item("imu_used", k.imu_used)?;
        d.set_item("skipped", k.skipped())?;
        d.set_item("skipped_non_finite", k.skipped_non_finite)?;
        d.set_item("skipped_zero_accel", k.skipped_zero_accel)?;
        d.set_item("skipped_non_increasing_time", k.skipped_non_increasing_time)?;
        d.set_item("gaps", k.gaps)?;
        d.set_item("gnss_used", k.gnss_used)?;
        d.set_item("gnss_rejected", k.gnss_rejected)?;
        d.set_item("bias_updates", k.bias_updates)?;
        d.set_item("bias_windows_skipped", k.bias_windows_skipped)?;
        d.set_item("bias_updates_gated", k.bias_updates_gated)?;
        d.set_item("rest_updates", k.rest_updates)?;
        d.set_item("saturated", k.saturated)?;
        d.set_item("tilt_reopened", k.tilt_reopened)?;
        d.set_item("accel_match_updates", k.accel_match_updates)?;
        d.set_item("heading_reinits", k.heading_reinits)?;
        d.set_item("motion_alignments", k.motion_alignments)?;
        d.into_py_any(py)
    }
    fn set_gyro_bias(&mut self, bias_rad_s: [f64; 3], sigma_rad_s: f64) {
        match &mut self.e {
            Est::F64(e) => e.set_gyro_bias(bias_rad_s, sigma_rad_s),
            Est::F32(e) => {
                e.set_gyro_bias(bias_rad_s.map(f32::from_f64), f32::from_f64(sigma_rad_s))
            }
        }
    }
    fn state(&self) -> PyState {
        PyState {
            s: match &self.e {
                Est::F64(e) => StateOf::F64(Box::new(e.state())),
                Est::F32(e) => StateOf::F32(Box::new(e.state())),
            },
        }
    }
    fn set_state(&mut self, s: PyRef<'_, PyState>) -> PyResult<()> {
        match (&mut self.e, s.s.clone()) {
            (Est::F64(e), StateOf::F64(s)) => e.set_state(*s),
            (Est::F32(e), StateOf::F32(s)) => e.set_state(*s),
            (e, s) => {
                let est = match e {
                    Est::F64(_) => "f64",
                    Est::F32(_) => "f32",
                };
                return Err(value_error(format!(
                    "this estimator state is {}, the estimator {est}: a state restores only \
                     into an estimator of its own precision",
                    s.precision()
                )));
            }
        }
        Ok(())
    }
}

/// The columns of the estimate CSV, and the quaternion.
#[derive(Debug, Default)]
struct Columns {
    cols: Vec<Vec<f64>>,
    flags: Vec<u32>,
    quat: Vec<f64>,
}

/// Column names of the estimate CSV except `flags` (the last).
fn est_columns() -> Vec<&'static str> {
    let names: Vec<&'static str> = cascade_ahrs_io::ESTIMATE_HEADER.split(',').collect();
    names[..names.len() - 1].to_vec()
}

/// [`Estimator::quaternion`] from the angles of the snapshot, with the platform's sine and
/// cosine (the core's are `libm`'s, for `no_std`, and cost as much as the estimator itself):
/// equal to it within an ulp or so.
fn quat_from_euler(roll: f64, pitch: f64, yaw: f64) -> [f64; 4] {
    let (sr, cr) = (roll * 0.5).sin_cos();
    let (sp, cp) = (pitch * 0.5).sin_cos();
    let (sy, cy) = (yaw * 0.5).sin_cos();
    let q = [
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ];
    if q[0] < 0.0 {
        q.map(|v| -v)
    } else {
        q
    }
}

fn batch<T: Real>(
    params: Params,
    dt: f64,
    imu: impl Iterator<Item = ImuIn>,
    gnss: impl Iterator<Item = GnssIn>,
    n: usize,
) -> Result<Columns, cascade_ahrs::ParamError> {
    let mut est = Estimator::<T>::new(params, dt)?;
    let ncols = est_columns().len();
    let mut c = Columns {
        cols: (0..ncols).map(|_| Vec::with_capacity(n)).collect(),
        flags: Vec::with_capacity(n),
        quat: Vec::with_capacity(4 * n),
    };
    replay::run(&mut est, imu, gnss, |t, e| {
        // the row `cascade-ahrs run` writes: the same snapshot and conversion to degrees
        let o = replay::snapshot(e, t);
        c.quat
            .extend(quat_from_euler(o.roll_rad, o.pitch_rad, o.yaw_rad));
        let r = o.to_row();
        let deg = |v: f64| v.to_degrees();
        let vals = [
            r.t_s,
            deg(r.rpy_rad[0]),
            deg(r.rpy_rad[1]),
            deg(r.rpy_rad[2]),
            deg(r.rpy_sigma_rad[0]),
            deg(r.rpy_sigma_rad[1]),
            deg(r.rpy_sigma_rad[2]),
            deg(r.bgyr_rad_s[0]),
            deg(r.bgyr_rad_s[1]),
            deg(r.bgyr_rad_s[2]),
            deg(r.bgyr_sigma_rad_s[0]),
            deg(r.bgyr_sigma_rad_s[1]),
            deg(r.bgyr_sigma_rad_s[2]),
            r.grav[0],
            r.grav[1],
            r.grav[2],
            r.acc_ext_m_s2[0],
            r.acc_ext_m_s2[1],
            r.acc_ext_m_s2[2],
            deg(r.mount_yaw_rad),
            deg(r.mount_yaw_sigma_rad),
        ];
        debug_assert_eq!(
            vals.len(),
            c.cols.len(),
            "one value per column of the header"
        );
        for (col, v) in c.cols.iter_mut().zip(vals) {
            col.push(v);
        }
        c.flags.push(r.flags);
    });
    Ok(c)
}

fn check_rows(name: &str, len: usize, n: usize) -> PyResult<()> {
    if len != n {
        return Err(value_error(format!(
            "{name} has {len} rows, expected {n} (one per time stamp)"
        )));
    }
    Ok(())
}

/// `run_batch`: the estimator over whole arrays (see the Python docstring).
#[pyfunction]
#[pyo3(signature = (t, gyr, acc, gnss_t, gnss_vel, params, dt, precision))]
#[allow(clippy::too_many_arguments)]
fn run_batch<'py>(
    py: Python<'py>,
    t: PyReadonlyArray1<'py, f64>,
    gyr: PyReadonlyArray2<'py, f64>,
    acc: PyReadonlyArray2<'py, f64>,
    gnss_t: Option<PyReadonlyArray1<'py, f64>>,
    gnss_vel: Option<PyReadonlyArray2<'py, f64>>,
    params: PyRef<'py, PyParams>,
    dt: Option<f64>,
    precision: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let t = t.as_slice()?;
    let n = t.len();
    for (name, a) in [("gyr", &gyr), ("acc", &acc)] {
        let shape = a.shape();
        if shape[1] != 3 {
            return Err(value_error(format!("{name} must be N x 3, got {shape:?}")));
        }
        check_rows(name, shape[0], n)?;
    }
    let gyr = gyr.as_slice()?;
    let acc = acc.as_slice()?;
    let (gt, gv): (&[f64], &[f64]) = match (&gnss_t, &gnss_vel) {
        (Some(a), Some(b)) => {
            let shape = b.shape();
            if shape[1] != 3 {
                return Err(value_error(format!(
                    "gnss_vel must be M x 3, got {shape:?}"
                )));
            }
            let gt = a.as_slice()?;
            check_rows("gnss_vel", shape[0], gt.len())?;
            (gt, b.as_slice()?)
        }
        (None, None) => (&[], &[]),
        _ => return Err(value_error("give both gnss_t and gnss_vel, or neither")),
    };
    let dt = match dt {
        Some(d) => d,
        None => logs::median_dt(t.iter().copied())
            .ok_or_else(|| value_error("fewer than two increasing timestamps"))?,
    };
    let p = params.p;
    let precision = precision.to_string();
    let res = py.detach(move || {
        let imu = (0..n).map(|i| ImuIn {
            t_s: t[i],
            gyr_rad_s: [gyr[3 * i], gyr[3 * i + 1], gyr[3 * i + 2]],
            acc_m_s2: [acc[3 * i], acc[3 * i + 1], acc[3 * i + 2]],
        });
        let gnss = (0..gt.len()).map(|i| GnssIn {
            t_s: gt[i],
            vel_ned_m_s: [gv[3 * i], gv[3 * i + 1], gv[3 * i + 2]],
        });
        match precision.as_str() {
            "f64" => batch::<f64>(p, dt, imu, gnss, n).map_err(|e| e.to_string()),
            "f32" => batch::<f32>(p, dt, imu, gnss, n).map_err(|e| e.to_string()),
            other => Err(format!("unknown precision `{other}`: expected f64 or f32")),
        }
    });
    let c = res.map_err(value_error)?;
    let d = PyDict::new(py);
    for (name, col) in est_columns().into_iter().zip(c.cols) {
        d.set_item(name, col.into_pyarray(py))?;
    }
    d.set_item("flags", c.flags.into_pyarray(py))?;
    let q = Array2::from_shape_vec((n, 4), c.quat).map_err(value_error)?;
    d.set_item("quat_wxyz", q.into_pyarray(py))?;
    Ok(d)
}

fn source(
    path: PathBuf,
    mount: Option<String>,
    format: Option<String>,
    gnss: Option<PathBuf>,
) -> PyResult<Source> {
    let format = format
        .map(|f| f.parse::<logs::LogFormat>())
        .transpose()
        .map_err(value_error)?;
    Ok(Source {
        recording: Some(path),
        mount,
        format,
        gnss,
        ..Source::default()
    })
}

fn rows3(v: impl Iterator<Item = [f64; 3]>, n: usize) -> PyResult<Array2<f64>> {
    let flat: Vec<f64> = v.flat_map(|a| a.into_iter()).collect();
    Array2::from_shape_vec((n, 3), flat).map_err(value_error)
}

/// `read_recording`: a recording folder or log file as arrays (see the Python docstring).
#[pyfunction]
#[pyo3(signature = (path, mount=None, format=None, gnss=None))]
fn read_recording<'py>(
    py: Python<'py>,
    path: PathBuf,
    mount: Option<String>,
    format: Option<String>,
    gnss: Option<PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    let src = source(path, mount, format, gnss)?;
    let l = py.detach(|| logs::load(&src)).map_err(chain_error)?;
    let d = PyDict::new(py);
    let n = l.imu.len();
    d.set_item("name", &l.name)?;
    d.set_item("dt", l.nominal_dt_s)?;
    d.set_item("frd", l.frd_like)?;
    d.set_item(
        "t",
        l.imu
            .iter()
            .map(|s| s.t_s)
            .collect::<Vec<_>>()
            .into_pyarray(py),
    )?;
    d.set_item(
        "gyr",
        rows3(l.imu.iter().map(|s| s.gyr_rad_s), n)?.into_pyarray(py),
    )?;
    d.set_item(
        "acc",
        rows3(l.imu.iter().map(|s| s.acc_m_s2), n)?.into_pyarray(py),
    )?;
    if !l.gnss.is_empty() {
        let m = l.gnss.len();
        d.set_item(
            "gnss_t",
            l.gnss
                .iter()
                .map(|g| g.t_s)
                .collect::<Vec<_>>()
                .into_pyarray(py),
        )?;
        d.set_item(
            "gnss_vel",
            rows3(l.gnss.iter().map(|g| g.vel_ned_m_s), m)?.into_pyarray(py),
        )?;
    }
    if let Some(truth) = &l.truth {
        let m = truth.len();
        d.set_item(
            "truth_t",
            truth
                .iter()
                .map(|r| r.t_s)
                .collect::<Vec<_>>()
                .into_pyarray(py),
        )?;
        let q: Vec<f64> = truth
            .iter()
            .flat_map(|r| r.q_wxyz.unwrap_or([f64::NAN; 4]))
            .collect();
        d.set_item(
            "truth_q",
            Array2::from_shape_vec((m, 4), q)
                .map_err(value_error)?
                .into_pyarray(py),
        )?;
        if truth.iter().any(|r| r.bgyr_rad_s.is_some()) {
            d.set_item(
                "truth_bgyr",
                rows3(
                    truth.iter().map(|r| r.bgyr_rad_s.unwrap_or([f64::NAN; 3])),
                    m,
                )?
                .into_pyarray(py),
            )?;
        }
    }
    if let Some(r) = &l.reference {
        d.set_item("reference", r)?;
    }
    Ok(d)
}

/// `evaluate` of files: the records of `eval --json` as JSON text (a list, in order).
#[pyfunction]
#[pyo3(signature = (paths, params, mount=None, est=None))]
fn evaluate_paths(
    py: Python<'_>,
    paths: Vec<PathBuf>,
    params: PyRef<'_, PyParams>,
    mount: Option<String>,
    est: Option<PathBuf>,
) -> PyResult<String> {
    let p = params.p;
    let opts = EvalOptions {
        recordings: paths,
        est,
        mount,
        ..EvalOptions::default()
    };
    py.detach(|| -> anyhow::Result<String> {
        let dirs = evaluate::expand_recordings(&opts.recordings)?;
        if opts.est.is_some() && dirs.len() != 1 {
            anyhow::bail!("--est gives the estimate of one recording: name exactly one recording");
        }
        let scored = evaluate::eval_many(&opts, &dirs, p, false, |_| Ok(()), |_| {})?;
        let js: Vec<&serde_json::Value> = scored.iter().map(|s| &s.json).collect();
        Ok(serde_json::to_string(&js)?)
    })
    .map_err(chain_error)
}

/// `evaluate` of arrays (a dict like `read_recording`'s): the record as JSON text.
#[pyfunction]
#[pyo3(signature = (name, t, gyr, acc, gnss_t, gnss_vel, truth_t, truth_q, truth_bgyr, dt, frd, params))]
#[allow(clippy::too_many_arguments)]
fn evaluate_arrays<'py>(
    py: Python<'py>,
    name: String,
    t: PyReadonlyArray1<'py, f64>,
    gyr: PyReadonlyArray2<'py, f64>,
    acc: PyReadonlyArray2<'py, f64>,
    gnss_t: Option<PyReadonlyArray1<'py, f64>>,
    gnss_vel: Option<PyReadonlyArray2<'py, f64>>,
    truth_t: PyReadonlyArray1<'py, f64>,
    truth_q: PyReadonlyArray2<'py, f64>,
    truth_bgyr: Option<PyReadonlyArray2<'py, f64>>,
    dt: Option<f64>,
    frd: bool,
    params: PyRef<'py, PyParams>,
) -> PyResult<String> {
    let t = t.as_slice()?;
    let n = t.len();
    check_rows("gyr", gyr.shape()[0], n)?;
    check_rows("acc", acc.shape()[0], n)?;
    let (gyr, acc) = (gyr.as_slice()?, acc.as_slice()?);
    let imu: Vec<ImuIn> = (0..n)
        .map(|i| ImuIn {
            t_s: t[i],
            gyr_rad_s: [gyr[3 * i], gyr[3 * i + 1], gyr[3 * i + 2]],
            acc_m_s2: [acc[3 * i], acc[3 * i + 1], acc[3 * i + 2]],
        })
        .collect();
    let gnss: Vec<GnssIn> = match (&gnss_t, &gnss_vel) {
        (Some(a), Some(b)) => {
            let (a, b) = (a.as_slice()?, b.as_slice()?);
            check_rows("gnss_vel", b.len() / 3, a.len())?;
            (0..a.len())
                .map(|i| GnssIn {
                    t_s: a[i],
                    vel_ned_m_s: [b[3 * i], b[3 * i + 1], b[3 * i + 2]],
                })
                .collect()
        }
        _ => Vec::new(),
    };
    let tt = truth_t.as_slice()?;
    check_rows("truth_q", truth_q.shape()[0], tt.len())?;
    let q = truth_q.as_slice()?;
    let b = truth_bgyr.as_ref().map(|b| b.as_slice()).transpose()?;
    if let Some(b) = b {
        check_rows("truth_bgyr", b.len() / 3, tt.len())?;
    }
    let truth: Vec<TruthRow> = (0..tt.len())
        .map(|i| {
            let qi = [q[4 * i], q[4 * i + 1], q[4 * i + 2], q[4 * i + 3]];
            TruthRow {
                t_s: tt[i],
                q_wxyz: qi.iter().all(|v| v.is_finite()).then_some(qi),
                euler_deg: None,
                movement: None,
                bgyr_rad_s: b
                    .map(|b| [b[3 * i], b[3 * i + 1], b[3 * i + 2]])
                    .filter(|v| v.iter().all(|x| x.is_finite())),
                earth_rate_rad_s: None,
            }
        })
        .collect();
    let nominal_dt_s = match dt {
        Some(d) => d,
        None => logs::median_dt(t.iter().copied())
            .ok_or_else(|| value_error("fewer than two increasing timestamps"))?,
    };
    let loaded = Loaded {
        name,
        imu,
        gnss,
        truth: Some(truth),
        nominal_dt_s,
        reports: Vec::new(),
        frd_like: frd,
        mount: cascade_ahrs_io::Mount::identity(),
        fault: None,
        true_mount_yaw_rad: None,
        reference: None,
        matching: Default::default(),
        notes: Vec::new(),
    };
    let p = params.p;
    py.detach(move || -> anyhow::Result<String> {
        let ev = evaluate::eval_loaded(loaded, None, p, false)?;
        let rec = evaluate::eval_record(&ev.loaded.name, &ev.metrics, &ev.samples, ev.consistency);
        Ok(serde_json::to_string(&evaluate::record_json(
            &ev.loaded, &rec,
        )?)?)
    })
    .map_err(chain_error)
}

/// The recordings a list of paths stands for, as `eval` expands them (a folder holding
/// recordings stands for each of them; log files as they are).
#[pyfunction]
fn find_recordings(paths: Vec<PathBuf>) -> PyResult<Vec<String>> {
    Ok(evaluate::expand_recordings(&paths)
        .map_err(chain_error)?
        .into_iter()
        .map(|p| p.display().to_string())
        .collect())
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyParams>()?;
    m.add_class::<PyEstimator>()?;
    m.add_class::<PyState>()?;
    m.add_function(wrap_pyfunction!(run_batch, m)?)?;
    m.add_function(wrap_pyfunction!(read_recording, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate_paths, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate_arrays, m)?)?;
    m.add_function(wrap_pyfunction!(find_recordings, m)?)?;
    m.add("ESTIMATE_HEADER", cascade_ahrs_io::ESTIMATE_HEADER)?;
    Ok(())
}
