mod common;

use cascade_ahrs_eval::geometry::{down_in_sensor_from_quat, norm3};
use cascade_ahrs_eval::{
    convergence_time, effective_bias, recording_evaluation, recording_metrics, EstSample,
    EvalError, Matching, RecordingOptions, TruthRef,
};
use common::{assert_close, est_deg, truth_deg};

/// Truth at `rate_hz` for `dur_s` seconds with a gently moving FRD attitude (degrees).
fn moving_truth(rate_hz: f64, dur_s: f64) -> Vec<TruthRef> {
    let n = (rate_hz * dur_s).round() as usize;
    (0..n)
        .map(|i| {
            let t = i as f64 / rate_hz;
            truth_deg(
                t,
                10.0 * (0.2 * t).sin(),
                5.0 * (0.13 * t).cos(),
                20.0 * (0.05 * t).sin(),
            )
        })
        .collect()
}

fn perfect_estimate(truth: &[TruthRef]) -> Vec<EstSample> {
    truth
        .iter()
        .map(|r| {
            let [a, b, c] = r.euler_rad().expect("valid truth");
            EstSample::new(r.t_s, a, b, c)
        })
        .collect()
}

/// Rotates `v` by `angle` (rad) about the unit `axis` (Rodrigues).
fn rotate(v: [f64; 3], axis: [f64; 3], angle: f64) -> [f64; 3] {
    let (s, c) = angle.sin_cos();
    let k = axis;
    let kxv = [
        k[1] * v[2] - k[2] * v[1],
        k[2] * v[0] - k[0] * v[2],
        k[0] * v[1] - k[1] * v[0],
    ];
    let kdv = k[0] * v[0] + k[1] * v[1] + k[2] * v[2];
    [
        v[0] * c + kxv[0] * s + k[0] * kdv * (1.0 - c),
        v[1] * c + kxv[1] * s + k[1] * kdv * (1.0 - c),
        v[2] * c + kxv[2] * s + k[2] * kdv * (1.0 - c),
    ]
}

#[test]
fn constant_tilt_offset_gives_equal_inclination_error() {
    let truth = moving_truth(50.0, 20.0);
    // (a) explicit gravity vectors tilted by 3 deg about an axis perpendicular to down.
    let mut est = perfect_estimate(&truth);
    for (e, r) in est.iter_mut().zip(&truth) {
        let d = down_in_sensor_from_quat(r.q_wxyz.expect("q")).expect("d");
        let p = [d[1], -d[0], 0.0]; // perpendicular to d
        let n = norm3(p);
        let g = rotate(d, [p[0] / n, p[1] / n, 0.0], 3f64.to_radians());
        e.grav_sensor = Some([2.0 * g[0], 2.0 * g[1], 2.0 * g[2]]); // scale must not matter
    }
    let m = recording_metrics(&est, &truth, &RecordingOptions::default()).expect("metrics");
    let inc = m.inclination_deg.expect("inclination");
    assert_eq!(inc.n, truth.len());
    assert_close(inc.mean, 3.0, 1e-9);
    assert_close(inc.rmse, 3.0, 1e-9);
    assert_close(inc.max_abs, 3.0, 1e-9);

    // (b) from roll/pitch: truth level (pitch 0), roll offset 1.5 deg -> 1.5 deg tilt.
    let truth: Vec<_> = (0..100)
        .map(|i| truth_deg(i as f64 * 0.01, 5.0, 0.0, 30.0 + i as f64))
        .collect();
    let est: Vec<_> = truth
        .iter()
        .map(|r| est_deg(r.t_s, 6.5, 0.0, f64::NAN))
        .collect();
    let opts = RecordingOptions {
        frd_like: true,
        ..RecordingOptions::default()
    };
    let m = recording_metrics(&est, &truth, &opts).expect("metrics");
    assert_close(m.inclination_deg.expect("incl").mean, 1.5, 1e-9);
    assert_close(m.roll_deg.expect("roll").mean, 1.5, 1e-9);
    assert_close(m.pitch_deg.expect("pitch").rmse, 0.0, 1e-9);
    assert!(m.heading_deg.is_none());
    assert_eq!(m.n_heading_scored, 0);
    // Without frd_like, roll/pitch are not reported (and serialize as null).
    let m = recording_metrics(&est, &truth, &RecordingOptions::default()).expect("metrics");
    assert!(m.roll_deg.is_none() && m.pitch_deg.is_none());
    let json = serde_json::to_string(&m).expect("json");
    assert!(json.contains("\"roll_deg\":null"), "{json}");
    assert!(json.contains("\"heading_drift_deg_min\":null"), "{json}");
    let back: cascade_ahrs_eval::RecordingMetrics = serde_json::from_str(&json).expect("parse");
    assert_eq!(back, m);
}

