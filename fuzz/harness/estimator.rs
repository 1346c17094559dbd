//! Shared by the `estimator_f32`/`estimator_f64` fuzz targets and by the core's
//! `tests/invariants.rs` (included there with `#[path]`): turn arbitrary bytes into
//! valid parameters and a stream of IMU/GNSS samples, run the estimator, and check its
//! invariants after every call. Depends on `cascade_ahrs` only.
//!
//! Byte layout (every read past the end gives 0, so any input is valid):
//! * byte 0: bit 0 picks the base parameter set (recommended/paper), the others the
//!   nominal sample period;
//! * then one byte per `f64` parameter (keep, scale by 10^±4, a special value, or —
//!   with one more byte — any magnitude from the subnormals to `f64::MAX`), one per
//!   enum/bool/count parameter; the parameters added later follow in an extension block
//!   read only when bit 7 of the second switch byte is set (see `extension`);
//! * then records: a tag byte (IMU or GNSS, time step and value scales), then the
//!   values as little-endian `i16`s.

#![allow(dead_code)]

use cascade_ahrs::{
    AccelLowpass, BiasNoiseModel, BiasUpdate, DetectorThreshold, Estimator, Flags,
    GyroInterpolation, KaRule, Params, Platform, Real, TiltPropagation, WindowPropagation,
    YawRateSource,
};

/// Reads bytes, giving zeros past the end.
#[derive(Debug)]
pub struct Bytes<'a> {
    data: &'a [u8],
    pos: usize,
}

impl<'a> Bytes<'a> {
    /// A reader over `data`.
    pub fn new(data: &'a [u8]) -> Self {
        Bytes { data, pos: 0 }
    }
    /// Whether every byte has been read.
    pub fn is_empty(&self) -> bool {
        self.pos >= self.data.len()
    }
    /// The next byte (0 past the end).
    pub fn u8(&mut self) -> u8 {
        let b = self.data.get(self.pos).copied().unwrap_or(0);
        self.pos += 1;
        b
    }
    /// The next little-endian `i16`.
    pub fn i16(&mut self) -> i16 {
        i16::from_le_bytes([self.u8(), self.u8()])
    }
}

/// A value over the whole `f64` range from a byte: log-uniform from 1e-308 to 1e308 in
/// 255 steps, 0 giving the smallest subnormal and 255 `f64::MAX`.
fn any_magnitude(e: u8) -> f64 {
    match e {
        0 => 5e-324,
        255 => f64::MAX,
        _ => 10f64.powf(f64::from(e) * (616.0 / 255.0) - 308.0),
    }
}

/// A perturbed value of a positive `f64` parameter `v`. Every magnitude can be drawn (the
/// parameters `Params::validate` rejects are then skipped by the caller): nothing here
/// steers around values that would break the estimator.
fn perturb(v: f64, b: u8, bytes: &mut Bytes<'_>) -> f64 {
    match b >> 6 {
        0 | 1 => v,
        2 => v * 10f64.powf((f64::from(b & 63) - 32.0) / 8.0),
        // any magnitude, from the next byte (with a mantissa from the low bits)
        3 if b & 0x30 != 0 => any_magnitude(bytes.u8()) * (1.0 + f64::from(b & 15) / 16.0),
        _ => match b & 15 {
            0 => 0.0,
            1 => f64::INFINITY,
            2 => -v,
            3 => 1e-12,
            4 => 1e3,
            5 => f64::NAN,
            6 => v * 1.5,
            7 => v / 1.5,
            8 => 1e-9,
            9 => 1.0,
            10 => v * 100.0,
            11 => v / 100.0,
            12 => 0.5,
            13 => 2.0,
            14 => f64::EPSILON,
            _ => -0.0,
        },
    }
}

/// The number of `f64` parameters [`params_from`] reads first, one byte each (two for
/// an any-magnitude value).
pub const F64_PARAMS: usize = 36;

