//! Writers for `imu.csv`, `gnss.csv` and `truth.csv` in the recording layout, and number
//! formatting like C's `%.9g`.
//!
//! Numbers are written with 9 significant digits, times with 10; NaN as `nan` and infinities as
//! `inf` / `-inf` (except where a field is optional: `None` is an empty field). A path ending in
//! `.gz` is written gzip-compressed. Call `finish()` to flush and to see write errors.

use std::fmt::Write as _;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use flate2::write::GzEncoder;
use flate2::Compression;

use crate::error::{IoError, Result};
use crate::rows::{GnssRow, ImuRow, TruthRow};
use crate::table::has_gz_ext;

/// Significant digits for values.
pub const VALUE_DIGITS: usize = 9;
/// Significant digits for times.
pub const TIME_DIGITS: usize = 10;

/// Append `v` formatted like C's `%.{sig}g` (shortest of fixed/exponential, trailing zeros
/// removed; `sig` is clamped to 1..=17). NaN → `nan`, ±∞ → `inf`/`-inf`.
pub fn push_g(out: &mut String, v: f64, sig: usize) {
    if v.is_nan() {
        out.push_str("nan");
        return;
    }
    if v.is_infinite() {
        out.push_str(if v > 0.0 { "inf" } else { "-inf" });
        return;
    }
    if v == 0.0 {
        out.push_str(if v.is_sign_negative() { "-0" } else { "0" });
        return;
    }
    let p = sig.clamp(1, 17);
    // Round to p significant digits once, in exponential form, to learn the exponent.
    let e_form = format!("{:.*e}", p - 1, v);
    let (mant, exp) = match e_form.split_once('e') {
        Some((m, e)) => (m, e.parse::<i32>().unwrap_or(0)),
        None => (e_form.as_str(), 0),
    };
    if exp < -4 || exp >= p as i32 {
        out.push_str(strip_zeros(mant));
        out.push('e');
        out.push(if exp < 0 { '-' } else { '+' });
        let _ = write!(out, "{:02}", exp.unsigned_abs());
    } else {
        let decimals = (p as i32 - 1 - exp).max(0) as usize;
        let fixed = format!("{v:.decimals$}");
        out.push_str(strip_zeros(&fixed));
    }
}

/// `v` formatted like C's `%.{sig}g`, see [`push_g`].
pub fn format_g(v: f64, sig: usize) -> String {
    let mut s = String::new();
    push_g(&mut s, v, sig);
    s
}

fn strip_zeros(s: &str) -> &str {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s
    }
}

/// Output stream: plain file, gzip file, or any writer.
pub(crate) enum Sink {
    Plain(BufWriter<File>),
    Gz(GzEncoder<BufWriter<File>>),
    Other(Box<dyn Write + Send>),
}

impl std::fmt::Debug for Sink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Sink::Plain(_) => "Sink::Plain",
            Sink::Gz(_) => "Sink::Gz",
            Sink::Other(_) => "Sink::Other",
        })
    }
}

impl Sink {
    pub(crate) fn create(path: &Path) -> Result<Sink> {
        let file = File::create(path).map_err(|source| IoError::Open {
            path: path.to_path_buf(),
            source,
        })?;
        let bw = BufWriter::with_capacity(1 << 16, file);
        Ok(if has_gz_ext(path) {
            Sink::Gz(GzEncoder::new(bw, Compression::default()))
        } else {
            Sink::Plain(bw)
        })
    }

    fn writer(&mut self) -> &mut dyn Write {
        match self {
            Sink::Plain(w) => w,
            Sink::Gz(w) => w,
            Sink::Other(w) => w,
        }
    }

    pub(crate) fn finish(self) -> std::io::Result<()> {
        match self {
            Sink::Plain(mut w) => w.flush(),
            Sink::Gz(w) => w.finish()?.flush(),
            Sink::Other(mut w) => w.flush(),
        }
    }
}

/// A line-oriented CSV writer: header once, then one line per row.
#[derive(Debug)]
pub(crate) struct LineWriter {
    path: PathBuf,
    sink: Sink,
    line: String,
}

impl LineWriter {
    pub(crate) fn create(path: &Path, header: &str) -> Result<LineWriter> {
        let sink = Sink::create(path)?;
        LineWriter::with_sink(sink, path.to_path_buf(), header)
    }

    pub(crate) fn from_writer(
        w: Box<dyn Write + Send>,
        name: PathBuf,
        header: &str,
    ) -> Result<LineWriter> {
        LineWriter::with_sink(Sink::Other(w), name, header)
    }

