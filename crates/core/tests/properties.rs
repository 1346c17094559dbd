//! Property tests of the cascade (proptest): invariants that must hold for any input.

use cascade_ahrs::{Estimator, Flags, Mode, Params};
use proptest::prelude::*;

/// Covariance symmetry is kept by symmetrising after every update; round-off
/// between the two halves stays far below this (relative to the diagonal).
const SYMMETRY_TOL: f64 = 1e-9;
/// Smallest eigenvalue allowed, relative to the trace (PSD up to round-off).
const PSD_TOL: f64 = -1e-9;
/// Unit norm of the down vector after normalisation, f64 round-off.
const NORM_TOL: f64 = 1e-9;

fn sample_strategy() -> impl Strategy<Value = ([f64; 3], [f64; 3])> {
    (
        prop::array::uniform3(-10.0f64..10.0),
        prop::array::uniform3(-40.0f64..40.0),
    )
}

/// Smallest eigenvalue of a symmetric 3×3 matrix (closed form, Smith 1961).
fn min_eig(m: &[[f64; 3]; 3]) -> f64 {
    let p1 = m[0][1].powi(2) + m[0][2].powi(2) + m[1][2].powi(2);
    let q = (m[0][0] + m[1][1] + m[2][2]) / 3.0;
    if p1 == 0.0 {
        return m[0][0].min(m[1][1]).min(m[2][2]);
    }
    let p2 = (m[0][0] - q).powi(2) + (m[1][1] - q).powi(2) + (m[2][2] - q).powi(2) + 2.0 * p1;
    let p = (p2 / 6.0).sqrt();
    let mut b = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            b[i][j] = (m[i][j] - if i == j { q } else { 0.0 }) / p;
        }
    }
    let det = b[0][0] * (b[1][1] * b[2][2] - b[1][2] * b[2][1])
        - b[0][1] * (b[1][0] * b[2][2] - b[1][2] * b[2][0])
        + b[0][2] * (b[1][0] * b[2][1] - b[1][1] * b[2][0]);
    let r = (det / 2.0).clamp(-1.0, 1.0);
    let phi = r.acos() / 3.0;
    q + 2.0 * p * (phi + 2.0 * std::f64::consts::PI / 3.0).cos()
}

fn check_cov(m: &[[f64; 3]; 3]) -> Result<(), TestCaseError> {
    let tr = (m[0][0] + m[1][1] + m[2][2]).abs().max(1e-30);
    for i in 0..3 {
        for j in 0..3 {
            prop_assert!(m[i][j].is_finite());
            prop_assert!((m[i][j] - m[j][i]).abs() <= SYMMETRY_TOL * tr);
        }
    }
    prop_assert!(
        min_eig(m) >= PSD_TOL * tr,
        "min eig {} of {:?}",
        min_eig(m),
        m
    );
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// GIVEN any finite gyro and accelerometer sequence, WHEN the cascade runs,
    /// THEN no output is NaN, the down vector stays unit and both covariances
    /// stay symmetric positive semi-definite.
    #[test]
    fn invariants_hold_for_any_finite_input(
        samples in prop::collection::vec(sample_strategy(), 1..400),
        gnss in prop::collection::vec(prop::array::uniform3(-30.0f64..30.0), 0..40),
    ) {
        for mode in [Mode::Recommended, Mode::Paper] {
            let mut est = Estimator::<f64>::new(Params::for_mode(mode), 0.01)
                .map_err(|e| TestCaseError::fail(e.to_string()))?;
            for (k, (g, a)) in samples.iter().enumerate() {
                let t = k as f64 * 0.01;
                est.update_imu(t, *g, *a);
                if k % 20 == 0 {
                    if let Some(v) = gnss.get(k / 20) {
                        est.update_gnss(t, *v);
                    }
                }
                prop_assert!(est.roll_rad().is_finite());
                prop_assert!(est.pitch_rad().is_finite());
                prop_assert!(est.yaw_rad().is_finite());
                prop_assert!(est.gyro_bias_rad_s().iter().all(|b| b.is_finite()));
                prop_assert!(est.yaw_sigma_rad().is_finite());
            }
            check_cov(&est.gyro_bias_covariance())?;
            if mode == Mode::Recommended {
                check_cov(&est.tilt_covariance())?;
                let d = est.down_sensor();
                let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                prop_assert!((n - 1.0).abs() < NORM_TOL, "norm {}", n);
            }
        }
    }

    /// GIVEN samples that contain NaN, infinities, zeros and repeated times,
    /// WHEN they are fed, THEN each is skipped and counted and the state stays finite.
    #[test]
    fn bad_samples_are_skipped_and_counted(
        kinds in prop::collection::vec(0u8..5, 1..200),
    ) {
        let mut est = Estimator::<f64>::new(Params::default(), 0.01)
            .map_err(|e| TestCaseError::fail(e.to_string()))?;
        let mut t = 0.0;
        let mut expected_skips = 0u64;
        for k in kinds {
            let (tt, g, a) = match k {
                0 => { t += 0.01; (t, [0.01, 0.0, 0.0], [0.1, 0.0, -9.8]) }
                1 => { t += 0.01; (t, [f64::NAN, 0.0, 0.0], [0.0, 0.0, -9.8]) }
                2 => { t += 0.01; (t, [0.0; 3], [f64::INFINITY, 0.0, -9.8]) }
                3 => { t += 0.01; (t, [0.0; 3], [0.0; 3]) }
                _ => (t, [0.0; 3], [0.0, 0.0, -9.8]), // same time as the previous sample
            };
            let before = est.counters().imu_used;
            let f = est.update_imu(tt, g, a);
            let skipped = f.contains(Flags::SAMPLE_SKIPPED);
            prop_assert_eq!(skipped, est.counters().imu_used == before);
            if skipped { expected_skips += 1; }
            prop_assert!(est.roll_rad().is_finite() && est.pitch_rad().is_finite());
        }
        prop_assert_eq!(est.counters().skipped(), expected_skips);
    }
}

