//! Recording readers: the shared data (worked check of the data README), round trips of the
//! recording writers, meta accessors.

mod common;

use cascade_ahrs_io::{
    find_recordings, GnssRow, GnssWriter, ImuReader, ImuRow, ImuWriter, Recording, TaggedRows,
    TimeFault, TruthColumns, TruthReader, TruthRow, TruthWriter,
};
use common::{assert_close, assert_vec_close, repo_data, shared_data, write_file};

/// Down direction in the sensor frame: d = R(q)^T [0,0,1] = third row of R(q).
fn down_in_sensor(q: [f64; 4]) -> [f64; 3] {
    let [w, x, y, z] = q;
    [
        2.0 * (x * z - w * y),
        2.0 * (y * z + w * x),
        1.0 - 2.0 * (x * x + y * y),
    ]
}

fn angle_deg(a: [f64; 3], b: [f64; 3]) -> f64 {
    let dot: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
    let na = a.iter().map(|x| x * x).sum::<f64>().sqrt();
    let nb = b.iter().map(|x| x * x).sum::<f64>().sqrt();
    (dot / (na * nb)).clamp(-1.0, 1.0).acos().to_degrees()
}

#[test]
fn broad_01_first_row_matches_worked_check() {
    let Some(root) = shared_data(
        "broad_01_first_row_matches_worked_check",
        "broad-01-undisturbed-slow-rotation-A",
    ) else {
        return;
    };
    let rec = Recording::open(root.join("broad-01-undisturbed-slow-rotation-A")).expect("open");
    assert!(rec.gnss_path.is_none());
    let meta = rec.meta.as_ref().expect("meta");
    assert_eq!(meta.name(), Some("broad-01-undisturbed-slow-rotation-A"));
    assert_eq!(meta.kind(), Some("real"));
    assert_eq!(meta.sensor_is_frd(), Some(false));
    assert_close(meta.imu_rate_hz().expect("rate"), 285.714, 1e-3, "rate");
    assert!(meta.frames_text().expect("frames").contains("z points up"));

    let mut imu = rec.imu().expect("imu");
    assert!(imu.has_mag());
    let r = imu.next().expect("a row").expect("ok");
    assert_eq!(r.t_s, 0.0);
    assert_vec_close(&r.acc_m_s2, &[-0.2362, -0.3632, 9.9193], 5e-5, "acc");
    assert_vec_close(&r.gyr_rad_s, &[-0.0011, -0.0043, 0.0053], 5e-5, "gyr");
    assert!(r.mag.is_some());

    let mut truth = rec.truth().expect("truth").expect("has truth");
    let cols = truth.columns();
    assert!(cols.euler && cols.movement && !cols.bgyr);
    let t = truth.next().expect("a row").expect("ok");
    let q = t.q_wxyz.expect("valid");
    assert_vec_close(&q, &[0.0053, 0.7060, 0.7078, 0.0225], 5e-5, "q");
    assert_vec_close(
        &t.euler_deg.expect("euler"),
        &[177.747, -1.386, 90.175],
        5e-4,
        "rpy",
    );
    assert_eq!(t.movement, Some(false));
    let d = down_in_sensor(q);
    assert_vec_close(&d, &[0.0242, 0.0393, -0.9989], 5e-4, "down");
    let f = r.acc_m_s2.map(|v| -v);
    assert!(
        angle_deg(f, d) < 0.25,
        "gravity mismatch {}",
        angle_deg(f, d)
    );

    // Invalid reference rows (empty fields) are None, and their count matches meta.json.
    let mut invalid = u64::from(!t.is_valid());
    let mut first_invalid = None;
    for row in &mut truth {
        let row = row.expect("truth row");
        if !row.is_valid() {
            invalid += 1;
            assert!(row.euler_deg.is_none());
            first_invalid.get_or_insert(row);
        }
    }
    let fi = first_invalid.expect("some invalid rows");
    assert_close(fi.t_s, 27.1215, 1e-9, "first invalid t");
    assert_eq!(fi.movement, Some(false));
    let want = meta.value["reference"]["invalid_rows"]
        .as_u64()
        .expect("invalid_rows");
    assert_eq!(invalid, want);
    let rep = truth.into_report();
    assert_eq!(rep.rows, meta.value["n_samples"].as_u64().expect("n"));
    assert!(rep.is_clean(), "{rep}");
}

