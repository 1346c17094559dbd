//! `cascade-ahrs compare`: every baseline and peer of `cascade-ahrs-baselines` on the same
//! data (a simulated scenario or recordings), fed the same samples, scored the same way.
//!
//! * Inputs: a scenario name (`s2`, `s1`, `vehicle`, `ship`, `road`, `shock`, `gap-turn`,
//!   `spin-start`, `tumble`, `aerobatic`; simulated with the given seed, profile and [`simrun::SimArgs`]
//!   options) or a recording folder / folder of recordings (as `eval` takes).
//! * Filters: [`all_filters`] with the data's gravity and noise densities; when the data have
//!   a magnetometer, also the filters that use it (`gyro-mag-heading-kf`, the `-9d` peers and
//!   `javed-like-reconstruction-9d`); with GNSS, the INS `ins-gnss`, and `ins-gnss-pos` where
//!   the fixes have latitude, longitude and altitude.
//! * Feeding: IMU samples in time order; a GNSS fix goes to the filter right after the first
//!   IMU sample at or after its time, as `replay::run` does for the estimator (its velocity,
//!   then its position).
//! * Timing: wall time of the whole feed loop of one filter (update, GNSS updates and reading
//!   the outputs once per sample) divided by the number of IMU samples.
//! * Scoring: scenarios with [`paper_metrics`] against the exact truth (absolute heading; the
//!   cascades' heading counts from the first GNSS course on, filters without an absolute
//!   heading start from the true initial heading, as BASELINES.md §5 asks; the INS's heading,
//!   from its own GNSS yaw estimator, counts from when it is established); recordings as
//!   `eval` scores them (`logs::score`).

use crate::error::{bail, Result};
use crate::evaluate::{self as commands, BiasAxes, EvalRecord};
use crate::logs::{self, Loaded, Source};
use crate::progress;
use crate::replay::GnssIn;
use crate::simrun;
use anyhow::Context;
use cascade_ahrs::{Flags, Mode};
use cascade_ahrs_baselines::{all_filters, AttitudeFilter, Cascade, FilterOptions, Sample};
use cascade_ahrs_eval::plot::{plot_angles, Series};
use cascade_ahrs_eval::{
    paper_metrics, score_recording, ConsistencyMetrics, ConsistencyOptions, EstExtra, EstSample,
    FaultWindow, PaperMetrics, RecordingOptions, RecordingSeries, Stats, Table, TruthRef,
};
use cascade_ahrs_io::{GnssReader, Recording, TaggedRows};
use cascade_ahrs_sim::{try_simulate, Profile, Scenario, SimRun};
use serde::ser::SerializeMap;
use serde::{Serialize, Serializer};
use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Options of `compare`.
#[derive(Clone, Debug, Default)]
pub struct CompareOptions {
    /// Scenario names or recording folders.
    pub inputs: Vec<String>,
    /// Print JSON instead of tables.
    pub json: bool,
    /// Write SVG figures into this folder.
    pub plot: Option<PathBuf>,
    /// Seed of simulated scenarios.
    pub seed: u64,
    /// Sensor profile of simulated scenarios (default: the scenario's own).
    pub profile: Option<Profile>,
    /// Simulator options of simulated scenarios (crab, spurious start, ranges).
    pub sim: simrun::SimArgs,
}

/// One filter under comparison. The cascades are kept as their concrete type so that
/// their flags (heading initialised, GNSS used, acceleration detected) can be read.
pub struct FilterRun {
    name: String,
    kind: Kind,
}

impl std::fmt::Debug for FilterRun {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FilterRun")
            .field("name", &self.name)
            .finish()
    }
}

enum Kind {
    Cascade(Box<Cascade>),
    Other(Box<dyn AttitudeFilter>),
}

/// The outputs of a filter after one IMU sample.
#[derive(Clone, Copy, Debug, Default)]
pub struct FilterOut {
    pub t_s: f64,
    pub rpy_rad: [f64; 3],
    pub down_sensor: [f64; 3],
    pub bias_rad_s: Option<[f64; 3]>,
    /// The cascade's flags (`None` for the other filters).
    pub flags: Option<u32>,
    /// For the other filters with their own GNSS heading (the INS): whether their heading is
    /// established yet (`AttitudeFilter::heading_established`).
    pub heading_established: Option<bool>,
    /// The cascade's 1σ of roll, pitch and yaw, rad (`None` for the other filters).
    pub sigma_rpy_rad: Option<[f64; 3]>,
    /// The cascade's mount yaw (course-to-heading offset) and its 1σ, rad (`None` for the
    /// other filters).
    pub mount_yaw_rad: Option<[f64; 2]>,
}

impl FilterOut {
    fn has(&self, f: Flags) -> bool {
        self.flags.is_some_and(|b| Flags(b).contains(f))
    }
}

