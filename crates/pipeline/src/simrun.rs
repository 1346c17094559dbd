//! Run the estimator on a simulated scenario and score it against the exact truth.

use crate::error::{bail, Result};
use crate::replay::{self, EstOut, GnssIn, ImuIn};
use anyhow::Context;
use cascade_ahrs::{Flags, Mode, Params};
use cascade_ahrs_eval::{paper_metrics, EstSample, PaperMetrics, TruthRef};
use cascade_ahrs_sim::SimRun;

/// IMU samples of a simulated run, in the replay's form.
pub fn imu_of(run: &SimRun) -> impl Iterator<Item = ImuIn> + '_ {
    run.imu.iter().map(|s| ImuIn {
        t_s: s.t_s,
        gyr_rad_s: s.gyr_rad_s,
        acc_m_s2: s.acc_m_s2,
    })
}

/// GNSS fixes of a simulated run, in the replay's form.
pub fn gnss_of(run: &SimRun) -> impl Iterator<Item = GnssIn> + '_ {
    run.gnss.iter().map(|g| GnssIn {
        t_s: g.t_s,
        vel_ned_m_s: g.vel_ned_m_s,
    })
}

/// The evaluation form of the estimator outputs.
pub fn est_samples(out: &[EstOut]) -> Vec<EstSample> {
    out.iter()
        .map(|o| EstSample {
            t_s: o.t_s,
            roll_rad: o.roll_rad,
            pitch_rad: o.pitch_rad,
            yaw_rad: if o.has(Flags::HEADING_INITIALISED) {
                o.yaw_rad
            } else {
                f64::NAN
            },
            bias_rad_s: Some(o.bias_rad_s),
            grav_sensor: Some(o.down_sensor),
            accel_flag: o.has(Flags::ACCEL_DETECTED),
            gnss_used: o.has(Flags::GNSS_USED),
        })
        .collect()
}

/// The evaluation form of the simulator truth.
pub fn truth_refs(run: &SimRun) -> Vec<TruthRef> {
    run.truth
        .iter()
        .map(|t| TruthRef {
            t_s: t.t_s,
            q_wxyz: Some(t.q_wxyz),
            bias_rad_s: Some(t.bgyr_rad_s),
            yaw_rate_rad_s: Some(t.euler_rate_rad_s[2]),
            movement: None,
        })
        .collect()
}

/// Estimator outputs and their metrics for one simulated run.
#[derive(Debug)]
pub struct Scored {
    pub out: Vec<EstOut>,
    pub metrics: PaperMetrics,
}

/// Run one mode (or explicit parameters) on a simulated run and score it.
pub fn run_and_score(run: &SimRun, params: Params) -> Result<Scored> {
    let (out, _) = replay::run_collect(params, run.dt_s, imu_of(run), gnss_of(run))
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let metrics = paper_metrics(&est_samples(&out), &truth_refs(run))
        .context("scoring the estimate against the simulator truth")?;
    Ok(Scored { out, metrics })
}

/// Parameters of a mode, adapted to a simulated run's sensor and gravity.
///
/// The simulator states its noise densities and gravity; a user configures the
/// same from a datasheet. The detector threshold of the vehicle scenario is set
/// from its first stationary 10 s, as SCENARIO.md §8 and ALGORITHM.md §10 say.
pub fn params_for(run: &SimRun, mode: Mode) -> Params {
    let sensor = run.config.sensor();
    let mut p = Params::for_mode(mode);
    p.gyro_noise_density_rad_s_sqrt_hz = sensor.gyro_noise_density_rad_s_sqrt_hz;
    p.accel_noise_density_m_s2_sqrt_hz = sensor.accel_noise_density_m_s2_sqrt_hz;
    // SCENARIO.md §2: the same g in the simulator and the filters (both modes).
    p.gravity_m_s2 = run.config.gravity_m_s2;
    p.accel_bias_sigma_m_s2 = sim_accel_bias_sigma_m_s2(&sensor.accel_bias_m_s2);
    p
}

/// Residual accelerometer error of a simulated sensor besides its bias, m/s²: the
/// filter's own model error (correlated external acceleration treated as white noise),
/// of the size of a 0.05 % scale-factor and misalignment error at 1 g.
const SIM_ACCEL_RESIDUAL_M_S2: f64 = 0.005;

/// `accel_bias_sigma_m_s2` for a simulated sensor: the RMS of its per-axis accelerometer
/// bias (what a datasheet would state) and the residual error, in quadrature.
pub fn sim_accel_bias_sigma_m_s2(bias_m_s2: &[f64; 3]) -> f64 {
    let ms = bias_m_s2.iter().map(|b| b * b).sum::<f64>() / 3.0;
    (ms + SIM_ACCEL_RESIDUAL_M_S2 * SIM_ACCEL_RESIDUAL_M_S2).sqrt()
}

