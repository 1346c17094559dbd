//! Internal: a CSV source over plain or gzip input with positions for error messages, and the
//! generic row engine that the public readers are built on.

use std::fmt;
use std::fs::File;
use std::io::{BufRead, BufReader, Read};
use std::ops::Range;
use std::path::{Path, PathBuf};

use csv::ByteRecord;
use flate2::read::MultiGzDecoder;

use crate::error::{shorten, IoError, Result};
use crate::time::{ReadOptions, ReadReport, TimeCheck, TimeFault};

/// Boxed input stream.
pub(crate) type Input = Box<dyn Read + Send>;

const BUF_CAP: usize = 1 << 16;

/// Initial size of the fast splitter's buffer.
const FAST_BUF: usize = 1 << 17;

/// How the CSV text is split.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Format {
    pub delimiter: u8,
    pub comment: Option<u8>,
    pub skip_lines: usize,
}

impl Default for Format {
    fn default() -> Self {
        Format {
            delimiter: b',',
            comment: None,
            skip_lines: 0,
        }
    }
}

/// Whether a path names a gzip file by its extension.
pub(crate) fn has_gz_ext(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("gz"))
}

/// Open a file for reading: gzip when the name ends in `.gz` or the data start with the gzip
/// magic bytes. Returns the stream and whether it is gzip.
pub(crate) fn open_file(path: &Path) -> Result<(Input, bool)> {
    let file = File::open(path).map_err(|source| IoError::Open {
        path: path.to_path_buf(),
        source,
    })?;
    let mut br = BufReader::with_capacity(BUF_CAP, file);
    let head = br.fill_buf().map_err(|e| IoError::Read {
        path: path.to_path_buf(),
        line: 1,
        message: e.to_string(),
    })?;
    let gz = has_gz_ext(path) || head.starts_with(&[0x1f, 0x8b]);
    if gz {
        Ok((Box::new(MultiGzDecoder::new(br)), true))
    } else {
        Ok((Box::new(br), false))
    }
}

/// Parse a trimmed field as `f64` (accepts `nan`, `inf`, `infinity`, exponents).
#[inline]
pub(crate) fn parse_f64(b: &[u8]) -> Option<f64> {
    match parse_plain(b) {
        Some(v) => Some(v),
        None => parse_general(b),
    }
}

/// Exact powers of ten that an `f64` holds without rounding.
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// The value of 8 decimal digits, one per byte (values 0..=9), the first digit in the lowest
/// byte.
#[inline(always)]
fn eight_digits(v: u64) -> u64 {
    // Pairs: byte 2k holds 10 * d(2k) + d(2k + 1).
    let v = v.wrapping_mul(10).wrapping_add(v >> 8);
    let lo = v & 0x0000_00ff_0000_00ff;
    let hi = (v >> 16) & 0x0000_00ff_0000_00ff;
    // Quads, then the two halves, collected in the upper 32 bits.
    (lo.wrapping_mul(100 + (1_000_000 << 32))).wrapping_add(hi.wrapping_mul(1 + (10_000 << 32)))
        >> 32
}

/// `POW10_U64[k] = 10^k`.
const POW10_U64: [u64; 8] = [1, 10, 100, 1_000, 10_000, 100_000, 1_000_000, 10_000_000];

/// The decimal digits at `buf[*i..]` appended to `acc` (wrapping: the caller bounds the count),
/// eight at a time.
#[inline(always)]
fn scan_digits(buf: &[u8], i: &mut usize, acc: &mut u64) {
    loop {
        let Some(chunk) = buf.get(*i..*i + 8) else {
            // The last bytes of the buffer: one at a time.
            while let Some(&c) = buf.get(*i) {
                let d = c.wrapping_sub(b'0');
                if d > 9 {
                    break;
                }
                *acc = acc.wrapping_mul(10).wrapping_add(u64::from(d));
                *i += 1;
            }
            return;
        };
        let w = u64::from_le_bytes(chunk.try_into().unwrap_or([0; 8]));
        let v = w.wrapping_sub(0x3030_3030_3030_3030);
        // A high bit in each byte that is no digit: exact up to the first one (a borrow or a
        // carry only starts at such a byte and only moves up).
        let flags = (v | v.wrapping_add(0x7676_7676_7676_7676)) & 0x8080_8080_8080_8080;
        if flags == 0 {
            *acc = acc.wrapping_mul(100_000_000).wrapping_add(eight_digits(v));
            *i += 8;
            continue;
        }
        // k < 8 leading digits, moved to the top bytes (leading zeros below).
        let k = (flags.trailing_zeros() >> 3) as usize;
        let top = (v << 8) << (56 - 8 * k);
        *acc = acc
            .wrapping_mul(POW10_U64[k & 7])
            .wrapping_add(eight_digits(top));
        *i += k;
        return;
    }
}

/// A number `[-]digits[.digits]` at `buf[start..]` that ends at `limit` or at a `delim`, `\n` or
/// `\r` byte, with at most 19 digits and a mantissa `m <= 2^53`: `(±m, f, end)` for the value
/// `±m / 10^f`, see [`scaled`]. `None` for anything else (also when the digits run on past
/// `limit`).
#[inline(always)]
fn scan_number(buf: &[u8], start: usize, limit: usize, delim: u8) -> Option<(f64, usize, usize)> {
    let mut i = start;
    let neg = i < limit && buf.get(i) == Some(&b'-');
    i += usize::from(neg);
    let int_start = i;
    let mut mant = 0u64;
    // Integer parts are short: one digit at a time.
    while let Some(&c) = buf.get(i) {
        let d = c.wrapping_sub(b'0');
        if d > 9 {
            break;
        }
        mant = mant.wrapping_mul(10).wrapping_add(u64::from(d));
        i += 1;
    }
    let mut n_digits = i - int_start;
    let mut frac = 0usize;
    if i < limit && buf.get(i) == Some(&b'.') {
        i += 1;
        let frac_start = i;
        scan_digits(buf, &mut i, &mut mant);
        frac = i - frac_start;
        n_digits += frac;
    }
    if i > limit || n_digits == 0 || n_digits > 19 || mant > 1u64 << 53 {
        return None;
    }
    if i < limit {
        match buf.get(i) {
            Some(&c) if c == delim || c == LF || c == CR => {}
            _ => return None,
        }
    }
    let m = mant as f64;
    Some((if neg { -m } else { m }, frac, i))
}

