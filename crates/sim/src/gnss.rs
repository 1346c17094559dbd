//! GNSS receiver model (SCENARIO.md §5.2) and the flat-earth geodetic conversion.

use serde::{Deserialize, Serialize};

/// WGS-84 semi-major axis, m.
pub const WGS84_A_M: f64 = 6_378_137.0;
/// WGS-84 first eccentricity squared.
pub const WGS84_E2: f64 = 6.694_379_990_14e-3;

/// Default GNSS velocity noise σ (N, E, D), m/s (SCENARIO.md §5.2).
pub const GNSS_VEL_STD_M_S: [f64; 3] = [0.05, 0.05, 0.10];
/// Default GNSS position noise σ (N, E, D), m (SCENARIO.md §5.2).
pub const GNSS_POS_STD_M: [f64; 3] = [1.5, 1.5, 3.0];
/// Default GNSS rate, Hz.
pub const GNSS_RATE_HZ: f64 = 5.0;

/// One GNSS fix.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GnssSample {
    /// Time the fix is delivered, s (same clock as the IMU).
    pub t_s: f64,
    /// NED velocity, m/s: the truth at `t_s − latency` plus white noise.
    pub vel_ned_m_s: [f64; 3],
    /// Latitude, deg (WGS-84, flat-earth conversion of `pos_ned_m` about the origin).
    pub lat_deg: f64,
    /// Longitude, deg.
    pub lon_deg: f64,
    /// Altitude above the ellipsoid, m.
    pub alt_m: f64,
    /// NED position relative to the origin, m: the truth at `t_s − latency` plus white noise.
    pub pos_ned_m: [f64; 3],
}

/// Geodetic origin of the local NED frame.
///
/// The conversion is flat-earth: `lat = lat0 + N/R_M`, `lon = lon0 + E/(R_N cos lat0)`,
/// `alt = alt0 − D`, with the WGS-84 meridian and prime-vertical radii at `lat0`. Over the few
/// kilometres of the scenarios its error is far below the GNSS position noise.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GeoOrigin {
    /// Latitude of the NED origin, deg.
    pub lat_deg: f64,
    /// Longitude of the NED origin, deg.
    pub lon_deg: f64,
    /// Altitude of the NED origin, m.
    pub alt_m: f64,
}

impl Default for GeoOrigin {
    /// Lat 35.7°, lon 51.4°, alt 1200 m (roughly Tehran, matching the magnetic field of §5.3).
    fn default() -> Self {
        GeoOrigin {
            lat_deg: 35.7,
            lon_deg: 51.4,
            alt_m: 1200.0,
        }
    }
}

impl GeoOrigin {
    /// Meridian radius R_M and prime-vertical radius R_N at the origin latitude, m.
    #[must_use]
    pub fn radii_m(&self) -> (f64, f64) {
        let s = self.lat_deg.to_radians().sin();
        let w = 1.0 - WGS84_E2 * s * s;
        let r_n = WGS84_A_M / w.sqrt();
        let r_m = WGS84_A_M * (1.0 - WGS84_E2) / (w * w.sqrt());
        (r_m, r_n)
    }

    /// NED position (m) → (lat deg, lon deg, alt m), flat-earth.
    #[must_use]
    pub fn ned_to_lla(&self, pos_ned_m: [f64; 3]) -> (f64, f64, f64) {
        let (r_m, r_n) = self.radii_m();
        let lat = self.lat_deg + (pos_ned_m[0] / r_m).to_degrees();
        let lon =
            self.lon_deg + (pos_ned_m[1] / (r_n * self.lat_deg.to_radians().cos())).to_degrees();
        (lat, lon, self.alt_m - pos_ned_m[2])
    }

    /// (lat deg, lon deg, alt m) → NED position (m), the inverse of [`GeoOrigin::ned_to_lla`].
    #[must_use]
    pub fn lla_to_ned(&self, lat_deg: f64, lon_deg: f64, alt_m: f64) -> [f64; 3] {
        let (r_m, r_n) = self.radii_m();
        [
            (lat_deg - self.lat_deg).to_radians() * r_m,
            (lon_deg - self.lon_deg).to_radians() * r_n * self.lat_deg.to_radians().cos(),
            self.alt_m - alt_m,
        ]
    }
}

/// True if `t_s` falls in one of the outage intervals `[start, end)`.
#[must_use]
pub fn in_outage(t_s: f64, outages: &[(f64, f64)]) -> bool {
    outages.iter().any(|&(a, b)| a <= t_s && t_s < b)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Round trip of the flat-earth conversion: pure f64 round-off on ~1e3 m.
    const ROUNDTRIP_TOL_M: f64 = 1e-6;

    #[test]
    fn flat_earth_round_trip_and_scale() {
        let o = GeoOrigin::default();
        let p = [1174.0, -678.0, -85.0];
        let (lat, lon, alt) = o.ned_to_lla(p);
        let back = o.lla_to_ned(lat, lon, alt);
        for i in 0..3 {
            assert!((back[i] - p[i]).abs() < ROUNDTRIP_TOL_M);
        }
        // one degree of latitude is about 111 km
        let (r_m, _) = o.radii_m();
        assert!((r_m * 1f64.to_radians() - 110_950.0).abs() < 200.0);
        assert!((alt - 1285.0).abs() < 1e-9);
    }

    #[test]
    fn outage_is_half_open() {
        let o = [(200.0, 230.0)];
        assert!(!in_outage(199.8, &o));
        assert!(in_outage(200.0, &o));
        assert!(in_outage(229.8, &o));
        assert!(!in_outage(230.0, &o));
    }
}
