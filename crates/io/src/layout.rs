//! Reading a user's own CSV log through a TOML log description ([`LogLayout`]).
//!
//! The layout tells where the time, gyro, accelerometer (and optionally magnetometer and GNSS
//! velocity) columns are, in which units and sign, and how the sensor is mounted. Reading a log
//! gives the same [`ImuRow`] / [`GnssRow`] types as a recording, in SI units and in the **FRD
//! body frame** (`v_body = M v_sensor`, `M` from `[mount]`), with the accelerometer as
//! **specific force** (level at rest: `[0, 0, -g]`).
//!
//! See [`LogLayout::example_toml`] for a fully commented example of every key.

use std::fmt;
use std::io::Read;
use std::path::{Path, PathBuf};

use serde::de::{self, Deserializer, Visitor};
use serde::Deserialize;

use crate::error::{IoError, Result};
use crate::recording::TaggedRows;
use crate::rows::{GnssRow, ImuRow};
use crate::table::{find_col, Engine, Format, Parsed, RowParser, Table};
use crate::time::{ReadOptions, ReadReport, TimeFault};

/// Standard gravity \[m/s²\], the default value of one `g`.
pub const STANDARD_GRAVITY_M_S2: f64 = 9.80665;

const EXAMPLE_TOML: &str = r##"# cascade-ahrs log layout: how to read a user's CSV log.
# Every key is shown; the commented-out ones are alternatives. Unknown keys are errors.

# Field separator: one ASCII character, or one of "comma", "semicolon", "tab", "space", "pipe".
# Default ",".
delimiter = ","
# Whether the first row (after `skip_lines` and comment lines) holds column names. Default true.
# Columns may be given by name only when this is true; 0-based indices always work.
header = true
# Lines starting with this one character are ignored (optional, default: none).
comment = "#"
# Number of lines to skip before the header / first row, e.g. a logger's preamble. Default 0.
skip_lines = 0

[time]
# The time column: a header name ("timestamp") or a 0-based index (0).
column = "timestamp"
# Unit of the time column: "s", "ms", "us" or "ns". Default "s".
unit = "ms"
# Added after the unit conversion: t_s = value * unit + offset_s. Default 0.
offset_s = 0.0

[gyro]
# x, y, z columns in the sensor frame (names or 0-based indices).
columns = ["gx", "gy", "gz"]
# "rad/s" (default) or "deg/s".
unit = "deg/s"

[accel]
# x, y, z columns in the sensor frame.
columns = ["ax", "ay", "az"]
# "m/s^2" (default) or "g".
unit = "g"
# "specific_force" (default): an axis pointing up reads +1 g (standard accelerometer output).
# "gravity": the driver reports the gravity vector (+1 g on the axis pointing down); the values
# are negated on reading.
sign = "specific_force"
# Value of one g in m/s^2, used when unit = "g". Default 9.80665.
g_m_s2 = 9.80665

# Optional magnetometer: columns and a scale factor to the unit you want (default 1.0).
[mag]
columns = ["mx", "my", "mz"]
scale = 1.0

# Sensor-to-body mount rotation, applied to gyro, accelerometer and magnetometer so that the
# output is in the FRD body frame (x forward, y right, z down): v_body = M v_sensor.
# Give exactly one of `preset`, `rpy_deg`, `matrix`. Default: identity (the sensor is FRD).
[mount]
# "identity", "z_up_to_frd" (= "flu_to_frd": rotation by 180 deg about x; for sensors with
# z up, x forward), "rfu_to_frd" (x right, y forward, z up).
preset = "z_up_to_frd"
# Or ZYX Euler angles of the sensor axes relative to the body, in degrees:
# M = Rz(yaw) Ry(pitch) Rx(roll).
# rpy_deg = [180.0, 0.0, 0.0]
# Or the matrix itself, row-major (must be a rotation: orthonormal, determinant +1).
# matrix = [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]]

# Optional GNSS velocity.
[gnss]
# north, east, down (or east, north, up with frame = "enu") velocity columns [m/s].
columns = ["vn", "ve", "vd"]
# "ned" (default) or "enu".
frame = "ned"
# In the same file (no `file` key), a GNSS sample is taken from every row whose three velocity
# fields are all filled; rows with all three empty carry none.
# For a separate file, name it; a relative path is relative to the folder of the IMU log.
# The keys below apply only to a separate file and default to the IMU log's settings.
# file = "gps.csv"
# delimiter = ","
# header = true
# comment = "#"
# skip_lines = 0
# [gnss.time]
# column = "t"
# unit = "s"
# offset_s = 0.0
"##;

