//! Keys a spec holds that its format does not know (`"battery_wh": 300`, `"retries": 3`): S0 ignores
//! them, and says where each is and which known key of that record it is nearest to, so that a typo is
//! not silently a default. The known keys are read from the format's JSON Schema ([`schema`]), the one
//! description of the format. A key starting with `_` is a comment (the published specs hold
//! `_comment` in many places) and is not reported.

use serde_json::Value;

/// One step of a place in the spec: a key of a record or an index of a list.
#[derive(Debug, Clone, PartialEq)]
pub enum Step {
    Key(String),
    Index(usize),
}

/// A key the format does not know: where it is, and the known key of its record nearest to it.
#[derive(Debug, Clone, PartialEq)]
pub struct UnknownField {
    pub place: String,
    pub nearest: Option<String>,
}

impl std::fmt::Display for UnknownField {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: unknown field, ignored", self.place)?;
        match &self.nearest {
            Some(known) => write!(f, " (did you mean {known}?)"),
            None => Ok(()),
        }
    }
}

impl UnknownField {
    /// The error `--strict` makes of it.
    pub fn refused(&self) -> crate::error::Error {
        let hint = self.nearest.as_ref().map_or(String::new(), |k| format!(" (did you mean {k}?)"));
        crate::error::Error::invalid(&self.place, format!("unknown field{hint}; --strict refuses unknown fields"))
    }
}

/// The spec format's JSON Schema, from its types (`orchestrate schema`, docs/spec.schema.json).
pub fn schema() -> Value {
    serde_json::to_value(schemars::schema_for!(super::Spec)).expect("a schema is JSON")
}

/// The places as error messages write them: `agents[0].tasks[1].retries`.
pub fn place(steps: &[Step]) -> String {
    let mut out = String::new();
    for step in steps {
        match step {
            Step::Key(key) if out.is_empty() => out.push_str(key),
            Step::Key(key) => {
                out.push('.');
                out.push_str(key);
            }
            Step::Index(i) => out.push_str(&format!("[{i}]")),
        }
    }
    out
}

/// The steps of a place serde_ignored reports, root first.
pub fn steps(path: &serde_ignored::Path<'_>) -> Vec<Step> {
    use serde_ignored::Path;
    let mut steps = Vec::new();
    let mut at = path;
    loop {
        at = match at {
            Path::Root => break,
            Path::Seq { parent, index } => {
                steps.push(Step::Index(*index));
                parent
            }
            Path::Map { parent, key } => {
                steps.push(Step::Key(key.clone()));
                parent
            }
            Path::Some { parent } | Path::NewtypeStruct { parent } | Path::NewtypeVariant { parent } => parent,
        };
    }
    steps.reverse();
    steps
}

/// The unknown key at `steps` (its last step), with the nearest known key of its record; none for
/// a comment.
pub fn unknown(schema: &Value, steps: Vec<Step>) -> Option<UnknownField> {
    let Some(Step::Key(key)) = steps.last() else { return None };
    if key.starts_with('_') {
        return None;
    }
    let record = steps[..steps.len() - 1].iter().try_fold(schema, |at, step| {
        let at = resolve(schema, at);
        match step {
            Step::Key(k) => at.get("properties")?.get(k),
            Step::Index(_) => at.get("items"),
        }
    });
    let known: Vec<&str> = record
        .map(|r| resolve(schema, r))
        .and_then(|r| r.get("properties")?.as_object())
        .map(|p| p.keys().map(String::as_str).collect())
        .unwrap_or_default();
    Some(UnknownField { place: place(&steps), nearest: nearest(key, &known).map(str::to_string) })
}

/// A schema with its reference followed and an optional's `null` alternative dropped.
fn resolve<'a>(root: &'a Value, schema: &'a Value) -> &'a Value {
    if let Some(reference) = schema.get("$ref").and_then(Value::as_str) {
        let found = reference.strip_prefix("#/").and_then(|p| p.split('/').try_fold(root, |v, k| v.get(k)));
        return found.map_or(schema, |s| resolve(root, s));
    }
    for alternatives in ["anyOf", "oneOf"] {
        if let Some(choice) = schema
            .get(alternatives)
            .and_then(Value::as_array)
            .and_then(|all| all.iter().find(|s| s.get("type").and_then(Value::as_str) != Some("null")))
        {
            return resolve(root, choice);
        }
    }
    schema
}

/// The known key a user most likely meant: one differing only in case, then one sharing a word of
/// three letters or more (`retries` for `number_of_retries`), then the closest by edit distance if it
/// is close (`distanse`, `csot`); none when nothing is near (`battery_wh`).
fn nearest<'a>(unknown: &str, known: &[&'a str]) -> Option<&'a str> {
    let lower = unknown.to_lowercase();
    let words = |s: &str| s.split(['_', '-', ' ']).filter(|w| w.len() >= 3).map(str::to_string).collect::<Vec<_>>();
    let mine = words(&lower);
    let score = |k: &str| {
        if k.to_lowercase() == lower {
            2.0
        } else if words(k).iter().any(|w| mine.contains(w)) {
            1.5
        } else {
            strsim::normalized_damerau_levenshtein(&lower, k)
        }
    };
    known.iter().map(|&k| (score(k), k)).filter(|(s, _)| *s >= 0.6).max_by(|a, b| a.0.total_cmp(&b.0)).map(|(_, k)| k)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn typos_get_the_nearest_known_key_and_strangers_none() {
        let agent_task = ["type", "probability_of_success", "cost", "number_of_retries"];
        assert_eq!(nearest("retries", &agent_task), Some("number_of_retries"));
        assert_eq!(nearest("csot", &agent_task), Some("cost"));
        assert_eq!(nearest("Probability_Of_Success", &agent_task), Some("probability_of_success"));
        assert_eq!(nearest("battery_wh", &agent_task), None);
        assert_eq!(nearest("distanse", &["start_location", "end_location", "distance"]), Some("distance"));
    }

    #[test]
    fn places_are_written_as_errors_write_them() {
        let steps = vec![Step::Key("agents".into()), Step::Index(0), Step::Key("tasks".into()), Step::Index(1)];
        assert_eq!(place(&steps), "agents[0].tasks[1]");
    }
}
