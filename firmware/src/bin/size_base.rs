//! Baseline for the estimator's flash size: the same runtime, panic handler
//! and semihosting exit as `size-f64`/`size-f32`, without the estimator.
#![no_std]
#![no_main]

use cortex_m_rt::entry;
use cortex_m_semihosting::debug;

#[entry]
fn main() -> ! {
    // The same input/output traffic as the estimator probes, minus the estimator.
    let mut acc = 0.0f64;
    for k in 0..4u32 {
        acc += core::hint::black_box(f64::from(k));
    }
    core::hint::black_box(acc);
    debug::exit(debug::EXIT_SUCCESS);
    cortex_m::asm::udf()
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    debug::exit(debug::EXIT_FAILURE);
    cortex_m::asm::udf()
}