// ---------------------------------------------------------------------------------------------
// Small value types

/// A column reference: a header name or a 0-based index.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ColumnRef {
    /// The column with this (trimmed) header name; requires `header = true`.
    Name(String),
    /// The column at this 0-based index.
    Index(usize),
}

impl fmt::Display for ColumnRef {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ColumnRef::Name(n) => write!(f, "\"{n}\""),
            ColumnRef::Index(i) => write!(f, "{i}"),
        }
    }
}

impl<'de> Deserialize<'de> for ColumnRef {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = ColumnRef;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a column name (string) or a 0-based column index (integer)")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> std::result::Result<ColumnRef, E> {
                let t = v.trim();
                if t.is_empty() {
                    return Err(E::custom("a column name must not be empty"));
                }
                Ok(ColumnRef::Name(t.to_string()))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> std::result::Result<ColumnRef, E> {
                usize::try_from(v)
                    .map(ColumnRef::Index)
                    .map_err(|_| E::custom(format!("a column index must be >= 0, found {v}")))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> std::result::Result<ColumnRef, E> {
                usize::try_from(v)
                    .map(ColumnRef::Index)
                    .map_err(|_| E::custom(format!("column index {v} is too large")))
            }
        }
        d.deserialize_any(V)
    }
}

/// A one-byte field separator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(try_from = "String")]
pub struct Delimiter(pub u8);

impl Default for Delimiter {
    fn default() -> Self {
        Delimiter(b',')
    }
}

impl TryFrom<String> for Delimiter {
    type Error = String;
    fn try_from(s: String) -> std::result::Result<Self, String> {
        let b = match s.as_str() {
            "comma" => b',',
            "semicolon" => b';',
            "tab" => b'\t',
            "space" => b' ',
            "pipe" => b'|',
            _ => single_ascii(&s, "delimiter")?,
        };
        if matches!(b, b'"' | b'\n' | b'\r') {
            return Err(format!("delimiter cannot be {s:?}"));
        }
        Ok(Delimiter(b))
    }
}

/// A one-byte comment prefix.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(try_from = "String")]
pub struct CommentChar(pub u8);

impl TryFrom<String> for CommentChar {
    type Error = String;
    fn try_from(s: String) -> std::result::Result<Self, String> {
        single_ascii(&s, "comment").map(CommentChar)
    }
}

fn single_ascii(s: &str, what: &str) -> std::result::Result<u8, String> {
    match s.as_bytes() {
        [b] if b.is_ascii() => Ok(*b),
        _ => Err(format!(
            "{what} must be a single ASCII character (or a name), found {s:?}"
        )),
    }
}

/// Unit of the time column.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TimeUnit {
    /// Seconds.
    #[default]
    S,
    /// Milliseconds.
    Ms,
    /// Microseconds.
    Us,
    /// Nanoseconds.
    Ns,
}

impl TimeUnit {
    /// Seconds per unit.
    pub fn seconds(self) -> f64 {
        match self {
            TimeUnit::S => 1.0,
            TimeUnit::Ms => 1e-3,
            TimeUnit::Us => 1e-6,
            TimeUnit::Ns => 1e-9,
        }
    }
}

/// Unit of the gyro columns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
pub enum GyroUnit {
    /// rad/s.
    #[default]
    #[serde(rename = "rad/s")]
    RadPerS,
    /// deg/s.
    #[serde(rename = "deg/s")]
    DegPerS,
}

/// Unit of the accelerometer columns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
pub enum AccelUnit {
    /// m/s².
    #[default]
    #[serde(rename = "m/s^2", alias = "m/s2")]
    MPerS2,
    /// Multiples of `g_m_s2`.
    #[serde(rename = "g")]
    G,
}

/// Sign convention of the accelerometer columns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AccelSign {
    /// Specific force (standard): an axis pointing up reads +1 g.
    #[default]
    SpecificForce,
    /// Gravity vector: an axis pointing down reads +1 g; negated on reading.
    Gravity,
}

/// Frame of the GNSS velocity columns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum VelFrame {
    /// Columns are north, east, down.
    #[default]
    Ned,
    /// Columns are east, north, up.
    Enu,
}

