//! The fast line splitter and the csv crate give the same rows, faults, reports and errors.
//!
//! A quoted field hands the rest of a file to the csv crate, and the csv crate strips the quotes
//! of a number: quoting one field of a line must change nothing that a reader reports.

use std::io::{Cursor, Read};

use cascade_ahrs_io::{
    GnssReader, ImuReader, LogLayout, ReadOptions, TaggedRows, TimeFault, TruthReader,
};
use proptest::prelude::*;

/// Everything a reader reports, as text: each row with its fault (or the error), then the report.
fn transcript<R: TaggedRows>(mut r: R) -> Vec<String>
where
    R::Row: std::fmt::Debug,
{
    let mut out = Vec::new();
    while let Some(x) = r.next_tagged() {
        match x {
            Ok((row, fault)) => out.push(format!("{row:?} {fault:?}")),
            Err(e) => out.push(format!("error: {e}")),
        }
    }
    out.push(format!("{:?}", r.report()));
    out
}

/// A reader that hands out its data in pieces of at most `max` bytes.
struct Pieces {
    data: Vec<u8>,
    at: usize,
    max: usize,
}

impl Read for Pieces {
    fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
        let n = (self.data.len() - self.at).min(out.len()).min(self.max);
        out[..n].copy_from_slice(&self.data[self.at..self.at + n]);
        self.at += n;
        Ok(n)
    }
}

/// `text` with the first field of line `line` (0-based) in quotes; `None` when that line is
/// blank or a comment (quoting would make it a record).
fn quote_first_field(text: &str, line: usize) -> Option<String> {
    let mut lines: Vec<String> = text.split('\n').map(str::to_string).collect();
    let l = lines.get_mut(line)?;
    if l.trim_end_matches('\r').is_empty() || l.starts_with('#') {
        return None;
    }
    let end = l.find(',').unwrap_or(l.trim_end_matches('\r').len());
    l.insert(end, '"');
    l.insert(0, '"');
    Some(lines.join("\n"))
}

fn imu(text: &str, opts: &ReadOptions, max_read: usize) -> Vec<String> {
    let src = Pieces {
        data: text.as_bytes().to_vec(),
        at: 0,
        max: max_read,
    };
    match ImuReader::from_reader(src, "imu.csv", opts) {
        Ok(r) => transcript(r),
        Err(e) => vec![format!("open: {e}")],
    }
}

fn imu_text(n: usize, eol: &str) -> String {
    let mut s = format!("t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z{eol}");
    for i in 0..n {
        let t = if i % 97 == 50 { i - 1 } else { i };
        s.push_str(&format!(
            "{},{:.9},{:.9},-0.00106465084,{:e},0,-9.80665{eol}",
            t as f64 * 0.01,
            (i as f64).sin(),
            (i as f64 * 0.37).cos(),
            (i as f64 + 0.5) * 1e-7,
        ));
        if i % 1000 == 999 {
            // a duplicate row, a blank line
            s.push_str(&format!(
                "{},0,0,-0.00106465084,0,0,-9.80665{eol}",
                t as f64 * 0.01
            ));
            s.push_str(&format!(
                "{},0,0,-0.00106465084,0,0,-9.80665{eol}",
                t as f64 * 0.01
            ));
            s.push_str(eol);
        }
    }
    s
}

#[test]
fn quoting_a_field_late_in_a_large_file_changes_nothing() {
    let opts = ReadOptions::default();
    for eol in ["\n", "\r\n"] {
        let text = imu_text(20_000, eol);
        let plain = imu(&text, &opts, usize::MAX);
        assert!(plain.len() > 20_000, "{}", plain.len());
        assert!(plain.iter().any(|l| l.ends_with(" Duplicate")));
        assert!(plain.iter().any(|l| l.ends_with(" Repeated")));
        for line in [1, 2, 9_000, 19_999] {
            let quoted = quote_first_field(&text, line).expect("a data line");
            assert_eq!(
                plain,
                imu(&quoted, &opts, usize::MAX),
                "line {line} {eol:?}"
            );
        }
        // Small reads: many refills of the buffer.
        assert_eq!(plain, imu(&text, &opts, 777));
    }
}

