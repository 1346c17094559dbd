//! Readers for the recording layout of `shared/data/README.md`: a folder with `imu.csv`,
//! optional `gnss.csv` and `truth.csv` (each plain or `.csv.gz`) and `meta.json`.

use std::fs;
use std::io::Read;
use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::error::{IoError, Result};
use crate::rows::{GnssRow, ImuRow, TruthRow};
use crate::table::{
    any_non_finite, find_col, mask_of, optional3, require3, require_col, Engine, Format, Parsed,
    RowParser, Table,
};
use crate::time::{ReadOptions, ReadReport, TimeFault};

/// A reader that can tag each row with its [`TimeFault`] and report what it found.
pub trait TaggedRows {
    /// The row type.
    type Row;

    /// The next row together with its time fault; `None` at the end. After an error the reader
    /// is finished (it returns `None`).
    fn next_tagged(&mut self) -> Option<Result<(Self::Row, TimeFault)>>;

    /// The report so far.
    fn report(&self) -> &ReadReport;

    /// The finished report.
    fn into_report(self) -> ReadReport;

    /// About how many rows are left to read (to reserve memory); 0 when unknown.
    fn rows_hint(&self) -> usize {
        0
    }

    /// An iterator over `(row, fault)` pairs.
    fn with_faults(self) -> WithFaults<Self>
    where
        Self: Sized,
    {
        WithFaults(self)
    }

    /// Read everything into memory (for small data): all rows and the report.
    fn read_all(mut self) -> Result<(Vec<Self::Row>, ReadReport)>
    where
        Self: Sized,
    {
        let mut rows = Vec::with_capacity(self.rows_hint());
        while let Some(r) = self.next_tagged() {
            rows.push(r?.0);
        }
        Ok((rows, self.into_report()))
    }
}

/// Iterator adapter yielding `(row, fault)` pairs, see [`TaggedRows::with_faults`].
#[derive(Debug)]
pub struct WithFaults<R>(R);

impl<R: TaggedRows> WithFaults<R> {
    /// The report so far.
    pub fn report(&self) -> &ReadReport {
        self.0.report()
    }

    /// The wrapped reader.
    pub fn into_inner(self) -> R {
        self.0
    }
}

impl<R: TaggedRows> Iterator for WithFaults<R> {
    type Item = Result<(R::Row, TimeFault)>;
    fn next(&mut self) -> Option<Self::Item> {
        self.0.next_tagged()
    }
}

/// `last_fault`, `Iterator` and [`TaggedRows`] for a reader wrapping an `Engine`.
macro_rules! engine_reader_impls {
    ($reader:ident, $row:ty) => {
        impl $reader {
            /// The time fault of the row returned last.
            pub fn last_fault(&self) -> TimeFault {
                self.0.last_fault()
            }
        }

        impl Iterator for $reader {
            type Item = Result<$row>;
            fn next(&mut self) -> Option<Self::Item> {
                self.0.next_tagged().map(|r| r.map(|(row, _)| row))
            }
        }

        impl TaggedRows for $reader {
            type Row = $row;
            fn next_tagged(&mut self) -> Option<Result<($row, TimeFault)>> {
                self.0.next_tagged()
            }
            fn report(&self) -> &ReadReport {
                self.0.report()
            }
            fn into_report(self) -> ReadReport {
                self.0.into_report()
            }
            fn rows_hint(&self) -> usize {
                self.0.table.rows_hint()
            }
        }
    };
}
pub(crate) use engine_reader_impls;

/// [`engine_reader_impls`] plus `open`, `open_with` and `from_reader` for a reader with a
/// `from_table(Table, &ReadOptions)` constructor.
macro_rules! reader_impls {
    ($reader:ident, $row:ty) => {
        impl $reader {
            /// Open a file (plain, or gzip when the name ends in `.gz` or the content is gzip)
            /// with default options.
            pub fn open(path: impl AsRef<Path>) -> Result<Self> {
                Self::open_with(path, &ReadOptions::default())
            }

            /// Open a file with options.
            pub fn open_with(path: impl AsRef<Path>, opts: &ReadOptions) -> Result<Self> {
                let table = Table::open(path.as_ref(), Format::default())?;
                Self::from_table(table, opts)
            }

            /// Read from any stream of plain CSV text; `name` is used in messages.
            pub fn from_reader<R: Read + Send + 'static>(
                reader: R,
                name: impl Into<PathBuf>,
                opts: &ReadOptions,
            ) -> Result<Self> {
                let table = Table::new(Box::new(reader), name.into(), false, Format::default())?;
                Self::from_table(table, opts)
            }
        }

        $crate::recording::engine_reader_impls!($reader, $row);
    };
}
pub(crate) use reader_impls;