#[test]
fn heading_drift_and_offset_removal() {
    // 100 Hz, 120 s; truth yaw crosses +-180; est = truth + 30 deg + 2 deg/min * t.
    let rate = 100.0;
    let n = 12_000;
    let mut truth = Vec::new();
    let mut est = Vec::new();
    let mut errs = Vec::new();
    for i in 0..n {
        let t = i as f64 / rate;
        let yaw_true = 170.0 + 0.5 * t;
        truth.push(truth_deg(t, 0.0, 0.0, yaw_true));
        let e = 30.0 + 2.0 * t / 60.0;
        errs.push(e);
        est.push(est_deg(t, 0.0, 0.0, yaw_true + e));
    }
    let m = recording_metrics(&est, &truth, &RecordingOptions::default()).expect("metrics");
    // Offset = mean error over the first 1 s (t in [0, 1): 100 samples).
    let offset = errs[..100].iter().sum::<f64>() / 100.0;
    assert_close(m.heading_offset_deg.expect("offset"), offset, 1e-6);
    let ramp_rms = (errs.iter().map(|e| (e - offset).powi(2)).sum::<f64>() / n as f64).sqrt();
    let h = m.heading_deg.expect("heading");
    assert_close(h.rmse, ramp_rms, 1e-6);
    assert_close(m.heading_drift_deg_min.expect("drift"), 2.0, 1e-9);
    assert_eq!(m.n_heading_scored, n);

    // Absolute heading: no offset removal.
    let opts = RecordingOptions {
        heading_absolute: true,
        ..RecordingOptions::default()
    };
    let m = recording_metrics(&est, &truth, &opts).expect("metrics");
    assert!(m.heading_offset_deg.is_none());
    let mean_abs = errs.iter().sum::<f64>() / n as f64;
    assert_close(m.heading_deg.expect("heading").mean, mean_abs, 1e-6);
    assert_close(m.heading_drift_deg_min.expect("drift"), 2.0, 1e-9);
}

#[test]
fn heading_drift_beyond_180_is_unwrapped() {
    // Drift of 100 deg/min over 3 min: the wrapped error passes +-180, the slope does not.
    let mut truth = Vec::new();
    let mut est = Vec::new();
    for i in 0..1800 {
        let t = i as f64 * 0.1;
        truth.push(truth_deg(t, 0.0, 0.0, -20.0));
        est.push(est_deg(t, 0.0, 0.0, -20.0 + 100.0 * t / 60.0));
    }
    let (m, s) = recording_evaluation(&est, &truth, &RecordingOptions::default()).expect("eval");
    assert_close(m.heading_drift_deg_min.expect("drift"), 100.0, 1e-6);
    assert!(s.heading_deg.iter().all(|h| *h > -180.0 && *h <= 180.0));
    assert_close(
        s.heading_unwrapped_deg[1799],
        100.0 * 179.9 / 60.0 - m.heading_offset_deg.unwrap_or(0.0),
        1e-6,
    );
}

