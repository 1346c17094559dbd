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
///
/// The `sig` significant digits are those of `v` rounded once, correctly, to `sig` digits;
/// the fixed form is laid out from the same digits, as C does (`%g` takes the exponent `X`
/// of the `%e` form and prints `sig − 1 − X` decimals, whose rounding falls at the same
/// digit, or gives the same power of ten when the rounding carried into a new digit).
/// No allocation: an estimate CSV writes 22 of these per row. See [`rounded_digits`] for
/// how the digits are found.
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
    let Some((digits, exp)) = rounded_digits(v.abs(), p) else {
        out.push_str("nan"); // not reached: a finite number always has digits
        return;
    };
    let digits = trim_zeros(&digits[..p]);
    let mut text = Text::new();
    if v < 0.0 {
        text.push(b'-');
    }
    if exp < -4 || exp >= p as i32 {
        text.extend(&digits[..1]);
        text.fraction(&digits[1..]);
        text.push(b'e');
        text.push(if exp < 0 { b'-' } else { b'+' });
        let e = exp.unsigned_abs();
        if e >= 100 {
            text.push(b'0' + (e / 100) as u8);
        }
        text.push(b'0' + (e / 10 % 10) as u8);
        text.push(b'0' + (e % 10) as u8);
    } else if exp >= 0 {
        let int_len = exp as usize + 1;
        if digits.len() >= int_len {
            text.extend(&digits[..int_len]);
            text.fraction(&digits[int_len..]);
        } else {
            // the trailing zeros of the integer part
            text.extend(digits);
            for _ in digits.len()..int_len {
                text.push(b'0');
            }
        }
    } else {
        // 0.000ddd: −exp − 1 zeros after the point, then the digits
        text.extend(b"0.");
        for _ in 0..(-exp - 1) {
            text.push(b'0');
        }
        text.extend(digits);
    }
    out.push_str(text.as_str());
}

/// The first `p` significant digits (ASCII; the rest of the array is `'0'`) of a finite
/// `a > 0` rounded once to `p` digits, and the decimal exponent of the first digit.
///
/// Three ways, the first that is sure:
/// * **Scaled integer** (`p ≤ 12`, `a` between 1e-15 and 1e15): `a·10^k` with `k = p − 1 − X`
///   is one correctly rounded multiplication or division by an exact power of ten
///   (`|k| ≤ 22`), so within a relative 2⁻⁵³ of the exact product, which is below 10^p
///   ≤ 10^12: an absolute error under 1.2e-4. Its fraction then decides the rounding
///   unless it lies within 2e-4 of ½.
/// * **Shortest digits** (`p ≤ 15`, normal `a`): the shortest digits `s` that read back as
///   `a` (Ryū, from the `ryu` crate). With at most `p` digits, `s` is the rounded value (a
///   `p`-digit spacing is then wider than `a`'s ulp: no other `p`-digit number is nearer).
///   With more than `p + 1`, rounding `s` half-up gives the digits of rounding `a`: a
///   rounding midpoint (`p + 1` digits ending in 5) between `a` and `s` would read back as
///   `a` too and be shorter, and Ryū returns the shortest. With exactly `p + 1` the same
///   holds (Ryū returns the nearest of the shortest) unless `s` ends in 5: `s` may be the
///   midpoint itself, a tie only the exact value decides.
/// * **Exact**: the standard library's exact rounding, for the rest (ties, subnormals,
///   `p ≥ 16`).
fn rounded_digits(a: f64, p: usize) -> Option<([u8; 17], i32)> {
    if let Some(r) = scaled_digits(a, p) {
        return Some(r);
    }
    let mut buf = ryu::Buffer::new();
    let (s, n, exp) = shortest_digits(buf.format_finite(a))?;
    if p > 15 || a < f64::MIN_POSITIVE || (n == p + 1 && s[p] == b'5') {
        return exact_digits(a, p);
    }
    let mut d = [b'0'; 17];
    let keep = n.min(p);
    d[..keep].copy_from_slice(&s[..keep]);
    if n > p && s[p] >= b'5' {
        // round half-up at digit p (no tie here), carrying
        let mut i = p;
        loop {
            if i == 0 {
                // 99…9 rounded up: 10…0, one decade higher
                d[0] = b'1';
                return Some((d, exp + 1));
            }
            i -= 1;
            if d[i] == b'9' {
                d[i] = b'0';
            } else {
                d[i] += 1;
                break;
            }
        }
    }
    Some((d, exp))
}

