//! Soak (issue 11): 24 h at 200 Hz (17.3 M samples) of a seeded vehicle drive with parking,
//! turns, braking and GNSS outages (`soak_motion`), through the library in f64 and f32.
//! Checks: nothing non-finite at any sample, the full invariants every 10 000 samples, the
//! last hour's errors no worse than the first hour's, and the heading bounded while GNSS is
//! available and the vehicle moves.
//!
//! ```sh
//! cargo test --release -p cascade-ahrs --test soak -- --ignored --nocapture
//! SOAK_HOURS=1 cargo test --release -p cascade-ahrs --test soak -- --ignored --nocapture
//! ```

#[path = "../../../fuzz/harness/estimator.rs"]
mod harness;
mod soak_motion;

use cascade_ahrs::{Estimator, Params, Real};
use soak_motion::Drive;
use std::f64::consts::PI;

fn wrap(a: f64) -> f64 {
    (a + PI).rem_euclid(2.0 * PI) - PI
}

#[derive(Clone, Copy, Debug, Default)]
struct Hour {
    n: u64,
    tilt_sq: f64,
    heading_sq: f64,
    heading_n: u64,
    heading_max: f64,
}

impl Hour {
    fn tilt_rms_deg(&self) -> f64 {
        (self.tilt_sq / self.n.max(1) as f64).sqrt().to_degrees()
    }
    fn heading_rms_deg(&self) -> f64 {
        (self.heading_sq / self.heading_n.max(1) as f64)
            .sqrt()
            .to_degrees()
    }
}

fn soak<T: Real>(hours: f64, seed: u64) -> Vec<Hour> {
    let rate = 200.0;
    let mut drive = Drive::new(seed, rate);
    let mut est = Estimator::<T>::new(Params::default(), 1.0 / rate).expect("default parameters");
    let tol = harness::tolerance::<T>();
    let n = (hours * 3600.0 * rate).round() as u64;
    let per_hour = (3600.0 * rate) as u64;
    let mut out = vec![Hour::default(); (n.div_ceil(per_hour)) as usize];
    let mut gnss_given = 0u64;
    let mut since_gnss_s = f64::INFINITY;
    for k in 0..n {
        let s = drive.next_sample();
        est.update_imu(s.t_s, s.gyr.map(T::from_f64), s.acc.map(T::from_f64));
        if let Some(v) = s.gnss {
            est.update_gnss(s.t_s, v.map(T::from_f64));
            gnss_given += 1;
            since_gnss_s = 0.0;
        } else {
            since_gnss_s += drive.dt;
        }
        let (r, p, y) = (
            est.roll_rad().to_f64(),
            est.pitch_rad().to_f64(),
            est.yaw_rad().to_f64(),
        );
        assert!(
            r.is_finite() && p.is_finite() && y.is_finite(),
            "non-finite at sample {k}"
        );
        if k % 10_000 == 0 {
            if let Err(m) = harness::check_outputs(&est, tol, true) {
                panic!("sample {k} (t = {} s): {m}", s.t_s);
            }
        }
        let h = &mut out[(k / per_hour) as usize];
        // inclination error: angle between the true and estimated down vectors
        let d = est.down_sensor().map(|v| v.to_f64());
        let (sr, cr, sp, cp) = (s.roll.sin(), s.roll.cos(), s.pitch.sin(), s.pitch.cos());
        let truth = [-sp, sr * cp, cr * cp];
        let dot = (d[0] * truth[0] + d[1] * truth[1] + d[2] * truth[2]).clamp(-1.0, 1.0);
        let tilt = dot.acos();
        h.n += 1;
        h.tilt_sq += tilt * tilt;
        // heading: scored while GNSS came within the last second and the vehicle moves
        if since_gnss_s < 1.0 && s.speed > 3.0 && k > per_hour / 6 {
            let e = wrap(y - s.yaw).abs();
            h.heading_sq += e * e;
            h.heading_n += 1;
            h.heading_max = h.heading_max.max(e);
        }
    }
    let c = est.counters();
    assert_eq!(c.imu_used + c.skipped(), n, "counters: {c:?}");
    assert_eq!(c.gnss_used + c.gnss_rejected, gnss_given, "counters: {c:?}");
    out
}

