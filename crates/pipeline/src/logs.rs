//! Recorded logs: reading them (recording layout or a user CSV with a TOML layout),
//! running the estimator over them, and scoring against `truth.csv`.

use crate::error::{bail, Result};
use crate::replay::{self, EstOut, GnssIn, ImuIn, ReplaySummary};
use anyhow::Context;
use cascade_ahrs::{Estimator, Flags, Params};
use cascade_ahrs_eval::{
    ConsistencyMetrics, ConsistencyOptions, EstExtra, EstSample, FaultWindow, Matching,
    RecordingMetrics, RecordingOptions, RecordingSeries, TruthRef,
};
use cascade_ahrs_io::{
    GnssReader, GnssRow, ImuRow, ImuTopic, IoError, LayoutGnssReader, LogLayout, Mount, ReadReport,
    Recording, TaggedRows, TruthRow, UlogOptions,
};
use std::path::{Path, PathBuf};

/// Where the samples come from.
#[derive(Clone, Debug, Default)]
pub struct Source {
    /// A recording folder (`imu.csv`, `gnss.csv`, `truth.csv`, `meta.json`).
    pub recording: Option<PathBuf>,
    /// An IMU file replacing the recording's (recording layout, or the `layout`'s).
    pub imu: Option<PathBuf>,
    /// A GNSS file replacing the recording's (recording layout).
    pub gnss: Option<PathBuf>,
    /// A TOML log description of `imu` (user CSV).
    pub layout: Option<PathBuf>,
    /// Sensor-to-body mount preset applied to recording-layout IMU data.
    pub mount: Option<String>,
    /// Format of the log file (`recording` or `--imu`), when not told by its extension.
    pub format: Option<LogFormat>,
    /// Format of the `--gnss` file, when not told by its extension.
    pub gnss_format: Option<LogFormat>,
    /// Added to the `--gnss` file's times to put them on the IMU clock \[s\].
    pub gnss_offset_s: f64,
    /// ULog: the IMU topic and instance, the GNSS instance.
    pub ulog: UlogOptions,
}

/// Command-line options of logs read directly (ULog, UBX, NMEA) and of a separate GNSS file.
#[derive(Clone, Debug, Default)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
pub struct LogArgs {
    /// Format of the log file when its extension does not tell: recording, ulog, ubx, nmea
    #[cfg_attr(feature = "clap", arg(long))]
    pub format: Option<LogFormat>,
    /// Format of the --gnss file when its extension does not tell: recording, ulog, ubx, nmea
    #[cfg_attr(feature = "clap", arg(long))]
    pub gnss_format: Option<LogFormat>,
    /// Seconds added to the --gnss file's times to put them on the IMU log's clock
    #[cfg_attr(
        feature = "clap",
        arg(long, default_value_t = 0.0, allow_negative_numbers = true)
    )]
    pub gnss_offset_s: f64,
    /// ULog IMU topic: auto, sensor_combined, vehicle_imu, sensor_gyro (with sensor_accel)
    #[cfg_attr(feature = "clap", arg(long, default_value = "auto", value_parser = parse_imu_topic))]
    pub imu_topic: ImuTopic,
    /// ULog instance (multi_id) of vehicle_imu / sensor_gyro / sensor_accel
    #[cfg_attr(feature = "clap", arg(long, default_value_t = 0))]
    pub imu_instance: u8,
    /// ULog instance of vehicle_gps_position / sensor_gps
    #[cfg_attr(feature = "clap", arg(long, default_value_t = 0))]
    pub gnss_instance: u8,
}

/// An IMU topic named on the command line (`auto`, `sensor_combined`, ...).
pub fn parse_imu_topic(s: &str) -> Result<ImuTopic, String> {
    ImuTopic::parse(s).ok_or_else(|| {
        format!(
            "unknown IMU topic `{s}`: expected auto, sensor_combined, vehicle_imu or sensor_gyro"
        )
    })
}

impl LogArgs {
    /// A source template carrying these options.
    pub fn source(&self) -> Source {
        Source {
            format: self.format,
            gnss_format: self.gnss_format,
            gnss_offset_s: self.gnss_offset_s,
            ulog: UlogOptions {
                imu_topic: self.imu_topic,
                imu_instance: self.imu_instance,
                gnss_instance: self.gnss_instance,
                ..UlogOptions::default()
            },
            ..Source::default()
        }
    }
}

