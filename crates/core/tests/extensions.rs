//! One scenario test per extension of `Mode::Recommended` beyond the specification
//! (docs/extensions.md): each shows the effect by running with and without it.

mod common;
use cascade_ahrs::math::{dcm_from_euler, rotation_exp, Mat3, Vec3};
use cascade_ahrs::{Estimator, GyroInterpolation, Mode, Params, TiltPropagation};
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

/// Run a body-rate profile `w(t)` from level at 100 Hz with a noise-free accelerometer
/// (no external acceleration) and return the largest inclination error, degrees.
fn max_inclination_error(
    p: Params,
    w: impl Fn(f64) -> Vec3<f64>,
    gyro_scale: f64,
    t_end: f64,
) -> f64 {
    let dt = 0.01;
    let mut est = Estimator::<f64>::new(p, dt).unwrap_or_else(|e| panic!("{e}"));
    // truth: integrate C' = C [ω×] finely (100 substeps per sample)
    let mut c = Mat3::identity();
    let mut worst: f64 = 0.0;
    let n = (t_end / dt).round() as usize;
    for k in 0..=n {
        let t = k as f64 * dt;
        if k > 0 {
            for j in 0..100 {
                let ts = t - dt + (j as f64 + 0.5) * dt / 100.0;
                c = c.mul_mat(&rotation_exp(&w(ts).scale(dt / 100.0)));
            }
        }
        let down = c.row(2);
        let f = down.scale(-G);
        let gyr = w(t).scale(1.0 + gyro_scale);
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

/// GIVEN a rate about a horizontal axis that ramps at 1500 °/s², WHEN the step uses
/// the midpoint of the two gyro samples rather than holding the previous one, THEN the
/// tilt follows; holding lags by ω̇Δt/2 per step.
#[test]
fn midpoint_gyro_under_angular_acceleration() {
    let w = |t: f64| Vec3::new(0.0, 1500.0 * DEG * t, 0.0);
    let base = Params {
        gyro_scale_uncertainty: 0.0,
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
    let with = max_inclination_error(Params::default(), w, 0.03, 6.0);
    let without = max_inclination_error(
        Params {
            gyro_scale_uncertainty: 0.0,
            ..Params::default()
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
    let base = Params {
        rest_detection: false,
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
    let run = |lp: f64| {
        let p = Params {
            accel_lowpass_s: lp,
            rest_detection: false,
            ..Params::default()
        };
        let mut est = Estimator::<f64>::new(p, 0.01).unwrap_or_else(|e| panic!("{e}"));
        let c = dcm_from_euler(10.0 * DEG, -5.0 * DEG, 0.0);
        let mut worst: f64 = 0.0;
        for k in 0..6000 {
            let t = k as f64 * 0.01;
            let a_ned = Vec3::new(6.0 * (2.0 * std::f64::consts::PI * t).sin(), 0.0, 0.0);
            // f = Cᵀ(a − g e3)
            let f = c.transpose().mul_vec(&(a_ned - Vec3::new(0.0, 0.0, G)));
            est.update_imu(t, [0.2 * DEG, 0.0, 0.0], f.0);
            if k > 1000 {
                let d = Vec3(est.down_sensor());
                let down = c.row(2);
                worst = worst.max(d.cross(&down).norm().atan2(d.dot(&down)) / DEG);
            }
        }
        worst
    };
    let with = run(Params::default().accel_lowpass_s);
    let without = run(0.0);
    // measured: 5.3° against 9.6°
    assert!(
        with < 0.7 * without,
        "low-pass {with} vs none {without} deg"
    );
}

/// GIVEN S2 with the low-pass on, WHEN the kinematic acceleration differenced from the
/// GNSS velocities is removed from the tilt measurement, THEN the turns' sustained
/// lateral acceleration no longer lingers in the low-pass: roll and pitch stay within the
/// paper-reproduction bands, far better than without the compensation.
#[test]
fn gnss_acceleration_compensation_keeps_vehicle_accuracy() {
    let run = simulate(&SimConfig::new(Scenario::S2, Profile::Consumer, 1));
    let p = common::params_for(&run, Mode::Recommended);
    let (_, with) = common::score(&run, p);
    let (_, without) = common::score(
        &run,
        Params {
            gnss_accel_compensation: false,
            ..p
        },
    );
    let (a, b) = (rmse(&with.all.roll_deg), rmse(&without.all.roll_deg));
    assert!(a < 0.25 && a < 0.6 * b, "roll with {a} vs without {b}");
}
