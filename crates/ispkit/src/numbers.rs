//! One readable format for the numbers a person reads on the terminal and on
//! a report page: four significant digits, plain between 0.001 and 10 000,
//! engineering notation (an exponent that is a multiple of three) outside.
//! JSON and CSV files keep every digit; this is for reading only.

/// Significant digits of [`readable`].
const DIGITS: i32 = 4;

/// `v` to four significant digits: `0.04038`, `2.196`, `1234`, and
/// `12.35e-6`, `3.142e9` outside `[0.001, 10000)`; `0` for both zeros (a
/// rounded `-0` included), `NaN`, `inf` and `-inf` as such.
pub fn readable(v: f64) -> String {
    if v.is_nan() {
        return "NaN".to_owned();
    }
    if v.is_infinite() {
        return if v > 0.0 { "inf" } else { "-inf" }.to_owned();
    }
    if v == 0.0 {
        return "0".to_owned();
    }
    let sign = if v < 0.0 { "-" } else { "" };
    let a = v.abs();
    // Rounded to DIGITS places first, so that 9999.6 reads as 10.00e3 and
    // not as 10000; the digits and the exponent are taken from that text
    // (no power of ten is computed: none overflows or underflows).
    let scientific = format!("{a:.*e}", (DIGITS - 1) as usize);
    let (mantissa, exp) = scientific.split_once('e').unwrap_or((&scientific, "0"));
    let exp: i32 = exp.parse().unwrap_or(0);
    if (-3..4).contains(&exp) {
        let decimals = (DIGITS - 1 - exp).max(0) as usize;
        return format!("{sign}{a:.decimals$}");
    }
    let digits: String = mantissa.chars().filter(char::is_ascii_digit).collect();
    let eng = exp.div_euclid(3) * 3;
    // 1, 2 or 3 digits before the point, DIGITS in all.
    let before = ((exp - eng + 1) as usize).min(digits.len());
    format!("{sign}{}.{}e{eng}", &digits[..before], &digits[before..])
}

#[cfg(test)]
mod tests {
    use super::readable;

    #[test]
    fn numbers_read_to_four_significant_digits() {
        // The identify report's numbers (issue 19), rounded by hand.
        assert_eq!(readable(4.038169e-2), "0.04038");
        assert_eq!(readable(0.03988678356868146), "0.03989");
        assert_eq!(readable(0.01700246225652612), "0.01700");
        assert_eq!(readable(2.195803), "2.196");
        assert_eq!(readable(-2.195803), "-2.196");
        assert_eq!(readable(123.456), "123.5");
        assert_eq!(readable(1234.6), "1235");
        assert_eq!(readable(0.001), "0.001000");
    }

    #[test]
    fn zeros_and_non_finite_values_read_as_words() {
        assert_eq!(readable(0.0), "0");
        assert_eq!(readable(-0.0), "0");
        assert_eq!(readable(f64::NAN), "NaN");
        assert_eq!(readable(f64::INFINITY), "inf");
        assert_eq!(readable(f64::NEG_INFINITY), "-inf");
    }

    #[test]
    fn large_and_small_values_take_engineering_notation() {
        // 1.23456e-5 = 12.3456e-6: exponent -6, two digits before the point.
        assert_eq!(readable(1.23456e-5), "12.35e-6");
        assert_eq!(readable(-1.23456e-5), "-12.35e-6");
        assert_eq!(readable(3.14159e9), "3.142e9");
        assert_eq!(readable(12_346.0), "12.35e3");
        assert_eq!(readable(999_960.0), "1.000e6");
        assert_eq!(readable(0.000_999_96), "0.001000");
        assert_eq!(readable(7.07e-7), "707.0e-9");
        assert_eq!(readable(f64::MAX), "179.8e306");
        assert_eq!(readable(5e-324), "4.941e-324");
        // Rounding across a decade: 9999.6 has five digits before rounding.
        assert_eq!(readable(9999.6), "10.00e3");
        // Every result reads back within half a unit of its last digit.
        for v in [4.038169e-2, 2.195803, 1.23456e-5, 3.14159e9, -987.65] {
            let back: f64 = readable(v).parse().unwrap();
            assert!((back - v).abs() <= 5e-4 * v.abs(), "{v}");
        }
    }
}
