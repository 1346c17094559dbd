//! Flash probe: everything a program needs to run the `f32` estimator (see
//! `probe`). Its `.text + .rodata` minus `size-base`'s is the estimator's
//! flash cost.
#![no_std]
#![no_main]

#[path = "../probe/mod.rs"]
mod probe;

#[cortex_m_rt::entry]
fn main() -> ! {
    probe::exercise::<f32>()
}
