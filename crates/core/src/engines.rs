//! The port through which the stages reach their engines: S1-S2 (a planner behind a `Solver`), S4 (a
//! `Checker` per configuration), and the progress sink and clock that time them. The pipeline,
//! adaptation and simulation ask for nothing else; the application's session is one `Engines`, a
//! test's scripted solver with the native checker another ([`Local`]).

use crate::checker::Checker;
use crate::clock::SharedClock;
use crate::error::Result;
use crate::mission::Mission;
use crate::model::RetryModel;
use crate::planner::{KeptPlan, PlannerConfig, Solver};
use crate::progress::Progress;
use crate::search::synthesis::Reference;
use crate::search::{EvaluationStats, ParetoSet, SearchConfig};
use crate::stages::Stages;
use std::collections::BTreeMap;

pub trait Engines {
    /// S1-S2: the plan kept, or why none, and the engines' log.
    fn plan(&mut self, mission: &Mission, config: &PlannerConfig, stages: &mut Stages) -> (Result<KeptPlan>, String);
    /// S4 on `model` with a checker for `config` (whose checker is resolved, never `auto`).
    fn synthesise(
        &mut self,
        model: &RetryModel,
        config: &SearchConfig,
        p_succ: f64,
    ) -> Result<(ParetoSet, EvaluationStats, Reference)>;
    /// The versions of the checker for `config`, for run.json.
    fn checker_versions(&mut self, config: &SearchConfig) -> Result<BTreeMap<String, String>>;
    /// Where progress goes.
    fn progress(&self) -> &Progress;
    /// The clock that bounds and times the work.
    fn clock(&self) -> &SharedClock;

    /// Stage timings that report each start to the progress sink, on the engines' clock.
    fn stages(&self) -> Stages {
        Stages::new(self.progress().clone(), self.clock().clone())
    }
}

/// Engines of one solver and one checker, in process: what the core's tests plan and check with.
pub struct Local<S, C> {
    pub solver: S,
    pub checker: C,
    pub progress: Progress,
    pub clock: SharedClock,
}

impl<S: Solver, C: Checker> Local<S, C> {
    pub fn new(solver: S, checker: C) -> Local<S, C> {
        Local { solver, checker, progress: Progress::default(), clock: crate::clock::still() }
    }
}

impl<S: Solver, C: Checker> Engines for Local<S, C> {
    fn plan(&mut self, mission: &Mission, config: &PlannerConfig, stages: &mut Stages) -> (Result<KeptPlan>, String) {
        crate::planner::plan_mission(mission, config, &mut self.solver, stages)
    }

    fn synthesise(
        &mut self,
        model: &RetryModel,
        config: &SearchConfig,
        p_succ: f64,
    ) -> Result<(ParetoSet, EvaluationStats, Reference)> {
        crate::search::synthesis::run(model, &mut self.checker, config, p_succ, &self.progress, &self.clock)
    }

    fn checker_versions(&mut self, _: &SearchConfig) -> Result<BTreeMap<String, String>> {
        self.checker.versions()
    }

    fn progress(&self) -> &Progress {
        &self.progress
    }

    fn clock(&self) -> &SharedClock {
        &self.clock
    }
}
