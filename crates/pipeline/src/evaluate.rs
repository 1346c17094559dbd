//! The pipeline of the `run` and `eval` commands: streaming a log into an estimate CSV,
//! evaluating recordings (one or many, in parallel) into the records of `eval --json`.

use crate::error::{bail, Result};
use crate::logs::{self, GnssStream, Loaded, Source};
use crate::progress;
use crate::replay::{self, EstOut, GnssIn, ImuIn, ReplaySummary};
use anyhow::Context;
use cascade_ahrs::{Estimator, Mode, Params};
use cascade_ahrs_eval::{
    ConsistencyMetrics, EstSample, RecordingMetrics, RecordingSeries, Stats, Table,
};
use cascade_ahrs_io::{
    find_recordings, EstimateReader, EstimateWriter, ImuReader, LogLayout, ReadReport, TaggedRows,
};
use serde::Serialize;
use std::cell::RefCell;
use std::path::{Path, PathBuf};

/// Samples between progress-bar updates (the bar costs nothing per sample).
const PROGRESS_STEP: u64 = 4096;

/// Parameters of a mode, optionally overridden by a parameter file.
pub fn params(mode: Mode, file: Option<&Path>) -> Result<Params> {
    match file {
        Some(f) => crate::params_file::read(f, mode),
        None => Ok(Params::for_mode(mode)),
    }
}

/// The notes on a loaded source to print with its reports (e.g. logged dropouts, what the
/// reference is when it is not an independent truth).
pub fn notes_of(l: &Loaded) -> Vec<String> {
    let mut v = l.notes.clone();
    if let Some(r) = &l.reference {
        v.push(format!(
            "{}: reference {r}: the scores are agreement with this onboard estimate, not accuracy",
            l.name
        ));
    }
    v
}

/// Stream IMU rows (mapped by `mount`) and GNSS fixes, both in file order, through `est`
/// into `writer`. The replay takes the next fix only when the IMU has reached its time,
/// so at most one fix is held ahead: memory does not grow with the length of either
/// file. The fixes after the last IMU sample are still read (the GNSS report counts the
/// whole file, and a malformed row there is an error, as when the file was read whole).
/// The first read error of either stream stops both and is returned, as is the first
/// write error.
fn stream_rows(
    est: &mut Estimator<f64>,
    rows: &mut dyn Iterator<Item = Result<cascade_ahrs_io::ImuRow, cascade_ahrs_io::IoError>>,
    mount: &cascade_ahrs_io::Mount,
    gnss: Option<&mut GnssStream>,
    bar: &progress::Bar,
    writer: &mut EstimateWriter,
) -> Result<ReplaySummary> {
    let mut none = std::iter::empty();
    let gnss: &mut dyn Iterator<Item = Result<GnssIn, cascade_ahrs_io::IoError>> = match gnss {
        Some(g) => g,
        None => &mut none,
    };
    let read_err: RefCell<Option<anyhow::Error>> = RefCell::new(None);
    let mut write_err: Option<anyhow::Error> = None;
    let imu = std::iter::from_fn(|| {
        if read_err.borrow().is_some() {
            return None;
        }
        match rows.next()? {
            Ok(r) => Some(ImuIn {
                t_s: r.t_s,
                gyr_rad_s: mount.apply(r.gyr_rad_s),
                acc_m_s2: mount.apply(r.acc_m_s2),
            }),
            Err(e) => {
                *read_err.borrow_mut() =
                    Some(anyhow::Error::from(e).context("reading the IMU log"));
                None
            }
        }
    });
    let mut fixes = std::iter::from_fn(|| {
        if read_err.borrow().is_some() {
            return None;
        }
        match gnss.next()? {
            Ok(g) => Some(g),
            Err(e) => {
                *read_err.borrow_mut() =
                    Some(anyhow::Error::from(e).context("reading the GNSS log"));
                None
            }
        }
    });
    let mut n = 0u64;
    let summary = replay::run(est, imu, &mut fixes, |t, e| {
        n += 1;
        if n % PROGRESS_STEP == 0 {
            bar.inc(PROGRESS_STEP);
        }
        if write_err.is_none() {
            if let Err(e) = writer.write_row(&replay::snapshot(e, t).to_row()) {
                write_err = Some(e.into());
            }
        }
    });
    fixes.by_ref().for_each(drop);
    bar.finish_and_clear();
    if let Some(e) = read_err.into_inner() {
        return Err(e.into());
    }
    if let Some(e) = write_err {
        return Err(e.context("writing the estimate").into());
    }
    Ok(summary)
}

