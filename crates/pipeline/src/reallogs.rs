//! Logs from real systems read directly: PX4 ULog (IMU, GNSS, EKF2 attitude as the
//! reference), u-blox UBX (GNSS from NAV-PVT; with the ESF-RAW / ESF-MEAS samples of a
//! dead-reckoning module also the IMU, and the receiver's NAV-ATT / HNR-ATT as the reference),
//! NMEA 0183 (GNSS), and a GNSS file of another format joined to an IMU log through a clock
//! offset.

use crate::error::{bail, Result};
use crate::logs::{median_dt, Loaded, LogFormat, Source};
use crate::replay::{GnssIn, ImuIn};
use anyhow::Context;
use cascade_ahrs_eval::Matching;
use cascade_ahrs_io::{
    read_nmea, read_ubx, read_ulog, GnssRow, ImuRow, Mount, ReadOptions, ReadReport,
};
use std::path::Path;

/// The label of PX4's onboard estimate used as the reference of ULog files.
pub const PX4_EKF2: &str = "px4-ekf2";
/// The label of a u-blox receiver's own fused attitude (NAV-ATT) used as the reference of
/// UBX files.
pub const UBLOX_NAV_ATT: &str = "ublox-nav-att";
/// The same from HNR-ATT (the high-rate output of u-blox M8 dead-reckoning modules).
pub const UBLOX_HNR_ATT: &str = "ublox-hnr-att";

fn gnss_in(rows: &[GnssRow], offset_s: f64) -> Vec<GnssIn> {
    rows.iter()
        .map(|g| GnssIn {
            t_s: g.t_s + offset_s,
            vel_ned_m_s: g.vel_ned_m_s,
        })
        .collect()
}

/// IMU rows through the sensor-to-body mount.
fn mounted_imu(rows: &[ImuRow], mount: &Mount) -> Vec<ImuIn> {
    rows.iter()
        .map(|r| ImuIn {
            t_s: r.t_s,
            gyr_rad_s: mount.apply(r.gyr_rad_s),
            acc_m_s2: mount.apply(r.acc_m_s2),
        })
        .collect()
}

/// Read a log file of a direct format as a whole source.
pub fn load_log(path: &Path, fmt: LogFormat, src: &Source) -> Result<Loaded> {
    match fmt {
        LogFormat::Ulog => load_ulog(path, src),
        LogFormat::Nmea => bail!(
            "{}: an NMEA file holds GNSS only: give the IMU log as the input and the NMEA file with --gnss",
            path.display()
        ),
        LogFormat::Ubx => load_ubx(path, src),
        LogFormat::Recording => bail!("{}: not a log file", path.display()),
    }
}

fn load_ulog(path: &Path, src: &Source) -> Result<Loaded> {
    let d = read_ulog(path, &src.ulog).with_context(|| format!("reading {}", path.display()))?;
    let mount = crate::logs::mount_of(src.mount.as_deref())?;
    let imu = mounted_imu(&d.imu, &mount);
    let usable = d.usable_gnss();
    let mut notes = vec![format!(
        "{}: IMU from {} ({} samples), {} of {} GNSS fixes usable (velocity valid, 3-D fix), reference {} ({} rows of vehicle_attitude)",
        path.display(),
        d.imu_topic,
        d.imu.len(),
        usable.len(),
        d.gnss.len(),
        PX4_EKF2,
        d.attitude.len()
    )];
    let drop = d.dropout_summary();
    if !drop.is_empty() {
        notes.push(drop);
    }
    if d.unknown_records > 0 {
        notes.push(format!(
            "{}: {} records of unknown type skipped",
            path.display(),
            d.unknown_records
        ));
    }
    let nominal_dt_s = median_dt(imu.iter().map(|s| s.t_s))
        .with_context(|| format!("{}: fewer than two increasing timestamps", path.display()))?;
    let mut reports = vec![d.imu_report.clone()];
    reports.extend(d.gnss_report.clone());
    let truth = (!d.attitude.is_empty()).then(|| d.attitude.clone());
    Ok(Loaded {
        name: path.file_name().map_or_else(
            || path.display().to_string(),
            |n| n.to_string_lossy().into(),
        ),
        imu,
        gnss: gnss_in(&usable, 0.0),
        truth,
        nominal_dt_s,
        reports,
        frd_like: true,
        mount,
        reference: Some(PX4_EKF2.into()),
        // EKF2 publishes on its own stamps: interpolate the estimate between IMU samples
        matching: Matching::Linear {
            max_gap_s: (5.0 * nominal_dt_s).max(0.02),
        },
        notes,
        fault: None,
        true_mount_yaw_rad: None,
    })
}

