//! Host reference for the firmware check: replays `firmware/data/replay.bin`
//! (the same bytes the firmware embeds, or `FILE`) through the same
//! `cascade-ahrs-replay` code, in `f64` then `f32`, and prints the same lines
//! as the firmware (which adds `timing` and `info` lines).
//!
//! ```text
//! host-replay [--perturb] [FILE]
//! ```
//!
//! `--perturb` flips the last mantissa bit of one input value (the x accelerometer of
//! the first sample of the first stream) before replaying: a negative control
//! showing that the comparison notices a one-ulp difference.

use cascade_ahrs_replay::{replay, NoMeter, Recording};
use std::fmt::Write as _;
use std::process::ExitCode;

static EMBEDDED: &[u8] = include_bytes!("../../data/replay.bin");

fn main() -> ExitCode {
    let mut perturb = false;
    let mut path = None;
    for a in std::env::args().skip(1) {
        match a.as_str() {
            "--perturb" => perturb = true,
            s if s.starts_with('-') => {
                eprintln!("usage: host-replay [--perturb] [FILE]");
                return ExitCode::FAILURE;
            }
            s => path = Some(s.to_string()),
        }
    }
    let mut bytes = match path {
        Some(p) => match std::fs::read(&p) {
            Ok(b) => b,
            Err(e) => {
                eprintln!("host-replay: cannot read {p}: {e}");
                return ExitCode::FAILURE;
            }
        },
        None => EMBEDDED.to_vec(),
    };
    if perturb {
        let off = match Recording::parse(&bytes)
            .ok()
            .and_then(|r| r.streams().next())
        {
            Some(s) => s.imu_bytes().as_ptr() as usize - bytes.as_ptr() as usize + 4 * 8,
            None => {
                eprintln!("host-replay: nothing to perturb");
                return ExitCode::FAILURE;
            }
        };
        bytes[off] ^= 1;
    }
    let rec = match Recording::parse(&bytes) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("host-replay: {e}");
            return ExitCode::FAILURE;
        }
    };
    let mut out = String::new();
    for stream in rec.streams() {
        if let Err(e) = replay::<f64, _, _>(&stream, &mut out, &mut NoMeter) {
            eprintln!("host-replay: {} f64: {e:?}", stream.name);
            return ExitCode::FAILURE;
        }
        if let Err(e) = replay::<f32, _, _>(&stream, &mut out, &mut NoMeter) {
            eprintln!("host-replay: {} f32: {e:?}", stream.name);
            return ExitCode::FAILURE;
        }
    }
    let _ = writeln!(out, "done");
    print!("{out}");
    ExitCode::SUCCESS
}