fn dt_from_first_rows(first: Vec<cascade_ahrs_io::ImuRow>, name: &Path) -> Result<f64> {
    Ok(logs::median_dt(first.iter().map(|r| r.t_s))
        .with_context(|| format!("{}: fewer than two increasing timestamps", name.display()))?)
}

/// What [`run`] reports besides the estimate file.
#[derive(Debug, Default)]
pub struct RunOutcome {
    /// Totals of the replay.
    pub summary: ReplaySummary,
    /// The reading reports of the IMU and GNSS files.
    pub reports: Vec<ReadReport>,
    /// Notes on the input ([`notes_of`]).
    pub notes: Vec<String>,
}

/// `cascade-ahrs run`: stream a log through the estimator into an estimate CSV.
pub fn run(src: &Source, params: Params, out: &Path) -> Result<RunOutcome> {
    let mut notes = Vec::new();
    // Recording CSVs and layout logs: IMU rows and GNSS fixes stream from disk to the
    // writer (peak memory independent of the log's length); see `GnssStream` for the
    // GNSS formats read whole.
    let mut reports = Vec::new();
    let mut writer =
        EstimateWriter::create(out).with_context(|| format!("creating {}", out.display()))?;
    let summary = if logs::log_file_of(src).is_some() {
        // logs read directly (ULog, ...): read whole, then estimate
        let l = logs::load(src)?;
        notes = notes_of(&l);
        let mut est =
            Estimator::<f64>::new(params, l.nominal_dt_s).map_err(|e| anyhow::anyhow!("{e}"))?;
        let mut write_err = None;
        let summary = replay::run(
            &mut est,
            l.imu.iter().copied(),
            l.gnss.iter().copied(),
            |t, e| {
                if write_err.is_none() {
                    if let Err(e) = writer.write_row(&replay::snapshot(e, t).to_row()) {
                        write_err = Some(e);
                    }
                }
            },
        );
        if let Some(e) = write_err {
            return Err(anyhow::Error::from(e)
                .context(format!("writing {}", out.display()))
                .into());
        }
        reports = l.reports;
        summary
    } else if let Some(layout_path) = &src.layout {
        // user log: the layout reader converts units and mount while streaming
        let Some(log) = &src.imu else {
            bail!("--layout describes a user log: give the log with --imu FILE");
        };
        let layout = LogLayout::from_file(layout_path)?;
        // a separate GNSS file replaces the layout's GNSS columns (as `logs::load` does)
        let mut gnss = match &src.gnss {
            Some(g) => Some(GnssStream::open(g, src)?),
            None => GnssStream::of_layout(&layout, log)?,
        };
        let first = layout
            .imu_reader(log)?
            .take(1001)
            .collect::<Result<_, _>>()?;
        let dt = dt_from_first_rows(first, log)?;
        let mut reader = layout.imu_reader(log)?;
        let mut est = Estimator::<f64>::new(params, dt).map_err(|e| anyhow::anyhow!("{e}"))?;
        let bar = progress::spinner("estimating");
        let summary = stream_rows(
            &mut est,
            &mut reader,
            &cascade_ahrs_io::Mount::identity(),
            gnss.as_mut(),
            &bar,
            &mut writer,
        )
        .with_context(|| format!("{} -> {}", log.display(), out.display()))?;
        reports.push(reader.into_report());
        reports.extend(gnss.map(GnssStream::into_report));
        summary
    } else {
        let rec = src
            .recording
            .as_deref()
            .map(logs::open_recording)
            .transpose()?;
        let imu_path = src
            .imu
            .clone()
            .or_else(|| rec.as_ref().map(|r| r.imu_path.clone()))
            .context("give a recording folder, or --imu FILE")?;
        let gnss_path = src
            .gnss
            .clone()
            .or_else(|| rec.as_ref().and_then(|r| r.gnss_path.clone()));
        let mut gnss = gnss_path
            .as_deref()
            .map(|p| GnssStream::open(p, src))
            .transpose()?;
        let mount = logs::mount_of(src.mount.as_deref())?;
        let meta = rec.as_ref().and_then(|r| r.meta.as_ref());
        let dt = match meta.and_then(|m| m.imu_rate_hz()).filter(|r| *r > 0.0) {
            Some(r) => 1.0 / r,
            None => {
                let first = ImuReader::open(&imu_path)?
                    .take(1001)
                    .collect::<Result<_, _>>()?;
                dt_from_first_rows(first, &imu_path)?
            }
        };
        let mut reader = ImuReader::open(&imu_path)?;
        let mut est = Estimator::<f64>::new(params, dt).map_err(|e| anyhow::anyhow!("{e}"))?;
        let bar = match meta.and_then(|m| m.duration_s()) {
            Some(d) => progress::bar((d / dt) as u64, "estimating"),
            None => progress::spinner("estimating"),
        };
        let summary = stream_rows(
            &mut est,
            &mut reader,
            &mount,
            gnss.as_mut(),
            &bar,
            &mut writer,
        )
        .with_context(|| format!("{} -> {}", imu_path.display(), out.display()))?;
        reports.push(reader.into_report());
        reports.extend(gnss.map(GnssStream::into_report));
        summary
    };
    writer
        .finish()
        .with_context(|| format!("writing {}", out.display()))?;
    Ok(RunOutcome {
        summary,
        reports,
        notes,
    })
}

