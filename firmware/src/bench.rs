//! Side measurements (printed as `timing` lines, never compared with the host):
//! the cost of each libm function the estimator calls, and how much stack the
//! estimator updates use.

use crate::meter::Meter;
use crate::out::Out;
use cascade_ahrs::{Estimator, Params};
use cascade_ahrs_replay::{gnss_step, imu_step, Sample, Stats, Stream};
use core::fmt::Write;

fn line(out: &mut Out, ty: &str, name: &str, s: &Stats) {
    let (i, f) = s.mean_centi();
    let _ = writeln!(
        out,
        "timing libm {ty} {name} n={} mean={i}.{f:02} min={} max={}",
        s.count, s.min, s.max
    );
}

/// `vsqrt.f64`: the hardware square root the M7 has (correctly rounded, like
/// libm's software `sqrt`), for comparison.
#[cfg(dp_fpu)]
#[inline(never)]
fn hw_sqrt(x: f64) -> f64 {
    let y: f64;
    // SAFETY: a register-only FPU instruction.
    unsafe {
        core::arch::asm!("vsqrt.f64 {y}, {x}", x = in(dreg_low16) x, y = lateout(dreg_low16) y, options(pure, nomem, nostack))
    };
    y
}

/// `vsqrt.f32`.
#[cfg(dp_fpu)]
#[inline(never)]
fn hw_sqrtf(x: f32) -> f32 {
    let y: f32;
    // SAFETY: a register-only FPU instruction.
    unsafe {
        core::arch::asm!("vsqrt.f32 {y}, {x}", x = in(sreg) x, y = lateout(sreg) y, options(pure, nomem, nostack))
    };
    y
}

macro_rules! wrap {
    ($name:ident, $f:path, $t:ty) => {
        #[inline(never)]
        fn $name(x: $t) -> $t {
            $f(x)
        }
    };
    ($name:ident, $f:path, $t:ty, 2) => {
        #[inline(never)]
        fn $name(x: ($t, $t)) -> $t {
            $f(x.0, x.1)
        }
    };
}

wrap!(sqrt, libm::sqrt, f64);
wrap!(sin, libm::sin, f64);
wrap!(cos, libm::cos, f64);
wrap!(acos, libm::acos, f64);
wrap!(exp, libm::exp, f64);
wrap!(floor, libm::floor, f64);
wrap!(atan2, libm::atan2, f64, 2);
wrap!(hypot, libm::hypot, f64, 2);
wrap!(sqrtf, libm::sqrtf, f32);
wrap!(sinf, libm::sinf, f32);
wrap!(cosf, libm::cosf, f32);
wrap!(acosf, libm::acosf, f32);
wrap!(expf, libm::expf, f32);
wrap!(floorf, libm::floorf, f32);
wrap!(atan2f, libm::atan2f, f32, 2);
wrap!(hypotf, libm::hypotf, f32, 2);

/// Inputs in the ranges the estimator uses (angles, small rates, norms).
const X: [f64; 8] = [0.001, 0.02, 0.3, 0.7, 0.99, 1.3, 2.9, 96.2];
const XY: [(f64, f64); 8] = [
    (0.01, 0.999),
    (-0.3, 0.95),
    (0.7, -0.7),
    (-0.9, -0.4),
    (9.7, 0.2),
    (-0.02, -9.8),
    (3.0, 4.0),
    (1e-3, 2e-3),
];

/// Per-call cost of each libm function (including the call), f64 and f32.
pub fn libm_costs(out: &mut Out, m: &mut Meter) {
    let xf: [f32; 8] = X.map(|v| v as f32);
    let xyf: [(f32, f32); 8] = XY.map(|(a, b)| (a as f32, b as f32));
    let acos_in = X.map(|v| if v > 1.0 { 0.5 } else { v });
    let acos_inf = xf.map(|v| if v > 1.0 { 0.5 } else { v });
    let neg = X.map(|v| -v);
    let negf = xf.map(|v| -v);
    line(out, "f64", "sqrt", &m.each(&X, sqrt));
    #[cfg(dp_fpu)]
    line(out, "f64", "vsqrt.f64", &m.each(&X, hw_sqrt));
    line(out, "f64", "sin", &m.each(&X, sin));
    line(out, "f64", "cos", &m.each(&X, cos));
    line(out, "f64", "atan2", &m.each(&XY, atan2));
    line(out, "f64", "acos", &m.each(&acos_in, acos));
    line(out, "f64", "exp", &m.each(&neg, exp));
    line(out, "f64", "hypot", &m.each(&XY, hypot));
    line(out, "f64", "floor", &m.each(&X, floor));
    line(out, "f32", "sqrtf", &m.each(&xf, sqrtf));
    #[cfg(dp_fpu)]
    line(out, "f32", "vsqrt.f32", &m.each(&xf, hw_sqrtf));
    line(out, "f32", "sinf", &m.each(&xf, sinf));
    line(out, "f32", "cosf", &m.each(&xf, cosf));
    line(out, "f32", "atan2f", &m.each(&xyf, atan2f));
    line(out, "f32", "acosf", &m.each(&acos_inf, acosf));
    line(out, "f32", "expf", &m.each(&negf, expf));
    line(out, "f32", "hypotf", &m.each(&xyf, hypotf));
    line(out, "f32", "floorf", &m.each(&xf, floorf));
}

/// What `paint_below` writes.
const PAINT: u32 = 0xA5C3_5A3C;
/// Bytes below the current stack pointer that are painted and scanned.
const WINDOW: usize = 32 * 1024;
/// Bytes just below the stack pointer left alone (the callee frames that
/// `paint_below` and the loop itself use are above this).
const GAP: usize = 256;

/// Stack bytes used below the caller's frame by replaying `stream` through
/// `imu_step`/`gnss_step` (the deepest update of the whole stream).
#[inline(never)]
pub fn update_stack_bytes<T: Sample>(stream: &Stream<'_>) -> Option<u32> {
    let mut est = Estimator::<T>::new(Params::default(), stream.dt_s).ok()?;
    let sp = cortex_m::register::msp::read() as usize;
    let top = sp - GAP;
    let bottom = top - WINDOW;
    // SAFETY: [bottom, top) lies below the live stack (nothing else runs: no
    // interrupts are enabled) and inside RAM (the stack is 4 MiB).
    unsafe {
        let mut p = bottom;
        while p < top {
            core::ptr::write_volatile(p as *mut u32, PAINT);
            p += 4;
        }
    }
    let conv = |v: [f64; 3]| v.map(T::from_f64);
    let mut j = 0;
    for i in 0..stream.n_imu() {
        let s = stream.imu(i);
        imu_step(&mut est, s.t_s, &conv(s.gyr_rad_s), &conv(s.acc_m_s2));
        while j < stream.n_gnss() && stream.gnss(j).t_s <= s.t_s {
            let g = stream.gnss(j);
            gnss_step(&mut est, g.t_s, &conv(g.vel_ned_m_s));
            j += 1;
        }
    }
    core::hint::black_box(&est);
    // SAFETY: as above.
    let lowest = unsafe {
        let mut p = bottom;
        while p < top && core::ptr::read_volatile(p as *const u32) == PAINT {
            p += 4;
        }
        p
    };
    if lowest == bottom {
        return None; // overflowed the window
    }
    Some((sp - lowest) as u32)
}
