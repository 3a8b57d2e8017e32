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
        .map_err(|e| Error::Internal(format!("template syntax: {e}")))?;
    env.set_syntax(syntax);
    env.add_template(name, source).map_err(|e| Error::Internal(format!("template {name}: {e}")))?;
    env.get_template(name).and_then(|t| t.render(context)).map_err(|e| Error::Internal(format!("template {name}: {e}")))
}

/// Formats a number in its shortest exact form (`1`, `0.99`), as PDDL and PRISM read it back.
pub fn number(x: f64) -> String {
    let s = format!("{x:?}");
    s.strip_suffix(".0").map(str::to_string).unwrap_or(s)
}

/// A template value from any serialisable data.
pub fn value<T: serde::Serialize>(data: &T) -> minijinja::Value {
    minijinja::Value::from(minijinja::value::Serde(data))
}