impl FilterRun {
    /// Wrap a filter built by [`all_filters`]; the two cascades are rebuilt as
    /// [`Cascade`] with the same constructor `all_filters` uses.
    pub fn new(f: Box<dyn AttitudeFilter>, dt_s: f64, opts: &FilterOptions) -> Result<Self> {
        let name = f.name().to_string();
        let mode = match name.as_str() {
            "cascade-recommended" => Some(Mode::Recommended),
            "cascade-paper" => Some(Mode::Paper),
            _ => None,
        };
        let kind = match mode {
            Some(m) => Kind::Cascade(Box::new(
                Cascade::new(m, dt_s, opts).with_context(|| format!("building {name}"))?,
            )),
            None => Kind::Other(f),
        };
        Ok(FilterRun { name, kind })
    }

    /// The name shown in tables and JSON.
    pub fn name(&self) -> &str {
        &self.name
    }

    fn filter_mut(&mut self) -> &mut dyn AttitudeFilter {
        match &mut self.kind {
            Kind::Cascade(c) => c.as_mut(),
            Kind::Other(f) => f.as_mut(),
        }
    }

    fn snapshot(&self, t_s: f64) -> FilterOut {
        let (f, flags): (&dyn AttitudeFilter, _) = match &self.kind {
            Kind::Cascade(c) => (c.as_ref(), Some(c.est.flags().bits())),
            Kind::Other(f) => (f.as_ref(), None),
        };
        FilterOut {
            t_s,
            rpy_rad: f.roll_pitch_yaw_rad(),
            down_sensor: f.down_sensor(),
            bias_rad_s: f.gyro_bias_rad_s(),
            flags,
            heading_established: f.heading_established(),
            sigma_rpy_rad: None,
            mount_yaw_rad: None,
        }
    }

    /// Feed every IMU sample (and the GNSS fixes merged by time, as `replay::run` does) and
    /// return the outputs after each sample and the wall time per sample, ns.
    pub fn feed(&mut self, samples: &[Sample], gnss: &[GnssIn]) -> (Vec<FilterOut>, f64) {
        self.feed_with_position(samples, gnss, &[])
    }

    /// As [`feed`](Self::feed), with the position `[lat deg, lon deg, alt m]` of each fix
    /// (same order as `gnss`; empty or `None` where there is none), given to the filter right
    /// after the fix's velocity.
    pub fn feed_with_position(
        &mut self,
        samples: &[Sample],
        gnss: &[GnssIn],
        gnss_pos: &[Option<[f64; 3]>],
    ) -> (Vec<FilterOut>, f64) {
        // filled (and so paged in) before the clock starts
        let mut out = vec![FilterOut::default(); samples.len()];
        let mut next_fix = 0usize;
        let start = Instant::now();
        for (s, o) in samples.iter().zip(out.iter_mut()) {
            self.filter_mut().update(s);
            while let Some(fix) = gnss.get(next_fix) {
                if fix.t_s <= s.t_s || !fix.t_s.is_finite() {
                    self.filter_mut().update_gnss(fix.t_s, fix.vel_ned_m_s);
                    if let Some(Some(lla)) = gnss_pos.get(next_fix) {
                        self.filter_mut().update_gnss_position(fix.t_s, *lla);
                    }
                    next_fix += 1;
                } else {
                    break;
                }
            }
            *o = self.snapshot(s.t_s);
        }
        let ns = start.elapsed().as_nanos() as f64 / samples.len().max(1) as f64;
        (out, ns)
    }

    /// [`FilterRun::feed`], and for a cascade also its roll, pitch and yaw 1σ in
    /// [`FilterOut::sigma_rpy_rad`] and its mount yaw in [`FilterOut::mount_yaw_rad`]: read
    /// in a second, untimed pass over a copy of the unfed cascade (deterministic, so the
    /// same estimates), so that reading them does not change the timing.
    pub fn feed_with_sigmas(
        &mut self,
        samples: &[Sample],
        gnss: &[GnssIn],
        gnss_pos: &[Option<[f64; 3]>],
    ) -> (Vec<FilterOut>, f64) {
        let fresh = match &self.kind {
            Kind::Cascade(c) => Some(c.as_ref().clone()),
            Kind::Other(_) => None,
        };
        let (mut out, ns) = self.feed_with_position(samples, gnss, gnss_pos);
        if let Some(mut c) = fresh {
            let mut next_fix = 0usize;
            for (s, o) in samples.iter().zip(out.iter_mut()) {
                c.update(s);
                while let Some(fix) = gnss.get(next_fix) {
                    if fix.t_s <= s.t_s || !fix.t_s.is_finite() {
                        c.update_gnss(fix.t_s, fix.vel_ned_m_s);
                        next_fix += 1;
                    } else {
                        break;
                    }
                }
                let (_, (sr, sp, sy)) = c.est.roll_pitch_with_sigmas_rad();
                o.sigma_rpy_rad = Some([sr, sp, sy]);
                let (m, sm) = c.est.mount_yaw_rad();
                o.mount_yaw_rad = Some([m, sm]);
            }
        }
        (out, ns)
    }
}

