//! Invariants of the estimator for random valid parameters and random inputs (issue 11):
//! outputs finite, the down vector and quaternion unit, covariances symmetric with a
//! non-negative diagonal, sigmas finite and positive, counters consistent with the
//! samples given, skipped samples leaving the state untouched.
//!
//! The byte decoding and the checks are those of the fuzz targets
//! (`fuzz/harness/estimator.rs`); every input the fuzzers found failing is kept in
//! `fuzz/regressions/estimator/` and replayed here, with the seed corpora.

#[path = "../../../fuzz/harness/estimator.rs"]
mod harness;

use cascade_ahrs::{Estimator, Params};
use proptest::prelude::*;
use std::path::Path;

fn replay_dir(dir: &Path) -> usize {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    let mut n = 0;
    for e in entries.flatten() {
        let path = e.path();
        if !path.is_file() || path.extension().is_some_and(|x| x == "md") {
            continue;
        }
        let seed = path
            .file_name()
            .is_some_and(|f| f.to_string_lossy().starts_with("seed-"));
        if !seed && !dir.ends_with("regressions/estimator") {
            continue; // a local fuzzing run's corpus, not committed
        }
        let data = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        if let Err(msg) = harness::run::<f64>(&data) {
            panic!("{} (f64): {msg}", path.display());
        }
        if let Err(msg) = harness::run::<f32>(&data) {
            panic!("{} (f32): {msg}", path.display());
        }
        n += 1;
    }
    n
}

#[test]
fn fuzz_corpora_and_regressions_hold_the_invariants() {
    let fuzz = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz");
    let mut n = 0;
    for dir in [
        "corpus/estimator_f64",
        "corpus/estimator_f32",
        "regressions/estimator",
    ] {
        n += replay_dir(&fuzz.join(dir));
    }
    assert!(n > 0, "no seed inputs found under {}", fuzz.display());
}

#[test]
fn default_parameters_are_accepted_by_the_harness() {
    // An all-zero prefix (head, 36 numbers, 2 + 2 switch bytes) keeps every parameter
    // at its default.
    let mut data = vec![0u8; 41];
    // then level rest samples: tag 0 (IMU, nominal step), scale 0x40 | acc scale 0 (about g)
    for _ in 0..300 {
        data.extend_from_slice(&[0, 0x40, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]);
    }
    let s = harness::run::<f64>(&data)
        .expect("invariants hold")
        .expect("default parameters accepted");
    assert_eq!(s.imu, 300);
    assert_eq!(s.imu_used, 300);
}

/// `set_state` takes any `State`: ring positions out of range (a corrupt or foreign
/// save) must not index out of bounds in the next updates (found by the firmware
/// check's `panic_free` walk: bounds-check panics were reachable from `update_imu`).
#[test]
fn a_restored_state_with_ring_heads_out_of_range_does_not_panic() {
    let p = Params {
        innovation_average_samples: 4,
        ..Params::default()
    };
    let mut est = Estimator::<f64>::new(p, 0.01).expect("valid parameters");
    let g = [0.0, 0.0, -9.80665];
    for k in 0..10 {
        est.update_imu(k as f64 * 0.01, [0.0; 3], g);
    }
    let mut s = est.state();
    s.detector.head = 1000;
    s.detector.filled = 1000;
    s.tilt.innovation_sq_head = 1000;
    s.tilt.innovation_sq_filled = 1000;
    s.heading_aid.history_head = 1000;
    s.heading_aid.history_len = 1000;
    s.heading_aid.fixes_head = 1000;
    s.heading_aid.fixes_len = 1000;
    est.set_state(s);
    for k in 10..400 {
        let t = k as f64 * 0.01;
        est.update_imu(t, [0.01, 0.0, 0.0], [0.5, 0.0, -9.80665]);
        if k % 20 == 0 {
            est.update_gnss(t, [5.0 + 0.01 * k as f64, 1.0, 0.0]);
        }
    }
    harness::check_outputs(&est, harness::tolerance::<f64>(), true).expect("invariants hold");
}

