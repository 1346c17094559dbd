//! Figures in the manner of the paper's figures 4–11, and the estimate CSV.

use crate::simrun::Scored;
use anyhow::{Context, Result};
use cascade_ahrs::math::{dcm_from_quat, euler_from_dcm, rotation_exp, Mat3, Vec3};
use cascade_ahrs::Flags;
use cascade_ahrs_eval::plot::{plot_angles, plot_band, plot_flags, Band, Series};
use cascade_ahrs_eval::wrap_pi;
use cascade_ahrs_sim::SimRun;
use std::path::Path;

/// Integrate a gyro stream from the initial attitude `c0` (forward Euler on the
/// rotation group, gyro of sample k−1 held over the step), optionally minus a
/// per-sample bias. Returns ZYX Euler angles per sample, rad.
pub fn integrate_gyro(
    t: &[f64],
    gyr: &[[f64; 3]],
    bias: Option<&[[f64; 3]]>,
    c0: Mat3<f64>,
) -> Vec<[f64; 3]> {
    let mut c = c0;
    let mut out = Vec::with_capacity(t.len());
    for k in 0..t.len() {
        if k > 0 {
            let dt = t[k] - t[k - 1];
            let mut w = Vec3(gyr[k - 1]);
            if let Some(b) = bias {
                w -= Vec3(b[k - 1]);
            }
            c = c.mul_mat(&rotation_exp(&w.scale(dt)));
        }
        let (r, p, y) = euler_from_dcm(&c);
        out.push([r, p, y]);
    }
    out
}

fn deg(v: impl Iterator<Item = f64>) -> Vec<f64> {
    v.map(f64::to_degrees).collect()
}

/// Write `estimate.csv` and the SVG figures of one simulated run into `dir`.
pub fn write_run(dir: &Path, run: &SimRun, scored: &Scored) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let out = &scored.out;
    crate::output::write_estimate_csv(&dir.join("estimate.csv"), out)?;
    let t: Vec<f64> = out.iter().map(|o| o.t_s).collect();
    let gyr: Vec<[f64; 3]> = run.imu.iter().map(|s| s.gyr_rad_s).collect();
    let bias: Vec<[f64; 3]> = out.iter().map(|o| o.bias_rad_s).collect();
    let c0 = run
        .truth
        .first()
        .map_or_else(Mat3::identity, |s| dcm_from_quat(&s.q_wxyz));
    let raw = integrate_gyro(&t, &gyr, None, c0);
    let corrected = integrate_gyro(&t, &gyr, Some(&bias), c0);

    let names = ["roll", "pitch", "yaw"];
    for (i, name) in names.iter().enumerate() {
        let truth: Vec<f64> = run
            .truth
            .iter()
            .map(|s| [s.roll_rad, s.pitch_rad, s.yaw_rad][i].to_degrees())
            .collect();
        let est = deg(out.iter().map(|o| [o.roll_rad, o.pitch_rad, o.yaw_rad][i]));
        let r = deg(raw.iter().map(|a| a[i]));
        let c = deg(corrected.iter().map(|a| a[i]));
        plot_angles(
            &dir.join(format!("{name}.svg")),
            &format!("{name}: cascade vs truth vs gyro integration"),
            &format!("{name} [deg]"),
            &t,
            &[
                Series::new("truth", &truth, 0).dashed(),
                Series::new("cascade", &est, 1),
                Series::new("raw gyro integration", &r, 2),
                Series::new("gyro minus estimated bias", &c, 3),
            ],
        )
        .with_context(|| format!("plotting {name}"))?;
    }

    let err = |i: usize| -> Vec<f64> {
        out.iter()
            .zip(&run.truth)
            .map(|(o, s)| {
                let e = [o.roll_rad, o.pitch_rad, o.yaw_rad][i]
                    - [s.roll_rad, s.pitch_rad, s.yaw_rad][i];
                wrap_pi(e).to_degrees()
            })
            .collect()
    };
    let (er, ep, ey) = (err(0), err(1), err(2));
    plot_angles(
        &dir.join("errors.svg"),
        "attitude error (estimate - truth)",
        "error [deg]",
        &t,
        &[
            Series::new("roll", &er, 0),
            Series::new("pitch", &ep, 1),
            Series::new("yaw", &ey, 2),
        ],
    )
    .context("plotting errors")?;

    let axis = ["x", "y", "z"];
    let est_b: Vec<Vec<f64>> = (0..3)
        .map(|i| deg(out.iter().map(|o| o.bias_rad_s[i])))
        .collect();
    let sig_b: Vec<Vec<f64>> = (0..3)
        .map(|i| deg(out.iter().map(|o| o.bias_sigma_rad_s[i])))
        .collect();
    let true_b: Vec<Vec<f64>> = (0..3)
        .map(|i| deg(run.truth.iter().map(|s| s.bgyr_rad_s[i])))
        .collect();
    let labels: Vec<String> = axis.iter().map(|a| format!("b_{a}")).collect();
    let truth_labels: Vec<String> = axis.iter().map(|a| format!("true b_{a}")).collect();
    let bands: Vec<Band<'_>> = (0..3)
        .map(|i| Band {
            label: &labels[i],
            estimate: &est_b[i],
            sigma: &sig_b[i],
            truth: Some(&true_b[i]),
            truth_label: &truth_labels[i],
            style: i,
        })
        .collect();
    plot_band(
        &dir.join("gyro_bias.svg"),
        "gyro bias estimate ±1σ vs truth",
        "bias [deg/s]",
        &t,
        &bands,
    )
    .context("plotting the gyro bias")?;

    let s_t: Vec<f64> = out.iter().map(|o| o.adaptive_noise_m2_s4).collect();
    plot_angles(
        &dir.join("adaptive_noise.svg"),
        "adaptive measurement noise S_t of the tilt filter (eq. 27)",
        "S_t [(m/s^2)^2]",
        &t,
        &[Series::new("S_t", &s_t, 0)],
    )
    .context("plotting S_t")?;

    let flag = |f: Flags| -> Vec<bool> { out.iter().map(|o| o.has(f)).collect() };
    let (fa, fg, fb) = (
        flag(Flags::ACCEL_DETECTED),
        flag(Flags::GNSS_USED),
        flag(Flags::BIAS_UPDATED),
    );
    plot_flags(
        &dir.join("flags.svg"),
        "acceleration detector, GNSS use, bias updates",
        &t,
        &[
            ("acceleration detected", &fa),
            ("GNSS course used", &fg),
            ("bias update", &fb),
        ],
    )
    .context("plotting the flags")?;
    Ok(())
}
