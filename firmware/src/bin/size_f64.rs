//! Flash probe: everything a program needs to run the `f64` estimator
//! (construction with parameter validation, IMU and GNSS updates, the
//! getters), fed from `black_box` so nothing is optimised away. Its
//! `.text + .rodata` minus `size-base`'s is the estimator's flash cost.
#![no_std]
#![no_main]

use cascade_ahrs::{Estimator, Params};
use core::hint::black_box;
use cortex_m_rt::entry;
use cortex_m_semihosting::debug;

#[entry]
fn main() -> ! {
    let dt = black_box(0.005f64);
    let Ok(mut est) = Estimator::<f64>::new(Params::default(), dt) else {
        debug::exit(debug::EXIT_FAILURE);
        cortex_m::asm::udf()
    };
    for k in 0..black_box(4u32) {
        let t = f64::from(k) * dt;
        let g: [f64; 3] = black_box([0.0; 3]);
        let a: [f64; 3] = black_box([0.0, 0.0, -9.81]);
        black_box(est.update_imu(t, g, a));
        let v: [f64; 3] = black_box([1.0, 2.0, 0.0]);
        black_box(est.update_gnss(t, v));
        black_box((
            est.roll_rad(),
            est.pitch_rad(),
            est.yaw_rad(),
            est.gyro_bias_rad_s(),
        ));
    }
    debug::exit(debug::EXIT_SUCCESS);
    cortex_m::asm::udf()
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    debug::exit(debug::EXIT_FAILURE);
    cortex_m::asm::udf()
}