fn report_and_check(name: &str, hours: &[Hour]) {
    for (i, h) in hours.iter().enumerate() {
        println!(
            "{name} hour {i:2}: inclination RMS {:.3}°, heading RMS {:.3}° (max {:.2}°, {} samples with GNSS)",
            h.tilt_rms_deg(),
            h.heading_rms_deg(),
            h.heading_max.to_degrees(),
            h.heading_n
        );
    }
    let (first, last) = (hours[0], hours[hours.len() - 1]);
    // "no worse": within 50 % plus 0.05° (each hour drives differently)
    assert!(
        last.tilt_rms_deg() <= 1.5 * first.tilt_rms_deg() + 0.05,
        "{name}: inclination RMS first hour {:.3}°, last {:.3}°",
        first.tilt_rms_deg(),
        last.tilt_rms_deg()
    );
    assert!(
        last.heading_rms_deg() <= 1.5 * first.heading_rms_deg() + 0.1,
        "{name}: heading RMS first hour {:.3}°, last {:.3}°",
        first.heading_rms_deg(),
        last.heading_rms_deg()
    );
    for (i, h) in hours.iter().enumerate() {
        assert!(
            h.heading_max.to_degrees() < 10.0,
            "{name}: hour {i}: heading error {:.2}° with GNSS",
            h.heading_max.to_degrees()
        );
    }
}

fn hours() -> f64 {
    std::env::var("SOAK_HOURS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(24.0)
}

#[test]
#[ignore = "24 h of data (about 2 min per precision); run with --ignored"]
fn soak_24h_200hz_f64() {
    let t0 = std::time::Instant::now();
    let h = soak::<f64>(hours(), 11);
    println!("f64: {:.1} s", t0.elapsed().as_secs_f64());
    report_and_check("f64", &h);
}

#[test]
#[ignore = "24 h of data (about 2 min per precision); run with --ignored"]
fn soak_24h_200hz_f32() {
    let t0 = std::time::Instant::now();
    let h = soak::<f32>(hours(), 11);
    println!("f32: {:.1} s", t0.elapsed().as_secs_f64());
    report_and_check("f32", &h);
}

/// A short slice of the same drive in the normal run (keeps the soak code compiling and
/// honest).
#[test]
fn soak_drive_ten_minutes_holds() {
    let h = soak::<f64>(1.0 / 6.0, 3);
    assert!(h[0].tilt_rms_deg() < 2.0, "{:?}", h[0]);
}

/// Attitude of the f32 estimator after `minutes` of the drive with every stamp (IMU and GNSS)
/// moved by `offset_s`; `stamp` is applied to each moved stamp before it is given.
fn f32_drive_at(offset_s: f64, minutes: f64, stamp: impl Fn(f64) -> f64) -> ([f64; 3], u64) {
    let rate = 200.0;
    let mut drive = Drive::new(5, rate);
    let mut est = Estimator::<f32>::new(Params::default(), 1.0 / rate).expect("default parameters");
    for _ in 0..(minutes * 60.0 * rate) as u64 {
        let s = drive.next_sample();
        let t = stamp(s.t_s + offset_s);
        est.update_imu(t, s.gyr.map(|v| v as f32), s.acc.map(|v| v as f32));
        if let Some(v) = s.gnss {
            est.update_gnss(t, v.map(|v| v as f32));
        }
    }
    let att = [est.roll_rad(), est.pitch_rad(), est.yaw_rad()].map(|a| f64::from(a).to_degrees());
    (att, est.counters().skipped())
}

/// GIVEN the f32 estimator, whose time stamps are f64 seconds (docs/conventions.md: the step is
/// differenced in f64 and only then narrowed), WHEN the same 5 minutes of driving are stamped
/// 24 h and 30 days later, THEN both runs skip nothing and end on the same attitude (within
/// 1e-5°): no precision is lost with the hours. Against the run stamped from 0 they differ by
/// up to 0.01°, not more: the simulated fixes come exactly every 0.2 s, so the first half of a
/// GNSS mean window (15 s, `t − fix0 ≥ half`) ends on a tie that the last bit of the stamps'
/// difference decides; from about 1,000 s on it rounds the other way and the half ends one
/// fix (0.2 s) earlier, which moves the pitch by 0.004° at once (seed 5, t = 67.8 s).
/// Control: the same stamps narrowed to f32 (an ulp of 7.8 ms at 24 h, more than the 5 ms
/// step) skip samples.
#[test]
fn f32_estimator_keeps_its_time_precision_after_a_day_and_a_month() {
    let close =
        |a: &[f64; 3], b: &[f64; 3], tol: f64| a.iter().zip(b).all(|(x, y)| (x - y).abs() < tol);
    let (at_zero, skipped) = f32_drive_at(0.0, 5.0, |t| t);
    assert_eq!(skipped, 0);
    let (day, skipped_day) = f32_drive_at(86_400.0, 5.0, |t| t);
    let (month, skipped_month) = f32_drive_at(30.0 * 86_400.0, 5.0, |t| t);
    assert_eq!((skipped_day, skipped_month), (0, 0));
    assert!(close(&day, &month, 1e-5), "{day:?} against {month:?}");
    assert!(close(&at_zero, &day, 1e-2), "{at_zero:?} against {day:?}");
    let (_, skipped) = f32_drive_at(86_400.0, 5.0, |t| f64::from(t as f32));
    assert!(
        skipped > 1000,
        "f32 stamps went unnoticed ({skipped} samples skipped)"
    );
}