/// A plausible motion: constant body rates, gravity rotated into the sensor frame with
/// noise and an external acceleration, GNSS velocity fixes every `gnss_every` samples.
#[allow(clippy::too_many_arguments)]
fn drive<T: cascade_ahrs::Real>(
    params: Params,
    dt: f64,
    rates: [f64; 3],
    accel_ext: [f64; 3],
    noise: &[f64],
    gnss_every: usize,
    speed: f64,
    n: usize,
) -> Result<(), String> {
    let mut est = Estimator::<T>::new(params, dt).map_err(|e| e.to_string())?;
    let tol = harness::tolerance::<T>();
    // down vector in the sensor frame, rotated by -ω dt each step (small-angle, renormalised)
    let mut down = [0.0, 0.0, 1.0f64];
    let g = params.gravity_m_s2;
    let mut heading = 0.0f64;
    for k in 0..n {
        let t = k as f64 * dt;
        let w = rates;
        let cross = [
            w[1] * down[2] - w[2] * down[1],
            w[2] * down[0] - w[0] * down[2],
            w[0] * down[1] - w[1] * down[0],
        ];
        for i in 0..3 {
            down[i] -= dt * cross[i];
        }
        let nn = down.iter().map(|x| x * x).sum::<f64>().sqrt();
        down = down.map(|x| x / nn);
        let e = |i: usize| noise[(k * 3 + i) % noise.len()];
        let gyr = [0, 1, 2].map(|i| w[i] + 0.01 * e(i));
        let acc = [0, 1, 2].map(|i| -g * down[i] + accel_ext[i] + 0.1 * e(i + 1));
        est.update_imu(t, gyr.map(T::from_f64), acc.map(T::from_f64));
        harness::check_outputs(&est, tol, true).map_err(|m| format!("IMU sample {k}: {m}"))?;
        heading += w[2] * dt;
        if gnss_every > 0 && k % gnss_every == 0 {
            let v = [speed * heading.cos(), speed * heading.sin(), 0.1 * e(2)];
            est.update_gnss(t, v.map(T::from_f64));
            harness::check_outputs(&est, tol, true).map_err(|m| format!("GNSS at {k}: {m}"))?;
        }
    }
    let c = est.counters();
    if c.imu_used + c.skipped() != n as u64 {
        return Err(format!("counters {c:?} for {n} samples"));
    }
    Ok(())
}

/// Found by the property tests once the parameters were drawn over their whole range: a
/// unit tumbling about its pitch axis without GNSS, with the 2-state heading filter and a
/// heading-bias random walk of 1 rad/s/√s (the largest accepted), reached a zero yaw σ
/// after 219 samples: the yaw variance was capped at π² while its covariance with the
/// bias grew, making the 2-state covariance indefinite.
#[test]
fn a_tumbling_unit_keeps_a_positive_two_state_yaw_sigma() {
    for rw in [1.0, 0.1, 0.01] {
        let p = Params {
            heading_bias_state: true,
            heading_bias_random_walk_rad_s_sqrt_s: rw,
            ..Params::default()
        };
        let noise = [0.0; 31];
        let rates = [0.0, -2.519484119051513, 0.0];
        drive::<f64>(p, 0.02, rates, [0.0; 3], &noise, 0, 0.0, 6000)
            .unwrap_or_else(|m| panic!("f64, {rw}: {m}"));
        drive::<f32>(p, 0.02, rates, [0.0; 3], &noise, 0, 0.0, 6000)
            .unwrap_or_else(|m| panic!("f32, {rw}: {m}"));
    }
}

/// Parameters from `bytes` through the harness's decoding, with the `f64` parameters
/// numbered in `wild` drawn over the whole `f64` range instead (`(index, mantissa,
/// exponent byte)`: the harness's any-magnitude encoding), or `None` when
/// `Params::validate` rejects them. Nothing steers the values: what is kept is what the
/// estimator accepts.
fn valid_params(bytes: &[u8], wild: &[(usize, u8, u8)], paper: bool, dt: f64) -> Option<Params> {
    let mut encoded = Vec::with_capacity(bytes.len() + wild.len());
    for (i, b) in bytes.iter().enumerate() {
        match wild.iter().find(|w| w.0 == i && i < harness::F64_PARAMS) {
            Some(&(_, mantissa, exponent)) => encoded.extend([0xF0 | (mantissa & 15), exponent]),
            None => encoded.push(*b),
        }
    }
    let p = harness::params_from(&mut harness::Bytes::new(&encoded), paper);
    p.validate(dt).is_ok().then_some(p)
}

