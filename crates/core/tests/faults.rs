//! Issue "Never lost": recovery after faults and honest roll/pitch sigmas, on the fault
//! scenarios of `cascade-ahrs-sim` (GIVEN/WHEN/THEN). On the estimator before this change
//! the shock left the state ~70° off for 50 s with a 0.2° sigma, and the gap-turn never
//! recovered.

mod common;

use cascade_ahrs::math::{dcm_from_quat, Vec3};
use cascade_ahrs::{Estimator, Flags, Mode, Params, Platform};
use cascade_ahrs_sim::{simulate, Scenario, SimConfig, SimRun};

/// Inclination error (deg) and its 1σ (deg, from the roll and pitch σ) per IMU sample.
struct Series {
    t_s: Vec<f64>,
    err_deg: Vec<f64>,
    sigma_deg: Vec<f64>,
    flags: Vec<Flags>,
}

fn run_series(run: &SimRun, params: Params) -> Series {
    let mut est = Estimator::<f64>::new(params, run.dt_s).unwrap_or_else(|e| panic!("{e}"));
    let mut gnss = run.gnss.iter().peekable();
    let mut s = Series {
        t_s: vec![],
        err_deg: vec![],
        sigma_deg: vec![],
        flags: vec![],
    };
    // truth rows exist only where IMU rows do (the gap-turn has no rows in its gap)
    for (imu, truth) in run.imu.iter().zip(&run.truth) {
        assert!((imu.t_s - truth.t_s).abs() < 1e-9);
        let f = est.update_imu(imu.t_s, imu.gyr_rad_s, imu.acc_m_s2);
        while let Some(g) = gnss.next_if(|g| g.t_s <= imu.t_s) {
            est.update_gnss(g.t_s, g.vel_ned_m_s);
        }
        let down = dcm_from_quat(&truth.q_wxyz).row(2);
        let e = Vec3(est.down_sensor())
            .normalized()
            .dot(&down)
            .clamp(-1.0, 1.0);
        let (_, (sr, sp)) = est.roll_pitch_with_sigma_rad();
        s.t_s.push(imu.t_s);
        s.err_deg.push(e.acos().to_degrees());
        s.sigma_deg.push((sr * sr + sp * sp).sqrt().to_degrees());
        s.flags.push(f);
    }
    s
}

/// Last time the inclination error exceeds 1° after `end_s`, minus `end_s` (0 if never).
fn recovery_s(s: &Series, end_s: f64) -> f64 {
    s.t_s
        .iter()
        .zip(&s.err_deg)
        .filter(|(t, e)| **t >= end_s && **e > 1.0)
        .map(|(t, _)| t - end_s)
        .fold(0.0, f64::max)
}

/// Fraction of samples from 1 s after `end_s` whose error exceeds 3σ + 0.5°.
fn overconfidence(s: &Series, end_s: f64) -> f64 {
    let (mut n, mut over) = (0usize, 0usize);
    for k in 0..s.t_s.len() {
        if s.t_s[k] >= end_s + 1.0 {
            n += 1;
            if s.err_deg[k] > 3.0 * s.sigma_deg[k] + 0.5 {
                over += 1;
            }
        }
    }
    over as f64 / n.max(1) as f64
}

fn fault_run(scenario: Scenario, seed: u64) -> (SimRun, f64) {
    let run = simulate(&SimConfig::new(scenario, scenario.default_profile(), seed));
    let end = scenario
        .fault()
        .unwrap_or_else(|| panic!("{scenario} has no fault window"))
        .end_s;
    (run, end)
}

fn assert_recovers(scenario: Scenario) {
    for seed in 1..=3 {
        let (run, end) = fault_run(scenario, seed);
        let s = run_series(&run, common::params_for(&run, Mode::Recommended));
        let (rec, over) = (recovery_s(&s, end), overconfidence(&s, end));
        println!("{scenario} seed {seed}: recovery {rec:.2} s, overconfidence {over:.3}");
        assert!(rec <= 3.0, "{scenario} seed {seed}: recovery {rec} s");
        assert!(
            over <= 0.05,
            "{scenario} seed {seed}: overconfidence {over}"
        );
    }
}