// ---------------------------------------------------------------------------------------------
// Mount rotation

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MountToml {
    preset: Option<String>,
    rpy_deg: Option<[f64; 3]>,
    matrix: Option<[[f64; 3]; 3]>,
}

/// The sensor-to-body rotation `M`: `v_body = M v_sensor` (row-major matrix).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(try_from = "MountToml")]
pub struct Mount {
    /// `M`, row-major.
    pub matrix: [[f64; 3]; 3],
}

impl Default for Mount {
    fn default() -> Self {
        Mount::identity()
    }
}

impl TryFrom<MountToml> for Mount {
    type Error = String;
    fn try_from(m: MountToml) -> std::result::Result<Self, String> {
        match (m.preset, m.rpy_deg, m.matrix) {
            (None, None, None) => Ok(Mount::identity()),
            (Some(p), None, None) => Mount::preset(&p).ok_or_else(|| {
                format!(
                    "unknown mount preset {p:?}, expected one of: identity, z_up_to_frd, flu_to_frd, rfu_to_frd"
                )
            }),
            (None, Some([r, p, y]), None) => {
                if [r, p, y].iter().all(|v| v.is_finite()) {
                    Ok(Mount::from_rpy_deg(r, p, y))
                } else {
                    Err("rpy_deg must hold finite numbers".into())
                }
            }
            (None, None, Some(mat)) => Mount::from_matrix(mat),
            _ => Err("give only one of `preset`, `rpy_deg`, `matrix` in [mount]".into()),
        }
    }
}

impl Mount {
    /// No rotation: the sensor axes are FRD.
    pub fn identity() -> Mount {
        Mount {
            matrix: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        }
    }

    /// A named preset: `identity`, `z_up_to_frd` / `flu_to_frd` (180° about x),
    /// `rfu_to_frd` (sensor x right, y forward, z up).
    pub fn preset(name: &str) -> Option<Mount> {
        let matrix = match name {
            "identity" | "frd" => [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            "z_up_to_frd" | "flu_to_frd" => [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]],
            "rfu_to_frd" => [[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]],
            _ => return None,
        };
        Some(Mount { matrix })
    }

    /// From ZYX Euler angles of the sensor axes relative to the body \[deg\]:
    /// `M = Rz(yaw) Ry(pitch) Rx(roll)`.
    pub fn from_rpy_deg(roll_deg: f64, pitch_deg: f64, yaw_deg: f64) -> Mount {
        let (sr, cr) = roll_deg.to_radians().sin_cos();
        let (sp, cp) = pitch_deg.to_radians().sin_cos();
        let (sy, cy) = yaw_deg.to_radians().sin_cos();
        // Snap values within 1e-15 of 0 or ±1 so that 180° gives an exact sign flip.
        let snap = |v: f64| {
            if v.abs() < 1e-15 {
                0.0
            } else if (v.abs() - 1.0).abs() < 1e-15 {
                v.signum()
            } else {
                v
            }
        };
        let m = [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ];
        Mount {
            matrix: m.map(|row| row.map(snap)),
        }
    }

    /// From a row-major matrix, which must be a rotation (orthonormal within 1e-3 per element
    /// of `M Mᵀ - I`, determinant +1).
    pub fn from_matrix(m: [[f64; 3]; 3]) -> std::result::Result<Mount, String> {
        if m.iter().flatten().any(|v| !v.is_finite()) {
            return Err("mount matrix must hold finite numbers".into());
        }
        for i in 0..3 {
            for j in 0..3 {
                let dot: f64 = (0..3).map(|k| m[i][k] * m[j][k]).sum();
                let want = if i == j { 1.0 } else { 0.0 };
                if (dot - want).abs() > 1e-3 {
                    return Err(format!(
                        "mount matrix is not orthonormal (row {i} · row {j} = {dot:.6}, expected {want})"
                    ));
                }
            }
        }
        let det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
        if det < 0.0 {
            return Err(format!(
                "mount matrix has determinant {det:.6}: a reflection, not a rotation (check the sign of one axis)"
            ));
        }
        Ok(Mount { matrix: m })
    }

    /// `M v`.
    #[inline]
    pub fn apply(&self, v: [f64; 3]) -> [f64; 3] {
        let m = &self.matrix;
        [
            m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
            m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
            m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2],
        ]
    }
}

// ---------------------------------------------------------------------------------------------
// Layout tables

