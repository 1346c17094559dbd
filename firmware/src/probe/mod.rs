//! What the flash probes share: the exit on panic, and the estimator traffic of
//! `size-f64`/`size-f32` (construction with parameter validation, IMU and GNSS
//! updates, the getters), fed from `black_box` so nothing is optimised away.
//! Included by each probe binary with `#[path]`; `size-base` uses only the panic
//! handler, so the probes differ from it by the estimator alone.

use cortex_m_semihosting::debug;

/// Exit through semihosting with `status` (never returns).
pub fn exit(status: debug::ExitStatus) -> ! {
    debug::exit(status);
    cortex_m::asm::udf()
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    exit(debug::EXIT_FAILURE)
}

/// Build the estimator in precision `T` and run four IMU and GNSS updates through it.
#[allow(dead_code)] // `size-base` does not call it
pub fn exercise<T: cascade_ahrs::Real>() -> ! {
    use cascade_ahrs::{Estimator, Params};
    use core::hint::black_box;
    let dt = black_box(0.005f64);
    let Ok(mut est) = Estimator::<T>::new(Params::default(), dt) else {
        exit(debug::EXIT_FAILURE)
    };
    let v3 = |v: [f64; 3]| black_box(v.map(T::from_f64));
    for k in 0..black_box(4u32) {
        let t = f64::from(k) * dt;
        black_box(est.update_imu(t, v3([0.0; 3]), v3([0.0, 0.0, -9.81])));
        black_box(est.update_gnss(t, v3([1.0, 2.0, 0.0])));
        black_box((
            est.roll_rad(),
            est.pitch_rad(),
            est.yaw_rad(),
            est.gyro_bias_rad_s(),
        ));
    }
    exit(debug::EXIT_SUCCESS)
}
