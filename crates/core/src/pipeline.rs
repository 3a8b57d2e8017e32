//! The stages in one sequence, for `run`, `synthesize` and A3 alike: S1-S2 from a mission to the plan
//! kept, then S3-S4 from a plan to every file of a run folder and its records. Nothing is written
//! here: what the stages return is named text, and the application's edge writes it, so an A3 folder
//! holds what a run folder holds.

use crate::engines::Engines;
use crate::error::{Error, Result};
use crate::mission::Mission;
use crate::model::{RetryModel, prism};
use crate::plan::Plan;
use crate::plan::schedule::{Makespan, Schedule};
use crate::planner::{PlannerConfig, PlannerRecord};
use crate::progress::Event;
use crate::record::{Origin, ParetoReport, Quality, RunConfig, RunRecord, StageRecord, evochecker, file_name, to_json};
use crate::search::{ParetoSet, SearchConfig, front};
use crate::stages::{Stage, Stages};

/// A file of a run folder: its name and text.
pub type File = (String, String);

/// Everything a run folder holds after S4 (report.html and pareto.svg aside, which the application
/// renders from these), and the records.
#[derive(Debug, Clone)]
pub struct Artifacts {
    pub files: Vec<File>,
    pub mission: Mission,
    pub plan: Plan,
    pub model: RetryModel,
    pub set: ParetoSet,
    pub report: ParetoReport,
    pub run: RunRecord,
    pub schedule: Schedule,
}

/// Where the stages stopped short of S4's end: the files so far (the spec and the engines' log, and
/// the plan's where S2 kept one), the stages that started, and why.
#[derive(Debug)]
pub struct Incomplete {
    pub files: Vec<File>,
    pub stages: Vec<Stage>,
    pub error: Error,
}

// Returned once a run: the size of its error costs nothing.
#[allow(clippy::result_large_err)]
/// S1-S4 for a mission whose spec text is `spec`: the run folder's files, or where S2 stopped. The
/// caller has checked p_succ's reachability (exit 5 before S1, no files).
pub fn run(
    mission: &Mission,
    spec: String,
    planner: &PlannerConfig,
    search: &SearchConfig,
    origin: Origin,
    mut stages: Stages,
    engines: &mut dyn Engines,
) -> std::result::Result<Artifacts, Incomplete> {
    let (planned, log) = engines.plan(mission, planner, &mut stages);
    let started = |stages: &Stages| stages.ran().map(|(stage, _)| stage).collect();
    let mut files = Vec::new();
    if !log.is_empty() {
        files.push(("planner.log".to_string(), log));
    }
    files.push(("spec.json".to_string(), spec));
    let kept = match planned {
        Ok(kept) => kept,
        Err(error) => return Err(Incomplete { files, stages: started(&stages), error }),
    };
    match kept.files() {
        Ok(plan_files) => files.extend(plan_files.into_iter().map(|(name, text)| (name.to_string(), text))),
        Err(error) => return Err(Incomplete { files, stages: started(&stages), error }),
    }
    let mut ran = Ran { stages, origin, planner: Some(kept.record()) };
    match synthesise(mission, &kept.plan, search, &mut ran, engines) {
        Ok(mut artifacts) => {
            files.append(&mut artifacts.files);
            artifacts.files = files;
            Ok(artifacts)
        }
        Err(error) => Err(Incomplete { files, stages: started(&ran.stages), error }),
    }
}

/// What the stages before S3 did: their timings, where the plan came from, and S2's record.
pub struct Ran {
    pub stages: Stages,
    pub origin: Origin,
    pub planner: Option<PlannerRecord>,
}

