//! Heading aiding (issue 16, issue 12's latency): scenario tests GIVEN/WHEN/THEN on the
//! simulator. See docs/extensions.md "Heading aiding".
mod common;

use cascade_ahrs::{Estimator, Flags, GnssOutcome, GnssReject, Mode, Params, Platform};
use cascade_ahrs_sim::{simulate, Profile, Scenario, SimConfig, SimRun};

fn wrap(a: f64) -> f64 {
    let two_pi = 2.0 * std::f64::consts::PI;
    let x = (a + std::f64::consts::PI).rem_euclid(two_pi);
    x - std::f64::consts::PI
}

fn truth_yaw(q: [f64; 4]) -> f64 {
    let [w, x, y, z] = q;
    (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z))
}

/// Per-sample heading error, validity, σ and mount-yaw estimate of one run.
struct Trace {
    t: Vec<f64>,
    err: Vec<f64>,
    valid: Vec<bool>,
    sigma: Vec<f64>,
    mount: Vec<(f64, f64)>,
    /// Inclination error, rad.
    incl: Vec<f64>,
    reinits: u64,
    matches: u64,
}

/// Run the estimator; `before_gnss` may alter it once, at the sample given.
fn trace_with(run: &SimRun, p: Params, mut hook: impl FnMut(f64, &mut Estimator<f64>)) -> Trace {
    let mut est = Estimator::<f64>::new(p, run.dt_s).unwrap_or_else(|e| panic!("{e}"));
    let mut tr = Trace {
        t: vec![],
        err: vec![],
        valid: vec![],
        sigma: vec![],
        mount: vec![],
        incl: vec![],
        reinits: 0,
        matches: 0,
    };
    common::replay(run, &mut est, |k, est, _| {
        let (s, truth) = (&run.imu[k], &run.truth[k]);
        hook(s.t_s, est);
        let f = est.flags();
        tr.t.push(s.t_s);
        tr.err.push(wrap(est.yaw_rad() - truth_yaw(truth.q_wxyz)));
        tr.valid.push(f.contains(Flags::HEADING_VALID));
        tr.sigma.push(est.yaw_sigma_rad());
        tr.mount.push(est.mount_yaw_rad());
        let down = cascade_ahrs::math::dcm_from_quat(&truth.q_wxyz).row(2);
        let cos = cascade_ahrs::Vec3(est.down_sensor())
            .normalized()
            .dot(&down)
            .clamp(-1.0, 1.0);
        tr.incl.push(cos.acos());
    });
    tr.reinits = est.counters().heading_reinits;
    tr.matches = est.counters().accel_match_updates;
    tr
}

fn trace(run: &SimRun, p: Params) -> Trace {
    trace_with(run, p, |_, _| {})
}

/// RMS heading error over the rows claiming a valid heading from `from_s` on, deg.
fn rms_valid_deg(tr: &Trace, from_s: f64) -> f64 {
    let v: Vec<f64> = (0..tr.t.len())
        .filter(|&k| tr.t[k] >= from_s && tr.valid[k])
        .map(|k| tr.err[k] * tr.err[k])
        .collect();
    assert!(!v.is_empty(), "no valid rows");
    (v.iter().sum::<f64>() / v.len() as f64).sqrt().to_degrees()
}

/// Rows claiming a valid heading more than 20° off.
fn invalid_claims(tr: &Trace) -> usize {
    (0..tr.t.len())
        .filter(|&k| tr.valid[k] && tr.err[k].abs() > 20f64.to_radians())
        .count()
}

fn sim(scenario: Scenario, crab_deg: f64, f: impl FnOnce(&mut SimConfig)) -> SimRun {
    let profile = if scenario == Scenario::Vehicle {
        Profile::Adis16488
    } else {
        Profile::Consumer
    };
    let mut cfg = SimConfig::new(scenario, profile, 1);
    cfg.crab_deg = crab_deg;
    f(&mut cfg);
    simulate(&cfg)
}

#[test]
fn spurious_start_velocity_does_not_initialise_the_heading() {
    // GIVEN a car standing for 10 s whose receiver reports 2–4 m/s in random
    // directions for the first 3 s
    let run = sim(Scenario::Road, 0.0, |c| c.gnss_spurious_start_s = 3.0);
    // WHEN the estimator runs with the default parameters
    let tr = trace(&run, common::params_for(&run, Mode::Recommended));
    // THEN no heading is claimed while standing, σ says it is unknown, and no row
    // claims a valid heading more than 20° off
    for k in 0..tr.t.len() {
        if tr.t[k] < 9.0 {
            assert!(!tr.valid[k], "valid at {} s", tr.t[k]);
            assert!(tr.sigma[k] > 3.0, "σ {} at {} s", tr.sigma[k], tr.t[k]);
        }
    }
    assert_eq!(invalid_claims(&tr), 0);
    assert!(rms_valid_deg(&tr, 0.0) < 0.5);
}