// ---------------------------------------------------------------------------------------------
// imu.csv

#[derive(Debug)]
struct ImuCols {
    t: usize,
    gyr: [usize; 3],
    acc: [usize; 3],
    mag: Option<[usize; 3]>,
}

impl RowParser for ImuCols {
    type Row = ImuRow;
    fn time_index(&self) -> usize {
        self.t
    }
    fn parse(&self, tb: &Table) -> Result<Option<Parsed<ImuRow>>> {
        let [g, a] = [self.gyr, self.acc];
        let (t_s, gyr_rad_s, acc_m_s2) =
            match tb.numbers([self.t, g[0], g[1], g[2], a[0], a[1], a[2]]) {
                Some([t, g0, g1, g2, a0, a1, a2]) => (t, [g0, g1, g2], [a0, a1, a2]),
                None => (tb.f64_at(self.t)?, tb.vec3_at(g)?, tb.vec3_at(a)?),
            };
        let mag = match self.mag {
            Some(m) => match tb.numbers(m) {
                Some(v) => Some(v),
                None => tb.opt_group(m)?,
            },
            None => None,
        };
        Ok(Some(Parsed::imu(ImuRow {
            t_s,
            gyr_rad_s,
            acc_m_s2,
            mag,
        })))
    }
    fn scan_mask(&self) -> u64 {
        let mag = self.mag.into_iter().flatten();
        mask_of(
            [self.t]
                .into_iter()
                .chain(self.gyr)
                .chain(self.acc)
                .chain(mag),
        )
    }
}

/// Streaming reader of `imu.csv`: columns `t_s, gyr_x, gyr_y, gyr_z, acc_x, acc_y, acc_z` and
/// optionally `mag_x, mag_y, mag_z`, found by name in any order (extra columns are ignored).
///
/// A file with a header but no data row is an error ([`IoError::NoDataRows`]).
#[derive(Debug)]
pub struct ImuReader(Engine<ImuCols>);

impl ImuReader {
    fn from_table(mut table: Table, opts: &ReadOptions) -> Result<Self> {
        let names = table.read_header()?;
        let cols = ImuCols {
            t: require_col(&table, &names, "t_s")?,
            gyr: require3(&table, &names, ["gyr_x", "gyr_y", "gyr_z"])?,
            acc: require3(&table, &names, ["acc_x", "acc_y", "acc_z"])?,
            mag: optional3(&table, &names, ["mag_x", "mag_y", "mag_z"])?,
        };
        Ok(ImuReader(Engine::new(table, cols, opts, true)))
    }

    /// Whether the file has magnetometer columns (and they are read).
    pub fn has_mag(&self) -> bool {
        self.0.parser.mag.is_some()
    }

    /// Ignore the magnetometer columns from now on, as extra columns are (rows carry
    /// `mag: None`, the columns are neither parsed nor checked): for callers that do not use
    /// them. Call it before reading.
    pub fn without_mag(mut self) -> Self {
        self.0.parser.mag = None;
        let mask = self.0.parser.scan_mask();
        self.0.table.set_scan_mask(mask);
        self
    }
}

reader_impls!(ImuReader, ImuRow);

// ---------------------------------------------------------------------------------------------
// gnss.csv

#[derive(Debug)]
struct GnssCols {
    t: usize,
    vel: [usize; 3],
    lat: Option<usize>,
    lon: Option<usize>,
    alt: Option<usize>,
}