/// A UBX file as the whole input: IMU from ESF-RAW / ESF-MEAS (its clock fitted to the
/// NAV-PVT time axis, see `cascade_ahrs_io::read_ubx`), GNSS from NAV-PVT, the receiver's
/// NAV-ATT / HNR-ATT as the reference. The ESF axes are the IMU's, FRD when the module is
/// mounted aligned with the vehicle; `--mount` rotates them otherwise.
fn load_ubx(path: &Path, src: &Source) -> Result<Loaded> {
    let d = read_ubx(path, &ReadOptions::default())
        .with_context(|| format!("reading {}", path.display()))?;
    if d.imu.is_empty() {
        let esf = d.esf_raw_frames + d.esf_meas_frames;
        bail!(
            "{}: no ESF-RAW or ESF-MEAS IMU samples{} (u-blox dead-reckoning modules such as the ZED-F9R or NEO-M8L/U log them): give the IMU log as the input and the UBX file with --gnss",
            path.display(),
            if esf > 0 {
                format!(
                    " ({esf} ESF frames, {} partial samples, none with all six gyro and accelerometer axes)",
                    d.esf_partial_dropped
                )
            } else {
                String::new()
            }
        );
    }
    let mount = crate::logs::mount_of(src.mount.as_deref())?;
    let imu = mounted_imu(&d.imu_rows(), &mount);
    let usable = d.usable();
    let mut notes = d.esf_summary();
    if let Some(m) = &src.mount {
        notes.push(format!(
            "{}: mount {m} applied to the ESF axes",
            path.display()
        ));
    }
    let reference = match d.attitude_message {
        Some("HNR-ATT") => Some(UBLOX_HNR_ATT),
        Some(_) => Some(UBLOX_NAV_ATT),
        None => None,
    };
    notes.push(format!(
        "{}: {} of {} NAV-PVT fixes usable (3-D fix, gnssFixOK); reference {}",
        path.display(),
        usable.len(),
        d.gnss.len(),
        match (reference, d.attitude_message) {
            (Some(r), Some(m)) => format!(
                "{r} ({} rows of {m}: the receiver's own fused attitude of the vehicle frame)",
                d.attitude.len()
            ),
            _ => "none (no NAV-ATT or HNR-ATT frames)".to_owned(),
        }
    ));
    if d.other_frames > 0 || d.skipped_bytes > 0 {
        notes.push(format!(
            "{}: {} frames of other messages and {} bytes outside frames skipped",
            path.display(),
            d.other_frames,
            d.skipped_bytes
        ));
    }
    let nominal_dt_s = median_dt(imu.iter().map(|s| s.t_s))
        .with_context(|| format!("{}: fewer than two increasing timestamps", path.display()))?;
    let truth = (!d.attitude.is_empty()).then(|| d.attitude.clone());
    Ok(Loaded {
        name: path.file_name().map_or_else(
            || path.display().to_string(),
            |n| n.to_string_lossy().into(),
        ),
        imu,
        gnss: gnss_in(&usable, 0.0),
        truth,
        nominal_dt_s,
        reports: vec![d.imu_report.clone(), d.gnss_report.clone()],
        frd_like: true,
        mount,
        reference: reference.map(Into::into),
        // NAV-ATT comes on the GNSS epochs: interpolate the estimate between IMU samples
        matching: Matching::Linear {
            max_gap_s: (5.0 * nominal_dt_s).max(0.02),
        },
        notes,
        fault: None,
        true_mount_yaw_rad: None,
    })
}

/// Read the GNSS velocity of a file of a direct format, its times moved by the source's
/// clock offset.
pub fn read_gnss_file(
    path: &Path,
    fmt: LogFormat,
    src: &Source,
) -> Result<(Vec<GnssIn>, ReadReport)> {
    match fmt {
        LogFormat::Ulog => {
            let d = read_ulog(path, &src.ulog)
                .with_context(|| format!("reading {}", path.display()))?;
            let rep = d.gnss_report.clone().unwrap_or_default();
            Ok((gnss_in(&d.usable_gnss(), src.gnss_offset_s), rep))
        }
        LogFormat::Nmea => {
            let d = read_nmea(path, &ReadOptions::default())
                .with_context(|| format!("reading {}", path.display()))?;
            let usable = d.usable();
            eprintln!(
                "{}: {} NMEA epochs, {} usable (fix, speed and course), {} RMC/GGA without a time of fix; horizontal velocity only; times UTC s of day + {} s",
                path.display(),
                d.fixes.len(),
                usable.len(),
                d.untimed_sentences,
                src.gnss_offset_s
            );
            Ok((gnss_in(&usable, src.gnss_offset_s), d.report))
        }
        LogFormat::Ubx => {
            let d = read_ubx(path, &ReadOptions::default())
                .with_context(|| format!("reading {}", path.display()))?;
            let usable = d.usable();
            eprintln!(
                "{}: {} NAV-PVT fixes, {} usable (3-D fix, gnssFixOK), {} attitude rows, {} other frames, {} bytes outside frames; times GPS s of week (roll-over unwrapped) + {} s",
                path.display(),
                d.gnss.len(),
                usable.len(),
                d.attitude.len(),
                d.other_frames,
                d.skipped_bytes,
                src.gnss_offset_s
            );
            Ok((gnss_in(&usable, src.gnss_offset_s), d.gnss_report))
        }
        LogFormat::Recording => bail!("{}: not a GNSS log file", path.display()),
    }
}

