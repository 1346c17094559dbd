//! Consistency, fault-recovery and heading-validity metrics on synthetic series whose
//! answers are known in closed form.

mod common;

use cascade_ahrs_eval::{
    consistency_metrics, recording_evaluation, recording_metrics, score_recording,
    ConsistencyOptions, EstExtra, EvalError, FaultWindow, RecordingOptions, TruthRef,
};
use common::{assert_close, est_deg, truth_deg};

/// Sums of a few hundred terms of order 1: round-off only.
const SUM_TOL: f64 = 1e-9;

fn sigma_deg(r: f64, p: f64, y: f64) -> EstExtra {
    EstExtra {
        sigma_rpy_rad: Some([r.to_radians(), p.to_radians(), y.to_radians()]),
        heading_valid: Some(true),
        mount_yaw_rad: None,
        mount_yaw_sigma_rad: None,
    }
}

#[test]
fn constant_error_with_known_sigma_gives_known_nees_and_coverage() {
    // GIVEN a constant error of 1° roll, 0.5° pitch, 3° heading over 200 rows, with σ of
    // 0.5°, 1° and 1° on the first half and 2°, 0.25°, 4° on the second
    let n = 200;
    let truth: Vec<_> = (0..n)
        .map(|k| truth_deg(k as f64 * 0.01, 5.0, -3.0, 40.0))
        .collect();
    let est: Vec<_> = (0..n)
        .map(|k| est_deg(k as f64 * 0.01, 6.0, -2.5, 43.0))
        .collect();
    let extra: Vec<_> = (0..n)
        .map(|k| {
            if k < n / 2 {
                sigma_deg(0.5, 1.0, 1.0)
            } else {
                sigma_deg(2.0, 0.25, 4.0)
            }
        })
        .collect();
    let m = consistency_metrics(&est, &extra, &truth, &ConsistencyOptions::default())
        .unwrap_or_else(|e| panic!("{e}"));
    // THEN NEES = mean of (err/σ)²: roll (4 + 0.25)/2, pitch (0.25 + 4)/2, heading (9 + 9/16)/2
    assert_close(m.nees_roll.unwrap_or(f64::NAN), (4.0 + 0.25) / 2.0, SUM_TOL);
    assert_close(
        m.nees_pitch.unwrap_or(f64::NAN),
        (0.25 + 4.0) / 2.0,
        SUM_TOL,
    );
    assert_close(
        m.nees_heading.unwrap_or(f64::NAN),
        (9.0 + 9.0 / 16.0) / 2.0,
        SUM_TOL,
    );
    // AND coverage = fraction within 2σ: roll second half only (1 ≤ 4), pitch first half,
    // heading second half (3 ≤ 8; 3 > 2)
    assert_close(m.coverage_2sigma_roll.unwrap_or(f64::NAN), 0.5, SUM_TOL);
    assert_close(m.coverage_2sigma_pitch.unwrap_or(f64::NAN), 0.5, SUM_TOL);
    assert_close(m.coverage_2sigma_heading.unwrap_or(f64::NAN), 0.5, SUM_TOL);
    // AND every row claims a valid heading, none with an error above 20°
    assert_eq!(m.heading_valid_fraction, Some(1.0));
    assert_eq!(m.heading_invalid_claims, Some(0));
    assert_close(m.yaw_rmse_valid_deg.unwrap_or(f64::NAN), 3.0, 1e-9);
    // AND without a fault window there are no recovery metrics
    assert_eq!(m.recovery_time_s, None);
    assert_eq!(m.overconfidence, None);
}