/// Split the record at `buf[s..]` at every `delim` byte up to the first `\n` or `\r` (or
/// `limit`), taking the value of each field that is a plain number (see [`scan_number`]) on the
/// way; only the fields whose bit is set in `mask` are scanned (from the 65th on, all), the
/// others are left to be parsed from their text on demand. Returns where the record ends: the
/// offset of that `\n` or `\r`, or `limit`.
#[inline(always)]
fn scan_fields(
    buf: &[u8],
    s: usize,
    limit: usize,
    delim: u8,
    mask: u64,
    fields: &mut Vec<Field>,
) -> usize {
    fields.clear();
    let mut i = s;
    loop {
        let k = fields.len();
        let scan = k >= 64 || (mask >> k) & 1 == 1;
        let (val, kind, j) = match scan.then(|| scan_number(buf, i, limit, delim)).flatten() {
            Some((m, f, j)) => (scaled(m, f), FIELD_NUMBER, j),
            None if !scan => {
                // a column no row parser reads: only its end (parsed from the text if asked)
                let j = field_end(buf, i, limit, delim);
                (0.0, if j == i { FIELD_EMPTY } else { FIELD_OTHER }, j)
            }
            None => {
                let j = buf
                    .get(i..limit)
                    .and_then(|f| memchr::memchr3(delim, LF, CR, f))
                    .map_or(limit, |k| i + k);
                (0.0, if j == i { FIELD_EMPTY } else { FIELD_OTHER }, j)
            }
        };
        fields.push(Field {
            val,
            next: j + 1,
            kind,
        });
        if j >= limit || buf.get(j) != Some(&delim) {
            return j;
        }
        i = j + 1;
    }
}

/// The first `delim`, `\n` or `\r` byte at or after `i` in `buf[..limit]`, or `limit`: eight
/// bytes at a time (fields are short: cheaper than a `memchr3` call).
#[inline(always)]
fn field_end(buf: &[u8], mut i: usize, limit: usize, delim: u8) -> usize {
    let limit = limit.min(buf.len());
    // High bit of each byte set exactly where `x` has a zero byte (no carries, no false hits).
    let zero = |x: u64| !(((x & LOW7).wrapping_add(LOW7)) | x | LOW7);
    let (pd, pl, pc) = (
        u64::from_le_bytes([delim; 8]),
        u64::from_le_bytes([LF; 8]),
        u64::from_le_bytes([CR; 8]),
    );
    while let Some(chunk) = buf.get(i..i + 8).filter(|_| i + 8 <= limit) {
        let w = u64::from_le_bytes(chunk.try_into().unwrap_or([0; 8]));
        let m = zero(w ^ pd) | zero(w ^ pl) | zero(w ^ pc);
        if m != 0 {
            return i + (m.trailing_zeros() as usize >> 3);
        }
        i += 8;
    }
    while let Some(&c) = buf.get(i).filter(|_| i < limit) {
        if c == delim || c == LF || c == CR {
            return i;
        }
        i += 1;
    }
    limit.max(i)
}

/// `m / 10^f` for an integer `|m| <= 2^53` and `f <= 22`: both operands are exact, so the one
/// division gives the correctly rounded value, what [`parse_f64`] gives for the same text.
#[inline(always)]
fn scaled(m: f64, f: usize) -> f64 {
    m / POW10[f.min(22)]
}

/// Digits from `b[*i..]` accumulated into `acc` (wrapping; the caller bounds the digit count).
#[inline(always)]
fn take_digits(b: &[u8], i: &mut usize, acc: &mut u64) {
    while let Some(&c) = b.get(*i) {
        let d = c.wrapping_sub(b'0');
        if d > 9 {
            break;
        }
        *acc = acc.wrapping_mul(10).wrapping_add(u64::from(d));
        *i += 1;
    }
}

/// The common spelling `[-]digits[.digits][(e|E)[+|-]digits]` with at most 19 digits whose value
/// `m * 10^e` has `m <= 2^53` and `|e| <= 22`: both factors are exact, so one IEEE operation
/// gives the correctly rounded result, the same value that a full parser returns. `None` for
/// anything else (the caller then uses the general parser).
#[inline]
fn parse_plain(b: &[u8]) -> Option<f64> {
    let (neg, b) = match b.split_first() {
        Some((b'-', rest)) => (true, rest),
        _ => (false, b),
    };
    let mut i = 0usize;
    let mut mant = 0u64;
    take_digits(b, &mut i, &mut mant);
    let int_digits = i;
    let mut frac_digits = 0usize;
    if b.get(i) == Some(&b'.') {
        i += 1;
        let frac_start = i;
        take_digits(b, &mut i, &mut mant);
        frac_digits = i - frac_start;
    }
    let n_digits = int_digits + frac_digits;
    if n_digits == 0 || n_digits > 19 {
        return None;
    }
    let mut exp = -(frac_digits as i32);
    if let Some(&c) = b.get(i) {
        if c | 0x20 != b'e' {
            return None;
        }
        i += 1;
        let exp_neg = match b.get(i) {
            Some(b'-') => {
                i += 1;
                true
            }
            Some(b'+') => {
                i += 1;
                false
            }
            _ => false,
        };
        let exp_start = i;
        let mut e = 0u64;
        take_digits(b, &mut i, &mut e);
        // More than 4 exponent digits (or a wrapped value) is left to the general parser.
        if i == exp_start || i != b.len() || i - exp_start > 4 {
            return None;
        }
        let e = e as i32;
        exp += if exp_neg { -e } else { e };
    }
    if mant == 0 {
        return Some(if neg { -0.0 } else { 0.0 });
    }
    if mant > 1u64 << 53 {
        return None;
    }
    let m = mant as f64;
    let v = if exp >= 0 {
        m * *POW10.get(exp as usize)?
    } else {
        m / *POW10.get((-exp) as usize)?
    };
    Some(if neg { -v } else { v })
}

/// Everything that [`parse_plain`] leaves: long mantissas, large exponents, `nan`, `inf`, ...
#[cold]
#[inline(never)]
fn parse_general(b: &[u8]) -> Option<f64> {
    match fast_float2::parse::<f64, _>(b) {
        Ok(v) => Some(v),
        // Rare spellings (e.g. a leading '+', "infinity") go through the standard parser.
        Err(_) => std::str::from_utf8(b).ok()?.parse::<f64>().ok(),
    }
}

/// Bytes that make the fast splitter hand a line over to the csv crate: quotes and carriage
/// returns (other than the one of a CRLF line end).
const QUOTE: u8 = b'"';
const CR: u8 = b'\r';
const LF: u8 = b'\n';
const UTF8_BOM: &[u8] = b"\xef\xbb\xbf";
const LOW7: u64 = 0x7f7f_7f7f_7f7f_7f7f;

