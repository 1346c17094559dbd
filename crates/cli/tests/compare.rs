//! End-to-end tests of `cascade-ahrs compare` and the demo's Tables 4 and 7 (written only
//! into temporary folders).

mod common;
use common::*;

fn num(v: &serde_json::Value, key: &str) -> f64 {
    v.get(key)
        .and_then(serde_json::Value::as_f64)
        .unwrap_or_else(|| panic!("{key} is not a number in {v}"))
}

/// GIVEN scenario S2 (consumer profile, seed 1), WHEN compared as JSON with figures,
/// THEN every filter has the eval keys plus its cost, the recommended cascade beats Lee 2012
/// and Madgwick on roll, pitch and heading, and the two figures are written.
#[test]
fn compare_s2_json_scores_every_filter() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let out = run_ok(
        bin()
            .args(["compare", "s2", "--json", "--plot"])
            .arg(dir.path()),
    );
    let v: serde_json::Value = serde_json::from_str(&out).unwrap_or_else(|e| panic!("{e}: {out}"));
    let arr = v.as_array().cloned().unwrap_or_default();
    assert_eq!(arr.len(), 1, "one input");
    assert_eq!(arr[0]["recording"], "s2-consumer-seed1");
    let filters = &arr[0]["filters"];
    for name in [
        "cascade-recommended",
        "cascade-paper",
        "lee2012-model",
        "madgwick",
        "vqf",
        "ins-gnss",
        "ins-gnss-pos",
    ] {
        let f = &filters[name];
        assert!(f.is_object(), "missing filter {name} in {filters}");
        assert!(num(f, "ns_per_sample") > 0.0, "{name}");
        assert!(num(f, "roll_rmse_deg").is_finite(), "{name}");
        for k in [
            "recording",
            "scored_samples",
            "inclination_rmse_deg",
            "pitch_rmse_deg",
            "heading_rmse_deg",
            "heading_drift_deg_per_min",
            "bias_rmse_deg_s",
        ] {
            assert!(f.get(k).is_some(), "missing {k} in {name}");
        }
    }
    // with the simulated magnetometer the 9-D variants run too
    assert!(filters["gyro-mag-heading-kf"].is_object());
    assert!(filters["vqf-9d"].is_object());

    let ours = &filters["cascade-recommended"];
    let lee = &filters["lee2012-model"];
    let madgwick = &filters["madgwick"];
    for k in ["roll_rmse_deg", "pitch_rmse_deg"] {
        assert!(num(ours, k) < num(lee, k), "{k}: ours {ours} lee {lee}");
        assert!(
            num(ours, k) < num(madgwick, k),
            "{k}: ours {ours} madgwick {madgwick}"
        );
    }
    // Lee 2012 estimates no heading
    assert!(lee["heading_rmse_deg"].is_null(), "{lee}");
    // the INS has its own (GNSS) heading, scored as absolute from when it is established;
    // GNSS aiding keeps its tilt within a degree (unaided it drifts by tens)
    for ins in ["ins-gnss", "ins-gnss-pos"] {
        let f = &filters[ins];
        assert_eq!(f["heading_absolute"], true, "{f}");
        assert!(num(f, "heading_rmse_deg") < 10.0, "{f}");
        assert!(num(f, "inclination_rmse_deg") < 1.0, "{f}");
    }
    assert!(
        num(ours, "heading_rmse_deg") < num(madgwick, "heading_rmse_deg"),
        "ours {ours} madgwick {madgwick}"
    );

    for f in [
        "s2-consumer-seed1-inclination.svg",
        "s2-consumer-seed1-heading.svg",
    ] {
        let p = dir.path().join(f);
        let svg = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        assert!(
            svg.starts_with("<svg") && svg.contains("cascade-recommended") && svg.contains("vqf"),
            "{}",
            p.display()
        );
    }
}

