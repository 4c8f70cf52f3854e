//! Decimal text to `f64`, correctly rounded (the nearest `f64`, as `str::parse::<f64>`).
//!
//! Logs are mostly short decimals (`0.011821625`, `-1.5e-3`): at most 19 significant digits
//! and a power of ten within ±22. For those the exact path of Clinger (1990) applies: the
//! digits, read 8 at a time as one `u64` (SWAR), form an integer `m ≤ 2⁵³` that is an exact
//! `f64`, and `10^|e| ≤ 10²²` is an exact `f64` too, so `m × 10^e` (or `m / 10^-e`) is one
//! IEEE operation on exact operands and thus correctly rounded. Everything else (more digits,
//! larger exponents, `inf`, `NaN`) goes to `fast-float2`, the general correctly rounded
//! algorithm (Eisel–Lemire with a big-decimal fallback).

/// The powers of ten that are exact `f64`s.
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// The number at the start of `s` and the bytes it takes; `None` when no number starts there.
/// Accepts what `fast_float2::parse_partial` accepts, with the same value.
#[inline]
pub(super) fn parse_partial(s: &[u8]) -> Option<(f64, usize)> {
    match exact_short(s) {
        Some(done) => Some(done),
        None => fast_float2::parse_partial::<f64, _>(s).ok(),
    }
}

/// The exact path: `None` for anything it does not cover (the caller falls back), never a
/// different value.
#[inline(always)]
fn exact_short(s: &[u8]) -> Option<(f64, usize)> {
    // Without branches: the sign of logged rates is as random as their noise.
    let first = *s.first()?;
    let negative = first == b'-';
    let mut i = usize::from(negative || first == b'+');
    let mut mantissa = 0u64;
    let int_start = i;
    i = digits(s, i, &mut mantissa);
    let n_int = i - int_start;
    let mut n_frac = 0;
    if s.get(i) == Some(&b'.') {
        let frac_start = i + 1;
        i = digits(s, frac_start, &mut mantissa);
        n_frac = i - frac_start;
    }
    // Leading zeros count too: a conservative bound that keeps the mantissa in a u64.
    let n_digits = n_int + n_frac;
    if n_digits == 0 || n_digits > 19 {
        return None;
    }
    let mut exponent = -(n_frac as i32);
    if let Some(&e) = s.get(i)
        && e | 0x20 == b'e'
    {
        let mut j = i + 1;
        let negative_exponent = match s.get(j) {
            Some(b'-') => {
                j += 1;
                true
            }
            Some(b'+') => {
                j += 1;
                false
            }
            _ => false,
        };
        let start = j;
        let mut e = 0i32;
        while j < s.len() && s[j].is_ascii_digit() && j - start < 4 {
            e = e * 10 + i32::from(s[j] - b'0');
            j += 1;
        }
        // No exponent digits (`1e`, `1e+`) or more than four: left to the general parser.
        if j == start || s.get(j).is_some_and(u8::is_ascii_digit) {
            return None;
        }
        exponent += if negative_exponent { -e } else { e };
        i = j;
    }
    if mantissa > 1 << 53 {
        return None;
    }
    let m = mantissa as f64;
    let value = if mantissa == 0 {
        0.0
    } else if (0..=22).contains(&exponent) {
        m * POW10[exponent as usize]
    } else if (-22..0).contains(&exponent) {
        m / POW10[(-exponent) as usize]
    } else {
        return None;
    };
    let value = f64::from_bits(value.to_bits() | (u64::from(negative) << 63));
    Some((value, i))
}

/// Appends the decimal digits of `s` from `i` to `mantissa` (wrapping: the caller rejects more
/// than 19 digits); returns the index after the last digit.
///
/// Eight bytes at a time: a run of fewer than eight digits ending inside the word (the usual
/// end of a number) is found from the mask of non-digit bytes and read by the same
/// multiplications, its digits moved to the top of the word and `'0'`s put before them, so a
/// number costs no branch per digit.
#[inline(always)]
fn digits(s: &[u8], mut i: usize, mantissa: &mut u64) -> usize {
    while let Some(eight) = s.get(i..i + 8) {
        let v = u64::from_le_bytes(eight.try_into().expect("8 bytes"));
        let not_digits = non_digit_bytes(v);
        if not_digits == 0 {
            *mantissa = mantissa
                .wrapping_mul(100_000_000)
                .wrapping_add(eight_digits(v));
            i += 8;
            continue;
        }
        // The mask is exact up to the first non-digit byte (no borrow or carry comes from the
        // digits below it), which is all that is read of it.
        let k = (not_digits.trailing_zeros() / 8) as usize;
        if k > 0 {
            let padded = (v << (8 * (8 - k))) | (ZEROS >> (8 * k));
            *mantissa = mantissa
                .wrapping_mul(POW10_U64[k])
                .wrapping_add(eight_digits(padded));
        }
        return i + k;
    }
    while let Some(&b) = s.get(i) {
        if !b.is_ascii_digit() {
            break;
        }
        *mantissa = mantissa.wrapping_mul(10).wrapping_add(u64::from(b - b'0'));
        i += 1;
    }
    i
}

