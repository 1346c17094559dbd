//! `run` streams the IMU rows and the GNSS fixes of a recording (issue 11: peak memory
//! independent of the log's length): the estimate is the one of the whole-file replay,
//! byte for byte, the GNSS report counts the whole file, and a malformed GNSS row is an
//! error wherever it is, also after the last IMU sample.

use cascade_ahrs::Params;
use cascade_ahrs_io::EstimateWriter;
use cascade_ahrs_pipeline::evaluate;
use cascade_ahrs_pipeline::logs::{self, Source};
use cascade_ahrs_pipeline::replay;
use std::io::Read;
use std::path::{Path, PathBuf};

fn recording() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../data/s2-consumer-seed1-130s")
}

fn gunzip(path: &Path) -> String {
    let f = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut s = String::new();
    flate2::read::GzDecoder::new(f)
        .read_to_string(&mut s)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    s
}

/// The estimate CSV of the whole-file path (`logs::load`, then the replay).
fn whole_file_estimate(src: &Source, out: &Path) {
    let l = logs::load(src).unwrap_or_else(|e| panic!("{e:#}"));
    let (rows, _) = logs::estimate(&l, Params::default()).unwrap_or_else(|e| panic!("{e:#}"));
    let mut w = EstimateWriter::create(out).unwrap_or_else(|e| panic!("{e}"));
    for r in &rows {
        w.write_row(&r.to_row()).unwrap_or_else(|e| panic!("{e}"));
    }
    w.finish().unwrap_or_else(|e| panic!("{e}"));
}

/// `run` (streamed) on `src` into `dir`, checked byte for byte against the whole-file path.
fn streamed_equals_whole(src: &Source, dir: &Path) -> evaluate::RunOutcome {
    let streamed = dir.join("streamed.csv");
    let r = evaluate::run(src, Params::default(), &streamed).unwrap_or_else(|e| panic!("{e:#}"));
    let whole = dir.join("whole.csv");
    whole_file_estimate(src, &whole);
    let (a, b) = (std::fs::read(&streamed), std::fs::read(&whole));
    assert!(
        a.is_ok() && a.as_ref().ok() == b.as_ref().ok(),
        "estimates differ"
    );
    r
}

#[test]
fn streamed_run_equals_the_whole_file_replay() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let src = Source {
        recording: Some(recording()),
        ..Source::default()
    };
    let r = streamed_equals_whole(&src, dir.path());
    assert!(r.summary.gnss_used > 0, "{:?}", r.summary);
    // the IMU report, then the GNSS report, as before
    assert_eq!(r.reports.len(), 2);
    assert!(
        r.reports[1].file.ends_with("gnss.csv.gz"),
        "{:?}",
        r.reports[1]
    );
    let fixes = gunzip(&recording().join("gnss.csv.gz")).lines().count() as u64 - 1;
    assert_eq!(r.reports[1].rows, fixes);
}

#[test]
fn gnss_rows_after_the_imu_are_read_and_checked() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let text = gunzip(&recording().join("gnss.csv.gz"));
    let n = text.lines().count() as u64 - 1;
    let fields = text.lines().next().map_or(0, |h| h.split(',').count());
    let tail = |t: &str, v: &str| {
        let mut row = vec![t.to_string(), v.to_string(), "0".into(), "0".into()];
        row.resize(fields, String::new());
        row.join(",") + "\n"
    };
    // two fixes long after the IMU's end (one of them backwards), one non-finite
    let extra = text.clone() + &tail("1e6", "1") + &tail("5", "1") + &tail("2e6", "nan");
    let gnss = dir.path().join("gnss.csv");
    std::fs::write(&gnss, &extra).unwrap_or_else(|e| panic!("{e}"));
    let src = Source {
        imu: Some(recording().join("imu.csv.gz")),
        gnss: Some(gnss.clone()),
        ..Source::default()
    };
    let out = dir.path().join("est.csv");
    let r = evaluate::run(&src, Params::default(), &out).unwrap_or_else(|e| panic!("{e:#}"));
    let rep = &r.reports[1];
    assert_eq!(rep.rows, n + 3, "{rep}");
    assert_eq!((rep.non_increasing, rep.non_finite), (1, 1), "{rep}");
    let whole = dir.path().join("whole.csv");
    whole_file_estimate(&src, &whole);
    assert!(std::fs::read(&out).ok() == std::fs::read(&whole).ok());

    // a malformed row after the last IMU sample is still an error
    let bad = extra + "7e6,1\n";
    std::fs::write(&gnss, bad).unwrap_or_else(|e| panic!("{e}"));
    let err = evaluate::run(&src, Params::default(), &out).err();
    let msg = err.map(|e| format!("{e:#}")).unwrap_or_default();
    assert!(
        msg.contains("reading the GNSS log") && msg.contains(&format!(":{}:", n + 5)),
        "{msg}"
    );
}

/// The replay holds at most one fix ahead of the IMU: a GNSS stream that counts how far
/// it has been read is never more than one fix past the IMU's time.
#[test]
fn the_replay_reads_gnss_one_fix_ahead() {
    let imu = (0..1000).map(|k| replay::ImuIn {
        t_s: k as f64 * 0.01,
        gyr_rad_s: [0.0; 3],
        acc_m_s2: [0.0, 0.0, -9.80665],
    });
    let read = std::cell::Cell::new(0usize);
    let gnss = (0..100)
        .map(|k| replay::GnssIn {
            t_s: k as f64 * 0.1 + 0.005,
            vel_ned_m_s: [5.0, 0.0, 0.0],
        })
        .inspect(|_| read.set(read.get() + 1));
    let mut est = cascade_ahrs::Estimator::<f64>::new(Params::default(), 0.01)
        .unwrap_or_else(|e| panic!("{e}"));
    replay::run(&mut est, imu, gnss, |t, _| {
        // fixes at or before t, plus the one peeked at
        let due = ((t - 0.005) / 0.1).floor() as i64 + 1;
        assert!(
            read.get() as i64 <= due.max(0) + 1,
            "t {t}: {} read",
            read.get()
        );
    });
}

/// A user log described by a TOML layout (no GNSS columns) with a separate recording-layout
/// GNSS file: `run` streams that file's fixes, as the whole-file path (`logs::load`) does.
#[test]
fn a_layout_log_takes_the_gnss_file_given_beside_it() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let imu = dir.path().join("imu.csv");
    std::fs::write(&imu, gunzip(&recording().join("imu.csv.gz"))).unwrap_or_else(|e| panic!("{e}"));
    let layout = dir.path().join("layout.toml");
    std::fs::write(
        &layout,
        "[time]\ncolumn = \"t_s\"\n[gyro]\ncolumns = [\"gyr_x\", \"gyr_y\", \"gyr_z\"]\n\
         [accel]\ncolumns = [\"acc_x\", \"acc_y\", \"acc_z\"]\n",
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let src = Source {
        imu: Some(imu),
        layout: Some(layout),
        gnss: Some(recording().join("gnss.csv.gz")),
        ..Source::default()
    };
    let r = streamed_equals_whole(&src, dir.path());
    assert!(r.summary.gnss_used > 0, "{:?}", r.summary);
    let fixes = gunzip(&recording().join("gnss.csv.gz")).lines().count() as u64 - 1;
    assert!(
        r.reports
            .iter()
            .any(|rep| rep.file.ends_with("gnss.csv.gz") && rep.rows == fixes),
        "{:?}",
        r.reports
    );
}
