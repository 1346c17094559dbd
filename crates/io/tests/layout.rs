//! User logs read through a TOML layout.

mod common;

use cascade_ahrs_io::{
    AccelSign, AccelUnit, ColumnRef, GyroUnit, LogLayout, Mount, ReadOptions, TaggedRows, TimeUnit,
    VelFrame,
};
use common::{assert_close, assert_vec_close, fixture, write_file};

const G: f64 = 9.80665;

#[test]
fn example_toml_parses_with_documented_values() {
    let l = LogLayout::from_toml_str(LogLayout::example_toml(), "example.toml").expect("example");
    assert_eq!(l.delimiter.0, b',');
    assert!(l.header);
    assert_eq!(l.comment.map(|c| c.0), Some(b'#'));
    assert_eq!(l.time.column, ColumnRef::Name("timestamp".into()));
    assert_eq!(l.time.unit, TimeUnit::Ms);
    assert_eq!(l.gyro.unit, GyroUnit::DegPerS);
    assert_eq!(l.accel.unit, AccelUnit::G);
    assert_eq!(l.accel.sign, AccelSign::SpecificForce);
    assert_eq!(l.accel.g_m_s2, G);
    assert_eq!(l.mount, Mount::preset("z_up_to_frd").expect("preset"));
    let gnss = l.gnss.as_ref().expect("gnss");
    assert_eq!(gnss.frame, VelFrame::Ned);
    assert!(gnss.file.is_none());
    // Every commented-out alternative also parses when uncommented (mount one at a time).
    for alt in [
        "rpy_deg = [180.0, 0.0, 0.0]",
        "matrix = [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]]",
    ] {
        let text = LogLayout::example_toml().replace("preset = \"z_up_to_frd\"", alt);
        let l2 = LogLayout::from_toml_str(&text, "example.toml").expect(alt);
        assert_eq!(l2.mount, l.mount, "{alt}");
    }
    let text: String = LogLayout::example_toml()
        .replace("# file = ", "file = ")
        .replace("# delimiter = ", "delimiter = ")
        .replace("# header = ", "header = ")
        .replace("# comment = ", "comment = ")
        .replace("# skip_lines = ", "skip_lines = ")
        .replace("# [gnss.time]", "[gnss.time]")
        .replace("# column = \"t\"", "column = \"t\"")
        .replace("# unit = \"s\"", "unit = \"s\"")
        .replace("# offset_s = 0.0", "offset_s = 0.0");
    let l3 = LogLayout::from_toml_str(&text, "example.toml").expect("gnss file variant");
    let g3 = l3.gnss.expect("gnss");
    assert_eq!(g3.file.as_deref(), Some(std::path::Path::new("gps.csv")));
    assert_eq!(g3.time.expect("time").column, ColumnRef::Name("t".into()));
}

#[test]
fn second_example_file_parses() {
    let text = include_str!("../examples/layout_headerless.toml");
    let l = LogLayout::from_toml_str(text, "layout_headerless.toml").expect("parse");
    assert!(!l.header);
    assert_eq!(l.delimiter.0, b';');
    assert_eq!(l.skip_lines, 1);
    assert_eq!(l.accel.sign, AccelSign::Gravity);
}

#[test]
fn zup_log_in_deg_s_and_g_gives_frd_si() {
    let layout = LogLayout::from_file(fixture("user_log_zup.toml")).expect("layout");
    let log = layout.read_all(fixture("user_log_zup.csv")).expect("read");
    let d = std::f64::consts::PI / 180.0;
    assert_eq!(log.imu.len(), 4);
    let r0 = &log.imu[0];
    assert_close(r0.t_s, 0.0, 1e-12, "t0");
    // z-up sensor level at rest reads +1 g on z → FRD specific force [0, 0, -g].
    assert_vec_close(&r0.acc_m_s2, &[0.0, 0.0, -G], 1e-12, "acc0");
    assert_vec_close(&r0.gyr_rad_s, &[10.0 * d, 0.0, 0.0], 1e-12, "gyr0");
    assert!(r0.mag.is_none());
    let r1 = &log.imu[1];
    assert_close(r1.t_s, 0.010, 1e-12, "t1");
    assert_vec_close(&r1.gyr_rad_s, &[0.0, -20.0 * d, 0.0], 1e-12, "gyr1");
    assert_vec_close(&r1.acc_m_s2, &[0.5 * G, 0.0, -G], 1e-12, "acc1");
    let r2 = &log.imu[2];
    assert_vec_close(&r2.gyr_rad_s, &[0.0, 0.0, 30.0 * d], 1e-12, "gyr2");
    assert_vec_close(&r2.acc_m_s2, &[0.0, 0.5 * G, -G], 1e-12, "acc2");
    let r3 = &log.imu[3];
    assert_vec_close(&r3.acc_m_s2, &[0.0, 0.0, G], 1e-12, "acc3 (upside down)");
    // GNSS from the same file, rows with empty velocity carry none.
    assert_eq!(log.gnss.len(), 2);
    assert_close(log.gnss[0].t_s, 0.010, 1e-12, "gnss t0");
    assert_vec_close(&log.gnss[0].vel_ned_m_s, &[1.5, -0.5, 0.25], 1e-12, "v0");
    assert_close(log.gnss[1].t_s, 0.030, 1e-12, "gnss t1");
    let rep = log.gnss_report.expect("gnss report");
    assert_eq!(rep.rows, 2);
    assert!(log.imu_report.is_clean(), "{}", log.imu_report);
}