/// Every filter of [`all_filters`] for the data (6-D), plus, with a magnetometer, the ones
/// that use it (the `-9d` peers, `gyro-mag-heading-kf`, and the Javed-like reconstruction
/// with its magnetometer heading as `javed-like-reconstruction-9d`). The GNSS-aided INS only
/// `with_gnss` (an INS without aiding is outside its design: its tilt drifts freely), and
/// `ins-gnss-pos` only `with_position` as well (fixes with latitude, longitude, altitude).
pub fn build_filters(
    dt_s: f64,
    opts: &FilterOptions,
    with_mag: bool,
    with_gnss: bool,
    with_position: bool,
) -> Result<Vec<FilterRun>> {
    let six = FilterOptions {
        use_magnetometer: false,
        ..*opts
    };
    let mut runs = Vec::new();
    for f in all_filters(dt_s, &six).context("building the filters")? {
        let wanted = match f.name() {
            "ins-gnss" => with_gnss,
            "ins-gnss-pos" => with_gnss && with_position,
            _ => true,
        };
        if !wanted {
            continue;
        }
        runs.push(FilterRun::new(f, dt_s, &six)?);
    }
    if with_mag {
        let nine = FilterOptions {
            use_magnetometer: true,
            ..*opts
        };
        let names: HashSet<String> = runs.iter().map(|r| r.name.clone()).collect();
        for f in all_filters(dt_s, &nine).context("building the magnetometer filters")? {
            if f.name().starts_with("ins-gnss") {
                continue; // no magnetometer in the INS: run in 6-D (or left out) above
            }
            if !names.contains(f.name()) {
                runs.push(FilterRun::new(f, dt_s, &nine)?);
            } else if f.name() == "javed-like-reconstruction" {
                let mut r = FilterRun::new(f, dt_s, &nine)?;
                r.name = "javed-like-reconstruction-9d".to_string();
                runs.push(r);
            }
            // the others ignore the magnetometer: already run in 6-D
        }
    }
    Ok(runs)
}

/// Filter options of a simulated run: its gravity, noise densities, magnetic declination and
/// noise, and the true initial heading for filters without an absolute heading reference.
pub fn sim_filter_options(run: &SimRun) -> FilterOptions {
    let sensor = run.config.sensor();
    FilterOptions {
        use_magnetometer: false,
        gravity_m_s2: run.config.gravity_m_s2,
        declination_rad: run.config.mag_declination_deg.to_radians(),
        initial_yaw_rad: run.truth.first().map_or(0.0, |t| t.yaw_rad),
        gyro_noise_density_rad_s_sqrt_hz: sensor.gyro_noise_density_rad_s_sqrt_hz,
        accel_noise_density_m_s2_sqrt_hz: sensor.accel_noise_density_m_s2_sqrt_hz,
        // the field is unit-norm, so the absolute noise is the relative one
        mag_noise_relative: run.config.mag_noise_std,
        accel_bias_sigma_m_s2: Some(crate::simrun::sim_accel_bias_sigma_m_s2(
            &sensor.accel_bias_m_s2,
        )),
        gnss_vel_sigma_m_s: run.config.gnss_vel_std_m_s,
        gnss_pos_sigma_m: run.config.gnss_pos_std_m,
    }
}

/// The IMU samples of a simulated run, with the magnetometer.
pub fn sim_samples(run: &SimRun) -> Vec<Sample> {
    run.imu
        .iter()
        .map(|s| Sample::new(s.t_s, s.gyr_rad_s, s.acc_m_s2).with_mag(s.mag))
        .collect()
}

/// The GNSS fixes of a simulated run.
pub fn sim_gnss(run: &SimRun) -> Vec<GnssIn> {
    simrun::gnss_of(run).collect()
}

/// Outputs in the evaluation form for a simulated run (as `simrun::est_samples`): the
/// cascades' heading is NaN until their heading is initialised; other filters' yaw as given
/// (NaN for the filters without heading, and for the INS until its heading is established).
/// `gnss_used`: the cascades' flag; for a filter with its own GNSS heading, whether that
/// heading is established (so that a recording scores its heading as absolute).
pub fn sim_est_samples(out: &[FilterOut]) -> Vec<EstSample> {
    out.iter()
        .map(|o| EstSample {
            t_s: o.t_s,
            roll_rad: o.rpy_rad[0],
            pitch_rad: o.rpy_rad[1],
            yaw_rad: if o.flags.is_some() && !o.has(Flags::HEADING_INITIALISED) {
                f64::NAN
            } else {
                o.rpy_rad[2]
            },
            bias_rad_s: o.bias_rad_s,
            grav_sensor: Some(o.down_sensor),
            accel_flag: o.has(Flags::ACCEL_DETECTED),
            gnss_used: o.has(Flags::GNSS_USED) || o.heading_established == Some(true),
        })
        .collect()
}

