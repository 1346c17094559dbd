//! Row types shared by the recording readers, the user-log (layout) readers and the writers.
//!
//! All values are SI: seconds, rad/s, m/s², m/s, and vectors are in the frame stated on each
//! field.

/// One IMU sample.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ImuRow {
    /// Time \[s\].
    pub t_s: f64,
    /// Angular rate \[rad/s\], sensor frame of the file (for a user log read through a
    /// [`crate::LogLayout`]: FRD body frame).
    pub gyr_rad_s: [f64; 3],
    /// Specific force \[m/s²\] (level at rest in FRD: `[0, 0, -g]`), same frame as `gyr_rad_s`.
    pub acc_m_s2: [f64; 3],
    /// Magnetometer in the sensor's native unit (see `meta.json`), same frame; `None` when the
    /// file has no magnetometer columns or they are empty on this row.
    pub mag: Option<[f64; 3]>,
}

/// One GNSS velocity fix.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GnssRow {
    /// Time \[s\].
    pub t_s: f64,
    /// Velocity north, east, down \[m/s\].
    pub vel_ned_m_s: [f64; 3],
    /// Latitude \[deg\], if given.
    pub lat_deg: Option<f64>,
    /// Longitude \[deg\], if given.
    pub lon_deg: Option<f64>,
    /// Altitude \[m\], if given.
    pub alt_m: Option<f64>,
}

/// One reference-attitude row of `truth.csv`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TruthRow {
    /// Time \[s\].
    pub t_s: f64,
    /// Quaternion `(w, x, y, z)`, Hamilton, sensor → NED (`v_ned = R(q) v_sensor`); `None` where
    /// the fields are empty, i.e. the reference is invalid at this row.
    pub q_wxyz: Option<[f64; 4]>,
    /// ZYX Euler angles roll, pitch, yaw \[deg\] of the same rotation; `None` when absent or empty.
    pub euler_deg: Option<[f64; 3]>,
    /// BROAD's scoring mask (`movement` column), if present and not empty.
    pub movement: Option<bool>,
    /// True gyro bias \[rad/s\], sensor axes (simulations), if present and not empty.
    pub bgyr_rad_s: Option<[f64; 3]>,
    /// Earth + transport rate in the sensor frame \[rad/s\] (simulations), if present and not empty.
    pub earth_rate_rad_s: Option<[f64; 3]>,
}

impl TruthRow {
    /// Whether the reference is valid at this row (quaternion present).
    pub fn is_valid(&self) -> bool {
        self.q_wxyz.is_some()
    }
}