/// S3-S4 for a plan that replays against the mission: the model, the search and the files they make
/// (model.pm, model.props, pareto.json, the EvoChecker files, run.json, schedule.json). `ran` gains
/// the stages' timings.
pub fn synthesise(
    mission: &Mission,
    plan: &Plan,
    config: &SearchConfig,
    ran: &mut Ran,
    engines: &mut dyn Engines,
) -> Result<Artifacts> {
    let Ran { stages, origin, planner } = ran;
    let p_succ = mission.requirements.mission_probability_of_success;
    let model =
        stages.time(Stage::S3, || RetryModel::new(mission, plan).map(|m| m.with_worst_case_deadline(mission, plan)))?;
    let (checker, checker_choice) = config.checker.resolve(&model, config.composition);
    if let Some(why) = &checker_choice {
        engines.progress().send(Event::Detail(format!("checker auto: {why}")));
    }
    let config = &SearchConfig { checker, ..config.clone() };
    let mut files = vec![
        ("model.pm".to_string(), prism::evochecker_model(&model)?),
        ("model.props".to_string(), prism::evochecker_properties(p_succ)?),
    ];
    let (set, stats, reference) = stages.time(Stage::S4, || engines.synthesise(&model, config, p_succ))?;
    let quality = Quality {
        front: front::quality(
            &set.solutions,
            reference.front.as_ref().ok().map(|f| (f.solutions(), f.epsilon())),
            p_succ,
        ),
        exact_front: reference.describe(),
    };
    let schedule = Schedule::nominal(mission, plan);
    let nominal = schedule.makespan;
    let report = ParetoReport::new(
        &mission.name,
        &model,
        &set,
        config.checker,
        config.composition,
        config.search,
        config.preference,
        &|bounds| Makespan { nominal, worst_case: Schedule::worst_case(mission, plan, bounds).makespan },
    );
    let stem = file_name(&mission.name);
    files.push(("pareto.json".to_string(), to_json(&report)?));
    files.push((format!("{stem}_NSGAII_Front"), evochecker::front(&set)));
    files.push((format!("{stem}_NSGAII_Set"), evochecker::set(&model, &set)));
    let mut versions = engines.checker_versions(config)?;
    versions.insert("orchestrate".into(), env!("CARGO_PKG_VERSION").into());
    versions.insert("planner".into(), plan.planner.clone());
    let stages = stages
        .ran()
        .map(|(stage, seconds)| {
            let planner = if stage == Stage::S2 { planner.take() } else { None };
            (stage, StageRecord { seconds, planner, counts: (stage == Stage::S4).then_some(stats) })
        })
        .collect();
    let run = RunRecord {
        schema_version: Default::default(),
        mission: mission.name.clone(),
        config: RunConfig {
            origin: origin.clone(),
            checker: config.checker,
            checker_choice,
            composition: config.composition,
            search: config.search,
            population: config.nsga2.population,
            evaluations: config.nsga2.evaluations,
            preference: config.preference,
        },
        seed: config.nsga2.seed,
        versions,
        stages,
        quality,
        makespan: report.deployed.and_then(|d| report.solutions[d].makespan),
    };
    files.push(("run.json".to_string(), to_json(&run)?));
    files.push(("schedule.json".to_string(), to_json(&schedule)?));
    Ok(Artifacts { files, mission: mission.clone(), plan: plan.clone(), model, set, report, run, schedule })
}

impl Artifacts {
    /// Why no solution is deployed, where none is: what the closed form proves of the plan's largest
    /// bounds. `place` says where the files are.
    pub fn no_feasible(&self, place: &str) -> Option<Error> {
        if self.report.deployed.is_some() {
            return None;
        }
        let p_succ = self.mission.requirements.mission_probability_of_success;
        let best = self.set.solutions.iter().map(|s| s.probability_of_success).fold(0.0, f64::max);
        let largest = crate::checker::native::largest_probability(&self.model);
        let most = self.model.max_attempts();
        let late = self.model.worst_case.as_ref().filter(|w| !w.meets(&most));
        let why = if largest < p_succ {
            format!(
                "the plan's largest bounds give P = {largest:.9} by the closed form, so no bounds reach it (a plan \
                 that can is what --planner-mode psucc plans)"
            )
        } else if let Some(w) = late {
            use crate::template::number;
            format!(
                "the largest bounds give P = {largest:.9} by the closed form but finish at {} in the worst case, past \
                 the worst-case deadline {}, which binds: the best of the bounds that meet it found is P = {best:.9}",
                number(w.makespan(&most)),
                number(w.deadline)
            )
        } else {
            format!(
                "the largest bounds give P = {largest:.9} by the closed form, but the checker's best is P = {best:.9}"
            )
        };
        Some(Error::NoFeasible(format!("no solution reaches P >= {p_succ}: {why}; the files are in {place}")))
    }
}
