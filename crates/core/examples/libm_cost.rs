//! Per-call cost of the libm functions the estimator uses (profiling aid).
//! Run: `cargo run --release -p cascade-ahrs --example libm_cost`.
use cascade_ahrs::Real;
use std::hint::black_box;
use std::time::Instant;

fn time<T: Real>(name: &str, f: impl Fn(T) -> T) {
    let n = 5_000_000;
    let mut acc = T::ZERO;
    let t0 = Instant::now();
    for i in 0..n {
        acc += f(black_box(T::from_f64(1.0 + (i % 100) as f64 * 0.01)));
    }
    black_box(acc);
    println!(
        "{name}: {:.2} ns",
        t0.elapsed().as_nanos() as f64 / n as f64
    );
}

fn main() {
    time::<f64>("sqrt f64", |x| x.sqrt());
    time::<f32>("sqrt f32", |x| x.sqrt());
    time::<f64>("sin f64", |x| x.sin());
    time::<f32>("sin f32", |x| x.sin());
    time::<f64>("atan2 f64", |x| x.atan2(T1::<f64>::one()));
    time::<f32>("atan2 f32", |x| x.atan2(T1::<f32>::one()));
}

struct T1<T>(T);
impl<T: Real> T1<T> {
    fn one() -> T {
        T::ONE
    }
}