/// Parameters from the bytes: the base set with each field kept or perturbed. May be
/// invalid; the caller keeps only those `Params::validate` accepts.
pub fn params_from(bytes: &mut Bytes<'_>, paper: bool) -> Params {
    let mut p = if paper {
        Params::paper()
    } else {
        Params::default()
    };
    macro_rules! f64_fields {
        ($($f:ident),* $(,)?) => { $( { let b = bytes.u8(); p.$f = perturb(p.$f, b, bytes); } )* };
    }
    f64_fields!(
        gravity_m_s2,
        gyro_noise_density_rad_s_sqrt_hz,
        accel_noise_density_m_s2_sqrt_hz,
        tilt_init_var,
        ka0,
        adaptive_noise_max_m2_s4,
        adaptive_noise_raw_weight,
        gyro_scale_uncertainty,
        accel_lowpass_s,
        tilt_bias_horizon_s,
        tilt_accel_inflation_m2_s4,
        detector_window_s,
        detector_hold_s,
        bias_correlation_time_s,
        bias_random_walk_rad_s_sqrt_s,
        bias_init_sigma_rad_s,
        bias_window_s,
        bias_window_max_rotation_rad,
        bias_noise_floor_m_s2,
        bias_innovation_gate,
        bias_limit_rad_s,
        bias_accel_inflation_m2_s4,
        rest_gyro_threshold_rad_s,
        rest_accel_threshold_m_s2,
        rest_min_s,
        rest_noise_floor_rad_s,
        gnss_velocity_noise_m_s,
        gnss_min_speed_m_s,
        yaw_rate_threshold_rad_s,
        gnss_deweight_factor,
        heading_bias_init_sigma_rad_s,
        heading_bias_random_walk_rad_s_sqrt_s,
        gyro_range_dps,
        accel_range_g,
        accel_bias_sigma_m_s2,
        max_gap_s,
    );
    // Booleans: one byte, bit k flips the k-th (8 per byte).
    let flips = [bytes.u8(), bytes.u8()];
    let flip = |k: usize| flips[k / 8] & (1 << (k % 8)) != 0;
    macro_rules! bool_fields {
        ($($k:literal => $f:ident),* $(,)?) => { $( if flip($k) { p.$f = !p.$f; } )* };
    }
    bool_fields!(
        0 => adaptive_noise_literal_sign,
        1 => normalize_tilt,
        2 => tilt_bias_uncertainty,
        3 => adaptive_noise_from_raw,
        4 => adaptive_noise_from_motion,
        5 => accel_lowpass_with_gnss,
        6 => bias_subtract_accel_estimate,
        7 => rest_detection,
        8 => gnss_accel_compensation,
        9 => gnss_accel_turn_rate,
        10 => heading_bias_state,
        11 => rest_tilt_trust,
    );
    let e = bytes.u8();
    if e & 1 != 0 {
        p.ka_rule = if e & 2 != 0 {
            KaRule::TwoLevel
        } else {
            KaRule::ResetDecay
        };
    }
    if e & 4 != 0 {
        p.tilt_propagation = if e & 8 != 0 {
            TiltPropagation::Exact
        } else {
            TiltPropagation::FirstOrder
        };
    }
    if e & 16 != 0 {
        p.gyro_interpolation = match (e >> 5) & 3 {
            0 => GyroInterpolation::Previous,
            1 => GyroInterpolation::Midpoint,
            2 => GyroInterpolation::Coning,
            _ => GyroInterpolation::Current,
        };
    }
    if e & 128 != 0 {
        p.accel_lowpass_filter = match p.accel_lowpass_filter {
            AccelLowpass::FirstOrder => AccelLowpass::Butterworth,
            AccelLowpass::Butterworth => AccelLowpass::FirstOrder,
        };
    }
    let e = bytes.u8();
    if e & 1 != 0 {
        p.bias_window_propagation = match p.bias_window_propagation {
            WindowPropagation::Exact => WindowPropagation::FirstOrder,
            WindowPropagation::FirstOrder => WindowPropagation::Exact,
        };
    }
    if e & 2 != 0 {
        p.bias_update = match p.bias_update {
            BiasUpdate::PerWindow => BiasUpdate::PerSample,
            BiasUpdate::PerSample => BiasUpdate::PerWindow,
        };
    }
    if e & 4 != 0 {
        p.bias_noise_model = match p.bias_noise_model {
            BiasNoiseModel::Paper => BiasNoiseModel::Propagated,
            BiasNoiseModel::Propagated => BiasNoiseModel::Paper,
        };
    }
    if e & 8 != 0 {
        p.yaw_rate_source = match p.yaw_rate_source {
            YawRateSource::EulerRate => YawRateSource::BodyZ,
            YawRateSource::BodyZ => YawRateSource::EulerRate,
        };
    }
    if e & 16 != 0 {
        let b = bytes.u8();
        let v = perturb(0.1, b, bytes);
        p.detector_threshold = if e & 32 != 0 {
            DetectorThreshold::Fixed { threshold_m_s2: v }
        } else {
            DetectorThreshold::Auto { margin_m_s2: v }
        };
    }
    if e & 64 != 0 {
        p.innovation_average_samples = usize::from(bytes.u8() % 20);
    }
    if e & 128 != 0 {
        extension(bytes, &mut p);
    }
    p
}

