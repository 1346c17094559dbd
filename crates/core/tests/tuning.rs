//! Parameter studies on the simulator (ignored: run with
//! `cargo test --release -p cascade-ahrs --test tuning -- --ignored --nocapture`).

mod common;
use cascade_ahrs::{Mode, Params};
use cascade_ahrs_sim::{simulate, Profile, Scenario, SimConfig};
use common::rmse;

fn study(label: &str, f: impl Fn(Params) -> Params) {
    let mut line = format!("{label:28}");
    for seed in 1..=3 {
        let run = simulate(&SimConfig::new(Scenario::S2, Profile::Consumer, seed));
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

fn handheld(p: Params) -> Params {
    Params {
        tilt_propagation: cascade_ahrs::TiltPropagation::Exact,
        gyro_interpolation: cascade_ahrs::GyroInterpolation::Midpoint,
        accel_lowpass_s: 2.0,
        gyro_scale_uncertainty: 0.01,
        rest_detection: true,
        ..p
    }
}

fn vehicle_study(label: &str, f: impl Fn(Params) -> Params) {
    let mut line = format!("V {label:26}");
    for seed in 1..=3 {
        let run = simulate(&SimConfig::new(Scenario::Vehicle, Profile::Adis16488, seed));
        let p = f(common::params_for(&run, Mode::Recommended));
        let (_, m) = common::score(&run, p);
        line += &format!(
            " | r {:.3} p {:.3} y {:.3} bz {:.3}",
            rmse(&m.all.roll_deg),
            rmse(&m.all.pitch_deg),
            rmse(&m.all.yaw_deg),
            rmse(&m.bias_z_deg_s)
        );
    }
    println!("{line}");
}

#[test]
#[ignore]
fn gnss_acceleration_compensation() {
    for lp in [0.0, 1.0, 2.0] {
        let f = move |p: Params| Params {
            gnss_accel_compensation: true,
            accel_lowpass_s: lp,
            ka0: if lp > 0.0 { 0.0 } else { p.ka0 },
            ..p
        };
        study(&format!("comp lp {lp}"), f);
        vehicle_study(&format!("comp lp {lp}"), f);
        let g = move |p: Params| Params {
            gnss_accel_compensation: true,
            accel_lowpass_s: lp,
            ..p
        };
        study(&format!("comp lp {lp} ka0 default"), g);
        vehicle_study(&format!("comp lp {lp} ka0 default"), g);
    }
}

#[test]
#[ignore]
fn heading_filter_with_new_defaults() {
    study("defaults (2-state)", |p| p);
    study("1-state", |p| Params {
        heading_bias_state: false,
        ..p
    });
    study("1-state kappa 1", |p| Params {
        heading_bias_state: false,
        gnss_deweight_factor: 1.0,
        ..p
    });
    study("2-state rw 1e-4", |p| Params {
        heading_bias_random_walk_rad_s_sqrt_s: 1e-4,
        ..p
    });
    study("2-state no rest", |p| Params {
        rest_detection: false,
        ..p
    });
    vehicle_study("defaults (2-state)", |p| p);
    vehicle_study("1-state", |p| Params {
        heading_bias_state: false,
        ..p
    });
}

#[test]
#[ignore]
fn handheld_extensions_on_vehicles() {
    study("default", |p| p);
    study("handheld set", handheld);
    study("handheld raw w1", |p| Params {
        adaptive_noise_from_raw: true,
        ..handheld(p)
    });
    study("handheld raw w.1", |p| Params {
        adaptive_noise_from_raw: true,
        adaptive_noise_raw_weight: 0.1,
        ..handheld(p)
    });
    study("lowpass only", |p| Params {
        accel_lowpass_s: 2.0,
        ..p
    });
    study("rest ex mid sf", |p| Params {
        accel_lowpass_s: 0.0,
        ..handheld(p)
    });
    study("rest ex mid", |p| Params {
        accel_lowpass_s: 0.0,
        gyro_scale_uncertainty: 0.0,
        ..handheld(p)
    });
    study("set lp1 ka0=0", |p| Params {
        accel_lowpass_s: 1.0,
        ka0: 0.0,
        ..handheld(p)
    });
    study("set lp0.5 ka0=0", |p| Params {
        accel_lowpass_s: 0.5,
        ka0: 0.0,
        ..handheld(p)
    });
    study("scale only", |p| Params {
        gyro_scale_uncertainty: 0.01,
        ..p
    });
    study("rest only", |p| Params {
        rest_detection: true,
        ..p
    });
    vehicle_study("default", |p| p);
    vehicle_study("handheld set", handheld);
    vehicle_study("handheld raw w1", |p| Params {
        adaptive_noise_from_raw: true,
        ..handheld(p)
    });
    vehicle_study("handheld raw w.1", |p| Params {
        adaptive_noise_from_raw: true,
        adaptive_noise_raw_weight: 0.1,
        ..handheld(p)
    });
    vehicle_study("rest ex mid sf", |p| Params {
        accel_lowpass_s: 0.0,
        ..handheld(p)
    });
    vehicle_study("set lp1 ka0=0", |p| Params {
        accel_lowpass_s: 1.0,
        ka0: 0.0,
        ..handheld(p)
    });
    vehicle_study("set lp0.5 ka0=0", |p| Params {
        accel_lowpass_s: 0.5,
        ka0: 0.0,
        ..handheld(p)
    });
    vehicle_study("lowpass only", |p| Params {
        accel_lowpass_s: 2.0,
        ..p
    });
    vehicle_study("rest only", |p| Params {
        rest_detection: true,
        ..p
    });
}

#[test]
#[ignore]
fn s2_parameter_study() {
    study("default", |p| p);
    study("1-state heading (spec)", |p| Params {
        heading_bias_state: false,
        ..p
    });
    study("1-state kappa=1", |p| Params {
        heading_bias_state: false,
        gnss_deweight_factor: 1.0,
        ..p
    });
    study("kappa=1", |p| Params {
        gnss_deweight_factor: 1.0,
        ..p
    });
    study("heading rw 3e-4", |p| Params {
        heading_bias_random_walk_rad_s_sqrt_s: 3e-4,
        ..p
    });
    study("heading rw 3e-5", |p| Params {
        heading_bias_random_walk_rad_s_sqrt_s: 3e-5,
        ..p
    });
    study("tilt exact", |p| Params {
        tilt_propagation: cascade_ahrs::TiltPropagation::Exact,
        ..p
    });
    study("bias window 2s", |p| Params {
        bias_window_s: 2.0,
        ..p
    });
}

#[test]
#[ignore]
fn vehicle_trace() {
    let run = simulate(&SimConfig::new(Scenario::Vehicle, Profile::Adis16488, 1));
    let p = common::params_for(&run, Mode::Recommended);
    println!("{:?}", p);
    let out = common::run(&run, p);
    for k in (0..run.imu.len()).step_by(1000) {
        let e = &out.est[k];
        let t = &run.truth[k];
        println!(
            "t {:7.2} roll {:8.3}/{:8.3} pitch {:8.3}/{:8.3} yaw {:8.3}/{:8.3} b {:?} flags {:b} speed {:.1}",
            t.t_s, e.roll_rad.to_degrees(), t.roll_rad.to_degrees(), e.pitch_rad.to_degrees(), t.pitch_rad.to_degrees(),
            e.yaw_rad.to_degrees(), t.yaw_rad.to_degrees(), e.bias_rad_s.map(|b| b.map(|v| (v.to_degrees()*1000.0).round()/1000.0)), out.flags[k].0, t.speed_m_s
        );
    }
}