/// The sigmas and heading-valid flag of every output (none for filters without them).
pub fn est_extras(out: &[FilterOut]) -> Vec<EstExtra> {
    out.iter()
        .map(|o| EstExtra {
            sigma_rpy_rad: o.sigma_rpy_rad,
            heading_valid: o.flags.map(|_| o.has(Flags::HEADING_VALID)),
            mount_yaw_rad: o.mount_yaw_rad.map(|m| m[0]),
            mount_yaw_sigma_rad: o.mount_yaw_rad.map(|m| m[1]),
        })
        .collect()
}

/// Outputs in the evaluation form for a recording (as `logs::est_samples`): when a cascade's
/// GNSS course initialised the heading, its heading before that is NaN.
fn recording_est_samples(out: &[FilterOut]) -> Vec<EstSample> {
    let absolute = out.iter().any(|o| o.has(Flags::HEADING_INITIALISED));
    let mut v = sim_est_samples(out);
    if !absolute {
        for (e, o) in v.iter_mut().zip(out) {
            e.yaw_rad = o.rpy_rad[2];
        }
    }
    v
}

/// The data of one input.
struct Input {
    name: String,
    dt_s: f64,
    samples: Vec<Sample>,
    gnss: Vec<GnssIn>,
    /// `[lat deg, lon deg, alt m]` of each fix of `gnss`, where the data have it.
    gnss_pos: Vec<Option<[f64; 3]>>,
    has_mag: bool,
    opts: FilterOptions,
    truth: Truth,
    /// Fault window of a fault scenario.
    fault: Option<FaultWindow>,
    /// True mount yaw of a simulated run with a mount yaw, rad.
    true_mount_yaw_rad: Option<f64>,
}

enum Truth {
    Sim(Vec<TruthRef>),
    Recording(Box<Loaded>),
}

fn scenario_input(
    scenario: Scenario,
    profile: Profile,
    seed: u64,
    sim: &simrun::SimArgs,
) -> Result<Input> {
    let run = try_simulate(&sim.config(scenario, profile, seed))
        .with_context(|| format!("simulating {scenario} / {profile} / seed {seed}"))?;
    Ok(Input {
        name: format!("{scenario}-{profile}-seed{seed}{}", sim.suffix()),
        dt_s: run.dt_s,
        samples: sim_samples(&run),
        gnss: sim_gnss(&run),
        gnss_pos: run
            .gnss
            .iter()
            .map(|g| Some([g.lat_deg, g.lon_deg, g.alt_m]))
            .collect(),
        has_mag: true,
        opts: sim_filter_options(&run),
        truth: Truth::Sim(simrun::truth_refs(&run)),
        fault: scenario.fault().map(|f| FaultWindow {
            start_s: f.start_s,
            end_s: f.end_s,
        }),
        true_mount_yaw_rad: (run.config.mount_yaw_rad() != 0.0).then(|| run.config.mount_yaw_rad()),
    })
}

/// Gravity stated in a recording's `meta.json` (`gravity_m_s2`, as `simulate` writes it).
fn meta_gravity(rec: &Recording) -> Option<f64> {
    rec.meta
        .as_ref()
        .and_then(|m| m.value.get("gravity_m_s2"))
        .and_then(serde_json::Value::as_f64)
        .filter(|g| g.is_finite() && (1.0..=30.0).contains(g))
}

