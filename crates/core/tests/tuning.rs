//! Parameter studies on the simulator behind docs/extensions.md (ignored; run with
//! `cargo test --release -p cascade-ahrs --test tuning -- --ignored --nocapture`).
//! Each line: RMSE over the whole run for seeds 1–3 (roll, pitch, yaw in degrees; biases
//! in °/s). S2 uses the consumer profile, V the ADIS16488 profile at 200 Hz.

mod common;
use cascade_ahrs::{GyroInterpolation, Mode, Params, TiltPropagation};
use cascade_ahrs_sim::{simulate, Profile, Scenario, SimConfig};
use common::rmse;

fn study(label: &str, scenario: Scenario, f: impl Fn(Params) -> Params) {
    let profile = match scenario {
        Scenario::Vehicle => Profile::Adis16488,
        _ => Profile::Consumer,
    };
    let mut line = format!("{scenario} {label:34}");
    for seed in 1..=3 {
        let run = simulate(&SimConfig::new(scenario, profile, seed));
        let p = f(common::params_for(&run, Mode::Recommended));
        let (_, m) = common::score(&run, p);
        line += &format!(
            " | r {:.3} p {:.3} y {:.3} bx {:.3} by {:.3} bz {:.3}",
            rmse(&m.all.roll_deg),
            rmse(&m.all.pitch_deg),
            rmse(&m.all.yaw_deg),
            rmse(&m.bias_x_deg_s),
            rmse(&m.bias_y_deg_s),
            rmse(&m.bias_z_deg_s)
        );
    }
    println!("{line}");
}

fn both(label: &str, f: impl Fn(Params) -> Params + Copy) {
    study(label, Scenario::S2, f);
    study(label, Scenario::Vehicle, f);
}

/// Every extension of docs/extensions.md switched off alone, against the defaults.
#[test]
#[ignore]
fn extensions_one_at_a_time() {
    both("defaults", |p| p);
    both("first-order tilt rotation", |p| Params {
        tilt_propagation: TiltPropagation::FirstOrder,
        ..p
    });
    both("previous gyro held", |p| Params {
        gyro_interpolation: GyroInterpolation::Previous,
        ..p
    });
    both("no scale-factor noise", |p| Params {
        gyro_scale_uncertainty: 0.0,
        ..p
    });
    both("no rest detection", |p| Params {
        rest_detection: false,
        ..p
    });
    both("1-state heading filter", |p| Params {
        heading_bias_state: false,
        ..p
    });
    both("no innovation gate", |p| Params {
        bias_innovation_gate: f64::INFINITY,
        ..p
    });
    both("no low-pass", |p| Params {
        accel_lowpass_s: 0.0,
        ..p
    });
    both("no GNSS acceleration compensation", |p| Params {
        gnss_accel_compensation: false,
        ..p
    });
    both("specification (all off)", |p| Params {
        tilt_propagation: TiltPropagation::FirstOrder,
        gyro_interpolation: GyroInterpolation::Previous,
        gyro_scale_uncertainty: 0.0,
        rest_detection: false,
        heading_bias_state: false,
        bias_innovation_gate: f64::INFINITY,
        accel_lowpass_s: 0.0,
        gnss_accel_compensation: false,
        ..p
    });
}

/// The low-pass time constant and the model gain k_a0 with it.
#[test]
#[ignore]
fn lowpass_time_constants() {
    for lp in [0.5, 1.0, 2.0, 3.0] {
        both(&format!("low-pass {lp} s"), move |p| Params {
            accel_lowpass_s: lp,
            ..p
        });
        both(&format!("low-pass {lp} s, ka0 = 0"), move |p| Params {
            accel_lowpass_s: lp,
            ka0: 0.0,
            ..p
        });
    }
}

/// Other options: κ, the 2-state random walk, the first-order bias window of R-18.
#[test]
#[ignore]
fn other_options() {
    both("first-order bias window", |p| Params {
        bias_window_propagation: cascade_ahrs::WindowPropagation::FirstOrder,
        ..p
    });
    both("kappa 1", |p| Params {
        gnss_deweight_factor: 1.0,
        ..p
    });
    both("2-state random walk 1e-4", |p| Params {
        heading_bias_random_walk_rad_s_sqrt_s: 1e-4,
        ..p
    });
    both("1-state, no rest detection", |p| Params {
        heading_bias_state: false,
        rest_detection: false,
        ..p
    });
}

/// A trace of the vehicle scenario, every 5 s.
#[test]
#[ignore]
fn vehicle_trace() {
    let run = simulate(&SimConfig::new(Scenario::Vehicle, Profile::Adis16488, 1));
    let out = common::run(&run, common::params_for(&run, Mode::Recommended));
    for k in (0..run.imu.len()).step_by(1000) {
        let (e, t) = (&out.est[k], &run.truth[k]);
        println!(
            "t {:7.2} roll {:8.3}/{:8.3} pitch {:8.3}/{:8.3} yaw {:8.3}/{:8.3} flags {:b}",
            t.t_s,
            e.roll_rad.to_degrees(),
            t.roll_rad.to_degrees(),
            e.pitch_rad.to_degrees(),
            t.pitch_rad.to_degrees(),
            e.yaw_rad.to_degrees(),
            t.yaw_rad.to_degrees(),
            out.flags[k].0
        );
    }
}
