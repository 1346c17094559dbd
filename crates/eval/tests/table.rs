use cascade_ahrs_eval::paper_tables::{table2, table3, table4, table5, table6, table7, MeanRmse};
use cascade_ahrs_eval::table::{fmt_f64, fmt_opt};
use cascade_ahrs_eval::{comparison_table, ComparisonRow, Stats, Table};

#[test]
fn table_renders_aligned_columns() {
    let mut t = Table::new(["angle", "mean", "RMSE"]);
    t.add_row(["roll", "0.7398", "0.8057"])
        .add_row(["heading ψ", "-0.0891", "10.7270"])
        .add_row(["x"]);
    let out = t.render();
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 5, "{out}");
    assert_eq!(lines[0], "angle      mean     RMSE");
    assert_eq!(lines[1], "---------  -------  -------");
    assert_eq!(lines[2], "roll        0.7398   0.8057");
    assert_eq!(lines[3], "heading ψ  -0.0891  10.7270");
    assert_eq!(lines[4], "x");
    assert_eq!(t.len(), 3);
    assert_eq!(format!("{t}"), out);
}

#[test]
fn number_formatting() {
    assert_eq!(fmt_f64(1.23456, 3), "1.235");
    assert_eq!(fmt_f64(f64::NAN, 3), "-");
    assert_eq!(fmt_opt(None, 2), "-");
    assert_eq!(fmt_opt(Some(-0.5), 2), "-0.50");
}

#[test]
fn comparison_table_has_paper_and_ours() {
    let ours = Stats::from_iter([0.5, 0.5]);
    let t = comparison_table(&[
        ComparisonRow {
            label: "roll [deg]".into(),
            paper: Some(table2::ROLL_DEG),
            ours: Some(ours),
        },
        ComparisonRow {
            label: "inclination [deg]".into(),
            paper: None,
            ours: None,
        },
    ]);
    let out = t.render();
    assert!(
        out.contains("0.7398") && out.contains("0.8057") && out.contains("0.5000"),
        "{out}"
    );
    assert!(out.lines().nth(3).is_some_and(|l| l.contains('-')));
}

#[test]
fn paper_numbers_satisfy_rmse_ge_abs_mean() {
    let all: [MeanRmse; 14] = [
        table2::ROLL_DEG,
        table2::PITCH_DEG,
        table2::HEADING_DEG,
        table3::BIAS_X,
        table3::BIAS_Y,
        table3::BIAS_Z,
        table4::MAG_HEADING_DEG,
        table4::GNSS_HEADING_DEG,
        table5::ROLL_DEG,
        table5::PITCH_DEG,
        table5::HEADING_DEG,
        table6::BIAS_X,
        table6::BIAS_Y,
        table6::BIAS_Z,
    ];
    for m in all {
        assert!(m.rmse >= m.mean.abs(), "{m:?}");
    }
    assert!((table2::ROLL_DEG.std() - 0.319).abs() < 1e-3);
    assert!((table4::GNSS_HEADING_DEG.std() - 0.045).abs() < 1e-3);
    assert_eq!(table7::PROPOSED_ROLL_RMSE_DEG, table5::ROLL_DEG.rmse);
    assert_eq!(table7::PROPOSED_PITCH_RMSE_DEG, table5::PITCH_DEG.rmse);
    const {
        assert!(table7::LEE_ROLL_RMSE_DEG > table7::PROPOSED_ROLL_RMSE_DEG);
        assert!(table7::LEE_PITCH_RMSE_DEG > table7::PROPOSED_PITCH_RMSE_DEG);
    }
}