fn default_true() -> bool {
    true
}
fn default_g() -> f64 {
    STANDARD_GRAVITY_M_S2
}
fn default_one() -> f64 {
    1.0
}

/// `[time]`: the time column.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeSpec {
    /// The column (name or 0-based index).
    pub column: ColumnRef,
    /// Its unit (default seconds).
    #[serde(default)]
    pub unit: TimeUnit,
    /// Offset added after unit conversion \[s\] (default 0).
    #[serde(default)]
    pub offset_s: f64,
}

/// `[gyro]`: the gyro columns.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GyroSpec {
    /// x, y, z in the sensor frame.
    pub columns: [ColumnRef; 3],
    /// Unit (default rad/s).
    #[serde(default)]
    pub unit: GyroUnit,
}

/// `[accel]`: the accelerometer columns.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AccelSpec {
    /// x, y, z in the sensor frame.
    pub columns: [ColumnRef; 3],
    /// Unit (default m/s²).
    #[serde(default)]
    pub unit: AccelUnit,
    /// Sign convention (default specific force).
    #[serde(default)]
    pub sign: AccelSign,
    /// m/s² per g for `unit = "g"` (default 9.80665).
    #[serde(default = "default_g")]
    pub g_m_s2: f64,
}

/// `[mag]`: optional magnetometer columns.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MagSpec {
    /// x, y, z in the sensor frame.
    pub columns: [ColumnRef; 3],
    /// Factor applied to the values (default 1).
    #[serde(default = "default_one")]
    pub scale: f64,
}

/// `[gnss]`: optional GNSS velocity, in the IMU log or in a separate file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GnssSpec {
    /// Velocity columns: north, east, down (or east, north, up for `frame = "enu"`) \[m/s\].
    pub columns: [ColumnRef; 3],
    /// Frame of the columns (default NED).
    #[serde(default)]
    pub frame: VelFrame,
    /// A separate GNSS file (relative paths are relative to the IMU log's folder); `None`: the
    /// columns are in the IMU log.
    #[serde(default)]
    pub file: Option<PathBuf>,
    /// Time column of the separate file (default: the IMU log's `[time]`).
    #[serde(default)]
    pub time: Option<TimeSpec>,
    /// Delimiter of the separate file (default: the IMU log's).
    #[serde(default)]
    pub delimiter: Option<Delimiter>,
    /// Header flag of the separate file (default: the IMU log's).
    #[serde(default)]
    pub header: Option<bool>,
    /// Comment character of the separate file (default: the IMU log's).
    #[serde(default)]
    pub comment: Option<CommentChar>,
    /// Lines to skip in the separate file (default: the IMU log's).
    #[serde(default)]
    pub skip_lines: Option<usize>,
}

/// A TOML description of a user's CSV log. See the module docs and
/// [`LogLayout::example_toml`] for every key.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LogLayout {
    /// Field separator (default `,`).
    #[serde(default)]
    pub delimiter: Delimiter,
    /// Whether the first row holds column names (default `true`).
    #[serde(default = "default_true")]
    pub header: bool,
    /// Comment character (default none).
    #[serde(default)]
    pub comment: Option<CommentChar>,
    /// Lines skipped before the header / first row (default 0).
    #[serde(default)]
    pub skip_lines: usize,
    /// `[time]`.
    pub time: TimeSpec,
    /// `[gyro]`.
    pub gyro: GyroSpec,
    /// `[accel]`.
    pub accel: AccelSpec,
    /// `[mag]` (optional).
    #[serde(default)]
    pub mag: Option<MagSpec>,
    /// `[mount]` (default identity).
    #[serde(default)]
    pub mount: Mount,
    /// `[gnss]` (optional).
    #[serde(default)]
    pub gnss: Option<GnssSpec>,
}

/// A user log read into memory, see [`LogLayout::read_all`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct UserLog {
    /// IMU rows (SI, FRD body frame).
    pub imu: Vec<ImuRow>,
    /// GNSS rows (NED velocity), empty without `[gnss]`.
    pub gnss: Vec<GnssRow>,
    /// Report of the IMU log.
    pub imu_report: ReadReport,
    /// Report of the GNSS data, if any.
    pub gnss_report: Option<ReadReport>,
}