/// One field of the current record (fast splitter): its bytes end at buffer offset `next - 1`
/// (exclusive; the next field starts at `next`); `val` is its value when `kind` is
/// [`FIELD_NUMBER`].
#[derive(Debug, Clone, Copy)]
struct Field {
    val: f64,
    next: usize,
    kind: u8,
}

/// Split `line`, which starts at buffer offset `base`, at every `delim` byte (8 bytes at a time).
#[inline]
fn split_fields(line: &[u8], base: usize, delim: u8, fields: &mut Vec<Field>) {
    fields.clear();
    let field = |next: usize| Field {
        val: 0.0,
        next,
        kind: FIELD_OTHER,
    };
    let pat = u64::from_le_bytes([delim; 8]);
    let mut chunks = line.chunks_exact(8);
    let mut off = base + 1;
    for c in &mut chunks {
        let w = u64::from_le_bytes(c.try_into().unwrap_or([0; 8]));
        let x = w ^ pat;
        // High bit of each byte of `m` set exactly where `x` has a zero byte (no carries).
        let mut m = !(((x & LOW7).wrapping_add(LOW7)) | x | LOW7);
        while m != 0 {
            fields.push(field(off + (m.trailing_zeros() as usize >> 3)));
            m &= m - 1;
        }
        off += 8;
    }
    for (k, &b) in chunks.remainder().iter().enumerate() {
        if b == delim {
            fields.push(field(off + k));
        }
    }
    fields.push(field(base + line.len() + 1));
}

/// Kinds of fields found by the numeric scan.
const FIELD_NUMBER: u8 = 0;
const FIELD_EMPTY: u8 = 1;
/// Anything else: parsed from the text on demand (spaces, exponents, `nan`, words, ...).
const FIELD_OTHER: u8 = 2;

/// What the fast splitter found.
enum Step {
    Record,
    End,
    /// A line the fast splitter does not handle: the csv crate takes over at this buffer offset,
    /// with this many line ends consumed before it.
    Fallback {
        pos: usize,
        nl: u64,
    },
}

/// The input handed to the csv crate when it takes over: the unread part of the buffer, then the
/// rest of the stream. The first read returns at most one byte so that the csv crate does not
/// strip a byte-order mark in the middle of the file (it looks for one only in its first read).
struct Resume {
    head: Vec<u8>,
    at: usize,
    first: bool,
    rest: Input,
}

impl Read for Resume {
    fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
        let out = if self.first && !out.is_empty() {
            self.first = false;
            &mut out[..1]
        } else {
            out
        };
        let head = self.head.get(self.at..).unwrap_or(&[]);
        if head.is_empty() {
            return self.rest.read(out);
        }
        let n = head.len().min(out.len());
        out[..n].copy_from_slice(&head[..n]);
        self.at += n;
        Ok(n)
    }
}

/// A CSV table being read record by record.
///
/// Plain lines (no quote, no carriage return other than a CRLF end) are split here, straight in
/// a reused buffer; the first other line hands the rest of the input to the csv crate. Both give
/// the same records, line numbers and errors (the line of a record is, as the csv crate reports
/// it, the line after the previous record).
pub(crate) struct Table {
    path: PathBuf,
    gz: bool,
    delimiter: u8,
    comment: Option<u8>,
    /// `Some` once the csv crate has taken over.
    rdr: Option<csv::Reader<Resume>>,
    rec: ByteRecord,
    prev: ByteRecord,
    // ----- fast splitter
    input: Input,
    buf: Vec<u8>,
    /// End of the valid data in `buf`.
    end: usize,
    /// Start of the unconsumed data.
    pos: usize,
    /// Line ends consumed (after the skipped lines).
    nl: u64,
    eof: bool,
    /// Cached search for `"` / `\r`: the first one at or after the current line is at
    /// `special` (`usize::MAX`: none before `special_end`).
    special: usize,
    special_end: usize,
    /// While a line is incomplete: no `\n` is in `pos..wait_from` (so that the line is searched
    /// again only once its end has been read).
    wait_from: usize,
    /// The current record's bytes (without line end) in `buf`, and its fields.
    cur: Range<usize>,
    fields: Vec<Field>,
    /// Data rows are scanned for numbers while they are split (see [`Table::set_numeric`]).
    numeric: bool,
    /// Bit `k`: field `k` is scanned for a number (see [`Table::set_scan_mask`]).
    scan_mask: u64,
    /// Length of the file in bytes, when it is a plain file (for [`Table::rows_hint`]).
    file_len: Option<u64>,
    prev_line: Range<usize>,
    cur_line: u64,
    // ----- both
    has_cur: bool,
    has_prev: bool,
    pending: bool,
    /// Lines before the first line the current reader sees (skipped lines; for the csv crate
    /// also the lines read by the fast splitter).
    line_offset: u64,
    labels: Vec<Option<String>>,
    n_fields: Option<usize>,
    reference: &'static str,
    header_line: u64,
}

impl fmt::Debug for Table {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Table")
            .field("path", &self.path)
            .field("gz", &self.gz)
            .field("csv_fallback", &self.rdr.is_some())
            .field("n_fields", &self.n_fields)
            .finish_non_exhaustive()
    }
}

impl Table {
    /// Open a file.
    pub(crate) fn open(path: &Path, format: Format) -> Result<Table> {
        let (input, gz) = open_file(path)?;
        let mut t = Table::new(input, path.to_path_buf(), gz, format)?;
        if !gz {
            t.file_len = std::fs::metadata(path).ok().map(|m| m.len());
        }
        Ok(t)
    }

    /// Wrap a stream; `gz` only selects the error kind for read failures.
    pub(crate) fn new(input: Input, path: PathBuf, gz: bool, format: Format) -> Result<Table> {
        let mut t = Table {
            path,
            gz,
            delimiter: format.delimiter,
            // A comment byte that is a line end never starts a comment (blank lines come first).
            comment: format.comment.filter(|&c| c != CR && c != LF),
            rdr: None,
            rec: ByteRecord::new(),
            prev: ByteRecord::new(),
            input,
            buf: vec![0; FAST_BUF],
            end: 0,
            pos: 0,
            nl: 0,
            eof: false,
            special: usize::MAX,
            special_end: 0,
            wait_from: 0,
            cur: 0..0,
            fields: Vec::with_capacity(32),
            numeric: false,
            scan_mask: u64::MAX,
            file_len: None,
            prev_line: 0..0,
            cur_line: 1,
            has_cur: false,
            has_prev: false,
            pending: false,
            line_offset: 0,
            labels: Vec::new(),
            n_fields: None,
            reference: "as in the header",
            header_line: 1,
        };
        // Skipped lines end at each '\n', whatever they hold.
        while (t.line_offset as usize) < format.skip_lines {
            match memchr::memchr(LF, &t.buf[t.pos..t.end]) {
                Some(i) => {
                    t.pos += i + 1;
                    t.line_offset += 1;
                }
                None => {
                    t.pos = t.end;
                    if t.eof {
                        break;
                    }
                    t.refill(t.pos)
                        .map_err(|e| read_error(&t.path, gz, t.line_offset + 1, &e))?;
                }
            }
        }
        // A UTF-8 byte-order mark at the start of the data is dropped (as the csv crate does).
        while t.end - t.pos < UTF8_BOM.len() && !t.eof {
            t.refill(t.pos)
                .map_err(|e| read_error(&t.path, gz, t.line_offset + 1, &e))?;
        }
        if t.buf[t.pos..t.end].starts_with(UTF8_BOM) {
            t.pos += UTF8_BOM.len();
        }
        t.header_line = t.line_offset + 1;
        if matches!(t.delimiter, QUOTE | CR | LF) {
            t.start_csv(t.pos, 0);
        }
        Ok(t)
    }

