//! Monte Carlo consistency (issue 11): 50 seeds of S2, the vehicle, road and ship scenarios
//! (the ship also declared a vessel, `platform = "marine"`); at every sample the NEES
//! `(err/σ)²` of roll, pitch, (valid) heading and each gyro-bias axis is averaged over the
//! seeds and compared with the two-sided 95 % band of χ²(N)/N, N = 50 runs (Bar-Shalom's
//! N-run average NEES; [0.647, 1.428]). The NIS `ν²/S` of every heading measurement update
//! (GNSS course or acceleration matching) is averaged over all updates of all seeds and
//! compared with the 95 % band of χ²(M)/M for its M updates. Prints, per case and
//! quantity, the time-averaged seed-averaged NEES and the fraction of samples inside the
//! band, and the mean NIS with its band. Asserts that everything is finite and that inside
//! the band are: roll and pitch on S2, the vehicle, road and the ship declared a vessel,
//! the heading on S2 and the vehicle, and each bias axis on S2, the vehicle and road; the
//! other figures are reported. The filter is given the simulated sensor's own model
//! (`told_params`: `common::params_for` and the floors as the simulator has them), each
//! seed's sensor draws the accelerometer bias the filter is told of
//! ([`accel_bias_draw`]), and the gyro samples the mean rate over each interval, as a
//! consistency test must.
//!
//! ```sh
//! cargo test --release -p cascade-ahrs --test monte_carlo -- --ignored --nocapture
//! ```

use cascade_ahrs::{Estimator, Flags, GnssOutcome, Mode, Platform};
use cascade_ahrs_sim::{simulate, Scenario, SimConfig};
use std::f64::consts::PI;

mod common;

const SEEDS: u64 = 50;
/// χ²(50) quantiles 0.025 and 0.975, divided by 50.
const BAND: (f64, f64) = (32.357 / 50.0, 71.420 / 50.0);
/// Samples before this time are not scored (initial convergence), s.
const SKIP_S: f64 = 30.0;

fn wrap(a: f64) -> f64 {
    (a + PI).rem_euclid(2.0 * PI) - PI
}

/// Quantities whose NEES is averaged: roll, pitch, heading, gyro bias x, y, z.
const NAMES: [&str; 6] = ["roll", "pitch", "heading", "bias x", "bias y", "bias z"];

/// The 95 % band of χ²(m)/m (Wilson–Hilferty), for the mean NIS of `m` updates.
fn chi2_mean_band(m: usize) -> (f64, f64) {
    let k = m.max(1) as f64;
    let c = 2.0 / (9.0 * k);
    let q = |z: f64| (1.0 - c + z * c.sqrt()).powi(3);
    (q(-1.959_964), q(1.959_964))
}

/// The recommended parameters told the simulated sensor (`common::params_for`: noise
/// densities, g, accelerometer bias RMS and the 0.005 m/s² residual) and what the defaults'
/// floors stand for on a real sensor, as the simulator has it: the gyro bias random walk
/// of the profile (0: a constant bias, against the default 1e-5 rad/s/√s), no tremor or
/// drift under the rest measurement (`rest_noise_floor_rad_s` 0, default 0.02 °/s), and
/// the same 0.005 m/s² residual as the floor of filter 2's window noise (default 0.02 m/s²).
/// With the defaults' floors the bias σ are 3–5× too large (NEES 0.04–0.10) and carry the
/// heading σ with them through `heading_bias_consider`.
fn told_params(run: &cascade_ahrs_sim::SimRun) -> cascade_ahrs::Params {
    let mut p = common::params_for(run, Mode::Recommended);
    // the profile's accelerometer bias RMS and the σ of the seed's drawn residual, in
    // quadrature (as `common::params_for` has it for the profile alone): what the sensor's
    // specification says, not the bias this seed drew
    let fixed = run.config.profile.sensor().accel_bias_m_s2;
    p.accel_bias_sigma_m_s2 = (fixed.iter().map(|b| b * b).sum::<f64>() / 3.0
        + SIM_RESIDUAL_M_S2 * SIM_RESIDUAL_M_S2)
        .sqrt();
    p.bias_random_walk_rad_s_sqrt_s = run.config.sensor().gyro_bias_rw_rad_s_sqrt_s;
    p.rest_noise_floor_rad_s = 0.0;
    p.bias_noise_floor_m_s2 = SIM_RESIDUAL_M_S2;
    p
}

