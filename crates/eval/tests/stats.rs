mod common;

use cascade_ahrs_eval::stats::{
    circular_mean, linear_fit, unwrap_in_place, wrap_180_deg, StatsAccumulator,
};
use cascade_ahrs_eval::{angle_diff, wrap_pi, Stats};
use common::assert_close;
use std::f64::consts::PI;

#[test]
fn stats_on_known_numbers() {
    let s = Stats::from_iter([1.0, 2.0, 3.0, 4.0]);
    assert_eq!(s.n, 4);
    assert_close(s.mean, 2.5, 1e-12);
    // RMSE = sqrt((1 + 4 + 9 + 16) / 4) = sqrt(7.5)
    assert_close(s.rmse, 7.5f64.sqrt(), 1e-12);
    assert_close(s.max_abs, 4.0, 0.0);
    // population std = sqrt(1.25)
    assert_close(s.std, 1.25f64.sqrt(), 1e-12);
    assert_close(s.rmse * s.rmse, s.mean * s.mean + s.std * s.std, 1e-12);

    let s: Stats = [-3.0, 1.0].into_iter().collect();
    assert_close(s.mean, -1.0, 1e-12);
    assert_close(s.max_abs, 3.0, 0.0);
    assert_close(s.rmse, 5.0f64.sqrt(), 1e-12);
    assert_close(s.std, 2.0, 1e-12);
}

#[test]
fn stats_online_equals_batch_and_scaling() {
    let xs: Vec<f64> = (0..1000)
        .map(|i| ((i as f64) * 0.37).sin() * 3.0 + 1.0)
        .collect();
    let mut acc = StatsAccumulator::new();
    for &x in &xs {
        acc.push(x);
    }
    let s = acc.stats();
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let rmse = (xs.iter().map(|x| x * x).sum::<f64>() / n).sqrt();
    assert_close(s.mean, mean, 1e-12);
    assert_close(s.rmse, rmse, 1e-12);
    let d = s.scaled(-2.0);
    assert_close(d.mean, -2.0 * mean, 1e-12);
    assert_close(d.rmse, 2.0 * rmse, 1e-12);
}

#[test]
fn stats_empty_and_nan() {
    let e = Stats::from_iter(std::iter::empty());
    assert_eq!(e.n, 0);
    assert!(e.mean.is_nan() && e.rmse.is_nan());
    assert!(e.non_empty().is_none());
    let s = Stats::from_iter([1.0, f64::NAN]);
    assert_eq!(s.n, 2);
    assert!(s.rmse.is_nan());
    // NaN serializes as null and deserializes back to NaN.
    let json = serde_json::to_string(&s).expect("serialize");
    assert!(json.contains("\"rmse\":null"), "{json}");
    let back: Stats = serde_json::from_str(&json).expect("deserialize");
    assert!(back.rmse.is_nan());
    assert_eq!(back.n, 2);
}

#[test]
fn wrap_and_diff() {
    assert_close(wrap_pi(PI), PI, 0.0);
    assert_close(wrap_pi(-PI), PI, 0.0);
    assert_close(wrap_pi(3.0 * PI), PI, 1e-12);
    assert_close(wrap_pi(0.1 + 4.0 * PI), 0.1, 1e-12);
    assert_close(wrap_pi(-0.1 - 2.0 * PI), -0.1, 1e-12);
    assert!(wrap_pi(f64::NAN).is_nan());
    assert_close(
        angle_diff(179f64.to_radians(), (-179f64).to_radians()).to_degrees(),
        -2.0,
        1e-9,
    );
    assert_close(
        angle_diff((-179f64).to_radians(), 179f64.to_radians()).to_degrees(),
        2.0,
        1e-9,
    );
    assert_close(wrap_180_deg(-180.0), 180.0, 0.0);
    assert_close(wrap_180_deg(540.0), 180.0, 0.0);
    assert_close(wrap_180_deg(-190.0), 170.0, 1e-12);
}

#[test]
fn circular_mean_unwrap_and_fit() {
    let m = circular_mean([179f64.to_radians(), (-179f64).to_radians()]).expect("mean");
    assert_close(m.abs().to_degrees(), 180.0, 1e-9);
    assert!(circular_mean(std::iter::empty()).is_none());
    assert!(circular_mean([0.0, PI]).is_none());

    let mut a: Vec<f64> = (0..20).map(|i| wrap_pi(i as f64 * 0.5)).collect();
    a[5] = f64::NAN;
    unwrap_in_place(&mut a);
    for (i, v) in a.iter().enumerate() {
        if i == 5 {
            assert!(v.is_nan());
        } else {
            assert_close(*v, i as f64 * 0.5, 1e-12);
        }
    }

    let x = [0.0, 1.0, 2.0, 3.0, f64::NAN];
    let y = [1.0, 3.0, 5.0, 7.0, 100.0];
    let (slope, icpt) = linear_fit(&x, &y).expect("fit");
    assert_close(slope, 2.0, 1e-12);
    assert_close(icpt, 1.0, 1e-12);
    assert!(linear_fit(&[1.0, 1.0], &[0.0, 2.0]).is_none());
    assert!(linear_fit(&[1.0], &[0.0]).is_none());
}
