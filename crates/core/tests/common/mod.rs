//! Shared helpers of the scenario tests: run the cascade on a simulated run and score it.
#![allow(dead_code)]

use cascade_ahrs::{Estimator, Flags, Mode, Params};
use cascade_ahrs_eval::{paper_metrics, EstSample, PaperMetrics, TruthRef};
use cascade_ahrs_sim::SimRun;

/// Outputs per IMU sample.
pub struct Output {
    pub est: Vec<EstSample>,
    pub yaw_sigma_rad: Vec<f64>,
    pub flags: Vec<Flags>,
    pub gnss_used: u64,
    pub gnss_rejected: u64,
}

/// Parameters of `mode` with the sensor's datasheet noise and the simulator's g.
pub fn params_for(run: &SimRun, mode: Mode) -> Params {
    let s = run.config.sensor();
    let base = Params::for_mode(mode);
    // An ideal (noise-free) sensor keeps the default densities: they must be > 0.
    let or_default = |v: f64, d: f64| if v > 0.0 { v } else { d };
    Params {
        gyro_noise_density_rad_s_sqrt_hz: or_default(
            s.gyro_noise_density_rad_s_sqrt_hz,
            base.gyro_noise_density_rad_s_sqrt_hz,
        ),
        accel_noise_density_m_s2_sqrt_hz: or_default(
            s.accel_noise_density_m_s2_sqrt_hz,
            base.accel_noise_density_m_s2_sqrt_hz,
        ),
        gravity_m_s2: run.config.gravity_m_s2,
        // as the CLI's `params_for`: the profile's accelerometer bias RMS and a 0.005 m/s²
        // residual, in quadrature
        accel_bias_sigma_m_s2: (s.accel_bias_m_s2.iter().map(|b| b * b).sum::<f64>() / 3.0
            + 0.005 * 0.005)
            .sqrt(),
        ..base
    }
}

/// Replay a simulated run through `est`: each IMU sample, then the GNSS fixes up to its time
/// (each fix after the first IMU sample at or after it); `each(k, est, used)` after sample
/// `k`, with the number of fixes used and rejected on that sample.
pub fn replay(
    run: &SimRun,
    est: &mut Estimator<f64>,
    mut each: impl FnMut(usize, &mut Estimator<f64>, (u64, u64)),
) {
    let mut gnss = run.gnss.iter().peekable();
    for (k, s) in run.imu.iter().enumerate() {
        est.update_imu(s.t_s, s.gyr_rad_s, s.acc_m_s2);
        let mut counts = (0, 0);
        while let Some(g) = gnss.peek() {
            if g.t_s > s.t_s {
                break;
            }
            if est.update_gnss(g.t_s, g.vel_ned_m_s).is_used() {
                counts.0 += 1;
            } else {
                counts.1 += 1;
            }
            gnss.next();
        }
        each(k, est, counts);
    }
}

/// Run the cascade over a simulated run (GNSS applied after the first IMU sample at or after it).
pub fn run(run: &SimRun, params: Params) -> Output {
    let mut est = Estimator::<f64>::new(params, run.dt_s).unwrap_or_else(|e| panic!("{e}"));
    let mut out = Output {
        est: Vec::with_capacity(run.imu.len()),
        yaw_sigma_rad: Vec::with_capacity(run.imu.len()),
        flags: Vec::with_capacity(run.imu.len()),
        gnss_used: 0,
        gnss_rejected: 0,
    };
    replay(run, &mut est, |k, est, (used, rejected)| {
        let s = &run.imu[k];
        out.gnss_used += used;
        out.gnss_rejected += rejected;
        let f = est.flags();
        out.est.push(EstSample {
            t_s: s.t_s,
            roll_rad: est.roll_rad(),
            pitch_rad: est.pitch_rad(),
            yaw_rad: if f.contains(Flags::HEADING_INITIALISED) {
                est.yaw_rad()
            } else {
                f64::NAN
            },
            bias_rad_s: Some(est.gyro_bias_rad_s()),
            grav_sensor: Some(est.down_sensor()),
            accel_flag: f.contains(Flags::ACCEL_DETECTED),
            gnss_used: f.contains(Flags::GNSS_USED),
        });
        out.yaw_sigma_rad.push(est.yaw_sigma_rad());
        out.flags.push(f);
    });
    out
}

/// Truth of a simulated run in the evaluation form.
pub fn truth(run: &SimRun) -> Vec<TruthRef> {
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

/// Run and score.
pub fn score(sim: &SimRun, params: Params) -> (Output, PaperMetrics) {
    let out = run(sim, params);
    let m = paper_metrics(&out.est, &truth(sim)).unwrap_or_else(|e| panic!("{e}"));
    (out, m)
}

/// RMSE of an optional statistic (NaN when absent).
pub fn rmse(s: &Option<cascade_ahrs_eval::Stats>) -> f64 {
    s.as_ref().map_or(f64::NAN, |s| s.rmse)
}