/// Eight ASCII `'0'`s.
const ZEROS: u64 = 0x3030_3030_3030_3030;

/// `10^k` for `k < 8`.
const POW10_U64: [u64; 8] = [1, 10, 100, 1_000, 10_000, 100_000, 1_000_000, 10_000_000];

/// The top bit of every byte of `v` (little-endian) that is not an ASCII digit, exact up to
/// and including the first such byte: a byte below `'0'` borrows into its top bit when `0x30`
/// is subtracted, one above `'9'` carries into it when `0x46` is added (or has it set).
#[inline(always)]
fn non_digit_bytes(v: u64) -> u64 {
    let below = v.wrapping_sub(ZEROS);
    let above = v.wrapping_add(0x4646_4646_4646_4646);
    (below | above) & 0x8080_8080_8080_8080
}

/// Whether all 8 bytes (little-endian in `v`) are ASCII digits: a byte below `'0'` borrows
/// into its top bit when `0x30` is subtracted, one above `'9'` carries into it when `0x46` is
/// added.
#[cfg(test)]
fn all_digits(v: u64) -> bool {
    non_digit_bytes(v) == 0
}

/// The value of 8 ASCII digits, the first in the lowest byte: pairs, then quadruples, then
/// the whole, by three multiplications.
#[inline(always)]
fn eight_digits(v: u64) -> u64 {
    const MASK: u64 = 0x0000_00FF_0000_00FF;
    const MUL1: u64 = 100 + (1_000_000 << 32);
    const MUL2: u64 = 1 + (10_000 << 32);
    let v = v.wrapping_sub(0x3030_3030_3030_3030);
    let v = v.wrapping_mul(10).wrapping_add(v >> 8);
    let hi = (v & MASK).wrapping_mul(MUL1);
    let lo = ((v >> 16) & MASK).wrapping_mul(MUL2);
    u64::from((hi.wrapping_add(lo) >> 32) as u32)
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::{all_digits, eight_digits, exact_short, parse_partial};

    /// The reference: the standard library on the whole text.
    fn check(text: &str) {
        let want: f64 = text
            .parse()
            .unwrap_or_else(|_| panic!("{text:?} is a number"));
        let (got, used) = parse_partial(text.as_bytes()).unwrap_or_else(|| panic!("{text:?}"));
        assert_eq!(used, text.len(), "{text:?} consumed");
        assert!(
            got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan()),
            "{text:?}: {got:e} != {want:e}"
        );
        if let Some((fast, n)) = exact_short(text.as_bytes()) {
            assert_eq!(
                (fast.to_bits(), n),
                (want.to_bits(), text.len()),
                "{text:?}"
            );
        }
        // Followed by a cell, as in a row: the digits are read eight bytes at a time to the
        // end of the number.
        for after in [",", ",1", "\n12345678,", " 9999999"] {
            let row = format!("{text}{after}");
            let (got, used) = parse_partial(row.as_bytes()).unwrap_or_else(|| panic!("{row:?}"));
            assert_eq!(used, text.len(), "{row:?} consumed");
            assert!(
                got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan()),
                "{row:?}: {got:e} != {want:e}"
            );
        }
    }

    #[test]
    fn swar_digits() {
        for text in ["00000000", "12345678", "99999999", "09182736"] {
            let v = u64::from_le_bytes(text.as_bytes().try_into().unwrap());
            assert!(all_digits(v));
            assert_eq!(eight_digits(v), text.parse::<u64>().unwrap());
        }
        for text in [
            "1234567/",
            "1234567:",
            ".2345678",
            "1234 678",
            "1234567\u{7f}",
        ] {
            let v = u64::from_le_bytes(text.as_bytes().try_into().unwrap());
            assert!(!all_digits(v), "{text:?}");
        }
        let mut b = *b"12345678";
        for k in 0..8 {
            for bad in [0u8, b'/', b':', 0x80, 0xB0, 0xFF, b'e', b'.'] {
                let old = b[k];
                b[k] = bad;
                assert!(!all_digits(u64::from_le_bytes(b)), "{k} {bad}");
                b[k] = old;
            }
        }
    }

    #[test]
    fn hard_and_spelled_decimals() {
        for text in [
            "0",
            "-0",
            "+0",
            "0.0",
            "-0.0",
            ".5",
            "5.",
            "-.5",
            "+5.",
            "1",
            "-1.5e-3",
            "1E5",
            "1e+5",
            "1e-5",
            "0.1",
            "0.2",
            "0.3",
            "1e22",
            "1e23",
            "9e22",
            "1.5e22",
            // 2^53 + 1: halfway between two doubles, rounds to even.
            "9007199254740993",
            "9007199254740992",
            "9007199254740991",
            "9007199254740993.0000000001",
            "1234567890123456789",
            "12345678901234567890",
            "0.000000000000000000001",
            "123456789012345678901234567890",
            "2.2250738585072011e-308",
            "2.2250738585072014e-308",
            "4.9406564584124654e-324",
            "5e-324",
            "2e-324",
            "3e-324",
            "1e-400",
            "-1e-400",
            "1.7976931348623157e308",
            "1.7976931348623158e308",
            "1.7976931348623159e308",
            "1e309",
            "-1e400",
            "8.98846567431158e307",
            "0e999",
            "0.0000e-99999",
            "7.038531e-26",
            "2.4703282292062328e-324",
            "2.4703282292062327e-324",
            "1.00000000000000011102230246251565404236316680908203125",
            "1.00000000000000011102230246251565404236316680908203124",
            "1.00000000000000011102230246251565404236316680908203126",
            "inf",
            "-inf",
            "+inf",
            "infinity",
            "Infinity",
            "INF",
            "NaN",
            "nan",
            "-nan",
        ] {
            check(text);
        }
    }

    #[test]
    fn stops_where_the_number_stops() {
        for (text, used) in [
            ("1.5,2", 3),
            ("12345678901,", 11),
            ("-3e2 ", 4),
            ("1e", 1),
            ("1e+", 1),
            ("1.5e-x", 3),
            ("7\r\n", 1),
            ("1..2", 2),
        ] {
            let (_, n) = parse_partial(text.as_bytes()).unwrap();
            assert_eq!(n, used, "{text:?}");
            let general = fast_float2::parse_partial::<f64, _>(text.as_bytes()).unwrap();
            assert_eq!(general.1, used, "{text:?} (fast-float2)");
        }
        for text in ["", "-", "+", ".", "e5", "x", ",1", " 1"] {
            assert!(parse_partial(text.as_bytes()).is_none(), "{text:?}");
        }
    }

    fn decimal() -> impl Strategy<Value = String> {
        (
            prop_oneof![Just(""), Just("-"), Just("+")],
            "[0-9]{0,40}",
            prop_oneof![Just(false), Just(true)],
            "[0-9]{0,40}",
            prop_oneof![
                Just(String::new()),
                (-30i32..30).prop_map(|e| format!("e{e}")),
                (-400i32..400).prop_map(|e| format!("E{e:+}")),
            ],
        )
            .prop_filter_map("needs a digit", |(sign, int, dot, frac, exp)| {
                if int.is_empty() && (frac.is_empty() || !dot) {
                    return None;
                }
                let frac = if dot {
                    format!(".{frac}")
                } else {
                    String::new()
                };
                Some(format!("{sign}{int}{frac}{exp}"))
            })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(20_000))]

        #[test]
        fn random_decimals_match_the_standard_library(text in decimal()) {
            check(&text);
        }

        #[test]
        fn printed_doubles_round_trip(bits in any::<u64>(), digits in 1usize..18) {
            let x = f64::from_bits(bits);
            prop_assume!(x.is_finite());
            check(&format!("{x}"));
            check(&format!("{x:e}"));
            check(&format!("{x:.digits$e}"));
            check(&format!("{:.9}", x.abs().min(1e12)));
        }
    }
}
