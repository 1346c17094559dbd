mod common;
use cascade_ahrs_eval::geometry::{angle_between, down_in_sensor_from_roll_pitch};
use cascade_ahrs_eval::{recording_metrics, wrap_pi, EstSample, RecordingOptions, Stats, TruthRef};
use proptest::prelude::*;

proptest! {
    #[test]
    fn rmse_at_least_abs_mean(xs in prop::collection::vec(-1e6f64..1e6, 1..200)) {
        let s = Stats::from_iter(xs.iter().copied());
        prop_assert!(s.rmse >= s.mean.abs());
        prop_assert!(s.max_abs >= s.rmse * (1.0 - 1e-12));
        prop_assert!(s.std >= 0.0);
    }

    #[test]
    fn constant_values_rmse_equals_abs_mean(x in -1e3f64..1e3, n in 1usize..100) {
        let s = Stats::from_iter(std::iter::repeat(x).take(n));
        prop_assert!(s.rmse >= s.mean.abs());
        prop_assert!((s.rmse - x.abs()).abs() <= 1e-9 * x.abs().max(1.0));
    }

    #[test]
    fn wrap_in_range(a in -1e4f64..1e4) {
        let w = wrap_pi(a);
        prop_assert!(w > -std::f64::consts::PI && w <= std::f64::consts::PI);
        // Same direction as the input.
        prop_assert!((w.sin() - a.sin()).abs() < 1e-9 && (w.cos() - a.cos()).abs() < 1e-9);
    }

    #[test]
    fn inclination_in_0_180(
        r in -3.2f64..3.2, p in -1.6f64..1.6, y in -3.2f64..3.2,
        er in -3.2f64..3.2, ep in -1.6f64..1.6,
        g in prop::option::of(prop::array::uniform3(-1.0f64..1.0)),
    ) {
        let truth = [TruthRef::from_quat(0.0, common::quat_from_euler(r, p, y))];
        let mut e = EstSample::new(0.0, er, ep, f64::NAN);
        e.grav_sensor = g.filter(|v| v.iter().map(|c| c * c).sum::<f64>() > 1e-6);
        let m = recording_metrics(&[e], &truth, &RecordingOptions::default());
        prop_assert!(m.is_ok());
        if let Ok(m) = m {
            let inc = m.inclination_deg;
            prop_assert!(inc.is_some());
            if let Some(s) = inc {
                prop_assert!(s.mean >= 0.0 && s.mean <= 180.0, "{s:?}");
                prop_assert!(s.rmse >= s.mean.abs());
            }
        }
        let a = angle_between(down_in_sensor_from_roll_pitch(r, p), down_in_sensor_from_roll_pitch(er, ep));
        prop_assert!((0.0..=std::f64::consts::PI).contains(&a));
    }
}