/// Keep the first `duration_s` seconds of a simulated run (IMU, truth and GNSS up to and
/// including that time), for short sample recordings (`simulate --duration-s`).
pub fn truncate(run: &mut SimRun, duration_s: f64) -> Result<()> {
    if !(duration_s.is_finite() && duration_s > 0.0) {
        bail!("--duration-s must be a positive number of seconds, got {duration_s}");
    }
    if duration_s >= run.duration_s {
        return Ok(());
    }
    // Absorbs the round-off of k·dt against a decimal duration.
    let end = duration_s + 1e-9;
    run.imu.retain(|s| s.t_s <= end);
    run.truth.retain(|s| s.t_s <= end);
    run.gnss.retain(|g| g.t_s <= end);
    run.duration_s = duration_s;
    Ok(())
}

/// Record in `meta.json` that the run was cut short of its scenario.
pub fn note_truncation(run: &SimRun, dir: &std::path::Path) -> Result<()> {
    let path = dir.join("meta.json");
    let text =
        std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    let mut meta: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))?;
    let full = run.config.scenario.duration_s();
    if run.duration_s < full {
        let note = format!(
            "Truncated: the first {} s of the {} s scenario {} (simulate --duration-s {}).",
            run.duration_s, full, run.config.scenario, run.duration_s
        );
        if let Some(q) = meta.get_mut("quirks").and_then(|q| q.as_array_mut()) {
            q.push(serde_json::Value::String(note));
        }
        if let Some(src) = meta.get_mut("source").and_then(|s| s.as_object_mut()) {
            src.insert("scenario_duration_s".to_owned(), full.into());
            src.insert("truncated_to_s".to_owned(), run.duration_s.into());
        }
    }
    let out = serde_json::to_string_pretty(&meta)
        .with_context(|| format!("formatting {}", path.display()))?;
    Ok(std::fs::write(&path, out + "\n").with_context(|| format!("writing {}", path.display()))?)
}

/// Simulator options shared by `simulate`, `compare` and `demo` (applied on top of the
/// scenario's defaults, [`cascade_ahrs_sim::SimConfig::new`]).
#[derive(Clone, Debug, Default)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
pub struct SimArgs {
    /// Crab angle, deg: on s1/s2 a wind so that the GNSS course differs from the heading by
    /// up to this angle; on the other scenarios a mount yaw of the IMU relative to the body
    #[cfg_attr(feature = "clap", arg(long, value_name = "DEG"))]
    pub crab_deg: Option<f64>,
    /// GNSS reports a spurious 2-4 m/s velocity in random directions for the first S seconds
    #[cfg_attr(feature = "clap", arg(long, value_name = "S"))]
    pub spurious_start_s: Option<f64>,
    /// Gyro range (saturation), deg/s (default 2000)
    #[cfg_attr(feature = "clap", arg(long, value_name = "DPS"))]
    pub gyro_range_dps: Option<f64>,
    /// Accelerometer range (saturation), g (default 16)
    #[cfg_attr(feature = "clap", arg(long, value_name = "G"))]
    pub accel_range_g: Option<f64>,
    /// GNSS rate, Hz (default 5; 0 = none, the default of the fault scenarios)
    #[cfg_attr(feature = "clap", arg(long, value_name = "HZ"))]
    pub gnss_rate_hz: Option<f64>,
    /// GNSS latency, s: each fix reports the velocity of this long before its stamp (default 0)
    #[cfg_attr(feature = "clap", arg(long, value_name = "S"))]
    pub gnss_latency_s: Option<f64>,
}

impl SimArgs {
    /// The configuration of `scenario` with these options applied.
    pub fn config(
        &self,
        scenario: cascade_ahrs_sim::Scenario,
        profile: cascade_ahrs_sim::Profile,
        seed: u64,
    ) -> cascade_ahrs_sim::SimConfig {
        let mut c = cascade_ahrs_sim::SimConfig::new(scenario, profile, seed);
        if let Some(v) = self.crab_deg {
            c.crab_deg = v;
        }
        if let Some(v) = self.spurious_start_s {
            c.gnss_spurious_start_s = v;
        }
        if let Some(v) = self.gyro_range_dps {
            c.gyro_range_rad_s = v.to_radians();
        }
        if let Some(v) = self.accel_range_g {
            c.accel_range_m_s2 = v * cascade_ahrs_sim::profile::STANDARD_GRAVITY_M_S2;
        }
        if let Some(v) = self.gnss_rate_hz {
            c.gnss_rate_hz = v;
        }
        if let Some(v) = self.gnss_latency_s {
            c.gnss_latency_s = v;
        }
        c
    }

    /// A suffix naming the options that differ from the defaults (for input names).
    pub fn suffix(&self) -> String {
        let mut s = String::new();
        if let Some(v) = self.crab_deg {
            s += &format!("-crab{v}");
        }
        if let Some(v) = self.spurious_start_s {
            s += &format!("-spurious{v}");
        }
        if let Some(v) = self.gyro_range_dps {
            s += &format!("-gyro{v}dps");
        }
        if let Some(v) = self.accel_range_g {
            s += &format!("-acc{v}g");
        }
        if let Some(v) = self.gnss_rate_hz {
            s += &format!("-gnss{v}hz");
        }
        if let Some(v) = self.gnss_latency_s {
            s += &format!("-latency{v}s");
        }
        s
    }
}