impl RowParser for GnssCols {
    type Row = GnssRow;
    fn time_index(&self) -> usize {
        self.t
    }
    fn parse(&self, tb: &Table) -> Result<Option<Parsed<GnssRow>>> {
        let v = self.vel;
        let (t_s, vel_ned_m_s) = match tb.numbers([self.t, v[0], v[1], v[2]]) {
            Some([t, v0, v1, v2]) => (t, [v0, v1, v2]),
            None => (tb.f64_at(self.t)?, tb.vec3_at(v)?),
        };
        let opt = |i: Option<usize>| -> Result<Option<f64>> {
            match i {
                Some(i) => tb.opt_f64_at(i),
                None => Ok(None),
            }
        };
        let lat_deg = opt(self.lat)?;
        let lon_deg = opt(self.lon)?;
        let alt_m = opt(self.alt)?;
        Ok(Some(Parsed::gnss(GnssRow {
            t_s,
            vel_ned_m_s,
            lat_deg,
            lon_deg,
            alt_m,
        })))
    }
    fn scan_mask(&self) -> u64 {
        let opt = [self.lat, self.lon, self.alt].into_iter().flatten();
        mask_of([self.t].into_iter().chain(self.vel).chain(opt))
    }
}

/// Streaming reader of `gnss.csv`: columns `t_s, vel_n, vel_e, vel_d` and optionally
/// `lat_deg, lon_deg, alt_m` (empty fields → `None`). Zero data rows are allowed.
#[derive(Debug)]
pub struct GnssReader(Engine<GnssCols>);

impl GnssReader {
    fn from_table(mut table: Table, opts: &ReadOptions) -> Result<Self> {
        let names = table.read_header()?;
        let cols = GnssCols {
            t: require_col(&table, &names, "t_s")?,
            vel: require3(&table, &names, ["vel_n", "vel_e", "vel_d"])?,
            lat: find_col(&names, "lat_deg"),
            lon: find_col(&names, "lon_deg"),
            alt: find_col(&names, "alt_m"),
        };
        Ok(GnssReader(Engine::new(table, cols, opts, false)))
    }
}

reader_impls!(GnssReader, GnssRow);

// ---------------------------------------------------------------------------------------------
// truth.csv

#[derive(Debug)]
struct TruthCols {
    t: usize,
    q: [usize; 4],
    euler: Option<[usize; 3]>,
    movement: Option<usize>,
    bgyr: Option<[usize; 3]>,
    earth: Option<[usize; 3]>,
}

impl RowParser for TruthCols {
    type Row = TruthRow;
    fn time_index(&self) -> usize {
        self.t
    }
    fn parse(&self, tb: &Table) -> Result<Option<Parsed<TruthRow>>> {
        let q = self.q;
        let (t_s, q_wxyz) = match tb.numbers([self.t, q[0], q[1], q[2], q[3]]) {
            Some([t, q0, q1, q2, q3]) => (t, Some([q0, q1, q2, q3])),
            None => (tb.f64_at(self.t)?, tb.opt_group(q)?),
        };
        let group = |c: Option<[usize; 3]>| -> Result<Option<[f64; 3]>> {
            match c {
                Some(c) => match tb.numbers(c) {
                    Some(v) => Ok(Some(v)),
                    None => tb.opt_group(c),
                },
                None => Ok(None),
            }
        };
        let euler_deg = group(self.euler)?;
        let movement = match self.movement {
            Some(i) if tb.numbers([i]) == Some([0.0]) => Some(false),
            Some(i) if tb.numbers([i]) == Some([1.0]) => Some(true),
            Some(i) if !tb.is_empty_at(i) => {
                let f = tb.field(i);
                let v = match f {
                    b"0" | b"false" | b"False" | b"FALSE" => false,
                    b"1" | b"true" | b"True" | b"TRUE" => true,
                    _ => match crate::table::parse_f64(f) {
                        Some(0.0) => false,
                        Some(1.0) => true,
                        _ => return Err(tb.bad(i, "0 or 1 (or an empty field)")),
                    },
                };
                Some(v)
            }
            _ => None,
        };
        let bgyr_rad_s = group(self.bgyr)?;
        let earth_rate_rad_s = group(self.earth)?;
        let nf = |v: Option<&[f64]>| v.is_some_and(any_non_finite);
        let non_finite = !t_s.is_finite()
            || nf(q_wxyz.as_ref().map(|v| &v[..]))
            || nf(euler_deg.as_ref().map(|v| &v[..]))
            || nf(bgyr_rad_s.as_ref().map(|v| &v[..]))
            || nf(earth_rate_rad_s.as_ref().map(|v| &v[..]));
        Ok(Some(Parsed {
            row: TruthRow {
                t_s,
                q_wxyz,
                euler_deg,
                movement,
                bgyr_rad_s,
                earth_rate_rad_s,
            },
            t_s,
            non_finite,
        }))
    }
    fn scan_mask(&self) -> u64 {
        let groups = [self.euler, self.bgyr, self.earth]
            .into_iter()
            .flatten()
            .flatten();
        mask_of(
            [self.t]
                .into_iter()
                .chain(self.q)
                .chain(self.movement)
                .chain(groups),
        )
    }
}