/// GIVEN a smooth manoeuvre, WHEN the same samples run in f32 and in f64,
/// THEN the angles agree within F32_TOL_DEG.
#[test]
fn f32_tracks_f64() {
    /// f32 has 24-bit mantissas; over 60 s of 100 Hz updates the accumulated
    /// round-off in the angles stays below a few millidegrees. 0.02° is an
    /// order of magnitude above what we see and far below the error budget.
    const F32_TOL_DEG: f64 = 0.02;
    let p = Params::default();
    let mut e64 = Estimator::<f64>::new(p, 0.01).unwrap_or_else(|e| panic!("{e}"));
    let mut e32 = Estimator::<f32>::new(p, 0.01).unwrap_or_else(|e| panic!("{e}"));
    let g = 9.80665;
    let mut max_err = 0.0f64;
    for k in 0..6000 {
        let t = k as f64 * 0.01;
        let roll = 0.3 * (0.2 * t).sin();
        let pitch = 0.2 * (0.13 * t).cos();
        let rr = 0.3 * 0.2 * (0.2 * t).cos();
        let pr = -0.2 * 0.13 * (0.13 * t).sin();
        // body rates of a roll/pitch motion with constant yaw (yaw rate 0.05 rad/s)
        let yr = 0.05;
        let w = [
            rr - yr * pitch.sin(),
            pr * roll.cos() + yr * pitch.cos() * roll.sin(),
            -pr * roll.sin() + yr * pitch.cos() * roll.cos(),
        ];
        let down = [
            -pitch.sin(),
            pitch.cos() * roll.sin(),
            pitch.cos() * roll.cos(),
        ];
        let f = down.map(|d| -g * d);
        e64.update_imu(t, w, f);
        e32.update_imu(t, w.map(|v| v as f32), f.map(|v| v as f32));
        if k % 20 == 0 {
            let yaw = 0.05 * t;
            let v = [10.0 * yaw.cos(), 10.0 * yaw.sin(), 0.0];
            e64.update_gnss(t, v);
            e32.update_gnss(t, v.map(|x| x as f32));
        }
        let d = |a: f64, b: f32| cascade_ahrs::math::wrap_pi(a - b as f64).abs().to_degrees();
        max_err = max_err
            .max(d(e64.roll_rad(), e32.roll_rad()))
            .max(d(e64.pitch_rad(), e32.pitch_rad()))
            .max(d(e64.yaw_rad(), e32.yaw_rad()));
    }
    assert!(
        max_err < F32_TOL_DEG,
        "max f32-f64 difference {max_err} deg"
    );
}

/// GIVEN an estimator mid-run, WHEN its state is saved, the run continues, and a
/// fresh estimator restored from the saved state replays the same samples,
/// THEN both produce bit-identical outputs.
#[test]
fn state_save_restore_is_equivalent() {
    let p = Params::default();
    let mut a = Estimator::<f64>::new(p, 0.01).unwrap_or_else(|e| panic!("{e}"));
    let sample = |k: usize| {
        let t = k as f64 * 0.01;
        let s = (0.7 * t).sin();
        (
            t,
            [0.05 * s, -0.02, 0.01 + 0.03 * s],
            [0.3 * s, -0.2, -9.75 + 0.1 * s],
            [12.0 * (0.01 * t).cos(), 12.0 * (0.01 * t).sin(), 0.0],
        )
    };
    for k in 0..1234 {
        let (t, g, f, v) = sample(k);
        a.update_imu(t, g, f);
        if k % 20 == 0 {
            a.update_gnss(t, v);
        }
    }
    let saved = a.state();
    let mut b = Estimator::<f64>::new(p, 0.01).unwrap_or_else(|e| panic!("{e}"));
    b.set_state(saved);
    for k in 1234..3000 {
        let (t, g, f, v) = sample(k);
        let fa = a.update_imu(t, g, f);
        let fb = b.update_imu(t, g, f);
        if k % 20 == 0 {
            assert_eq!(a.update_gnss(t, v), b.update_gnss(t, v));
        }
        assert_eq!(fa, fb);
        assert_eq!(a.roll_rad().to_bits(), b.roll_rad().to_bits());
        assert_eq!(a.pitch_rad().to_bits(), b.pitch_rad().to_bits());
        assert_eq!(a.yaw_rad().to_bits(), b.yaw_rad().to_bits());
        assert_eq!(a.gyro_bias_rad_s(), b.gyro_bias_rad_s());
    }
    assert_eq!(a.state(), b.state());
    // reset returns to the initial state
    b.reset();
    let fresh = Estimator::<f64>::new(p, 0.01).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(b.state(), fresh.state());
}

/// GIVEN invalid parameters, WHEN the estimator is built, THEN the error names the field.
#[test]
fn invalid_params_are_rejected_with_field_name() {
    let p = Params {
        gnss_deweight_factor: 0.5,
        ..Params::default()
    };
    let err = Estimator::<f64>::new(p, 0.01).err();
    assert_eq!(err.map(|e| e.field), Some("gnss_deweight_factor"));
    let err = Estimator::<f32>::new(Params::default(), f64::NAN).err();
    assert_eq!(err.map(|e| e.field), Some("sample_period_s"));
}
