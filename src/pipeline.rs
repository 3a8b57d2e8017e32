//! The stages wired together: `run` (S0-S4) and `synthesize` (S3-S4 from an earlier run's files).
//!
//! Every output goes to a temporary folder beside the requested one, renamed into place at the end, so
//! a failed run leaves no half-written folder (a run without a feasible solution still writes its files).

use crate::checker::native::NativeChecker;
use crate::checker::storm::StormChecker;
use crate::checker::{Checker, CheckerKind, Composition};
use crate::error::{Error, Result};
use crate::model::{RetryModel, prism};
pub use crate::output::{OutputDir, to_json};
use crate::plan::Plan;
use crate::plan::schedule::Schedule;
use crate::planner;
use crate::planner::{Planner, PlannerConfig, PlannerMode};
use crate::report::{self, ParetoReport, Preference};
use crate::search::exact::{self, ExactFront, Exceeded};
use crate::search::front;
use crate::search::nsga2::{self, Nsga2Config};
use crate::search::{Evaluator, ParetoSet, SearchKind};
use crate::spec::Mission;
use crate::spec::psucc;
use crate::stages::Stages;
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// How S3-S4 run.
#[derive(Debug, Clone)]
pub struct SearchConfig {
    pub checker: CheckerKind,
    pub composition: Composition,
    pub search: SearchKind,
    pub nsga2: Nsga2Config,
    pub preference: Preference,
    pub checker_timeout: Duration,
    pub workers: usize,
    /// Draw a progress bar on stderr.
    pub progress: bool,
}

impl Default for SearchConfig {
    fn default() -> Self {
        SearchConfig {
            checker: CheckerKind::Storm,
            composition: Composition::PerAgent,
            search: SearchKind::Nsga2,
            nsga2: Nsga2Config::default(),
            preference: Preference::Cost,
            checker_timeout: Duration::from_secs(120),
            workers: 2,
            progress: false,
        }
    }
}

pub struct Outcome {
    pub out: PathBuf,
    pub report: ParetoReport,
    pub run: Value,
}

/// The default output folder for a spec: out/<spec file stem>/.
pub fn default_out(spec: &Path) -> PathBuf {
    PathBuf::from("out").join(crate::output::file_name(&crate::spec::mission_name(spec)))
}

pub fn make_checker(kind: CheckerKind, config: &SearchConfig) -> Result<Box<dyn Checker>> {
    Ok(match kind {
        CheckerKind::Storm => Box::new(StormChecker::new(config.workers, config.checker_timeout)?),
        CheckerKind::Native => Box::new(NativeChecker),
    })
}

/// Where a run writes: the folder, and whether it may replace a folder orchestrate did not write.
#[derive(Debug, Clone)]
pub struct Target {
    pub out: PathBuf,
    pub force: bool,
}

impl<P: AsRef<Path>> From<P> for Target {
    /// A folder that only orchestrate's own output may occupy.
    fn from(out: P) -> Target {
        Target { out: out.as_ref().to_path_buf(), force: false }
    }
}

/// S0-S4: spec to Pareto set.
pub fn run(
    spec_path: &Path,
    target: impl Into<Target>,
    planner_config: &PlannerConfig,
    config: &SearchConfig,
) -> Result<Outcome> {
    let target = target.into();
    let mut stages = Stages::default();
    let (mission, spec_text, dir) = stages.time("S0", || {
        let text = crate::spec::read_spec(spec_path)?;
        let mission = Mission::parse(&crate::spec::mission_name(spec_path), &text)?;
        let dir = OutputDir::create(&target.out, target.force, &[spec_path])?;
        Ok((mission, text, dir))
    })?;
    check_reachable(&mission, planner_config)?;
    let mut planner = Planner::new();
    let planned = planner::plan_mission(&mission, planner_config, &mut planner, &dir, &mut stages)?;
    drop(planner);
    dir.write("spec.json", &spec_text)?;
    let run_config = json!({
        "spec": spec_path.display().to_string(),
        "planner": planner_config.engine,
        "planner_timeout_s": planner_config.timeout.as_secs_f64(),
        "planner_budget_s": planner_config.budget.map(|b| b.as_secs_f64()),
        "planner_mode": planner_config.mode,
    });
    stages.add("S2", "planner", planned.describe());
    finish(&mission, &planned.plan, dir, config, stages, run_config)
}

