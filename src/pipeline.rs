//! The stages wired together: `run` (S0-S4) and `synthesize` (S3-S4 from an earlier run's files).
//!
//! Every output goes to a temporary folder beside the requested one, renamed into place at the end, so
//! a failed run leaves no half-written folder (a run without a feasible solution still writes its files).

use crate::error::{Error, Result};
use crate::model::{RetryModel, prism};
use crate::output::{OutputDir, Target, to_json};
use crate::plan::Plan;
use crate::plan::schedule::Schedule;
use crate::planner::{self, PlannerConfig};
use crate::record::ParetoReport;
use crate::record::{Origin, Quality, RunConfig, RunRecord, StageRecord};
use crate::report;
use crate::search::{SearchConfig, front};
use crate::session::Session;
use crate::spec::Mission;
use crate::stages::{Stage, Stages};
use std::path::{Path, PathBuf};

pub struct Outcome {
    pub out: PathBuf,
    pub report: ParetoReport,
    pub run: RunRecord,
}

/// The default output folder for a spec: out/<spec file stem>/.
pub fn default_out(spec: &Path) -> PathBuf {
    PathBuf::from("out").join(crate::output::file_name(&crate::spec::mission_name(spec)))
}

/// S0-S4: spec to Pareto set, with the session's workers.
pub fn run(
    spec_path: &Path,
    target: impl Into<Target>,
    planner_config: &PlannerConfig,
    config: &SearchConfig,
    session: &mut Session,
) -> Result<Outcome> {
    let target = target.into();
    let mut stages = session.stages();
    let (mission, spec_text, dir) = stages.time(Stage::S0, || {
        let text = crate::spec::read_spec(spec_path)?;
        let mission = Mission::parse(&crate::spec::mission_name(spec_path), &text)?;
        let dir = OutputDir::create(&target.out, target.force, &[spec_path])?;
        Ok((mission, text, dir))
    })?;
    planner::check_reachable(&mission, planner_config)?;
    let (planned, log) = session.plan(&mission, planner_config, &mut stages);
    if !log.is_empty() {
        dir.write("planner.log", &log)?;
    }
    dir.write("spec.json", &spec_text)?;
    let planned = match planned {
        Ok(planned) => planned,
        // An answer (a proof that no plan exists) or the planner's end (a time-out, a search given up,
        // an engine's failure): the folder keeps the spec and the engines' log, which the message names.
        Err(e @ (Error::Unsolvable { .. } | Error::Timeout { .. } | Error::GaveUp { .. } | Error::Planner(_))) => {
            let logged = dir.path().join("planner.log").exists();
            let out = dir.commit()?;
            return Err(if logged { Error::Logged { source: Box::new(e), log: out.join("planner.log") } } else { e });
        }
        Err(e) => return Err(e),
    };
    for (name, text) in planned.files()? {
        dir.write(name, text)?;
    }
    let origin = Origin::KeptPlan {
        spec: spec_path.display().to_string(),
        planner: planner_config.engine,
        planner_timeout_s: planner_config.timeout.as_secs_f64(),
        planner_budget_s: planner_config.anytime.map(|b| b.as_secs_f64()),
        planner_mode: planner_config.mode,
    };
    let ran = Ran { stages, origin, planner: Some(planned.record()) };
    finish(&mission, &planned.plan, dir, config, ran, session)
}

/// S3-S4 from an earlier run's spec.json and plan.json, into a new folder.
pub fn synthesize(
    run_dir: &Path,
    target: impl Into<Target>,
    config: &SearchConfig,
    session: &mut Session,
) -> Result<Outcome> {
    let target = target.into();
    let mut stages = session.stages();
    let spec_path = run_dir.join("spec.json");
    let spec_text = crate::files::read_record(&spec_path)?;
    let name = previous_mission_name(run_dir);
    let mission = stages.time(Stage::S0, || Mission::parse(&name, &spec_text))?;
    let plan = Plan::load(&run_dir.join("plan.json"))?;
    plan.replay(&mission)?;
    let dir = OutputDir::create(&target.out, target.force, &[run_dir])?;
    for file in ["spec.json", "plan.json", "plan.txt", "domain.pddl", "problem.pddl"] {
        let from = run_dir.join(file);
        if from.exists() {
            std::fs::copy(&from, dir.path().join(file)).map_err(|e| Error::io(&from, e))?;
        }
    }
    let origin = Origin::Synthesized { synthesized_from: run_dir.display().to_string() };
    finish(&mission, &plan, dir, config, Ran { stages, origin, planner: None }, session)
}

