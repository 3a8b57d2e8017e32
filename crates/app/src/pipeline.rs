//! The pipeline's edge: `run` (S0-S4 from a spec file) and `synthesize` (S3-S4 from an earlier run's
//! files) read their inputs, call the core's one stage sequence (`orchestrate_core::pipeline`) with
//! the session, and write what it returns. Every output goes to a temporary folder beside the
//! requested one, renamed into place at the end, so a failed run leaves no half-written folder (a run
//! without a feasible solution still writes its files, and one whose planner stopped keeps its log).

use crate::error::{Error, Result};
use crate::files::{SpecFile, read_json, read_record};
use crate::mission::{Mission, mission_name};
use crate::output::{OutputDir, Target};
use crate::plan::Plan;
use crate::planner::{self, PlannerConfig};
use crate::record::{Origin, ParetoReport, RunRecord, file_name};
use crate::search::SearchConfig;
use crate::session::Session;
use crate::stages::Stage;
use orchestrate_core::engines::Engines;
use orchestrate_core::pipeline::{Artifacts, Incomplete, Ran};
use std::path::{Path, PathBuf};

pub struct Outcome {
    pub out: PathBuf,
    pub report: ParetoReport,
    pub run: RunRecord,
}

/// The default output folder for a spec: out/<spec file stem>/.
pub fn default_out(spec: &Path) -> PathBuf {
    PathBuf::from("out").join(file_name(&mission_name(spec)))
}

/// S0-S4: spec to Pareto set, with the session's workers. The spec's unknown keys are warnings
/// (or, `strict`, the error).
pub fn run(
    spec: impl Into<SpecFile>,
    target: impl Into<Target>,
    planner_config: &PlannerConfig,
    config: &SearchConfig,
    session: &mut Session,
) -> Result<Outcome> {
    let (spec, target) = (spec.into(), target.into());
    let spec_path = spec.path.as_path();
    let mut stages = session.stages();
    let (mission, spec_text, dir) = stages.time(Stage::S0, || {
        let (text, mission, unknown) = spec.read()?;
        for field in unknown {
            session.progress().warn(field.to_string());
        }
        let dir = OutputDir::create(&target.out, target.force, &[spec_path])?;
        Ok((mission, text, dir))
    })?;
    planner::check_reachable(&mission, planner_config)?;
    let origin = kept_plan(spec_path, planner_config);
    match orchestrate_core::pipeline::run(&mission, spec_text, planner_config, config, origin, stages, session) {
        Ok(artifacts) => commit(dir, &artifacts),
        Err(Incomplete { files, stages, error }) => {
            // An answer (a proof that no plan exists) or the planner's end (a time-out, a search given
            // up, an engine's failure): the folder keeps the spec and the engines' log, which the
            // message names. Anything else, or a failure after S2, leaves no folder.
            let planner_stopped = !stages.contains(&Stage::S3)
                && matches!(
                    error,
                    Error::Unsolvable { .. } | Error::Timeout { .. } | Error::GaveUp { .. } | Error::Planner(_)
                );
            if !planner_stopped {
                return Err(error);
            }
            let logged = files.iter().any(|(name, _)| name == "planner.log");
            for (name, text) in &files {
                dir.write(name, text)?;
            }
            let out = dir.commit()?;
            Err(if logged { Error::Logged { source: Box::new(error), log: out.join("planner.log") } } else { error })
        }
    }
}

/// The origin of a run that planned the spec with these settings.
pub fn kept_plan(spec: &Path, planner: &PlannerConfig) -> Origin {
    Origin::KeptPlan {
        spec: spec.display().to_string(),
        planner: planner.engine,
        planner_timeout_s: planner.timeout.as_secs_f64(),
        planner_budget_s: planner.anytime.map(|b| b.as_secs_f64()),
        planner_mode: planner.mode,
    }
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
    let spec = run_dir.join("spec.json");
    let spec_text = read_record(&spec)?;
    let name = previous_mission_name(run_dir);
    let mission = stages
        .time(Stage::S0, || Mission::parse(&name, &spec_text).map_err(|e| e.in_file(&spec.display().to_string())))?;
    let plan: Plan = read_json(&run_dir.join("plan.json"))?;
    plan.replay(&mission)?;
    let dir = OutputDir::create(&target.out, target.force, &[run_dir])?;
    for file in ["spec.json", "plan.json", "plan.txt", "domain.pddl", "problem.pddl"] {
        let from = run_dir.join(file);
        if from.exists() {
            std::fs::copy(&from, dir.path().join(file)).map_err(|e| Error::io(&from, e))?;
        }
    }
    let origin = Origin::Synthesized { synthesized_from: run_dir.display().to_string() };
    let mut ran = Ran { stages, origin, planner: None };
    let artifacts = orchestrate_core::pipeline::synthesise(&mission, &plan, config, &mut ran, session)?;
    commit(dir, &artifacts)
}

/// The mission name an earlier run recorded in its (small) run.json, else the folder's name (a folder
/// assembled by hand holds only spec.json and plan.json).
fn previous_mission_name(run_dir: &Path) -> String {
    /// Only the name is needed, from a run.json of any version.
    #[derive(serde::Deserialize)]
    struct Named {
        mission: String,
    }
    let recorded = read_json::<Named>(&run_dir.join("run.json")).ok().map(|run| run.mission);
    recorded.unwrap_or_else(|| {
        let folder = run_dir.canonicalize().unwrap_or_else(|_| run_dir.to_path_buf());
        folder.file_name().and_then(|n| n.to_str()).unwrap_or("mission").to_string()
    })
}

/// A run's folder committed with what the stages made; without a feasible solution the files are
/// kept and the run's error says where.
fn commit(dir: OutputDir, artifacts: &Artifacts) -> Result<Outcome> {
    let out = write(dir, artifacts)?;
    if let Some(e) = artifacts.no_feasible(&out.display().to_string()) {
        return Err(e);
    }
    Ok(Outcome { out, report: artifacts.report.clone(), run: artifacts.run.clone() })
}

/// Writes the stages' files and the report rendered from them into `dir`, then commits it: a run
/// folder, a synthesis folder and an A3's folder alike.
pub fn write(dir: OutputDir, artifacts: &Artifacts) -> Result<PathBuf> {
    for (name, text) in &artifacts.files {
        dir.write(name, text)?;
    }
    let Artifacts { mission, report, plan, run, schedule, .. } = artifacts;
    for (name, text) in crate::report::html::render(mission, report, plan, run, Some(schedule.clone()), None)? {
        dir.write(&name, text)?;
    }
    dir.commit()
}