#[test]
fn filters_without_sigmas_or_flags_give_null() {
    let truth = vec![
        truth_deg(0.0, 1.0, 0.0, 3.0),
        truth_deg(0.01, 1.0, 0.0, 3.0),
    ];
    let est = vec![est_deg(0.0, 1.5, 0.0, 3.0), est_deg(0.01, 1.5, 0.0, 3.0)];
    let opts = ConsistencyOptions {
        fault: Some(FaultWindow {
            start_s: 0.0,
            end_s: 0.0,
        }),
        ..ConsistencyOptions::default()
    };
    let m = consistency_metrics(&est, &[], &truth, &opts).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(m.nees_roll, None);
    assert_eq!(m.coverage_2sigma_heading, None);
    assert_eq!(m.heading_valid_fraction, None);
    assert_eq!(m.heading_invalid_claims, None);
    assert_eq!(m.overconfidence, None);
    // the recovery metrics need no sigma: 0.5° inclination < 1° → recovered at once
    assert_eq!(m.recovery_time_s, Some(0.0));
    assert_eq!(m.recovered, Some(true));
    assert_close(m.max_inclination_error_deg.unwrap_or(f64::NAN), 0.5, 1e-9);
    // a length mismatch of the extras is an error
    let bad = consistency_metrics(&est, &[EstExtra::default()], &truth, &opts);
    assert!(matches!(bad, Err(EvalError::LengthMismatch { .. })));
}

#[test]
fn recovery_time_is_last_excursion_above_1_deg_after_the_fault_end() {
    // GIVEN a fault 10–12 s and a roll error decaying linearly from 5° at 12 s to 0 at 17 s
    // (level truth, so inclination error = roll error), σ_roll = 0.1° throughout
    let rate = 100.0;
    let n = 3000;
    let t = |k: usize| k as f64 / rate;
    let err = |t: f64| -> f64 {
        if t < 10.0 {
            0.0
        } else if t < 12.0 {
            30.0
        } else {
            (5.0 * (17.0 - t) / 5.0).max(0.0)
        }
    };
    let truth: Vec<_> = (0..n).map(|k| truth_deg(t(k), 0.0, 0.0, 10.0)).collect();
    let est: Vec<_> = (0..n)
        .map(|k| est_deg(t(k), err(t(k)), 0.0, 10.0))
        .collect();
    let extra: Vec<_> = (0..n).map(|_| sigma_deg(0.1, 0.1, 1.0)).collect();
    let opts = ConsistencyOptions {
        fault: Some(FaultWindow {
            start_s: 10.0,
            end_s: 12.0,
        }),
        ..ConsistencyOptions::default()
    };
    let m = consistency_metrics(&est, &extra, &truth, &opts).unwrap_or_else(|e| panic!("{e}"));
    // THEN the error exceeds 1° last just before 16 s: recovery ≈ 4 s (one sample step)
    let r = m.recovery_time_s.unwrap_or(f64::NAN);
    assert!((r - 4.0).abs() <= 0.01 + 1e-9, "{r}");
    assert_eq!(m.recovered, Some(true));
    // AND overconfidence = share of rows from 13 s with error > 3σ_incl + 0.5°, where
    // σ_incl = √(0.1² + 0.1²)° (level): the error exceeds it until 17 − 3σ_incl − 0.5 s,
    // of the 17 s from 13 to 30 s
    let thr = 3.0 * 0.1 * 2f64.sqrt() + 0.5;
    let want = (17.0 - thr - 13.0) / 17.0;
    let oc = m.overconfidence.unwrap_or(f64::NAN);
    assert!((oc - want).abs() < 2.0 / 1700.0, "{oc} vs {want}");
    // AND the largest errors: 30° in the fault, 5° after it
    assert_close(
        m.max_inclination_error_fault_deg.unwrap_or(f64::NAN),
        30.0,
        1e-9,
    );
    assert_close(m.max_inclination_error_deg.unwrap_or(f64::NAN), 5.0, 1e-9);
}

#[test]
fn never_recovering_run_reports_the_remaining_time() {
    let truth: Vec<_> = (0..100)
        .map(|k| truth_deg(k as f64, 0.0, 0.0, 0.0))
        .collect();
    let est: Vec<_> = (0..100).map(|k| est_deg(k as f64, 0.0, 2.0, 0.0)).collect();
    let opts = ConsistencyOptions {
        fault: Some(FaultWindow {
            start_s: 10.0,
            end_s: 20.0,
        }),
        ..ConsistencyOptions::default()
    };
    let m = consistency_metrics(&est, &[], &truth, &opts).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(m.recovery_time_s, Some(99.0 - 20.0));
    assert_eq!(m.recovered, Some(false));
}

