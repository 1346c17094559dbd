//! Flags, counters and internal signals for plots and health monitoring.

use crate::math::Vec3;

/// Per-sample status bits returned by [`crate::Estimator::update_imu`] and
/// [`crate::Estimator::flags`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Flags(pub u32);

impl Flags {
    /// The tilt filter has been initialised from an accelerometer sample.
    pub const TILT_INITIALISED: Flags = Flags(1 << 0);
    /// The detector saw external acceleration on this sample (`α = 1`).
    pub const ACCEL_DETECTED: Flags = Flags(1 << 1);
    /// A GNSS course has initialised the heading (absolute heading).
    pub const HEADING_INITIALISED: Flags = Flags(1 << 2);
    /// Heading initialised and its 1σ below [`HEADING_VALID_MAX_SIGMA_RAD`].
    pub const HEADING_VALID: Flags = Flags(1 << 3);
    /// A GNSS fix was used since the last IMU sample.
    pub const GNSS_USED: Flags = Flags(1 << 4);
    /// That fix was de-weighted by κ (fast yaw).
    pub const GNSS_DEWEIGHTED: Flags = Flags(1 << 5);
    /// A GNSS fix was rejected since the last IMU sample.
    pub const GNSS_REJECTED: Flags = Flags(1 << 6);
    /// This IMU sample was skipped (see the `SKIP_*` bits for why).
    pub const SAMPLE_SKIPPED: Flags = Flags(1 << 7);
    /// The time step exceeded `max_gap_s`: not integrated, windows restarted.
    pub const GAP: Flags = Flags(1 << 8);
    /// The gyro-bias filter was updated on this sample.
    pub const BIAS_UPDATED: Flags = Flags(1 << 9);
    /// A gyro-bias window is open.
    pub const BIAS_WINDOW_ACTIVE: Flags = Flags(1 << 10);
    /// The tilt update was rejected (innovation covariance not SPD); prior kept.
    pub const TILT_UPDATE_REJECTED: Flags = Flags(1 << 11);
    /// A bias update was rejected by the innovation gate on this sample.
    pub const BIAS_UPDATE_GATED: Flags = Flags(1 << 15);
    /// The rest detector has confirmed a rest (extension, `rest.rs`).
    pub const AT_REST: Flags = Flags(1 << 16);
    /// A gyro or accelerometer axis was at or beyond its range on this sample
    /// (`gyro_range_dps`, `accel_range_g`): the tilt covariance was opened (gyro) or the
    /// sample not used as a gravity measurement (accelerometer).
    pub const SATURATED: Flags = Flags(1 << 17);
    /// The tilt covariance was re-opened on this sample because the attitude may be lost:
    /// a gap, saturation, or an accelerometer that contradicts the state during a rest.
    pub const TILT_REOPENED: Flags = Flags(1 << 18);
    /// Acceleration matching re-initialised the heading at the last GNSS fix: several
    /// consecutive matchings disagreed with it (extension, `heading_aid.rs`).
    pub const HEADING_REINIT: Flags = Flags(1 << 19);
    /// The in-motion alignment set roll, pitch and heading at the last GNSS fix
    /// (extension, `motion_alignment`, `alignment.rs`).
    pub const MOTION_ALIGNED: Flags = Flags(1 << 20);
    /// Skipped: NaN or infinite gyro, accelerometer or time.
    pub const SKIP_NON_FINITE: Flags = Flags(1 << 12);
    /// Skipped: accelerometer exactly zero on all axes.
    pub const SKIP_ZERO_ACCEL: Flags = Flags(1 << 13);
    /// Skipped: time not after the previous sample.
    pub const SKIP_NON_INCREASING_TIME: Flags = Flags(1 << 14);

    /// No bit set.
    pub const fn empty() -> Flags {
        Flags(0)
    }
    /// `true` when every bit of `other` is set in `self`.
    pub const fn contains(self, other: Flags) -> bool {
        self.0 & other.0 == other.0
    }
    /// Set or clear the bits of `other`.
    pub fn set(&mut self, other: Flags, on: bool) {
        if on {
            self.0 |= other.0;
        } else {
            self.0 &= !other.0;
        }
    }
    /// The raw bits.
    pub const fn bits(self) -> u32 {
        self.0
    }
}