/// A log file format the command line reads directly.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LogFormat {
    /// A recording folder or its CSV files (`shared/data/README.md`).
    Recording,
    /// PX4 ULog (`.ulg`).
    Ulog,
    /// u-blox UBX binary (`.ubx`).
    Ubx,
    /// NMEA 0183 text (`.nmea`, `.nma`).
    Nmea,
}

impl std::str::FromStr for LogFormat {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "recording" | "csv" => Ok(LogFormat::Recording),
            "ulog" | "ulg" => Ok(LogFormat::Ulog),
            "ubx" => Ok(LogFormat::Ubx),
            "nmea" => Ok(LogFormat::Nmea),
            o => Err(format!(
                "unknown format `{o}`: expected recording, ulog, ubx or nmea"
            )),
        }
    }
}

/// The format of a file by its extension (`None`: not one of the direct formats).
pub fn detect_format(path: &Path) -> Option<LogFormat> {
    let ext = path.extension()?.to_str()?.to_ascii_lowercase();
    match ext.as_str() {
        "ulg" | "ulog" => Some(LogFormat::Ulog),
        "ubx" => Some(LogFormat::Ubx),
        "nmea" | "nma" => Some(LogFormat::Nmea),
        _ => None,
    }
}

/// Open a recording folder; a file given in its place is a log whose format neither its
/// extension nor `--format` tells.
pub fn open_recording(dir: &Path) -> Result<Recording> {
    if dir.is_file() {
        bail!(
            "{}: a file, not a recording folder, and its format is not known from the \
             extension (.ulg, .ubx, .nmea): give --format ulog, ubx or nmea",
            dir.display()
        );
    }
    Ok(Recording::open(dir)?)
}

/// Whether a path is a log file read directly (by extension) rather than a recording folder.
pub fn is_log_file(path: &Path) -> bool {
    path.is_file() && detect_format(path).is_some()
}

/// Everything read from a source.
#[derive(Debug)]
pub struct Loaded {
    pub name: String,
    pub imu: Vec<ImuIn>,
    pub gnss: Vec<GnssIn>,
    pub truth: Option<Vec<TruthRow>>,
    pub nominal_dt_s: f64,
    pub reports: Vec<ReadReport>,
    /// Sensor frame is FRD (from `meta.json`), or a mount maps it to FRD.
    pub frd_like: bool,
    /// The mount applied (sensor → body), identity when none.
    pub mount: Mount,
    /// The fault window of `meta.json` (`fault`: `start_s`, `end_s`), if any.
    pub fault: Option<FaultWindow>,
    /// The true mount yaw of `meta.json` (`mount_yaw_deg`), rad, if any.
    pub true_mount_yaw_rad: Option<f64>,
    /// What the reference is when it is not an independent truth (e.g. `px4-ekf2`).
    pub reference: Option<String>,
    /// How estimates are matched to reference rows (nearest within 1 ms by default;
    /// interpolated for logs whose reference has its own stamps).
    pub matching: Matching,
    /// Notes on the input to print with the reports (e.g. logged dropouts).
    pub notes: Vec<String>,
}

/// The mount preset named on the command line (identity when none).
pub fn mount_of(name: Option<&str>) -> Result<Mount> {
    match name {
        None => Ok(Mount::identity()),
        Some(n) => Ok(Mount::preset(n).with_context(|| {
            format!("unknown mount `{n}`: expected identity, z_up_to_frd, flu_to_frd or rfu_to_frd")
        })?),
    }
}

fn imu_in(r: &ImuRow, m: &Mount) -> ImuIn {
    ImuIn {
        t_s: r.t_s,
        gyr_rad_s: m.apply(r.gyr_rad_s),
        acc_m_s2: m.apply(r.acc_m_s2),
    }
}

/// Median step of the first timestamps (the nominal period when meta.json has no rate).
pub fn median_dt(t: impl Iterator<Item = f64>) -> Option<f64> {
    let ts: Vec<f64> = t.take(1001).collect();
    let mut d: Vec<f64> = ts
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|d| d.is_finite() && *d > 0.0)
        .collect();
    if d.is_empty() {
        return None;
    }
    d.sort_by(f64::total_cmp);
    Some(d[d.len() / 2])
}