    /// Move the data from `keep` on to the front of the buffer (growing it when full) and read
    /// more. Sets `eof` at the end of the stream.
    fn refill(&mut self, keep: usize) -> std::io::Result<()> {
        if keep > 0 {
            self.buf.copy_within(keep..self.end, 0);
            self.end -= keep;
            self.pos -= keep;
            self.wait_from = self.wait_from.saturating_sub(keep);
            self.cur = self.cur.start.saturating_sub(keep)..self.cur.end.saturating_sub(keep);
            self.prev_line =
                self.prev_line.start.saturating_sub(keep)..self.prev_line.end.saturating_sub(keep);
            if self.special == usize::MAX {
                self.special_end = self.special_end.saturating_sub(keep);
            } else if let Some(p) = self.special.checked_sub(keep) {
                self.special = p;
            } else {
                // One before `keep` (already passed): search again when asked.
                self.special = usize::MAX;
                self.special_end = 0;
            }
        }
        if self.end == self.buf.len() {
            let n = self.buf.len().max(FAST_BUF);
            self.buf.resize(n * 2, 0);
        }
        loop {
            match self.input.read(&mut self.buf[self.end..]) {
                Ok(0) => {
                    self.eof = true;
                    return Ok(());
                }
                Ok(n) => {
                    self.end += n;
                    return Ok(());
                }
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => return Err(e),
            }
        }
    }

    /// The first `"` or `\r` in `s..e` (`s` never decreases between calls).
    #[inline]
    fn first_special(&mut self, s: usize, e: usize) -> Option<usize> {
        let valid = if self.special == usize::MAX {
            self.special_end >= e
        } else {
            self.special >= s
        };
        if !valid {
            self.special =
                memchr::memchr2(QUOTE, CR, &self.buf[s..self.end]).map_or(usize::MAX, |i| s + i);
            self.special_end = self.end;
        }
        (self.special < e).then_some(self.special)
    }

    /// Find the next record with the fast splitter.
    fn fast_next(&mut self) -> Result<Step> {
        let mut call_pos = self.pos;
        let call_nl = self.nl;
        // The previous record is compared with the next one (duplicates): keep it buffered.
        self.prev_line = self.cur.clone();
        loop {
            let s = self.pos;
            if self.wait_from > s && !self.eof {
                // Still no line end in the data read for this line: read on.
                let from = self.wait_from.min(self.end);
                if memchr::memchr(LF, &self.buf[from..self.end]).is_none() {
                    self.wait_from = self.end;
                    self.refill_for_line(&mut call_pos)?;
                    continue;
                }
            }
            // Data rows: split and scan in one pass, which also finds the line end.
            let first = self.buf.get(s).copied().filter(|_| s < self.end);
            if let Some(c) = first.filter(|&c| self.numeric && c != LF && c != CR) {
                if Some(c) != self.comment {
                    let mut fields = std::mem::take(&mut self.fields);
                    let j = scan_fields(
                        &self.buf,
                        s,
                        self.end,
                        self.delimiter,
                        self.scan_mask,
                        &mut fields,
                    );
                    self.fields = fields;
                    let at = self.buf.get(j).copied().filter(|_| j < self.end);
                    let after = self.buf.get(j + 1).copied().filter(|_| j + 1 < self.end);
                    let (next, terminated) = match (at, after) {
                        (Some(LF), _) => (j + 1, true),
                        // CRLF: the record ends at '\r'; its '\n' goes with the next record.
                        (Some(CR), Some(LF)) => (j + 1, false),
                        (None, _) | (Some(CR), None) if !self.eof => {
                            self.wait_from = self.end;
                            self.refill_for_line(&mut call_pos)?;
                            continue;
                        }
                        (None, _) => (j, false),
                        _ => {
                            return Ok(Step::Fallback {
                                pos: call_pos,
                                nl: call_nl,
                            })
                        }
                    };
                    if self.first_special(s, j).is_some() {
                        return Ok(Step::Fallback {
                            pos: call_pos,
                            nl: call_nl,
                        });
                    }
                    self.cur = s..j;
                    self.pos = next;
                    self.nl += u64::from(terminated);
                    self.cur_line = self.line_offset + call_nl + 1;
                    return Ok(Step::Record);
                }
            }
            let from = self.wait_from.max(s).min(self.end);
            let (e, terminated) = match memchr::memchr(LF, &self.buf[from..self.end]) {
                Some(i) => (from + i, true),
                None if !self.eof => {
                    self.wait_from = self.end;
                    self.refill_for_line(&mut call_pos)?;
                    continue;
                }
                None if s == self.end => return Ok(Step::End),
                None => (self.end, false),
            };
            let next = if terminated { e + 1 } else { e };
            let line = &self.buf[s..e];
            let comment = self.comment.is_some() && line.first() == self.comment.as_ref();
            if comment && !terminated {
                // The csv crate makes a record of one empty field from a comment that the end
                // of the input cuts off: leave that case to it.
                return Ok(Step::Fallback {
                    pos: call_pos,
                    nl: call_nl,
                });
            }
            if comment || line.is_empty() || line == [CR] {
                self.pos = next;
                self.nl += u64::from(terminated);
                continue;
            }
            let content_end = match self.first_special(s, e) {
                None => e,
                // CRLF: the record ends at '\r'; its '\n' is consumed with the next record.
                Some(p) if terminated && p + 1 == e && self.buf[p] == CR => {
                    self.cur = s..p;
                    self.pos = e;
                    self.cur_line = self.line_offset + call_nl + 1;
                    self.split_record(s, p);
                    return Ok(Step::Record);
                }
                Some(_) => {
                    return Ok(Step::Fallback {
                        pos: call_pos,
                        nl: call_nl,
                    })
                }
            };
            self.cur = s..content_end;
            self.pos = next;
            self.nl += u64::from(terminated);
            self.cur_line = self.line_offset + call_nl + 1;
            self.split_record(s, content_end);
            return Ok(Step::Record);
        }
    }

