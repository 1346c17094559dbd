//! The paper's published numbers, transcribed in `docs/paper/RESULTS.md`.
//!
//! Mean error and RMSE as printed in the paper (estimate − truth presumed; RESULTS.md §0).
//! Angle tables are in degrees; the bias tables (3 and 6) have no unit in the paper
//! (probably °/s, RESULTS.md §1).

use serde::{Deserialize, Serialize};

/// A published (mean error, RMSE) pair.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MeanRmse {
    /// Mean error.
    pub mean: f64,
    /// Root-mean-square error.
    pub rmse: f64,
}

impl MeanRmse {
    /// Standard deviation derived as `sqrt(rmse² − mean²)` (RESULTS.md §0).
    pub fn std(&self) -> f64 {
        (self.rmse * self.rmse - self.mean * self.mean)
            .max(0.0)
            .sqrt()
    }
}

const fn mr(mean: f64, rmse: f64) -> MeanRmse {
    MeanRmse { mean, rmse }
}

/// Table 2 — simulation, Euler-angle error of the proposed cascade (GNSS heading), degrees.
/// Source: RESULTS.md §2.
pub mod table2 {
    use super::{mr, MeanRmse};
    /// Roll φ error, deg (RESULTS.md §2).
    pub const ROLL_DEG: MeanRmse = mr(0.7398, 0.8057);
    /// Pitch θ error, deg (RESULTS.md §2).
    pub const PITCH_DEG: MeanRmse = mr(0.4253, 0.4952);
    /// Heading ψ error, deg (RESULTS.md §2; mean printed 0.08910).
    pub const HEADING_DEG: MeanRmse = mr(0.0891, 0.7270);
}

/// Table 3 — simulation, gyro-bias error; unit not given (probably °/s).
/// Source: RESULTS.md §3.
pub mod table3 {
    use super::{mr, MeanRmse};
    /// b_G,x error (RESULTS.md §3).
    pub const BIAS_X: MeanRmse = mr(-0.0035, 0.0050);
    /// b_G,y error (RESULTS.md §3).
    pub const BIAS_Y: MeanRmse = mr(0.0016, 0.0103);
    /// b_G,z error (RESULTS.md §3).
    pub const BIAS_Z: MeanRmse = mr(0.0017, 0.0362);
}

/// Table 4 — simulation, heading error on straight-line segments, degrees.
/// Source: RESULTS.md §4.
pub mod table4 {
    use super::{mr, MeanRmse};
    /// Gyro + calibrated magnetometer KF, deg (RESULTS.md §4).
    pub const MAG_HEADING_DEG: MeanRmse = mr(0.0975, 0.0979);
    /// Gyro + GNSS (proposed heading KF), deg (RESULTS.md §4).
    pub const GNSS_HEADING_DEG: MeanRmse = mr(0.0401, 0.0599);
}

/// Table 5 — vehicle test (ADIS16488 + NEO-M8P, 330 s), Euler-angle error, degrees.
/// Source: RESULTS.md §5 (reference attitude source not stated in the paper).
pub mod table5 {
    use super::{mr, MeanRmse};
    /// Roll φ error, deg (RESULTS.md §5).
    pub const ROLL_DEG: MeanRmse = mr(-0.0035, 0.8193);
    /// Pitch θ error, deg (RESULTS.md §5).
    pub const PITCH_DEG: MeanRmse = mr(-0.7384, 1.2721);
    /// Heading ψ error, deg (RESULTS.md §5).
    pub const HEADING_DEG: MeanRmse = mr(-1.2437, 1.6345);
}

/// Table 6 — vehicle test, gyro-bias error; unit not given (probably °/s).
/// Source: RESULTS.md §6.
pub mod table6 {
    use super::{mr, MeanRmse};
    /// b_G,x error (RESULTS.md §6).
    pub const BIAS_X: MeanRmse = mr(-0.0014, 0.0042);
    /// b_G,y error (RESULTS.md §6).
    pub const BIAS_Y: MeanRmse = mr(0.0169, 0.0647);
    /// b_G,z error (RESULTS.md §6).
    pub const BIAS_Z: MeanRmse = mr(0.0015, 0.0016);
}

/// Table 7 — vehicle test, RMSE of Lee et al. (2012) versus the proposed method, degrees.
/// Source: RESULTS.md §7.
pub mod table7 {
    /// Roll RMSE of Lee et al. \[10\] on the same vehicle data, deg (RESULTS.md §7).
    pub const LEE_ROLL_RMSE_DEG: f64 = 3.15;
    /// Pitch RMSE of Lee et al. \[10\] on the same vehicle data, deg (RESULTS.md §7).
    pub const LEE_PITCH_RMSE_DEG: f64 = 4.22;
    /// Roll RMSE of the proposed method, deg (RESULTS.md §7; equals Table 5).
    pub const PROPOSED_ROLL_RMSE_DEG: f64 = 0.8193;
    /// Pitch RMSE of the proposed method, deg (RESULTS.md §7; equals Table 5).
    pub const PROPOSED_PITCH_RMSE_DEG: f64 = 1.2721;
}

/// Other quoted numbers (RESULTS.md §8).
pub mod quoted {
    /// z-bias convergence time in the simulation, ≈ s after the rotations start (Figs 9, 11c).
    pub const Z_BIAS_CONVERGENCE_S: f64 = 60.0;
    /// Simulation length, s.
    pub const SIM_DURATION_S: f64 = 450.0;
    /// Simulation step, s.
    pub const SIM_DT_S: f64 = 0.01;
    /// Vehicle-test length, s.
    pub const VEHICLE_DURATION_S: f64 = 330.0;
    /// Vehicle-test sampling step, s.
    pub const VEHICLE_DT_S: f64 = 0.005;
}