#[test]
fn broad_inclination_equals_hand_computation() {
    // First three rows of shared/data/broad-01-undisturbed-slow-rotation-A/truth.csv
    // (t_s, qw, qx, qy, qz; movement = 0 there, so the mask is switched off below).
    let rows = [
        (0.0, [0.00531749655, 0.706006384, 0.707829211, 0.0224614846]),
        (
            0.0035,
            [0.00512083516, 0.705897362, 0.707939889, 0.0224455811],
        ),
        (
            0.007,
            [0.00492417344, 0.705788296, 0.708050523, 0.0224296762],
        ),
    ];
    // True down vectors d = R(q)^T [0,0,1] = [2(xz - wy), 2(yz + wx), w^2 - x^2 - y^2 + z^2],
    // worked by hand from the quaternions above (row 0 is the data README's worked check,
    // d = [+0.0242, +0.0393, -0.9989]).
    let d_hand = [
        [0.024188144, 0.039306163, -0.998934412],
        [0.024438066, 0.039009812, -0.998939945],
        [0.024688079, 0.038713536, -0.998945324],
    ];
    assert_close(d_hand[0][0], 0.0242, 1e-4);
    assert_close(d_hand[0][1], 0.0393, 1e-4);
    assert_close(d_hand[0][2], -0.9989, 1e-4);
    // Hand-chosen estimates (z-up board): row 0 "exactly flat" g = [0, 0, -1];
    // row 1 g = [0, 0.05, -1] (not unit: normalised by hand below);
    // row 2 from roll = 180 deg, pitch = -1 deg: down = [-sin(-1 deg), sin(180 deg)cos(1 deg),
    // cos(180 deg)cos(1 deg)] = [0.017452406, 0, -0.999847695].
    let g_hand = [
        [0.0, 0.0, -1.0],
        [0.0, 0.05 / 1.0025f64.sqrt(), -1.0 / 1.0025f64.sqrt()],
        [0.017452406, 0.0, -0.999847695],
    ];
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let expected_deg: Vec<f64> = (0..3)
        .map(|i| dot(d_hand[i], g_hand[i]).acos().to_degrees())
        .collect();

    let truth: Vec<TruthRef> = rows
        .iter()
        .map(|(t, q)| TruthRef {
            movement: Some(false),
            ..TruthRef::from_quat(*t, *q)
        })
        .collect();
    let mut est = vec![
        EstSample::new(0.0, 0.0, 0.0, f64::NAN),
        EstSample::new(0.0035, 0.0, 0.0, f64::NAN),
        EstSample::new(0.007, 180f64.to_radians(), (-1f64).to_radians(), f64::NAN),
    ];
    est[0].grav_sensor = Some([0.0, 0.0, -1.0]);
    est[1].grav_sensor = Some([0.0, 0.05, -1.0]);
    let opts = RecordingOptions {
        use_movement_mask: false,
        ..RecordingOptions::default()
    };
    let (m, s) = recording_evaluation(&est, &truth, &opts).expect("eval");
    for (got, want) in s.inclination_deg.iter().zip(&expected_deg) {
        // d_hand has 9 decimals: the angle agrees to ~1e-6 deg.
        assert_close(*got, *want, 2e-6);
    }
    let inc = m.inclination_deg.expect("incl");
    let rms = (expected_deg.iter().map(|e| e * e).sum::<f64>() / 3.0).sqrt();
    assert_close(inc.rmse, rms, 2e-6);
    // With BROAD's movement rule these rest rows are not scored.
    let m = recording_metrics(&est, &truth, &RecordingOptions::default()).expect("metrics");
    assert_eq!(m.n_scored, 0);
    assert_eq!(m.n_not_moving, 3);
    assert!(m.inclination_deg.is_none());
}

#[test]
fn bias_convergence_time() {
    // 10 Hz, 60 s; z-bias error 0.5 deg/s * exp(-t / 10 s) -> below 0.05 for t > 10 ln 10.
    let truth_b = [0.001, -0.002, 0.003];
    let mut truth = Vec::new();
    let mut est = Vec::new();
    for i in 0..600 {
        let t = i as f64 * 0.1;
        let mut r = truth_deg(t, 0.0, 0.0, 0.0);
        r.bias_rad_s = Some(truth_b);
        truth.push(r);
        let mut e = est_deg(t, 0.0, 0.0, 0.0);
        let ez = (0.5 * (-t / 10.0).exp()).to_radians();
        e.bias_rad_s = Some([truth_b[0], truth_b[1], truth_b[2] + ez]);
        est.push(e);
    }
    let m = recording_metrics(&est, &truth, &RecordingOptions::default()).expect("metrics");
    let t_conv = m.bias_convergence_t_s.expect("converges");
    let t_expected = (10.0 * 10f64.ln() / 0.1).ceil() * 0.1; // first sample past 23.026 s
    assert_close(t_conv, t_expected, 1e-9);
    assert_close(m.bias_z_deg_s.expect("bz").max_abs, 0.5, 1e-9);
    assert_close(m.bias_x_deg_s.expect("bx").rmse, 0.0, 1e-12);
    assert_close(m.bias_threshold_deg_s, 0.05, 0.0);

    // A late excursion above the threshold at the last sample: never converged.
    let mut est2 = est.clone();
    if let Some(last) = est2.last_mut() {
        last.bias_rad_s = Some([truth_b[0] + 0.1f64.to_radians(), truth_b[1], truth_b[2]]);
    }
    let m = recording_metrics(&est2, &truth, &RecordingOptions::default()).expect("metrics");
    assert!(m.bias_convergence_t_s.is_none());

    // Direct checks of the helper.
    assert_eq!(
        convergence_time(&[(0.0, 0.01), (1.0, 0.02)], 0.05),
        Some(0.0)
    );
    assert_eq!(
        convergence_time(&[(0.0, 1.0), (1.0, 0.02), (2.0, 0.01)], 0.05),
        Some(1.0)
    );
    assert_eq!(
        convergence_time(&[(0.0, 0.01), (1.0, f64::NAN), (2.0, 0.01)], 0.05),
        Some(2.0)
    );
    assert_eq!(convergence_time(&[], 0.05), None);
}