    /// Read more data while looking for the end of a line; `call_pos` (where the current call
    /// started) moves with the data.
    fn refill_for_line(&mut self, call_pos: &mut usize) -> Result<()> {
        let keep = if self.has_prev {
            self.prev_line.start.min(*call_pos)
        } else {
            *call_pos
        };
        // Every byte read so far has been consumed: the csv crate reports the line after the
        // last line end.
        self.refill(keep)
            .map_err(|e| read_error(&self.path, self.gz, self.line_offset + self.nl + 1, &e))?;
        *call_pos -= keep;
        Ok(())
    }

    /// Split the record `buf[s..e]` into fields (and scan them for numbers in numeric mode).
    #[inline]
    fn split_record(&mut self, s: usize, e: usize) {
        // A local vector: its stores cannot alias the table's fields.
        let mut fields = std::mem::take(&mut self.fields);
        if self.numeric {
            scan_fields(&self.buf, s, e, self.delimiter, self.scan_mask, &mut fields);
        } else {
            split_fields(&self.buf[s..e], s, self.delimiter, &mut fields);
        }
        self.fields = fields;
    }

    /// About how many lines the rest of a plain file holds (its length over the mean length of
    /// the lines in the buffer, a few percent over), to reserve memory for the rows; 0 when
    /// unknown (a stream, gzip, no line end read yet).
    pub(crate) fn rows_hint(&self) -> usize {
        let Some(len) = self.file_len else {
            return 0;
        };
        let data = self.buf.get(self.pos..self.end).unwrap_or(&[]);
        let lines = memchr::memchr_iter(LF, data).count();
        if lines == 0 {
            return 0;
        }
        let per_line = data.len() as f64 / lines as f64;
        (len as f64 / per_line * 1.03) as usize + 16
    }

    /// Scan only the fields whose bit is set (bit `k` for field `k`; fields from the 65th on are
    /// always scanned) for numbers; the others are parsed from their text when asked for,
    /// which gives the same values and errors. Takes effect from the next record on.
    pub(crate) fn set_scan_mask(&mut self, mask: u64) {
        self.scan_mask = mask;
    }

    /// From the next record on, scan the fields for numbers while splitting (data rows). Only
    /// for delimiters that cannot be part of a number.
    pub(crate) fn set_numeric(&mut self) {
        self.numeric = self.rdr.is_none()
            && !(self.delimiter.is_ascii_digit() || matches!(self.delimiter, b'.' | b'-'));
    }

    /// Hand the input from buffer offset `pos` on to the csv crate; `nl` line ends were consumed
    /// before `pos`.
    fn start_csv(&mut self, pos: usize, nl: u64) {
        let head = self.buf.get(pos..self.end).unwrap_or(&[]).to_vec();
        let rest = std::mem::replace(&mut self.input, Box::new(std::io::empty()));
        let resume = Resume {
            head,
            at: 0,
            first: true,
            rest,
        };
        self.line_offset += nl;
        self.rdr = Some(
            csv::ReaderBuilder::new()
                .has_headers(false)
                .flexible(true)
                .delimiter(self.delimiter)
                .comment(self.comment)
                .buffer_capacity(BUF_CAP)
                .from_reader(resume),
        );
        self.buf = Vec::new();
        self.end = 0;
        self.pos = 0;
        self.fields.clear();
        self.numeric = false;
    }

    /// The file name used in messages.
    pub(crate) fn path(&self) -> &Path {
        &self.path
    }

    /// Read the header row: column names, trimmed, BOM removed. Error on an empty file.
    pub(crate) fn read_header(&mut self) -> Result<Vec<String>> {
        if !self.next_record()? {
            return Err(IoError::EmptyFile {
                path: self.path.clone(),
                expected: "a header row".into(),
            });
        }
        self.header_line = self.line();
        let mut names: Vec<String> = (0..self.len())
            .map(|i| String::from_utf8_lossy(self.field(i)).into_owned())
            .collect();
        if let Some(first) = names.first_mut() {
            if let Some(stripped) = first.strip_prefix('\u{feff}') {
                *first = stripped.trim().to_string();
            }
        }
        self.n_fields = Some(names.len());
        self.reference = "as in the header";
        self.labels = names
            .iter()
            .map(|n| if n.is_empty() { None } else { Some(n.clone()) })
            .collect();
        // The header is not a data row: never compare the first data row with it.
        self.has_cur = false;
        Ok(names)
    }

    /// For a header-less table: read the first data row now (kept pending for the next
    /// `next_record`) to learn the field count. Error on an empty file.
    pub(crate) fn peek_first_row(&mut self) -> Result<usize> {
        if !self.next_record()? {
            return Err(IoError::EmptyFile {
                path: self.path.clone(),
                expected: "data rows".into(),
            });
        }
        self.header_line = self.line();
        self.pending = true;
        let n = self.len();
        self.n_fields = Some(n);
        self.reference = "as in the first row";
        Ok(n)
    }

    /// The line of the header (or of the first row of a header-less table).
    pub(crate) fn header_line(&self) -> u64 {
        self.header_line
    }

    /// Set the label used in messages for a field index (header-less tables).
    pub(crate) fn set_label(&mut self, idx: usize, label: String) {
        if self.labels.len() <= idx {
            self.labels.resize(idx.saturating_add(1), None);
        }
        if let Some(slot) = self.labels.get_mut(idx) {
            if slot.is_none() {
                *slot = Some(label);
            }
        }
    }

