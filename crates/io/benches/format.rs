//! Cost of the `%.9g` number formatting that every CSV writer uses (an estimate row is 22
//! numbers): `cargo bench -p cascade-ahrs-io --bench format`.

use std::hint::black_box;

use cascade_ahrs_io::{push_g, TIME_DIGITS, VALUE_DIGITS};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};

/// 1000 rows of values with the magnitudes of an estimate CSV (angles in degrees, sigmas,
/// biases, a unit vector, accelerations), from a fixed linear congruential sequence.
fn rows() -> Vec<[f64; 21]> {
    let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next = move || {
        x = x.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
        (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    (0..1000)
        .map(|i| {
            let mut r = [0.0; 21];
            r[0] = 0.01 * f64::from(i);
            for (k, v) in r.iter_mut().enumerate().skip(1) {
                let scale = [360.0, 1.0, 0.01, 1.0, 3.0][k % 5];
                *v = next() * scale;
            }
            r
        })
        .collect()
}

fn bench_format(c: &mut Criterion) {
    let rows = rows();
    let mut g = c.benchmark_group("format");
    g.throughput(Throughput::Elements(rows.len() as u64));
    g.bench_function("estimate_rows", |b| {
        let mut line = String::with_capacity(256);
        b.iter(|| {
            for r in &rows {
                line.clear();
                push_g(&mut line, r[0], TIME_DIGITS);
                for v in &r[1..] {
                    line.push(',');
                    push_g(&mut line, *v, VALUE_DIGITS);
                }
                black_box(&line);
            }
        });
    });
    g.finish();
}

criterion_group!(benches, bench_format);
criterion_main!(benches);