/// GIVEN a unit at rest that takes a 0.5 s burst of saturated samples (gyro at ±2000 °/s,
/// accelerometer up to ±16 g) and then rests at the same attitude,
/// WHEN the Recommended cascade runs,
/// THEN the inclination error is below 1° within 3 s of the burst's end (seeds 1–3) and
/// at most 5 % of the samples after it lie beyond 3σ + 0.5°.
#[test]
fn shock_recovers_within_3_s() {
    assert_recovers(Scenario::Shock);
    // the burst is flagged and counted as saturation
    let (run, _) = fault_run(Scenario::Shock, 1);
    let s = run_series(&run, common::params_for(&run, Mode::Recommended));
    assert!(s.flags.iter().any(|f| f.contains(Flags::SATURATED)));
    assert!(s.flags.iter().any(|f| f.contains(Flags::TILT_REOPENED)));
}

/// GIVEN a 20 s logging gap during which the unit is turned to roll 60°, pitch −30°,
/// WHEN the cascade runs,
/// THEN it recovers within 3 s of the gap's end, with honest sigmas.
#[test]
fn gap_turn_recovers_within_3_s() {
    assert_recovers(Scenario::GapTurn);
}

/// GIVEN a log that starts while the unit spins at 2 rev/s,
/// WHEN the cascade runs,
/// THEN it recovers within 3 s of the spin's end.
#[test]
fn spin_start_recovers_within_3_s() {
    assert_recovers(Scenario::SpinStart);
}

/// GIVEN the unit turned through every orientation (full turns about x, y and combined
/// axes, through pitch ±90°) with short rests,
/// WHEN the cascade runs,
/// THEN the inclination error stays below 1° throughout. (The scenario's gyro outputs the
/// mean rate over each interval, as a digital MEMS gyro does; with instantaneous samples
/// the `current` gyro interpolation lags and the peak was 1.77°.)
#[test]
fn tumble_stays_within_1_deg() {
    for seed in 1..=3 {
        let (run, _) = fault_run(Scenario::Tumble, seed);
        let s = run_series(&run, common::params_for(&run, Mode::Recommended));
        let worst = s.err_deg.iter().skip(1).fold(0.0_f64, |m, e| m.max(*e));
        println!("tumble seed {seed}: largest inclination error {worst:.3} deg");
        assert!(worst <= 1.0, "tumble seed {seed}: {worst} deg");
    }
}

/// GIVEN S2, the vehicle scenario and the road scenario (exact truth; the last two with
/// engine and road vibration),
/// WHEN the Recommended cascade runs,
/// THEN the mean normalised error squared of roll and pitch lies in [0.3, 3] and at least
/// 80 % of the samples lie within ±2σ (before the accelerometer-bias consider variance
/// and the vibration low-pass: S2 roll 4.3, V pitch 7.3, road 7.6/14; the recording
/// gis-drive-seed1 had 69 and 146).
#[test]
fn roll_pitch_sigmas_are_honest() {
    for scenario in [Scenario::S2, Scenario::Vehicle, Scenario::Road] {
        let run = simulate(&SimConfig::new(scenario, scenario.default_profile(), 1));
        let mut est = Estimator::<f64>::new(common::params_for(&run, Mode::Recommended), run.dt_s)
            .unwrap_or_else(|e| panic!("{e}"));
        let mut gnss = run.gnss.iter().peekable();
        let (mut nees, mut inside, mut n) = ([0.0; 2], [0usize; 2], 0usize);
        for (imu, truth) in run.imu.iter().zip(&run.truth) {
            est.update_imu(imu.t_s, imu.gyr_rad_s, imu.acc_m_s2);
            while let Some(g) = gnss.next_if(|g| g.t_s <= imu.t_s) {
                est.update_gnss(g.t_s, g.vel_ned_m_s);
            }
            let ((r, p), (sr, sp)) = est.roll_pitch_with_sigma_rad();
            for (i, (e, s)) in [(r - truth.roll_rad, sr), (p - truth.pitch_rad, sp)]
                .into_iter()
                .enumerate()
            {
                nees[i] += (e / s) * (e / s);
                inside[i] += usize::from(e.abs() <= 2.0 * s);
            }
            n += 1;
        }
        for i in 0..2 {
            let (m, cov) = (nees[i] / n as f64, inside[i] as f64 / n as f64);
            println!(
                "{scenario} {}: NEES {m:.2}, 2σ coverage {cov:.3}",
                ["roll", "pitch"][i]
            );
            assert!((0.3..=3.0).contains(&m), "{scenario}: NEES {m}");
            assert!(cov >= 0.8, "{scenario}: coverage {cov}");
        }
    }
}

