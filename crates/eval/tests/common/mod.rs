//! Helpers shared by the integration tests.
#![allow(dead_code)]

use cascade_ahrs_eval::{EstSample, TruthRef};

/// Hamilton quaternion [w,x,y,z] of C = Rz(yaw) Ry(pitch) Rx(roll) (sensor -> NED), radians.
pub fn quat_from_euler(roll: f64, pitch: f64, yaw: f64) -> [f64; 4] {
    let (sr, cr) = (roll / 2.0).sin_cos();
    let (sp, cp) = (pitch / 2.0).sin_cos();
    let (sy, cy) = (yaw / 2.0).sin_cos();
    [
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ]
}

/// Truth row from Euler angles in degrees.
pub fn truth_deg(t: f64, roll: f64, pitch: f64, yaw: f64) -> TruthRef {
    TruthRef::from_quat(
        t,
        quat_from_euler(roll.to_radians(), pitch.to_radians(), yaw.to_radians()),
    )
}

/// Estimate sample from Euler angles in degrees (yaw may be NaN).
pub fn est_deg(t: f64, roll: f64, pitch: f64, yaw: f64) -> EstSample {
    EstSample::new(t, roll.to_radians(), pitch.to_radians(), yaw.to_radians())
}

pub fn assert_close(a: f64, b: f64, tol: f64) {
    assert!(
        (a - b).abs() <= tol,
        "expected {b}, got {a} (diff {}, tol {tol})",
        a - b
    );
}