#[test]
fn paper_mode_initialises_on_the_spurious_velocity() {
    // GIVEN the same spurious start WHEN the paper's literal heading filter runs
    // (no rest gate, first course initialises) THEN it claims a wrong heading: the
    // gate of the default mode is what prevents it
    let run = sim(Scenario::Road, 0.0, |c| c.gnss_spurious_start_s = 3.0);
    let p = Params {
        heading_rest_gate: false,
        heading_init_fixes: 1,
        accel_match: false,
        ..common::params_for(&run, Mode::Recommended)
    };
    let tr = trace(&run, p);
    assert!(invalid_claims(&tr) > 100, "{}", invalid_claims(&tr));
}

#[test]
fn course_below_the_speed_accuracy_is_refused() {
    // GIVEN an initialised, moving estimator
    let mut est = Estimator::<f64>::new(Params::default(), 0.01).unwrap_or_else(|e| panic!("{e}"));
    let f = [0.3, 0.0, -9.80665]; // accelerating forward: not at rest
    for k in 0..100 {
        est.update_imu(k as f64 * 0.01, [0.0; 3], f);
    }
    // WHEN a fix at 2.5 m/s comes with a speed accuracy of 1 m/s
    let out = est.update_gnss_with_accuracy(1.0, [2.5, 0.0, 0.0], 1.0);
    // THEN it is refused (course noise ≈ 1/2.5 rad) and the heading stays unknown
    assert!(matches!(
        out,
        GnssOutcome::Rejected(GnssReject::SpeedBelowAccuracy { .. })
    ));
    assert!(!est.flags().contains(Flags::HEADING_VALID));
    assert!(est.yaw_sigma_rad() > 3.0);
}

#[test]
fn consistent_fixes_initialise_after_heading_init_fixes() {
    // GIVEN a unit accelerating north WHEN fixes agree THEN the third one initialises
    let mut est = Estimator::<f64>::new(Params::default(), 0.01).unwrap_or_else(|e| panic!("{e}"));
    let mut used = vec![];
    // GIVEN a unit whose forward acceleration varies
    for k in 0..=100 {
        let t = k as f64 * 0.01;
        // a varying forward acceleration (a constant one looks like rest and a tilt)
        let w = 2.0 * std::f64::consts::PI;
        est.update_imu(t, [0.0; 3], [0.6 + 0.6 * (w * t).sin(), 0.0, -9.80665]);
        if k > 0 && k % 20 == 0 {
            let v = 5.0 + 0.6 * t + 0.6 * (1.0 - (w * t).cos()) / w;
            used.push(est.update_gnss(t, [v, 0.0, 0.0]));
        }
    }
    assert!(matches!(
        used[0],
        GnssOutcome::Rejected(GnssReject::Unconfirmed)
    ));
    assert!(matches!(
        used[2],
        GnssOutcome::Used {
            initialised: true,
            ..
        }
    ));
    assert!(est.yaw_rad().abs() < 0.01);
}

#[test]
fn aircraft_with_crab_gets_its_heading_from_acceleration_matching() {
    // GIVEN S2 flown in a wind that puts the course up to 15° off the heading
    let run = sim(Scenario::S2, 15.0, |_| {});
    // WHEN the platform is `air`
    let p = Params {
        platform: Platform::Air,
        ..common::params_for(&run, Mode::Recommended)
    };
    let tr = trace(&run, p);
    // THEN the heading claimed valid is within 1° RMS, never 20° off, and until the
    // first turn (60 s) the crab-contaminated course is not claimed valid
    let rms = rms_valid_deg(&tr, 0.0);
    assert!(rms < 1.0, "{rms}");
    assert_eq!(invalid_claims(&tr), 0);
    assert!(tr.matches > 100);
    for k in 0..tr.t.len() {
        if tr.t[k] < 59.0 {
            assert!(!tr.valid[k], "valid at {} s", tr.t[k]);
        }
    }
}