/// GIVEN the road scenario (a car at 5–25 m/s with 10–40 Hz vibration of 2 m/s² RMS while
/// moving, GNSS at 5 Hz),
/// WHEN the cascade measures the vibration low-pass (`accel_vibration_lowpass_s` = 0.1 s)
/// instead of the raw reading while GNSS-aided,
/// THEN the inclination RMSE drops below 0.1° and below half of the raw reading's (measured
/// 0.048° against 0.17°; the vibration raised the adaptive noise and the turn and
/// speed-change errors stayed in).
#[test]
fn vibration_lowpass_removes_road_vibration() {
    let run = simulate(&SimConfig::new(
        Scenario::Road,
        Scenario::Road.default_profile(),
        1,
    ));
    let rms = |p: Params| {
        let s = run_series(&run, p);
        (s.err_deg.iter().map(|e| e * e).sum::<f64>() / s.err_deg.len() as f64).sqrt()
    };
    let base = common::params_for(&run, Mode::Recommended);
    let (with, raw) = (
        rms(base),
        rms(Params {
            accel_vibration_lowpass_s: 0.0,
            ..base
        }),
    );
    println!("road inclination RMSE: vibration low-pass {with:.3} deg, raw {raw:.3} deg");
    assert!(with < 0.1 && raw > 2.0 * with, "{with} {raw}");
}

/// GIVEN 30 min of wave motion with an unlearnt 0.3–0.5 °/s turn-on bias and GNSS
/// velocity (no usable course),
/// WHEN the adaptive noise is bounded by the acceleration GNSS saw, from above
/// (`adaptive_noise_gnss_cap`) and from below (`adaptive_noise_gnss_floor`),
/// THEN, with the bias learnt only by the motion windows (slowly), the drift is less than
/// 60 % of the unbounded one (the state's own error no longer raises its measurement
/// noise, nor does an acceleration taken for tilt lower it).
#[test]
fn gnss_acceleration_bounds_the_adaptive_noise_on_waves() {
    let run = simulate(&SimConfig::new(
        Scenario::Ship,
        Scenario::Ship.default_profile(),
        1,
    ));
    let rms = |p: Params| {
        let s = run_series(&run, p);
        (s.err_deg.iter().map(|e| e * e).sum::<f64>() / s.err_deg.len() as f64).sqrt()
    };
    // (with the bias learnt by the GNSS mean windows, or the tilt held by the level
    // residuals and the in-motion alignment, the cap matters less: 1.22° against 1.37° with
    // every default; it is what keeps a state whose bias is not yet learnt and that nothing
    // else references from starving itself)
    let base = Params {
        bias_gnss_window_s: 0.0,
        tilt_accel_match: false,
        motion_alignment: false,
        ..common::params_for(&run, Mode::Recommended)
    };
    let (capped, free) = (
        rms(base),
        rms(Params {
            adaptive_noise_gnss_cap: false,
            adaptive_noise_gnss_floor: false,
            ..base
        }),
    );
    // measured: 3.10° against 8.04°
    println!("ship inclination RMSE: capped {capped:.2} deg, unbounded {free:.2} deg");
    assert!(capped < 0.6 * free, "{capped} {free}");
}

/// GIVEN 30 min of wave motion (seeds 1–3), whose surge and sway accelerations are no turn,
/// WHEN the unit is declared a vessel (`platform = "marine"`), so that the tilt's GNSS
/// acceleration compensation adds the velocity change the gyro's turn does not explain
/// (noise-weighted),
/// THEN the inclination RMSE is below 0.5° on every seed and no worse than with `ground`
/// (measured: 0.221/0.394/0.251° against 0.354/0.438/0.311°; VQF on the same runs
/// 1.16/1.14/1.16°), and below 0.35° on average.
#[test]
fn the_marine_platform_compensates_wave_accelerations() {
    let mut sum = 0.0;
    for seed in 1..=3 {
        let run = simulate(&SimConfig::new(
            Scenario::Ship,
            Scenario::Ship.default_profile(),
            seed,
        ));
        let rms = |p: Params| {
            let s = run_series(&run, p);
            (s.err_deg.iter().map(|e| e * e).sum::<f64>() / s.err_deg.len() as f64).sqrt()
        };
        let ground = Params {
            platform: Platform::Ground,
            ..common::params_for(&run, Mode::Recommended)
        };
        let marine = rms(Params {
            platform: Platform::Marine,
            ..ground
        });
        let ground = rms(ground);
        println!(
            "ship seed {seed}: inclination RMSE marine {marine:.3} deg, ground {ground:.3} deg"
        );
        assert!(
            marine < 0.5 && marine <= ground,
            "seed {seed}: {marine} {ground}"
        );
        sum += marine;
    }
    assert!(sum / 3.0 < 0.35, "{}", sum / 3.0);
}