/// Exact powers of ten, 10⁰ … 10²².
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// The scaled-integer way of [`rounded_digits`], or `None` where it is not sure.
fn scaled_digits(a: f64, p: usize) -> Option<([u8; 17], i32)> {
    if p > 12 || !(1e-15..1e15).contains(&a) {
        return None;
    }
    // The exponent of the first digit: ⌊e₂·log₁₀2⌋ from the binary exponent, one too small
    // at most, then compared with the nearest double of 10^(x+1) (a value within an ulp of a
    // power of ten may be judged on either side; the range check below covers that).
    let e2 = ((a.to_bits() >> 52) & 0x7ff) as i32 - 1023;
    let mut x = (e2 * 78_913) >> 18;
    if a >= pow10_nearest(x + 1)? {
        x += 1;
    }
    let k = p as i32 - 1 - x;
    let scaled = match usize::try_from(k) {
        Ok(k) => a * *POW10.get(k)?,
        Err(_) => a / *POW10.get(usize::try_from(-k).ok()?)?,
    };
    // scaled < 1e13: the truncation is the floor, and the difference is exact
    let whole = scaled as u64;
    let frac = scaled - whole as f64;
    if (frac - 0.5).abs() <= 2e-4 {
        return None;
    }
    let low = POW10[p - 1] as u64;
    let mut r = if frac > 0.5 { whole + 1 } else { whole };
    let mut exp = x;
    if r == low * 10 {
        // rounded up into the next decade
        r = low;
        exp += 1;
    } else if !(low..low * 10).contains(&r) {
        return None; // the exponent was off by one: leave it to the other ways
    }
    let mut d = [b'0'; 17];
    for slot in d[..p].iter_mut().rev() {
        *slot = b'0' + (r % 10) as u8;
        r /= 10;
    }
    Some((d, exp))
}

/// The double nearest to 10^e, for −16 ≤ e ≤ 16 (exact from 10⁰ up).
fn pow10_nearest(e: i32) -> Option<f64> {
    const NEG: [f64; 17] = [
        1e0, 1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12, 1e-13,
        1e-14, 1e-15, 1e-16,
    ];
    match usize::try_from(e) {
        Ok(i) => POW10.get(i).copied(),
        Err(_) => NEG.get(usize::try_from(-e).ok()?).copied(),
    }
}

/// The shortest digits of `a` from `ryu`'s text (`1.25`, `0.003`, `125.0`, `1e-7`,
/// `1.5e300`): the significant digits without leading or trailing zeros, their count, and
/// the decimal exponent of the first one.
fn shortest_digits(text: &str) -> Option<([u8; 17], usize, i32)> {
    let bytes = text.as_bytes();
    let e_at = bytes.iter().position(|&b| b == b'e').unwrap_or(bytes.len());
    let suffix = match bytes.get(e_at + 1..) {
        Some(t) if !t.is_empty() => parse_exponent(t),
        _ => 0,
    };
    let mut s = [b'0'; 17];
    let mut n = 0usize;
    let mut before_point = 0i32;
    let mut leading = 0i32;
    let mut seen_point = false;
    for &b in &bytes[..e_at] {
        match b {
            b'.' => seen_point = true,
            b'0'..=b'9' => {
                if !seen_point {
                    before_point += 1;
                }
                if n == 0 && b == b'0' {
                    leading += 1;
                } else if n < s.len() {
                    s[n] = b;
                    n += 1;
                } else {
                    return None;
                }
            }
            _ => return None,
        }
    }
    while n > 0 && s[n - 1] == b'0' {
        n -= 1;
    }
    (n > 0).then_some((s, n, before_point - 1 - leading + suffix))
}

/// The exact rounding to `p` digits by the standard library (`{:.*e}`, written on the
/// stack).
fn exact_digits(a: f64, p: usize) -> Option<([u8; 17], i32)> {
    let mut e_form = Text::new();
    write!(e_form, "{:.*e}", p - 1, a).ok()?;
    let bytes = e_form.as_str().as_bytes();
    let e_at = bytes.iter().position(|&b| b == b'e')?;
    let mut d = [b'0'; 17];
    let mut n = 0;
    for &b in &bytes[..e_at] {
        if b.is_ascii_digit() && n < d.len() {
            d[n] = b;
            n += 1;
        }
    }
    Some((d, parse_exponent(&bytes[e_at + 1..])))
}

/// The digits without their trailing zeros (at least the first).
fn trim_zeros(digits: &[u8]) -> &[u8] {
    let end = digits.iter().rposition(|&d| d != b'0').map_or(1, |i| i + 1);
    &digits[..end]
}

/// A decimal exponent (`5`, `-12`).
fn parse_exponent(text: &[u8]) -> i32 {
    let (sign, digits) = match text.split_first() {
        Some((b'-', rest)) => (-1, rest),
        _ => (1, text),
    };
    let mut e: i32 = 0;
    for &b in digits {
        if b.is_ascii_digit() {
            e = e.saturating_mul(10).saturating_add(i32::from(b - b'0'));
        }
    }
    sign * e
}

/// A short ASCII text on the stack (one formatted number: at most 26 bytes).
struct Text {
    buf: [u8; 40],
    len: usize,
}

