//! IMU error profiles of SCENARIO.md §5.1.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::vibration::Vibration;
use crate::SimError;

/// Standard gravity (m/s²) used to convert the "µg" of a noise density into m/s².
pub const STANDARD_GRAVITY_M_S2: f64 = 9.80665;

/// Turn-on gyro bias of every profile, °/s on the FRD axes (SCENARIO.md §5.1).
pub const GYRO_BIAS_DEG_S: [f64; 3] = [0.20, -0.30, 0.25];

/// Accelerometer bias of the paper-like profile, m/s² added to the specific force (SCENARIO.md §5.1).
pub const PAPER_ACCEL_BIAS_M_S2: [f64; 3] = [0.073, -0.127, 0.0];

/// Named IMU grade (SCENARIO.md §5.1 table).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Profile {
    /// Consumer MEMS: gyro 0.01 °/s/√Hz, accel 300 µg/√Hz, gyro bias [0.20, −0.30, 0.25] °/s,
    /// no accel bias. The default for the main runs.
    Consumer,
    /// ADIS16488-like: ARW 0.26 °/√h (0.00433 °/s/√Hz), VRW 0.029 m/s/√h (4.83e−4 m/s²/√Hz),
    /// same gyro bias, no accel bias.
    Adis16488,
    /// Consumer noise plus the accel bias [+0.073, −0.127, 0] m/s² that reproduces the paper's
    /// mean roll/pitch offsets (Table 2).
    PaperLike,
}

impl Profile {
    /// All profiles, in table order.
    pub const ALL: [Profile; 3] = [Profile::Consumer, Profile::Adis16488, Profile::PaperLike];

    /// The numbers of this profile (no bias random walk, no vibration).
    #[must_use]
    pub fn sensor(&self) -> SensorProfile {
        let gyro_bias_rad_s = GYRO_BIAS_DEG_S.map(f64::to_radians);
        let consumer = SensorProfile {
            gyro_noise_density_rad_s_sqrt_hz: 0.01f64.to_radians(),
            accel_noise_density_m_s2_sqrt_hz: 300e-6 * STANDARD_GRAVITY_M_S2,
            gyro_bias_rad_s,
            accel_bias_m_s2: [0.0; 3],
            gyro_bias_rw_rad_s_sqrt_s: 0.0,
            vibration: None,
        };
        match self {
            Profile::Consumer => consumer,
            Profile::Adis16488 => SensorProfile {
                // ARW 0.26 °/√h = 0.26/60 °/√s = 0.26/60 °/s/√Hz
                gyro_noise_density_rad_s_sqrt_hz: (0.26f64 / 60.0).to_radians(),
                // VRW 0.029 m/s/√h = 0.029/60 m/s²/√Hz
                accel_noise_density_m_s2_sqrt_hz: 0.029 / 60.0,
                ..consumer
            },
            Profile::PaperLike => SensorProfile {
                accel_bias_m_s2: PAPER_ACCEL_BIAS_M_S2,
                ..consumer
            },
        }
    }

    /// The lower-case name accepted by [`FromStr`] (`"consumer"`, `"adis16488"`, `"paper"`).
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            Profile::Consumer => "consumer",
            Profile::Adis16488 => "adis16488",
            Profile::PaperLike => "paper",
        }
    }
}

impl fmt::Display for Profile {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Profile {
    type Err = SimError;

    /// Parses `"consumer"`, `"adis16488"` (also `"adis"`) or `"paper"` (also `"paper-like"`),
    /// case-insensitively.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "consumer" => Ok(Profile::Consumer),
            "adis16488" | "adis" => Ok(Profile::Adis16488),
            "paper" | "paper-like" | "paperlike" => Ok(Profile::PaperLike),
            _ => Err(SimError::UnknownName {
                kind: "profile",
                name: s.to_owned(),
                expected: "consumer, adis16488, paper",
            }),
        }
    }
}

/// IMU error model: `ω_G = ω_b + b_g + n_g`, `f_m = f^s + b_a + n_a` (SCENARIO.md §5.1),
/// plus optional bias random walk and vibration. All values SI.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SensorProfile {
    /// Gyro white-noise density N_g, rad/s/√Hz. Per-sample σ_g = N_g/√Δt.
    pub gyro_noise_density_rad_s_sqrt_hz: f64,
    /// Accelerometer white-noise density N_a, m/s²/√Hz. Per-sample σ_a = N_a/√Δt.
    pub accel_noise_density_m_s2_sqrt_hz: f64,
    /// Turn-on gyro bias b_g, rad/s on the FRD axes (the initial value of the bias).
    pub gyro_bias_rad_s: [f64; 3],
    /// Constant accelerometer bias b_a, m/s², added to the specific force (FRD).
    pub accel_bias_m_s2: [f64; 3],
    /// Gyro bias random walk, rad/s/√s: each step adds N(0, (q·√Δt)²) per axis. 0 = constant bias.
    pub gyro_bias_rw_rad_s_sqrt_s: f64,
    /// Band-limited vibration added on top of the white noise, if any.
    pub vibration: Option<Vibration>,
}