#[test]
fn heading_validity_counts_claims_and_invalid_claims() {
    // GIVEN 100 rows: 40 without a heading estimate (not valid), 60 with a heading; of
    // those, 20 claim valid with a 30° error, 30 claim valid with a 2° error, 10 do not
    // claim validity (error 90°)
    let mut est = Vec::new();
    let mut extra = Vec::new();
    let mut truth = Vec::new();
    for k in 0..100 {
        let t = k as f64 * 0.1;
        truth.push(truth_deg(t, 0.0, 0.0, 100.0));
        let (yaw, valid) = match k {
            0..=39 => (f64::NAN, false),
            40..=59 => (130.0, true),
            60..=89 => (102.0, true),
            _ => (190.0, false),
        };
        est.push(est_deg(t, 0.0, 0.0, yaw));
        extra.push(EstExtra {
            sigma_rpy_rad: None,
            heading_valid: Some(valid),
            mount_yaw_rad: None,
            mount_yaw_sigma_rad: None,
        });
    }
    let m = consistency_metrics(&est, &extra, &truth, &ConsistencyOptions::default())
        .unwrap_or_else(|e| panic!("{e}"));
    // THEN 50 of 100 rows claim validity, 20 of them wrongly
    assert_close(m.heading_valid_fraction.unwrap_or(f64::NAN), 0.5, SUM_TOL);
    assert_eq!(m.heading_invalid_claims, Some(20));
    assert_close(
        m.heading_invalid_claim_fraction.unwrap_or(f64::NAN),
        0.4,
        SUM_TOL,
    );
    // AND the heading RMSE over the valid rows and over all rows with a heading
    let valid = ((20.0 * 900.0 + 30.0 * 4.0) / 50.0f64).sqrt();
    let all = ((20.0 * 900.0 + 30.0 * 4.0 + 10.0 * 8100.0) / 60.0f64).sqrt();
    assert_close(m.yaw_rmse_valid_deg.unwrap_or(f64::NAN), valid, 1e-9);
    assert_close(m.yaw_rmse_all_deg.unwrap_or(f64::NAN), all, 1e-9);
    // AND a relative heading gives the claims but no heading errors
    let rel = ConsistencyOptions {
        heading_absolute: false,
        ..ConsistencyOptions::default()
    };
    let m = consistency_metrics(&est, &extra, &truth, &rel).unwrap_or_else(|e| panic!("{e}"));
    assert_close(m.heading_valid_fraction.unwrap_or(f64::NAN), 0.5, SUM_TOL);
    assert_eq!(m.yaw_rmse_all_deg, None);
    assert_eq!(m.yaw_rmse_valid_deg, None);
    assert_eq!(m.heading_invalid_claims, None);
}

#[test]
fn the_vertical_heading_error_is_free_of_the_euler_singularity() {
    // GIVEN a level row with a 5° heading error, and rows at 89.5° pitch where the
    // estimate trades 30° of roll for 30° of yaw: nearly the same attitude (at ±90° only
    // ψ − φ matters), whose ZYX yaw is 30° off
    let (mut est, mut extra, mut truth) = (Vec::new(), Vec::new(), Vec::new());
    for k in 0..20 {
        let t = k as f64 * 0.1;
        if k < 10 {
            truth.push(truth_deg(t, 0.0, 0.0, 100.0));
            est.push(est_deg(t, 0.0, 0.0, 105.0));
        } else {
            truth.push(truth_deg(t, 10.0, 89.5, 100.0));
            est.push(est_deg(t, 40.0, 89.5, 130.0));
        }
        extra.push(sigma_deg(1.0, 1.0, 1.0));
    }
    let m = consistency_metrics(&est, &extra, &truth, &ConsistencyOptions::default())
        .unwrap_or_else(|e| panic!("{e}"));
    // THEN the Euler yaw counts the steep rows as 30° off claims, the vertical error does
    // not: level rows 5°, steep rows under 0.3° (30° · cos 89.5° is the rotation left)
    assert_eq!(m.heading_invalid_claims, Some(10));
    assert_eq!(m.heading_vertical_invalid_claims, Some(0));
    let v = m.heading_vertical_rmse_valid_deg.unwrap_or(f64::NAN);
    assert!(
        v > (25.0f64 / 2.0).sqrt() && v < ((25.0 + 0.09) / 2.0f64).sqrt() + 1e-9,
        "{v}"
    );
    // AND without an FRD-like frame (roll and pitch not meaningful) it is not given
    let other = ConsistencyOptions {
        frd_like: false,
        ..ConsistencyOptions::default()
    };
    let m = consistency_metrics(&est, &extra, &truth, &other).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(m.heading_vertical_invalid_claims, None);
    assert_eq!(m.heading_vertical_rmse_valid_deg, None);
}

