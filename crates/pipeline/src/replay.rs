//! Feed an IMU stream and a GNSS stream, merged by time, through the estimator.

use cascade_ahrs::heading_aid::HeadingAid;
use cascade_ahrs::{Estimator, Flags, GnssOutcome, GnssReject, Params, Real};

/// One IMU sample in SI units, sensor frame.
#[derive(Clone, Copy, Debug)]
pub struct ImuIn {
    pub t_s: f64,
    pub gyr_rad_s: [f64; 3],
    pub acc_m_s2: [f64; 3],
}

/// One GNSS velocity fix, NED.
#[derive(Clone, Copy, Debug)]
pub struct GnssIn {
    pub t_s: f64,
    pub vel_ned_m_s: [f64; 3],
}

/// The estimator output after one IMU sample, SI units.
#[derive(Clone, Copy, Debug, Default)]
pub struct EstOut {
    pub t_s: f64,
    pub roll_rad: f64,
    pub pitch_rad: f64,
    pub yaw_rad: f64,
    pub roll_sigma_rad: f64,
    pub pitch_sigma_rad: f64,
    pub yaw_sigma_rad: f64,
    pub bias_rad_s: [f64; 3],
    pub bias_sigma_rad_s: [f64; 3],
    pub down_sensor: [f64; 3],
    pub accel_ext_m_s2: [f64; 3],
    /// Mount yaw, heading − GNSS course ([`Estimator::mount_yaw_rad`]: the prior while not
    /// estimated), rad.
    pub mount_yaw_rad: f64,
    /// Its 1σ, rad.
    pub mount_yaw_sigma_rad: f64,
    pub adaptive_noise_m2_s4: f64,
    pub flags: u32,
}

impl EstOut {
    pub fn has(&self, f: Flags) -> bool {
        Flags(self.flags).contains(f)
    }
}

/// Totals of one replay.
#[derive(Clone, Copy, Debug, Default)]
pub struct ReplaySummary {
    pub imu_samples: u64,
    pub skipped: u64,
    pub gaps: u64,
    pub gnss_used: u64,
    pub gnss_rejected: u64,
    /// The fixes of this replay that were rejected, by reason. The other totals are the
    /// estimator's counters, from its creation: for an estimator that starts with the
    /// replay, as in `run` and `eval`, these add up to `gnss_rejected`.
    pub gnss_rejections: GnssRejections,
    pub bias_updates: u64,
    /// The final mount yaw and its 1σ, rad, when the heading aid has estimated one
    /// ([`estimated_mount_yaw`]).
    pub mount_yaw_rad: Option<[f64; 2]>,
}

/// GNSS fixes not used, counted by [`GnssReject`] reason. Most are no fault: a vehicle that
/// stands or crawls gives fixes below the speed gate, and a unit at rest gives courses that
/// are receiver noise.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct GnssRejections {
    /// [`GnssReject::SpeedBelowGate`]: slower than `gnss_min_speed_m_s`.
    pub below_speed_gate: u64,
    /// [`GnssReject::SpeedBelowAccuracy`]: slower than 3× the receiver's speed accuracy.
    pub below_speed_accuracy: u64,
    /// [`GnssReject::AtRest`]: the IMU says the unit is still.
    pub at_rest: u64,
    /// [`GnssReject::Unconfirmed`]: a course not yet confirmed before the heading starts.
    pub unconfirmed: u64,
    /// [`GnssReject::NotHeading`]: an aircraft's course, used by the acceleration matching only.
    pub not_heading: u64,
    /// [`GnssReject::OutOfOrder`]: older than the last fix used.
    pub out_of_order: u64,
    /// [`GnssReject::NotInitialised`]: before the first IMU sample.
    pub not_initialised: u64,
    /// [`GnssReject::InvalidInput`]: a non-finite or implausible velocity or time.
    pub invalid: u64,
}

impl GnssRejections {
    /// Count one rejection.
    pub fn add(&mut self, r: GnssReject) {
        let n = match r {
            GnssReject::SpeedBelowGate { .. } => &mut self.below_speed_gate,
            GnssReject::SpeedBelowAccuracy { .. } => &mut self.below_speed_accuracy,
            GnssReject::AtRest => &mut self.at_rest,
            GnssReject::Unconfirmed => &mut self.unconfirmed,
            GnssReject::NotHeading => &mut self.not_heading,
            GnssReject::OutOfOrder => &mut self.out_of_order,
            GnssReject::NotInitialised => &mut self.not_initialised,
            GnssReject::InvalidInput => &mut self.invalid,
        };
        *n += 1;
    }

    /// Every rejection.
    pub fn total(&self) -> u64 {
        self.by_reason().iter().map(|(n, _)| n).sum()
    }