/// Bias statistics per axis in the JSON output (null where not applicable).
#[derive(Serialize, Clone, Copy, Debug)]
pub struct BiasAxes {
    pub x: Option<f64>,
    pub y: Option<f64>,
    pub z: Option<f64>,
}

impl BiasAxes {
    /// One statistic `f` of the x, y and z series.
    pub fn per_axis<S>(xyz: [&S; 3], f: impl Fn(&S) -> Option<f64>) -> Self {
        let [x, y, z] = xyz.map(f);
        BiasAxes { x, y, z }
    }
}

/// One object of `eval --json`.
///
/// `heading_rmse_deg` is the heading RMSE over every scored row with a heading estimate
/// (absolute from the heading's initialisation on; with `heading_absolute: false` after
/// removing the initial offset). The flattened [`ConsistencyMetrics`] add `nees_*`,
/// `coverage_2sigma_*`, `recovery_time_s`, `recovered`, `overconfidence`,
/// `max_inclination_error_deg`, `max_inclination_error_fault_deg`,
/// `heading_valid_fraction`, `yaw_rmse_valid_deg`, `yaw_rmse_all_deg`,
/// `heading_invalid_claims`, `heading_invalid_claim_fraction`,
/// `heading_vertical_rmse_valid_deg`, `heading_vertical_invalid_claims` and
/// `mount_yaw_final_error_deg` (definitions: `cascade_ahrs_eval::consistency`).
#[derive(Serialize, Clone, Debug)]
pub struct EvalRecord {
    pub recording: String,
    pub scored_samples: usize,
    pub inclination_rmse_deg: Option<f64>,
    pub inclination_mean_deg: Option<f64>,
    pub inclination_max_deg: Option<f64>,
    pub roll_rmse_deg: Option<f64>,
    pub pitch_rmse_deg: Option<f64>,
    pub heading_rmse_deg: Option<f64>,
    pub heading_absolute: bool,
    pub heading_drift_deg_per_min: Option<f64>,
    pub bias_rmse_deg_s: BiasAxes,
    pub bias_mean_deg_s: BiasAxes,
    pub bias_max_deg_s: BiasAxes,
    pub bias_convergence_s: Option<f64>,
    pub accel_flag_duty: f64,
    #[serde(flatten)]
    pub consistency: ConsistencyMetrics,
}

fn st(s: &Option<Stats>, f: fn(&Stats) -> f64) -> Option<f64> {
    s.as_ref().map(f).filter(|v| v.is_finite())
}

