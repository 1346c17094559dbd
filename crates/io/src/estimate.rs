//! The estimate CSV: one row per estimator output, angles in degrees.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use crate::error::Result;
use crate::recording::TaggedRows;
use crate::table::{require_col, Engine, Format, Parsed, RowParser, Table};
use crate::time::{ReadOptions, ReadReport, TimeFault};
use crate::write::{push_g, LineWriter, TIME_DIGITS, VALUE_DIGITS};

/// The header of an estimate CSV, exactly.
pub const ESTIMATE_HEADER: &str = "t_s,roll_deg,pitch_deg,yaw_deg,roll_sigma_deg,pitch_sigma_deg,yaw_sigma_deg,bgyr_x_deg_s,bgyr_y_deg_s,bgyr_z_deg_s,bgyr_x_sigma_deg_s,bgyr_y_sigma_deg_s,bgyr_z_sigma_deg_s,grav_x,grav_y,grav_z,acc_ext_x_m_s2,acc_ext_y_m_s2,acc_ext_z_m_s2,flags";

/// One estimator output in SI units (the file holds degrees; the writer and reader convert).
///
/// A NaN value means "not available" (e.g. yaw before the first GNSS heading) and is written as
/// an empty field; an empty field is read back as NaN.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EstimateRow {
    /// Time \[s\].
    pub t_s: f64,
    /// Roll, pitch, yaw (ZYX, body FRD → NED) \[rad\]; yaw may be NaN.
    pub rpy_rad: [f64; 3],
    /// 1-σ of roll, pitch, yaw \[rad\].
    pub rpy_sigma_rad: [f64; 3],
    /// Estimated gyro bias, sensor axes \[rad/s\].
    pub bgyr_rad_s: [f64; 3],
    /// 1-σ of the gyro bias \[rad/s\].
    pub bgyr_sigma_rad_s: [f64; 3],
    /// Estimated unit gravity (down) direction in the sensor frame, unitless.
    pub grav: [f64; 3],
    /// Estimated external acceleration, sensor frame \[m/s²\].
    pub acc_ext_m_s2: [f64; 3],
    /// Estimator status flags (bit meanings are defined by the estimator).
    pub flags: u32,
}

fn push_opt(b: &mut String, v: f64) {
    b.push(',');
    if !v.is_nan() {
        push_g(b, v, VALUE_DIGITS);
    }
}

/// Writer of estimate CSVs with header [`ESTIMATE_HEADER`]; gzip when the path ends in `.gz`.
#[derive(Debug)]
pub struct EstimateWriter {
    w: LineWriter,
}

impl EstimateWriter {
    /// Create a file.
    pub fn create(path: impl AsRef<Path>) -> Result<Self> {
        Ok(EstimateWriter {
            w: LineWriter::create(path.as_ref(), ESTIMATE_HEADER)?,
        })
    }

    /// Write plain text to any stream; `name` is used in messages.
    pub fn from_writer<W: Write + Send + 'static>(w: W, name: impl Into<PathBuf>) -> Result<Self> {
        Ok(EstimateWriter {
            w: LineWriter::from_writer(Box::new(w), name.into(), ESTIMATE_HEADER)?,
        })
    }

    /// Write one row (radians → degrees; NaN → empty field).
    pub fn write_row(&mut self, r: &EstimateRow) -> Result<()> {
        let b = self.w.buf();
        if r.t_s.is_nan() {
            // keep the time column parseable
            b.push_str("nan");
        } else {
            push_g(b, r.t_s, TIME_DIGITS);
        }
        for v in r
            .rpy_rad
            .iter()
            .chain(&r.rpy_sigma_rad)
            .chain(&r.bgyr_rad_s)
            .chain(&r.bgyr_sigma_rad_s)
        {
            push_opt(b, v.to_degrees());
        }
        for v in r.grav.iter().chain(&r.acc_ext_m_s2) {
            push_opt(b, *v);
        }
        b.push(',');
        b.push_str(&r.flags.to_string());
        self.w.end_line()
    }

    /// Write all rows.
    pub fn write_all<'a>(&mut self, rows: impl IntoIterator<Item = &'a EstimateRow>) -> Result<()> {
        for r in rows {
            self.write_row(r)?;
        }
        Ok(())
    }

    /// Flush and close (writes the gzip trailer for `.gz`).
    pub fn finish(self) -> Result<()> {
        self.w.finish()
    }
}

#[derive(Debug)]
struct EstimateCols {
    idx: [usize; 20],
}

impl EstimateCols {
    fn value(tb: &Table, i: usize) -> Result<f64> {
        Ok(tb.opt_f64_at(i)?.unwrap_or(f64::NAN))
    }
}

impl RowParser for EstimateCols {
    type Row = EstimateRow;
    fn time_index(&self) -> usize {
        self.idx[0]
    }
    fn parse(&self, tb: &Table) -> Result<Option<Parsed<EstimateRow>>> {
        let [t, r, p, y, rs, ps, ys, bx, by, bz, bsx, bsy, bsz, gx, gy, gz, ax, ay, az, fl] =
            self.idx;
        let t_s = tb.f64_at(t)?;
        let deg = |i: usize| -> Result<f64> { Ok(Self::value(tb, i)?.to_radians()) };
        let si = |i: usize| -> Result<f64> { Self::value(tb, i) };
        let flags = std::str::from_utf8(tb.field(fl))
            .ok()
            .and_then(|s| s.parse::<u32>().ok())
            .ok_or_else(|| tb.bad(fl, "an unsigned integer (flags)"))?;
        let row = EstimateRow {
            t_s,
            rpy_rad: [deg(r)?, deg(p)?, deg(y)?],
            rpy_sigma_rad: [deg(rs)?, deg(ps)?, deg(ys)?],
            bgyr_rad_s: [deg(bx)?, deg(by)?, deg(bz)?],
            bgyr_sigma_rad_s: [deg(bsx)?, deg(bsy)?, deg(bsz)?],
            grav: [si(gx)?, si(gy)?, si(gz)?],
            acc_ext_m_s2: [si(ax)?, si(ay)?, si(az)?],
            flags,
        };
        // Empty fields are "not available", not faults; only parsed inf/NaN literals count.
        let non_finite = !t_s.is_finite()
            || self.idx[1..19].iter().any(|&i| {
                let f = tb.field(i);
                !f.is_empty() && crate::table::parse_f64(f).is_some_and(|x| !x.is_finite())
            });
        Ok(Some(Parsed {
            row,
            t_s,
            non_finite,
        }))
    }
}

/// Streaming reader of estimate CSVs (columns found by name, in any order).
#[derive(Debug)]
pub struct EstimateReader(Engine<EstimateCols>);

impl EstimateReader {
    fn from_table(mut table: Table, opts: &ReadOptions) -> Result<Self> {
        let names = table.read_header()?;
        let mut idx = [0usize; 20];
        for (slot, name) in idx.iter_mut().zip(ESTIMATE_HEADER.split(',')) {
            *slot = require_col(&table, &names, name)?;
        }
        Ok(EstimateReader(Engine::new(
            table,
            EstimateCols { idx },
            opts,
            false,
        )))
    }
}

crate::recording::reader_impls!(EstimateReader, EstimateRow);