/// 1-based line and character column of byte offset `pos` in `text`.
fn line_col(text: &str, pos: usize) -> (u64, u64) {
    let pos = pos.min(text.len());
    let before = text.as_bytes().get(..pos).unwrap_or(&[]);
    let line = before.iter().filter(|&&b| b == b'\n').count() as u64 + 1;
    let start = before
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(0, |i| i + 1);
    let seg = before.get(start..).unwrap_or(&[]);
    let col = String::from_utf8_lossy(seg).chars().count() as u64 + 1;
    (line, col)
}

/// Position of the first line of `text` that assigns `key` (after `[table]` when given).
fn locate_key(text: &str, table: Option<&str>, key: &str) -> (u64, u64) {
    let mut in_table = table.is_none();
    for (i, l) in text.lines().enumerate() {
        let t = l.trim_start();
        if t.starts_with('[') {
            let name = t
                .trim_start_matches('[')
                .split(']')
                .next()
                .unwrap_or("")
                .trim();
            in_table = match table {
                None => true,
                Some(want) => name == want,
            };
            continue;
        }
        if in_table {
            if let Some(rest) = t.strip_prefix(key) {
                if rest.trim_start().starts_with('=') {
                    let col = (l.len() - t.len()) as u64 + 1;
                    return (i as u64 + 1, col);
                }
            }
        }
    }
    (1, 1)
}

/// Position of the first occurrence of `needle` in `text`.
fn locate_text(text: &str, needle: &str) -> (u64, u64) {
    text.find(needle).map_or((1, 1), |p| line_col(text, p))
}

