use cascade_ahrs_eval::plot::{
    downsample_segments, plot_angles, plot_band, plot_flags, Band, PlotError, Series,
    MAX_PLOT_POINTS,
};

fn read(path: &std::path::Path) -> String {
    std::fs::read_to_string(path).expect("svg written")
}

#[test]
fn angle_plot_is_valid_svg_with_legend() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("roll.svg");
    let t: Vec<f64> = (0..500).map(|i| i as f64 * 0.01).collect();
    let est: Vec<f64> = t.iter().map(|x| x.sin()).collect();
    let truth: Vec<f64> = t.iter().map(|x| x.sin() + 0.1).collect();
    plot_angles(
        &path,
        "Roll",
        "roll [deg]",
        &t,
        &[
            Series::new("estimate", &est, 0),
            Series::new("truth", &truth, 3).dashed(),
        ],
    )
    .expect("plot");
    let svg = read(&path);
    assert!(svg.starts_with("<svg"), "{}", &svg[..80.min(svg.len())]);
    assert!(svg.trim_end().ends_with("</svg>"));
    assert!(svg.contains("estimate") && svg.contains("truth"));
    assert!(svg.contains("roll [deg]") && svg.contains("time [s]") && svg.contains("Roll"));
}

#[test]
fn nan_data_does_not_panic_and_long_series_is_small() {
    let dir = tempfile::tempdir().expect("tempdir");
    let n = 60_000;
    let t: Vec<f64> = (0..n).map(|i| i as f64 * 0.0075).collect();
    let mut v: Vec<f64> = t.iter().map(|x| (x * 0.3).sin() * 20.0).collect();
    for x in v.iter_mut().skip(10_000).take(5_000) {
        *x = f64::NAN;
    }
    let w: Vec<f64> = t.iter().map(|x| (x * 0.7).cos() * 5.0).collect();
    let all_nan = vec![f64::NAN; n];
    let path = dir.path().join("long.svg");
    plot_angles(
        &path,
        "Long",
        "angle [deg]",
        &t,
        &[
            Series::new("with gap", &v, 0),
            Series::new("dashed", &w, 1).dashed(),
            Series::new("all nan", &all_nan, 2),
        ],
    )
    .expect("plot");
    let svg = read(&path);
    assert!(svg.starts_with("<svg") && svg.contains("all nan") && svg.contains("with gap"));
    assert!(svg.len() < 1_500_000, "svg is {} bytes", svg.len());

    // Entirely empty / NaN input, including NaN time stamps.
    let path = dir.path().join("empty.svg");
    let tn = [f64::NAN, f64::NAN];
    let vn = [f64::NAN, 1.0];
    plot_angles(&path, "Empty", "x [-]", &tn, &[Series::new("nan", &vn, 0)]).expect("plot");
    assert!(read(&path).starts_with("<svg"));
    let path = dir.path().join("none.svg");
    plot_angles(&path, "None", "x [-]", &[], &[]).expect("plot");
    assert!(read(&path).starts_with("<svg"));
}

#[test]
fn downsampling_limits_points_and_keeps_extremes_and_gaps() {
    let n = 60_000;
    let t: Vec<f64> = (0..n).map(|i| i as f64).collect();
    let mut v: Vec<f64> = t.iter().map(|x| (x * 0.001).sin()).collect();
    v[30_000] = 5.0; // spike must survive
    for x in v.iter_mut().skip(40_000).take(1_000) {
        *x = f64::NAN;
    }
    let segs = downsample_segments(&t, &v, MAX_PLOT_POINTS);
    let total: usize = segs.iter().map(Vec::len).sum();
    assert!(total <= MAX_PLOT_POINTS, "{total}");
    assert!(segs.len() >= 2, "gap must split the line");
    assert!(segs.iter().flatten().any(|p| p.1 == 5.0));
    assert!(segs
        .iter()
        .flatten()
        .all(|p| p.0.is_finite() && p.1.is_finite()));
    // Short series are kept exactly.
    let s = downsample_segments(&[0.0, 1.0, 2.0], &[1.0, f64::NAN, 3.0], 10);
    assert_eq!(s, vec![vec![(0.0, 1.0)], vec![(2.0, 3.0)]]);
}

#[test]
fn band_and_flag_plots() {
    let dir = tempfile::tempdir().expect("tempdir");
    let n = 20_000;
    let t: Vec<f64> = (0..n).map(|i| i as f64 * 0.01).collect();
    let est: Vec<f64> = t.iter().map(|x| 0.2 * (-x / 30.0).exp() + 0.05).collect();
    let mut sigma: Vec<f64> = t.iter().map(|x| 0.1 * (-x / 50.0).exp()).collect();
    sigma[100] = f64::NAN;
    let truth = vec![0.05; n];
    let path = dir.path().join("band.svg");
    plot_band(
        &path,
        "z bias",
        "bias [deg/s]",
        &t,
        &[Band {
            label: "b_z estimate",
            estimate: &est,
            sigma: &sigma,
            truth: Some(&truth),
            truth_label: "b_z truth",
            style: 0,
        }],
    )
    .expect("band");
    let svg = read(&path);
    assert!(svg.starts_with("<svg"));
    assert!(svg.contains("b_z estimate") && svg.contains("b_z truth") && svg.contains("±1σ"));
    assert!(svg.contains("<polygon"), "band polygon expected");

    let accel: Vec<bool> = (0..n).map(|i| (i / 700) % 3 == 0).collect();
    let gnss: Vec<bool> = (0..n).map(|i| i % 20 == 0).collect();
    let path = dir.path().join("flags.svg");
    plot_flags(
        &path,
        "flags",
        &t,
        &[("acceleration detected", &accel), ("GNSS used", &gnss)],
    )
    .expect("flags");
    let svg = read(&path);
    assert!(svg.starts_with("<svg"));
    assert!(svg.contains("acceleration detected") && svg.contains("GNSS used"));
    assert!(svg.len() < 500_000, "{}", svg.len());
}

#[test]
fn length_mismatch_is_an_error() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("bad.svg");
    let r = plot_angles(&path, "x", "y", &[0.0, 1.0], &[Series::new("s", &[1.0], 0)]);
    assert!(matches!(
        r,
        Err(PlotError::LengthMismatch {
            len: 1,
            t_len: 2,
            ..
        })
    ));
    let r = plot_flags(&path, "x", &[0.0], &[("f", &[true, false])]);
    assert!(matches!(r, Err(PlotError::LengthMismatch { .. })));
}

#[test]
fn unwritable_path_is_an_error_not_a_panic() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("no_such_dir").join("x.svg");
    let r = plot_angles(
        &path,
        "x",
        "y",
        &[0.0, 1.0],
        &[Series::new("s", &[1.0, 2.0], 0)],
    );
    assert!(matches!(r, Err(PlotError::Draw(_))), "{r:?}");
}