#[test]
fn ground_default_is_better_than_the_course_alone_in_crab() {
    // GIVEN S2 with 15° crab WHEN the default (ground) platform runs THEN acceleration
    // matching and the adaptive offset beat the course alone
    let run = sim(Scenario::S2, 15.0, |_| {});
    let base = common::params_for(&run, Mode::Recommended);
    let with = rms_valid_deg(&trace(&run, base), 0.0);
    let without = rms_valid_deg(
        &trace(
            &run,
            Params {
                accel_match: false,
                ..base
            },
        ),
        0.0,
    );
    assert!(with < 0.9 * without, "{with} vs {without}");
}

#[test]
fn car_mount_yaw_is_recovered() {
    // GIVEN a car whose IMU is mounted 4° in yaw from the direction of travel
    let run = sim(Scenario::Road, 4.0, |_| {});
    // WHEN the default estimator runs
    let tr = trace(&run, common::params_for(&run, Mode::Recommended));
    // THEN after 5 minutes the mount yaw is within 0.5° with a σ that covers the error,
    // and the heading is within 0.5° RMS
    let k =
        tr.t.iter()
            .position(|t| *t >= 300.0)
            .unwrap_or(tr.t.len() - 1);
    let (m, s) = tr.mount[k];
    let e = m.to_degrees() - 4.0;
    assert!(
        e.abs() < 0.5,
        "mount {} ± {}",
        m.to_degrees(),
        s.to_degrees()
    );
    assert!(s.to_degrees() < 0.5);
    let rms = rms_valid_deg(&tr, 0.0);
    assert!(rms < 0.5, "{rms}");
}

#[test]
fn known_mount_yaw_is_used_from_the_start() {
    // GIVEN the same car WHEN the mount yaw is given as a parameter THEN the heading
    // is right before any acceleration matching has been possible
    let run = sim(Scenario::Road, 4.0, |_| {});
    let p = Params {
        mount_yaw_deg: 4.0,
        mount_yaw_sigma_deg: 0.1,
        ..common::params_for(&run, Mode::Recommended)
    };
    let tr = trace(&run, p);
    let rms = rms_valid_deg(&tr, 0.0);
    assert!(rms < 0.3, "{rms}");
    let unknown = rms_valid_deg(
        &trace(&run, common::params_for(&run, Mode::Recommended)),
        0.0,
    );
    assert!(rms < unknown, "{rms} vs {unknown}");
}

#[test]
fn no_regression_without_crab_or_mount() {
    // GIVEN S2 and the vehicle without crab or mount yaw WHEN the default estimator
    // runs THEN the heading stays as good as with the course alone (+0.05°)
    for sc in [Scenario::S2, Scenario::Vehicle] {
        let run = sim(sc, 0.0, |_| {});
        let base = common::params_for(&run, Mode::Recommended);
        let with = rms_valid_deg(&trace(&run, base), 0.0);
        let without = rms_valid_deg(
            &trace(
                &run,
                Params {
                    accel_match: false,
                    ..base
                },
            ),
            0.0,
        );
        assert!(with < without + 0.05, "{sc:?}: {with} vs {without}");
    }
}

#[test]
fn latency_parameter_compensates_a_late_receiver() {
    // GIVEN S2 with 15° crab and a receiver 0.3 s late
    let run = sim(Scenario::S2, 15.0, |c| c.gnss_latency_s = 0.3);
    let base = Params {
        platform: Platform::Air,
        ..common::params_for(&run, Mode::Recommended)
    };
    // WHEN the latency is told to the estimator THEN the heading is better than without
    let with = rms_valid_deg(
        &trace(
            &run,
            Params {
                gnss_latency_s: 0.3,
                ..base
            },
        ),
        0.0,
    );
    let without = rms_valid_deg(&trace(&run, base), 0.0);
    assert!(with < 1.0, "{with}");
    assert!(with < without, "{with} vs {without}");
}

/// RMS inclination error over the run, deg.
fn rms_incl_deg(tr: &Trace) -> f64 {
    (tr.incl.iter().map(|e| e * e).sum::<f64>() / tr.incl.len() as f64)
        .sqrt()
        .to_degrees()
}

#[test]
fn a_late_receiver_told_costs_a_car_nothing() {
    // GIVEN S2 and the vehicle scenario (ground, no crab) with a receiver 0.3 s late
    for scenario in [Scenario::S2, Scenario::Vehicle] {
        let run = sim(scenario, 0.0, |c| c.gnss_latency_s = 0.3);
        let base = common::params_for(&run, Mode::Recommended);
        // WHEN the latency is told to the estimator
        let told = trace(
            &run,
            Params {
                gnss_latency_s: 0.3,
                ..base
            },
        );
        // THEN inclination and heading are as without latency (S2 0.043° / 0.046°, V
        // 0.027° / 0.067°): the turn term of the tilt's GNSS compensation turns the
        // velocity over its age including the latency (without that: S2 0.48° / 1.55°,
        // worse than not telling it, 0.35° / 1.16°)
        let (incl, heading) = (rms_incl_deg(&told), rms_valid_deg(&told, 0.0));
        println!("{scenario:?} with a 0.3 s latency told: inclination {incl:.3} deg, heading {heading:.3} deg");
        assert!(
            incl < 0.07 && heading < 0.1,
            "{scenario:?}: {incl} {heading}"
        );
    }
}

