//! One session of orchestrate: the live resources that planning, synthesis, adaptation and simulation
//! share (the warm planner worker, a checker per configuration, the progress sink, the machine's
//! clock), as the core's [`Engines`]. What they work on (Mission, Plan, Adaptation) stays plain data.

use crate::checker::native::NativeChecker;
use crate::checker::{Checker, CheckerKind};
use crate::clock::SharedClock;
use crate::engines::Engines;
use crate::error::Result;
use crate::mission::Mission;
use crate::model::RetryModel;
use crate::planner::{Engine, KeptPlan, PlannerConfig};
use crate::progress::Progress;
use crate::search::synthesis::Reference;
use crate::search::{EvaluationStats, ParetoSet, SearchConfig};
use crate::stages::Stages;
use orchestrate_workers::planner::PlannerWorker;
use orchestrate_workers::storm::StormChecker;
use std::collections::BTreeMap;
use std::time::Duration;

/// The live workers of one command, ended with it.
pub struct Session {
    planner: PlannerWorker,
    checkers: Vec<(CheckerKey, Box<dyn Checker>)>,
    progress: Progress,
    clock: SharedClock,
}

/// No progress shown, the machine's clock.
impl Default for Session {
    fn default() -> Session {
        Session::new(Progress::default())
    }
}

/// What makes two checkers interchangeable.
#[derive(Debug, Clone, Copy, PartialEq)]
struct CheckerKey {
    kind: CheckerKind,
    workers: usize,
    timeout: Duration,
}

impl Session {
    /// A session whose progress goes to `progress`, on the machine's monotonic clock.
    pub fn new(progress: Progress) -> Session {
        Session {
            planner: PlannerWorker::with_progress(progress.clone()),
            checkers: Vec::new(),
            progress,
            clock: orchestrate_workers::clock::monotonic(),
        }
    }

    /// Starts the planner worker now and loads `engine`'s packages, so the first solve pays neither.
    pub fn start_planner(&mut self, engine: Engine) -> Result<()> {
        self.planner.start(engine)
    }

    /// The session's checker for `config`, started on first use and kept for the next synthesis.
    pub fn checker(&mut self, config: &SearchConfig) -> Result<&mut dyn Checker> {
        let key = CheckerKey { kind: config.checker, workers: config.workers, timeout: config.checker_timeout };
        let index = match self.checkers.iter().position(|(k, _)| *k == key) {
            Some(i) => i,
            None => {
                let checker: Box<dyn Checker> = match key.kind {
                    CheckerKind::Storm => {
                        Box::new(StormChecker::new(key.workers, key.timeout)?.with_progress(self.progress.clone()))
                    }
                    // `auto` is resolved per model before a checker is asked for.
                    CheckerKind::Native | CheckerKind::Auto => Box::new(NativeChecker),
                };
                self.checkers.push((key, checker));
                self.checkers.len() - 1
            }
        };
        Ok(self.checkers[index].1.as_mut())
    }
}

impl Engines for Session {
    fn plan(&mut self, mission: &Mission, config: &PlannerConfig, stages: &mut Stages) -> (Result<KeptPlan>, String) {
        crate::planner::plan_mission(mission, config, &mut self.planner, stages)
    }

    fn synthesise(
        &mut self,
        model: &RetryModel,
        config: &SearchConfig,
        p_succ: f64,
    ) -> Result<(ParetoSet, EvaluationStats, Reference)> {
        let (progress, clock) = (self.progress.clone(), self.clock.clone());
        let config = &SearchConfig { checker: config.checker.resolve(model, config.composition).0, ..config.clone() };
        let checker = self.checker(config)?;
        crate::search::synthesis::run(model, checker, config, p_succ, &progress, &clock)
    }

    fn checker_versions(&mut self, config: &SearchConfig) -> Result<BTreeMap<String, String>> {
        self.checker(config)?.versions()
    }

    fn progress(&self) -> &Progress {
        &self.progress
    }

    fn clock(&self) -> &SharedClock {
        &self.clock
    }
}