impl LogLayout {
    /// A fully commented example layout (every key, with defaults and alternatives).
    pub fn example_toml() -> &'static str {
        EXAMPLE_TOML
    }

    /// Read and parse a layout file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<LogLayout> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| IoError::Open {
            path: path.to_path_buf(),
            source,
        })?;
        LogLayout::from_toml_str(&text, path)
    }

    /// Parse layout text; `name` is used in messages.
    pub fn from_toml_str(text: &str, name: impl Into<PathBuf>) -> Result<LogLayout> {
        let path = name.into();
        let layout: LogLayout = toml::from_str(text).map_err(|e| {
            let (line, col) = e.span().map_or((1, 1), |s| line_col(text, s.start));
            IoError::Layout {
                path: path.clone(),
                line,
                col,
                message: e.message().trim().to_string(),
            }
        })?;
        layout.validate(text, &path)?;
        Ok(layout)
    }

    fn validate(&self, text: &str, path: &Path) -> Result<()> {
        let err = |(line, col): (u64, u64), message: String| IoError::Layout {
            path: path.to_path_buf(),
            line,
            col,
            message,
        };
        let finite = |v: f64, table: &str, key: &str, positive: bool| -> Result<()> {
            if !v.is_finite() || (positive && v <= 0.0) {
                let what = if positive {
                    "a positive number"
                } else {
                    "a finite number"
                };
                return Err(err(
                    locate_key(text, Some(table), key),
                    format!("[{table}] {key} must be {what}, found {v}"),
                ));
            }
            Ok(())
        };
        finite(self.time.offset_s, "time", "offset_s", false)?;
        finite(self.accel.g_m_s2, "accel", "g_m_s2", true)?;
        if let Some(m) = &self.mag {
            finite(m.scale, "mag", "scale", false)?;
        }
        // Column names need a header.
        let mut main: Vec<(&str, &ColumnRef)> = vec![("time", &self.time.column)];
        main.extend(self.gyro.columns.iter().map(|c| ("gyro", c)));
        main.extend(self.accel.columns.iter().map(|c| ("accel", c)));
        if let Some(m) = &self.mag {
            main.extend(m.columns.iter().map(|c| ("mag", c)));
        }
        let mut gnss_cols: Vec<(&str, &ColumnRef)> = Vec::new();
        if let Some(g) = &self.gnss {
            let cols = g.columns.iter().map(|c| ("gnss", c));
            if g.file.is_some() {
                gnss_cols.extend(cols);
                if let Some(t) = &g.time {
                    gnss_cols.push(("gnss.time", &t.column));
                    finite(t.offset_s, "gnss.time", "offset_s", false)?;
                }
            } else {
                main.extend(cols);
                let extra = [
                    ("time", g.time.is_some()),
                    ("delimiter", g.delimiter.is_some()),
                    ("header", g.header.is_some()),
                    ("comment", g.comment.is_some()),
                    ("skip_lines", g.skip_lines.is_some()),
                ];
                if let Some((key, _)) = extra.iter().find(|(_, set)| *set) {
                    let pos = if *key == "time" {
                        locate_text(text, "[gnss.time]")
                    } else {
                        locate_key(text, Some("gnss"), key)
                    };
                    return Err(err(
                        pos,
                        format!(
                            "[gnss] {key} applies only to a separate GNSS file: set `file` too"
                        ),
                    ));
                }
            }
        }
        let gnss_header = self
            .gnss
            .as_ref()
            .and_then(|g| g.header)
            .unwrap_or(self.header);
        for (header, cols) in [(self.header, &main), (gnss_header, &gnss_cols)] {
            if header {
                continue;
            }
            if let Some((table, ColumnRef::Name(n))) =
                cols.iter().find(|(_, c)| matches!(c, ColumnRef::Name(_)))
            {
                return Err(err(
                    locate_text(text, &format!("\"{n}\"")),
                    format!(
                        "[{table}] column \"{n}\" is given by name but the file has no header (header = false): use a 0-based index"
                    ),
                ));
            }
        }
        Ok(())
    }

    fn format(&self) -> Format {
        Format {
            delimiter: self.delimiter.0,
            comment: self.comment.map(|c| c.0),
            skip_lines: self.skip_lines,
        }
    }

    // ----- IMU

    /// Stream the IMU rows of a log file (plain or gzip), default options.
    pub fn imu_reader(&self, log: impl AsRef<Path>) -> Result<LayoutImuReader> {
        self.imu_reader_with(log, &ReadOptions::default())
    }

    /// Stream the IMU rows of a log file with options.
    pub fn imu_reader_with(
        &self,
        log: impl AsRef<Path>,
        opts: &ReadOptions,
    ) -> Result<LayoutImuReader> {
        let table = Table::open(log.as_ref(), self.format())?;
        self.imu_from_table(table, opts)
    }

    /// Stream the IMU rows of plain CSV text from any reader; `name` is used in messages.
    pub fn imu_from_reader<R: Read + Send + 'static>(
        &self,
        reader: R,
        name: impl Into<PathBuf>,
        opts: &ReadOptions,
    ) -> Result<LayoutImuReader> {
        let table = Table::new(Box::new(reader), name.into(), false, self.format())?;
        self.imu_from_table(table, opts)
    }

    fn imu_from_table(&self, mut table: Table, opts: &ReadOptions) -> Result<LayoutImuReader> {
        let names = open_columns(&mut table, self.header)?;
        let n = names.as_deref();
        let r = |tb: &mut Table, c: &ColumnRef, role: &str| resolve(tb, n, c, role);
        let t = r(&mut table, &self.time.column, "time")?;
        let g = &self.gyro.columns;
        let gyr = [
            r(&mut table, &g[0], "gyro x")?,
            r(&mut table, &g[1], "gyro y")?,
            r(&mut table, &g[2], "gyro z")?,
        ];
        let a = &self.accel.columns;
        let acc = [
            r(&mut table, &a[0], "accel x")?,
            r(&mut table, &a[1], "accel y")?,
            r(&mut table, &a[2], "accel z")?,
        ];
        let mag = match &self.mag {
            Some(m) => Some([
                r(&mut table, &m.columns[0], "mag x")?,
                r(&mut table, &m.columns[1], "mag y")?,
                r(&mut table, &m.columns[2], "mag z")?,
            ]),
            None => None,
        };
        let gyr_scale = match self.gyro.unit {
            GyroUnit::RadPerS => 1.0,
            GyroUnit::DegPerS => std::f64::consts::PI / 180.0,
        };
        let mut acc_scale = match self.accel.unit {
            AccelUnit::MPerS2 => 1.0,
            AccelUnit::G => self.accel.g_m_s2,
        };
        if self.accel.sign == AccelSign::Gravity {
            acc_scale = -acc_scale;
        }
        let parser = LayoutImuParser {
            t,
            gyr,
            acc,
            mag,
            time_scale: self.time.unit.seconds(),
            time_offset_s: self.time.offset_s,
            gyr_scale,
            acc_scale,
            mag_scale: self.mag.as_ref().map_or(1.0, |m| m.scale),
            mount: self.mount,
        };
        Ok(LayoutImuReader(Engine::new(table, parser, opts, true)))
    }

    // ----- GNSS

    /// The GNSS file for a given IMU log: the log itself (columns in the same file), the
    /// separate `file` (relative to the log's folder), or `None` without `[gnss]`.
    pub fn gnss_path(&self, log: impl AsRef<Path>) -> Option<PathBuf> {
        let g = self.gnss.as_ref()?;
        let log = log.as_ref();
        Some(match &g.file {
            None => log.to_path_buf(),
            Some(f) if f.is_absolute() => f.clone(),
            Some(f) => log.parent().map_or_else(|| f.clone(), |d| d.join(f)),
        })
    }

    /// Stream the GNSS rows belonging to an IMU log; `None` without `[gnss]`.
    pub fn gnss_reader(&self, log: impl AsRef<Path>) -> Result<Option<LayoutGnssReader>> {
        self.gnss_reader_with(log, &ReadOptions::default())
    }

    /// Stream the GNSS rows belonging to an IMU log with options.
    pub fn gnss_reader_with(
        &self,
        log: impl AsRef<Path>,
        opts: &ReadOptions,
    ) -> Result<Option<LayoutGnssReader>> {
        let Some(path) = self.gnss_path(log) else {
            return Ok(None);
        };
        let table = Table::open(&path, self.gnss_format())?;
        self.gnss_from_table(table, opts).map(Some)
    }

    /// Stream GNSS rows from plain CSV text in the GNSS file's format (the IMU log's format when
    /// the GNSS columns are in the log); `None` without `[gnss]`.
    pub fn gnss_from_reader<R: Read + Send + 'static>(
        &self,
        reader: R,
        name: impl Into<PathBuf>,
        opts: &ReadOptions,
    ) -> Result<Option<LayoutGnssReader>> {
        if self.gnss.is_none() {
            return Ok(None);
        }
        let table = Table::new(Box::new(reader), name.into(), false, self.gnss_format())?;
        self.gnss_from_table(table, opts).map(Some)
    }

    fn gnss_format(&self) -> Format {
        let mut f = self.format();
        if let Some(g) = self.gnss.as_ref().filter(|g| g.file.is_some()) {
            if let Some(d) = g.delimiter {
                f.delimiter = d.0;
            }
            if let Some(c) = g.comment {
                f.comment = Some(c.0);
            }
            if let Some(s) = g.skip_lines {
                f.skip_lines = s;
            }
        }
        f
    }

    fn gnss_from_table(&self, mut table: Table, opts: &ReadOptions) -> Result<LayoutGnssReader> {
        let Some(g) = &self.gnss else {
            return Err(IoError::Layout {
                path: table.path().to_path_buf(),
                line: 1,
                col: 1,
                message: "the layout has no [gnss] table".into(),
            });
        };
        let separate = g.file.is_some();
        let header = if separate {
            g.header.unwrap_or(self.header)
        } else {
            self.header
        };
        let time = if separate {
            g.time.as_ref().unwrap_or(&self.time)
        } else {
            &self.time
        };
        let names = open_columns(&mut table, header)?;
        let n = names.as_deref();
        let t = resolve(&mut table, n, &time.column, "time")?;
        let vel = [
            resolve(&mut table, n, &g.columns[0], "gnss velocity 1")?,
            resolve(&mut table, n, &g.columns[1], "gnss velocity 2")?,
            resolve(&mut table, n, &g.columns[2], "gnss velocity 3")?,
        ];
        let parser = LayoutGnssParser {
            t,
            vel,
            time_scale: time.unit.seconds(),
            time_offset_s: time.offset_s,
            enu: g.frame == VelFrame::Enu,
            skip_empty: !separate,
        };
        Ok(LayoutGnssReader(Engine::new(table, parser, opts, false)))
    }

    // ----- both

    /// Read a whole log (IMU and, with `[gnss]`, GNSS) into memory.
    pub fn read_all(&self, log: impl AsRef<Path>) -> Result<UserLog> {
        let log = log.as_ref();
        let (imu, imu_report) = self.imu_reader(log)?.read_all()?;
        let (gnss, gnss_report) = match self.gnss_reader(log)? {
            Some(r) => {
                let (v, rep) = r.read_all()?;
                (v, Some(rep))
            }
            None => (Vec::new(), None),
        };
        Ok(UserLog {
            imu,
            gnss,
            imu_report,
            gnss_report,
        })
    }
}