/// In psucc mode, exit 5 (NoFeasible) when no allocation can make the mission reach p_succ, with the
/// best reachable P; callers check this before S1, so that such a mission is never planned.
pub fn check_reachable(mission: &Mission, config: &PlannerConfig) -> Result<()> {
    match config.mode {
        PlannerMode::Paper => Ok(()),
        PlannerMode::Psucc => psucc::check_reachable(mission),
    }
}

/// S3-S4 from an earlier run's spec.json and plan.json, into a new folder.
pub fn synthesize(run_dir: &Path, target: impl Into<Target>, config: &SearchConfig) -> Result<Outcome> {
    let target = target.into();
    let mut stages = Stages::default();
    let spec_path = run_dir.join("spec.json");
    let spec_text = crate::error::read_to_string(&spec_path)?;
    let name = previous_mission_name(run_dir);
    let mission = stages.time("S0", || Mission::parse(&name, &spec_text))?;
    let plan = Plan::load(&run_dir.join("plan.json"))?;
    plan.replay(&mission)?;
    let dir = OutputDir::create(&target.out, target.force, &[run_dir])?;
    for file in ["spec.json", "plan.json", "plan.txt", "domain.pddl", "problem.pddl"] {
        let from = run_dir.join(file);
        if from.exists() {
            std::fs::copy(&from, dir.path().join(file)).map_err(|e| Error::io(&from, e))?;
        }
    }
    let run_config = json!({ "synthesized_from": run_dir.display().to_string() });
    finish(&mission, &plan, dir, config, stages, run_config)
}

/// The mission name an earlier run recorded in its (small) run.json, else the folder's name (a folder
/// assembled by hand holds only spec.json and plan.json).
fn previous_mission_name(run_dir: &Path) -> String {
    let recorded = std::fs::read_to_string(run_dir.join("run.json"))
        .ok()
        .and_then(|text| serde_json::from_str::<Value>(&text).ok())
        .and_then(|run| run["mission"].as_str().map(str::to_string));
    recorded.unwrap_or_else(|| {
        let folder = run_dir.canonicalize().unwrap_or_else(|_| run_dir.to_path_buf());
        folder.file_name().and_then(|n| n.to_str()).unwrap_or("mission").to_string()
    })
}

/// S3-S4 and the output files, then the folder is committed.
fn finish(
    mission: &Mission,
    plan: &Plan,
    dir: OutputDir,
    config: &SearchConfig,
    mut stages: Stages,
    run_config: Value,
) -> Result<Outcome> {
    let p_succ = mission.requirements.mission_probability_of_success;
    let model = stages.time("S3", || RetryModel::new(mission, plan))?;
    dir.write("model.pm", prism::evochecker_model(&model)?)?;
    dir.write("model.props", prism::evochecker_properties(p_succ)?)?;

    let mut checker = make_checker(config.checker, config)?;
    let (set, stats, reference) = stages.time("S4", || search(&model, checker.as_mut(), config, p_succ))?;
    let quality = merge(
        json!(front::quality(&set.solutions, reference.front.as_ref().ok().map(|f| &f.solutions[..]), p_succ)),
        json!({ "exact_front": reference.describe() }),
    );
    for (key, value) in [
        ("evaluations", json!(stats.evaluations)),
        ("cache_hits", json!(stats.cache_hits)),
        ("checks", json!(stats.checks)),
        ("states", json!(stats.states)),
        ("transitions", json!(stats.transitions)),
    ] {
        stages.add("S4", key, value);
    }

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
    let run = json!({
        "mission": mission.name,
        "config": merge(run_config, json!({
            "checker": config.checker,
            "composition": config.composition,
            "search": config.search,
            "population": config.nsga2.population,
            "evaluations": config.nsga2.evaluations,
            "preference": config.preference,
        })),
        "seed": config.nsga2.seed,
        "versions": merge(json!({ "orchestrate": env!("CARGO_PKG_VERSION"), "planner": plan.planner }), checker.versions()?),
        "stages": Value::Object(stages.0),
        "quality": quality,
    });
    dir.write("run.json", to_json(&run)?)?;
    let schedule = Schedule::nominal(plan);
    dir.write("schedule.json", to_json(&schedule)?)?;
    crate::report::html::write_report_of(dir.path(), &report, plan, &run, Some(schedule), None)?;
    let out = dir.commit()?;
    if report.deployed.is_none() {
        return Err(Error::NoFeasible(format!(
            "no solution reaches P >= {p_succ}; the files are in {} (best P = {:.9})",
            out.display(),
            set.solutions.iter().map(|s| s.probability_of_success).fold(0.0, f64::max)
        )));
    }
    Ok(Outcome { out, report, run })
}

