//! Summary statistics and angle helpers.
//!
//! [`Stats`] summarises a set of errors by count, mean, RMSE, maximum absolute value and
//! (population) standard deviation, so that `rmse² = mean² + std²` as in RESULTS.md §0.
//! Values are accumulated online with Welford's algorithm ([`StatsAccumulator`]).

use serde::{Deserialize, Deserializer, Serialize};
use std::f64::consts::PI;

/// Summary of a set of scalar errors. The unit is that of the inputs (the metric structs
/// say which, e.g. degrees or °/s).
///
/// An empty set has `n == 0` and all other fields NaN. A NaN input makes the
/// statistics NaN (a diverged estimate shows up rather than being hidden). NaN
/// fields serialize as JSON `null` and deserialize back from `null` to NaN.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Stats {
    /// Number of values.
    pub n: usize,
    /// Arithmetic mean (the bias of the error).
    #[serde(deserialize_with = "f64_or_nan")]
    pub mean: f64,
    /// Root mean square, `sqrt(Σx²/n)`; always `>= |mean|`.
    #[serde(deserialize_with = "f64_or_nan")]
    pub rmse: f64,
    /// Largest absolute value.
    #[serde(deserialize_with = "f64_or_nan")]
    pub max_abs: f64,
    /// Population standard deviation `sqrt(Σ(x−mean)²/n) = sqrt(rmse² − mean²)`.
    #[serde(deserialize_with = "f64_or_nan")]
    pub std: f64,
}

fn f64_or_nan<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

impl Stats {
    /// Statistics of an empty set: `n = 0`, every other field NaN.
    pub const EMPTY: Stats = Stats {
        n: 0,
        mean: f64::NAN,
        rmse: f64::NAN,
        max_abs: f64::NAN,
        std: f64::NAN,
    };

    /// `Some(self)` if at least one value was accumulated, else `None`.
    pub fn non_empty(self) -> Option<Stats> {
        (self.n > 0).then_some(self)
    }

    /// The same statistics with every value multiplied by `factor` (e.g. rad → deg).
    /// `factor` may be negative; `rmse`, `max_abs` and `std` stay non-negative.
    pub fn scaled(self, factor: f64) -> Stats {
        let a = factor.abs();
        Stats {
            n: self.n,
            mean: self.mean * factor,
            rmse: self.rmse * a,
            max_abs: self.max_abs * a,
            std: self.std * a,
        }
    }
}

impl FromIterator<f64> for Stats {
    /// Statistics of all values of the iterator (NaN included, see [`Stats`]).
    fn from_iter<I: IntoIterator<Item = f64>>(iter: I) -> Self {
        let mut acc = StatsAccumulator::new();
        acc.extend(iter);
        acc.stats()
    }
}

/// Online (single-pass, Welford) accumulator for [`Stats`].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StatsAccumulator {
    n: usize,
    mean: f64,
    m2: f64,
    max_abs: f64,
    has_nan: bool,
}

impl StatsAccumulator {
    /// An empty accumulator.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds one value.
    pub fn push(&mut self, x: f64) {
        self.n += 1;
        if x.is_nan() {
            self.has_nan = true;
            return;
        }
        let delta = x - self.mean;
        self.mean += delta / self.n as f64;
        self.m2 += delta * (x - self.mean);
        self.max_abs = self.max_abs.max(x.abs());
    }

    /// Number of values pushed so far.
    pub fn count(&self) -> usize {
        self.n
    }

    /// The statistics of the values pushed so far.
    pub fn stats(&self) -> Stats {
        if self.n == 0 {
            return Stats::EMPTY;
        }
        if self.has_nan {
            return Stats {
                n: self.n,
                ..Stats::EMPTY
            };
        }
        let var = (self.m2 / self.n as f64).max(0.0);
        // rmse² = mean² + var; written this way it can never fall below |mean|.
        let rmse = (self.mean * self.mean + var).sqrt().max(self.mean.abs());
        Stats {
            n: self.n,
            mean: self.mean,
            rmse,
            max_abs: self.max_abs,
            std: var.sqrt(),
        }
    }
}

