//! Puts `memory.x` where cortex-m-rt's `link.x` finds it, and tells the code
//! whether the build targets the double-precision FPU (`-C target-cpu=cortex-m7`
//! from `.cargo/config.toml`; stable Rust does not expose Arm FPU features to
//! `cfg(target_feature)`).
use std::{env, fs, path::PathBuf};

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("OUT_DIR set by cargo"));
    fs::copy("memory.x", out.join("memory.x")).expect("copy memory.x");
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=memory.x");
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=data/replay.bin");

    println!("cargo:rustc-check-cfg=cfg(dp_fpu)");
    let flags = env::var("CARGO_ENCODED_RUSTFLAGS").unwrap_or_default();
    let flags: Vec<&str> = flags.split('\x1f').collect();
    let cpu_m7 = flags
        .windows(2)
        .any(|w| w[0] == "-C" && w[1] == "target-cpu=cortex-m7")
        || flags.contains(&"-Ctarget-cpu=cortex-m7");
    let no_fp64 = flags.iter().any(|f| f.contains("-fp64"));
    if cpu_m7 && !no_fp64 {
        println!("cargo:rustc-cfg=dp_fpu");
    } else if env::var("TARGET").is_ok_and(|t| t.starts_with("thumbv7em")) {
        println!(
            "cargo:warning=built without -C target-cpu=cortex-m7: f64 runs in soft-float \
             (see firmware/.cargo/config.toml)"
        );
    }
}