fn merge(mut a: Value, b: Value) -> Value {
    if let (Value::Object(a), Value::Object(b)) = (&mut a, b) {
        a.extend(b);
    }
    a
}

/// The exact front of the plan (made distinct), the yardstick of run.json's quality, or why it was
/// given up, and the time it took.
pub struct Reference {
    pub front: std::result::Result<ExactFront, Exceeded>,
    pub seconds: f64,
}

impl Reference {
    fn compute(model: &RetryModel, budget: exact::Budget) -> Reference {
        let start = Instant::now();
        let front = exact::pareto_front(model, budget).map(ExactFront::distinct);
        Reference { front, seconds: start.elapsed().as_secs_f64() }
    }

    /// For run.json: how many points in how long, or why skipped.
    pub fn describe(&self) -> String {
        match &self.front {
            Ok(f) => format!("computed: {} points in {:.3} s", f.solutions.len(), self.seconds),
            Err(e) => format!("skipped: {e}"),
        }
    }
}

/// Runs the configured search; also returns the reference front (within `exact::REFERENCE_BUDGET`,
/// or the search's own front for `--search exact`, which fails beyond `exact::SEARCH_BUDGET`).
pub fn search(
    model: &RetryModel,
    checker: &mut dyn Checker,
    config: &SearchConfig,
    p_succ: f64,
) -> Result<(ParetoSet, crate::search::EvaluationStats, Reference)> {
    let mut evaluator = Evaluator::new(model, checker, config.composition);
    let (set, reference) = match config.search {
        SearchKind::Nsga2 => {
            let bar = progress_bar(config.progress, config.nsga2.evaluations as u64);
            let population = nsga2::run(&mut evaluator, p_succ, &config.nsga2, &mut |done, total| {
                bar.set_length(total);
                bar.set_position(done);
            })?;
            bar.finish_and_clear();
            (ParetoSet::from_solutions(&population, p_succ), Reference::compute(model, exact::REFERENCE_BUDGET))
        }
        SearchKind::Exact => {
            let reference = Reference::compute(model, exact::SEARCH_BUDGET);
            let front = reference.front.as_ref().map_err(|e| {
                Error::invalid("--search exact", format!("the exact front was given up: {e}; use --search nsga2"))
            })?;
            // The dynamic programme decides the front; the checker verifies every point, and a
            // disagreement beyond 1e-9 is an error (re-filtering verified values would let rounding
            // noise drop exact ties).
            let vectors: Vec<Vec<u32>> = front.solutions.iter().map(|s| s.attempts.clone()).collect();
            let verified = evaluator.evaluate(&vectors)?;
            for (v, e) in verified.iter().zip(&front.solutions) {
                if (v.probability_of_success - e.probability_of_success).abs() > 1e-9
                    || (v.expected_cost - e.expected_cost).abs() > 1e-9
                {
                    return Err(Error::Checker(format!(
                        "{} disagrees with the exact front at {:?}: {v:?} vs {e:?}",
                        evaluator_name(config),
                        v.attempts
                    )));
                }
            }
            let mut points: Vec<(crate::search::Solution, u64)> =
                verified.into_iter().zip(front.merged.iter().copied()).collect();
            points.sort_by(|(a, _), (b, _)| crate::search::compare_solutions(a, b, p_succ));
            let (solutions, merged) = points.into_iter().unzip();
            (ParetoSet { mission_probability_of_success: p_succ, solutions, merged }, reference)
        }
        SearchKind::Exhaustive => {
            let all = exact::exhaustive(&mut evaluator, 1_000_000)?;
            (ParetoSet::from_solutions(&all, p_succ), Reference::compute(model, exact::REFERENCE_BUDGET))
        }
    };
    Ok((set, evaluator.stats, reference))
}

fn evaluator_name(config: &SearchConfig) -> &'static str {
    match config.checker {
        CheckerKind::Storm => "Storm",
        CheckerKind::Native => "the native checker",
    }
}

fn progress_bar(enabled: bool, total: u64) -> indicatif::ProgressBar {
    if !enabled {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::with_draw_target(Some(total), indicatif::ProgressDrawTarget::stderr());
    if let Ok(style) = indicatif::ProgressStyle::with_template("[S4] {bar:40} {pos}/{len} evaluations ({elapsed})") {
        bar.set_style(style);
    }
    bar
}
