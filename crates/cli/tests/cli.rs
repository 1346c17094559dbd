//! End-to-end tests of the `cascade-ahrs` binary (written only into temporary folders).

mod common;
use common::*;
use std::path::Path;

/// GIVEN the demo, WHEN asked for JSON on one seed, THEN every record has the keys of the
/// issue and Recommended mode is within the accuracy bands.
#[test]
fn demo_json_has_the_documented_keys() {
    let out = run_ok(bin().args(["demo", "--json", "--seeds", "1"]));
    let v: serde_json::Value = serde_json::from_str(&out).unwrap_or_else(|e| panic!("{e}: {out}"));
    let arr = v.as_array().cloned().unwrap_or_default();
    assert_eq!(arr.len(), 4, "2 profiles x 1 seed x 2 modes");
    for r in &arr {
        for k in [
            "scenario",
            "profile",
            "seed",
            "mode",
            "rmse_deg",
            "mean_deg",
            "bias_rmse_deg_s",
            "bias_mean_deg_s",
        ] {
            assert!(r.get(k).is_some(), "missing {k} in {r}");
        }
        for k in ["roll", "pitch", "yaw"] {
            assert!(r["rmse_deg"].get(k).is_some() && r["mean_deg"].get(k).is_some());
        }
        for k in ["x", "y", "z"] {
            assert!(r["bias_rmse_deg_s"].get(k).is_some());
        }
    }
    let rec = arr
        .iter()
        .find(|r| r["mode"] == "recommended" && r["profile"] == "consumer")
        .cloned()
        .unwrap_or_default();
    assert!(
        rec["rmse_deg"]["roll"].as_f64().unwrap_or(f64::NAN) <= 0.25,
        "{rec}"
    );
    assert!(
        rec["rmse_deg"]["yaw"].as_f64().unwrap_or(f64::NAN) <= 0.6,
        "{rec}"
    );
}

/// GIVEN `demo --out`, THEN estimates and the figures are written.
#[test]
fn demo_writes_figures() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    run_ok(
        bin()
            .args(["demo", "--seeds", "2", "--profiles", "consumer"])
            .arg("--out")
            .arg(dir.path()),
    );
    let run = dir.path().join("s2-consumer-seed2-recommended");
    for f in [
        "estimate.csv",
        "roll.svg",
        "pitch.svg",
        "yaw.svg",
        "errors.svg",
        "gyro_bias.svg",
        "flags.svg",
        "adaptive_noise.svg",
    ] {
        let p = run.join(f);
        let meta = std::fs::metadata(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        assert!(meta.len() > 100, "{} is empty", p.display());
    }
    let svg = std::fs::read_to_string(run.join("yaw.svg")).unwrap_or_default();
    assert!(svg.starts_with("<svg") && svg.contains("raw gyro integration"));
}

/// GIVEN a simulated recording, WHEN it is run and evaluated, THEN the files have the
/// layout of ../shared/data and the evaluation reports the documented JSON keys.
#[test]
fn simulate_run_eval_round_trip() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let rec = dir.path().join("s2");
    run_ok(
        bin()
            .args([
                "simulate",
                "--scenario",
                "s2",
                "--profile",
                "consumer",
                "--seed",
                "3",
            ])
            .arg("--out")
            .arg(&rec),
    );
    let head = |f: &str| {
        std::fs::read_to_string(rec.join(f))
            .unwrap_or_default()
            .lines()
            .next()
            .unwrap_or_default()
            .to_string()
    };
    assert_eq!(
        head("imu.csv"),
        "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z"
    );
    assert_eq!(
        head("gnss.csv"),
        "t_s,vel_n,vel_e,vel_d,lat_deg,lon_deg,alt_m"
    );
    assert!(head("truth.csv").starts_with("t_s,qw,qx,qy,qz,roll_deg,pitch_deg,yaw_deg,bgyr_x"));
    let est = dir.path().join("est.csv");
    run_ok(bin().arg("run").arg(&rec).arg("--out").arg(&est));
    assert!(head_of(&est).starts_with("t_s,roll_deg,pitch_deg,yaw_deg,roll_sigma_deg"));
    let out = run_ok(bin().arg("eval").arg(&rec).arg("--json"));
    let v: serde_json::Value = serde_json::from_str(&out).unwrap_or_else(|e| panic!("{e}: {out}"));
    let r = &v[0];
    for k in [
        "recording",
        "scored_samples",
        "inclination_rmse_deg",
        "roll_rmse_deg",
        "pitch_rmse_deg",
        "heading_rmse_deg",
        "heading_drift_deg_per_min",
        "bias_rmse_deg_s",
    ] {
        assert!(r.get(k).is_some(), "missing {k}");
    }
    assert!(
        r["roll_rmse_deg"].as_f64().unwrap_or(f64::NAN) < 0.25,
        "{r}"
    );
    // scoring the written estimate gives the same numbers as running in memory
    let out2 = run_ok(
        bin()
            .arg("eval")
            .arg(&rec)
            .arg("--json")
            .arg("--est")
            .arg(&est),
    );
    let v2: serde_json::Value = serde_json::from_str(&out2).unwrap_or_else(|e| panic!("{e}"));
    let a = r["inclination_rmse_deg"].as_f64().unwrap_or(f64::NAN);
    let b = v2[0]["inclination_rmse_deg"].as_f64().unwrap_or(f64::NAN);
    assert!((a - b).abs() < 1e-4, "{a} vs {b}");
}