/// Replace a loaded log's GNSS with the source's `--gnss` file, when one is given.
pub fn replace_gnss(l: &mut Loaded, src: &Source) -> Result<()> {
    let Some(g) = &src.gnss else {
        return Ok(());
    };
    let (v, rep) = crate::logs::read_gnss(g, src)?;
    l.gnss = v;
    l.reports.push(rep);
    Ok(())
}

// The UBX writer of the io tests: valid frames, a simulated recording as a u-blox receiver
// logs it.
#[cfg(test)]
#[path = "../../io/tests/ubx_writer/mod.rs"]
mod ubx_writer;

#[cfg(test)]
mod tests {
    use super::ubx_writer::{frame, nav_pvt, write_sim, Receiver};
    use super::*;
    use crate::logs::{estimate, load, Loaded};
    use cascade_ahrs::Params;
    use cascade_ahrs_io::Mount;
    use cascade_ahrs_sim::{simulate, Profile, Scenario, SimConfig};

    /// A scratch folder under the system's temporary directory, removed on drop.
    struct Scratch(std::path::PathBuf);
    impl Scratch {
        fn new(name: &str) -> Self {
            let p = std::env::temp_dir().join(format!(
                "cascade-ahrs-reallogs-{name}-{}",
                std::process::id()
            ));
            std::fs::create_dir_all(&p).unwrap_or_else(|e| panic!("{e}"));
            Scratch(p)
        }
        fn write(&self, name: &str, b: &[u8]) -> std::path::PathBuf {
            let p = self.0.join(name);
            std::fs::write(&p, b).unwrap_or_else(|e| panic!("{e}"));
            p
        }
    }
    impl Drop for Scratch {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    fn wrap_deg(d: f64) -> f64 {
        (d + 180.0).rem_euclid(360.0) - 180.0
    }