    /// Each count with what it means, in the order [`GnssRejections::describe`] prints them.
    pub fn by_reason(&self) -> [(u64, &'static str); 8] {
        [
            (self.below_speed_gate, "below the speed gate"),
            (self.below_speed_accuracy, "below 3x the speed accuracy"),
            (self.at_rest, "at rest"),
            (self.unconfirmed, "course not yet confirmed"),
            (self.not_heading, "course not a heading (aircraft)"),
            (self.out_of_order, "out of order"),
            (self.not_initialised, "before the first IMU sample"),
            (self.invalid, "invalid"),
        ]
    }

    /// The non-zero counts, e.g. `"410 below the speed gate, 20 at rest"`; empty if none.
    pub fn describe(&self) -> String {
        self.by_reason()
            .iter()
            .filter(|(n, _)| *n > 0)
            .map(|(n, what)| format!("{n} {what}"))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// The mount yaw `[value, σ]`, rad, when the heading aid has estimated one: acceleration
/// matching is on and the σ is below its prior's (between observations the offset is a
/// random walk, whose σ only grows; only an observation shrinks it). `None` while the
/// estimator reports its prior.
pub fn estimated_mount_yaw<T: Real>(est: &Estimator<T>) -> Option<[f64; 2]> {
    let p = est.params();
    let (m, sigma) = est.mount_yaw_rad();
    let (_, prior_sigma) = HeadingAid::<T>::new(p).offset();
    (p.accel_match && sigma < prior_sigma).then(|| [m.to_f64(), sigma.to_f64()])
}

/// Every output of the estimator after the sample at `t_s`.
pub fn snapshot<T: Real>(est: &Estimator<T>, t_s: f64) -> EstOut {
    let ((roll, pitch), (sr, sp, sy)) = est.roll_pitch_with_sigmas_rad();
    let (mount_yaw, mount_yaw_sigma) = est.mount_yaw_rad();
    let f = |v: T| v.to_f64();
    let a3 = |a: [T; 3]| a.map(f);
    EstOut {
        t_s,
        roll_rad: f(roll),
        pitch_rad: f(pitch),
        yaw_rad: f(est.yaw_rad()),
        roll_sigma_rad: f(sr),
        pitch_sigma_rad: f(sp),
        yaw_sigma_rad: f(sy),
        bias_rad_s: a3(est.gyro_bias_rad_s()),
        bias_sigma_rad_s: a3(est.gyro_bias_sigma_rad_s()),
        down_sensor: a3(est.down_sensor()),
        accel_ext_m_s2: a3(est.external_accel_m_s2()),
        mount_yaw_rad: f(mount_yaw),
        mount_yaw_sigma_rad: f(mount_yaw_sigma),
        adaptive_noise_m2_s4: f(est.internals().adaptive_noise_m2_s4),
        flags: est.flags().bits(),
    }
}

/// Run the cascade over time-ordered streams. Each GNSS fix is applied right
/// after the first IMU sample at or after its time (ALGORITHM.md §7). `sink`
/// receives the sample time and the estimator after every IMU sample (also skipped
/// ones, flagged), and reads the outputs it needs (e.g. [`snapshot`]).
pub fn run<T: Real>(
    est: &mut Estimator<T>,
    imu: impl IntoIterator<Item = ImuIn>,
    gnss: impl IntoIterator<Item = GnssIn>,
    mut sink: impl FnMut(f64, &Estimator<T>),
) -> ReplaySummary {
    let mut gnss = gnss.into_iter().peekable();
    let mut rejections = GnssRejections::default();
    for s in imu {
        let c = |a: [f64; 3]| a.map(T::from_f64);
        est.update_imu(s.t_s, c(s.gyr_rad_s), c(s.acc_m_s2));
        while let Some(fix) = gnss.peek() {
            if fix.t_s <= s.t_s || !fix.t_s.is_finite() {
                if let GnssOutcome::Rejected(r) = est.update_gnss(fix.t_s, c(fix.vel_ned_m_s)) {
                    rejections.add(r);
                }
                gnss.next();
            } else {
                break;
            }
        }
        sink(s.t_s, est);
    }
    let k = est.counters();
    ReplaySummary {
        imu_samples: k.imu_used + k.skipped(),
        skipped: k.skipped(),
        gaps: k.gaps,
        gnss_used: k.gnss_used,
        gnss_rejected: k.gnss_rejected,
        gnss_rejections: rejections,
        bias_updates: k.bias_updates,
        mount_yaw_rad: estimated_mount_yaw(est),
    }
}

/// Build an f64 estimator, run it and collect every output.
pub fn run_collect(
    params: Params,
    dt_s: f64,
    imu: impl IntoIterator<Item = ImuIn>,
    gnss: impl IntoIterator<Item = GnssIn>,
) -> Result<(Vec<EstOut>, ReplaySummary), cascade_ahrs::ParamError> {
    let mut est = Estimator::<f64>::new(params, dt_s)?;
    let mut out = Vec::new();
    let summary = run(&mut est, imu, gnss, |t, e| out.push(snapshot(e, t)));
    Ok((out, summary))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::logs::{self, Source};

    /// GIVEN the sample drive (`data/gis-drive-seed1`: it stands for its first 30 s) with one
    /// fix made NaN, WHEN it is replayed, THEN every rejected fix is counted under one reason,
    /// the standing start's under the speed gate or rest, and the NaN fix as invalid.
    #[test]
    fn rejected_fixes_are_counted_by_reason() {
        let dir =
            std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../data/gis-drive-seed1");
        let l = logs::load(&Source {
            recording: Some(dir),
            ..Source::default()
        })
        .unwrap_or_else(|e| panic!("{e:#}"));
        let mut gnss = l.gnss.clone();
        let k = gnss.len() / 2;
        gnss[k].vel_ned_m_s[0] = f64::NAN;
        let mut est = Estimator::<f64>::new(Params::default(), l.nominal_dt_s)
            .unwrap_or_else(|e| panic!("{e}"));
        let s = run(&mut est, l.imu.iter().copied(), gnss, |_, _| {});
        let r = s.gnss_rejections;
        assert_eq!(r.total(), s.gnss_rejected, "{r:?}");
        assert_eq!(s.gnss_used + s.gnss_rejected, l.gnss.len() as u64);
        assert_eq!(r.invalid, 1, "{r:?}");
        // 5 Hz fixes over the 30 s standing start: none used
        assert!(r.below_speed_gate + r.at_rest >= 140, "{r:?}");
        let text = r.describe();
        assert!(
            text.contains(" below the speed gate") && text.ends_with("1 invalid"),
            "{text}"
        );
        assert_eq!(GnssRejections::default().describe(), "");
    }
}
