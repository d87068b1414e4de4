//! The one number format of every parameter table: significant figures chosen from the
//! standard error.
//!
//! **Rule.** A value `v` with standard error `se` (finite, > 0) is rounded to the decade
//! `10^d`, `d = floor(log10(se)) - 1`, the decade of a tenth of the standard error, so
//! that the standard error itself keeps two significant digits and the estimate every
//! digit the data determine (`-4.71528e-5 ± 1.2e-7` is `-0.00004715`, `1.2345 ± 0.0321` is
//! `1.234`). The text is fixed-point when `10^d >= 1e-9` and `|v| < 1e6`, else
//! scientific with the mantissa rounded to the same decade (`1.235e-12`). A standard error
//! that is zero, not finite or absent (a fixed parameter) decides nothing: the value is
//! written with 6 significant digits. A value that is not finite is written `NaN`, `inf`
//! or `-inf`. A result that rounds to zero is written without a sign.
//!
//! [`with_se`] formats a value, [`std_error`] a standard error (rounded to its own decade:
//! two significant digits) and [`percent`] a relative standard error; [`parameter_cells`],
//! the cells of a parameter row, is what every parameter table uses: the estimate is
//! rounded by its coloured-residual standard error (the larger and, on real data, the
//! honest one; the ordinary one when the coloured one is not finite), and the relative
//! standard error is `100 std_error_colored / |estimate|`.

/// The estimate, std error, coloured std error and relative (coloured) std error % cells of
/// a parameter row; a parameter held fixed (no standard errors) is `[estimate, "fixed",
/// "fixed", "-"]`.
pub fn parameter_cells(
    estimate: f64,
    std_error: Option<f64>,
    std_error_colored: Option<f64>,
) -> [String; 4] {
    let (Some(se), Some(sc)) = (std_error, std_error_colored) else {
        return [
            with_se(estimate, f64::NAN),
            "fixed".into(),
            "fixed".into(),
            "-".into(),
        ];
    };
    let decisive = if sc.is_finite() && sc > 0.0 { sc } else { se };
    [
        with_se(estimate, decisive),
        self::std_error(se),
        self::std_error(sc),
        percent(sc, estimate),
    ]
}

/// `v` rounded to the decade of a tenth of `se` (the module's rule).
pub fn with_se(v: f64, se: f64) -> String {
    if !v.is_finite() {
        return not_finite(v);
    }
    if !(se.is_finite() && se > 0.0) {
        return significant(v, 6);
    }
    let d = decade(se);
    if d >= -9 && v.abs() < 1e6 && se < 1e6 {
        fixed(v, d)
    } else {
        scientific(v, d)
    }
}

/// The decade `10^d` of a tenth of `se`, `d = floor(log10(se)) - 1`, one higher when `se`
/// rounds up into the next decade (`0.000996` is `0.0010`, not `0.00100`).
fn decade(se: f64) -> i32 {
    let d = se.log10().floor() as i32 - 1;
    if (se / 10f64.powi(d)).round() >= 100.0 {
        d + 1
    } else {
        d
    }
}

/// A standard error with two significant digits (`0.0012`, `3.4e-14`); zero is `0`, a
/// standard error that is not finite `NaN`/`inf`.
pub fn std_error(se: f64) -> String {
    if se == 0.0 {
        return "0".into();
    }
    with_se(se, se.abs())
}

/// A relative standard error in %, `100 se / |v|`, with two significant digits and at
/// most two decimals (`240`, `4.7`, `0.05`); `-` when `v` is zero or either is not finite.
pub fn percent(se: f64, v: f64) -> String {
    let p = relative_pct(se, v);
    match p {
        None => "-".into(),
        Some(0.0) => "0".into(),
        Some(p) => {
            let d = decade(p).max(-2);
            fixed(p, d)
        }
    }
}

/// `100 se / |v|`, `None` when `v` is zero or either is not finite.
pub fn relative_pct(se: f64, v: f64) -> Option<f64> {
    (v != 0.0 && v.is_finite() && se.is_finite()).then(|| 100.0 * se / v.abs())
}

fn not_finite(v: f64) -> String {
    if v.is_nan() {
        "NaN".into()
    } else if v > 0.0 {
        "inf".into()
    } else {
        "-inf".into()
    }
}

/// Fixed-point, rounded to `10^d`.
fn fixed(v: f64, d: i32) -> String {
    let s = if d < 0 {
        format!("{v:.*}", (-d) as usize)
    } else {
        let unit = 10f64.powi(d);
        format!("{:.0}", (v / unit).round() * unit)
    };
    unsign_zero(s)
}

/// Scientific, the mantissa rounded to the decade `10^d` of the value.
fn scientific(v: f64, d: i32) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let e = v.abs().log10().floor() as i32;
    if e < d {
        return "0".into();
    }
    let s = format!("{v:.*e}", (e - d) as usize);
    unsign_zero(s)
}

