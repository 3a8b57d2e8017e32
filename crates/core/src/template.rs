//! The one place that renders the text templates of templates/ (compiled into the binary, so an
//! installed `orchestrate` needs no source tree; the files stay the readable reference).

use crate::error::{Error, Result};

pub fn render(name: &str, source: &str, context: minijinja::Value) -> Result<String> {
    let mut env = minijinja::Environment::new();
    let syntax = minijinja::syntax::SyntaxConfig::builder()
        .trim_blocks(true)
        .lstrip_blocks(true)
        .keep_trailing_newline(true)
        .build()
        .map_err(|source| Error::Template { name: name.to_string(), source })?;
    env.set_syntax(syntax);
    let failed = |source| Error::Template { name: name.to_string(), source };
    env.add_template(name, source).map_err(failed)?;
    env.get_template(name).and_then(|t| t.render(context)).map_err(failed)
}

/// Formats a finite number in its shortest exact form (`1`, `0.99`, `0.00005`), never in exponent form
/// (ENHSP's parser reads no exponents): the shortest digits that read back as the same double, written
/// out in positional notation, which PDDL, PRISM and JSON all read back exactly.
pub fn number(x: f64) -> String {
    debug_assert!(x.is_finite(), "{x} has no decimal form");
    // `{:e}` gives the shortest round-trip digits: d.ddd e N.
    let scientific = format!("{:e}", x.abs());
    let (mantissa, exponent) = scientific.split_once('e').expect("exponent form");
    let exponent: i64 = exponent.parse().expect("integer exponent");
    let digits: String = mantissa.chars().filter(char::is_ascii_digit).collect();
    // The decimal point goes after `point` digits (negative: that many zeros lead).
    let point = exponent + 1;
    let body = if digits == "0" {
        "0".to_string()
    } else if point <= 0 {
        format!("0.{}{digits}", "0".repeat(point.unsigned_abs() as usize))
    } else if point as usize >= digits.len() {
        format!("{digits}{}", "0".repeat(point as usize - digits.len()))
    } else {
        format!("{}.{}", &digits[..point as usize], &digits[point as usize..])
    };
    if x.is_sign_negative() && body != "0" { format!("-{body}") } else { body }
}

/// A template value from any serialisable data.
pub fn value<T: serde::Serialize>(data: &T) -> minijinja::Value {
    minijinja::Value::from(minijinja::value::Serde(data))
}

#[cfg(test)]
mod tests {
    use super::number;
    use proptest::prelude::*;

    #[test]
    fn numbers_are_positional_and_shortest() {
        for (x, text) in [
            (1.0, "1"),
            (0.99, "0.99"),
            (5e-5, "0.00005"),
            (9e-5, "0.00009"),
            (2.5, "2.5"),
            (0.0, "0"),
            (-0.0, "0"),
            (1e21, "1000000000000000000000"),
            (123456.789, "123456.789"),
            (-3.25, "-3.25"),
            (1.5e-10, "0.00000000015"),
        ] {
            assert_eq!(number(x), text, "{x:e}");
        }
    }

    proptest! {
        /// Every finite double reads back as itself, from text with no exponent.
        #[test]
        fn every_double_reads_back_exactly(bits in any::<u64>()) {
            let x = f64::from_bits(bits);
            prop_assume!(x.is_finite());
            let text = number(x);
            prop_assert!(!text.contains(['e', 'E']), "{}", text);
            prop_assert_eq!(text.parse::<f64>().unwrap(), x, "{}", text);
        }
    }
}
