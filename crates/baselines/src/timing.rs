//! Sample timing and input screening shared by the filters.

use crate::frames::finite3;
use crate::Sample;

/// What a new sample means for a filter's time line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Step {
    /// First valid sample: initialise.
    First,
    /// A later sample, this long after the previous one, s (> 0).
    Dt(f64),
    /// Not usable (non-finite gyro/accelerometer/time, zero accelerometer, time
    /// not increasing): skip. A non-finite magnetometer only drops the magnetometer.
    Skip,
}

/// Remembers the time of the last accepted sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Clock {
    last_t_s: Option<f64>,
}

impl Clock {
    /// Screen `s` and, if usable, advance to its time.
    pub(crate) fn advance(&mut self, s: &Sample) -> Step {
        let ok = s.t_s.is_finite()
            && finite3(&s.gyr_rad_s)
            && finite3(&s.acc_m_s2)
            && s.acc_m_s2.iter().any(|v| *v != 0.0);
        if !ok {
            return Step::Skip;
        }
        match self.last_t_s {
            None => {
                self.last_t_s = Some(s.t_s);
                Step::First
            }
            Some(t0) if s.t_s > t0 => {
                self.last_t_s = Some(s.t_s);
                Step::Dt(s.t_s - t0)
            }
            Some(_) => Step::Skip,
        }
    }
}

/// The magnetometer of a sample if it is usable (finite, non-zero) and wanted.
pub(crate) fn usable_mag(s: &Sample, wanted: bool) -> Option<[f64; 3]> {
    match s.mag {
        Some(m) if wanted && finite3(&m) && m.iter().any(|v| *v != 0.0) => Some(m),
        _ => None,
    }
}