/// Mount yaw of the simulated car, deg (issue 16: "a car with a 3–5° mount yaw").
const CAR_MOUNT_YAW_DEG: f64 = 4.0;
/// Issue 16's acceptance: the mount yaw recovered within this, deg, in 5 minutes of driving
/// (the road scenario drives 10).
const MOUNT_YAW_TOLERANCE_DEG: f64 = 0.5;

/// GIVEN a simulated car whose IMU is mounted 4° in yaw off the direction of travel, WHEN
/// it is run, THEN the estimate CSV's last `mount_yaw_deg` is within 0.5° of 4 with a finite
/// 1σ below 0.5°, the summary line reports it, and `eval --json` reports the same final
/// values.
#[test]
fn run_reports_the_mount_yaw_of_a_car() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let rec = dir.path().join("road");
    run_ok(
        bin()
            .args([
                "simulate",
                "--scenario",
                "road",
                "--seed",
                "1",
                "--crab-deg",
            ])
            .arg(CAR_MOUNT_YAW_DEG.to_string())
            .arg("--out")
            .arg(&rec),
    );
    let est = dir.path().join("est.csv");
    let out = bin()
        .arg("run")
        .arg(&rec)
        .arg("--out")
        .arg(&est)
        .output()
        .unwrap_or_else(|e| panic!("cannot start the binary: {e}"));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");

    let text = std::fs::read_to_string(&est).unwrap_or_default();
    let header: Vec<&str> = text.lines().next().unwrap_or_default().split(',').collect();
    let last: Vec<&str> = text.lines().last().unwrap_or_default().split(',').collect();
    let field = |name: &str| -> f64 {
        header
            .iter()
            .position(|c| *c == name)
            .and_then(|i| last.get(i))
            .and_then(|v| v.parse().ok())
            .unwrap_or_else(|| panic!("no {name} in the last row {last:?} of {header:?}"))
    };
    let (m, sigma) = (field("mount_yaw_deg"), field("mount_yaw_sigma_deg"));
    eprintln!("final mount yaw {m}° ± {sigma}° (true {CAR_MOUNT_YAW_DEG}°)");
    assert!(
        (m - CAR_MOUNT_YAW_DEG).abs() < MOUNT_YAW_TOLERANCE_DEG,
        "mount yaw {m}° ± {sigma}°"
    );
    assert!(
        sigma.is_finite() && sigma > 0.0 && sigma < MOUNT_YAW_TOLERANCE_DEG,
        "σ {sigma}°"
    );

    assert_rejections_add_up(&stderr);
    // the summary line: the same value, two decimals
    let summary = format!("mount yaw {m:.2}° ± {sigma:.2}° (1σ)");
    assert!(stderr.contains(&summary), "no `{summary}` in\n{stderr}");

    // eval --json: the final values, unrounded
    let out = run_ok(bin().arg("eval").arg(&rec).arg("--json"));
    let v: serde_json::Value = serde_json::from_str(&out).unwrap_or_else(|e| panic!("{e}: {out}"));
    let r = &v[0];
    let key = |k: &str| r[k].as_f64().unwrap_or_else(|| panic!("no {k} in {r}"));
    // the CSV keeps 9 significant digits
    assert!((key("mount_yaw_deg") - m).abs() < 1e-7, "{r}");
    assert!((key("mount_yaw_sigma_deg") - sigma).abs() < 1e-7, "{r}");
}

/// GIVEN a recording without GNSS, WHEN it is run, THEN the summary line has no mount yaw
/// (the heading aid never estimated one; the CSV carries the prior).
#[test]
fn run_without_gnss_reports_no_mount_yaw() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let rec = dir.path().join("tumble");
    run_ok(
        bin()
            .args(["simulate", "--scenario", "tumble", "--out"])
            .arg(&rec),
    );
    let est = dir.path().join("est.csv");
    let out = bin()
        .arg("run")
        .arg(&rec)
        .arg("--out")
        .arg(&est)
        .output()
        .unwrap_or_else(|e| panic!("cannot start the binary: {e}"));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("bias updates -> "), "{stderr}");
    assert!(!stderr.contains("mount yaw"), "{stderr}");
    assert!(
        stderr.contains(" 0 GNSS fixes used, 0 not used; "),
        "{stderr}"
    );
    // the summary's gaps are the estimator's (steps over `max_gap_s`), and it says so
    assert!(
        stderr.contains(" 0 gaps over max_gap_s = 0.25 s)"),
        "{stderr}"
    );
}