/// Read the header (if any) or peek at the first row.
fn open_columns(table: &mut Table, header: bool) -> Result<Option<Vec<String>>> {
    if header {
        table.read_header().map(Some)
    } else {
        table.peek_first_row()?;
        Ok(None)
    }
}

/// Resolve a column reference against the header / first row.
fn resolve(
    table: &mut Table,
    names: Option<&[String]>,
    c: &ColumnRef,
    role: &str,
) -> Result<usize> {
    match c {
        ColumnRef::Name(n) => {
            let names = names.unwrap_or(&[]);
            find_col(names, n).ok_or_else(|| IoError::MissingColumn {
                path: table.path().to_path_buf(),
                line: table.header_line(),
                column: n.clone(),
                found: names.to_vec(),
            })
        }
        ColumnRef::Index(i) => {
            let len = table.len();
            if *i >= len {
                return Err(IoError::ColumnOutOfRange {
                    path: table.path().to_path_buf(),
                    line: table.header_line(),
                    index: *i,
                    role: role.to_string(),
                    len,
                });
            }
            table.set_label(*i, role.to_string());
            Ok(*i)
        }
    }
}

#[derive(Debug)]
struct LayoutImuParser {
    t: usize,
    gyr: [usize; 3],
    acc: [usize; 3],
    mag: Option<[usize; 3]>,
    time_scale: f64,
    time_offset_s: f64,
    gyr_scale: f64,
    acc_scale: f64,
    mag_scale: f64,
    mount: Mount,
}

