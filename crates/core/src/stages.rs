//! The stages S0-S4: the seconds each took (for run.json), and a progress event as each starts.

use crate::clock::{SharedClock, Timer};
use crate::error::Result;
use crate::progress::{Event, Progress};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A stage of the pipeline, in the paper's names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Stage {
    S0,
    S1,
    S2,
    S3,
    S4,
}

impl Stage {
    /// The paper's name, as run.json and adaptation.json write it.
    pub fn name(self) -> &'static str {
        match self {
            Stage::S0 => "S0",
            Stage::S1 => "S1",
            Stage::S2 => "S2",
            Stage::S3 => "S3",
            Stage::S4 => "S4",
        }
    }

    /// What the stage does, for its progress line.
    pub fn doing(self) -> &'static str {
        match self {
            Stage::S0 => "reading and validating the spec",
            Stage::S1 => "rendering the PDDL domain and problem",
            Stage::S2 => "solving with the planner",
            Stage::S3 => "building the retry model",
            Stage::S4 => "searching attempt bounds with the model checker",
        }
    }
}

impl std::fmt::Display for Stage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A stage equals its name ("S3"), as adaptation.json writes it.
impl PartialEq<&str> for Stage {
    fn eq(&self, name: &&str) -> bool {
        self.name() == *name
    }
}

impl PartialEq<String> for Stage {
    fn eq(&self, name: &String) -> bool {
        self.name() == name
    }
}

/// Seconds per stage, in stage order, where the start of each goes, and the clock that times them.
#[derive(Debug, Clone)]
pub struct Stages {
    seconds: BTreeMap<Stage, f64>,
    progress: Progress,
    clock: SharedClock,
}

impl Stages {
    pub fn new(progress: Progress, clock: SharedClock) -> Stages {
        Stages { seconds: BTreeMap::new(), progress, clock }
    }

    pub fn clock(&self) -> &SharedClock {
        &self.clock
    }

    /// Runs a stage and adds its seconds to the stage's (a stage run again, as S1-S2 in psucc mode,
    /// counts every run). Its start is announced the first time only.
    pub fn time<T>(&mut self, stage: Stage, f: impl FnOnce() -> Result<T>) -> Result<T> {
        if !self.seconds.contains_key(&stage) {
            self.progress.send(Event::Stage { stage: stage.name(), doing: stage.doing() });
            self.seconds.insert(stage, 0.0);
        }
        let timer = Timer::start(&self.clock);
        let out = f();
        // A stage that failed took its time too (a solve that timed out, say).
        *self.seconds.entry(stage).or_default() += timer.seconds();
        out
    }

    pub fn progress(&self) -> &Progress {
        &self.progress
    }

    /// The stages that ran, with their seconds.
    pub fn ran(&self) -> impl Iterator<Item = (Stage, f64)> + '_ {
        self.seconds.iter().map(|(s, t)| (*s, *t))
    }
}