#[test]
fn wrong_heading_is_recovered_by_acceleration_matching() {
    // GIVEN the vehicle scenario whose heading is knocked 90° off at 100 s (as after a
    // wrong initialisation)
    let run = sim(Scenario::Vehicle, 0.0, |_| {});
    let p = Params {
        platform: Platform::Air, // no course after initialisation: only the matching can fix it
        ..common::params_for(&run, Mode::Recommended)
    };
    let mut done = false;
    let tr = trace_with(&run, p, |t, est| {
        if !done && t >= 100.0 {
            let mut s = est.state();
            s.heading.yaw_rad = wrap(s.heading.yaw_rad + std::f64::consts::FRAC_PI_2);
            est.set_state(s);
            done = true;
        }
    });
    // WHEN the following turns and brakings are matched THEN the heading is right
    // again within 15 s (re-initialised, or corrected after its σ opened) and stays so
    for k in 0..tr.t.len() {
        if tr.t[k] >= 115.0 {
            assert!(
                tr.err[k].abs() < 2f64.to_radians(),
                "{} at {} s (reinits {})",
                tr.err[k].to_degrees(),
                tr.t[k],
                tr.reinits
            );
        }
    }
}

/// Mean NEES `(err/σ)²` of the heading over the rows claiming it valid from `from_s` on.
fn nees_valid(tr: &Trace, from_s: f64) -> f64 {
    let v: Vec<f64> = (0..tr.t.len())
        .filter(|&k| tr.t[k] >= from_s && tr.valid[k] && tr.sigma[k] > 0.0)
        .map(|k| (tr.err[k] / tr.sigma[k]).powi(2))
        .collect();
    assert!(!v.is_empty(), "no valid rows");
    v.iter().sum::<f64>() / v.len() as f64
}

#[test]
fn heading_in_waves_tracks_an_unlearnt_z_bias_and_says_so() {
    // GIVEN 30 minutes of waves at walking speed: the course swings 20–30° about the
    // heading in the sway, and the 0.2–0.3 °/s z bias is about the vertical, where the
    // gyro-bias windows cannot see it (it stays unlearnt)
    for seed in [1, 2] {
        let run = simulate(&SimConfig::new(
            Scenario::Ship,
            Scenario::Ship.default_profile(),
            seed,
        ));
        let base = common::params_for(&run, Mode::Recommended);
        // WHEN the default estimator runs, and the one without the consider term and the
        // course's covariance matching (the build before them)
        let tr = trace(&run, base);
        let old = trace(
            &run,
            Params {
                heading_bias_consider: false,
                course_adaptive_noise: false,
                ..base
            },
        );
        let (rms, nees) = (rms_valid_deg(&tr, 120.0), nees_valid(&tr, 120.0));
        let (rms0, nees0) = (rms_valid_deg(&old, 120.0), nees_valid(&old, 120.0));
        eprintln!(
            "seed {seed}: heading {rms:.2}° NEES {nees:.1}; before {rms0:.2}° NEES {nees0:.0}"
        );
        // THEN the heading is within 5° RMS, less than half the error before, and its σ
        // is within a factor of about 3 of its error (NEES < 10) where it was a factor of
        // 10 and more below it
        assert!(
            rms < 5.0 && rms < 0.5 * rms0,
            "seed {seed}: {rms} vs {rms0}"
        );
        assert!(
            nees < 10.0 && nees0 > 100.0,
            "seed {seed}: NEES {nees} vs {nees0}"
        );
    }
}