/// The JSON record of one recording's metrics.
pub fn eval_record(
    name: &str,
    m: &RecordingMetrics,
    est: &[EstSample],
    consistency: ConsistencyMetrics,
) -> EvalRecord {
    let rmse = |s: &Option<Stats>| st(s, |s| s.rmse);
    let mean = |s: &Option<Stats>| st(s, |s| s.mean);
    let max = |s: &Option<Stats>| st(s, |s| s.max_abs);
    let duty = if est.is_empty() {
        0.0
    } else {
        est.iter().filter(|e| e.accel_flag).count() as f64 / est.len() as f64
    };
    EvalRecord {
        recording: name.to_string(),
        scored_samples: m.n_scored,
        inclination_rmse_deg: rmse(&m.inclination_deg),
        inclination_mean_deg: mean(&m.inclination_deg),
        inclination_max_deg: max(&m.inclination_deg),
        roll_rmse_deg: rmse(&m.roll_deg),
        pitch_rmse_deg: rmse(&m.pitch_deg),
        heading_rmse_deg: rmse(&m.heading_deg),
        heading_absolute: m.heading_absolute,
        heading_drift_deg_per_min: m.heading_drift_deg_min.filter(|v| v.is_finite()),
        bias_rmse_deg_s: BiasAxes::per_axis(
            [&m.bias_x_deg_s, &m.bias_y_deg_s, &m.bias_z_deg_s],
            rmse,
        ),
        bias_mean_deg_s: BiasAxes::per_axis(
            [&m.bias_x_deg_s, &m.bias_y_deg_s, &m.bias_z_deg_s],
            mean,
        ),
        bias_max_deg_s: BiasAxes::per_axis(
            [&m.bias_x_deg_s, &m.bias_y_deg_s, &m.bias_z_deg_s],
            max,
        ),
        bias_convergence_s: m.bias_convergence_t_s,
        accel_flag_duty: duty,
        consistency,
    }
}

/// Expand arguments: a folder holding recordings stands for all of them.
pub fn expand_recordings(args: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for a in args {
        // a file is a log (its format from the extension or `--format`), never a recording
        if a.is_file() {
            out.push(a.clone());
            continue;
        }
        let found = find_recordings(a)?;
        if found.is_empty() {
            bail!(
                "{}: no recording (a folder with imu.csv) found",
                a.display()
            );
        }
        out.extend(found);
    }
    Ok(out)
}

/// The optional `mount_yaw_deg` column of a plain-text estimate CSV, rad per row (`None`
/// when the file has no such column or is compressed). Empty or unparsable fields are NaN.
fn read_mount_yaw(path: &Path) -> Result<Option<Vec<f64>>> {
    if path.extension().is_some_and(|e| e == "gz") {
        return Ok(None);
    }
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let mut lines = text.lines();
    let Some(col) = lines
        .next()
        .and_then(|h| h.split(',').position(|c| c.trim() == "mount_yaw_deg"))
    else {
        return Ok(None);
    };
    Ok(Some(
        lines
            .filter(|l| !l.trim().is_empty())
            .map(|l| {
                l.split(',')
                    .nth(col)
                    .and_then(|v| v.trim().parse::<f64>().ok())
                    .map_or(f64::NAN, f64::to_radians)
            })
            .collect(),
    ))
}

fn read_estimate(path: &Path) -> Result<Vec<EstOut>> {
    let rows: Vec<_> = EstimateReader::open(path)?.collect::<Result<_, _>>()?;
    Ok(rows
        .iter()
        .map(|r| EstOut {
            t_s: r.t_s,
            roll_rad: r.rpy_rad[0],
            pitch_rad: r.rpy_rad[1],
            yaw_rad: r.rpy_rad[2],
            roll_sigma_rad: r.rpy_sigma_rad[0],
            pitch_sigma_rad: r.rpy_sigma_rad[1],
            yaw_sigma_rad: r.rpy_sigma_rad[2],
            bias_rad_s: r.bgyr_rad_s,
            bias_sigma_rad_s: r.bgyr_sigma_rad_s,
            down_sensor: r.grav,
            accel_ext_m_s2: r.acc_ext_m_s2,
            mount_yaw_rad: r.mount_yaw_rad,
            mount_yaw_sigma_rad: r.mount_yaw_sigma_rad,
            adaptive_noise_m2_s4: f64::NAN,
            flags: r.flags,
        })
        .collect())
}

/// Options of `eval`.
#[derive(Clone, Debug, Default)]
pub struct EvalOptions {
    pub recordings: Vec<PathBuf>,
    pub est: Option<PathBuf>,
    pub json: bool,
    pub plot: Option<PathBuf>,
    pub mount: Option<String>,
    /// Options of logs read directly (ULog, ...), as a source template.
    pub logs: Source,
}

/// One evaluated recording: the data, the estimate (as written and as scored) and the metrics.
#[derive(Debug)]
pub struct Evaluated {
    pub loaded: Loaded,
    pub out: Vec<EstOut>,
    pub samples: Vec<EstSample>,
    pub metrics: RecordingMetrics,
    /// Consistency, fault-recovery and heading-validity metrics.
    pub consistency: ConsistencyMetrics,
    /// The per-row error series, with `keep_outputs` only.
    pub series: Option<RecordingSeries>,
}