/// GIVEN one BROAD recording, WHEN compared, THEN the table has a numeric inclination RMSE
/// for every filter (6-D and, with BROAD's magnetometer, 9-D).
#[test]
fn compare_broad_recording_prints_inclination_for_every_filter() {
    let Some(data) = shared_data(
        "compare_broad_recording_prints_inclination_for_every_filter",
        "broad-10-undisturbed-slow-translation-A",
    ) else {
        return;
    };
    let rec = data.join("broad-10-undisturbed-slow-translation-A");
    let out = run_ok(bin().arg("compare").arg(&rec));
    assert!(out.contains("incl RMSE"), "{out}");
    for name in [
        "cascade-recommended",
        "cascade-paper",
        "lee2012-model",
        "lee2012-switching",
        "javed-like-reconstruction",
        "dcm-imu-hyyti2015",
        "gyro-raw",
        "gyro-corrected-cascade",
        "vqf",
        "fusion",
        "madgwick",
        "mahony",
        "dcmimu-crate",
        "gyro-mag-heading-kf",
        "vqf-9d",
        "madgwick-9d",
    ] {
        let line = out
            .lines()
            .find(|l| l.split_whitespace().next() == Some(name))
            .unwrap_or_else(|| panic!("no row for {name}:\n{out}"));
        let incl = line
            .split_whitespace()
            .nth(1)
            .and_then(|c| c.parse::<f64>().ok())
            .unwrap_or_else(|| panic!("no inclination for {name}: {line}"));
        assert!((0.0..=180.0).contains(&incl), "{line}");
    }
    // BROAD has no GNSS: no INS rows (an unaided INS is outside its design)
    for ins in ["ins-gnss", "ins-gnss-pos"] {
        assert!(
            !out.lines()
                .any(|l| l.split_whitespace().next() == Some(ins)),
            "{out}"
        );
    }
}

/// GIVEN an argument that is neither a folder nor a scenario, THEN compare fails with a
/// message, not a panic.
#[test]
fn compare_rejects_unknown_input() {
    let out = bin()
        .args(["compare", "no-such-scenario-or-folder"])
        .output()
        .unwrap_or_else(|e| panic!("cannot start the binary: {e}"));
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("neither a recording folder nor a scenario") && !err.contains("panicked"),
        "{err}"
    );
}

/// GIVEN the demo on one seed, THEN it prints Table 4 with the magnetometer comparator and
/// Table 7 with both Lee 2012 variants.
#[test]
fn demo_prints_tables_4_and_7() {
    let out = run_ok(bin().args(["demo", "--seeds", "1", "--profiles", "consumer"]));
    for s in [
        "Table 2",
        "Table 3",
        "Table 4",
        "gyro + magnetometer KF",
        "gyro-mag-heading-kf",
        "Table 7",
        "lee2012-model",
        "lee2012-switching",
        "cascade-recommended",
    ] {
        assert!(out.contains(s), "missing {s}:\n{out}");
    }
    let t2 = out.find("Table 2").unwrap_or(usize::MAX);
    let t4 = out.find("Table 4").unwrap_or(0);
    let t7 = out.find("Table 7").unwrap_or(0);
    assert!(t2 < t4 && t4 < t7, "tables out of order:\n{out}");
}

/// GIVEN the shock fault scenario, WHEN compared as JSON, THEN every filter has the fault
/// keys (`recovery_time_s`, `overconfidence`, …) and the consistency keys; the cascades have
/// sigmas (NEES) and a heading-valid flag, the others null.
#[test]
fn compare_shock_json_prints_recovery_time() {
    let out = run_ok(bin().args(["compare", "shock", "--json"]));
    let v: serde_json::Value = serde_json::from_str(&out).unwrap_or_else(|e| panic!("{e}: {out}"));
    let arr = v.as_array().cloned().unwrap_or_default();
    assert_eq!(arr[0]["recording"], "shock-consumer-seed1");
    let filters = arr[0]["filters"].as_object().cloned().unwrap_or_default();
    assert!(filters.len() > 5);
    for (name, f) in &filters {
        assert!(f["recovery_time_s"].as_f64().is_some(), "{name}: {f}");
        for k in [
            "overconfidence",
            "recovered",
            "max_inclination_error_deg",
            "max_inclination_error_fault_deg",
            "nees_roll",
            "coverage_2sigma_pitch",
            "heading_valid_fraction",
            "yaw_rmse_valid_deg",
            "yaw_rmse_all_deg",
            "heading_invalid_claims",
            "mount_yaw_final_error_deg",
        ] {
            assert!(f.get(k).is_some(), "missing {k} in {name}");
        }
        // the existing keys are still there
        assert!(f.get("inclination_rmse_deg").is_some() && f.get("heading_rmse_deg").is_some());
    }
    let ours = &filters["cascade-recommended"];
    assert!(num(ours, "nees_roll") >= 0.0);
    assert!(num(ours, "overconfidence") >= 0.0);
    assert!(filters["madgwick"]["nees_roll"].is_null());
    assert!(filters["madgwick"]["overconfidence"].is_null());
}

