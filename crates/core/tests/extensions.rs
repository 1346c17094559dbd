//! One scenario test per extension of `Mode::Recommended` beyond the specification
//! (docs/extensions.md): each shows the effect by running with and without it.

mod common;
use cascade_ahrs::math::{dcm_from_euler, rotation_exp, Mat3, Vec3};
use cascade_ahrs::{AccelLowpass, Estimator, GyroInterpolation, Mode, Params, TiltPropagation};
use cascade_ahrs_sim::{simulate, Profile, Scenario, SimConfig};
use common::rmse;

const DEG: f64 = std::f64::consts::PI / 180.0;
const G: f64 = 9.80665;

/// Deterministic normal numbers (LCG + Box–Muller) for the synthetic tests.
struct Normal(u64);
impl Normal {
    fn next(&mut self) -> f64 {
        let mut u = || {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        let (a, b) = (u(), u());
        (-2.0 * a.ln()).sqrt() * (2.0 * std::f64::consts::PI * b).cos()
    }
}

/// How the simulated gyro samples the rate.
#[derive(Clone, Copy, PartialEq)]
enum GyroSampling {
    /// The rate at the sample instant.
    Instant,
    /// The mean rate over the interval the sample ends (digital MEMS gyros).
    IntervalMean,
}

/// Run a body-rate profile `w(t)` from level at 100 Hz with a noise-free accelerometer
/// (no external acceleration) and return the largest inclination error, degrees.
fn max_inclination_error(
    p: Params,
    w: impl Fn(f64) -> Vec3<f64>,
    gyro_scale: f64,
    t_end: f64,
) -> f64 {
    max_inclination_error_sampled(p, w, gyro_scale, t_end, GyroSampling::Instant)
}

/// [`max_inclination_error`] with a choice of gyro sampling.
fn max_inclination_error_sampled(
    p: Params,
    w: impl Fn(f64) -> Vec3<f64>,
    gyro_scale: f64,
    t_end: f64,
    sampling: GyroSampling,
) -> f64 {
    let dt = 0.01;
    let mut est = Estimator::<f64>::new(p, dt).unwrap_or_else(|e| panic!("{e}"));
    // truth: integrate C' = C [ω×] finely (100 substeps per sample)
    let mut c = Mat3::identity();
    let mut worst: f64 = 0.0;
    let n = (t_end / dt).round() as usize;
    for k in 0..=n {
        let t = k as f64 * dt;
        let mut mean_rate = w(t);
        if k > 0 {
            mean_rate = Vec3::zero();
            for j in 0..100 {
                let ts = t - dt + (j as f64 + 0.5) * dt / 100.0;
                c = c.mul_mat(&rotation_exp(&w(ts).scale(dt / 100.0)));
                mean_rate += w(ts).scale(0.01);
            }
        }
        let down = c.row(2);
        let f = down.scale(-G);
        let rate = match sampling {
            GyroSampling::Instant => w(t),
            GyroSampling::IntervalMean => mean_rate,
        };
        let gyr = rate.scale(1.0 + gyro_scale);
        est.update_imu(t, gyr.0, f.0);
        let d = Vec3(est.down_sensor());
        let ang = d.cross(&down).norm().atan2(d.dot(&down)) / DEG;
        worst = worst.max(ang);
    }
    worst
}

/// GIVEN a rotation at 720 °/s about a horizontal body axis (the down vector turns
/// with it), WHEN the tilt prediction is exact (Rodrigues) rather than first order,
/// THEN the inclination error stays small; the first-order step under-rotates by
/// θ³/3 per sample (θ = 0.126 rad) and loses degrees within a second.
#[test]
fn exact_tilt_rotation_at_fast_rates() {
    let w = |_t: f64| Vec3::new(720.0 * DEG, 0.0, 0.0);
    // white gyro noise only, so the accelerometer corrects slowly and the
    // integration error shows
    let base = Params {
        gyro_scale_uncertainty: 0.0,
        ..Params::default()
    };
    let exact = max_inclination_error(base, w, 0.0, 1.0);
    let first = max_inclination_error(
        Params {
            tilt_propagation: TiltPropagation::FirstOrder,
            ..base
        },
        w,
        0.0,
        1.0,
    );
    assert!(exact < 0.3, "exact rotation error {exact} deg");
    assert!(
        first > 1.0 && first > 5.0 * exact,
        "first-order {first} vs exact {exact} deg"
    );
}

/// GIVEN a gyro sampled at the instant and a rate about a horizontal axis that ramps at
/// 1500 °/s², WHEN the step uses the midpoint of the two gyro samples rather than holding
/// the previous one, THEN the tilt follows; holding lags by ω̇Δt/2 per step.
#[test]
fn midpoint_gyro_under_angular_acceleration() {
    let w = |t: f64| Vec3::new(0.0, 1500.0 * DEG * t, 0.0);
    let base = Params {
        gyro_scale_uncertainty: 0.0,
        gyro_interpolation: GyroInterpolation::Midpoint,
        ..Params::default()
    };
    let mid = max_inclination_error(base, w, 0.0, 0.6);
    let held = max_inclination_error(
        Params {
            gyro_interpolation: GyroInterpolation::Previous,
            ..base
        },
        w,
        0.0,
        0.6,
    );
    assert!(mid < 0.3, "midpoint error {mid} deg");
    assert!(
        held > 1.0 && held > 5.0 * mid,
        "held {held} vs midpoint {mid} deg"
    );
}

/// GIVEN a gyro whose samples are the mean rate over the interval each one ends (as a
/// digitally filtered MEMS gyro outputs) and a rate that ramps at 1500 °/s², WHEN each
/// step integrates the sample that ends it (the default), THEN the tilt follows; the
/// midpoint of two such samples is the rate half a sample earlier, and the tilt lags by
/// ωΔt/2 (4.5° at 900 °/s).
#[test]
fn current_gyro_sample_for_interval_mean_gyros() {
    let w = |t: f64| Vec3::new(0.0, 1500.0 * DEG * t, 0.0);
    let base = Params {
        gyro_scale_uncertainty: 0.0,
        ..Params::default()
    };
    assert_eq!(base.gyro_interpolation, GyroInterpolation::Current);
    let mean = GyroSampling::IntervalMean;
    let current = max_inclination_error_sampled(base, w, 0.0, 0.6, mean);
    let mid = max_inclination_error_sampled(
        Params {
            gyro_interpolation: GyroInterpolation::Midpoint,
            ..base
        },
        w,
        0.0,
        0.6,
        mean,
    );
    assert!(current < 0.3, "current-sample error {current} deg");
    assert!(
        mid > 1.0 && mid > 5.0 * current,
        "midpoint {mid} vs current sample {current} deg"
    );
}

/// GIVEN a gyro with a 3 % scale-factor error turning 2 s at 360 °/s and then holding,
/// WHEN the tilt process noise includes the scale-factor term, THEN the covariance
/// opens during the rotation and the accelerometer pulls the tilt back faster: the
/// worst error is smaller than with white gyro noise only.
#[test]
fn scale_factor_noise_speeds_recovery() {
    let w = |t: f64| {
        if t < 2.0 {
            Vec3::new(360.0 * DEG * 0.6, 360.0 * DEG * 0.8, 0.0)
        } else {
            Vec3::zero()
        }
    };
    // the raw accelerometer as the measurement, so only the covariance differs
    let base = Params {
        accel_lowpass_s: 0.0,
        ..Params::default()
    };
    let with = max_inclination_error(base, w, 0.03, 6.0);
    let without = max_inclination_error(
        Params {
            gyro_scale_uncertainty: 0.0,
            ..base
        },
        w,
        0.03,
        6.0,
    );
    assert!(with < 0.7 * without, "with {with} vs without {without} deg");
}

/// GIVEN a level, static IMU with a z-gyro bias of 0.25 °/s, WHEN rest detection feeds
/// the bias filter, THEN the z bias (along gravity, unobservable to the windowed
/// observation of §5.5) converges; without it, it stays at its initial 0.
#[test]
fn rest_detection_observes_the_bias_along_gravity() {
    let run = |rest: bool| {
        let p = Params {
            rest_detection: rest,
            ..Params::default()
        };
        let mut est = Estimator::<f64>::new(p, 0.01).unwrap_or_else(|e| panic!("{e}"));
        let mut n = Normal(7);
        let sg = 0.01 * DEG / 0.1;
        let sa = 300e-6 * G / 0.1;
        for k in 0..3000 {
            let gyr = [0.2 * DEG, -0.3 * DEG, 0.25 * DEG].map(|b| b + sg * n.next());
            let acc = [0.0, 0.0, -G].map(|a| a + sa * n.next());
            est.update_imu(k as f64 * 0.01, gyr, acc);
        }
        est.gyro_bias_rad_s()[2] / DEG
    };
    let with = run(true);
    let without = run(false);
    assert!(
        (with - 0.25).abs() < 0.02,
        "z bias with rest detection {with} deg/s"
    );
    assert!(
        (without - 0.25).abs() > 0.2,
        "z bias without {without} deg/s"
    );
}

/// GIVEN the vehicle scenario, whose first acceleration starts inside a bias window,
/// WHEN the bias update has the χ² innovation gate, THEN tilt stays accurate; without
/// the gate that one update corrupts the bias and the tilt diverges.
#[test]
fn innovation_gate_protects_the_bias_at_launch() {
    let run = simulate(&SimConfig::new(Scenario::Vehicle, Profile::Adis16488, 1));
    // the gate alone: no rests and no motion windows (with motion windows the gated
    // roll RMSE is 0.33°, ungated 21°)
    let base = Params {
        rest_detection: false,
        bias_motion_window_s: 0.0,
        ..common::params_for(&run, Mode::Recommended)
    };
    let (_, gated) = common::score(&run, base);
    let (_, open) = common::score(
        &run,
        Params {
            bias_innovation_gate: f64::INFINITY,
            ..base
        },
    );
    let (g, o) = (rmse(&gated.all.roll_deg), rmse(&open.all.roll_deg));
    assert!(g < 0.3, "gated roll RMSE {g}");
    assert!(o > 3.0 * g, "ungated roll RMSE {o} vs gated {g}");
}

/// GIVEN S2 without zero-rate (rest) updates, WHEN the heading filter also estimates the
/// residual z bias from the GNSS course (2-state), THEN heading RMSE is lower than with
/// the 1-state filter of the specification, on every seed. (With rest updates the z bias
/// is already observed and the two are within 0.02°: docs/extensions.md.)
#[test]
fn two_state_heading_filter_lowers_heading_error() {
    for seed in 1..=3 {
        let run = simulate(&SimConfig::new(Scenario::S2, Profile::Consumer, seed));
        let p = Params {
            rest_detection: false,
            heading_bias_state: true,
            // the course alone: without rest updates the tilt error biases the
            // acceleration matching (docs/extensions.md, "Heading aiding")
            accel_match: false,
            ..common::params_for(&run, Mode::Recommended)
        };
        let (_, two) = common::score(&run, p);
        let (_, one) = common::score(
            &run,
            Params {
                heading_bias_state: false,
                ..p
            },
        );
        let (a, b) = (rmse(&two.all.yaw_deg), rmse(&one.all.yaw_deg));
        assert!(a < 0.15 && a < b, "seed {seed}: 2-state {a} vs 1-state {b}");
    }
}

/// GIVEN a tilted unit shaken back and forth horizontally (±6 m/s² at 1 Hz, as a hand
/// moves a phone) with a 0.2 °/s gyro error that the bias filter cannot learn while it
/// moves, WHEN the tilt measurement goes through the gyro-carried low-pass, THEN the
/// zero-mean acceleration averages out and the tilt error is much smaller.
#[test]
fn accel_lowpass_averages_oscillating_acceleration() {
    let with = shaken_worst_error(Params::default());
    let without = shaken_worst_error(Params {
        accel_lowpass_s: 0.0,
        ..Params::default()
    });
    assert!(
        with < 0.5 * without,
        "low-pass {with} vs none {without} deg"
    );
}

/// Worst inclination error after the first 10 s of 60 s of the shaken unit (tilted
/// 10°/−5°, ±6 m/s² at 1 Hz along north, 0.2 °/s x-gyro error, no rest updates).
fn shaken_worst_error(p: Params) -> f64 {
    shaken_worst_error_with_gyro_error(p, 0.2 * DEG)
}

/// [`shaken_worst_error`] with a chosen x-gyro error, rad/s.
fn shaken_worst_error_with_gyro_error(p: Params, gyro_error_rad_s: f64) -> f64 {
    // a bias the filter cannot learn: no rests and no motion windows (which learn part of
    // it here and cut the worst error to 2.7° with the low-pass, 3.6° without)
    let p = Params {
        rest_detection: false,
        bias_motion_window_s: 0.0,
        ..p
    };
    let mut est = Estimator::<f64>::new(p, 0.01).unwrap_or_else(|e| panic!("{e}"));
    let c = dcm_from_euler(10.0 * DEG, -5.0 * DEG, 0.0);
    let mut worst: f64 = 0.0;
    for k in 0..6000 {
        let t = k as f64 * 0.01;
        let a_ned = Vec3::new(6.0 * (2.0 * std::f64::consts::PI * t).sin(), 0.0, 0.0);
        // f = Cᵀ(a − g e3)
        let f = c.transpose().mul_vec(&(a_ned - Vec3::new(0.0, 0.0, G)));
        est.update_imu(t, [gyro_error_rad_s, 0.0, 0.0], f.0);
        if k > 1000 {
            let d = Vec3(est.down_sensor());
            let down = c.row(2);
            worst = worst.max(d.cross(&down).norm().atan2(d.dot(&down)) / DEG);
        }
    }
    worst
}

/// GIVEN S2, whose turns start and stop instantly, WHEN the turning acceleration
/// `ψ̇ × v` (gyro heading rate, last GNSS velocity turned to the present) is removed from
/// the tilt measurement, THEN roll is better than without compensation, and far better
/// than with the acceleration differenced from consecutive fixes, which lags each turn's
/// onset and end by a fix interval.
#[test]
fn turn_rate_compensation_removes_the_turn_acceleration() {
    let run = simulate(&SimConfig::new(Scenario::S2, Profile::Consumer, 1));
    let p = common::params_for(&run, Mode::Recommended);
    let roll = |p: Params| rmse(&common::score(&run, p).1.all.roll_deg);
    let turn = roll(p);
    let differenced = roll(Params {
        gnss_accel_turn_rate: false,
        ..p
    });
    // without compensation the adaptive noise's GNSS floor holds all of the turn's
    // acceleration as noise, which covers most of it: compare the compensation alone
    let floorless = Params {
        adaptive_noise_gnss_floor: false,
        ..p
    };
    let turn_alone = roll(floorless);
    let none = roll(Params {
        gnss_accel_compensation: false,
        ..floorless
    });
    // measured: 0.037° (0.030° without the floor, against 0.049° without compensation)
    // and 0.16° differenced
    assert!(
        turn < 0.045 && turn_alone < 0.8 * none && turn < 0.4 * differenced,
        "roll RMSE: turn rate {turn} ({turn_alone} without the floor), none {none}, \
         differenced {differenced}"
    );
}

/// GIVEN S2 with GNSS velocity, WHEN the tilt measurement is the raw reading while fixes
/// arrive (the default) rather than the low-passed one, THEN the adaptive noise sees a
/// speed change or a pitch-over at once: pitch RMSE is several times lower.
#[test]
fn raw_measurement_while_gnss_aided() {
    let run = simulate(&SimConfig::new(Scenario::S2, Profile::Consumer, 1));
    let p = common::params_for(&run, Mode::Recommended);
    let pitch = |p: Params| rmse(&common::score(&run, p).1.all.pitch_deg);
    let raw = pitch(p);
    let lowpassed = pitch(Params {
        accel_lowpass_with_gnss: true,
        ..p
    });
    // measured: 0.022° against 0.10°
    assert!(
        raw < 0.04 && raw < 0.5 * lowpassed,
        "pitch RMSE raw {raw} vs low-passed {lowpassed}"
    );
}

/// GIVEN S2 with a 0.2 °/s x-gyro turn-on bias that tilts the estimate during the first
/// bias window, WHEN each bias update opens the tilt covariance by the tilt error the old
/// bias left, THEN that start-up roll error is removed faster.
#[test]
fn bias_change_opens_the_tilt_covariance() {
    let run = simulate(&SimConfig::new(Scenario::S2, Profile::Consumer, 1));
    let p = common::params_for(&run, Mode::Recommended);
    // roll RMSE over the first 10 s (level and straight)
    let start_roll = |p: Params| {
        let out = common::run(&run, p);
        let n = 1000;
        let se: f64 = out.est[..n]
            .iter()
            .zip(&run.truth[..n])
            .map(|(e, t)| (e.roll_rad - t.roll_rad).powi(2))
            .sum();
        (se / n as f64).sqrt() / DEG
    };
    let with = start_roll(p);
    let without = start_roll(Params {
        tilt_bias_horizon_s: 0.0,
        ..p
    });
    // measured: 0.123° against 0.166°
    assert!(
        with < 0.9 * without,
        "start-up roll RMSE {with} vs {without} deg"
    );
}

/// GIVEN the hand-shaken unit of `accel_lowpass_averages_oscillating_acceleration` with
/// an exact gyro, WHEN the low-pass is a second-order Butterworth rather than first order
/// (same time constant), THEN the 1 Hz motion is attenuated ~6 times more (−40 instead
/// of −20 dB/decade) and the worst tilt error is smaller.
#[test]
fn butterworth_lowpass_attenuates_hand_motion_more() {
    let with = shaken_worst_error_with_gyro_error(Params::default(), 0.0);
    let first = shaken_worst_error_with_gyro_error(
        Params {
            accel_lowpass_filter: AccelLowpass::FirstOrder,
            ..Params::default()
        },
        0.0,
    );
    // measured: 1.72° against 2.17°
    assert!(
        with < 0.85 * first,
        "Butterworth {with} vs first order {first} deg"
    );
}

#[test]
fn rolling_windows_do_not_claim_the_vertical_bias() {
    // GIVEN 30 minutes of waves: the unit rolls and pitches by ±5–10° about a level
    // mean, and its 0.2–0.3 °/s z bias is about that mean vertical
    for seed in [1, 2, 3] {
        let run = simulate(&SimConfig::new(
            Scenario::Ship,
            Scenario::Ship.default_profile(),
            seed,
        ));
        // WHEN the default estimator runs (the GNSS mean windows of filter 2 learn the
        // bias from readings carried over 15 s halves, taken at other attitudes than the
        // present one)
        let p = common::params_for(&run, Mode::Recommended);
        let mut est = Estimator::<f64>::new(p, run.dt_s).unwrap_or_else(|e| panic!("{e}"));
        let (mut sum, mut n) = (0.0, 0usize);
        common::replay(&run, &mut est, |k, est, _| {
            if run.imu[k].t_s >= 120.0 {
                let e = est.gyro_bias_rad_s()[2] - run.truth[k].bgyr_rad_s[2];
                let sd = est.gyro_bias_sigma_rad_s()[2];
                sum += (e / sd).powi(2);
                n += 1;
            }
        });
        let nees = sum / n as f64;
        eprintln!("seed {seed}: z-bias NEES {nees:.2}");
        // THEN the z-bias σ covers its error: mean NEES below 3 (0.29, 1.1, 1.7; with
        // the component along the present down vector projected out of every window, as
        // before, 0.60 and 8.6 on seeds 1 and 2)
        assert!(nees < 3.0, "seed {seed}: {nees}");
    }
}