#[test]
fn errors_after_the_hand_over_name_the_same_line() {
    let mut text = imu_text(5_000, "\n");
    text.push_str("98,1,2,3,4,5,6\n99,1,2,x,4,5,6\n");
    let plain = imu(&text, &ReadOptions::default(), usize::MAX);
    let last = plain.iter().rev().nth(1).expect("an error");
    assert!(
        last.contains("imu.csv:5018:4 (column gyr_z): expected a number, found \"x\""),
        "{last}"
    );
    let quoted = quote_first_field(&text, 3_000).expect("a data line");
    assert_eq!(plain, imu(&quoted, &ReadOptions::default(), usize::MAX));
}

#[test]
fn gnss_truth_and_layout_readers_agree_with_the_csv_crate() {
    let gnss = "t_s,vel_n,vel_e,vel_d,lat_deg,lon_deg,alt_m\n0,1,2,3,,,\n0.1,1.5,2,3,45.5,7.25,300\n0.1,1.5,2,3,45.5,7.25,300\n0.3, 1 ,2,3,1e2,inf,\n0.4,1,2,3,,,\n";
    let truth = "t_s,qw,qx,qy,qz,roll_deg,pitch_deg,yaw_deg,movement\n0,1,0,0,0,0,0,0,1\n0.1,,,,,,,,\n0.2,0.5,0.5,0.5,0.5,1.5e-3,-0,90,0\n0.3,1,0,0,0,0,0,0,true\n";
    for line in 1..5 {
        let q = quote_first_field(gnss, line).expect("a data line");
        let a = transcript(
            GnssReader::from_reader(Cursor::new(gnss), "g.csv", &ReadOptions::default())
                .expect("open"),
        );
        let b = transcript(
            GnssReader::from_reader(Cursor::new(q), "g.csv", &ReadOptions::default())
                .expect("open"),
        );
        assert_eq!(a, b, "gnss line {line}");
        let q = quote_first_field(truth, line).expect("a data line");
        let a = transcript(
            TruthReader::from_reader(Cursor::new(truth), "t.csv", &ReadOptions::default())
                .expect("open"),
        );
        let b = transcript(
            TruthReader::from_reader(Cursor::new(q), "t.csv", &ReadOptions::default())
                .expect("open"),
        );
        assert_eq!(a, b, "truth line {line}");
    }
    let layout = LogLayout::from_toml_str(
        "header = false\ncomment = \"#\"\nskip_lines = 1\n[time]\ncolumn = 0\nunit = \"ms\"\n[gyro]\ncolumns = [1,2,3]\nunit = \"deg/s\"\n[accel]\ncolumns = [4,5,6]\nunit = \"g\"\n",
        "l.toml",
    )
    .expect("layout");
    let log = "preamble \"x\"\n0,1,2,3,0,0,1\n# comment \"\n10,1,2,3,0,0,1\n\n20,1,2,3,0,0,1\n20,1,2,3,0,0,1\n";
    let read = |text: &str| {
        let r = layout
            .imu_from_reader(
                Cursor::new(text.to_string()),
                "log.csv",
                &ReadOptions::default(),
            )
            .expect("open");
        transcript(r)
    };
    let plain = read(log);
    assert_eq!(plain.len(), 5, "{plain:?}");
    assert!(
        plain[3].ends_with(&format!(" {:?}", TimeFault::Duplicate)),
        "{plain:?}"
    );
    for line in [1, 3, 5, 6] {
        let q = quote_first_field(log, line).expect("a data line");
        assert_eq!(plain, read(&q), "layout line {line}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn fast_path_matches_csv_crate_on_csv_like_text(
        rows in proptest::collection::vec(
            proptest::collection::vec("(-?[0-9]{0,3}(\\.[0-9]{0,12})?|[0-9]e-?[0-9]|nan| 1 |x|)", 5..9),
            1..40,
        ),
        eols in proptest::collection::vec(0u8..6, 40),
        line in 1usize..40,
        skip_bad in any::<bool>(),
        max_read in 1usize..64,
    ) {
        let mut text = String::from("t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n");
        for (i, r) in rows.iter().enumerate() {
            text.push_str(&r.join(","));
            text.push_str(match eols[i] { 0 => "\r\n", 1 => "\n\n", 2 => "\n# note\n", _ => "\n" });
        }
        let opts = ReadOptions { skip_bad_rows: skip_bad, max_listed: 3, ..ReadOptions::default() };
        let plain = imu(&text, &opts, usize::MAX);
        prop_assert_eq!(&plain, &imu(&text, &opts, max_read));
        if let Some(quoted) = quote_first_field(&text, line) {
            prop_assert_eq!(&plain, &imu(&quoted, &opts, usize::MAX));
        }
    }
}