/// Evaluate one recording (estimate given or computed). `keep_outputs`: also keep every
/// estimator output (sigmas, internals) in [`Evaluated::out`] and the error series, for
/// plots; without it only the evaluation form and the metrics are built and `out` is
/// empty (unless an estimate file was read).
pub fn eval_one(
    src: &Source,
    est_file: Option<&Path>,
    params: Params,
    keep_outputs: bool,
) -> Result<Evaluated> {
    eval_loaded(logs::load(src)?, est_file, params, keep_outputs)
}

/// [`eval_one`] of data already loaded (e.g. arrays given from Python).
pub fn eval_loaded(
    loaded: Loaded,
    est_file: Option<&Path>,
    params: Params,
    keep_outputs: bool,
) -> Result<Evaluated> {
    let (out, samples, extras) = match est_file {
        Some(f) => {
            let out = read_estimate(f)?;
            let samples = logs::est_samples(&out);
            let mut extras = logs::est_extras(&out);
            if let Some(m) = read_mount_yaw(f)? {
                for (x, v) in extras.iter_mut().zip(m) {
                    x.mount_yaw_rad = Some(v);
                }
            }
            (out, samples, extras)
        }
        None if keep_outputs => {
            let out = logs::estimate(&loaded, params)?.0;
            let samples = logs::est_samples(&out);
            let extras = logs::est_extras(&out);
            (out, samples, extras)
        }
        None => {
            let (samples, extras) = logs::estimate_samples(&loaded, params)?;
            (Vec::new(), samples, extras)
        }
    };
    let (metrics, series, consistency) = logs::score(&loaded, &samples, &extras, keep_outputs)?;
    Ok(Evaluated {
        loaded,
        out,
        samples,
        metrics,
        consistency,
        series,
    })
}

/// The JSON object of `eval --json` for one record: the [`EvalRecord`] with the reference
/// (what the scores are agreement with) where the log has one.
pub fn record_json(loaded: &Loaded, rec: &EvalRecord) -> Result<serde_json::Value> {
    let mut js = serde_json::to_value(rec)?;
    if let (Some(r), Some(o)) = (&loaded.reference, js.as_object_mut()) {
        o.insert("reference".into(), r.clone().into());
    }
    Ok(js)
}

/// One recording of [`eval_many`] scored: its record, the JSON object of `eval --json`, and
/// what to print beside it.
#[derive(Debug)]
pub struct Scored<X> {
    pub record: EvalRecord,
    pub json: serde_json::Value,
    pub imu_rows: usize,
    pub reports: Vec<ReadReport>,
    pub notes: Vec<String>,
    /// What the caller's `extra` made of the evaluation (e.g. nothing, or plots written).
    pub extra: X,
}

/// The source of one recording of `eval`: the recording (folder or log file) with the
/// options of `opts`.
pub fn eval_source(opts: &EvalOptions, recording: &Path) -> Source {
    Source {
        recording: Some(recording.to_path_buf()),
        mount: opts.mount.clone(),
        ..opts.logs.clone()
    }
}

/// Evaluate one recording of `eval` into its [`Scored`] form. `extra` sees the whole
/// evaluation (with every output when `keep_outputs`) before it is dropped.
pub fn eval_scored<X>(
    opts: &EvalOptions,
    recording: &Path,
    params: Params,
    keep_outputs: bool,
    extra: impl FnOnce(&Evaluated) -> Result<X>,
) -> Result<Scored<X>> {
    let ev = eval_one(
        &eval_source(opts, recording),
        opts.est.as_deref(),
        params,
        keep_outputs,
    )?;
    let x = extra(&ev)?;
    let record = eval_record(&ev.loaded.name, &ev.metrics, &ev.samples, ev.consistency);
    let json = record_json(&ev.loaded, &record)?;
    Ok(Scored {
        json,
        imu_rows: ev.loaded.imu.len(),
        notes: notes_of(&ev.loaded),
        reports: std::mem::take(&mut { ev.loaded }.reports),
        record,
        extra: x,
    })
}