impl core::ops::BitOr for Flags {
    type Output = Flags;
    fn bitor(self, o: Flags) -> Flags {
        Flags(self.0 | o.0)
    }
}

/// Heading is reported valid while its 1σ is below this (10°): above it the
/// estimate is a coast on the gyro that a user should not steer by.
pub const HEADING_VALID_MAX_SIGMA_RAD: f64 = 10.0 * core::f64::consts::PI / 180.0;

/// Running totals since construction or [`crate::Estimator::reset`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Counters {
    /// IMU samples processed.
    pub imu_used: u64,
    /// Skipped for NaN or infinite values.
    pub skipped_non_finite: u64,
    /// Skipped for an all-zero accelerometer.
    pub skipped_zero_accel: u64,
    /// Skipped for non-increasing time.
    pub skipped_non_increasing_time: u64,
    /// Gaps longer than `max_gap_s`.
    pub gaps: u64,
    /// GNSS fixes used.
    pub gnss_used: u64,
    /// GNSS fixes rejected.
    pub gnss_rejected: u64,
    /// Gyro-bias measurement updates.
    pub bias_updates: u64,
    /// Bias windows discarded because acceleration was detected at their end.
    pub bias_windows_skipped: u64,
    /// Bias updates rejected by the innovation gate.
    pub bias_updates_gated: u64,
    /// Bias updates from rests.
    pub rest_updates: u64,
    /// Samples with a gyro or accelerometer axis at or beyond its range.
    pub saturated: u64,
    /// Re-openings of the tilt covariance (gaps, saturation bursts, rest disagreements).
    pub tilt_reopened: u64,
    /// Heading updates by acceleration matching (extension, `heading_aid.rs`).
    pub accel_match_updates: u64,
    /// Heading re-initialisations by acceleration matching.
    pub heading_reinits: u64,
    /// Attitudes set by the in-motion alignment (`motion_alignment`).
    pub motion_alignments: u64,
}

impl Counters {
    /// All skipped IMU samples.
    pub fn skipped(&self) -> u64 {
        self.skipped_non_finite + self.skipped_zero_accel + self.skipped_non_increasing_time
    }
}

/// Internal signals of the three filters (for plots and tuning).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Internals<T> {
    /// Adaptive noise `S_t` of eq. 27, (m/s²)².
    pub adaptive_noise_m2_s4: T,
    /// Tilt innovation `e = z − g x⁻`, m/s².
    pub tilt_innovation_m_s2: Vec3<T>,
    /// Detector statistic `RMS_t` (§4.1), m/s².
    pub detector_rms_m_s2: T,
    /// Model gain `k_a` used on the last sample (eq. 28).
    pub ka: T,
    /// A bias window is open.
    pub bias_window_active: bool,
    /// Time integrated in the open bias window, s.
    pub bias_window_elapsed_s: T,
    /// Last bias-filter residual, m/s².
    pub bias_innovation_m_s2: Vec3<T>,
    /// Last GNSS heading innovation, rad.
    pub heading_innovation_rad: T,
    /// Its predicted variance, rad² (0 after an initialisation): NIS = innovation² / this.
    pub heading_innovation_var_rad2: T,
    /// Gyro heading rate `ψ̇_gyro` of eq. 46, rad/s.
    pub yaw_rate_rad_s: T,
    /// Residual z bias of the optional 2-state heading filter, rad/s.
    pub heading_bias_z_rad_s: T,
    /// Acceleration-matching error variance beyond the modelled one (per axis), m²/s⁴:
    /// estimated from the matchings' magnitude residuals, added to their noise.
    pub accel_match_excess_m2_s4: T,
    /// Course innovation variance beyond `P_ψ + R_ψ`, rad², added to `R_ψ`
    /// (`course_adaptive_noise`).
    pub course_excess_rad2: T,
}