impl RowParser for LayoutImuParser {
    type Row = ImuRow;
    fn time_index(&self) -> usize {
        self.t
    }
    fn parse(&self, tb: &Table) -> Result<Option<Parsed<ImuRow>>> {
        let [gi, ai] = [self.gyr, self.acc];
        let (t, g, a) = match tb.numbers([self.t, gi[0], gi[1], gi[2], ai[0], ai[1], ai[2]]) {
            Some([t, g0, g1, g2, a0, a1, a2]) => (t, [g0, g1, g2], [a0, a1, a2]),
            None => (tb.f64_at(self.t)?, tb.vec3_at(gi)?, tb.vec3_at(ai)?),
        };
        let t_s = t * self.time_scale + self.time_offset_s;
        let g = g.map(|v| v * self.gyr_scale);
        let a = a.map(|v| v * self.acc_scale);
        let mag = match self.mag {
            Some(m) => tb
                .opt_group(m)?
                .map(|v| self.mount.apply(v.map(|x| x * self.mag_scale))),
            None => None,
        };
        let gyr_rad_s = self.mount.apply(g);
        let acc_m_s2 = self.mount.apply(a);
        Ok(Some(Parsed::imu(ImuRow {
            t_s,
            gyr_rad_s,
            acc_m_s2,
            mag,
        })))
    }
}

#[derive(Debug)]
struct LayoutGnssParser {
    t: usize,
    vel: [usize; 3],
    time_scale: f64,
    time_offset_s: f64,
    enu: bool,
    skip_empty: bool,
}

impl RowParser for LayoutGnssParser {
    type Row = GnssRow;
    fn time_index(&self) -> usize {
        self.t
    }
    fn parse(&self, tb: &Table) -> Result<Option<Parsed<GnssRow>>> {
        let v = if self.skip_empty {
            match tb.opt_group(self.vel)? {
                Some(v) => v,
                None => return Ok(None),
            }
        } else {
            tb.vec3_at(self.vel)?
        };
        let t_s = tb.f64_at(self.t)? * self.time_scale + self.time_offset_s;
        let vel_ned_m_s = if self.enu { [v[1], v[0], -v[2]] } else { v };
        Ok(Some(Parsed::gnss(GnssRow {
            t_s,
            vel_ned_m_s,
            lat_deg: None,
            lon_deg: None,
            alt_m: None,
        })))
    }
}

/// Streaming reader of a user log's IMU rows (SI units, FRD body frame).
#[derive(Debug)]
pub struct LayoutImuReader(Engine<LayoutImuParser>);

/// Streaming reader of a user log's GNSS rows (NED velocity).
#[derive(Debug)]
pub struct LayoutGnssReader(Engine<LayoutGnssParser>);

crate::recording::engine_reader_impls!(LayoutImuReader, ImuRow);
crate::recording::engine_reader_impls!(LayoutGnssReader, GnssRow);
