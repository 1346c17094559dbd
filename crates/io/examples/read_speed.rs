//! Read every recording under a folder and print the reading speed.
//!
//! ```text
//! cargo run --release -p cascade-ahrs-io --example read_speed -- ../shared/data
//! ```

use std::process::ExitCode;
use std::time::Instant;

use cascade_ahrs_io::{find_recordings, IoError, Recording, TaggedRows};

fn run(root: &str) -> Result<(), IoError> {
    let dirs = find_recordings(root)?;
    if dirs.is_empty() {
        println!("no recordings under {root}");
        return Ok(());
    }
    let mut total_rows = 0u64;
    let mut total_imu = 0u64;
    let mut total_bytes = 0u64;
    let start = Instant::now();
    for dir in &dirs {
        let rec = Recording::open(dir)?;
        let t0 = Instant::now();
        let mut rows = 0u64;
        let mut imu = rec.imu()?;
        let mut checksum = 0.0f64;
        for r in &mut imu {
            let r = r?;
            checksum += r.acc_m_s2[2];
            rows += 1;
        }
        let imu_rows = rows;
        let imu_s = t0.elapsed().as_secs_f64();
        if let Some(g) = rec.gnss()? {
            let (v, _) = g.read_all()?;
            rows += v.len() as u64;
        }
        if let Some(t) = rec.truth()? {
            for r in t {
                let _ = r?;
                rows += 1;
            }
        }
        let s = t0.elapsed().as_secs_f64();
        let bytes: u64 = [
            Some(&rec.imu_path),
            rec.gnss_path.as_ref(),
            rec.truth_path.as_ref(),
        ]
        .into_iter()
        .flatten()
        .filter_map(|p| std::fs::metadata(p).ok())
        .map(|m| m.len())
        .sum();
        total_rows += rows;
        total_imu += imu_rows;
        total_bytes += bytes;
        println!(
            "{:55} imu {:>7} rows {:>6.2} M rows/s | all files {:>7} rows in {:.3} s = {:>5.2} M rows/s, {:>6.1} MB/s (check {checksum:.3})",
            rec.name(),
            imu_rows,
            imu_rows as f64 / imu_s / 1e6,
            rows,
            s,
            rows as f64 / s / 1e6,
            bytes as f64 / s / 1e6,
        );
        println!("    {}", imu.report().to_string().replace('\n', "\n    "));
    }
    let s = start.elapsed().as_secs_f64();
    println!(
        "total: {} recordings, {total_rows} rows ({total_imu} IMU), {:.1} MB in {s:.3} s = {:.2} M rows/s, {:.1} MB/s",
        dirs.len(),
        total_bytes as f64 / 1e6,
        total_rows as f64 / s / 1e6,
        total_bytes as f64 / s / 1e6
    );
    Ok(())
}

fn main() -> ExitCode {
    let root = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "../shared/data".to_string());
    match run(&root) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