impl Text {
    fn new() -> Self {
        Text {
            buf: [0; 40],
            len: 0,
        }
    }
    fn push(&mut self, b: u8) {
        if let Some(slot) = self.buf.get_mut(self.len) {
            *slot = b;
            self.len += 1;
        }
    }
    fn extend(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.push(b);
        }
    }
    /// `.ddd`, or nothing when there is no digit.
    fn fraction(&mut self, digits: &[u8]) {
        if !digits.is_empty() {
            self.push(b'.');
            self.extend(digits);
        }
    }
    fn as_str(&self) -> &str {
        // only ASCII is written
        std::str::from_utf8(&self.buf[..self.len]).unwrap_or("nan")
    }
}

impl std::fmt::Write for Text {
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        let end = self.len + s.len();
        let dst = self.buf.get_mut(self.len..end).ok_or(std::fmt::Error)?;
        dst.copy_from_slice(s.as_bytes());
        self.len = end;
        Ok(())
    }
}

/// `v` formatted like C's `%.{sig}g`, see [`push_g`].
pub fn format_g(v: f64, sig: usize) -> String {
    let mut s = String::new();
    push_g(&mut s, v, sig);
    s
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

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The former formatter (two formatting calls with allocation): C's `%g` rule applied
    /// literally, kept as the reference of the one-rounding form.
    fn reference(v: f64, sig: usize) -> String {
        if v.is_nan() || v.is_infinite() || v == 0.0 {
            return format_g(v, sig);
        }
        let strip = |s: &str| -> String {
            if s.contains('.') {
                s.trim_end_matches('0').trim_end_matches('.').to_owned()
            } else {
                s.to_owned()
            }
        };
        let p = sig.clamp(1, 17);
        let e_form = format!("{:.*e}", p - 1, v);
        let (mant, exp) = e_form.split_once('e').expect("exponential form");
        let exp: i32 = exp.parse().expect("exponent");
        if exp < -4 || exp >= p as i32 {
            format!(
                "{}e{}{:02}",
                strip(mant),
                if exp < 0 { '-' } else { '+' },
                exp.unsigned_abs()
            )
        } else {
            let decimals = (p as i32 - 1 - exp).max(0) as usize;
            strip(&format!("{v:.decimals$}"))
        }
    }

    #[test]
    fn one_rounding_equals_the_two_step_rule_at_the_edges() {
        // carries into a new digit, the fixed/exponential switch, the subnormals, the extremes
        let values = [
            9.9999999996,
            99999.99999,
            0.000099999999996,
            0.0001,
            0.00009999999999,
            1e-5,
            123456789.0,
            999999999.4,
            999999999.6,
            1e9,
            0.5,
            1.5,
            2.5,
            -0.000123456789,
            f64::MIN_POSITIVE,
            5e-324,
            f64::MAX,
            -f64::MAX,
            1.0,
            -1.0,
            624.32,
            0.1,
            1e16,
            1e17,
            123456789012345680.0,
        ];
        for v in values {
            for sig in 0..=18 {
                assert_eq!(format_g(v, sig), reference(v, sig), "{v:e} sig {sig}");
            }
        }
        // next to every power of ten the scaled way covers (its exponent guess is checked)
        for e in -17..=17 {
            let t: f64 = format!("1e{e}").parse().expect("power of ten");
            for v in [
                t,
                t.next_up(),
                t.next_down(),
                t * (1.0 - 1e-12),
                t * (1.0 + 1e-12),
            ] {
                for sig in 1..=17 {
                    assert_eq!(format_g(v, sig), reference(v, sig), "{v:e} sig {sig}");
                }
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(20_000))]
        #[test]
        fn one_rounding_equals_the_two_step_rule(bits in any::<u64>(), sig in 1usize..=17) {
            let v = f64::from_bits(bits);
            prop_assert_eq!(format_g(v, sig), reference(v, sig));
        }

        #[test]
        fn one_rounding_equals_the_two_step_rule_on_sensor_values(
            v in -1e4f64..1e4, scale in -12i32..12, sig in 1usize..=17,
        ) {
            let v = v * 10f64.powi(scale);
            prop_assert_eq!(format_g(v, sig), reference(v, sig));
        }

        /// Numbers with few digits (the shortest form at, below and one above `sig`
        /// digits, ties among them: `k` ending in 5).
        #[test]
        fn one_rounding_equals_the_two_step_rule_on_short_decimals(
            k in 1u64..100_000_000_000, five in any::<bool>(), e in -30i32..30, sig in 1usize..=17,
        ) {
            let k = if five { k / 10 * 10 + 5 } else { k };
            let v: f64 = format!("{k}e{e}").parse().expect("decimal");
            prop_assert_eq!(format_g(v, sig), reference(v, sig));
            prop_assert_eq!(format_g(-v, sig), reference(-v, sig));
        }
    }
}