    /// Advance to the next record. `Ok(false)` at the end of the input.
    pub(crate) fn next_record(&mut self) -> Result<bool> {
        if self.pending {
            self.pending = false;
            return Ok(true);
        }
        self.has_prev = self.has_cur;
        if self.rdr.is_none() {
            match self.fast_next() {
                Ok(Step::Record) => {
                    self.has_cur = true;
                    return Ok(true);
                }
                Ok(Step::End) => {
                    self.has_cur = false;
                    return Ok(false);
                }
                Ok(Step::Fallback { pos, nl }) => {
                    // The previous record, for the duplicate check of the next one.
                    self.prev.clear();
                    if self.has_prev {
                        let line = self.buf.get(self.prev_line.clone()).unwrap_or(&[]);
                        for f in line.split(|&b| b == self.delimiter) {
                            self.prev.push_field(f);
                        }
                    }
                    self.start_csv(pos, nl);
                }
                Err(e) => {
                    self.has_cur = false;
                    return Err(e);
                }
            }
        } else {
            std::mem::swap(&mut self.rec, &mut self.prev);
        }
        let Some(rdr) = self.rdr.as_mut() else {
            return Ok(false);
        };
        match rdr.read_byte_record(&mut self.rec) {
            Ok(more) => {
                self.has_cur = more;
                Ok(more)
            }
            Err(e) => {
                self.has_cur = false;
                let line = rdr.position().line() + self.line_offset;
                Err(match e.kind() {
                    csv::ErrorKind::Io(ioe) => read_error(&self.path, self.gz, line, ioe),
                    _ => IoError::Read {
                        path: self.path.clone(),
                        line,
                        message: e.to_string(),
                    },
                })
            }
        }
    }

    /// 1-based line of the current record.
    pub(crate) fn line(&self) -> u64 {
        match &self.rdr {
            None => self.cur_line,
            Some(rdr) => {
                self.rec
                    .position()
                    .map_or_else(|| rdr.position().line(), |p| p.line())
                    + self.line_offset
            }
        }
    }

    /// Number of fields in the current record.
    #[inline]
    pub(crate) fn len(&self) -> usize {
        match self.rdr {
            None => self.fields.len(),
            Some(_) => self.rec.len(),
        }
    }

    /// Check that the current record has the expected number of fields.
    #[inline]
    pub(crate) fn check_field_count(&self) -> Result<()> {
        if let Some(n) = self.n_fields {
            let found = self.len();
            if found != n {
                return Err(self.field_count_error(n, found));
            }
        }
        Ok(())
    }

    #[cold]
    fn field_count_error(&self, n: usize, found: usize) -> IoError {
        IoError::FieldCount {
            path: self.path.clone(),
            line: self.line(),
            col: found.min(n) as u64 + 1,
            expected: n,
            found,
            reference: self.reference.into(),
        }
    }

    /// Buffer offsets of field `idx` (fast splitter; `(0, 0)` if absent).
    #[inline]
    fn bounds(&self, idx: usize) -> (usize, usize) {
        let Some(f) = self.fields.get(idx) else {
            return (0, 0);
        };
        let a = match idx.checked_sub(1) {
            None => self.cur.start,
            Some(p) => self.fields.get(p).map_or(0, |f| f.next),
        };
        (a, f.next - 1)
    }

    /// The untrimmed bytes of field `idx` (empty if absent).
    #[inline]
    fn raw_field(&self, idx: usize) -> &[u8] {
        match self.rdr {
            None => {
                let (a, b) = self.bounds(idx);
                self.buf.get(a..b).unwrap_or(&[])
            }
            Some(_) => self.rec.get(idx).unwrap_or(&[]),
        }
    }

    /// The trimmed bytes of field `idx` (empty if absent).
    #[inline]
    pub(crate) fn field(&self, idx: usize) -> &[u8] {
        self.raw_field(idx).trim_ascii()
    }

    /// Whether field `idx` is empty.
    #[inline]
    pub(crate) fn is_empty_at(&self, idx: usize) -> bool {
        match self.fields.get(idx) {
            Some(f) if f.kind == FIELD_NUMBER => false,
            Some(f) if f.kind == FIELD_EMPTY => true,
            _ => self.field(idx).is_empty(),
        }
    }

    /// Field `idx` as a number; `Ok(None)` when empty.
    #[inline]
    fn parse_at(&self, idx: usize) -> std::result::Result<Option<f64>, ()> {
        match self.fields.get(idx) {
            Some(f) if f.kind == FIELD_NUMBER => return Ok(Some(f.val)),
            Some(f) if f.kind == FIELD_EMPTY => return Ok(None),
            _ => {}
        }
        let b = self.field(idx);
        if b.is_empty() {
            return Ok(None);
        }
        parse_f64(b).map(Some).ok_or(())
    }

    /// The fields `idx` when all of them are plain numbers (found by the numeric scan); `None`
    /// otherwise (then read them one by one, which gives the exact errors).
    #[inline]
    pub(crate) fn numbers<const N: usize>(&self, idx: [usize; N]) -> Option<[f64; N]> {
        let mut out = [0.0; N];
        for (o, &i) in out.iter_mut().zip(idx.iter()) {
            match self.fields.get(i) {
                Some(f) if f.kind == FIELD_NUMBER => *o = f.val,
                _ => return None,
            }
        }
        Some(out)
    }

    /// Field `idx` as a number.
    #[inline]
    pub(crate) fn f64_at(&self, idx: usize) -> Result<f64> {
        match self.parse_at(idx) {
            Ok(Some(v)) => Ok(v),
            _ => Err(self.bad(idx, "a number")),
        }
    }

    /// Field `idx` as a number, `None` when empty.
    #[inline]
    pub(crate) fn opt_f64_at(&self, idx: usize) -> Result<Option<f64>> {
        self.parse_at(idx)
            .map_err(|()| self.bad(idx, "a number or an empty field"))
    }

    /// Three fields as a vector.
    #[inline]
    pub(crate) fn vec3_at(&self, idx: [usize; 3]) -> Result<[f64; 3]> {
        Ok([
            self.f64_at(idx[0])?,
            self.f64_at(idx[1])?,
            self.f64_at(idx[2])?,
        ])
    }

    /// A group of fields that are either all empty (`None`) or all numbers.
    #[inline]
    pub(crate) fn opt_group<const N: usize>(&self, idx: [usize; N]) -> Result<Option<[f64; N]>> {
        let mut out = [0.0; N];
        let mut n_empty = 0usize;
        for (o, &i) in out.iter_mut().zip(idx.iter()) {
            match self.parse_at(i) {
                Ok(Some(v)) => *o = v,
                Ok(None) => n_empty += 1,
                Err(()) => {
                    // Reported below in field order, after the emptiness of the group is known.
                    n_empty = usize::MAX;
                    break;
                }
            }
        }
        if n_empty == 0 {
            return Ok(Some(out));
        }
        self.opt_group_slow(idx)
    }

    /// [`Table::opt_group`] for a group with an empty or a bad field.
    #[cold]
    fn opt_group_slow<const N: usize>(&self, idx: [usize; N]) -> Result<Option<[f64; N]>> {
        if idx.iter().all(|&i| self.is_empty_at(i)) {
            return Ok(None);
        }
        let mut out = [0.0; N];
        for (o, &i) in out.iter_mut().zip(idx.iter()) {
            if self.is_empty_at(i) {
                return Err(self.bad(
                    i,
                    "a number (the fields of this group are all filled or all empty)",
                ));
            }
            *o = self.f64_at(i)?;
        }
        Ok(Some(out))
    }