    fn with_sink(sink: Sink, path: PathBuf, header: &str) -> Result<LineWriter> {
        let mut w = LineWriter {
            path,
            sink,
            line: String::with_capacity(256),
        };
        w.line.push_str(header);
        w.end_line()?;
        Ok(w)
    }

    /// The current line buffer (append fields, then call `end_line`).
    pub(crate) fn buf(&mut self) -> &mut String {
        &mut self.line
    }

    pub(crate) fn end_line(&mut self) -> Result<()> {
        self.line.push('\n');
        let r = self.sink.writer().write_all(self.line.as_bytes());
        self.line.clear();
        r.map_err(|source| IoError::Write {
            path: self.path.clone(),
            source,
        })
    }

    pub(crate) fn finish(self) -> Result<()> {
        let path = self.path;
        self.sink
            .finish()
            .map_err(|source| IoError::Write { path, source })
    }
}

/// Append `,v` (9 significant digits).
pub(crate) fn field(buf: &mut String, v: f64) {
    buf.push(',');
    push_g(buf, v, VALUE_DIGITS);
}

/// Append `,v` or `,` for `None`.
pub(crate) fn opt_field(buf: &mut String, v: Option<f64>) {
    buf.push(',');
    if let Some(v) = v {
        push_g(buf, v, VALUE_DIGITS);
    }
}

fn opt_group(buf: &mut String, v: Option<&[f64]>, n: usize) {
    match v {
        Some(v) => v.iter().for_each(|x| field(buf, *x)),
        None => (0..n).for_each(|_| buf.push(',')),
    }
}

macro_rules! writer_common {
    ($w:ident, $row:ty) => {
        impl $w {
            /// Flush and close the file (writes the gzip trailer for `.gz`). Dropping the writer
            /// without calling this loses write errors.
            pub fn finish(self) -> Result<()> {
                self.w.finish()
            }

            /// Write all rows.
            pub fn write_all<'a>(
                &mut self,
                rows: impl IntoIterator<Item = &'a $row>,
            ) -> Result<()> {
                for r in rows {
                    self.write_row(r)?;
                }
                Ok(())
            }
        }
    };
}

/// Writer of `imu.csv` (`t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z[,mag_x,mag_y,mag_z]`).
#[derive(Debug)]
pub struct ImuWriter {
    w: LineWriter,
    with_mag: bool,
}

impl ImuWriter {
    const HEADER: &'static str = "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z";

    fn header(with_mag: bool) -> String {
        let mut h = Self::HEADER.to_string();
        if with_mag {
            h.push_str(",mag_x,mag_y,mag_z");
        }
        h
    }

    /// Create a file; `with_mag` adds the magnetometer columns (rows without `mag` get empty
    /// fields there).
    pub fn create(path: impl AsRef<Path>, with_mag: bool) -> Result<Self> {
        Ok(ImuWriter {
            w: LineWriter::create(path.as_ref(), &Self::header(with_mag))?,
            with_mag,
        })
    }

    /// Write plain text to any stream; `name` is used in messages.
    pub fn from_writer<W: Write + Send + 'static>(
        w: W,
        name: impl Into<PathBuf>,
        with_mag: bool,
    ) -> Result<Self> {
        Ok(ImuWriter {
            w: LineWriter::from_writer(Box::new(w), name.into(), &Self::header(with_mag))?,
            with_mag,
        })
    }

    /// Write one row.
    pub fn write_row(&mut self, r: &ImuRow) -> Result<()> {
        let with_mag = self.with_mag;
        let b = self.w.buf();
        push_g(b, r.t_s, TIME_DIGITS);
        r.gyr_rad_s.iter().for_each(|x| field(b, *x));
        r.acc_m_s2.iter().for_each(|x| field(b, *x));
        if with_mag {
            opt_group(b, r.mag.as_ref().map(|m| &m[..]), 3);
        }
        self.w.end_line()
    }
}

writer_common!(ImuWriter, ImuRow);

/// Writer of `gnss.csv` (`t_s,vel_n,vel_e,vel_d[,lat_deg,lon_deg,alt_m]`).
#[derive(Debug)]
pub struct GnssWriter {
    w: LineWriter,
    with_position: bool,
}

impl GnssWriter {
    fn header(with_position: bool) -> String {
        let mut h = "t_s,vel_n,vel_e,vel_d".to_string();
        if with_position {
            h.push_str(",lat_deg,lon_deg,alt_m");
        }
        h
    }