/// Streaming reader of `truth.csv`: required columns `t_s, qw, qx, qy, qz`; optional
/// `roll_deg, pitch_deg, yaw_deg`, `movement`, `bgyr_x..z`, `earth_rate_x..z`.
/// Empty quaternion fields (all four) give `q_wxyz = None` (invalid reference row).
/// Zero data rows are allowed.
#[derive(Debug)]
pub struct TruthReader(Engine<TruthCols>);

impl TruthReader {
    fn from_table(mut table: Table, opts: &ReadOptions) -> Result<Self> {
        let names = table.read_header()?;
        let cols = TruthCols {
            t: require_col(&table, &names, "t_s")?,
            q: [
                require_col(&table, &names, "qw")?,
                require_col(&table, &names, "qx")?,
                require_col(&table, &names, "qy")?,
                require_col(&table, &names, "qz")?,
            ],
            euler: optional3(&table, &names, ["roll_deg", "pitch_deg", "yaw_deg"])?,
            movement: find_col(&names, "movement"),
            bgyr: optional3(&table, &names, ["bgyr_x", "bgyr_y", "bgyr_z"])?,
            earth: optional3(
                &table,
                &names,
                ["earth_rate_x", "earth_rate_y", "earth_rate_z"],
            )?,
        };
        Ok(TruthReader(Engine::new(table, cols, opts, false)))
    }

    /// Which optional column groups the file has.
    pub fn columns(&self) -> crate::write::TruthColumns {
        let c = &self.0.parser;
        crate::write::TruthColumns {
            euler: c.euler.is_some(),
            movement: c.movement.is_some(),
            bgyr: c.bgyr.is_some(),
            earth_rate: c.earth.is_some(),
        }
    }

    /// Ignore the Euler angle columns from now on, as extra columns are (rows carry
    /// `euler_deg: None`; the quaternion is the reference): for callers that do not use them.
    /// Call it before reading.
    pub fn without_euler(mut self) -> Self {
        self.0.parser.euler = None;
        let mask = self.0.parser.scan_mask();
        self.0.table.set_scan_mask(mask);
        self
    }
}

reader_impls!(TruthReader, TruthRow);

// ---------------------------------------------------------------------------------------------
// meta.json

/// The parsed `meta.json` of a recording: the full JSON value plus tolerant accessors (every
/// accessor returns `None` when the key is missing or has another type).
#[derive(Debug, Clone, PartialEq)]
pub struct Meta {
    /// The file it came from.
    pub path: PathBuf,
    /// The whole document.
    pub value: Value,
}

