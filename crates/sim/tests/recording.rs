//! `write_recording` writes the layout of `shared/data/README.md`.

use std::fs;

use cascade_ahrs_sim::format::fmt_g;
use cascade_ahrs_sim::{simulate, write_recording, Profile, Scenario, SimConfig, SimError};

#[test]
fn writes_headers_rows_and_meta() {
    // GIVEN a vehicle run with an outage and latency
    let mut c = SimConfig::new(Scenario::Vehicle, Profile::Adis16488, 1);
    c.gnss_outages = vec![(100.0, 110.0)];
    c.gnss_latency_s = 0.1;
    let run = simulate(&c);
    let tmp = tempfile::tempdir().expect("tempdir");
    let dir = tmp.path().join("sim-vehicle-seed1");

    // WHEN it is written into a folder that does not exist yet
    write_recording(&run, &dir).expect("write_recording");

    // THEN the CSVs have the exact headers and one row per sample / fix
    let read = |name: &str| fs::read_to_string(dir.join(name)).expect(name);
    let imu = read("imu.csv");
    let gnss = read("gnss.csv");
    let truth = read("truth.csv");
    let first = |s: &str| s.lines().next().unwrap_or_default().to_owned();
    assert_eq!(
        first(&imu),
        "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z"
    );
    assert_eq!(first(&gnss), "t_s,vel_n,vel_e,vel_d,lat_deg,lon_deg,alt_m");
    assert_eq!(
        first(&truth),
        "t_s,qw,qx,qy,qz,roll_deg,pitch_deg,yaw_deg,bgyr_x,bgyr_y,bgyr_z"
    );
    assert_eq!(imu.lines().count(), run.imu.len() + 1);
    assert_eq!(gnss.lines().count(), run.gnss.len() + 1);
    assert_eq!(truth.lines().count(), run.truth.len() + 1);

    // AND the numbers are %.9g / %.10g and parse back
    let row: Vec<&str> = imu
        .lines()
        .nth(202)
        .unwrap_or_default()
        .split(',')
        .collect();
    assert_eq!(row.len(), 10);
    assert_eq!(row[0], "1.005");
    assert_eq!(row[3], fmt_g(run.imu[201].gyr_rad_s[2], 9));
    let acc_z: f64 = row[6].parse().expect("number");
    assert!((acc_z - run.imu[201].acc_m_s2[2]).abs() < 1e-7);
    let trow: Vec<&str> = truth
        .lines()
        .last()
        .unwrap_or_default()
        .split(',')
        .collect();
    assert_eq!(trow[0], "330");
    let yaw_deg: f64 = trow[7].parse().expect("number");
    assert!((yaw_deg - run.truth[run.truth.len() - 1].yaw_rad.to_degrees()).abs() < 1e-6);

    // AND meta.json parses and describes the run
    let meta: serde_json::Value = serde_json::from_str(&read("meta.json")).expect("json");
    assert_eq!(meta["name"], "sim-vehicle-seed1");
    assert_eq!(meta["kind"], "simulation");
    assert_eq!(meta["source"]["generator"], "cascade-ahrs-sim");
    assert_eq!(meta["source"]["scenario"], "vehicle");
    assert_eq!(meta["source"]["profile"], "adis16488");
    assert_eq!(meta["source"]["seed"], 1);
    assert_eq!(meta["rates_hz"]["imu"], 200.0);
    assert_eq!(meta["rates_hz"]["truth"], 200.0);
    assert_eq!(meta["rates_hz"]["gnss"], 5.0);
    assert_eq!(meta["duration_s"], 330.0);
    assert_eq!(meta["frames"]["sensor"], "FRD");
    assert_eq!(meta["frames"]["nav"], "NED");
    assert_eq!(meta["reference"], "simulator exact");
    assert_eq!(meta["gravity_m_s2"], 9.80665);
    assert_eq!(meta["magnetometer"]["unit"], "normalised (unit field)");
    assert_eq!(meta["gnss"]["n_fixes"], run.gnss.len());
    assert_eq!(meta["gnss"]["latency_s"], 0.1);
    let s = c.sensor();
    assert_eq!(
        meta["imu_error_model"]["gyro"]["arw_rad_s_per_rtHz"],
        s.gyro_noise_density_rad_s_sqrt_hz
    );
    assert_eq!(meta["imu_error_model"]["vibration"]["accel_rms_m_s2"], 0.2);
    assert!(meta["quirks"].as_array().is_some_and(|q| q.len() >= 3));
}

#[test]
fn write_error_names_the_path() {
    // GIVEN a path below a regular file
    let tmp = tempfile::tempdir().expect("tempdir");
    let file = tmp.path().join("plain");
    fs::write(&file, "x").expect("write");
    let run = simulate(&SimConfig::new(Scenario::S2, Profile::Consumer, 1));
    // WHEN writing there
    let err = write_recording(&run, &file.join("rec"));
    // THEN the error is an I/O error that names the path
    match err {
        Err(e @ SimError::Io { .. }) => assert!(e.to_string().contains("plain")),
        other => panic!("expected an Io error, got {other:?}"),
    }
}
