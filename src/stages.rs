//! Seconds and counts per stage (S0-S4) for run.json, and the note on stderr as each stage starts.

use crate::error::Result;
use serde_json::{Value, json};
use std::time::Instant;

/// Seconds and counts per stage, for run.json.
#[derive(Default)]
pub struct Stages(pub serde_json::Map<String, Value>);

impl Stages {
    /// Runs a stage and adds its seconds to the stage's (a stage run again, as S1-S2 in psucc mode,
    /// counts every run).
    pub fn time<T>(&mut self, name: &str, f: impl FnOnce() -> Result<T>) -> Result<T> {
        stage_note(name);
        let start = Instant::now();
        let out = f()?;
        let seconds = self.seconds(name) + start.elapsed().as_secs_f64();
        self.0.insert(name.into(), json!({ "seconds": seconds }));
        Ok(out)
    }

    /// The seconds a stage has taken so far (0 if it never ran).
    pub fn seconds(&self, name: &str) -> f64 {
        self.0.get(name).and_then(|s| s["seconds"].as_f64()).unwrap_or(0.0)
    }

    pub fn add(&mut self, name: &str, key: &str, value: Value) {
        if let Some(Value::Object(m)) = self.0.get_mut(name) {
            m.insert(key.into(), value);
        }
    }
}

fn stage_note(name: &str) {
    let what = match name {
        "S0" => "reading and validating the spec",
        "S1" => "rendering the PDDL domain and problem",
        "S2" => "solving with the planner",
        "S3" => "building the retry model",
        _ => "searching attempt bounds with the model checker",
    };
    eprintln!("[{name}] {what}");
}