#[test]
fn headerless_semicolon_log_with_separate_enu_gnss() {
    let layout = LogLayout::from_toml_str(
        include_str!("../examples/layout_headerless.toml"),
        "layout_headerless.toml",
    )
    .expect("layout");
    let imu_path = fixture("headerless/imu.txt");
    assert_eq!(
        layout.gnss_path(&imu_path).expect("gnss path"),
        fixture("headerless/gps.txt")
    );
    let log = layout.read_all(&imu_path).expect("read");
    assert_eq!(log.imu.len(), 3);
    let g = 9.81;
    // Gravity convention: +1 g on z (down) → specific force -g on z; yaw 90° mount:
    // body = Rz(90) sensor: [x, y, z] → [-y, x, z].
    let r0 = &log.imu[0];
    assert_close(r0.t_s, 0.0, 1e-12, "t0");
    assert_vec_close(&r0.acc_m_s2, &[0.0, 0.0, -g], 1e-12, "acc0");
    assert_vec_close(&r0.gyr_rad_s, &[-0.02, 0.01, 0.03], 1e-12, "gyr0");
    assert_close(log.imu[1].t_s, 0.01, 1e-12, "t1");
    let r2 = &log.imu[2];
    assert_close(r2.t_s, 0.02, 1e-12, "t2");
    assert_vec_close(&r2.acc_m_s2, &[0.0, -0.1 * g, -g], 1e-12, "acc2");
    // ENU → NED
    assert_eq!(log.gnss.len(), 2);
    assert_vec_close(&log.gnss[0].vel_ned_m_s, &[2.0, 1.0, -0.5], 1e-12, "v0");
    assert_vec_close(&log.gnss[1].vel_ned_m_s, &[2.5, 1.5, 0.5], 1e-12, "v1");
    assert_close(log.gnss[1].t_s, 0.2, 1e-12, "gnss t1");
}

#[test]
fn gravity_sign_matrix_mount_mag_and_time_units() {
    let text = r#"
delimiter = "tab"
[time]
column = "t"
unit = "ns"
offset_s = 2.5
[gyro]
columns = ["wx", "wy", "wz"]
[accel]
columns = ["fx", "fy", "fz"]
sign = "gravity"
[mag]
columns = ["mx", "my", "mz"]
scale = 0.1
[mount]
matrix = [[0, 1, 0], [1, 0, 0], [0, 0, -1]]
"#;
    let layout = LogLayout::from_toml_str(text, "l.toml").expect("layout");
    assert_eq!(layout.mount, Mount::preset("rfu_to_frd").expect("preset"));
    let data = "t\twx\twy\twz\tfx\tfy\tfz\tmx\tmy\tmz\n1000000000\t0.1\t0.2\t0.3\t1\t2\t-9.8\t10\t20\t30\n2000000000\t0\t0\t0\t0\t0\t0\t\t\t\n";
    let (rows, rep) = layout
        .imu_from_reader(
            std::io::Cursor::new(data),
            "log.tsv",
            &ReadOptions::default(),
        )
        .expect("open")
        .read_all()
        .expect("read");
    assert_eq!(rep.rows, 2);
    let r = &rows[0];
    assert_close(r.t_s, 3.5, 1e-12, "t");
    assert_vec_close(&r.gyr_rad_s, &[0.2, 0.1, -0.3], 1e-12, "gyr");
    // gravity sign: negate, then mount
    assert_vec_close(&r.acc_m_s2, &[-2.0, -1.0, -9.8], 1e-12, "acc");
    assert_vec_close(&r.mag.expect("mag"), &[2.0, 1.0, -3.0], 1e-12, "mag");
    assert!(rows[1].mag.is_none());
}

#[test]
fn rpy_mount_matches_presets() {
    let m = Mount::from_rpy_deg(180.0, 0.0, 0.0);
    assert_eq!(m, Mount::preset("z_up_to_frd").expect("p"));
    assert_eq!(Mount::from_rpy_deg(0.0, 0.0, 0.0), Mount::identity());
    // yaw 90: sensor x → body y
    let v = Mount::from_rpy_deg(0.0, 0.0, 90.0).apply([1.0, 0.0, 0.0]);
    assert_vec_close(&v, &[0.0, 1.0, 0.0], 1e-15, "yaw90");
    // pitch 90: sensor x → body -z (nose up)
    let v = Mount::from_rpy_deg(0.0, 90.0, 0.0).apply([1.0, 0.0, 0.0]);
    assert_vec_close(&v, &[0.0, 0.0, -1.0], 1e-15, "pitch90");
    assert!(Mount::from_matrix(Mount::from_rpy_deg(10.0, -20.0, 30.0).matrix).is_ok());
}

#[test]
fn layout_time_faults_are_counted() {
    let layout = LogLayout::from_toml_str(
        "header = false\ncomment = \"%\"\n[time]\ncolumn = 0\nunit = \"ms\"\n[gyro]\ncolumns = [1,2,3]\n[accel]\ncolumns = [4,5,6]\n",
        "l.toml",
    )
    .expect("layout");
    let dir = tempfile::tempdir().expect("tmp");
    let p = write_file(
        dir.path(),
        "log.csv",
        b"% start\n0,0,0,0,0,0,-9.8\n10,0,0,0,0,0,-9.8\n10,0,0,0,0,0,-9.8\n5,0,0,0,0,0,-9.8\n20,0,0,0,0,0,nan\n100,0,0,0,0,0,-9.8\n",
    );
    let (rows, rep) = layout
        .imu_reader(&p)
        .expect("open")
        .read_all()
        .expect("read");
    assert_eq!(rows.len(), 6);
    assert_eq!(rep.duplicates, 1);
    assert_eq!(rep.repeated, 1);
    assert_eq!(rep.non_increasing, 2);
    assert_eq!(rep.gaps, 1);
    assert_eq!(rep.non_finite, 1);
    assert_eq!(
        rep.faults.first(),
        Some(&(4, cascade_ahrs_io::TimeFault::Duplicate))
    );
}