/// A GNSS file read in time order alongside the IMU rows (`run` streams both, so its
/// memory does not grow with the length of the log): the fixes as they come, then the
/// file's [`ReadReport`].
///
/// The recording layout's `gnss.csv` (plain or gzip) and the GNSS rows of a TOML layout
/// are read one row at a time. ULog, UBX and NMEA files are read whole when opened: their
/// decoders need the whole file (ULog's definitions, UBX's and NMEA's epochs), and these
/// logs are small (GNSS at a few Hz, or a short flight log).
#[derive(Debug)]
pub enum GnssStream {
    /// A recording-layout GNSS CSV, row by row.
    Csv(GnssReader),
    /// The GNSS rows of a user log described by a TOML layout, row by row.
    Layout(LayoutGnssReader),
    /// A file of a direct format (ULog, UBX, NMEA), read whole.
    Whole {
        /// The usable fixes, on the IMU clock.
        fixes: std::vec::IntoIter<GnssIn>,
        /// The reader's report.
        report: ReadReport,
    },
}

fn gnss_in_of(g: &GnssRow) -> GnssIn {
    GnssIn {
        t_s: g.t_s,
        vel_ned_m_s: g.vel_ned_m_s,
    }
}

impl GnssStream {
    /// Open the GNSS file of a source (`--gnss`, or the recording's `gnss.csv`): its
    /// format from `src.gnss_format` or the extension (the recording layout otherwise).
    pub fn open(path: &Path, src: &Source) -> Result<GnssStream> {
        if let Some(fmt) = src.gnss_format.or_else(|| detect_format(path)) {
            if fmt != LogFormat::Recording {
                let (v, report) = crate::reallogs::read_gnss_file(path, fmt, src)?;
                return Ok(GnssStream::Whole {
                    fixes: v.into_iter(),
                    report,
                });
            }
        }
        Ok(GnssStream::Csv(GnssReader::open(path)?))
    }

    /// The GNSS rows of a user log (its `[gnss]` table), `None` without one.
    pub fn of_layout(layout: &LogLayout, log: &Path) -> Result<Option<GnssStream>> {
        Ok(layout.gnss_reader(log)?.map(GnssStream::Layout))
    }

    /// The report so far (complete once the stream has ended).
    pub fn report(&self) -> &ReadReport {
        match self {
            GnssStream::Csv(r) => r.report(),
            GnssStream::Layout(r) => r.report(),
            GnssStream::Whole { report, .. } => report,
        }
    }

    /// The report.
    pub fn into_report(self) -> ReadReport {
        match self {
            GnssStream::Csv(r) => r.into_report(),
            GnssStream::Layout(r) => r.into_report(),
            GnssStream::Whole { report, .. } => report,
        }
    }
}

impl Iterator for GnssStream {
    type Item = std::result::Result<GnssIn, IoError>;
    fn next(&mut self) -> Option<Self::Item> {
        match self {
            GnssStream::Csv(r) => r.next_tagged().map(|r| r.map(|(g, _)| gnss_in_of(&g))),
            GnssStream::Layout(r) => r.next_tagged().map(|r| r.map(|(g, _)| gnss_in_of(&g))),
            GnssStream::Whole { fixes, .. } => fixes.next().map(Ok),
        }
    }
}

/// Read a GNSS file whole (see [`GnssStream::open`] for the formats).
pub fn read_gnss(path: &Path, src: &Source) -> Result<(Vec<GnssIn>, ReadReport)> {
    let mut stream = GnssStream::open(path, src)?;
    let mut fixes = Vec::new();
    for f in &mut stream {
        fixes.push(f?);
    }
    Ok((fixes, stream.into_report()))
}

/// The log file of a source read directly (ULog, UBX, ...), with its format.
pub fn log_file_of(src: &Source) -> Option<(PathBuf, LogFormat)> {
    if src.layout.is_some() {
        return None;
    }
    let f = src
        .recording
        .as_ref()
        .filter(|p| p.is_file())
        .or(src.imu.as_ref())?;
    let fmt = src.format.or_else(|| detect_format(f))?;
    (fmt != LogFormat::Recording).then(|| (f.clone(), fmt))
}