/// The parameters added after the first layout (issues 10, 12, 16), read only when bit 7
/// of the second switch byte is set, so that the committed inputs (which left that bit
/// clear) keep their meaning: one byte of switches (bits 0–5 flip a boolean, bits 6–7
/// pick the platform: keep, marine, air, ground), then one byte per `f64` parameter as
/// above, one for `heading_init_fixes` and one more byte of switches.
fn extension(bytes: &mut Bytes<'_>, p: &mut Params) {
    let b = bytes.u8();
    let flip = |k: u8| b & (1 << k) != 0;
    macro_rules! flips {
        ($($k:literal => $f:ident),* $(,)?) => { $( if flip($k) { p.$f = !p.$f; } )* };
    }
    flips!(
        0 => tilt_gnss_window,
        1 => adaptive_noise_gnss_floor,
        2 => adaptive_noise_gnss_cap,
        3 => tilt_bias_drift,
        4 => heading_rest_gate,
        5 => accel_match,
    );
    p.platform = match b >> 6 {
        0 => p.platform,
        1 => Platform::Marine,
        2 => Platform::Air,
        _ => Platform::Ground,
    };
    macro_rules! f64_fields {
        ($($f:ident),* $(,)?) => { $( { let b = bytes.u8(); p.$f = perturb(p.$f, b, bytes); } )* };
    }
    f64_fields!(
        accel_vibration_lowpass_s,
        bias_motion_window_s,
        bias_gnss_window_s,
        gnss_latency_s,
        accel_match_interval_s,
        accel_match_min_m_s2,
        accel_match_noise_m_s2,
        mount_yaw_deg,
        mount_yaw_sigma_deg,
    );
    p.heading_init_fixes = usize::from(bytes.u8() % 20);
    // added later still: one more byte of switches (bits 0–5)
    let b = bytes.u8();
    if b & 1 != 0 {
        p.heading_bias_consider = !p.heading_bias_consider;
    }
    if b & 2 != 0 {
        p.course_adaptive_noise = !p.course_adaptive_noise;
    }
    if b & 4 != 0 {
        p.tilt_accel_match = !p.tilt_accel_match;
    }
    if b & 8 != 0 {
        p.tilt_sigma_monitor = !p.tilt_sigma_monitor;
    }
    if b & 16 != 0 {
        p.motion_alignment = !p.motion_alignment;
    }
    if b & 32 != 0 {
        p.heading_attitude_propagation = !p.heading_attitude_propagation;
    }
}

/// A sample value: `raw` scaled by one of eight scales, or a special value.
fn value(raw: i16, scale: u8) -> f64 {
    const SCALES: [f64; 7] = [1e-4, 1e-2, 1.0, 10.0, 1e3, 1e6, 1e15];
    match SCALES.get(usize::from(scale)) {
        Some(s) => f64::from(raw) / 32768.0 * s,
        None => match raw & 15 {
            0 => f64::NAN,
            1 => f64::INFINITY,
            2 => f64::NEG_INFINITY,
            3 => f64::MAX,
            4 => f64::MIN_POSITIVE,
            5 => 5e-324,
            6 => 0.0,
            7 => -0.0,
            8 => 3.0e38,
            9 => 1e-40,
            10 => -f64::MAX,
            _ => f64::from(raw >> 4),
        },
    }
}

/// Tolerances of the invariants for a precision.
#[derive(Clone, Copy, Debug)]
pub struct Tolerance {
    /// Allowed `| |x| − 1 |` of the down vector and quaternion.
    pub unit: f64,
    /// Allowed asymmetry of a covariance, relative to its largest diagonal entry.
    pub symmetry: f64,
}

/// The tolerances for `T` (by its machine epsilon).
pub fn tolerance<T: Real>() -> Tolerance {
    if T::EPSILON.to_f64() > 1e-10 {
        Tolerance {
            unit: 1e-3,
            symmetry: 1e-3,
        }
    } else {
        Tolerance {
            unit: 1e-9,
            symmetry: 1e-9,
        }
    }
}