fn recording_input(dir: &Path) -> Result<Input> {
    let src = Source {
        recording: Some(dir.to_path_buf()),
        ..Source::default()
    };
    let loaded = logs::load(&src).with_context(|| format!("reading {}", dir.display()))?;
    if loaded.truth.is_none() {
        bail!("{}: no truth.csv to score against", loaded.name);
    }
    if logs::is_log_file(dir) {
        return Ok(log_input(loaded));
    }
    let rec = Recording::open(dir).with_context(|| format!("opening {}", dir.display()))?;
    // `logs::load` drops the magnetometer: read it from the same file, same reader.
    let reader = rec
        .imu()
        .with_context(|| format!("reading {}", rec.imu_path.display()))?;
    let mag: Vec<Option<[f64; 3]>> = if reader.has_mag() {
        let (rows, _) = reader
            .read_all()
            .with_context(|| format!("reading {}", rec.imu_path.display()))?;
        rows.iter()
            .map(|r| r.mag.map(|m| loaded.mount.apply(m)))
            .collect()
    } else {
        Vec::new()
    };
    if !mag.is_empty() && mag.len() != loaded.imu.len() {
        bail!(
            "{}: {} magnetometer rows for {} IMU rows",
            rec.imu_path.display(),
            mag.len(),
            loaded.imu.len()
        );
    }
    let has_mag = mag.iter().any(Option::is_some);
    let samples = loaded
        .imu
        .iter()
        .enumerate()
        .map(|(i, s)| Sample {
            t_s: s.t_s,
            gyr_rad_s: s.gyr_rad_s,
            acc_m_s2: s.acc_m_s2,
            mag: mag.get(i).copied().flatten(),
        })
        .collect();
    // positions of the same fixes, from the same file and reader as `logs::load`
    let gnss_pos: Vec<Option<[f64; 3]>> = match &rec.gnss_path {
        Some(p) => {
            let (rows, _) = GnssReader::open(p)
                .and_then(|r| r.read_all())
                .with_context(|| format!("reading {}", p.display()))?;
            rows.iter()
                .map(|g| match (g.lat_deg, g.lon_deg, g.alt_m) {
                    (Some(la), Some(lo), Some(al)) => Some([la, lo, al]),
                    _ => None,
                })
                .collect()
        }
        None => Vec::new(),
    };
    if !gnss_pos.is_empty() && gnss_pos.len() != loaded.gnss.len() {
        bail!(
            "{}: {} GNSS position rows for {} GNSS rows",
            dir.display(),
            gnss_pos.len(),
            loaded.gnss.len()
        );
    }
    let opts = FilterOptions {
        gravity_m_s2: meta_gravity(&rec).unwrap_or(cascade_ahrs::params::STANDARD_GRAVITY_M_S2),
        ..FilterOptions::default()
    };
    Ok(Input {
        name: loaded.name.clone(),
        dt_s: loaded.nominal_dt_s,
        samples,
        gnss: loaded.gnss.clone(),
        gnss_pos,
        has_mag,
        opts,
        fault: loaded.fault,
        true_mount_yaw_rad: loaded.true_mount_yaw_rad,
        truth: Truth::Recording(Box::new(loaded)),
    })
}

/// A log read directly (ULog, ...): no magnetometer, standard gravity.
fn log_input(loaded: Loaded) -> Input {
    if let Some(r) = &loaded.reference {
        eprintln!(
            "{}: reference {r}: the scores are agreement with this onboard estimate, not accuracy",
            loaded.name
        );
    }
    Input {
        name: loaded.name.clone(),
        dt_s: loaded.nominal_dt_s,
        samples: loaded
            .imu
            .iter()
            .map(|s| Sample {
                t_s: s.t_s,
                gyr_rad_s: s.gyr_rad_s,
                acc_m_s2: s.acc_m_s2,
                mag: None,
            })
            .collect(),
        // ULog positions are not passed on (velocity-aided rows only)
        gnss_pos: vec![None; loaded.gnss.len()],
        gnss: loaded.gnss.clone(),
        has_mag: false,
        opts: FilterOptions::default(),
        fault: None,
        true_mount_yaw_rad: None,
        truth: Truth::Recording(Box::new(loaded)),
    }
}

/// One filter's scores: the keys of `eval --json` plus the cost.
#[derive(Serialize, Clone, Debug)]
pub struct FilterRecord {
    #[serde(flatten)]
    pub metrics: EvalRecord,
    pub ns_per_sample: f64,
    /// Heading RMSE on the straight segments (scenarios only), deg.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub straight_heading_rmse_deg: Option<f64>,
}

/// The filters of one input, in the order they were run (a JSON object).
#[derive(Clone, Debug, Default)]
pub struct Filters(pub Vec<(String, FilterRecord)>);