#[test]
fn effective_bias_adds_earth_rate() {
    let b = effective_bias([1e-3, -2e-3, 3e-3], [5e-5, 0.0, -7e-5]);
    assert_close(b[0], 1.05e-3, 1e-15);
    assert_close(b[1], -2e-3, 1e-15);
    assert_close(b[2], 2.93e-3, 1e-15);
}

#[test]
fn nearest_and_linear_matching() {
    // Estimates at 100 Hz, roll = 0.1 rad/s * t; truth at 50 Hz offset by 4 ms.
    let est: Vec<EstSample> = (0..1000)
        .map(|i| {
            let t = i as f64 * 0.01;
            EstSample::new(t, 0.1 * t, 0.0, 0.0)
        })
        .collect();
    let truth: Vec<TruthRef> = (0..500)
        .map(|k| {
            let t = 0.004 + k as f64 * 0.02;
            TruthRef::from_quat(t, common::quat_from_euler(0.1 * t, 0.0, 0.0))
        })
        .collect();
    let frd = RecordingOptions {
        frd_like: true,
        ..RecordingOptions::default()
    };
    // Default nearest rule (1 ms): nothing matches.
    let m = recording_metrics(&est, &truth, &frd).expect("metrics");
    assert_eq!(m.n_unmatched, 500);
    assert_eq!(m.n_scored, 0);
    assert!(m.inclination_deg.is_none() && m.roll_deg.is_none());
    // Nearest within 5 ms: the earlier sample (4 ms away), error = -0.1 rad/s * 4 ms.
    let opts = RecordingOptions {
        matching: Matching::Nearest { tolerance_s: 0.005 },
        ..frd
    };
    let m = recording_metrics(&est, &truth, &opts).expect("metrics");
    assert_eq!(m.n_scored, 500);
    assert_close(
        m.roll_deg.expect("roll").mean,
        (-0.1f64 * 0.004).to_degrees(),
        1e-9,
    );
    // Linear interpolation: exact for a linear signal.
    let opts = RecordingOptions {
        matching: Matching::Linear { max_gap_s: 0.015 },
        ..frd
    };
    let m = recording_metrics(&est, &truth, &opts).expect("metrics");
    assert_eq!(m.n_scored, 500);
    assert_close(m.roll_deg.expect("roll").rmse, 0.0, 1e-9);
    // Gap larger than max_gap_s: unmatched.
    let opts = RecordingOptions {
        matching: Matching::Linear { max_gap_s: 0.005 },
        ..frd
    };
    assert_eq!(
        recording_metrics(&est, &truth, &opts)
            .expect("m")
            .n_unmatched,
        500
    );
}

#[test]
fn linear_matching_interpolates_yaw_across_180_and_span() {
    let est = vec![
        est_deg(0.0, 0.0, 0.0, 179.5),
        est_deg(0.1, 0.0, 0.0, -179.5),
    ];
    let truth = vec![
        truth_deg(-0.05, 0.0, 0.0, 180.0), // before the estimate span
        truth_deg(0.05, 0.0, 0.0, 180.0),
        truth_deg(0.15, 0.0, 0.0, 180.0), // after the span
    ];
    let opts = RecordingOptions {
        matching: Matching::Linear { max_gap_s: 0.2 },
        heading_absolute: true,
        ..RecordingOptions::default()
    };
    let (m, s) = recording_evaluation(&est, &truth, &opts).expect("eval");
    assert_eq!(m.n_unmatched, 2);
    assert_eq!(m.n_scored, 1);
    assert_close(s.heading_deg[1], 0.0, 1e-9);
    assert!(s.heading_deg[0].is_nan() && s.heading_deg[2].is_nan());
}