/// The summary's `N not used: a reason, b reason; ` adds up: `a + b + … = N`.
fn assert_rejections_add_up(stderr: &str) {
    let line = stderr
        .lines()
        .find(|l| l.contains(" GNSS fixes used, "))
        .unwrap_or_else(|| panic!("no summary line in\n{stderr}"));
    let rest = line.split(" GNSS fixes used, ").nth(1).unwrap_or_default();
    let (head, _) = rest.split_once(';').unwrap_or_else(|| panic!("{line}"));
    let (n, reasons) = head
        .split_once(" not used")
        .unwrap_or_else(|| panic!("{line}"));
    let n: u64 = n.parse().unwrap_or_else(|e| panic!("{e}: {line}"));
    let sum: u64 = reasons
        .trim_start_matches(": ")
        .split(", ")
        .filter(|r| !r.is_empty())
        .map(|r| {
            r.split(' ')
                .next()
                .and_then(|k| k.parse::<u64>().ok())
                .unwrap_or_else(|| panic!("{r}: {line}"))
        })
        .sum();
    assert_eq!(sum, n, "{line}");
    assert!(n == 0 || !reasons.is_empty(), "{line}");
}

fn head_of(p: &Path) -> String {
    std::fs::read_to_string(p)
        .unwrap_or_default()
        .lines()
        .next()
        .unwrap_or_default()
        .to_string()
}

/// GIVEN `params`, WHEN its output is read back with `--params`, THEN it is accepted; an
/// unknown key is rejected naming file, line and column.
#[test]
fn params_file_round_trip_and_unknown_key() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let text = run_ok(bin().arg("params"));
    assert!(text.contains("gyro_noise_density_rad_s_sqrt_hz") && text.contains("# "));
    let p = dir.path().join("p.toml");
    std::fs::write(&p, &text).unwrap_or_else(|e| panic!("{e}"));
    let rec = dir.path().join("rec");
    run_ok(
        bin()
            .args(["simulate", "--scenario", "s1", "--seed", "1"])
            .arg("--out")
            .arg(&rec),
    );
    run_ok(
        bin()
            .arg("run")
            .arg(&rec)
            .arg("--params")
            .arg(&p)
            .arg("--out")
            .arg(dir.path().join("e.csv")),
    );
    std::fs::write(&p, "ka0 = 0.2\nwindow = 3\n").unwrap_or_else(|e| panic!("{e}"));
    let err = run_err(
        bin()
            .arg("run")
            .arg(&rec)
            .arg("--params")
            .arg(&p)
            .arg("--out")
            .arg(dir.path().join("e.csv")),
    );
    assert!(
        err.contains("p.toml:2:1") && err.contains("unknown parameter `window`"),
        "{err}"
    );
}

/// GIVEN a malformed IMU file, WHEN it is run, THEN the error names file, line and column.
#[test]
fn bad_input_names_file_line_and_column() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let imu = dir.path().join("imu.csv");
    std::fs::write(
        &imu,
        "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n0,0,0,0,0,0,-9.8\n0.01,0,0,x1,0,0,-9.8\n",
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let err = run_err(
        bin()
            .arg("run")
            .arg("--imu")
            .arg(&imu)
            .arg("--out")
            .arg(dir.path().join("e.csv")),
    );
    assert!(
        err.contains("imu.csv:3:4") && err.contains("gyr_z"),
        "{err}"
    );
}

/// GIVEN a BROAD trial (z-up sensor), WHEN it is evaluated with no configuration, THEN the
/// inclination is scored on the movement rows, roll/pitch are not (non-FRD frame), and
/// with `--mount z_up_to_frd` roll and pitch are scored too.
#[test]
fn broad_trial_inclination_without_configuration() {
    let Some(data) = shared_data(
        "broad_trial_inclination_without_configuration",
        "broad-10-undisturbed-slow-translation-A",
    ) else {
        return;
    };
    let rec = data.join("broad-10-undisturbed-slow-translation-A");
    let out = run_ok(bin().arg("eval").arg(&rec).arg("--json"));
    let v: serde_json::Value = serde_json::from_str(&out).unwrap_or_else(|e| panic!("{e}"));
    let r = &v[0];
    assert!(r["scored_samples"].as_u64().unwrap_or(0) > 10_000);
    assert!(
        r["inclination_rmse_deg"].as_f64().unwrap_or(f64::NAN) < 5.0,
        "{r}"
    );
    assert!(
        r["roll_rmse_deg"].is_null() && r["bias_rmse_deg_s"]["x"].is_null(),
        "{r}"
    );
    assert!(r["heading_drift_deg_per_min"].as_f64().is_some());
    let out = run_ok(
        bin()
            .arg("eval")
            .arg(&rec)
            .arg("--json")
            .args(["--mount", "z_up_to_frd"]),
    );
    let v: serde_json::Value = serde_json::from_str(&out).unwrap_or_else(|e| panic!("{e}"));
    assert!(v[0]["roll_rmse_deg"].as_f64().is_some(), "{}", v[0]);
}