#[test]
fn gis_drive_rows_match_worked_check() {
    // The repository's gzipped copy, byte-identical in content to ../shared/data's.
    let rec = Recording::open(repo_data().join("gis-drive-seed1")).expect("open");
    assert!(rec.imu_path.to_string_lossy().ends_with("imu.csv.gz"));
    let meta = rec.meta.as_ref().expect("meta");
    assert_eq!(meta.kind(), Some("simulation"));
    assert_eq!(meta.sensor_is_frd(), Some(true));
    assert_eq!(meta.gnss_rate_hz(), Some(5.0));

    let data = rec.read_all().expect("read_all");
    assert_eq!(
        data.imu.len() as u64,
        meta.value["time"]["n"].as_u64().expect("n")
    );
    assert!(data.imu_report.is_clean(), "{}", data.imu_report);
    assert_eq!(data.imu_report.dt_ref_s, Some(0.01));
    assert_eq!(
        data.gnss.len() as u64,
        meta.value["gnss"]["n_fixes"].as_u64().expect("fixes")
    );

    let first = data.imu.first().expect("first");
    assert_eq!(first.t_s, 0.0);
    assert_vec_close(&first.acc_m_s2, &[0.0372, -0.0372, -9.7446], 5e-5, "acc0");
    assert_vec_close(&first.gyr_rad_s, &[-0.0004, 0.0072, 0.0069], 5e-5, "gyr0");
    assert!(first.mag.is_none());
    let t0 = data.truth.first().expect("truth0");
    assert_vec_close(
        &t0.q_wxyz.expect("q"),
        &[0.9239, 0.0, 0.0, 0.3827],
        5e-5,
        "q0",
    );
    assert_vec_close(&t0.euler_deg.expect("e"), &[0.0, 0.0, 45.0], 5e-4, "rpy0");
    assert!(t0.bgyr_rad_s.is_some() && t0.earth_rate_rad_s.is_some());
    assert_vec_close(
        &t0.bgyr_rad_s.expect("bgyr"),
        &[-0.00261799388, 0.00436332313, 0.00610865238],
        1e-12,
        "bgyr0",
    );

    let last = data.imu.last().expect("last");
    assert_close(last.t_s, 624.32, 1e-9, "t_end");
    assert_vec_close(&last.acc_m_s2, &[0.5458, -0.2780, -9.7193], 5e-5, "acc_end");
    assert_vec_close(&last.gyr_rad_s, &[-0.0014, 0.0027, 0.0073], 5e-5, "gyr_end");
    let tl = data.truth.last().expect("truth_end");
    assert_close(tl.t_s, 624.32, 1e-9, "truth t_end");
    let q = tl.q_wxyz.expect("q");
    assert_vec_close(&q, &[0.8658, -0.0018, 0.0292, 0.4995], 5e-5, "q_end");
    assert_vec_close(
        &tl.euler_deg.expect("e"),
        &[1.5, 3.0, 60.0],
        5e-4,
        "rpy_end",
    );
    let d = down_in_sensor(q);
    assert_vec_close(&d, &[-0.0523, 0.0261, 0.9983], 5e-4, "down_end");
    let f = last.acc_m_s2.map(|v| -v);
    assert!(angle_deg(f, d) < 0.3);

    let g0 = data.gnss.first().expect("gnss0");
    assert_vec_close(
        &g0.vel_ned_m_s,
        &[-0.0470202747, -0.0525906108, 0.169049133],
        1e-12,
        "v0",
    );
    assert_eq!(g0.lat_deg, Some(31.4999944658));
}

#[test]
fn whole_shared_tree_reads_without_error() {
    let Some(root) = shared_data(
        "whole_shared_tree_reads_without_error",
        "every recording, at least 11",
    ) else {
        return;
    };
    let dirs = find_recordings(&root).expect("find");
    assert!(dirs.len() >= 11, "{dirs:?}");
    for d in dirs {
        let rec = Recording::open(&d).expect("open");
        let mut imu = rec.imu().expect("imu");
        let mut n = 0usize;
        for r in imu.by_ref() {
            r.expect("imu row");
            n += 1;
        }
        assert!(n > 1000);
        let rep = imu.report();
        assert_eq!(rep.rows as usize, n);
        if let Some(meta) = &rec.meta {
            let time = &meta.value["time"];
            assert_eq!(Some(rep.rows), time["n"].as_u64(), "{}", rec.name());
            assert_eq!(
                Some(rep.non_increasing),
                time["n_zero_or_negative_steps"].as_u64(),
                "{}",
                rec.name()
            );
        }
    }
}