    /// A "bad field" error for field `idx` of the current record.
    #[cold]
    pub(crate) fn bad(&self, idx: usize, expected: &str) -> IoError {
        IoError::BadField {
            path: self.path.clone(),
            line: self.line(),
            col: idx as u64 + 1,
            column: self.labels.get(idx).cloned().flatten(),
            expected: expected.into(),
            found: shorten(self.field(idx)),
        }
    }

    /// Whether the current record equals the previous data record (cheap check on the time field
    /// first).
    #[inline]
    pub(crate) fn is_duplicate(&self, time_idx: usize) -> bool {
        if !self.has_prev {
            return false;
        }
        match self.rdr {
            // Same bytes between the line ends ⇔ same fields (no quoting on these lines).
            None => {
                self.prev_line.len() == self.cur.len()
                    && self.buf.get(self.prev_line.clone()) == self.buf.get(self.cur.clone())
            }
            Some(_) => self.rec.get(time_idx) == self.prev.get(time_idx) && self.rec == self.prev,
        }
    }
}

fn read_error(path: &Path, gz: bool, line: u64, e: &std::io::Error) -> IoError {
    if gz {
        IoError::Gzip {
            path: path.to_path_buf(),
            line,
            message: e.to_string(),
        }
    } else {
        IoError::Read {
            path: path.to_path_buf(),
            line,
            message: e.to_string(),
        }
    }
}

/// Find a column by exact (trimmed) name.
pub(crate) fn find_col(names: &[String], name: &str) -> Option<usize> {
    names.iter().position(|n| n == name)
}

/// Find a required column.
pub(crate) fn require_col(table: &Table, names: &[String], name: &str) -> Result<usize> {
    find_col(names, name).ok_or_else(|| IoError::MissingColumn {
        path: table.path().to_path_buf(),
        line: table.header_line(),
        column: name.to_string(),
        found: names.to_vec(),
    })
}

/// Find three columns `prefix_x`, `_y`, `_z` (or the given names) that are all required.
pub(crate) fn require3(table: &Table, names: &[String], cols: [&str; 3]) -> Result<[usize; 3]> {
    Ok([
        require_col(table, names, cols[0])?,
        require_col(table, names, cols[1])?,
        require_col(table, names, cols[2])?,
    ])
}

/// Three optional columns: all absent → `None`; some present → the others are required.
pub(crate) fn optional3(
    table: &Table,
    names: &[String],
    cols: [&str; 3],
) -> Result<Option<[usize; 3]>> {
    if cols.iter().all(|c| find_col(names, c).is_none()) {
        return Ok(None);
    }
    require3(table, names, cols).map(Some)
}

/// One parsed row.
pub(crate) struct Parsed<R> {
    pub row: R,
    pub t_s: f64,
    pub non_finite: bool,
}

impl Parsed<crate::rows::ImuRow> {
    /// An IMU row, non-finite when its time or any value is.
    pub(crate) fn imu(row: crate::rows::ImuRow) -> Self {
        let non_finite = !row.t_s.is_finite()
            || any_non_finite(&row.gyr_rad_s)
            || any_non_finite(&row.acc_m_s2)
            || row.mag.is_some_and(|m| any_non_finite(&m));
        Parsed {
            t_s: row.t_s,
            non_finite,
            row,
        }
    }
}

impl Parsed<crate::rows::GnssRow> {
    /// A GNSS row, non-finite when its time, velocity or any position value given is.
    pub(crate) fn gnss(row: crate::rows::GnssRow) -> Self {
        let non_finite = !row.t_s.is_finite()
            || any_non_finite(&row.vel_ned_m_s)
            || [row.lat_deg, row.lon_deg, row.alt_m]
                .iter()
                .any(|v| v.is_some_and(|x| !x.is_finite()));
        Parsed {
            t_s: row.t_s,
            non_finite,
            row,
        }
    }
}

/// Turns the current record of a table into a row.
pub(crate) trait RowParser {
    type Row;
    /// Index of the time field (for the duplicate check).
    fn time_index(&self) -> usize;
    /// Parse the current record; `Ok(None)` skips the record silently.
    fn parse(&self, table: &Table) -> Result<Option<Parsed<Self::Row>>>;
    /// The fields [`RowParser::parse`] reads, as a mask for [`Table::set_scan_mask`]
    /// (default: all).
    fn scan_mask(&self) -> u64 {
        u64::MAX
    }
}

/// The scan mask of these columns (see [`Table::set_scan_mask`]).
pub(crate) fn mask_of(cols: impl IntoIterator<Item = usize>) -> u64 {
    cols.into_iter()
        .filter(|&c| c < 64)
        .fold(0, |m, c| m | (1u64 << c))
}

/// The generic reading loop: field-count check, parsing, time checks, error policy.
pub(crate) struct Engine<P> {
    pub table: Table,
    pub parser: P,
    pub check: TimeCheck,
    skip_bad: bool,
    require_rows: bool,
    done: bool,
    last_fault: TimeFault,
}

impl<P: fmt::Debug> fmt::Debug for Engine<P> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Engine")
            .field("table", &self.table)
            .field("parser", &self.parser)
            .field("report", self.check.report())
            .field("done", &self.done)
            .finish_non_exhaustive()
    }
}

impl<P: RowParser> Engine<P> {
    pub(crate) fn new(mut table: Table, parser: P, opts: &ReadOptions, require_rows: bool) -> Self {
        table.set_numeric();
        table.set_scan_mask(parser.scan_mask());
        let check = TimeCheck::new(table.path().to_path_buf(), opts);
        Engine {
            table,
            parser,
            check,
            skip_bad: opts.skip_bad_rows,
            require_rows,
            done: false,
            last_fault: TimeFault::None,
        }
    }

    pub(crate) fn last_fault(&self) -> TimeFault {
        self.last_fault
    }

    pub(crate) fn report(&self) -> &ReadReport {
        self.check.report()
    }

    pub(crate) fn into_report(self) -> ReadReport {
        self.check.into_report()
    }