#[test]
fn mount_yaw_final_error_uses_the_last_finite_estimate() {
    let truth: Vec<_> = (0..3).map(|k| truth_deg(k as f64, 0.0, 0.0, 0.0)).collect();
    let est: Vec<_> = (0..3).map(|k| est_deg(k as f64, 0.0, 0.0, 0.0)).collect();
    let m_yaw = [
        Some(1.0f64.to_radians()),
        Some(3.5f64.to_radians()),
        Some(f64::NAN),
    ];
    let extra: Vec<_> = m_yaw
        .iter()
        .map(|m| EstExtra {
            mount_yaw_rad: *m,
            mount_yaw_sigma_rad: m.map(|v| 0.1 * v),
            ..EstExtra::default()
        })
        .collect();
    let opts = ConsistencyOptions {
        true_mount_yaw_rad: Some(4f64.to_radians()),
        ..ConsistencyOptions::default()
    };
    let m = consistency_metrics(&est, &extra, &truth, &opts).unwrap_or_else(|e| panic!("{e}"));
    assert_close(m.mount_yaw_final_error_deg.unwrap_or(f64::NAN), -0.5, 1e-9);
    // AND the final estimate itself, with the σ of the same sample
    assert_close(m.mount_yaw_deg.unwrap_or(f64::NAN), 3.5, 1e-9);
    assert_close(m.mount_yaw_sigma_deg.unwrap_or(f64::NAN), 0.35, 1e-9);
    // without a true mount yaw the error is null, the estimate is still reported
    let m = consistency_metrics(&est, &extra, &truth, &ConsistencyOptions::default())
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(m.mount_yaw_final_error_deg, None);
    assert_close(m.mount_yaw_deg.unwrap_or(f64::NAN), 3.5, 1e-9);
    // without the estimate all three are null
    let m = consistency_metrics(&est, &[], &truth, &opts).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        (
            m.mount_yaw_final_error_deg,
            m.mount_yaw_deg,
            m.mount_yaw_sigma_deg
        ),
        (None, None, None)
    );
}

#[test]
fn fault_window_is_read_from_meta_json() {
    let meta: serde_json::Value =
        serde_json::json!({"fault": {"kind": "shock", "start_s": 20.0, "end_s": 20.5}});
    assert_eq!(
        FaultWindow::from_meta(&meta),
        Some(FaultWindow {
            start_s: 20.0,
            end_s: 20.5
        })
    );
    assert_eq!(
        FaultWindow::from_meta(&serde_json::json!({"fault": null})),
        None
    );
    assert_eq!(FaultWindow::from_meta(&serde_json::json!({})), None);
}