/// `v` with `n` significant digits, fixed-point for `1e-4 <= |v| < 1e6`, else scientific.
fn significant(v: f64, n: i32) -> String {
    let a = v.abs();
    if a == 0.0 {
        return "0".into();
    }
    let e = a.log10().floor() as i32;
    if (1e-4..1e6).contains(&a) {
        fixed(v, e - n + 1)
    } else {
        format!("{v:.*e}", (n - 1) as usize)
    }
}

fn unsign_zero(s: String) -> String {
    match s.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
        _ => s,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameter_rows_round_the_estimate_by_the_coloured_std_error() {
        assert_eq!(
            parameter_cells(-1.23456, Some(0.0011), Some(0.0321)),
            ["-1.235", "0.0011", "0.032", "2.6"]
        );
        assert_eq!(
            parameter_cells(-1.23456, Some(0.0011), Some(f64::NAN)),
            ["-1.2346", "0.0011", "NaN", "-"]
        );
        assert_eq!(
            parameter_cells(0.5, None, None),
            ["0.500000", "fixed", "fixed", "-"]
        );
    }

    #[test]
    fn estimate_keeps_the_digits_down_to_a_tenth_of_its_std_error() {
        assert_eq!(with_se(1.23456, 0.0321), "1.235");
        assert_eq!(with_se(-4.71528e-5, 1.2e-7), "-0.00004715");
        assert_eq!(with_se(0.00116864, 0.00021), "0.00117");
        assert_eq!(with_se(0.00060, 0.00014), "0.00060");
        assert_eq!(with_se(-2.5, 0.1), "-2.50");
        assert_eq!(with_se(-2.5, 0.099), "-2.500");
    }

    #[test]
    fn negative_values_round_like_positive_ones() {
        for (v, se) in [(1.23456, 0.0321), (4.71528e-5, 1.2e-7), (123456.7, 321.0)] {
            assert_eq!(with_se(-v, se), format!("-{}", with_se(v, se)));
        }
    }

    #[test]
    fn large_std_errors_round_to_tens_and_hundreds() {
        assert_eq!(with_se(123456.7, 321.0), "123460");
        assert_eq!(with_se(98.7, 45.0), "99");
        assert_eq!(with_se(987.0, 450.0), "990");
    }

    #[test]
    fn tiny_and_huge_values_are_scientific_with_the_same_rule() {
        assert_eq!(with_se(1.23456e-12, 3.4e-14), "1.235e-12");
        assert_eq!(std_error(3.4e-14), "3.4e-14");
        assert_eq!(with_se(-6.02214e23, 1.1e20), "-6.0221e23");
        assert_eq!(std_error(1.1e20), "1.1e20");
        assert_eq!(with_se(1e-30, 1e-20), "0");
    }

    #[test]
    fn zero_or_missing_std_error_writes_six_significant_digits() {
        assert_eq!(with_se(-4.71528e-5, 0.0), "-4.71528e-5");
        assert_eq!(with_se(-0.00471528, 0.0), "-0.00471528");
        assert_eq!(with_se(1.0 / 3.0, f64::NAN), "0.333333");
        assert_eq!(with_se(2.0e7, 0.0), "2.00000e7");
        assert_eq!(with_se(0.0, 0.0), "0");
        assert_eq!(std_error(0.0), "0");
    }

    #[test]
    fn not_finite_values_are_named() {
        assert_eq!(with_se(f64::NAN, 0.1), "NaN");
        assert_eq!(with_se(f64::INFINITY, 0.1), "inf");
        assert_eq!(with_se(f64::NEG_INFINITY, 0.1), "-inf");
        assert_eq!(std_error(f64::NAN), "NaN");
        assert_eq!(percent(f64::NAN, 1.0), "-");
        assert_eq!(percent(0.1, 0.0), "-");
    }

    #[test]
    fn a_value_rounding_to_zero_has_no_sign() {
        assert_eq!(with_se(-1e-9, 0.01), "0.000");
    }

    #[test]
    fn std_errors_keep_two_significant_digits() {
        assert_eq!(std_error(0.0321), "0.032");
        assert_eq!(std_error(0.000123456), "0.00012");
        assert_eq!(std_error(2.96), "3.0");
        assert_eq!(std_error(12.34), "12");
        assert_eq!(std_error(321.0), "320");
        assert_eq!(std_error(0.000996), "0.0010");
        assert_eq!(with_se(0.123456, 0.000996), "0.1235");
    }

    #[test]
    fn relative_std_error_is_a_percentage_of_the_magnitude() {
        assert_eq!(percent(2.39, -1.0), "240");
        assert_eq!(percent(0.047, 1.0), "4.7");
        assert_eq!(percent(5e-4, 1.0), "0.05");
        assert_eq!(relative_pct(0.5, -2.0), Some(25.0));
        assert_eq!(relative_pct(0.5, 0.0), None);
    }
}