impl Serialize for Filters {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

/// One object of `compare --json`.
#[derive(Serialize, Clone, Debug)]
pub struct InputRecord {
    pub recording: String,
    pub filters: Filters,
}

fn st(s: &Option<Stats>, f: fn(&Stats) -> f64) -> Option<f64> {
    s.as_ref().map(f).filter(|v| v.is_finite())
}

/// The `eval --json` record of a simulated run: the paper metrics, with the drift and the
/// bias convergence of the recording evaluation.
fn sim_record(
    name: &str,
    pm: &PaperMetrics,
    rm: &cascade_ahrs_eval::RecordingMetrics,
    consistency: ConsistencyMetrics,
) -> EvalRecord {
    let rmse = |s: &Option<Stats>| st(s, |s| s.rmse);
    let mean = |s: &Option<Stats>| st(s, |s| s.mean);
    let max = |s: &Option<Stats>| st(s, |s| s.max_abs);
    EvalRecord {
        recording: name.to_string(),
        scored_samples: pm.all.n,
        inclination_rmse_deg: rmse(&pm.inclination_deg),
        inclination_mean_deg: mean(&pm.inclination_deg),
        inclination_max_deg: max(&pm.inclination_deg),
        roll_rmse_deg: rmse(&pm.all.roll_deg),
        pitch_rmse_deg: rmse(&pm.all.pitch_deg),
        heading_rmse_deg: rmse(&pm.all.yaw_deg),
        heading_absolute: true,
        heading_drift_deg_per_min: rm.heading_drift_deg_min.filter(|v| v.is_finite()),
        bias_rmse_deg_s: BiasAxes::per_axis(
            [&pm.bias_x_deg_s, &pm.bias_y_deg_s, &pm.bias_z_deg_s],
            rmse,
        ),
        bias_mean_deg_s: BiasAxes::per_axis(
            [&pm.bias_x_deg_s, &pm.bias_y_deg_s, &pm.bias_z_deg_s],
            mean,
        ),
        bias_max_deg_s: BiasAxes::per_axis(
            [&pm.bias_x_deg_s, &pm.bias_y_deg_s, &pm.bias_z_deg_s],
            max,
        ),
        bias_convergence_s: rm.bias_convergence_t_s,
        accel_flag_duty: pm.accel_duty,
        consistency,
    }
}

/// Score one filter's outputs on an input; with `keep_series`, also its error series.
fn score(
    input: &Input,
    out: &[FilterOut],
    keep_series: bool,
) -> Result<(EvalRecord, Option<f64>, Option<RecordingSeries>)> {
    match &input.truth {
        Truth::Sim(truth) => {
            let est = sim_est_samples(out);
            let pm = paper_metrics(&est, truth)
                .with_context(|| format!("scoring against the truth of {}", input.name))?;
            let opts = RecordingOptions {
                frd_like: true,
                heading_absolute: true,
                ..RecordingOptions::default()
            };
            let copts = ConsistencyOptions {
                fault: input.fault,
                true_mount_yaw_rad: input.true_mount_yaw_rad,
                ..ConsistencyOptions::default()
            };
            let (rm, series, c) =
                score_recording(&est, &est_extras(out), truth, &opts, &copts, keep_series)
                    .with_context(|| format!("scoring against the truth of {}", input.name))?;
            let straight = st(&pm.straight.yaw_deg, |s| s.rmse);
            Ok((sim_record(&input.name, &pm, &rm, c), straight, series))
        }
        Truth::Recording(loaded) => {
            let est = recording_est_samples(out);
            let (m, series, c) = logs::score(loaded, &est, &est_extras(out), keep_series)?;
            Ok((
                commands::eval_record(&input.name, &m, &est, c),
                None,
                series,
            ))
        }
    }
}

/// Inclination and heading errors of one filter over time (scored rows only), with their RMSE.
struct Curves {
    name: String,
    t_s: Vec<f64>,
    inclination_deg: Vec<f64>,
    heading_deg: Vec<f64>,
    inclination_rmse_deg: Option<f64>,
    heading_rmse_deg: Option<f64>,
}

fn curves(name: &str, s: &RecordingSeries, m: &EvalRecord) -> Curves {
    let mask = |v: &[f64]| -> Vec<f64> {
        v.iter()
            .zip(&s.scored)
            .map(|(x, ok)| if *ok { *x } else { f64::NAN })
            .collect()
    };
    Curves {
        name: name.to_string(),
        t_s: s.t_s.clone(),
        inclination_deg: mask(&s.inclination_deg),
        heading_deg: mask(&s.heading_deg),
        inclination_rmse_deg: m.inclination_rmse_deg,
        heading_rmse_deg: m.heading_rmse_deg,
    }
}

fn compare_input(input: &Input, keep_curves: bool) -> Result<(InputRecord, Vec<Curves>)> {
    let with_position = input.gnss_pos.iter().any(Option::is_some);
    let mut filters = build_filters(
        input.dt_s,
        &input.opts,
        input.has_mag,
        !input.gnss.is_empty(),
        with_position,
    )?;
    let bar = progress::bar(filters.len() as u64, &input.name);
    let mut records = Vec::new();
    let mut all_curves = Vec::new();
    for f in &mut filters {
        bar.set_message(format!("{}: {}", input.name, f.name()));
        let (out, ns) = f.feed_with_sigmas(&input.samples, &input.gnss, &input.gnss_pos);
        let (metrics, straight, series) =
            score(input, &out, keep_curves).with_context(|| format!("scoring {}", f.name()))?;
        if let Some(series) = &series {
            all_curves.push(curves(f.name(), series, &metrics));
        }
        records.push((
            f.name().to_string(),
            FilterRecord {
                metrics,
                ns_per_sample: ns,
                straight_heading_rmse_deg: straight,
            },
        ));
        bar.inc(1);
    }
    bar.finish_and_clear();
    Ok((
        InputRecord {
            recording: input.name.clone(),
            filters: Filters(records),
        },
        all_curves,
    ))
}

fn f3(v: Option<f64>) -> String {
    v.map_or_else(|| "-".into(), |v| format!("{v:.3}"))
}

/// The plain-text table of one input: one row per filter; for a fault scenario also the
/// recovery time, the overconfidence and the largest inclination error after the fault.
pub fn compare_table(r: &InputRecord) -> Table {
    let faults = r
        .filters
        .0
        .iter()
        .any(|(_, f)| f.metrics.consistency.recovery_time_s.is_some());
    let mut head = vec![
        "filter",
        "incl RMSE",
        "roll RMSE",
        "pitch RMSE",
        "yaw RMSE",
        "bx RMSE",
        "by RMSE",
        "bz RMSE",
    ];
    if faults {
        head.extend(["recovery s", "overconf", "max incl after"]);
    }
    head.push("ns/sample");
    let mut t = Table::new(head);
    for (name, f) in &r.filters.0 {
        let m = &f.metrics;
        let yaw = match m.heading_rmse_deg {
            Some(v) if !m.heading_absolute => format!("{v:.3}*"),
            v => f3(v),
        };
        let mut row = vec![
            name.clone(),
            f3(m.inclination_rmse_deg),
            f3(m.roll_rmse_deg),
            f3(m.pitch_rmse_deg),
            yaw,
            f3(m.bias_rmse_deg_s.x),
            f3(m.bias_rmse_deg_s.y),
            f3(m.bias_rmse_deg_s.z),
        ];
        if faults {
            let c = &m.consistency;
            let rec = match (c.recovery_time_s, c.recovered) {
                (Some(v), Some(false)) => format!("{v:.2}+"),
                (v, _) => v.map_or_else(|| "-".into(), |v| format!("{v:.2}")),
            };
            row.extend([rec, f3(c.overconfidence), f3(c.max_inclination_error_deg)]);
        }
        row.push(format!("{:.0}", f.ns_per_sample));
        t.add_row(row);
    }
    t
}

fn file_stem(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// A filter whose RMSE exceeds this many times the median RMSE of all filters (and at
/// least [`OFF_SCALE_MIN_DEG`]) is left out of a figure, so that a diverging filter does not
/// flatten the others; the figure's title and stderr say which.
const OFF_SCALE_MEDIAN_FACTOR: f64 = 4.0;
/// Lower bound of the off-scale threshold, deg.
const OFF_SCALE_MIN_DEG: f64 = 10.0;

fn median(mut v: Vec<f64>) -> Option<f64> {
    v.retain(|x| x.is_finite());
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    Some(v[v.len() / 2])
}

/// One figure overlaying the chosen error of every filter that has it and is on scale.
fn plot_errors(
    path: &Path,
    title: &str,
    y_label: &str,
    curves: &[Curves],
    pick: fn(&Curves) -> (&[f64], Option<f64>),
) -> Result<()> {
    let Some(first) = curves.first() else {
        return Ok(());
    };
    let t = &first.t_s;
    let with: Vec<&Curves> = curves
        .iter()
        .filter(|c| c.t_s.len() == t.len() && pick(c).1.is_some())
        .collect();
    let limit = median(with.iter().filter_map(|c| pick(c).1).collect())
        .map_or(f64::INFINITY, |m| {
            (OFF_SCALE_MEDIAN_FACTOR * m).max(OFF_SCALE_MIN_DEG)
        });
    let (drawn, off): (Vec<&Curves>, Vec<&Curves>) = with
        .into_iter()
        .partition(|c| pick(c).1.is_some_and(|r| r <= limit));
    // 8 colours, solid then dashed: distinct for up to 16 filters
    let series: Vec<Series<'_>> = drawn
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let s = Series::new(&c.name, pick(c).0, i % 8);
            if (i / 8) % 2 == 1 {
                s.dashed()
            } else {
                s
            }
        })
        .collect();
    let title = if off.is_empty() {
        title.to_string()
    } else {
        let names: Vec<&str> = off.iter().map(|c| c.name.as_str()).collect();
        eprintln!(
            "{}: not drawn (RMSE > {limit:.1} deg, off scale): {}",
            path.display(),
            names.join(", ")
        );
        format!(
            "{title}; {} off scale (RMSE > {limit:.1}°) not drawn",
            off.len()
        )
    };
    Ok(plot_angles(path, &title, y_label, t, &series)
        .with_context(|| format!("writing {}", path.display()))?)
}