    pub(crate) fn next_tagged(&mut self) -> Option<Result<(P::Row, TimeFault)>> {
        if self.done {
            return None;
        }
        loop {
            match self.table.next_record() {
                Ok(true) => {}
                Ok(false) => {
                    self.done = true;
                    let r = self.check.report();
                    if self.require_rows && r.rows == 0 && r.dropped_total == 0 {
                        return Some(Err(IoError::NoDataRows {
                            path: self.table.path().to_path_buf(),
                            line: self.table.header_line() + 1,
                        }));
                    }
                    return None;
                }
                Err(e) => {
                    self.done = true;
                    return Some(Err(e));
                }
            }
            let line = self.table.line();
            let parsed = self
                .table
                .check_field_count()
                .and_then(|()| self.parser.parse(&self.table));
            match parsed {
                Ok(Some(p)) => {
                    let dup = self.table.is_duplicate(self.parser.time_index());
                    let fault = self.check.check(line, p.t_s, dup);
                    if p.non_finite {
                        self.check.note_non_finite();
                    }
                    self.last_fault = fault;
                    return Some(Ok((p.row, fault)));
                }
                Ok(None) => continue,
                Err(e) => {
                    let droppable =
                        matches!(e, IoError::BadField { .. } | IoError::FieldCount { .. });
                    if self.skip_bad && droppable {
                        self.check.note_dropped(line, e.to_string());
                        continue;
                    }
                    self.done = true;
                    return Some(Err(e));
                }
            }
        }
    }
}

/// Whether any of the values is NaN or infinite.
#[inline]
pub(crate) fn any_non_finite(v: &[f64]) -> bool {
    v.iter().any(|x| !x.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small deterministic generator (xorshift) for the tests.
    struct Gen(u64);
    impl Gen {
        fn next(&mut self) -> u64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            self.0
        }
        fn below(&mut self, n: u64) -> u64 {
            self.next() % n
        }
    }

    fn same(a: Option<f64>, b: Option<f64>) -> bool {
        match (a, b) {
            (Some(x), Some(y)) => x.to_bits() == y.to_bits(),
            (None, None) => true,
            _ => false,
        }
    }

    /// A field's end found eight bytes at a time is the first delimiter, `\n` or `\r` (or the
    /// limit), and a scan mask changes no field's bounds, only which values are taken on the way.
    #[test]
    fn field_end_and_scan_mask_keep_the_field_bounds() {
        let mut g = Gen(0x2545_f491_4f6c_dd1d);
        let alphabet = b"0123456789.-e,;,\r\n x";
        for _ in 0..50_000 {
            let len = g.below(40) as usize;
            let buf: Vec<u8> = (0..len)
                .map(|_| alphabet[g.below(alphabet.len() as u64) as usize])
                .collect();
            let delim = if g.below(2) == 0 { b',' } else { b';' };
            let start = g.below(len as u64 + 1) as usize;
            let limit = start + g.below((len - start) as u64 + 1) as usize;
            let slow = (start..limit)
                .find(|&j| matches!(buf[j], b'\n' | b'\r') || buf[j] == delim)
                .unwrap_or(limit);
            assert_eq!(
                field_end(&buf, start, limit, delim),
                slow,
                "{buf:?} {start} {limit}"
            );
            let (mut all, mut some) = (Vec::new(), Vec::new());
            let mask = g.next();
            let end_all = scan_fields(&buf, start, limit, delim, u64::MAX, &mut all);
            let end_some = scan_fields(&buf, start, limit, delim, mask, &mut some);
            assert_eq!(end_all, end_some);
            assert_eq!(all.len(), some.len());
            for (k, (a, b)) in all.iter().zip(&some).enumerate() {
                assert_eq!(a.next, b.next, "field {k} of {buf:?}");
                if (mask >> k) & 1 == 1 {
                    assert_eq!((a.kind, a.val.to_bits()), (b.kind, b.val.to_bits()));
                } else {
                    // unscanned: empty or parsed from the text on demand
                    assert_eq!(b.kind == FIELD_EMPTY, a.kind == FIELD_EMPTY, "field {k}");
                }
            }
        }
    }

    /// The fast spelling gives bit for bit what the general parser gives, for every string it
    /// accepts, also with digits in the bytes after the field.
    #[test]
    fn plain_parser_matches_general_parser() {
        let mut g = Gen(0x9e37_79b9_7f4a_7c15);
        let alphabet = b"0123456789012345678901234567890123456789.-eE+ x";
        let mut accepted = 0;
        let mut accepted_short = 0;
        for n in 0..400_000u64 {
            let mut s: Vec<u8> = Vec::new();
            match n % 4 {
                0 => {
                    for _ in 0..g.below(24) {
                        s.push(alphabet[g.below(alphabet.len() as u64) as usize]);
                    }
                }
                1 => {
                    // [-]d+.d+ with up to 21 digits
                    if g.below(2) == 0 {
                        s.push(b'-');
                    }
                    let d = 1 + g.below(21) as usize;
                    let p = g.below(d as u64 + 1) as usize;
                    for k in 0..d {
                        if k == p {
                            s.push(b'.');
                        }
                        s.push(b'0' + g.below(10) as u8);
                    }
                    if g.below(4) == 0 {
                        s.extend(format!("e{}", g.below(60) as i64 - 30).bytes());
                    }
                }
                2 => s.extend(
                    format!("{:.9}", (g.next() as f64 / u64::MAX as f64 - 0.5) * 20.0).bytes(),
                ),
                _ => s.extend(format!("{:e}", f64::from_bits(g.next() >> 2)).bytes()),
            }
            let text = String::from_utf8_lossy(&s).into_owned();
            let general = parse_general(&s);
            let plain = parse_plain(&s);
            if plain.is_some() {
                accepted += 1;
                assert!(same(plain, general), "{text:?}: {plain:?} vs {general:?}");
            }
            assert!(same(parse_f64(&s), general), "{text:?}");
            // After the field's end come other bytes (digits, signs, dots): not part of it.
            let mut padded = vec![b'-'; 3];
            padded.extend(&s);
            for _ in 0..20 {
                padded.push(alphabet[g.below(alphabet.len() as u64) as usize]);
            }
            // The scan stops at the field's end (digits may follow it) or at a delimiter.
            if let Some((m, f, end)) = scan_number(&padded, 3, 3 + s.len(), b',') {
                assert_eq!(end, 3 + s.len(), "{text:?}");
                assert!(
                    same(Some(scaled(m, f)), general),
                    "{text:?}: {m} {f} vs {general:?}"
                );
            }
            padded.insert(3 + s.len(), b',');
            if let Some((m, f, end)) = scan_number(&padded, 3, padded.len(), b',') {
                accepted_short += 1;
                assert_eq!(end, 3 + s.len(), "{text:?} then ','");
                assert!(same(Some(scaled(m, f)), general), "{text:?} then ','");
            }
            assert!(
                same(parse_f64(&padded[3..3 + s.len()]), general),
                "{text:?} padded"
            );
        }
        assert!(accepted > 100_000, "{accepted}");
        assert!(accepted_short > 100_000, "{accepted_short}");
    }
}