/// GIVEN a recording with invalid and masked truth rows, a fault window, a yaw missing at
/// the start and varying sigmas, WHEN it is scored in one call (the truth geometry shared),
/// THEN the accuracy metrics, their series and the consistency metrics equal those of the
/// separate calls, for an FRD-like frame and for another.
#[test]
fn one_call_scoring_equals_the_separate_calls() {
    let n = 400;
    let truth: Vec<TruthRef> = (0..n)
        .map(|k| {
            let t = k as f64 * 0.01;
            let mut r = truth_deg(t, 30.0 * (t * 0.7).sin(), 80.0 * (t * 0.3).cos(), 170.0 * t);
            if k % 37 == 0 {
                r.q_wxyz = None;
            }
            r.movement = Some(k % 11 != 0);
            r
        })
        .collect();
    let est: Vec<_> = (0..n)
        .map(|k| {
            let t = k as f64 * 0.01 + 2e-4;
            let yaw = if k < 50 { f64::NAN } else { 170.0 * t + 3.0 };
            est_deg(
                t,
                30.0 * (t * 0.7).sin() + 0.5,
                80.0 * (t * 0.3).cos() - 0.3,
                yaw,
            )
        })
        .collect();
    let extra: Vec<_> = (0..n)
        .map(|k| sigma_deg(0.2 + 0.01 * k as f64, 0.5, 1.0 + 0.1 * (k % 7) as f64))
        .collect();
    for frd_like in [true, false] {
        let opts = RecordingOptions {
            frd_like,
            heading_absolute: true,
            ..RecordingOptions::default()
        };
        let copts = ConsistencyOptions {
            frd_like,
            heading_absolute: true,
            fault: Some(FaultWindow {
                start_s: 1.0,
                end_s: 1.5,
            }),
            ..ConsistencyOptions::default()
        };
        let (m, series, c) = score_recording(&est, &extra, &truth, &opts, &copts, true)
            .unwrap_or_else(|e| panic!("{e}"));
        let (m2, series2) =
            recording_evaluation(&est, &truth, &opts).unwrap_or_else(|e| panic!("{e}"));
        let c2 =
            consistency_metrics(&est, &extra, &truth, &copts).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(format!("{m:?}"), format!("{m2:?}"));
        assert_eq!(format!("{series:?}"), format!("{:?}", Some(series2)));
        assert_eq!(format!("{c:?}"), format!("{c2:?}"));
        let (m3, none, _) = score_recording(&est, &extra, &truth, &opts, &copts, false)
            .unwrap_or_else(|e| panic!("{e}"));
        assert!(none.is_none());
        let m4 = recording_metrics(&est, &truth, &opts).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(format!("{m3:?}"), format!("{m4:?}"));
        assert!(c.nees_heading.is_some() && m.heading_deg.is_some());
        // the overconfidence after the fault takes the true pitch in either frame
        assert!(c.overconfidence.is_some_and(f64::is_finite), "{frd_like}");
        assert_eq!(c.nees_roll.is_some(), frd_like);
    }
}

/// The attitude error rotation keeps its axis through a half turn: a heading exactly 180°
/// off is 180° about the vertical (not 0), a roll exactly 180° off has no vertical part, and
/// the angle stays continuous next to the half turn.
#[test]
fn the_error_rotation_keeps_its_axis_at_a_half_turn() {
    use cascade_ahrs_eval::geometry::{matrix_from_euler_zyx, rotation_error};
    let deg = f64::to_radians;
    let norm = |v: [f64; 3]| {
        (v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
            .sqrt()
            .to_degrees()
    };
    let level = matrix_from_euler_zyx(0.0, 0.0, deg(30.0));
    // (roll, pitch, yaw of the estimate; down component; whole angle), degrees
    for (roll, pitch, yaw, down, angle) in [
        (0.0, 0.0, 210.0, 180.0, 180.0),
        (0.0, 0.0, 209.999_999, 179.999_999, 179.999_999),
        (0.0, 0.0, 30.0 - 179.5, 179.5, 179.5),
        (180.0, 0.0, 30.0, 0.0, 180.0),
    ] {
        let est = matrix_from_euler_zyx(deg(roll), deg(pitch), deg(yaw));
        let r = rotation_error(&est, &level);
        assert!(
            (r[2].to_degrees().abs() - down).abs() < 1e-6,
            "{roll} {pitch} {yaw}: {r:?}"
        );
        assert!(
            (norm(r) - angle).abs() < 1e-6,
            "{roll} {pitch} {yaw}: {r:?}"
        );
    }
}