fn finite3<T: Real>(what: &str, v: &[T; 3]) -> Result<(), String> {
    if v.iter().all(|x| x.to_f64().is_finite()) {
        Ok(())
    } else {
        Err(format!("{what} not finite: {v:?}"))
    }
}

/// Symmetric, finite, non-negative diagonal.
pub fn check_covariance<T: Real>(
    what: &str,
    m: &[[T; 3]; 3],
    tol: Tolerance,
) -> Result<(), String> {
    let f = m.map(|r| r.map(|x| x.to_f64()));
    if !f.iter().flatten().all(|x| x.is_finite()) {
        return Err(format!("{what} not finite: {f:?}"));
    }
    let dmax = (0..3).map(|i| f[i][i].abs()).fold(0.0, f64::max);
    for i in 0..3 {
        if f[i][i] < 0.0 {
            return Err(format!("{what}: negative diagonal {i}: {f:?}"));
        }
        for j in 0..i {
            if (f[i][j] - f[j][i]).abs() > tol.symmetry * dmax + 1e-300 {
                return Err(format!("{what}: not symmetric at ({i},{j}): {f:?}"));
            }
        }
    }
    Ok(())
}

/// No NaN anywhere in the estimator's state (every filter, window and buffer).
#[allow(clippy::eq_op)] // `st != st`: a NaN anywhere in the state
pub fn check_state<T: Real>(est: &Estimator<T>) -> Result<(), String> {
    let st = est.state();
    if st != st {
        let text = std::format!("{st:?}");
        let at = text.find("NaN").unwrap_or(0).saturating_sub(150);
        return Err(std::format!(
            "NaN in the state: …{}",
            text.get(at..).unwrap_or("")
        ));
    }
    Ok(())
}

/// Every invariant of the estimator: [`check_state`] and [`check_readouts`].
pub fn check_outputs<T: Real>(
    est: &Estimator<T>,
    tol: Tolerance,
    bounded: bool,
) -> Result<(), String> {
    check_state(est)?;
    check_readouts(est, tol, bounded)
}

/// Every invariant of the estimator's outputs.
///
/// `bounded`: every input so far was physically bounded (|value| ≤ 1e4, no subnormal),
/// so the sigmas must be positive, not merely non-negative (an absurd GNSS speed such as
/// 1e300 m/s makes the course noise `(σ_v/v_h)²` zero, and the heading variance with it).
pub fn check_readouts<T: Real>(
    est: &Estimator<T>,
    tol: Tolerance,
    bounded: bool,
) -> Result<(), String> {
    let p = est.params();
    let scalars = [
        ("roll", est.roll_rad()),
        ("pitch", est.pitch_rad()),
        ("yaw", est.yaw_rad()),
    ];
    for (name, v) in scalars {
        if !v.to_f64().is_finite() {
            return Err(format!("{name} not finite: {v:?}"));
        }
    }
    let down = est.down_sensor();
    finite3("down", &down)?;
    let n = down.iter().map(|x| x.to_f64().powi(2)).sum::<f64>().sqrt();
    if p.normalize_tilt && (n - 1.0).abs() > tol.unit {
        return Err(format!("down vector not unit: |x| = {n}, {down:?}"));
    }
    let q = est.quaternion();
    let qn = q.iter().map(|x| x.to_f64().powi(2)).sum::<f64>().sqrt();
    if !qn.is_finite() || (qn - 1.0).abs() > tol.unit {
        return Err(format!("quaternion not unit: {q:?}"));
    }
    check_covariance("tilt covariance", &est.tilt_covariance(), tol)?;
    check_covariance("gyro bias covariance", &est.gyro_bias_covariance(), tol)?;
    let ((roll, pitch), (sr, sp)) = est.roll_pitch_with_sigma_rad();
    let sy = est.yaw_sigma_rad();
    // the combined getter an output row uses gives the same numbers, bit for bit
    let bits = |v: [T; 5]| v.map(|x| x.to_f64().to_bits());
    let ((r2, p2), (sr2, sp2, sy2)) = est.roll_pitch_with_sigmas_rad();
    if bits([r2, p2, sr2, sp2, sy2]) != bits([roll, pitch, sr, sp, sy]) {
        return Err(format!(
            "roll_pitch_with_sigmas_rad {:?} differs from the single getters {:?}",
            [r2, p2, sr2, sp2, sy2],
            [roll, pitch, sr, sp, sy]
        ));
    }
    let sigmas = [("roll sigma", sr), ("pitch sigma", sp), ("yaw sigma", sy)];
    for (name, s) in sigmas {
        // Without normalisation (Paper) the down vector's length drifts and the
        // linearised sigma can collapse to 0; it must still be finite and not negative.
        let s = s.to_f64();
        // In f32 the round-off of a small covariance can make the linearised variance
        // ≤ 0, reported as σ = 0: positive is required in f64 only.
        // At pitch ±90° (down vector on the x axis) roll is undefined and its linearised
        // σ is reported as 0 (a known limit of the Jacobian, not fixed here).
        let gimbal = down[1].to_f64().powi(2) + down[2].to_f64().powi(2) < 1e-12;
        let strict = p.normalize_tilt && bounded && tol.unit < 1e-6 && !gimbal;
        let ok = if strict { s > 0.0 } else { s >= 0.0 };
        if !(s.is_finite() && ok) {
            return Err(format!("{name} not finite and positive: {s}"));
        }
    }
    let bs = est.gyro_bias_sigma_rad_s();
    finite3("gyro bias sigma", &bs)?;
    if bs.iter().any(|s| s.to_f64() < 0.0) {
        return Err(format!("negative gyro bias sigma: {bs:?}"));
    }
    let b = est.gyro_bias_rad_s();
    finite3("gyro bias", &b)?;
    finite3("external acceleration", &est.external_accel_m_s2())?;
    Ok(())
}

