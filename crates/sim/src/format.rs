//! C `printf("%.Ng")`-style number formatting, used for the CSV files
//! (`%.9g` for values, `%.10g` for time, as in `shared/data/README.md`).

/// Format `x` with `significant` significant digits like C's `%.{significant}g`:
/// fixed notation when the decimal exponent X satisfies −4 ≤ X < P, scientific otherwise
/// (`1.5e+10`, `1e-05`), trailing zeros and a trailing decimal point removed.
///
/// Differences from C: negative zero prints as `0`; NaN and infinities print as `nan`,
/// `inf`, `-inf`. `significant = 0` is treated as 1, as in C.
#[must_use]
pub fn fmt_g(x: f64, significant: usize) -> String {
    if x.is_nan() {
        return "nan".to_owned();
    }
    if x.is_infinite() {
        return if x > 0.0 { "inf" } else { "-inf" }.to_owned();
    }
    if x == 0.0 {
        return "0".to_owned();
    }
    let p = significant.max(1);
    // the exponent after rounding to p significant digits, as %e would print it
    let sci = format!("{:.*e}", p - 1, x);
    let (mantissa, exp) = match sci.split_once('e') {
        Some((m, e)) => (m, e.parse::<i32>().unwrap_or(0)),
        None => (sci.as_str(), 0),
    };
    let p_i = i32::try_from(p).unwrap_or(i32::MAX);
    if exp < -4 || exp >= p_i {
        let m = trim_fraction(mantissa);
        let sign = if exp < 0 { '-' } else { '+' };
        format!("{m}e{sign}{:02}", exp.unsigned_abs())
    } else {
        let decimals = usize::try_from(p_i - 1 - exp).unwrap_or(0);
        trim_fraction(&format!("{x:.decimals$}")).to_owned()
    }
}

/// Remove trailing zeros of a fractional part, then a trailing '.'.
fn trim_fraction(s: &str) -> &str {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::fmt_g;

    #[test]
    fn matches_c_printf_g() {
        // expected strings are what C's printf prints for the same format
        let cases: &[(f64, usize, &str)] = &[
            (0.01, 10, "0.01"),
            (0.1 + 0.2, 9, "0.3"),
            (0.1 + 0.2, 17, "0.30000000000000004"),
            (450.0, 10, "450"),
            (-9.80665, 9, "-9.80665"),
            (1234567.891, 10, "1234567.891"),
            (0.0001234, 9, "0.0001234"),
            (0.00001234, 9, "1.234e-05"),
            (1e-5, 9, "1e-05"),
            (100000.0, 9, "100000"),
            (123456789.0, 9, "123456789"),
            (1234567890.0, 9, "1.23456789e+09"),
            (1e9, 9, "1e+09"),
            (9.9999999999, 9, "10"),
            (0.000099999999999, 9, "0.0001"),
            (-0.0, 9, "0"),
            (0.0, 9, "0"),
            (1.5e300, 9, "1.5e+300"),
            (2.5e-300, 9, "2.5e-300"),
            (35.700012345678, 9, "35.7000123"),
            (0.00436332313, 9, "0.00436332313"),
            (-0.002_617_993_877_991_494, 9, "-0.00261799388"),
            (624.32, 10, "624.32"),
            (1.0, 1, "1"),
            (1.25, 0, "1"),
            (f64::NAN, 9, "nan"),
            (f64::NEG_INFINITY, 9, "-inf"),
        ];
        for &(x, p, want) in cases {
            assert_eq!(fmt_g(x, p), want, "fmt_g({x:e}, {p})");
        }
    }

    #[test]
    fn round_trips_to_requested_precision() {
        // 9 significant digits keep a relative error below 0.5e-8
        const REL_9_DIGITS: f64 = 5e-9;
        let mut x = 1.234_567_891_234e-7;
        while x < 1e12 {
            for v in [x, -x] {
                let back: f64 = fmt_g(v, 9).parse().unwrap_or(f64::NAN);
                assert!(((back - v) / v).abs() <= REL_9_DIGITS, "{v:e}");
            }
            x *= 3.7;
        }
    }
}