/// GIVEN 30 min of wave motion (acceleration detected on almost every sample, so no quiet
/// bias window opens) with a 0.3–0.5 °/s turn-on bias on x and y,
/// WHEN the cascade runs with its motion bias windows (`bias_motion_window_s` = 10 s),
/// THEN the x and y bias are learnt to 0.05 °/s within the last 10 minutes (without them:
/// no bias update at all, and the tilt drifted by tens of degrees).
#[test]
fn motion_windows_learn_the_bias_on_waves() {
    let run = simulate(&SimConfig::new(
        Scenario::Ship,
        Scenario::Ship.default_profile(),
        1,
    ));
    // the motion windows alone (the GNSS mean windows, which learn it faster, off)
    let params = Params {
        bias_gnss_window_s: 0.0,
        ..common::params_for(&run, Mode::Recommended)
    };
    let mut est = Estimator::<f64>::new(params, run.dt_s).unwrap_or_else(|e| panic!("{e}"));
    let mut gnss = run.gnss.iter().peekable();
    let mut worst = 0.0f64;
    for (imu, truth) in run.imu.iter().zip(&run.truth) {
        est.update_imu(imu.t_s, imu.gyr_rad_s, imu.acc_m_s2);
        while let Some(g) = gnss.next_if(|g| g.t_s <= imu.t_s) {
            est.update_gnss(g.t_s, g.vel_ned_m_s);
        }
        if imu.t_s >= 1200.0 {
            let b = est.gyro_bias_rad_s();
            for i in 0..2 {
                worst = worst.max((b[i] - truth.bgyr_rad_s[i]).abs().to_degrees());
            }
        }
    }
    println!(
        "ship: largest x/y bias error over the last 10 min {worst:.4} deg/s, {} bias updates",
        est.counters().bias_updates
    );
    assert!(worst < 0.05, "{worst} deg/s");
}

/// GIVEN 30 min of wave motion (seeds 1–3: 0.3–0.5 °/s turn-on bias on x and y, GNSS
/// velocity but no usable course),
/// WHEN filter 2 also compares the mean readings of two 15 s halves between GNSS fixes
/// (`bias_gnss_window_s`), the GNSS mean accelerations' vertical part removed,
/// THEN the x/y bias is within 0.05 °/s from 5 min on and the inclination RMSE is below
/// 2° on every seed; without them it was 3.0°, 6.0° and 13.7° (the motion windows learnt
/// the bias only after 15 min on seed 3, while the tilt drifted by 20°).
#[test]
fn gnss_mean_windows_learn_the_bias_on_waves() {
    for seed in 1..=3 {
        let (run, base) = ship(seed);
        let mut est = Estimator::<f64>::new(base, run.dt_s).unwrap_or_else(|e| panic!("{e}"));
        let mut gnss = run.gnss.iter().peekable();
        let (mut worst, mut sq, mut n) = (0.0f64, 0.0f64, 0usize);
        for (imu, truth) in run.imu.iter().zip(&run.truth) {
            est.update_imu(imu.t_s, imu.gyr_rad_s, imu.acc_m_s2);
            while let Some(g) = gnss.next_if(|g| g.t_s <= imu.t_s) {
                est.update_gnss(g.t_s, g.vel_ned_m_s);
            }
            if imu.t_s >= 300.0 {
                let b = est.gyro_bias_rad_s();
                for i in 0..2 {
                    worst = worst.max((b[i] - truth.bgyr_rad_s[i]).abs().to_degrees());
                }
            }
            let down = dcm_from_quat(&truth.q_wxyz).row(2);
            let e = Vec3(est.down_sensor())
                .normalized()
                .dot(&down)
                .clamp(-1.0, 1.0);
            sq += e.acos().to_degrees().powi(2);
            n += 1;
        }
        let rms = (sq / n as f64).sqrt();
        let without = run_series(
            &run,
            Params {
                bias_gnss_window_s: 0.0,
                ..base
            },
        );
        let rms_without = (without.err_deg.iter().map(|e| e * e).sum::<f64>()
            / without.err_deg.len() as f64)
            .sqrt();
        println!(
            "ship seed {seed}: x/y bias error from 5 min {worst:.4} deg/s, inclination RMSE \
             {rms:.2} deg ({rms_without:.2} deg without the GNSS mean windows)"
        );
        assert!(worst < 0.05, "seed {seed}: {worst} deg/s");
        assert!(
            rms < 2.0 && rms < rms_without,
            "seed {seed}: {rms} {rms_without}"
        );
    }
}