/// The σ of the residual accelerometer bias the filter is told (`common::params_for`) and
/// each seed's sensor draws ([`accel_bias_draw`]), m/s².
const SIM_RESIDUAL_M_S2: f64 = 0.005;

/// The residual accelerometer bias of one seed's sensor, N(0, SIM_RESIDUAL²) per axis
/// (splitmix64 of the seed, Box–Muller), added to the profile's own. The filter is told
/// an accelerometer bias of that σ (a consider term of roll and pitch); a consistency test
/// draws the truth from what the filter is told, so every seed's sensor has one (without
/// it the told σ has nothing to stand for, and roll and pitch came out 1.7–3.9×
/// conservative on S2 and the vehicle).
fn accel_bias_draw(seed: u64) -> [f64; 3] {
    let mut x = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0xACCE_1B1A_5000_0000;
    let mut uniform = || {
        x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = x;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        ((z >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    };
    let mut normal = || {
        let (u1, u2) = (uniform(), uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
    };
    [0; 3].map(|_| SIM_RESIDUAL_M_S2 * normal())
}

/// Per quantity: time mean of the seed-averaged NEES, fraction inside the band, samples.
type NeesRow = (f64, f64, usize);

/// Per quantity a [`NeesRow`], and `(mean NIS, updates)` of the heading updates.
fn scenario_nees(sc: Scenario, platform: Option<Platform>) -> ([NeesRow; 6], (f64, usize)) {
    // per sample: sum over seeds of NEES, and how many seeds contributed
    let mut sum: Vec<[f64; 6]> = Vec::new();
    let mut cnt: Vec<[u32; 6]> = Vec::new();
    let (mut nis_sum, mut nis_n) = (0.0, 0usize);
    for seed in 1..=SEEDS {
        // The gyro outputs the mean rate over each sample interval, as every scenario but
        // S2, S1 and the vehicle does (and a digital MEMS gyro): the samples then mean what
        // every filter here takes them for. With SCENARIO.md's instantaneous samples the
        // integrated heading leads the truth by one sample in each turn (rate × Δt, 0.09°
        // at S2's 9 °/s), a convention of the data that no σ is meant to carry.
        let mut config = SimConfig::new(sc, sc.default_profile(), seed);
        config.gyro_interval_mean = true;
        let mut sensor = config.sensor();
        let drawn = accel_bias_draw(seed);
        for (b, d) in sensor.accel_bias_m_s2.iter_mut().zip(drawn) {
            *b += d;
        }
        config.sensor_override = Some(sensor);
        let run = simulate(&config);
        if sum.is_empty() {
            sum = vec![[0.0; 6]; run.imu.len()];
            cnt = vec![[0; 6]; run.imu.len()];
        }
        // the recommended parameters told the simulated sensor's own noise model (its noise
        // densities, g, its accelerometer bias RMS and the 0.005 m/s² residual): a
        // consistency test holds the filter to the noise it is told
        let mut params = told_params(&run);
        if let Some(p) = platform {
            params.platform = p;
        }
        let mut est = Estimator::<f64>::new(params, run.dt_s).expect("sensor parameters");
        let mut gnss = run.gnss.iter().peekable();
        for (i, (imu, truth)) in run.imu.iter().zip(&run.truth).enumerate().take(sum.len()) {
            est.update_imu(imu.t_s, imu.gyr_rad_s, imu.acc_m_s2);
            while let Some(g) = gnss.next_if(|g| g.t_s <= imu.t_s) {
                let matched = est.counters().accel_match_updates;
                let out = est.update_gnss(g.t_s, g.vel_ned_m_s);
                // a course update, or an acceleration matching (the last one of the fix)
                let updated = matches!(
                    out,
                    GnssOutcome::Used {
                        initialised: false,
                        ..
                    }
                ) || est.counters().accel_match_updates > matched;
                let int = est.internals();
                if updated && imu.t_s >= SKIP_S && int.heading_innovation_var_rad2 > 0.0 {
                    let nis = int.heading_innovation_rad * int.heading_innovation_rad
                        / int.heading_innovation_var_rad2;
                    assert!(nis.is_finite(), "{sc:?} seed {seed}: NIS {nis}");
                    nis_sum += nis;
                    nis_n += 1;
                }
            }
            if imu.t_s < SKIP_S {
                continue;
            }
            let ((r, p), (sr, sp)) = est.roll_pitch_with_sigma_rad();
            let (b, sb) = (est.gyro_bias_rad_s(), est.gyro_bias_sigma_rad_s());
            let errs = [
                (wrap(r - truth.roll_rad), sr, true),
                (wrap(p - truth.pitch_rad), sp, true),
                (
                    wrap(est.yaw_rad() - truth.yaw_rad),
                    est.yaw_sigma_rad(),
                    est.flags().contains(Flags::HEADING_VALID),
                ),
                (b[0] - truth.bgyr_rad_s[0], sb[0], true),
                (b[1] - truth.bgyr_rad_s[1], sb[1], true),
                (b[2] - truth.bgyr_rad_s[2], sb[2], true),
            ];
            for (j, (e, s, ok)) in errs.into_iter().enumerate() {
                if ok && s > 0.0 && s.is_finite() {
                    let nees = (e / s) * (e / s);
                    assert!(
                        nees.is_finite(),
                        "{sc:?} seed {seed} sample {i}: NEES {nees}"
                    );
                    sum[i][j] += nees;
                    cnt[i][j] += 1;
                }
            }
        }
    }
    let mut out = [(0.0, 0.0, 0usize); 6];
    for (j, o) in out.iter_mut().enumerate() {
        let (mut total, mut inside, mut n) = (0.0, 0usize, 0usize);
        for (s, c) in sum.iter().zip(&cnt) {
            if c[j] as u64 == SEEDS {
                let m = s[j] / SEEDS as f64;
                total += m;
                n += 1;
                if (BAND.0..=BAND.1).contains(&m) {
                    inside += 1;
                }
            }
        }
        *o = (total / n.max(1) as f64, inside as f64 / n.max(1) as f64, n);
    }
    (out, (nis_sum / nis_n.max(1) as f64, nis_n))
}

#[test]
#[ignore = "50 seeds × 5 cases (minutes); run with --ignored"]
fn monte_carlo_nees_against_the_95_percent_band() {
    // What must stay inside the band (time mean), issue 11: roll and pitch on S2, the
    // vehicle, road and the ship declared a vessel (the platform a user of a ship sets);
    // the heading on S2 and the vehicle; each gyro-bias axis on the cars. The ship as a
    // ground vehicle (the default platform) and the rest are reported.
    let cases = [
        ("s2", Scenario::S2, None),
        ("vehicle", Scenario::Vehicle, None),
        ("road", Scenario::Road, None),
        ("ship", Scenario::Ship, None),
        ("ship/mar", Scenario::Ship, Some(Platform::Marine)),
    ];
    let gated = |case: &str, j: usize| match case {
        "s2" | "vehicle" => true,
        "road" => j != 2,
        "ship/mar" => j < 2,
        _ => false,
    };
    let mut outside = Vec::new();
    for (case, sc, platform) in cases {
        let (r, (nis, m)) = scenario_nees(sc, platform);
        for (j, (name, (mean, inside, n))) in NAMES.iter().zip(r).enumerate() {
            println!(
                "{case:8} {name:8} seed-averaged NEES {mean:7.3} (time mean), {:5.1} % of {n} samples inside [{:.3}, {:.3}]",
                100.0 * inside,
                BAND.0,
                BAND.1
            );
            assert!(mean.is_finite());
            if gated(case, j) && !(BAND.0..=BAND.1).contains(&mean) {
                outside.push(format!("{case} {name} {mean:.3}"));
            }
        }
        let (lo, hi) = chi2_mean_band(m);
        println!(
            "{case:8} heading update NIS {nis:7.3} (mean of {m} updates, band [{lo:.3}, {hi:.3}])"
        );
        assert!(nis.is_finite());
    }
    assert!(
        outside.is_empty(),
        "seed-averaged NEES outside [{:.3}, {:.3}]: {outside:?}",
        BAND.0,
        BAND.1
    );
}