    /// GIVEN the simulated S2 flight written as a u-blox receiver logs it (ESF-RAW with ms tags
    /// on a clock 15 ppm fast, NAV-PVT, NAV-ATT from the truth), WHEN loaded as the whole input
    /// (by extension, and by `--format ubx` under another name) and run, THEN the times are
    /// the recording's within 1 ms, the attitude that of the run on the recording itself
    /// within a bound the quantisation explains (see the comment at the bound), and the
    /// reference is labelled `ublox-nav-att`.
    #[test]
    fn ubx_with_esf_runs_like_the_recording() {
        let run = simulate(&SimConfig::new(Scenario::S2, Profile::Consumer, 2));
        let rx = Receiver {
            drift_ppm: 15.0,
            temperature: true,
            ..Receiver::default()
        };
        let w = write_sim(&run, &rx);
        let dir = Scratch::new("run");
        let p = dir.write("sim_s2.ubx", &w.bytes);
        let l = load(&Source {
            recording: Some(p),
            ..Source::default()
        })
        .unwrap_or_else(|e| panic!("{e:#}"));
        let p2 = dir.write("sim_s2.bin", &w.bytes);
        let l2 = load(&Source {
            recording: Some(p2),
            format: Some(LogFormat::Ubx),
            ..Source::default()
        })
        .unwrap_or_else(|e| panic!("{e:#}"));
        assert_eq!(l2.imu.len(), l.imu.len());
        assert_eq!(l.reference.as_deref(), Some(UBLOX_NAV_ATT));
        assert_eq!(l.imu.len(), run.imu.len());
        assert_eq!(l.gnss.len(), run.gnss.len());
        assert_eq!(l.truth.as_ref().map(Vec::len), Some(run.gnss.len()));
        let notes = l.notes.join("\n");
        assert!(
            notes.contains("ESF-RAW clock") && notes.contains("ublox-nav-att"),
            "{notes}"
        );
        let rec = Loaded {
            name: "s2".into(),
            imu: crate::simrun::imu_of(&run).collect(),
            gnss: crate::simrun::gnss_of(&run).collect(),
            truth: None,
            nominal_dt_s: run.dt_s,
            reports: Vec::new(),
            frd_like: true,
            mount: Mount::identity(),
            fault: None,
            true_mount_yaw_rad: None,
            reference: None,
            matching: cascade_ahrs_eval::Matching::default(),
            notes: Vec::new(),
        };
        let p = Params::default();
        let (a, _) = estimate(&l, p).unwrap_or_else(|e| panic!("{e:#}"));
        let (b, _) = estimate(&rec, p).unwrap_or_else(|e| panic!("{e:#}"));
        // the recording with every GNSS fix applied one IMU sample later
        let late = Loaded {
            gnss: rec
                .gnss
                .iter()
                .map(|g| GnssIn {
                    t_s: g.t_s + 0.5 * run.dt_s,
                    ..*g
                })
                .collect(),
            imu: rec.imu.clone(),
            name: "s2-late".into(),
            reports: Vec::new(),
            notes: Vec::new(),
            truth: None,
            ..rec
        };
        let (c, _) = estimate(&late, p).unwrap_or_else(|e| panic!("{e:#}"));
        assert_eq!((a.len(), c.len()), (b.len(), b.len()));
        let t_err = a
            .iter()
            .zip(&b)
            .fold(0.0f64, |m, (x, y)| m.max((x.t_s - w.itow0_s - y.t_s).abs()));
        assert!(t_err <= 1e-3, "{t_err}");
        let ubx = attitude_difference(&a, &b);
        let bound = attitude_difference(&c, &b);
        eprintln!(
            "UBX vs recording: times within {:.3} ms; max difference roll {:.4}, pitch {:.4}, heading {:.4} deg ({} heading-initialisation samples apart); every fix one sample late: {:.4}, {:.4}, {:.4} deg",
            t_err * 1e3,
            ubx.0[0],
            ubx.0[1],
            ubx.0[2],
            ubx.1,
            bound.0[0],
            bound.0[1],
            bound.0[2]
        );
        // The bound. The ESF values are the recording's within ½ LSB (1.2e-6 rad/s, 4.9e-4
        // m/s²; alone they change the attitude by < 0.002°). The times are within 1 ms (ms
        // tags), which moves a GNSS fix whose epoch is a sample's stamp in the recording to
        // the next sample when that sample comes out a fraction of a ms early (the replay
        // applies a fix after the first sample at or after it): at most every fix one IMU
        // sample later, the difference of the `late` run. So: that difference plus 0.01° for
        // the quantisation and the direct effect of the time error (8.7 °/s at most × 1 ms).
        // A heading initialisation one sample later makes the heading of that one sample
        // differ by the whole initial correction: such samples are left out (at most one).
        assert!(ubx.1 <= 1, "{}", ubx.1);
        for k in 0..3 {
            assert!(ubx.0[k] <= bound.0[k] + 0.01, "{ubx:?} {bound:?}");
        }
        // (roll and pitch move by up to 0.11° in the first 2 s: the adaptive noise's GNSS
        // floor switches from the whole GNSS acceleration to what no turn explains when the
        // heading initialises, a sample later with the late fixes; 0.02° after that)
        assert!(
            bound.0[2] < 0.5 && bound.0[0] < 0.15 && bound.0[1] < 0.15,
            "{bound:?}"
        );
    }

    /// The largest roll, pitch and heading differences (deg) between two runs over the
    /// samples where both or neither have the heading initialised, and the number of samples
    /// where one has and the other has not.
    fn attitude_difference(
        a: &[crate::replay::EstOut],
        b: &[crate::replay::EstOut],
    ) -> ([f64; 3], usize) {
        let init = cascade_ahrs::Flags::HEADING_INITIALISED;
        let mut m = [0.0f64; 3];
        let mut apart = 0;
        for (x, y) in a.iter().zip(b) {
            if x.has(init) != y.has(init) {
                apart += 1;
                continue;
            }
            let d = [
                x.roll_rad - y.roll_rad,
                x.pitch_rad - y.pitch_rad,
                x.yaw_rad - y.yaw_rad,
            ];
            for k in 0..3 {
                m[k] = m[k].max(wrap_deg(d[k].to_degrees()).abs());
            }
        }
        (m, apart)
    }

    /// A UBX file without ESF frames as the whole input: an error naming the file.
    #[test]
    fn ubx_without_esf_is_a_clear_error() {
        let dir = Scratch::new("noesf");
        let mut b = Vec::new();
        for k in 0..10u32 {
            b.extend(frame(
                0x01,
                0x07,
                &nav_pvt(1000 + 200 * k, 3, true, [1000, 0, 0], 100, [0, 0], 0),
            ));
        }
        let p = dir.write("gnss_only.ubx", &b);
        let e = load(&Source {
            recording: Some(p),
            ..Source::default()
        })
        .err()
        .unwrap_or_else(|| panic!("must fail"));
        let e = format!("{e:#}");
        assert!(
            e.contains("gnss_only.ubx")
                && e.contains("no ESF-RAW or ESF-MEAS")
                && e.contains("--gnss"),
            "{e}"
        );
    }
}