impl SensorProfile {
    /// Per-sample gyro noise σ_g = N_g/√Δt in rad/s for a sample period `dt_s` (s).
    #[must_use]
    pub fn gyro_sigma_rad_s(&self, dt_s: f64) -> f64 {
        self.gyro_noise_density_rad_s_sqrt_hz / dt_s.sqrt()
    }

    /// Per-sample accelerometer noise σ_a = N_a/√Δt in m/s² for a sample period `dt_s` (s).
    #[must_use]
    pub fn accel_sigma_m_s2(&self, dt_s: f64) -> f64 {
        self.accel_noise_density_m_s2_sqrt_hz / dt_s.sqrt()
    }

    /// A profile without any error (no noise, bias, random walk or vibration): handy for tests.
    #[must_use]
    pub fn ideal() -> Self {
        SensorProfile {
            gyro_noise_density_rad_s_sqrt_hz: 0.0,
            accel_noise_density_m_s2_sqrt_hz: 0.0,
            gyro_bias_rad_s: [0.0; 3],
            accel_bias_m_s2: [0.0; 3],
            gyro_bias_rw_rad_s_sqrt_s: 0.0,
            vibration: None,
        }
    }

    pub(crate) fn validate(&self) -> Result<(), SimError> {
        let finite_nonneg = |name: &str, x: f64| {
            if x.is_finite() && x >= 0.0 {
                Ok(())
            } else {
                Err(SimError::InvalidConfig(format!(
                    "{name} must be finite and >= 0, got {x}"
                )))
            }
        };
        finite_nonneg(
            "gyro_noise_density_rad_s_sqrt_hz",
            self.gyro_noise_density_rad_s_sqrt_hz,
        )?;
        finite_nonneg(
            "accel_noise_density_m_s2_sqrt_hz",
            self.accel_noise_density_m_s2_sqrt_hz,
        )?;
        finite_nonneg("gyro_bias_rw_rad_s_sqrt_s", self.gyro_bias_rw_rad_s_sqrt_s)?;
        if self
            .gyro_bias_rad_s
            .iter()
            .chain(self.accel_bias_m_s2.iter())
            .any(|x| !x.is_finite())
        {
            return Err(SimError::InvalidConfig(
                "gyro_bias_rad_s and accel_bias_m_s2 must be finite".to_owned(),
            ));
        }
        if let Some(v) = &self.vibration {
            v.validate()?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The table quotes σ at 100 Hz to 2–3 significant digits.
    const TABLE_REL_TOL: f64 = 0.01;

    fn rel(a: f64, b: f64) -> f64 {
        ((a - b) / b).abs()
    }

    #[test]
    fn sigmas_match_scenario_table_at_100_hz() {
        let dt = 0.01;
        let c = Profile::Consumer.sensor();
        assert!(rel(c.gyro_sigma_rad_s(dt).to_degrees(), 0.10) < TABLE_REL_TOL);
        assert!(rel(c.accel_sigma_m_s2(dt), 0.0294) < TABLE_REL_TOL);
        let a = Profile::Adis16488.sensor();
        assert!(rel(a.gyro_sigma_rad_s(dt).to_degrees(), 0.0433) < TABLE_REL_TOL);
        assert!(rel(a.accel_sigma_m_s2(dt), 0.00483) < TABLE_REL_TOL);
        let p = Profile::PaperLike.sensor();
        assert_eq!(p.accel_bias_m_s2, PAPER_ACCEL_BIAS_M_S2);
        assert_eq!(
            p.gyro_noise_density_rad_s_sqrt_hz,
            c.gyro_noise_density_rad_s_sqrt_hz
        );
        for s in [c, a, p] {
            assert!(rel(s.gyro_bias_rad_s[1].to_degrees(), -0.30) < 1e-12);
        }
    }

    #[test]
    fn names_round_trip() {
        for p in Profile::ALL {
            assert_eq!(p.to_string().parse::<Profile>().ok(), Some(p));
        }
        assert!("nope".parse::<Profile>().is_err());
    }
}