const TRACE: bool = false;

/// [`run`] scans the whole state for a NaN ([`check_state`]) after every this many calls
/// and at the end, and checks the outputs ([`check_readouts`]) after every call. The scan
/// compares the whole state (several kB, with its buffers) with itself; done after every
/// call it took about half of the fuzzer's time. What the stride can miss is a NaN that
/// appears in the state and is overwritten within 8 calls without reaching any output.
const STATE_CHECK_STRIDE: u64 = 8;

/// What [`run`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Summary {
    /// IMU samples given.
    pub imu: u64,
    /// GNSS fixes given.
    pub gnss: u64,
    /// IMU samples the estimator used.
    pub imu_used: u64,
}

/// Run the estimator in precision `T` on the stream decoded from `data`, checking the
/// invariants after every call. `Ok(None)`: the parameters were rejected (nothing run).
pub fn run<T: Real>(data: &[u8]) -> Result<Option<Summary>, String> {
    let mut bytes = Bytes::new(data);
    let head = bytes.u8();
    const PERIODS: [f64; 8] = [0.01, 0.005, 0.002, 0.02, 0.001, 0.05, 0.0025, 0.1];
    let dt = PERIODS[usize::from(head >> 1) & 7];
    let params = params_from(&mut bytes, head & 1 != 0);
    if params.validate(dt).is_err() {
        return Ok(None);
    }
    let Ok(mut est) = Estimator::<T>::new(params, dt) else {
        return Err("validate accepted but Estimator::new failed".into());
    };
    let tol = tolerance::<T>();
    check_outputs(&est, tol, true)?;
    let bounded = core::cell::Cell::new(true);
    let note = |v: f64| {
        if !(v.is_finite() && v.abs() <= 1e4 && (v == 0.0 || v.abs() >= 1e-30)) {
            bounded.set(false);
        }
        v
    };
    let g = params.gravity_m_s2;
    let mut t = 0.0f64;
    let mut s = Summary::default();
    while !bytes.is_empty() && s.imu + s.gnss < 5_000 {
        let tag = bytes.u8();
        // time step: mostly nominal, sometimes zero, negative, a gap or non-finite
        let dt_k = match (tag >> 1) & 7 {
            0..=3 => dt,
            4 => dt * (1.0 + f64::from(bytes.i16()) / 32768.0),
            5 => 0.0,
            6 => f64::from(bytes.i16()) / 100.0,
            _ => value(bytes.i16(), bytes.u8() & 7),
        };
        t += dt_k;
        if !t.is_finite() {
            t = 0.0;
        }
        let scale = bytes.u8();
        if tag & 1 == 0 {
            let repeat = if tag & 0x80 != 0 {
                1 + (tag >> 4 & 7) * 8
            } else {
                1
            };
            let mut gyr = [0; 3].map(|_| note(value(bytes.i16(), scale & 7)));
            let mut acc = [0; 3].map(|_| note(value(bytes.i16(), (scale >> 3) & 7)));
            if scale & 0x40 != 0 {
                acc[2] -= g; // about gravity, level
            }
            // Input limits (of the input, not of the parameters, which are drawn over
            // their whole range): the rates the estimator cannot take apart from them.
            if params.tilt_propagation == TiltPropagation::FirstOrder && !params.normalize_tilt {
                // Known limit, not fuzzed: without normalisation (Paper) the first-order
                // A = I − Δt[ω×] grows the down vector by up to √(1 + (|ω|Δt)²) a step
                // (and P1 by its square), which eq. 14 as printed does not undo: keep
                // |ω|Δt ≤ 0.09 there. (Normalised, the covariance and the carried vectors
                // are divided by that stretch: any rate.)
                let w = 0.05 / dt;
                for v in &mut gyr {
                    *v = v.clamp(-w, w);
                }
            }
            if params.gyro_range_dps == f64::INFINITY {
                // Known limit, not fuzzed: with the range check off (a finite range clamps
                // the rate), an f32 rate of ~1e14 rad/s overflows the gyro-carried
                // accelerometer low-pass to ∞ (→ NaN).
                for v in &mut gyr {
                    *v = v.clamp(-1e4, 1e4);
                }
            }
            for r in 0..repeat {
                if r > 0 {
                    t += dt;
                }
                let before = est.state();
                let c0 = *est.counters();
                let flags = est.update_imu(t, gyr.map(T::from_f64), acc.map(T::from_f64));
                if TRACE {
                    std::eprintln!("imu t={t:e} gyr={gyr:?} acc={acc:?} -> {flags:?} down={:?} cov={:?} st={:?}", est.down_sensor(), est.tilt_covariance(), est.state().tilt);
                }
                s.imu += 1;
                if flags != est.flags() {
                    return Err("returned flags differ from flags()".into());
                }
                if flags.contains(Flags::SAMPLE_SKIPPED) {
                    let mut after = est.state();
                    after.flags = before.flags;
                    after.counters = before.counters;
                    if after != before {
                        let (a, b) = (std::format!("{after:?}"), std::format!("{before:?}"));
                        let at = a.bytes().zip(b.bytes()).take_while(|(x, y)| x == y).count();
                        let at = if at == a.len() {
                            a.find("NaN").unwrap_or(at)
                        } else {
                            at
                        };
                        let from = at.saturating_sub(120);
                        return Err(std::format!(
                            "a skipped sample changed the state: before …{} after …{}",
                            b.get(from..(at + 60).min(b.len())).unwrap_or(""),
                            a.get(from..(at + 60).min(a.len())).unwrap_or(""),
                        ));
                    }
                    if est.counters().skipped() != c0.skipped() + 1 {
                        return Err("a skipped sample was not counted".into());
                    }
                }
                check_readouts(&est, tol, bounded.get())
                    .map_err(|e| format!("after IMU sample {}: {e}", s.imu))?;
                if (s.imu + s.gnss) % STATE_CHECK_STRIDE == 0 {
                    check_state(&est).map_err(|e| format!("after IMU sample {}: {e}", s.imu))?;
                }
            }
        } else {
            let v = [0; 3].map(|_| note(value(bytes.i16(), scale & 7)));
            let _o = est.update_gnss(t, v.map(T::from_f64));
            if TRACE {
                std::eprintln!("gnss t={t:e} v={v:?} -> {_o:?}");
            }
            s.gnss += 1;
            check_readouts(&est, tol, bounded.get())
                .map_err(|e| format!("after GNSS fix {}: {e}", s.gnss))?;
            if (s.imu + s.gnss) % STATE_CHECK_STRIDE == 0 {
                check_state(&est).map_err(|e| format!("after GNSS fix {}: {e}", s.gnss))?;
            }
        }
        let c = est.counters();
        if c.imu_used + c.skipped() != s.imu {
            return Err(format!(
                "counters: used {} + skipped {} != given {}",
                c.imu_used,
                c.skipped(),
                s.imu
            ));
        }
        if c.gnss_used + c.gnss_rejected != s.gnss {
            return Err(format!(
                "counters: GNSS used {} + rejected {} != given {}",
                c.gnss_used, c.gnss_rejected, s.gnss
            ));
        }
    }
    check_state(&est).map_err(|e| format!("at the end: {e}"))?;
    s.imu_used = est.counters().imu_used;
    Ok(Some(s))
}