impl Meta {
    /// Read and parse a `meta.json` file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Meta> {
        let path = path.as_ref();
        let text = fs::read_to_string(path).map_err(|source| IoError::Open {
            path: path.to_path_buf(),
            source,
        })?;
        Meta::parse(&text, path)
    }

    /// Parse JSON text; `path` is used in messages.
    pub fn parse(text: &str, path: impl Into<PathBuf>) -> Result<Meta> {
        let path = path.into();
        match serde_json::from_str::<Value>(text) {
            Ok(value) => Ok(Meta { path, value }),
            Err(e) => Err(IoError::Json {
                path,
                line: e.line() as u64,
                col: e.column() as u64,
                message: e.to_string(),
            }),
        }
    }

    fn str_at(&self, key: &str) -> Option<&str> {
        self.value.get(key).and_then(Value::as_str)
    }

    /// `name`.
    pub fn name(&self) -> Option<&str> {
        self.str_at("name")
    }

    /// `kind` (`real` or `simulation`).
    pub fn kind(&self) -> Option<&str> {
        self.str_at("kind")
    }

    /// `license`.
    pub fn license(&self) -> Option<&str> {
        self.str_at("license")
    }

    /// `duration_s`.
    pub fn duration_s(&self) -> Option<f64> {
        self.value.get("duration_s").and_then(Value::as_f64)
    }

    /// `rates_hz.<stream>` for `stream` = `imu`, `gnss` or `truth` \[Hz\].
    pub fn rate_hz(&self, stream: &str) -> Option<f64> {
        self.value
            .get("rates_hz")
            .and_then(|r| r.get(stream))
            .and_then(Value::as_f64)
            .filter(|r| r.is_finite() && *r > 0.0)
    }

    /// `rates_hz.imu` \[Hz\].
    pub fn imu_rate_hz(&self) -> Option<f64> {
        self.rate_hz("imu")
    }

    /// `rates_hz.gnss` \[Hz\].
    pub fn gnss_rate_hz(&self) -> Option<f64> {
        self.rate_hz("gnss")
    }

    /// `rates_hz.truth` \[Hz\].
    pub fn truth_rate_hz(&self) -> Option<f64> {
        self.rate_hz("truth")
    }

    /// `frames.sensor`: how the sensor frame of `imu.csv` is oriented.
    pub fn sensor_frame(&self) -> Option<&str> {
        self.value
            .get("frames")
            .and_then(|f| f.get("sensor"))
            .and_then(Value::as_str)
    }

    /// Whether `frames.sensor` says the sensor frame is FRD (`None` when unknown).
    pub fn sensor_is_frd(&self) -> Option<bool> {
        let s = self.sensor_frame()?;
        if s.contains("NOT FRD") || s.contains("not FRD") {
            return Some(false);
        }
        Some(s.contains("FRD"))
    }

    /// The whole `frames` entry as text: `key: value` lines for an object, the string itself for
    /// a string.
    pub fn frames_text(&self) -> Option<String> {
        match self.value.get("frames")? {
            Value::String(s) => Some(s.clone()),
            Value::Object(map) => Some(
                map.iter()
                    .map(|(k, v)| match v {
                        Value::String(s) => format!("{k}: {s}"),
                        other => format!("{k}: {other}"),
                    })
                    .collect::<Vec<_>>()
                    .join("\n"),
            ),
            Value::Null => None,
            other => Some(other.to_string()),
        }
    }

    /// `quirks` as a list of strings.
    pub fn quirks(&self) -> Vec<String> {
        self.value
            .get("quirks")
            .and_then(Value::as_array)
            .map(|a| {
                a.iter()
                    .filter_map(|q| q.as_str().map(str::to_string))
                    .collect()
            })
            .unwrap_or_default()
    }
}

// ---------------------------------------------------------------------------------------------
// Recording folder

/// Locate `dir/<stem>.csv`, else `dir/<stem>.csv.gz`.
fn locate(dir: &Path, stem: &str) -> Option<PathBuf> {
    let plain = dir.join(format!("{stem}.csv"));
    if plain.is_file() {
        return Some(plain);
    }
    let gz = dir.join(format!("{stem}.csv.gz"));
    gz.is_file().then_some(gz)
}

/// A recording folder: paths of its files and its parsed `meta.json`.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    /// The folder.
    pub dir: PathBuf,
    /// `imu.csv` or `imu.csv.gz` (the plain file is preferred when both exist).
    pub imu_path: PathBuf,
    /// `gnss.csv(.gz)`, if present.
    pub gnss_path: Option<PathBuf>,
    /// `truth.csv(.gz)`, if present.
    pub truth_path: Option<PathBuf>,
    /// `meta.json`, if present.
    pub meta: Option<Meta>,
}

/// Everything of a small recording in memory, see [`Recording::read_all`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RecordingData {
    /// IMU rows.
    pub imu: Vec<ImuRow>,
    /// GNSS rows (empty without `gnss.csv`).
    pub gnss: Vec<GnssRow>,
    /// Truth rows (empty without `truth.csv`).
    pub truth: Vec<TruthRow>,
    /// Report of `imu.csv`.
    pub imu_report: ReadReport,
    /// Report of `gnss.csv`, if present.
    pub gnss_report: Option<ReadReport>,
    /// Report of `truth.csv`, if present.
    pub truth_report: Option<ReadReport>,
}