/// GIVEN the sample recordings of the repository (gzipped), WHEN every one is read, THEN each
/// has IMU, GNSS and truth rows, a clean time report, and as many rows as its meta.json says.
#[test]
fn repo_sample_recordings_read_cleanly() {
    let dirs = find_recordings(repo_data()).expect("find");
    let names: Vec<String> = dirs
        .iter()
        .filter_map(|d| d.file_name().map(|n| n.to_string_lossy().into_owned()))
        .collect();
    for want in [
        "gis-drive-seed1",
        "s2-consumer-seed1-130s",
        "vehicle-adis16488-seed1",
    ] {
        assert!(names.iter().any(|n| n == want), "{want} not in {names:?}");
    }
    for d in dirs {
        let rec = Recording::open(&d).expect("open");
        assert!(rec.imu_path.to_string_lossy().ends_with(".csv.gz"));
        let data = rec.read_all().expect("read_all");
        assert!(data.imu_report.is_clean(), "{}", data.imu_report);
        assert_eq!(data.truth.len(), data.imu.len(), "{}", rec.name());
        assert!(!data.gnss.is_empty(), "{}", rec.name());
        let meta = rec.meta.as_ref().expect("meta");
        assert_eq!(meta.kind(), Some("simulation"));
        assert_eq!(meta.sensor_is_frd(), Some(true));
        assert_eq!(
            Some(data.imu.len() as u64),
            meta.value["time"]["n"].as_u64(),
            "{}",
            rec.name()
        );
        assert_eq!(
            Some(data.gnss.len() as u64),
            meta.value["gnss"]["n_fixes"].as_u64(),
            "{}",
            rec.name()
        );
    }
}

fn sample_imu(n: usize, mag: bool) -> Vec<ImuRow> {
    (0..n)
        .map(|i| {
            let x = i as f64;
            ImuRow {
                t_s: 1000.0 + x * 0.0035,
                gyr_rad_s: [1e-3 * x.sin(), -2.5e-7 * x, 0.123456789 + x],
                acc_m_s2: [0.1 * x.cos(), -9.80665, 12345.6789e-9 * x],
                mag: (mag && i % 3 != 0).then_some([15.8218243, -38.3378943 * x, 1e-20]),
            }
        })
        .collect()
}

fn rel_close(a: f64, b: f64, digits: i32) -> bool {
    let tol = 10f64.powi(1 - digits) * a.abs().max(b.abs()) + f64::MIN_POSITIVE;
    (a - b).abs() <= tol
}

fn imu_close(a: &ImuRow, b: &ImuRow) -> bool {
    rel_close(a.t_s, b.t_s, 10)
        && a.gyr_rad_s
            .iter()
            .zip(&b.gyr_rad_s)
            .all(|(x, y)| rel_close(*x, *y, 9))
        && a.acc_m_s2
            .iter()
            .zip(&b.acc_m_s2)
            .all(|(x, y)| rel_close(*x, *y, 9))
        && match (a.mag, b.mag) {
            (None, None) => true,
            (Some(m), Some(n)) => m.iter().zip(&n).all(|(x, y)| rel_close(*x, *y, 9)),
            _ => false,
        }
}

#[test]
fn imu_round_trip_plain_and_gz() {
    let dir = tempfile::tempdir().expect("tmp");
    for (name, mag) in [
        ("imu.csv", false),
        ("imu.csv.gz", false),
        ("m.csv", true),
        ("m.csv.gz", true),
    ] {
        let rows = sample_imu(500, mag);
        let p = dir.path().join(name);
        let mut w = ImuWriter::create(&p, mag).expect("create");
        w.write_all(&rows).expect("write");
        w.finish().expect("finish");
        let r = ImuReader::open(&p).expect("open");
        assert_eq!(r.has_mag(), mag);
        let (back, rep) = r.read_all().expect("read");
        assert_eq!(back.len(), rows.len());
        for (a, b) in rows.iter().zip(&back) {
            assert!(imu_close(a, b), "{name}: {a:?} vs {b:?}");
        }
        assert_eq!(rep.rows, 500);
        assert!(rep.is_clean(), "{rep}");
    }
}