/// Read a source completely.
pub fn load(src: &Source) -> Result<Loaded> {
    if let Some((file, fmt)) = log_file_of(src) {
        let mut l = crate::reallogs::load_log(&file, fmt, src)?;
        crate::reallogs::replace_gnss(&mut l, src)?;
        return Ok(l);
    }
    if let Some(layout_path) = &src.layout {
        let Some(log) = &src.imu else {
            bail!("--layout describes a user log: give the log with --imu FILE");
        };
        let layout = LogLayout::from_file(layout_path)?;
        let user = layout.read_all(log)?;
        let imu: Vec<ImuIn> = user
            .imu
            .iter()
            .map(|r| imu_in(r, &Mount::identity()))
            .collect();
        let mut gnss: Vec<GnssIn> = user
            .gnss
            .iter()
            .map(|g| GnssIn {
                t_s: g.t_s,
                vel_ned_m_s: g.vel_ned_m_s,
            })
            .collect();
        let mut reports = vec![user.imu_report];
        reports.extend(user.gnss_report);
        if let Some(g) = &src.gnss {
            let (v, rep) = read_gnss(g, src)?;
            gnss = v;
            reports.push(rep);
        }
        let truth = match &src.recording {
            Some(dir) => read_truth(&Recording::open(dir)?)?,
            None => None,
        };
        let nominal_dt_s = median_dt(imu.iter().map(|s| s.t_s))
            .with_context(|| format!("{}: fewer than two increasing timestamps", log.display()))?;
        return Ok(Loaded {
            name: log.display().to_string(),
            imu,
            gnss,
            truth,
            nominal_dt_s,
            reports,
            frd_like: true,
            mount: Mount::identity(),
            fault: None,
            true_mount_yaw_rad: None,
            reference: None,
            matching: Matching::default(),
            notes: Vec::new(),
        });
    }
    let mount = mount_of(src.mount.as_deref())?;
    let (name, imu_path, gnss_path, rec) = match &src.recording {
        Some(dir) => {
            let rec = open_recording(dir)?;
            let imu = src.imu.clone().unwrap_or_else(|| rec.imu_path.clone());
            let gnss = src.gnss.clone().or_else(|| rec.gnss_path.clone());
            (rec.name(), imu, gnss, Some(rec))
        }
        None => {
            let Some(imu) = &src.imu else {
                bail!("give a recording folder, or --imu FILE");
            };
            (
                imu.display().to_string(),
                imu.clone(),
                src.gnss.clone(),
                None,
            )
        }
    };
    // The truth is read beside the IMU and GNSS files (a second worker takes it when one is
    // idle); errors come in the order of the sequential reading: IMU, GNSS, truth.
    let read_sensors = || -> Result<(Vec<ImuIn>, Vec<GnssIn>, Vec<ReadReport>)> {
        // rows go straight into the replay form (no second vector of the file's rows)
        // (the replay form has no magnetometer: its columns are not parsed)
        let mut reader = cascade_ahrs_io::ImuReader::open(&imu_path)?.without_mag();
        let mut imu: Vec<ImuIn> = Vec::with_capacity(reader.rows_hint());
        while let Some(r) = reader.next_tagged() {
            imu.push(imu_in(&r?.0, &mount));
        }
        let mut reports = vec![reader.into_report()];
        let gnss = match &gnss_path {
            Some(p) => {
                let (v, rep) = read_gnss(p, src)?;
                reports.push(rep);
                v
            }
            None => Vec::new(),
        };
        Ok((imu, gnss, reports))
    };
    let read_truth_of = || match &rec {
        Some(r) => read_truth(r),
        None => Ok(None),
    };
    let (sensors, truth) = rayon::join(read_sensors, read_truth_of);
    let (imu, gnss, reports) = sensors?;
    let truth = truth?;
    let meta = rec.as_ref().and_then(|r| r.meta.as_ref());
    let nominal_dt_s = meta
        .and_then(|m| m.imu_rate_hz())
        .filter(|r| *r > 0.0)
        .map(|r| 1.0 / r)
        .or_else(|| median_dt(imu.iter().map(|s| s.t_s)))
        .with_context(|| {
            format!(
                "{}: fewer than two increasing timestamps",
                imu_path.display()
            )
        })?;
    let frd_like = src.mount.is_some() || meta.and_then(|m| m.sensor_is_frd()).unwrap_or(false);
    let fault = meta.and_then(|m| FaultWindow::from_meta(&m.value));
    let true_mount_yaw_rad = meta
        .and_then(|m| m.value.get("mount_yaw_deg"))
        .and_then(serde_json::Value::as_f64)
        .filter(|v| v.is_finite())
        .map(f64::to_radians);
    Ok(Loaded {
        name,
        imu,
        gnss,
        truth,
        nominal_dt_s,
        reports,
        frd_like,
        mount,
        fault,
        true_mount_yaw_rad,
        reference: None,
        matching: Matching::default(),
        notes: Vec::new(),
    })
}

