//! Wall-clock cost per IMU sample of the whole cascade on S2 (profiling aid; the
//! criterion benchmark is `cargo bench -p cascade-ahrs-baselines --bench cost`).
//! Run: `cargo run --release -p cascade-ahrs --example cascade_cost`.
use cascade_ahrs::{Estimator, Params, Real};
use cascade_ahrs_sim::{simulate, Profile, Scenario, SimConfig};
use std::hint::black_box;
use std::time::Instant;

fn run<T: Real>(name: &str, p: Params) {
    let sim = simulate(&SimConfig::new(Scenario::S2, Profile::Consumer, 1));
    let imu: Vec<(f64, [T; 3], [T; 3])> = sim
        .imu
        .iter()
        .map(|s| {
            (
                s.t_s,
                s.gyr_rad_s.map(T::from_f64),
                s.acc_m_s2.map(T::from_f64),
            )
        })
        .collect();
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let mut e = Estimator::<T>::new(p, sim.dt_s).unwrap_or_else(|e| panic!("{e}"));
        let t0 = Instant::now();
        for (k, (t, g, a)) in imu.iter().enumerate() {
            black_box(e.update_imu(*t, *g, *a));
            if k % 20 == 0 {
                let v = sim.gnss[k / 20].vel_ned_m_s.map(T::from_f64);
                black_box(e.update_gnss(sim.gnss[k / 20].t_s, v));
            }
        }
        best = best.min(t0.elapsed().as_nanos() as f64 / imu.len() as f64);
    }
    println!("{name}: {best:.1} ns per IMU sample");
}

fn main() {
    run::<f32>("f32 recommended", Params::default());
    run::<f64>("f64 recommended", Params::default());
    run::<f32>("f32 paper", Params::paper());
}