#[test]
fn movement_mask_and_invalid_rows() {
    // Even rows moving, odd rows at rest; the estimate has a 2 deg tilt at rest rows and
    // garbage at invalid rows; every 10th row is invalid.
    let n = 100;
    let mut truth = Vec::new();
    let mut est = Vec::new();
    for i in 0..n {
        let t = i as f64 * 0.01;
        let mut r = truth_deg(t, 0.0, 0.0, 0.0);
        r.movement = Some(i % 2 == 0);
        let mut e = est_deg(t, 0.0, 0.0, 0.0);
        if i % 2 == 1 {
            e.roll_rad = 2f64.to_radians();
        }
        if i % 10 == 0 {
            r = TruthRef {
                movement: Some(true),
                ..TruthRef::invalid(t)
            };
            e.roll_rad = 1.0;
        }
        truth.push(r);
        est.push(e);
    }
    let m = recording_metrics(&est, &truth, &RecordingOptions::default()).expect("metrics");
    assert_eq!(m.n_truth_rows, 100);
    assert_eq!(m.n_truth_invalid, 10);
    assert_eq!(m.n_not_moving, 50);
    assert_eq!(m.n_scored, 40);
    assert_close(m.inclination_deg.expect("incl").max_abs, 0.0, 1e-9);
    let opts = RecordingOptions {
        use_movement_mask: false,
        ..RecordingOptions::default()
    };
    let m = recording_metrics(&est, &truth, &opts).expect("metrics");
    assert_eq!(m.n_scored, 90);
    let inc = m.inclination_deg.expect("incl");
    assert_close(inc.max_abs, 2.0, 1e-9);
    assert_close(inc.mean, 50.0 * 2.0 / 90.0, 1e-9);
}

#[test]
fn alignment_uses_rows_regardless_of_movement() {
    // The first 2 s are at rest (movement = 0) with heading error 10 deg; afterwards the
    // error is 10 deg as well: the offset is found in the rest phase and removes it.
    let mut truth = Vec::new();
    let mut est = Vec::new();
    for i in 0..500 {
        let t = i as f64 * 0.01;
        let mut r = truth_deg(t, 0.0, 0.0, 45.0);
        r.movement = Some(t >= 2.0);
        truth.push(r);
        est.push(est_deg(t, 0.0, 0.0, 55.0));
    }
    let m = recording_metrics(&est, &truth, &RecordingOptions::default()).expect("metrics");
    assert_close(m.heading_offset_deg.expect("offset"), 10.0, 1e-9);
    let h = m.heading_deg.expect("heading");
    assert_eq!(h.n, 300);
    assert_close(h.rmse, 0.0, 1e-9);
}

#[test]
fn bad_inputs_are_errors() {
    let truth = vec![truth_deg(0.0, 0.0, 0.0, 0.0)];
    let est = vec![est_deg(0.1, 0.0, 0.0, 0.0), est_deg(0.0, 0.0, 0.0, 0.0)];
    assert_eq!(
        recording_metrics(&est, &truth, &RecordingOptions::default()),
        Err(EvalError::NonMonotonicEstimate { index: 1 })
    );
    assert_eq!(
        recording_metrics(&[], &truth, &RecordingOptions::default()),
        Err(EvalError::Empty)
    );
    let opts = RecordingOptions {
        bias_threshold_deg_s: 0.0,
        ..RecordingOptions::default()
    };
    assert!(matches!(
        recording_metrics(&est[1..], &truth, &opts),
        Err(EvalError::InvalidOption(_))
    ));
}

#[test]
fn nearest_tie_goes_to_earlier_sample() {
    let est = vec![est_deg(0.0, 1.0, 0.0, 0.0), est_deg(0.5, 3.0, 0.0, 0.0)];
    let truth = vec![truth_deg(0.25, 0.0, 0.0, 0.0)];
    let opts = RecordingOptions {
        matching: Matching::Nearest { tolerance_s: 0.25 },
        frd_like: true,
        ..RecordingOptions::default()
    };
    let m = recording_metrics(&est, &truth, &opts).expect("metrics");
    assert_close(m.roll_deg.expect("roll").mean, 1.0, 1e-9);
    let opts = RecordingOptions {
        matching: Matching::Nearest { tolerance_s: 0.2 },
        ..opts
    };
    assert_eq!(
        recording_metrics(&est, &truth, &opts)
            .expect("m")
            .n_unmatched,
        1
    );
}