fn read_truth(rec: &Recording) -> Result<Option<Vec<TruthRow>>> {
    // (scored from the quaternion: the Euler columns are not parsed)
    match rec.truth()? {
        Some(r) => Ok(Some(r.without_euler().read_all()?.0)),
        None => Ok(None),
    }
}

/// Run the estimator over a loaded source.
pub fn estimate(l: &Loaded, params: Params) -> Result<(Vec<EstOut>, ReplaySummary)> {
    let mut est = Estimator::<f64>::new(params, l.nominal_dt_s)
        .map_err(|e| anyhow::anyhow!("{}: {e}", l.name))?;
    let mut out = Vec::with_capacity(l.imu.len());
    let summary = replay::run(
        &mut est,
        l.imu.iter().copied(),
        l.gnss.iter().copied(),
        |t, e| out.push(replay::snapshot(e, t)),
    );
    Ok((out, summary))
}

/// Run the f64 estimator over a loaded source and keep only the evaluation form of its
/// outputs ([`est_samples`] and [`est_extras`] of [`estimate`] without the bias sigmas and
/// internals).
pub fn estimate_samples(l: &Loaded, params: Params) -> Result<(Vec<EstSample>, Vec<EstExtra>)> {
    let mut est = Estimator::<f64>::new(params, l.nominal_dt_s)
        .map_err(|e| anyhow::anyhow!("{}: {e}", l.name))?;
    let mut samples = Vec::with_capacity(l.imu.len());
    let mut extras = Vec::with_capacity(l.imu.len());
    let mut heading_initialised = Vec::with_capacity(l.imu.len());
    replay::run(
        &mut est,
        l.imu.iter().copied(),
        l.gnss.iter().copied(),
        |t_s, e| {
            let f = e.flags();
            let down = e.down_sensor();
            // the angles of the down vector and their sigmas in one call
            let ((roll_rad, pitch_rad), (sr, sp, sy)) = e.roll_pitch_with_sigmas_rad();
            heading_initialised.push(f.contains(Flags::HEADING_INITIALISED));
            let (m, sm) = e.mount_yaw_rad();
            extras.push(EstExtra {
                sigma_rpy_rad: Some([sr, sp, sy]),
                heading_valid: Some(f.contains(Flags::HEADING_VALID)),
                mount_yaw_rad: Some(m),
                mount_yaw_sigma_rad: Some(sm),
            });
            samples.push(EstSample {
                t_s,
                roll_rad,
                pitch_rad,
                yaw_rad: e.yaw_rad(),
                bias_rad_s: Some(e.gyro_bias_rad_s()),
                grav_sensor: Some(down),
                accel_flag: f.contains(Flags::ACCEL_DETECTED),
                gnss_used: f.contains(Flags::GNSS_USED),
            });
        },
    );
    // as `est_samples`: an absolute heading only from its initialisation on
    if heading_initialised.iter().any(|&h| h) {
        for (s, _) in samples
            .iter_mut()
            .zip(&heading_initialised)
            .filter(|(_, h)| !**h)
        {
            s.yaw_rad = f64::NAN;
        }
    }
    Ok((samples, extras))
}

/// The sigmas, heading-valid flag and mount yaw of every output.
pub fn est_extras(out: &[EstOut]) -> Vec<EstExtra> {
    out.iter()
        .map(|o| EstExtra {
            sigma_rpy_rad: Some([o.roll_sigma_rad, o.pitch_sigma_rad, o.yaw_sigma_rad]),
            heading_valid: Some(o.has(Flags::HEADING_VALID)),
            mount_yaw_rad: Some(o.mount_yaw_rad),
            mount_yaw_sigma_rad: Some(o.mount_yaw_sigma_rad),
        })
        .collect()
}

