//! Number decoding is correctly rounded: every cell read through the CSV reader gives exactly
//! the `f64` of Rust's `str::parse::<f64>` (itself correctly rounded, IEEE 754 round to nearest,
//! ties to even). The strings are random (fixed seed) and of the hard kinds: long mantissas,
//! extreme exponents, subnormals, and exact halfway points between two adjacent doubles.

use gyroaid::io::{ColumnRequest, Quantity, ReadOptions, read_table_from};
use rand::{Rng, SeedableRng, rngs::StdRng};

/// Reads `cells` as one column of a CSV and checks each value against `str::parse`.
fn check(cells: &[String]) {
    let mut csv = String::from("x\n");
    for c in cells {
        csv.push_str(c);
        csv.push('\n');
    }
    let options = ReadOptions {
        rate_hz: Some(1.0),
        ..ReadOptions::default()
    };
    let col = ColumnRequest::parse("x", Quantity::Any)
        .unwrap()
        .allow_non_finite();
    let t = read_table_from("floats.csv", csv.as_bytes(), None, &[col], &options)
        .unwrap_or_else(|e| panic!("{e}"));
    let got = &t.columns[0].values;
    assert_eq!(got.len(), cells.len());
    for (cell, v) in cells.iter().zip(got) {
        let want: f64 = cell.parse().unwrap();
        assert!(
            v.to_bits() == want.to_bits() || (v.is_nan() && want.is_nan()),
            "{cell}: read {v:e}, std {want:e}"
        );
    }
}

fn digits(rng: &mut StdRng, n: usize) -> String {
    (0..n)
        .map(|_| char::from(b'0' + rng.random_range(0..10u8)))
        .collect()
}

#[test]
fn random_decimal_strings() {
    let mut rng = StdRng::seed_from_u64(20261213);
    let mut cells = Vec::new();
    for _ in 0..200_000 {
        let (n_int, n_frac) = (rng.random_range(0..=20), rng.random_range(0..=25));
        let int = digits(&mut rng, n_int);
        let frac = digits(&mut rng, n_frac);
        let mut s = String::new();
        if rng.random_bool(0.5) {
            s.push('-');
        }
        s.push_str(if int.is_empty() && frac.is_empty() {
            "0"
        } else {
            &int
        });
        if !frac.is_empty() || rng.random_bool(0.2) {
            s.push('.');
            s.push_str(&frac);
        }
        if rng.random_bool(0.5) {
            let e = rng.random_range(-345..=330);
            s.push(if rng.random_bool(0.5) { 'e' } else { 'E' });
            s.push_str(&e.to_string());
        }
        cells.push(s);
    }
    check(&cells);
}

#[test]
fn random_doubles_printed_short_long_and_subnormal() {
    let mut rng = StdRng::seed_from_u64(7);
    let mut cells = Vec::new();
    for _ in 0..50_000 {
        let x = f64::from_bits(
            rng.random::<u64>() & !(0x7ff << 52) | (rng.random_range(0..0x7ffu64) << 52),
        );
        cells.push(format!("{x}"));
        cells.push(format!("{x:e}"));
        cells.push(format!("{x:.25e}"));
        let sub = f64::from_bits(rng.random_range(1..1u64 << 52));
        cells.push(format!("{sub:e}"));
        cells.push(format!("{:.6}", rng.random::<f64>() * 1000.0));
    }
    cells.extend(
        [
            "inf",
            "-inf",
            "NaN",
            "1e400",
            "-1e400",
            "1e-400",
            "2.2250738585072011e-308",
            "4.9406564584124654e-324",
            "2.4703282292062327e-324",
            "2.4703282292062328e-324",
            "1.7976931348623157e308",
            "9007199254740993",
            "0.1",
            ".5",
            "5.",
            "+3.25",
        ]
        .map(String::from),
    );
    check(&cells);
}

/// The exact decimal expansion of `x` (finite, positive) as (digits, decimal exponent of the
/// first digit), from Rust's exact formatting with enough digits.
fn exact_digits(x: f64) -> (Vec<u8>, i32) {
    let s = format!("{x:.800e}");
    let (m, e) = s.split_once('e').unwrap();
    let d: Vec<u8> = m
        .bytes()
        .filter(u8::is_ascii_digit)
        .map(|b| b - b'0')
        .collect();
    (d, e.parse().unwrap())
}

#[test]
fn exact_halfway_points_round_to_even() {
    // The midpoint of two adjacent doubles is a dyadic rational with a finite decimal
    // expansion: its digits are (a + b) / 2 computed digit by digit. std rounds it to the
    // even neighbour; the reader must too. Also one unit in the last place above and below.
    let mut rng = StdRng::seed_from_u64(42);
    let mut cells = Vec::new();
    while cells.len() < 3 * 3_000 {
        let a = f64::from_bits(rng.random_range(1u64..0x7fe0_0000_0000_0000));
        let b = f64::from_bits(a.to_bits() + 1);
        let (da, ea) = exact_digits(a);
        let (db, eb) = exact_digits(b);
        if ea != eb {
            continue;
        }
        // Sum, then halve, in base 10 (801 digits hold both expansions exactly for the
        // exponents drawn; a digit dropped at the end would make the test fail, not pass).
        let mut sum = vec![0u8; da.len() + 1];
        let mut carry = 0;
        for i in (0..da.len()).rev() {
            let s = da[i] + db[i] + carry;
            sum[i + 1] = s % 10;
            carry = s / 10;
        }
        sum[0] = carry;
        let mut half = Vec::with_capacity(sum.len() + 1);
        let mut rem = 0;
        for &d in &sum {
            let cur = rem * 10 + d;
            half.push(cur / 2);
            rem = cur % 2;
        }
        half.push(rem * 5);
        // `sum` is 0.S × 10^(ea+2) (one leading carry digit), and `half` holds S/2 digit for
        // digit with one more digit at the end, so the midpoint is 0.H × 10^(ea+2).
        let text: String = half.iter().map(|d| char::from(b'0' + d)).collect();
        let text = text.trim_end_matches('0');
        let e = ea + 2;
        let mid = format!("0.{text}e{e}");
        // Just above (a digit 1 appended) and just below (last digit, which is not 0, less one,
        // then twenty 9s).
        let above = format!("0.{text}1e{e}");
        let last = text.as_bytes()[text.len() - 1];
        let below = format!(
            "0.{}{}99999999999999999999e{e}",
            &text[..text.len() - 1],
            char::from(last - 1)
        );
        // The generator itself, checked against std: a true tie goes to the even neighbour.
        let even = if a.to_bits() % 2 == 0 { a } else { b };
        assert_eq!(mid.parse::<f64>().unwrap(), even, "{mid}");
        assert_eq!(above.parse::<f64>().unwrap(), b, "{above}");
        assert_eq!(below.parse::<f64>().unwrap(), a, "{below}");
        cells.extend([mid, above, below]);
    }
    check(&cells);
}
