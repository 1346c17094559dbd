//! Baseline for the estimator's flash size: the same runtime, panic handler
//! and semihosting exit as `size-f64`/`size-f32`, without the estimator.
#![no_std]
#![no_main]

#[path = "../probe/mod.rs"]
mod probe;

#[cortex_m_rt::entry]
fn main() -> ! {
    // The same input/output traffic as the estimator probes, minus the estimator.
    let mut acc = 0.0f64;
    for k in 0..4u32 {
        acc += core::hint::black_box(f64::from(k));
    }
    core::hint::black_box(acc);
    probe::exit(cortex_m_semihosting::debug::EXIT_SUCCESS)
}