impl Extend<f64> for StatsAccumulator {
    fn extend<I: IntoIterator<Item = f64>>(&mut self, iter: I) {
        for x in iter {
            self.push(x);
        }
    }
}

/// Wraps an angle in radians to (−π, π]. NaN stays NaN; ±∞ gives NaN.
pub fn wrap_pi(a: f64) -> f64 {
    if !a.is_finite() {
        return f64::NAN;
    }
    // already in (−π, π] (most calls): what the formula below returns for it, bit for bit
    if a > -PI && a <= PI {
        return a;
    }
    let two_pi = 2.0 * PI;
    let mut r = a - two_pi * ((a + PI) / two_pi).floor(); // in [−π, π) up to rounding
    if r <= -PI {
        r += two_pi;
    } else if r > PI {
        r -= two_pi;
    }
    r
}

/// Wraps an angle in degrees to (−180°, 180°]. NaN stays NaN.
pub fn wrap_180_deg(a_deg: f64) -> f64 {
    if !a_deg.is_finite() {
        return f64::NAN;
    }
    let mut r = a_deg - 360.0 * ((a_deg + 180.0) / 360.0).floor();
    if r <= -180.0 {
        r += 360.0;
    } else if r > 180.0 {
        r -= 360.0;
    }
    r
}

/// Wrapped difference `wrap_pi(a − b)` of two angles in radians, in (−π, π].
pub fn angle_diff(a: f64, b: f64) -> f64 {
    wrap_pi(a - b)
}

/// Circular mean of angles in radians, `atan2(Σ sin, Σ cos)`, in (−π, π].
/// `None` for an empty input or when the mean direction is undefined (resultant ≈ 0).
pub fn circular_mean(angles: impl IntoIterator<Item = f64>) -> Option<f64> {
    let (mut s, mut c, mut n) = (0.0, 0.0, 0usize);
    for a in angles {
        s += a.sin();
        c += a.cos();
        n += 1;
    }
    if n == 0 || !(s.is_finite() && c.is_finite()) || s.hypot(c) <= 1e-12 * n as f64 {
        return None;
    }
    Some(wrap_pi(s.atan2(c)))
}

/// Unwraps a sequence of angles in radians in place: each step is replaced by its wrapped
/// value so that the sequence has no ±2π jumps. NaN entries are left as NaN and skipped
/// (the next finite value continues from the last finite one).
pub fn unwrap_in_place(angles: &mut [f64]) {
    let mut prev: Option<(f64, f64)> = None; // (raw previous, unwrapped previous)
    for a in angles.iter_mut() {
        if !a.is_finite() {
            continue;
        }
        let raw = *a;
        let out = match prev {
            None => raw,
            Some((raw_prev, out_prev)) => out_prev + angle_diff(raw, raw_prev),
        };
        *a = out;
        prev = Some((raw, out));
    }
}

/// Least-squares line `y = intercept + slope·x` through the points; returns
/// `(slope, intercept)`. Non-finite points are ignored. `None` with fewer than two
/// distinct `x` values.
pub fn linear_fit(x: &[f64], y: &[f64]) -> Option<(f64, f64)> {
    let pts = || {
        x.iter()
            .zip(y)
            .filter(|(a, b)| a.is_finite() && b.is_finite())
            .map(|(a, b)| (*a, *b))
    };
    let n = pts().count();
    if n < 2 {
        return None;
    }
    let nf = n as f64;
    let (sx, sy) = pts().fold((0.0, 0.0), |(sx, sy), (a, b)| (sx + a, sy + b));
    let (mx, my) = (sx / nf, sy / nf);
    let (sxx, sxy) = pts().fold((0.0, 0.0), |(sxx, sxy), (a, b)| {
        let dx = a - mx;
        (sxx + dx * dx, sxy + dx * (b - my))
    });
    if sxx <= 0.0 || !sxx.is_finite() {
        return None;
    }
    let slope = sxy / sxx;
    Some((slope, my - slope * mx))
}