/// Evaluate recordings in parallel on the current rayon pool (its threads: all cores by
/// default, `RAYON_NUM_THREADS` to change), the largest first (see [`crate::parallel`]).
/// Each worker loads, estimates and scores one recording at a time and keeps only its
/// [`Scored`] form, so memory is bounded by the recordings in flight (one per thread). The
/// results are in the order of `recordings`; the first failing recording in that order gives
/// the error.
pub fn eval_many<X: Send>(
    opts: &EvalOptions,
    recordings: &[PathBuf],
    params: Params,
    keep_outputs: bool,
    extra: impl Fn(&Evaluated) -> Result<X> + Sync,
    done: impl Fn(&Path) + Sync,
) -> Result<Vec<Scored<X>>> {
    let results = crate::parallel::map_heaviest_first(
        recordings,
        |r| crate::parallel::input_bytes(r),
        |r| {
            let s = eval_scored(opts, r, params, keep_outputs, &extra);
            done(r);
            s
        },
    );
    results.into_iter().collect()
}

fn f3(v: Option<f64>) -> String {
    v.map_or_else(|| "-".into(), |v| format!("{v:.3}"))
}

fn mean_of(records: &[EvalRecord], f: impl Fn(&EvalRecord) -> Option<f64>) -> Option<f64> {
    let v: Vec<f64> = records.iter().filter_map(f).collect();
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

/// The plain-text table of `eval`, with a row of means when there are several recordings;
/// with the fault columns (recovery time, overconfidence) when a recording has a fault.
pub fn eval_table(records: &[EvalRecord]) -> Table {
    let faults = records
        .iter()
        .any(|r| r.consistency.recovery_time_s.is_some());
    let mut head = vec![
        "recording",
        "scored",
        "incl RMSE",
        "roll RMSE",
        "pitch RMSE",
        "yaw RMSE",
        "yaw drift",
        "bx RMSE",
        "by RMSE",
        "bz RMSE",
        "NEES r/p/h",
        "hdg valid",
    ];
    if faults {
        head.extend(["recovery s", "overconf"]);
    }
    let mut t = Table::new(head);
    for r in records {
        let c = &r.consistency;
        let mut row = vec![
            r.recording.clone(),
            r.scored_samples.to_string(),
            f3(r.inclination_rmse_deg),
            f3(r.roll_rmse_deg),
            f3(r.pitch_rmse_deg),
            format!(
                "{}{}",
                f3(r.heading_rmse_deg),
                if r.heading_absolute { "" } else { "*" }
            ),
            f3(r.heading_drift_deg_per_min),
            f3(r.bias_rmse_deg_s.x),
            f3(r.bias_rmse_deg_s.y),
            f3(r.bias_rmse_deg_s.z),
            nees3(c),
            f3(c.heading_valid_fraction),
        ];
        if faults {
            row.extend([f3(c.recovery_time_s), f3(c.overconfidence)]);
        }
        t.add_row(row);
    }
    if records.len() > 1 {
        let mut row = vec![
            "mean".to_string(),
            "-".into(),
            f3(mean_of(records, |r| r.inclination_rmse_deg)),
            f3(mean_of(records, |r| r.roll_rmse_deg)),
            f3(mean_of(records, |r| r.pitch_rmse_deg)),
            f3(mean_of(records, |r| r.heading_rmse_deg)),
            f3(mean_of(records, |r| r.heading_drift_deg_per_min)),
            f3(mean_of(records, |r| r.bias_rmse_deg_s.x)),
            f3(mean_of(records, |r| r.bias_rmse_deg_s.y)),
            f3(mean_of(records, |r| r.bias_rmse_deg_s.z)),
            "-".into(),
            f3(mean_of(records, |r| r.consistency.heading_valid_fraction)),
        ];
        if faults {
            row.extend([
                f3(mean_of(records, |r| r.consistency.recovery_time_s)),
                f3(mean_of(records, |r| r.consistency.overconfidence)),
            ]);
        }
        t.add_row(row);
    }
    t
}

/// NEES of roll, pitch and heading as `r/p/h` with one decimal (`-` where missing).
pub fn nees3(c: &ConsistencyMetrics) -> String {
    if c.nees_roll.is_none() && c.nees_pitch.is_none() && c.nees_heading.is_none() {
        return "-".into();
    }
    let f = |v: Option<f64>| v.map_or_else(|| "-".into(), |v| format!("{v:.1}"));
    format!(
        "{}/{}/{}",
        f(c.nees_roll),
        f(c.nees_pitch),
        f(c.nees_heading)
    )
}
