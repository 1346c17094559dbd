//! Internal: a CSV source over plain or gzip input with positions for error messages, and the
//! generic row engine that the public readers are built on.

use std::fmt;
use std::fs::File;
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};

use csv::ByteRecord;
use flate2::read::MultiGzDecoder;

use crate::error::{shorten, IoError, Result};
use crate::time::{ReadOptions, ReadReport, TimeCheck, TimeFault};

/// Boxed input stream.
pub(crate) type Input = Box<dyn Read + Send>;

const BUF_CAP: usize = 1 << 16;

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
    match fast_float2::parse::<f64, _>(b) {
        Ok(v) => Some(v),
        // Rare spellings (e.g. a leading '+', "infinity") go through the standard parser.
        Err(_) => std::str::from_utf8(b).ok()?.parse::<f64>().ok(),
    }
}

/// A CSV table being read record by record.
pub(crate) struct Table {
    path: PathBuf,
    rdr: csv::Reader<Input>,
    rec: ByteRecord,
    prev: ByteRecord,
    has_cur: bool,
    has_prev: bool,
    pending: bool,
    line_offset: u64,
    gz: bool,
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
            .field("n_fields", &self.n_fields)
            .finish_non_exhaustive()
    }
}

impl Table {
    /// Open a file.
    pub(crate) fn open(path: &Path, format: Format) -> Result<Table> {
        let (input, gz) = open_file(path)?;
        Table::new(input, path.to_path_buf(), gz, format)
    }

    /// Wrap a stream; `gz` only selects the error kind for read failures.
    pub(crate) fn new(input: Input, path: PathBuf, gz: bool, format: Format) -> Result<Table> {
        let mut line_offset = 0u64;
        let input: Input = if format.skip_lines > 0 {
            let mut br = BufReader::with_capacity(BUF_CAP, input);
            while (line_offset as usize) < format.skip_lines {
                let buf = br
                    .fill_buf()
                    .map_err(|e| read_error(&path, gz, line_offset + 1, &e))?;
                if buf.is_empty() {
                    break;
                }
                match buf.iter().position(|&b| b == b'\n') {
                    Some(i) => {
                        br.consume(i + 1);
                        line_offset += 1;
                    }
                    None => {
                        let n = buf.len();
                        br.consume(n);
                    }
                }
            }
            Box::new(br)
        } else {
            input
        };
        let rdr = csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .delimiter(format.delimiter)
            .comment(format.comment)
            .buffer_capacity(BUF_CAP)
            .from_reader(input);
        Ok(Table {
            path,
            rdr,
            rec: ByteRecord::new(),
            prev: ByteRecord::new(),
            has_cur: false,
            has_prev: false,
            pending: false,
            line_offset,
            gz,
            labels: Vec::new(),
            n_fields: None,
            reference: "as in the header",
            header_line: line_offset + 1,
        })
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
        let mut names: Vec<String> = self
            .rec
            .iter()
            .map(|f| String::from_utf8_lossy(f.trim_ascii()).into_owned())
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
        let n = self.rec.len();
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
        std::mem::swap(&mut self.rec, &mut self.prev);
        self.has_prev = self.has_cur;
        match self.rdr.read_byte_record(&mut self.rec) {
            Ok(more) => {
                self.has_cur = more;
                Ok(more)
            }
            Err(e) => {
                self.has_cur = false;
                let line = self.rdr.position().line() + self.line_offset;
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
        self.rec
            .position()
            .map_or_else(|| self.rdr.position().line(), |p| p.line())
            + self.line_offset
    }

    /// Number of fields in the current record.
    pub(crate) fn len(&self) -> usize {
        self.rec.len()
    }

    /// Check that the current record has the expected number of fields.
    pub(crate) fn check_field_count(&self) -> Result<()> {
        if let Some(n) = self.n_fields {
            let found = self.rec.len();
            if found != n {
                return Err(IoError::FieldCount {
                    path: self.path.clone(),
                    line: self.line(),
                    col: found.min(n) as u64 + 1,
                    expected: n,
                    found,
                    reference: self.reference.into(),
                });
            }
        }
        Ok(())
    }

    /// The trimmed bytes of field `idx` (empty if absent).
    #[inline]
    pub(crate) fn field(&self, idx: usize) -> &[u8] {
        self.rec.get(idx).unwrap_or(&[]).trim_ascii()
    }

    /// Whether field `idx` is empty.
    #[inline]
    pub(crate) fn is_empty_at(&self, idx: usize) -> bool {
        self.field(idx).is_empty()
    }

    /// Field `idx` as a number.
    #[inline]
    pub(crate) fn f64_at(&self, idx: usize) -> Result<f64> {
        parse_f64(self.field(idx)).ok_or_else(|| self.bad(idx, "a number"))
    }

    /// Field `idx` as a number, `None` when empty.
    #[inline]
    pub(crate) fn opt_f64_at(&self, idx: usize) -> Result<Option<f64>> {
        let b = self.field(idx);
        if b.is_empty() {
            return Ok(None);
        }
        parse_f64(b)
            .map(Some)
            .ok_or_else(|| self.bad(idx, "a number or an empty field"))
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
    pub(crate) fn opt_group<const N: usize>(&self, idx: [usize; N]) -> Result<Option<[f64; N]>> {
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
        self.has_prev && self.rec.get(time_idx) == self.prev.get(time_idx) && self.rec == self.prev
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

/// Turns the current record of a table into a row.
pub(crate) trait RowParser {
    type Row;
    /// Index of the time field (for the duplicate check).
    fn time_index(&self) -> usize;
    /// Parse the current record; `Ok(None)` skips the record silently.
    fn parse(&self, table: &Table) -> Result<Option<Parsed<Self::Row>>>;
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
    pub(crate) fn new(table: Table, parser: P, opts: &ReadOptions, require_rows: bool) -> Self {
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
