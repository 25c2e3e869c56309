//! Text as pandas writes it: Python's `repr` of floats and the csv module's minimal quoting.

/// Python's `repr(float)` of a finite `value`: the shortest digits that read back to the
/// same value, fixed notation for decimal exponents -4 to 15 (always with a fractional part,
/// `1.0`), scientific notation otherwise with a signed exponent of at least two digits
/// (`1e-05`, `1.5e+300`). This is what `DataFrame.to_csv` writes for a float. Non-finite
/// values are written `nan`, `inf` and `-inf` (pandas writes NaN as an empty cell instead).
///
/// ```
/// assert_eq!(export::python_float_repr(1.0), "1.0");
/// assert_eq!(export::python_float_repr(0.1 + 0.2), "0.30000000000000004");
/// assert_eq!(export::python_float_repr(1e-5), "1e-05");
/// assert_eq!(export::python_float_repr(-1.5e16), "-1.5e+16");
/// ```
pub fn python_float_repr(value: f64) -> String {
    if value.is_nan() {
        return "nan".into();
    }
    if value.is_infinite() {
        return if value > 0.0 { "inf" } else { "-inf" }.into();
    }
    // Rust's `{:e}` prints the shortest round-trip digits: `-3.0000000000000004e-1`.
    let scientific = format!("{value:e}");
    let (mantissa, exponent) = scientific
        .split_once('e')
        .expect("`{:e}` always writes an exponent");
    let exponent: i32 = exponent.parse().expect("`{:e}` writes an integer exponent");
    let (sign, mantissa) = match mantissa.strip_prefix('-') {
        Some(m) => ("-", m),
        None => ("", mantissa),
    };
    let digits: String = mantissa.chars().filter(|&c| c != '.').collect();
    if (-4..16).contains(&exponent) {
        if exponent >= 0 {
            let point = exponent as usize + 1;
            let mut integer = digits.clone();
            while integer.len() < point {
                integer.push('0');
            }
            let fraction = if digits.len() > point {
                &digits[point..]
            } else {
                "0"
            };
            format!("{sign}{}.{fraction}", &integer[..point])
        } else {
            let zeros = "0".repeat((-exponent - 1) as usize);
            format!("{sign}0.{zeros}{digits}")
        }
    } else {
        let mantissa = if digits.len() > 1 {
            format!("{}.{}", &digits[..1], &digits[1..])
        } else {
            digits
        };
        let exponent_sign = if exponent < 0 { '-' } else { '+' };
        format!("{sign}{mantissa}e{exponent_sign}{:02}", exponent.abs())
    }
}

/// A CSV cell as Python's csv module writes it with minimal quoting (pandas' default): in
/// double quotes, inner quotes doubled, when it holds a comma, a quote or a line break.
pub(crate) fn csv_cell(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floats_are_written_as_python_writes_them() {
        for (value, expected) in [
            (0.0, "0.0"),
            (-0.0, "-0.0"),
            (1.0, "1.0"),
            (-3.0, "-3.0"),
            (2.5, "2.5"),
            (123.456, "123.456"),
            (0.0001, "0.0001"),
            (0.00012, "0.00012"),
            (1e-5, "1e-05"),
            (1.5e-7, "1.5e-07"),
            (1e15, "1000000000000000.0"),
            (1.2345e15, "1234500000000000.0"),
            (1e16, "1e+16"),
            (1e21, "1e+21"),
            (1.7976931348623157e308, "1.7976931348623157e+308"),
            (5e-324, "5e-324"),
            (123456789012345.6, "123456789012345.6"),
            (9999999999999998.0, "9999999999999998.0"),
            (0.000123456789, "0.000123456789"),
            (f64::NAN, "nan"),
            (f64::NEG_INFINITY, "-inf"),
        ] {
            assert_eq!(python_float_repr(value), expected);
        }
    }

    #[test]
    fn cells_are_quoted_only_when_needed() {
        assert_eq!(csv_cell("nose"), "nose");
        assert_eq!(csv_cell("a,b"), "\"a,b\"");
        assert_eq!(csv_cell("say \"hi\""), "\"say \"\"hi\"\"\"");
        assert_eq!(csv_cell("two\nlines"), "\"two\nlines\"");
    }
}