fn write_plots(dir: &Path, name: &str, curves: &[Curves]) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let stem = file_stem(name);
    plot_errors(
        &dir.join(format!("{stem}-inclination.svg")),
        &format!("{name}: inclination error"),
        "inclination error [deg]",
        curves,
        |c| (&c.inclination_deg, c.inclination_rmse_deg),
    )?;
    plot_errors(
        &dir.join(format!("{stem}-heading.svg")),
        &format!("{name}: heading error"),
        "heading error [deg]",
        curves,
        |c| (&c.heading_deg, c.heading_rmse_deg),
    )
}

enum Arg {
    Scenario(Scenario),
    Recordings(Vec<PathBuf>),
}

fn parse_arg(a: &str) -> Result<Arg> {
    let p = Path::new(a);
    if p.exists() {
        return Ok(Arg::Recordings(commands::expand_recordings(&[
            p.to_path_buf()
        ])?));
    }
    match a.parse::<Scenario>() {
        Ok(s) => Ok(Arg::Scenario(s)),
        Err(_) => bail!(
            "`{a}` is neither a recording folder nor a scenario ({})",
            Scenario::NAMES
        ),
    }
}

/// One input of `compare` scored: the line naming its data, and its record.
#[derive(Debug)]
pub struct Compared {
    /// `name: N IMU samples at R Hz, M GNSS fixes[, with magnetometer]`.
    pub header: String,
    pub record: InputRecord,
}