/// The ship scenario of `seed` with its recommended parameters.
fn ship(seed: u64) -> (SimRun, Params) {
    let run = simulate(&SimConfig::new(
        Scenario::Ship,
        Scenario::Ship.default_profile(),
        seed,
    ));
    let p = common::params_for(&run, Mode::Recommended);
    (run, p)
}

/// Mean of `f(error, σ)` (degrees) over the samples from 5 minutes on.
fn mean_after_5_min(s: &Series, f: impl Fn(f64, f64) -> f64) -> f64 {
    let v: Vec<f64> = s
        .t_s
        .iter()
        .zip(s.err_deg.iter().zip(&s.sigma_deg))
        .filter(|(t, _)| **t >= 300.0)
        .map(|(_, (e, sg))| f(*e, *sg))
        .collect();
    v.iter().sum::<f64>() / v.len() as f64
}

/// GIVEN the ship's waves (GNSS velocity at 5 Hz; a heading from the acceleration matching),
/// WHEN the acceleration matching also measures the level error (`tilt_accel_match`: the
/// GNSS velocity change over each second against the specific force levelled by the tilt
/// over the same second),
/// THEN the inclination RMSE after the first 5 minutes is at least 5 % smaller on every
/// seed than without it (measured 0.125/0.124/0.126° against 0.175/0.164/0.179°).
#[test]
fn level_residual_sharpens_the_tilt_on_waves() {
    for seed in 1..=3 {
        let (run, base) = ship(seed);
        let rmse = |s: &Series| mean_after_5_min(s, |e, _| e * e).sqrt();
        let with = rmse(&run_series(&run, base));
        let without = rmse(&run_series(
            &run,
            Params {
                tilt_accel_match: false,
                ..base
            },
        ));
        println!("ship seed {seed}: inclination RMSE after 5 min {with:.3} deg ({without:.3} deg without)");
        assert!(with < 0.95 * without, "seed {seed}: {with} {without}");
    }
}

/// GIVEN the ship's waves, whose accelerations stay correlated over seconds (the per-sample
/// tilt filter counts each reading as independent),
/// WHEN the consistency monitor scales the tilt covariance the filter reports and the one
/// the GNSS-referenced measurements (mean windows, level residuals, alignments) are weighed
/// against (`tilt_sigma_monitor`),
/// THEN the inclination error after the first 5 minutes is within 3 times its reported
/// variance on every seed (`err² / (σ_r² + σ_p²)` in the mean, with the simulated sensor's
/// own accelerometer-bias σ), far closer than without the monitor, and the inclination RMSE
/// is lower with it (those measurements get their weight). Measured: 0.57/0.62/0.56
/// against 9.1/8.6/6.3, RMSE 0.354/0.438/0.311° against 0.583/0.532/0.406°.
#[test]
fn tilt_sigma_monitor_sees_the_waves() {
    for seed in 1..=3 {
        let (run, base) = ship(seed);
        let ratio = |s: &Series| mean_after_5_min(s, |e, sg| (e / sg).powi(2));
        let rms = |s: &Series| {
            (s.err_deg.iter().map(|e| e * e).sum::<f64>() / s.err_deg.len() as f64).sqrt()
        };
        let with = run_series(&run, base);
        let without = run_series(
            &run,
            Params {
                tilt_sigma_monitor: false,
                ..base
            },
        );
        let (w, wo) = (ratio(&with), ratio(&without));
        let (rw, rwo) = (rms(&with), rms(&without));
        println!(
            "ship seed {seed}: err²/σ² after 5 min {w:.2} ({wo:.2} without the monitor), \
             inclination RMSE {rw:.3} ({rwo:.3}) deg"
        );
        assert!(w < 3.0 && w < 0.5 * wo, "seed {seed}: {w} {wo}");
        assert!(rw < rwo, "seed {seed}: {rw} {rwo}");
    }
}