/// GIVEN a simulated road with a mount yaw and a spurious GNSS start, and a tumble
/// recording, WHEN they are written by `simulate` and scored by `eval --json`, THEN meta.json
/// carries the mount yaw and the fault, and eval reports the new keys.
#[test]
fn simulate_then_eval_reports_fault_and_consistency_keys() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let tumble = dir.path().join("tumble");
    run_ok(
        bin()
            .args(["simulate", "--scenario", "tumble", "--out"])
            .arg(&tumble),
    );
    let out = run_ok(bin().args(["eval", "--json"]).arg(&tumble));
    let v: serde_json::Value = serde_json::from_str(&out).unwrap_or_else(|e| panic!("{e}: {out}"));
    let r = &v[0];
    assert!(num(r, "recovery_time_s") >= 0.0, "{r}");
    assert!(num(r, "max_inclination_error_fault_deg") >= 0.0, "{r}");
    assert!(num(r, "nees_pitch") >= 0.0, "{r}");
    // no GNSS: the estimator never claims a valid heading; relative heading, so no
    // heading-error metrics of the claims
    assert_eq!(r["heading_valid_fraction"].as_f64(), Some(0.0), "{r}");
    assert!(r["heading_invalid_claims"].is_null(), "{r}");

    let road = dir.path().join("road");
    run_ok(
        bin()
            .args([
                "simulate",
                "--scenario",
                "road",
                "--crab-deg",
                "4",
                "--spurious-start-s",
                "3",
                "--out",
            ])
            .arg(&road),
    );
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(road.join("meta.json")).unwrap_or_default())
            .unwrap_or_default();
    assert_eq!(meta["mount_yaw_deg"].as_f64(), Some(4.0));
    assert_eq!(meta["gnss"]["spurious_start_s"].as_f64(), Some(3.0));
    let out = run_ok(bin().args(["eval", "--json"]).arg(&road));
    let v: serde_json::Value = serde_json::from_str(&out).unwrap_or_else(|e| panic!("{e}: {out}"));
    let r = &v[0];
    assert!(num(r, "heading_valid_fraction") >= 0.0, "{r}");
    assert!(r["recovery_time_s"].is_null(), "{r}");
    // the estimate's final mount yaw is scored against the true one of meta.json
    assert!(num(r, "mount_yaw_final_error_deg").abs() < 0.5, "{r}");
}

/// GIVEN the tumble scenario, WHEN compared as a table, THEN the fault columns are shown.
#[test]
fn compare_fault_table_has_recovery_columns() {
    let header = |out: &str| {
        out.lines()
            .find(|l| l.starts_with("filter "))
            .unwrap_or_default()
            .to_owned()
    };
    let out = run_ok(bin().args(["compare", "tumble"]));
    for col in ["recovery s", "overconf", "max incl after"] {
        assert!(header(&out).contains(col), "missing {col} in\n{out}");
    }
    // and a scenario without a fault has none
    let out = run_ok(bin().args(["compare", "road"]));
    assert!(!header(&out).contains("recovery s"), "{out}");
}

