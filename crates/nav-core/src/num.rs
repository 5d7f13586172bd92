//! Numbers in messages.

use std::fmt;

/// A number as a message shows it: the shortest text that reads back to the
/// same `f64`, positional for magnitudes in [1e-4, 1e9) and in exponent form
/// outside (`1e308`, `2.5e-7`), so that a huge or tiny value given by a user
/// comes back in a few characters instead of hundreds of digits.
///
/// ```
/// use nav_core::Num;
/// assert_eq!(Num(3600.0).to_string(), "3600");
/// assert_eq!(Num(0.5).to_string(), "0.5");
/// assert_eq!(Num(1e308).to_string(), "1e308");
/// assert_eq!(Num(-2.5e-7).to_string(), "-2.5e-7");
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Num(pub f64);

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let m = self.0.abs();
        if m == 0.0 || !m.is_finite() || (1e-4..1e9).contains(&m) {
            write!(f, "{}", self.0)
        } else {
            write!(f, "{:e}", self.0)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compact_and_round_trips() {
        let cases = [
            (0.0, "0"),
            (-94.0, "-94"),
            (0.1 + 0.2, "0.30000000000000004"),
            (1e-4, "0.0001"),
            (9.5e-5, "9.5e-5"),
            (123_456_789.0, "123456789"),
            (1e9, "1e9"),
            (2e38, "2e38"),
            (f64::MAX, "1.7976931348623157e308"),
            (f64::MIN_POSITIVE, "2.2250738585072014e-308"),
            (f64::INFINITY, "inf"),
            (f64::NEG_INFINITY, "-inf"),
            (f64::NAN, "NaN"),
        ];
        for (v, text) in cases {
            assert_eq!(Num(v).to_string(), text);
            if v.is_finite() {
                assert_eq!(text.parse::<f64>().unwrap(), v, "{text} reads back");
            }
        }
    }
}