enum Job {
    Scenario(Scenario),
    Recording(PathBuf),
}

/// `cascade-ahrs compare` without the printing: every input (scenarios, recordings of the
/// folders given) compared in parallel on the current rayon pool, one input per worker at a
/// time, the longest first (memory bounded by the inputs in flight; see
/// [`crate::parallel`]); figures written by the worker. Results in
/// the order of the inputs; the first failing input in that order gives the error.
pub fn compare_all(opts: &CompareOptions) -> Result<Vec<Compared>> {
    if opts.inputs.is_empty() {
        bail!(
            "give at least one scenario ({}) or recording folder",
            Scenario::NAMES
        );
    }
    let args: Vec<Arg> = opts
        .inputs
        .iter()
        .map(|a| parse_arg(a))
        .collect::<Result<_>>()?;
    let jobs: Vec<Job> = args
        .into_iter()
        .flat_map(|a| match a {
            Arg::Scenario(s) => vec![Job::Scenario(s)],
            Arg::Recordings(dirs) => dirs.into_iter().map(Job::Recording).collect(),
        })
        .collect();
    let run_one = |job: &Job| -> Result<Compared> {
        let input = match job {
            Job::Scenario(s) => {
                let profile = opts.profile.unwrap_or_else(|| s.default_profile());
                scenario_input(*s, profile, opts.seed, &opts.sim)?
            }
            Job::Recording(d) => recording_input(d)?,
        };
        let (rec, curves) = compare_input(&input, opts.plot.is_some())?;
        if let Some(dir) = &opts.plot {
            write_plots(dir, &input.name, &curves)
                .with_context(|| format!("writing the figures of {}", input.name))?;
        }
        let mag = if input.has_mag {
            ", with magnetometer"
        } else {
            ""
        };
        Ok(Compared {
            header: format!(
                "{}: {} IMU samples at {:.1} Hz, {} GNSS fixes{mag}",
                input.name,
                input.samples.len(),
                1.0 / input.dt_s,
                input.gnss.len()
            ),
            record: rec,
        })
    };
    // the work of a job in IMU samples, about: a recording's rows hold some 200 bytes of
    // its files (IMU and truth)
    let weight = |job: &Job| -> u64 {
        match job {
            Job::Scenario(s) => {
                let profile = opts.profile.unwrap_or_else(|| s.default_profile());
                let c = opts.sim.config(*s, profile, opts.seed);
                (s.duration_s() * c.imu_rate_hz) as u64
            }
            Job::Recording(d) => crate::parallel::input_bytes(d) / 200,
        }
    };
    let results = crate::parallel::map_heaviest_first(&jobs, weight, run_one);
    results.into_iter().collect()
}

/// The note printed under the tables of `compare`.
pub const COMPARE_NOTE: &str =
    "RMSE in deg (bias in deg/s), estimate - truth. yaw * = relative heading (initial \
             offset removed, no GNSS); scenarios: absolute heading, filters without a heading \
             reference start from the true heading; the cascades' and the INS's heading count \
             from when they have one. ns/sample: wall time of update + outputs. \
             Fault scenarios: recovery s = last inclination error > 1 deg after the fault end \
             (+ = not recovered by the end of the run), overconf = fraction of rows from 1 s \
             after the fault end with inclination error > 3 sigma + 0.5 deg.";