/// GIVEN a road recording with a 4° mount yaw and its estimate CSV, WHEN the
/// `mount_yaw_deg` column is changed (to 3.5° on every row) and the file scored with
/// `eval --est`, THEN the final mount yaw and its error are those of the file; AND an
/// estimate written before the mount-yaw columns (both removed) is still scored, without
/// them.
#[test]
fn eval_reads_the_mount_yaw_columns_of_the_estimate() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let rec = dir.path().join("road");
    run_ok(
        bin()
            .args(["simulate", "--scenario", "road", "--crab-deg", "4", "--out"])
            .arg(&rec),
    );
    let est = dir.path().join("est.csv");
    run_ok(bin().arg("run").arg(&rec).arg("--out").arg(&est));
    let text = std::fs::read_to_string(&est).unwrap_or_default();
    let header: Vec<&str> = text.lines().next().unwrap_or_default().split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|c| *c == name)
            .unwrap_or_else(|| panic!("no {name} in {header:?}"))
    };
    let (m, ms) = (col("mount_yaw_deg"), col("mount_yaw_sigma_deg"));
    // every line (the header first) with its fields edited
    let rewrite = |edit: &dyn Fn(&mut Vec<&str>, bool)| -> String {
        text.lines()
            .enumerate()
            .map(|(row, l)| {
                let mut fields: Vec<&str> = l.split(',').collect();
                edit(&mut fields, row == 0);
                fields.join(",") + "\n"
            })
            .collect()
    };
    let eval_est = |body: String, name: &str| -> serde_json::Value {
        let p = dir.path().join(name);
        std::fs::write(&p, body).unwrap_or_else(|e| panic!("{e}"));
        let out = run_ok(bin().args(["eval", "--json", "--est"]).arg(&p).arg(&rec));
        let v: serde_json::Value =
            serde_json::from_str(&out).unwrap_or_else(|e| panic!("{e}: {out}"));
        v[0].clone()
    };
    let changed = eval_est(
        rewrite(&|f, header| {
            if !header {
                f[m] = "3.5";
            }
        }),
        "changed.csv",
    );
    let e = num(&changed, "mount_yaw_final_error_deg");
    assert!((e + 0.5).abs() < 1e-6, "{e}");
    assert!(
        (num(&changed, "mount_yaw_deg") - 3.5).abs() < 1e-9,
        "{changed}"
    );
    assert!(num(&changed, "mount_yaw_sigma_deg") < 0.5, "{changed}");

    let old = eval_est(
        rewrite(&|f, _| {
            f.remove(m.max(ms));
            f.remove(m.min(ms));
        }),
        "old.csv",
    );
    for k in [
        "mount_yaw_deg",
        "mount_yaw_sigma_deg",
        "mount_yaw_final_error_deg",
    ] {
        assert!(old[k].is_null(), "{k}: {old}");
    }
    assert_eq!(old["inclination_rmse_deg"], changed["inclination_rmse_deg"]);
}

/// GIVEN a simulated car with a 4° mount yaw, WHEN `compare --json`, THEN the cascade
/// reports its final mount yaw within 0.5° of the truth, and filters without one report null.
#[test]
fn compare_json_reports_the_cascades_mount_yaw() {
    let out = run_ok(bin().args(["compare", "road", "--crab-deg", "4", "--json"]));
    let v: serde_json::Value = serde_json::from_str(&out).unwrap_or_else(|e| panic!("{e}: {out}"));
    let filters = &v[0]["filters"];
    let ours = &filters["cascade-recommended"];
    assert!((num(ours, "mount_yaw_deg") - 4.0).abs() < 0.5, "{ours}");
    assert!(num(ours, "mount_yaw_final_error_deg").abs() < 0.5, "{ours}");
    assert!(num(ours, "mount_yaw_sigma_deg") > 0.0, "{ours}");
    assert!(filters["madgwick"]["mount_yaw_deg"].is_null());
}

/// GIVEN 30 min of wave motion with an unlearnt 0.3–0.5 °/s turn-on bias and GNSS
/// velocity at 1–2 m/s (seeds 1–3), WHEN every filter runs with its defaults,
/// THEN the cascade's inclination RMSE is below VQF's on every seed: the adaptive noise's
/// GNSS floor keeps the wave acceleration that no turn explains in the measurement noise
/// (measured: 1.07/1.11/1.01° against VQF's 1.16/1.14/1.16°; before that floor
/// 1.31/1.44/1.52°).
#[test]
fn the_cascade_beats_vqf_on_the_ship_with_its_defaults() {
    for seed in ["1", "2", "3"] {
        let out = run_ok(bin().args(["compare", "ship", "--seed", seed, "--json"]));
        let v: serde_json::Value =
            serde_json::from_str(&out).unwrap_or_else(|e| panic!("{e}: {out}"));
        let filters = &v[0]["filters"];
        let ours = num(&filters["cascade-recommended"], "inclination_rmse_deg");
        let vqf = num(&filters["vqf"], "inclination_rmse_deg");
        assert!(
            ours < vqf && ours < 1.2,
            "seed {seed}: cascade {ours}° vs VQF {vqf}°"
        );
    }
}
