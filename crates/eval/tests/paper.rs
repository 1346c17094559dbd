mod common;

use cascade_ahrs_eval::paper::STRAIGHT_YAW_RATE_RAD_S;
use cascade_ahrs_eval::{paper_error_series, paper_metrics, EvalError, TruthRef};
use common::{assert_close, est_deg, truth_deg};

/// A 10 Hz run of `n` samples with slowly varying truth attitude.
fn truth_run(n: usize) -> Vec<TruthRef> {
    (0..n)
        .map(|i| {
            let t = i as f64 * 0.1;
            truth_deg(t, 5.0 * (t * 0.3).sin(), 3.0 * (t * 0.2).cos(), 40.0 + t)
        })
        .collect()
}

#[test]
fn constant_roll_offset() {
    let truth = truth_run(200);
    let est: Vec<_> = truth
        .iter()
        .map(|r| {
            let [ro, pi, ya] = r.euler_rad().expect("valid");
            est_deg(
                r.t_s,
                ro.to_degrees() + 0.5,
                pi.to_degrees(),
                ya.to_degrees(),
            )
        })
        .collect();
    let m = paper_metrics(&est, &truth).expect("metrics");
    let roll = m.all.roll_deg.expect("roll");
    assert_eq!(roll.n, 200);
    assert_close(roll.mean, 0.5, 1e-9);
    assert_close(roll.rmse, 0.5, 1e-9);
    assert_close(roll.std, 0.0, 1e-6);
    let pitch = m.all.pitch_deg.expect("pitch");
    assert_close(pitch.rmse, 0.0, 1e-9);
    let yaw = m.all.yaw_deg.expect("yaw");
    assert_close(yaw.rmse, 0.0, 1e-9);
    // A pure roll offset at small pitch is (almost) a 0.5 deg tilt.
    let incl = m.inclination_deg.expect("incl");
    assert!(incl.mean > 0.49 && incl.mean < 0.51, "{incl:?}");
    assert_close(m.yaw_valid_fraction, 1.0, 0.0);
}

#[test]
fn heading_error_wraps_across_180() {
    let truth = vec![
        truth_deg(0.0, 0.0, 0.0, -179.0),
        truth_deg(0.1, 0.0, 0.0, 179.0),
    ];
    let est = vec![
        est_deg(0.0, 0.0, 0.0, 179.0),
        est_deg(0.1, 0.0, 0.0, -179.0),
    ];
    let s = paper_error_series(&est, &truth).expect("series");
    assert_close(s.yaw_deg[0], -2.0, 1e-9);
    assert_close(s.yaw_deg[1], 2.0, 1e-9);
    let m = paper_metrics(&est, &truth).expect("metrics");
    let yaw = m.all.yaw_deg.expect("yaw");
    assert_close(yaw.mean, 0.0, 1e-9);
    assert_close(yaw.rmse, 2.0, 1e-9);
    assert_close(yaw.max_abs, 2.0, 1e-9);
}

#[test]
fn straight_turn_split_nan_yaw_and_flags() {
    // 10 samples: 0..6 straight (yaw rate 0) with heading error 1 deg,
    // 6..10 turning with heading error 3 deg; sample 9 has no valid heading.
    let mut truth = Vec::new();
    let mut est = Vec::new();
    for i in 0..10 {
        let t = i as f64 * 0.01;
        let turning = i >= 6;
        let mut r = truth_deg(t, 1.0, 2.0, 10.0);
        r.yaw_rate_rad_s = Some(if turning { 0.2 } else { 0.0 });
        truth.push(r);
        let yaw = if i == 9 {
            f64::NAN
        } else if turning {
            13.0
        } else {
            11.0
        };
        let mut e = est_deg(t, 1.0, 2.0, yaw);
        e.accel_flag = i % 4 == 0; // samples 0, 4, 8
        e.gnss_used = i < 5;
        est.push(e);
    }
    let m = paper_metrics(&est, &truth).expect("metrics");
    assert_eq!(m.straight.n, 6);
    assert_eq!(m.turn.n, 4);
    let ys = m.straight.yaw_deg.expect("straight yaw");
    assert_eq!(ys.n, 6);
    assert_close(ys.mean, 1.0, 1e-9);
    let yt = m.turn.yaw_deg.expect("turn yaw");
    assert_eq!(yt.n, 3);
    assert_close(yt.rmse, 3.0, 1e-9);
    assert_eq!(m.all.yaw_deg.expect("yaw").n, 9);
    assert_eq!(m.n_yaw_invalid, 1);
    assert_close(m.yaw_valid_fraction, 0.9, 1e-12);
    assert_close(m.accel_duty, 0.3, 1e-12);
    assert_close(m.gnss_used_fraction, 0.5, 1e-12);
    const { assert!(STRAIGHT_YAW_RATE_RAD_S > 0.0) };
}

#[test]
fn bias_errors_in_deg_per_s_and_invalid_rows() {
    let mut truth = truth_run(4);
    let mut est: Vec<_> = truth
        .iter()
        .map(|r| {
            let [a, b, c] = r.euler_rad().expect("valid");
            cascade_ahrs_eval::EstSample::new(r.t_s, a, b, c)
        })
        .collect();
    for (e, r) in est.iter_mut().zip(truth.iter_mut()) {
        r.bias_rad_s = Some([0.01, 0.0, -0.02]);
        e.bias_rad_s = Some([
            0.01 + 0.001f64.to_radians(),
            0.0,
            -0.02 - 0.01f64.to_radians(),
        ]);
    }
    truth[3].q_wxyz = None;
    est[3].roll_rad = 10.0; // must not count: truth invalid
    let m = paper_metrics(&est, &truth).expect("metrics");
    assert_eq!(m.n_truth_invalid, 1);
    assert_eq!(m.all.n, 3);
    assert_close(m.all.roll_deg.expect("roll").rmse, 0.0, 1e-9);
    let bx = m.bias_x_deg_s.expect("bx");
    let bz = m.bias_z_deg_s.expect("bz");
    assert_eq!(bx.n, 4);
    assert_close(bx.mean, 0.001, 1e-12);
    assert_close(bz.mean, -0.01, 1e-12);
    // JSON: all-None subsets serialize as null.
    let json = serde_json::to_string(&m).expect("json");
    assert!(
        json.contains("\"straight\":{\"n\":0,\"roll_deg\":null"),
        "{json}"
    );
}

#[test]
fn length_and_time_mismatch_are_errors() {
    let truth = truth_run(5);
    let est: Vec<_> = (0..4)
        .map(|i| est_deg(i as f64 * 0.1, 0.0, 0.0, 0.0))
        .collect();
    assert_eq!(
        paper_metrics(&est, &truth),
        Err(EvalError::LengthMismatch { est: 4, truth: 5 })
    );
    let est: Vec<_> = (0..5)
        .map(|i| est_deg(i as f64 * 0.1 + 0.05, 0.0, 0.0, 0.0))
        .collect();
    assert!(matches!(
        paper_metrics(&est, &truth),
        Err(EvalError::TimeMismatch { index: 0, .. })
    ));
    assert_eq!(paper_metrics(&[], &[]), Err(EvalError::Empty));
}