/// The mission name an earlier run recorded in its (small) run.json, else the folder's name (a folder
/// assembled by hand holds only spec.json and plan.json).
fn previous_mission_name(run_dir: &Path) -> String {
    /// Only the name is needed, from a run.json of any version.
    #[derive(serde::Deserialize)]
    struct Named {
        mission: String,
    }
    let recorded = crate::output::from_json::<Named>(&run_dir.join("run.json")).ok().map(|run| run.mission);
    recorded.unwrap_or_else(|| {
        let folder = run_dir.canonicalize().unwrap_or_else(|_| run_dir.to_path_buf());
        folder.file_name().and_then(|n| n.to_str()).unwrap_or("mission").to_string()
    })
}

/// What the stages before S3 did: their seconds, where the plan came from, and S2's record.
struct Ran {
    stages: Stages,
    origin: Origin,
    planner: Option<crate::planner::PlannerRecord>,
}

/// S3-S4 and the output files, then the folder is committed.
fn finish(
    mission: &Mission,
    plan: &Plan,
    dir: OutputDir,
    config: &SearchConfig,
    ran: Ran,
    session: &mut Session,
) -> Result<Outcome> {
    let Ran { mut stages, origin, mut planner } = ran;
    let p_succ = mission.requirements.mission_probability_of_success;
    let model = stages.time(Stage::S3, || RetryModel::new(mission, plan))?;
    let (checker, checker_choice) = config.checker.resolve(&model, config.composition);
    if let Some(why) = &checker_choice {
        session.progress().send(crate::progress::Event::Detail(format!("checker auto: {why}")));
    }
    let config = &SearchConfig { checker, ..config.clone() };
    dir.write("model.pm", prism::evochecker_model(&model)?)?;
    dir.write("model.props", prism::evochecker_properties(p_succ)?)?;

    let (set, stats, reference) = stages.time(Stage::S4, || session.synthesise(&model, config, p_succ))?;
    let quality = Quality {
        front: front::quality(
            &set.solutions,
            reference.front.as_ref().ok().map(|f| (f.solutions(), f.epsilon())),
            p_succ,
        ),
        exact_front: reference.describe(),
    };
    let report = ParetoReport::new(
        &mission.name,
        &model,
        &set,
        config.checker,
        config.composition,
        config.search,
        config.preference,
    );
    dir.write("pareto.json", to_json(&report)?)?;
    let stem = crate::output::file_name(&mission.name);
    dir.write(&format!("{stem}_NSGAII_Front"), report::evochecker_front(&set))?;
    dir.write(&format!("{stem}_NSGAII_Set"), report::evochecker_set(&model, &set))?;
    let mut versions = session.checker_versions(config)?;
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
            origin,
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
    };
    dir.write("run.json", to_json(&run)?)?;
    let schedule = Schedule::nominal(plan);
    dir.write("schedule.json", to_json(&schedule)?)?;
    crate::report::html::write_report_of(dir.path(), mission, &report, plan, &run, Some(schedule), None)?;
    let out = dir.commit()?;
    if report.deployed.is_none() {
        let best = set.solutions.iter().map(|s| s.probability_of_success).fold(0.0, f64::max);
        let largest = crate::search::seeds::largest_probability(&model);
        let why = if largest < p_succ {
            format!(
                "the plan's largest bounds give P = {largest:.9} by the closed form, so no bounds reach it (a plan \
                 that can is what --planner-mode psucc plans)"
            )
        } else {
            format!(
                "the largest bounds give P = {largest:.9} by the closed form, but the checker's best is P = {best:.9}"
            )
        };
        return Err(Error::NoFeasible(format!(
            "no solution reaches P >= {p_succ}: {why}; the files are in {}",
            out.display()
        )));
    }
    Ok(Outcome { out, report, run })
}