#[test]
fn recording_prefers_plain_and_reads_gz() {
    let dir = tempfile::tempdir().expect("tmp");
    let rows = sample_imu(10, false);
    // only gz present
    let mut w = ImuWriter::create(dir.path().join("imu.csv.gz"), false).expect("c");
    w.write_all(&rows).expect("w");
    w.finish().expect("f");
    let rec = Recording::open(dir.path()).expect("open");
    assert!(rec.imu_path.ends_with("imu.csv.gz"));
    assert!(rec.meta.is_none() && rec.truth_path.is_none());
    assert_eq!(rec.read_all().expect("all").imu.len(), 10);
    // both present: plain wins
    let mut w = ImuWriter::create(dir.path().join("imu.csv"), false).expect("c");
    w.write_all(rows.iter().take(3)).expect("w");
    w.finish().expect("f");
    let rec = Recording::open(dir.path()).expect("open");
    assert!(rec.imu_path.ends_with("imu.csv"));
    assert_eq!(rec.read_all().expect("all").imu.len(), 3);
    assert_eq!(
        rec.name(),
        dir.path().file_name().expect("n").to_string_lossy()
    );
}

#[test]
fn gnss_round_trip_plain_and_gz() {
    let dir = tempfile::tempdir().expect("tmp");
    let rows: Vec<GnssRow> = (0..200)
        .map(|i| GnssRow {
            t_s: i as f64 * 0.2,
            vel_ned_m_s: [12.0 + i as f64 * 1e-3, -0.0525906108, 0.169049133],
            lat_deg: Some(31.4999944658 + i as f64 * 1e-7),
            lon_deg: Some(120.4000323857),
            alt_m: (i % 5 != 0).then_some(47.1554),
        })
        .collect();
    for name in ["gnss.csv", "gnss.csv.gz"] {
        let p = dir.path().join(name);
        let mut w = GnssWriter::create(&p, true).expect("c");
        w.write_all(&rows).expect("w");
        w.finish().expect("f");
        let (back, rep) = cascade_ahrs_io::GnssReader::open(&p)
            .expect("o")
            .read_all()
            .expect("r");
        assert_eq!(rep.rows, 200);
        for (a, b) in rows.iter().zip(&back) {
            assert!(rel_close(a.t_s, b.t_s, 10));
            for k in 0..3 {
                assert!(rel_close(a.vel_ned_m_s[k], b.vel_ned_m_s[k], 9));
            }
            assert!((a.lat_deg.expect("lat") - b.lat_deg.expect("lat")).abs() < 1e-9);
            assert_eq!(a.alt_m.is_some(), b.alt_m.is_some());
        }
    }
    // without position columns
    let p = dir.path().join("v.csv");
    let mut w = GnssWriter::create(&p, false).expect("c");
    w.write_all(&rows).expect("w");
    w.finish().expect("f");
    let text = std::fs::read_to_string(&p).expect("read");
    assert!(text.starts_with("t_s,vel_n,vel_e,vel_d\n0,12,-0.0525906108,0.169049133\n"));
    let (back, _) = cascade_ahrs_io::GnssReader::open(&p)
        .expect("o")
        .read_all()
        .expect("r");
    assert!(back
        .iter()
        .all(|g| g.lat_deg.is_none() && g.alt_m.is_none()));
}