/// GIVEN S2 with no GNSS at all (an aircraft whose straight segments include smooth speed
/// changes: to the gyro and the accelerometer a level, straight acceleration looks like a
/// rest),
/// WHEN the cascade runs,
/// THEN the rests do not pull the tilt onto the accelerating reading: inclination RMSE stays
/// below 0.4° (trusting every rest without GNSS gave 1.46°, pitch 1.45°).
#[test]
fn straight_acceleration_without_gnss_is_not_a_rest() {
    let mut cfg = SimConfig::new(Scenario::S2, Scenario::S2.default_profile(), 1);
    cfg.gnss_rate_hz = 0.0;
    let run = simulate(&cfg);
    assert!(run.gnss.is_empty());
    let s = run_series(&run, common::params_for(&run, Mode::Recommended));
    let rms = (s.err_deg.iter().map(|e| e * e).sum::<f64>() / s.err_deg.len() as f64).sqrt();
    println!("S2 without GNSS: inclination RMSE {rms:.3} deg");
    assert!(rms < 0.4, "{rms}");
}

/// GIVEN the ship's waves from the first sample on (its first reading tilted by the wave
/// acceleration: up to 14° off on seed 2), GNSS velocity at 5 Hz and no course,
/// WHEN the in-motion alignment fits the attitude to the GNSS velocity changes less
/// gravity and the gyro-carried specific force of the first seconds (`motion_alignment`),
/// THEN it sets the attitude once, within the first 3 s (flag and counter), the
/// inclination RMSE over the first minute and over the whole run falls over the three
/// seeds and is at most 0.5° on each (issue "Never lost"): measured, aligned at
/// 2.2/1.6/1.6 s; first minute 1.82/2.31/1.55° against 1.67/4.42/3.02° without it, whole
/// run 0.354/0.438/0.311° against 0.329/0.817/0.567° (seed 1's first reading is close:
/// the fit costs it 0.025°).
#[test]
fn motion_alignment_starts_a_rolling_ship_from_its_attitude() {
    let (mut sum, mut sum_without) = ([0.0; 2], [0.0; 2]);
    for seed in 1..=3 {
        let (run, base) = ship(seed);
        let rms_to = |s: &Series, end_s: f64| {
            let v: Vec<f64> = s
                .t_s
                .iter()
                .zip(&s.err_deg)
                .filter(|(t, _)| **t < end_s)
                .map(|(_, e)| e * e)
                .collect();
            (v.iter().sum::<f64>() / v.len() as f64).sqrt()
        };
        let with = run_series(&run, base);
        let without = run_series(
            &run,
            Params {
                motion_alignment: false,
                ..base
            },
        );
        // when and how often it aligned
        let mut est = Estimator::<f64>::new(base, run.dt_s).unwrap_or_else(|e| panic!("{e}"));
        let mut gnss = run.gnss.iter().peekable();
        let mut first = None;
        for imu in &run.imu {
            est.update_imu(imu.t_s, imu.gyr_rad_s, imu.acc_m_s2);
            while let Some(g) = gnss.next_if(|g| g.t_s <= imu.t_s) {
                est.update_gnss(g.t_s, g.vel_ned_m_s);
                if first.is_none() && est.flags().contains(Flags::MOTION_ALIGNED) {
                    first = Some(g.t_s);
                }
            }
        }
        let (minute, minute_without) = (rms_to(&with, 60.0), rms_to(&without, 60.0));
        let (all, all_without) = (
            rms_to(&with, f64::INFINITY),
            rms_to(&without, f64::INFINITY),
        );
        println!(
            "ship seed {seed}: aligned at {first:?} s; inclination RMSE first minute \
             {minute:.2} ({minute_without:.2} without) deg, whole run {all:.3} ({all_without:.3})"
        );
        assert_eq!(est.counters().motion_alignments, 1, "seed {seed}");
        assert!(first.is_some_and(|t| t <= 3.0), "seed {seed}: {first:?}");
        assert!(all <= 0.5 && all < all_without + 0.05, "seed {seed}");
        sum = [sum[0] + minute, sum[1] + all];
        sum_without = [
            sum_without[0] + minute_without,
            sum_without[1] + all_without,
        ];
    }
    assert!(
        sum[0] < sum_without[0] && sum[1] < sum_without[1],
        "{sum:?} {sum_without:?}"
    );
}