/// Estimator outputs in the evaluation form. When a GNSS course initialised the heading
/// somewhere in the run, the heading before that is not scored (NaN); without GNSS the
/// yaw is the gyro heading from 0, scored after removing its initial offset.
pub fn est_samples(out: &[EstOut]) -> Vec<EstSample> {
    let absolute = out.iter().any(|o| o.has(Flags::HEADING_INITIALISED));
    out.iter()
        .map(|o| EstSample {
            t_s: o.t_s,
            roll_rad: o.roll_rad,
            pitch_rad: o.pitch_rad,
            yaw_rad: if absolute && !o.has(Flags::HEADING_INITIALISED) {
                f64::NAN
            } else {
                o.yaw_rad
            },
            bias_rad_s: Some(o.bias_rad_s),
            grav_sensor: Some(o.down_sensor),
            accel_flag: o.has(Flags::ACCEL_DETECTED),
            gnss_used: o.has(Flags::GNSS_USED),
        })
        .collect()
}

fn mat_mul(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let mut m = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            m[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    m
}

fn quat_from_matrix(m: &[[f64; 3]; 3]) -> [f64; 4] {
    // Shepperd's method, the largest of the four candidates for stability.
    let tr = m[0][0] + m[1][1] + m[2][2];
    let q = if tr > m[0][0].max(m[1][1]).max(m[2][2]) {
        let s = (1.0 + tr).sqrt() * 2.0;
        [
            0.25 * s,
            (m[2][1] - m[1][2]) / s,
            (m[0][2] - m[2][0]) / s,
            (m[1][0] - m[0][1]) / s,
        ]
    } else if m[0][0] >= m[1][1] && m[0][0] >= m[2][2] {
        let s = (1.0 + m[0][0] - m[1][1] - m[2][2]).sqrt() * 2.0;
        [
            (m[2][1] - m[1][2]) / s,
            0.25 * s,
            (m[0][1] + m[1][0]) / s,
            (m[0][2] + m[2][0]) / s,
        ]
    } else if m[1][1] >= m[2][2] {
        let s = (1.0 + m[1][1] - m[0][0] - m[2][2]).sqrt() * 2.0;
        [
            (m[0][2] - m[2][0]) / s,
            (m[0][1] + m[1][0]) / s,
            0.25 * s,
            (m[1][2] + m[2][1]) / s,
        ]
    } else {
        let s = (1.0 + m[2][2] - m[0][0] - m[1][1]).sqrt() * 2.0;
        [
            (m[1][0] - m[0][1]) / s,
            (m[0][2] + m[2][0]) / s,
            (m[1][2] + m[2][1]) / s,
            0.25 * s,
        ]
    };
    if q[0] < 0.0 {
        q.map(|v| -v)
    } else {
        q
    }
}

/// Truth rows in the evaluation form, expressed in the body frame of the mount
/// (`R_body = R_sensor Mᵀ`, bias `M b`); bias includes the Earth rate where given.
pub fn truth_refs(rows: &[TruthRow], mount: &Mount) -> Vec<TruthRef> {
    let m = mount.matrix;
    let mt = [0, 1, 2].map(|i| [0, 1, 2].map(|j| m[j][i]));
    let identity = m == Mount::identity().matrix;
    rows.iter()
        .map(|r| {
            let q = r.q_wxyz.map(|q| {
                if identity {
                    q
                } else {
                    let rs = cascade_ahrs::math::dcm_from_quat(&q).0;
                    quat_from_matrix(&mat_mul(&rs, &mt))
                }
            });
            let bias = r.bgyr_rad_s.map(|b| {
                let e = r.earth_rate_rad_s.unwrap_or([0.0; 3]);
                mount.apply(cascade_ahrs_eval::effective_bias(b, e))
            });
            TruthRef {
                t_s: r.t_s,
                q_wxyz: q,
                bias_rad_s: bias,
                yaw_rate_rad_s: None,
                movement: r.movement,
            }
        })
        .collect()
}

/// Score an estimate against a loaded source's truth: the accuracy metrics (with
/// `keep_series`, also the per-row error series, for plots) and the consistency,
/// fault-recovery and heading-validity metrics over the same scoring rows. The truth is
/// put in the scoring form once for both.
pub fn score(
    l: &Loaded,
    est: &[EstSample],
    extra: &[EstExtra],
    keep_series: bool,
) -> Result<(
    RecordingMetrics,
    Option<RecordingSeries>,
    ConsistencyMetrics,
)> {
    let Some(truth) = &l.truth else {
        bail!("{}: no truth.csv to score against", l.name);
    };
    let heading_absolute = est.iter().any(|e| e.gnss_used);
    let opts = RecordingOptions {
        matching: l.matching,
        frd_like: l.frd_like,
        heading_absolute,
        ..RecordingOptions::default()
    };
    let truth = truth_refs(truth, &l.mount);
    let copts = ConsistencyOptions {
        frd_like: l.frd_like,
        heading_absolute,
        fault: l.fault,
        true_mount_yaw_rad: l.true_mount_yaw_rad,
        ..ConsistencyOptions::default()
    };
    Ok(
        cascade_ahrs_eval::score_recording(est, extra, &truth, &opts, &copts, keep_series)
            .with_context(|| format!("scoring {}", l.name))?,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quaternion_from_matrix_round_trips() {
        for (r, p, y) in [
            (0.1, 0.2, 0.3),
            (3.0, -1.2, 2.0),
            (-2.9, 0.1, -3.1),
            (0.0, 0.0, 0.0),
        ] {
            let q = cascade_ahrs::math::quat_from_euler(r, p, y);
            let m = cascade_ahrs::math::dcm_from_quat(&q).0;
            let q2 = quat_from_matrix(&m);
            for i in 0..4 {
                assert!((q[i] - q2[i]).abs() < 1e-12, "{q:?} {q2:?}");
            }
        }
    }

    #[test]
    fn mount_rotates_truth_into_body_frame() {
        // A z-up sensor lying flat: sensor→NED is 180° about x; in the FRD body of the
        // z_up_to_frd mount the body is level.
        let q = cascade_ahrs::math::quat_from_euler(std::f64::consts::PI, 0.0, 0.5);
        let row = TruthRow {
            t_s: 0.0,
            q_wxyz: Some(q),
            euler_deg: None,
            movement: None,
            bgyr_rad_s: None,
            earth_rate_rad_s: None,
        };
        let mount = Mount::preset("z_up_to_frd").unwrap_or_else(Mount::identity);
        let t = truth_refs(&[row], &mount);
        let e = t[0].euler_rad().unwrap_or([f64::NAN; 3]);
        assert!(
            e[0].abs() < 1e-12 && e[1].abs() < 1e-12 && (e[2] - 0.5).abs() < 1e-12,
            "{e:?}"
        );
    }

    // `eval` without plots builds the evaluation form directly: it must equal the form
    // built from every output (`estimate` + `est_samples`), the path with plots.
    #[test]
    fn direct_samples_equal_the_samples_of_the_full_outputs() {
        use cascade_ahrs_sim::{simulate, Profile, Scenario, SimConfig};
        let run = simulate(&SimConfig::new(Scenario::S2, Profile::Consumer, 1));
        let n = 12_000; // 120 s: the first GNSS course, turns and bias updates
        let loaded = Loaded {
            name: "s2".into(),
            imu: crate::simrun::imu_of(&run).take(n).collect(),
            gnss: crate::simrun::gnss_of(&run)
                .take_while(|g| g.t_s <= run.imu[n - 1].t_s)
                .collect(),
            truth: None,
            nominal_dt_s: run.dt_s,
            reports: Vec::new(),
            frd_like: true,
            mount: Mount::identity(),
            fault: None,
            true_mount_yaw_rad: None,
            reference: None,
            matching: Matching::default(),
            notes: Vec::new(),
        };
        let p = Params::default();
        let (direct, extras) = estimate_samples(&loaded, p).unwrap_or_else(|e| panic!("{e}"));
        let (out, _) = estimate(&loaded, p).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(format!("{extras:?}"), format!("{:?}", est_extras(&out)));
        let full = est_samples(&out);
        assert_eq!(direct.len(), n);
        for (a, b) in direct.iter().zip(&full) {
            // NaN-aware equality, field by field
            assert_eq!(format!("{a:?}"), format!("{b:?}"));
        }
    }

    #[test]
    fn median_dt_ignores_faults() {
        let t = [0.0, 0.01, 0.02, 0.02, 0.05, 0.06];
        assert_eq!(median_dt(t.into_iter()), Some(0.01));
        assert_eq!(median_dt([1.0].into_iter()), None);
    }
}