#[test]
fn truth_round_trip_plain_and_gz() {
    let dir = tempfile::tempdir().expect("tmp");
    let rows: Vec<TruthRow> = (0..300)
        .map(|i| {
            let valid = i % 7 != 3;
            TruthRow {
                t_s: i as f64 * 0.01,
                q_wxyz: valid.then_some([0.923879533, 0.0, -1e-6 * i as f64, 0.382683432]),
                euler_deg: valid.then_some([0.0, -1.386014, 90.175 + i as f64]),
                movement: Some(i % 2 == 0),
                bgyr_rad_s: Some([-0.00261799388, 0.00436332313, 0.00610865238]),
                earth_rate_rad_s: Some([4.39647186e-05, -4.39647186e-05, -3.81011962e-05]),
            }
        })
        .collect();
    let all = TruthColumns {
        euler: true,
        movement: true,
        bgyr: true,
        earth_rate: true,
    };
    for (name, cols) in [
        ("truth.csv", all),
        ("truth.csv.gz", all),
        ("q.csv", TruthColumns::default()),
    ] {
        let p = dir.path().join(name);
        let mut w = TruthWriter::create(&p, cols).expect("c");
        w.write_all(&rows).expect("w");
        w.finish().expect("f");
        let r = TruthReader::open(&p).expect("o");
        assert_eq!(r.columns(), cols);
        let (back, rep) = r.read_all().expect("r");
        assert_eq!(rep.rows, 300);
        for (a, b) in rows.iter().zip(&back) {
            assert_eq!(a.q_wxyz.is_some(), b.q_wxyz.is_some());
            if let (Some(x), Some(y)) = (a.q_wxyz, b.q_wxyz) {
                for k in 0..4 {
                    assert!(rel_close(x[k], y[k], 9));
                }
            }
            assert_eq!(a.euler_deg.is_some(), b.euler_deg.is_some());
            if cols.movement {
                assert_eq!(a.movement, b.movement);
                assert_eq!(a.bgyr_rad_s, b.bgyr_rad_s);
                assert_eq!(a.earth_rate_rad_s, b.earth_rate_rad_s);
            } else {
                assert_eq!(b.movement, None);
                assert_eq!(b.bgyr_rad_s, None);
            }
        }
    }
}

#[test]
fn shared_recording_round_trips_through_writers() {
    let Some(root) = shared_data(
        "shared_recording_round_trips_through_writers",
        "broad-01-undisturbed-slow-rotation-A",
    ) else {
        return;
    };
    let rec = Recording::open(root.join("broad-01-undisturbed-slow-rotation-A")).expect("open");
    let imu: Vec<ImuRow> = rec
        .imu()
        .expect("imu")
        .take(2000)
        .collect::<Result<_, _>>()
        .expect("rows");
    let dir = tempfile::tempdir().expect("tmp");
    let p = dir.path().join("imu.csv.gz");
    let mut w = ImuWriter::create(&p, true).expect("c");
    w.write_all(&imu).expect("w");
    w.finish().expect("f");
    let (back, _) = ImuReader::open(&p).expect("o").read_all().expect("r");
    // The source has at most 9 significant digits, so the round trip is exact.
    assert_eq!(back, imu);
    // Also byte-identical text for the plain writer.
    let p2 = dir.path().join("imu.csv");
    let mut w = ImuWriter::create(&p2, true).expect("c");
    w.write_all(&imu).expect("w");
    w.finish().expect("f");
    let ours = std::fs::read_to_string(&p2).expect("read");
    let theirs = std::fs::read_to_string(&rec.imu_path).expect("read");
    let n = ours.lines().count();
    assert_eq!(n, 2001);
    for (a, b) in ours.lines().zip(theirs.lines()) {
        assert_eq!(a, b);
    }
}

#[test]
fn columns_by_name_in_any_order_extra_ignored() {
    let dir = tempfile::tempdir().expect("tmp");
    let p = write_file(
        dir.path(),
        "imu.csv",
        b"acc_z,extra,t_s,gyr_z,gyr_y,gyr_x,acc_y,acc_x\n-9.8,foo,0.5,3,2,1,0.2,0.1\n",
    );
    let rows: Vec<ImuRow> = ImuReader::open(&p)
        .expect("o")
        .collect::<Result<_, _>>()
        .expect("r");
    assert_eq!(
        rows,
        vec![ImuRow {
            t_s: 0.5,
            gyr_rad_s: [1.0, 2.0, 3.0],
            acc_m_s2: [0.1, 0.2, -9.8],
            mag: None
        }]
    );
}

#[test]
fn with_faults_tags_rows() {
    let dir = tempfile::tempdir().expect("tmp");
    let p = write_file(
        dir.path(),
        "imu.csv",
        b"t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n0,0,0,0,0,0,-9.8\n0.01,0,0,0,0,0,-9.8\n0.01,0,0,0,0,0,-9.8\n",
    );
    let tags: Vec<TimeFault> = ImuReader::open(&p)
        .expect("o")
        .with_faults()
        .map(|r| r.expect("row").1)
        .collect();
    assert_eq!(
        tags,
        [TimeFault::None, TimeFault::None, TimeFault::Duplicate]
    );
}

