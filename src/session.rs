//! One session of orchestrate: the live resources that planning, synthesis, adaptation and simulation
//! share (the warm planner worker, a checker per configuration, the progress sink). What they work on
//! (Mission, Plan, Adaptation) stays plain data, cheap and honest to clone.

use crate::checker::{Checker, CheckerKind};
use crate::error::Result;
use crate::model::RetryModel;
use crate::planner::{Engine, KeptPlan, PlannerConfig, PlannerWorker};
use crate::progress::Progress;
use crate::search::synthesis::Reference;
use crate::search::{EvaluationStats, ParetoSet, SearchConfig};
use crate::spec::Mission;
use crate::stages::Stages;
use std::collections::BTreeMap;
use std::time::Duration;

/// The live workers of one command, ended with it.
#[derive(Default)]
pub struct Session {
    planner: PlannerWorker,
    checkers: Vec<(CheckerKey, Box<dyn Checker>)>,
    progress: Progress,
}

/// What makes two checkers interchangeable.
#[derive(Debug, Clone, Copy, PartialEq)]
struct CheckerKey {
    kind: CheckerKind,
    workers: usize,
    timeout: Duration,
}

impl Session {
    /// A session whose progress goes to `progress`.
    pub fn new(progress: Progress) -> Session {
        Session { planner: PlannerWorker::with_progress(progress.clone()), progress, ..Session::default() }
    }

    pub fn progress(&self) -> &Progress {
        &self.progress
    }

    /// Stage timings that report each start to the session's sink.
    pub fn stages(&self) -> Stages {
        Stages::new(self.progress.clone())
    }

    /// Starts the planner worker now and loads `engine`'s packages, so the first solve pays neither.
    pub fn start_planner(&mut self, engine: Engine) -> Result<()> {
        self.planner.start(engine)
    }

    /// S1-S2 with the session's planner worker: the plan kept (or why none), and the engines' log.
    pub fn plan(
        &mut self,
        mission: &Mission,
        config: &PlannerConfig,
        stages: &mut Stages,
    ) -> (Result<KeptPlan>, String) {
        crate::planner::plan_mission(mission, config, &mut self.planner, stages)
    }

    /// The session's checker for `config`, started on first use and kept for the next synthesis.
    pub fn checker(&mut self, config: &SearchConfig) -> Result<&mut dyn Checker> {
        let key = CheckerKey { kind: config.checker, workers: config.workers, timeout: config.checker_timeout };
        let index = match self.checkers.iter().position(|(k, _)| *k == key) {
            Some(i) => i,
            None => {
                let checker = crate::checker::make(key.kind, key.workers, key.timeout, &self.progress)?;
                self.checkers.push((key, checker));
                self.checkers.len() - 1
            }
        };
        Ok(self.checkers[index].1.as_mut())
    }

    /// S4 on `model` with the session's checker for `config`.
    pub fn synthesise(
        &mut self,
        model: &RetryModel,
        config: &SearchConfig,
        p_succ: f64,
    ) -> Result<(ParetoSet, EvaluationStats, Reference)> {
        let progress = self.progress.clone();
        let config = &SearchConfig { checker: config.checker.resolve(model, config.composition).0, ..config.clone() };
        let checker = self.checker(config)?;
        crate::search::synthesis::run(model, checker, config, p_succ, &progress)
    }

    /// The versions of the checker for `config` (Storm's and stormpy's; none for the native one).
    pub fn checker_versions(&mut self, config: &SearchConfig) -> Result<BTreeMap<String, String>> {
        self.checker(config)?.versions()
    }
}