impl Recording {
    /// Open a recording folder: requires `imu.csv` or `imu.csv.gz`; parses `meta.json` if present
    /// (invalid JSON is an error).
    pub fn open(dir: impl AsRef<Path>) -> Result<Recording> {
        let dir = dir.as_ref().to_path_buf();
        let imu_path = locate(&dir, "imu").ok_or_else(|| IoError::MissingFile {
            path: dir.join("imu.csv"),
            what: "imu.csv or imu.csv.gz".into(),
        })?;
        let meta_path = dir.join("meta.json");
        let meta = if meta_path.is_file() {
            Some(Meta::from_file(&meta_path)?)
        } else {
            None
        };
        Ok(Recording {
            gnss_path: locate(&dir, "gnss"),
            truth_path: locate(&dir, "truth"),
            imu_path,
            meta,
            dir,
        })
    }

    /// The recording's name: `meta.json` `name`, else the folder name.
    pub fn name(&self) -> String {
        if let Some(n) = self.meta.as_ref().and_then(Meta::name) {
            return n.to_string();
        }
        self.dir
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| self.dir.display().to_string())
    }

    fn opts_for(&self, stream: &str, opts: &ReadOptions) -> ReadOptions {
        let mut o = opts.clone();
        if o.nominal_dt_s.is_none() {
            o.nominal_dt_s = self
                .meta
                .as_ref()
                .and_then(|m| m.rate_hz(stream))
                .map(|r| 1.0 / r);
        }
        o
    }

    /// Reader of the IMU file (nominal interval from `meta.json` `rates_hz.imu` when present).
    pub fn imu(&self) -> Result<ImuReader> {
        self.imu_with(&ReadOptions::default())
    }

    /// Reader of the IMU file with options (a missing `nominal_dt_s` is taken from the meta).
    pub fn imu_with(&self, opts: &ReadOptions) -> Result<ImuReader> {
        ImuReader::open_with(&self.imu_path, &self.opts_for("imu", opts))
    }

    /// Reader of the GNSS file, `None` if the recording has none.
    pub fn gnss(&self) -> Result<Option<GnssReader>> {
        self.gnss_with(&ReadOptions::default())
    }

    /// Reader of the GNSS file with options.
    pub fn gnss_with(&self, opts: &ReadOptions) -> Result<Option<GnssReader>> {
        self.gnss_path
            .as_ref()
            .map(|p| GnssReader::open_with(p, &self.opts_for("gnss", opts)))
            .transpose()
    }

    /// Reader of the truth file, `None` if the recording has none.
    pub fn truth(&self) -> Result<Option<TruthReader>> {
        self.truth_with(&ReadOptions::default())
    }

    /// Reader of the truth file with options.
    pub fn truth_with(&self, opts: &ReadOptions) -> Result<Option<TruthReader>> {
        self.truth_path
            .as_ref()
            .map(|p| TruthReader::open_with(p, &self.opts_for("truth", opts)))
            .transpose()
    }

    /// Read all files into memory (for small recordings).
    pub fn read_all(&self) -> Result<RecordingData> {
        let (imu, imu_report) = self.imu()?.read_all()?;
        let (gnss, gnss_report) = match self.gnss()? {
            Some(r) => {
                let (v, rep) = r.read_all()?;
                (v, Some(rep))
            }
            None => (Vec::new(), None),
        };
        let (truth, truth_report) = match self.truth()? {
            Some(r) => {
                let (v, rep) = r.read_all()?;
                (v, Some(rep))
            }
            None => (Vec::new(), None),
        };
        Ok(RecordingData {
            imu,
            gnss,
            truth,
            imu_report,
            gnss_report,
            truth_report,
        })
    }
}

/// All recording folders (folders holding `imu.csv` or `imu.csv.gz`) under `root`, including
/// `root` itself, searched up to 4 levels deep, sorted by path.
pub fn find_recordings(root: impl AsRef<Path>) -> Result<Vec<PathBuf>> {
    fn walk(dir: &Path, depth: usize, out: &mut Vec<PathBuf>) -> Result<()> {
        if locate(dir, "imu").is_some() {
            out.push(dir.to_path_buf());
        }
        if depth == 0 {
            return Ok(());
        }
        let entries = fs::read_dir(dir).map_err(|source| IoError::Open {
            path: dir.to_path_buf(),
            source,
        })?;
        let mut subdirs: Vec<PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.is_dir())
            .collect();
        subdirs.sort();
        for d in subdirs {
            walk(&d, depth - 1, out)?;
        }
        Ok(())
    }
    let mut out = Vec::new();
    walk(root.as_ref(), 4, &mut out)?;
    out.sort();
    Ok(out)
}