#[test]
fn heading_sigma_grows_with_the_unlearnt_z_bias() {
    // GIVEN the S2 flight once its heading is known from GNSS, then no further fix
    let run = sim(Scenario::S2, 0.0, |_| {});
    let p = common::params_for(&run, Mode::Recommended);
    let sigma_after = |p: Params| {
        let mut est = Estimator::<f64>::new(p, run.dt_s).unwrap_or_else(|e| panic!("{e}"));
        let mut gnss = run.gnss.iter().peekable();
        let mut t_known = None;
        let mut out = (0.0, 0.0);
        let mut sb0 = 0.0;
        for s in &run.imu {
            est.update_imu(s.t_s, s.gyr_rad_s, s.acc_m_s2);
            if t_known.is_none() {
                while let Some(g) = gnss.peek() {
                    if g.t_s > s.t_s {
                        break;
                    }
                    est.update_gnss(g.t_s, g.vel_ned_m_s);
                    gnss.next();
                }
                if est.flags().contains(Flags::HEADING_VALID) {
                    t_known = Some(s.t_s);
                    out.0 = est.yaw_sigma_rad();
                    sb0 = est.gyro_bias_sigma_rad_s()[2];
                }
            } else if t_known.is_some_and(|t0| s.t_s >= t0 + 60.0) {
                out.1 = est.yaw_sigma_rad();
                return (out, (sb0, est.gyro_bias_sigma_rad_s()[2]));
            }
        }
        panic!("the heading never became valid");
    };
    // WHEN 60 s pass without a fix
    let ((s0, s60), (sb0, sb)) = sigma_after(p);
    let ((w0, w60), _) = sigma_after(Params {
        heading_bias_consider: false,
        ..p
    });
    eprintln!(
        "heading σ {:.3}° → {:.3}° (bias σ {:.4} → {:.4} °/s); white-noise term alone {:.3}° → {:.3}°",
        s0.to_degrees(),
        s60.to_degrees(),
        sb0.to_degrees(),
        sb.to_degrees(),
        w0.to_degrees(),
        w60.to_degrees()
    );
    // THEN the heading σ has grown by σ_b·60 s (the error a constant bias causes), σ_b
    // between its values at the start and the end of the minute (filter 2 goes on
    // learning), within the banked turns' 1/cos φ; and far beyond the white-noise term
    // of §6.1
    let grown = (s60 * s60 - s0 * s0).max(0.0).sqrt();
    assert!(
        grown > 0.8 * sb * 60.0 && grown < 1.3 * sb0 * 60.0,
        "{grown} vs {} .. {}",
        sb * 60.0,
        sb0 * 60.0
    );
    assert!(w60 < 0.5 * s60, "{w60} vs {s60}");
}

/// Truth pitch of a truth quaternion, rad.
fn truth_pitch(q: [f64; 4]) -> f64 {
    let [w, x, y, z] = q;
    (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin()
}

/// RMS heading error (deg) over the rows claiming a valid heading after 40 s whose true
/// pitch is within ±60° (where the ZYX yaw is well defined), and its largest.
fn aerobatic_heading_deg(run: &SimRun, p: Params) -> (f64, f64) {
    let tr = trace(run, p);
    let e: Vec<f64> = (0..tr.t.len())
        .filter(|&k| {
            tr.t[k] > 40.0
                && tr.valid[k]
                && truth_pitch(run.truth[k].q_wxyz).abs() < 60f64.to_radians()
        })
        .map(|k| tr.err[k].to_degrees())
        .collect();
    assert!(e.len() > run.truth.len() / 2, "{} rows", e.len());
    let rms = (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt();
    (rms, e.iter().fold(0.0f64, |m, x| m.max(x.abs())))
}

#[test]
fn the_heading_survives_loops_and_dives() {
    for seed in 1..=3 {
        // GIVEN an aircraft flying loops and dives to −75° (`aerobatic`)
        let run = simulate(&SimConfig::new(
            Scenario::Aerobatic,
            Profile::Consumer,
            seed,
        ));
        let air = Params {
            platform: Platform::Air,
            ..common::params_for(&run, Mode::Recommended)
        };
        // WHEN the heading is carried with the attitude (the default) and by eq. 46
        let (rms, max) = aerobatic_heading_deg(&run, air);
        let (rms46, max46) = aerobatic_heading_deg(
            &run,
            Params {
                heading_attitude_propagation: false,
                ..air
            },
        );
        // THEN away from the vertical the heading is within 1° RMS and 5° at most
        // (measured 0.19, 0.23, 0.36°; largest 0.5, 0.7, 1.3°), and better than eq. 46's
        // Euler rate, which a loop's pass through pitch ±90° throws off (10.2, 9.7, 5.0°;
        // largest 178, 174, 106°)
        assert!(rms < 1.0 && max < 5.0, "seed {seed}: {rms} {max}");
        assert!(
            rms < 0.5 * rms46 && max46 > 20.0,
            "seed {seed}: {rms} vs {rms46}"
        );
    }
}