    /// Create a file; `with_position` adds `lat_deg,lon_deg,alt_m` (written with 12 significant
    /// digits for lat/lon, so that millimetres survive).
    pub fn create(path: impl AsRef<Path>, with_position: bool) -> Result<Self> {
        Ok(GnssWriter {
            w: LineWriter::create(path.as_ref(), &Self::header(with_position))?,
            with_position,
        })
    }

    /// Write plain text to any stream; `name` is used in messages.
    pub fn from_writer<W: Write + Send + 'static>(
        w: W,
        name: impl Into<PathBuf>,
        with_position: bool,
    ) -> Result<Self> {
        Ok(GnssWriter {
            w: LineWriter::from_writer(Box::new(w), name.into(), &Self::header(with_position))?,
            with_position,
        })
    }

    /// Write one row.
    pub fn write_row(&mut self, r: &GnssRow) -> Result<()> {
        let with_position = self.with_position;
        let b = self.w.buf();
        push_g(b, r.t_s, TIME_DIGITS);
        r.vel_ned_m_s.iter().for_each(|x| field(b, *x));
        if with_position {
            for v in [r.lat_deg, r.lon_deg] {
                b.push(',');
                if let Some(v) = v {
                    push_g(b, v, 12);
                }
            }
            opt_field(b, r.alt_m);
        }
        self.w.end_line()
    }
}

writer_common!(GnssWriter, GnssRow);

/// Which optional column groups a `truth.csv` has.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TruthColumns {
    /// `roll_deg,pitch_deg,yaw_deg`.
    pub euler: bool,
    /// `movement`.
    pub movement: bool,
    /// `bgyr_x,bgyr_y,bgyr_z`.
    pub bgyr: bool,
    /// `earth_rate_x,earth_rate_y,earth_rate_z`.
    pub earth_rate: bool,
}

impl Default for TruthColumns {
    /// Quaternion and Euler angles only.
    fn default() -> Self {
        TruthColumns {
            euler: true,
            movement: false,
            bgyr: false,
            earth_rate: false,
        }
    }
}

/// Writer of `truth.csv`
/// (`t_s,qw,qx,qy,qz[,roll_deg,pitch_deg,yaw_deg][,movement][,bgyr_*][,earth_rate_*]`).
/// `None` values are written as empty fields.
#[derive(Debug)]
pub struct TruthWriter {
    w: LineWriter,
    cols: TruthColumns,
}

impl TruthWriter {
    fn header(c: TruthColumns) -> String {
        let mut h = "t_s,qw,qx,qy,qz".to_string();
        if c.euler {
            h.push_str(",roll_deg,pitch_deg,yaw_deg");
        }
        if c.movement {
            h.push_str(",movement");
        }
        if c.bgyr {
            h.push_str(",bgyr_x,bgyr_y,bgyr_z");
        }
        if c.earth_rate {
            h.push_str(",earth_rate_x,earth_rate_y,earth_rate_z");
        }
        h
    }

    /// Create a file with the given optional columns.
    pub fn create(path: impl AsRef<Path>, cols: TruthColumns) -> Result<Self> {
        Ok(TruthWriter {
            w: LineWriter::create(path.as_ref(), &Self::header(cols))?,
            cols,
        })
    }

    /// Write plain text to any stream; `name` is used in messages.
    pub fn from_writer<W: Write + Send + 'static>(
        w: W,
        name: impl Into<PathBuf>,
        cols: TruthColumns,
    ) -> Result<Self> {
        Ok(TruthWriter {
            w: LineWriter::from_writer(Box::new(w), name.into(), &Self::header(cols))?,
            cols,
        })
    }

    /// Write one row.
    pub fn write_row(&mut self, r: &TruthRow) -> Result<()> {
        let c = self.cols;
        let b = self.w.buf();
        push_g(b, r.t_s, TIME_DIGITS);
        opt_group(b, r.q_wxyz.as_ref().map(|v| &v[..]), 4);
        if c.euler {
            opt_group(b, r.euler_deg.as_ref().map(|v| &v[..]), 3);
        }
        if c.movement {
            b.push(',');
            if let Some(m) = r.movement {
                b.push(if m { '1' } else { '0' });
            }
        }
        if c.bgyr {
            opt_group(b, r.bgyr_rad_s.as_ref().map(|v| &v[..]), 3);
        }
        if c.earth_rate {
            opt_group(b, r.earth_rate_rad_s.as_ref().map(|v| &v[..]), 3);
        }
        self.w.end_line()
    }
}

writer_common!(TruthWriter, TruthRow);
