//! Speed of the replay loop over a recording held in memory (IMU samples per second, one
//! thread): the estimator alone, with every output of the estimate CSV, and with the
//! quaternion as well (what the Python `run_batch` collects).
//!
//! `cargo run --release -p cascade-ahrs-pipeline --example replay_speed -- data/gis-drive-seed1`
//!
//! An optional second argument is a parameter file (as `--params`, on the recommended
//! defaults), e.g. one that switches features off to see what they cost in time.

use cascade_ahrs::{Estimator, Params};
use cascade_ahrs_pipeline::logs::{self, Source};
use cascade_ahrs_pipeline::replay;
use std::hint::black_box;
use std::time::Instant;

fn best_of(reps: usize, mut f: impl FnMut()) -> f64 {
    (0..reps)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

fn main() -> anyhow::Result<()> {
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "data/gis-drive-seed1".into());
    let l = logs::load(&Source {
        recording: Some(path.into()),
        ..Source::default()
    })?;
    let n = l.imu.len() as f64;
    let p = match std::env::args().nth(2) {
        Some(file) => cascade_ahrs_pipeline::params_file::read(
            std::path::Path::new(&file),
            cascade_ahrs::Mode::Recommended,
        )?,
        None => Params::default(),
    };
    let run = |mode: u8| {
        let Ok(mut est) = Estimator::<f64>::new(p, l.nominal_dt_s) else {
            return;
        };
        let mut acc = 0.0;
        replay::run(
            &mut est,
            l.imu.iter().copied(),
            l.gnss.iter().copied(),
            |t, e| match mode {
                0 => acc += t,
                1 => acc += replay::snapshot(e, t).roll_rad,
                _ => {
                    acc += replay::snapshot(e, t).roll_rad;
                    acc += e.quaternion()[0];
                }
            },
        );
        black_box(acc);
    };
    for (mode, what) in [
        (0, "estimator only"),
        (1, "+ every estimate CSV output"),
        (2, "+ quaternion"),
    ] {
        let s = best_of(7, || run(mode));
        println!(
            "{what:30} {:6.2} M samples/s ({:.0} ns/sample)",
            n / s / 1e6,
            s / n * 1e9
        );
    }
    Ok(())
}