/// Every committed input of `fuzz/regressions/estimator/` whose parameters the harness
/// used to clamp (a heading-bias σ of 1e3 rad/s) is now rejected by `Params::validate`,
/// naming a bias parameter; its `-at-bound` copy (bias limit and heading-bias σ and random
/// walk at 1 rad/s, the largest accepted) runs and holds the invariants.
#[test]
fn clamped_regressions_are_rejected_by_validation() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/regressions/estimator");
    for name in [
        "zero-yaw-sigma-huge-heading-bias",
        "zero-yaw-sigma-heading-bias-1e3",
    ] {
        let data = std::fs::read(dir.join(format!("{name}.bin"))).unwrap_or_default();
        let head = data.first().copied().unwrap_or(0);
        let p = harness::params_from(
            &mut harness::Bytes::new(data.get(1..).unwrap_or(&[])),
            head & 1 != 0,
        );
        let field = p.validate(0.01).err().map(|e| e.field);
        assert!(
            matches!(
                field,
                Some("bias_limit_rad_s" | "heading_bias_init_sigma_rad_s")
            ),
            "{name}: {field:?}"
        );
        let bound = std::fs::read(dir.join(format!("{name}-at-bound.bin"))).unwrap_or_default();
        for s in [harness::run::<f32>(&bound), harness::run::<f64>(&bound)] {
            let s = s.unwrap_or_else(|m| panic!("{name}: {m}"));
            assert!(s.is_some_and(|s| s.imu > 0), "{name}-at-bound: not run");
        }
    }
}

/// The seeds `seed-drive-turn-marine` and `-air` (the drive of `seed-drive-turn` with the
/// parameter extension block) decode to those platforms, are accepted, and run with GNSS:
/// the fuzzers start from inputs that reach the marine/air compensation.
#[test]
fn platform_seeds_reach_the_marine_and_air_paths() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/corpus/estimator_f64");
    for (name, platform) in [
        ("seed-drive-turn-marine", cascade_ahrs::Platform::Marine),
        ("seed-drive-turn-air", cascade_ahrs::Platform::Air),
    ] {
        let data = std::fs::read(dir.join(name)).unwrap_or_default();
        let head = data.first().copied().unwrap_or(0);
        let p = harness::params_from(
            &mut harness::Bytes::new(data.get(1..).unwrap_or(&[])),
            head & 1 != 0,
        );
        assert_eq!(p.platform, platform, "{name}");
        let s = harness::run::<f64>(&data).unwrap_or_else(|m| panic!("{name}: {m}"));
        assert!(
            s.is_some_and(|s| s.imu > 100 && s.gnss > 0),
            "{name}: {s:?}"
        );
    }
}

proptest! {
    // Parameters are drawn over their whole range and most draws are rejected: allow
    // many rejections so that every case runs on accepted parameters.
    #![proptest_config(ProptestConfig {
        cases: 64,
        max_global_rejects: 1_000_000,
        ..ProptestConfig::default()
    })]

    #[test]
    fn random_bytes_hold_the_invariants(data in prop::collection::vec(any::<u8>(), 0..3000)) {
        if let Err(m) = harness::run::<f64>(&data) {
            let p = harness::params_from(&mut harness::Bytes::new(&data[1.min(data.len())..]), data.first().is_some_and(|b| b & 1 != 0));
            prop_assert!(false, "f64: {} with {:?}", m, p);
        }
        if let Err(m) = harness::run::<f32>(&data) {
            prop_assert!(false, "f32: {}", m);
        }
    }

    #[test]
    fn random_valid_params_and_motion_hold_the_invariants(
        // the f64 parameters kept or perturbed (the any-magnitude bytes, 0xD0 and above,
        // come from `wild`), then the switches
        pbytes in (prop::collection::vec(0u8..0xD0, harness::F64_PARAMS),
                   prop::collection::vec(any::<u8>(), 12))
            .prop_map(|(a, b)| [a, b].concat()),
        wild in prop::collection::vec((0usize..harness::F64_PARAMS, 0u8..16, any::<u8>()), 0..4),
        paper in any::<bool>(),
        dt in prop::sample::select(vec![0.005, 0.01, 0.02]),
        rates in prop::array::uniform3(-3.0f64..3.0),
        accel_ext in prop::array::uniform3(-5.0f64..5.0),
        noise in prop::collection::vec(-1.0f64..1.0, 31),
        gnss_every in prop::sample::select(vec![0usize, 10, 20, 40]),
        speed in 0.0f64..30.0,
    ) {
        let p = valid_params(&pbytes, &wild, paper, dt);
        prop_assume!(p.is_some());
        let Some(p) = p else {
            return Ok(());
        };
        let n = 600;
        if let Err(m) = drive::<f64>(p, dt, rates, accel_ext, &noise, gnss_every, speed, n) {
            prop_assert!(false, "f64 with {:?}: {}", p, m);
        }
        if let Err(m) = drive::<f32>(p, dt, rates, accel_ext, &noise, gnss_every, speed, n) {
            prop_assert!(false, "f32 with {:?}: {}", p, m);
        }
    }
}