#[test]
fn meta_accessors_are_tolerant() {
    let m = cascade_ahrs_io::Meta::parse(r#"{"name": 3, "rates_hz": {"imu": "x"}}"#, "meta.json")
        .expect("parse");
    assert_eq!(m.name(), None);
    assert_eq!(m.imu_rate_hz(), None);
    assert_eq!(m.frames_text(), None);
    assert!(m.quirks().is_empty());
    let m = cascade_ahrs_io::Meta::parse(r#"{"frames": "FRD body"}"#, "meta.json").expect("p");
    assert_eq!(m.frames_text().as_deref(), Some("FRD body"));
    assert_eq!(m.sensor_frame(), None);
}

/// GIVEN an IMU file whose magnetometer column holds a word and a truth file whose roll column
/// does, WHEN they are read whole, THEN the error names the field; WHEN they are read without
/// those columns, THEN every row is read with the same values as the other columns hold, and
/// the columns are `None`.
#[test]
fn columns_a_caller_drops_are_neither_parsed_nor_checked() {
    let dir = tempfile::tempdir().expect("tmp");
    let imu = dir.path().join("imu.csv");
    let mut text = String::from("t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z\n");
    for i in 0..50 {
        let mag = if i == 7 { "loose" } else { "15.5" };
        text.push_str(&format!(
            "{}.01,0.1,0.2,0.3,0.4,0.5,-9.8,{mag},-1e-3,2\n",
            i
        ));
    }
    std::fs::write(&imu, &text).expect("write");
    let err = ImuReader::open(&imu).expect("open").read_all();
    let msg = format!("{}", err.expect_err("a word in mag_x"));
    assert!(
        msg.contains("imu.csv:9:8") && msg.contains("mag_x"),
        "{msg}"
    );
    let r = ImuReader::open(&imu).expect("open").without_mag();
    assert!(!r.has_mag());
    let (rows, rep) = r.read_all().expect("read without mag");
    assert_eq!(rows.len(), 50);
    assert!(rep.is_clean(), "{rep}");
    assert!(rows.iter().all(|r| r.mag.is_none()));
    assert_eq!(rows[7].acc_m_s2, [0.4, 0.5, -9.8]);
    assert_eq!(rows[49].t_s, 49.01);

    let truth = dir.path().join("truth.csv");
    let mut text = String::from("t_s,qw,qx,qy,qz,roll_deg,pitch_deg,yaw_deg\n");
    for i in 0..20 {
        let roll = if i == 3 { "n/a" } else { "0" };
        text.push_str(&format!("{i},1,0,0,0,{roll},0,0\n"));
    }
    std::fs::write(&truth, &text).expect("write");
    let err = TruthReader::open(&truth).expect("open").read_all();
    let msg = format!("{}", err.expect_err("a word in roll_deg"));
    assert!(
        msg.contains("truth.csv:5:6") && msg.contains("roll_deg"),
        "{msg}"
    );
    let (rows, _) = TruthReader::open(&truth)
        .expect("open")
        .without_euler()
        .read_all()
        .expect("read without Euler angles");
    assert_eq!(rows.len(), 20);
    assert!(rows.iter().all(|r| r.euler_deg.is_none()));
    assert_eq!(rows[3].q_wxyz, Some([1.0, 0.0, 0.0, 0.0]));
}

/// The number of rows a plain file holds is estimated from its length (to reserve memory):
/// within a few percent for rows of a steady length; 0 for gzip, whose length says nothing.
#[test]
fn rows_hint_estimates_the_rows_of_a_plain_file() {
    let dir = tempfile::tempdir().expect("tmp");
    for (name, n) in [("a.csv", 20_000), ("b.csv", 40), ("c.csv.gz", 5_000)] {
        let rows = sample_imu(n, true);
        let p = dir.path().join(name);
        let mut w = ImuWriter::create(&p, true).expect("create");
        w.write_all(&rows).expect("write");
        w.finish().expect("finish");
        let r = ImuReader::open(&p).expect("open");
        let hint = r.rows_hint();
        if name.ends_with(".gz") {
            assert_eq!(hint, 0, "{name}");
        } else {
            assert!(
                hint >= n && (hint as f64) < 1.15 * n as f64 + 20.0,
                "{name}: {hint} for {n}"
            );
        }
    }
}
