//! What every table of the reproduction shares: statistics, number formats, planning, model sizes, Storm
//! builds, and the header that names the commit and the machine.

use orchestrate::checker::native::{AgentSize, agent_size, product_size_with};
use orchestrate::checker::storm::StormChecker;
use orchestrate::checker::{Checker, Query, Scope};
use orchestrate::model::RetryModel;
use orchestrate::model::prism::Stopped;
use orchestrate::planner::{Engine, PlannerWorker, Solution};
use orchestrate::search::nsga2::{self, Nsga2Config};
use orchestrate::search::{Evaluator, ParetoSet, Solution as Point};
use orchestrate::spec::{Mission, Spec};
use std::path::PathBuf;
use std::time::{Duration, Instant};

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Mean and sample standard deviation (0 for one value).
pub fn mean_sd(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let m = xs.iter().sum::<f64>() / n;
    let var = if xs.len() > 1 { xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0) } else { 0.0 };
    (m, var.sqrt())
}

/// The median: in one dimension also the geometric median, the paper's RQ3 statistic.
pub fn median(xs: &[f64]) -> f64 {
    let mut v = xs.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { (v[n / 2 - 1] + v[n / 2]) / 2.0 }
}

/// The geometric standard deviation: exp of the SD of the logarithms (a factor).
pub fn geo_sd(xs: &[f64]) -> f64 {
    let logs: Vec<f64> = xs.iter().map(|x| x.max(1e-12).ln()).collect();
    mean_sd(&logs).1.exp()
}

/// "mean (SD)" with `d` decimals, "-" for no values.
pub fn mean_sd_text(xs: &[f64], d: usize) -> String {
    if xs.is_empty() {
        return "-".into();
    }
    let (m, sd) = mean_sd(xs);
    format!("{m:.d$} ({sd:.d$})")
}

/// "median (geometric SD)", values in `fmt`, "-" for no values.
pub fn median_text(xs: &[f64], fmt: fn(f64) -> String) -> String {
    if xs.is_empty() {
        return "-".into();
    }
    format!("{} (x{:.2})", fmt(median(xs)), geo_sd(xs))
}

/// A whole number with thousands separators, as the paper prints sizes.
pub fn thousands(n: u128) -> String {
    let digits = n.to_string();
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

/// A count: in full below 10^7, else in scientific form (3 significant digits).
pub fn count(x: f64) -> String {
    if x < 1e7 { thousands(x.round() as u128) } else { format!("{x:.2e}") }
}

/// Seconds with a precision that suits their size.
pub fn seconds(x: f64) -> String {
    match x {
        x if x >= 100.0 => format!("{x:.0}"),
        x if x >= 1.0 => format!("{x:.2}"),
        x if x >= 0.01 => format!("{x:.3}"),
        x => format!("{x:.5}"),
    }
}

/// One cost-only solve (the paper's planning) with `engine`, resolved for the mission if auto.
pub fn solve(
    planner: &mut PlannerWorker,
    mission: &Mission,
    engine: Engine,
    timeout: Duration,
) -> orchestrate::Result<Solution> {
    let engine = engine.resolve(mission);
    planner.solve(&engine.cost_only_pddl(mission)?, engine, timeout)
}

/// A planner whose worker has started and loaded `engine` (one untimed solve of M1), so that no timed
/// solve pays for either.
pub fn warm_planner(engine: Engine) -> PlannerWorker {
    let mut planner = PlannerWorker::new();
    let m1 = Mission::load(&root().join("specs/m1.json")).unwrap();
    solve(&mut planner, &m1, engine, Duration::from_secs(300)).expect("M1 plans");
    planner
}

/// The mission's spec with only the agents that `keep` accepts, under a new name.
pub fn with_agents(name: &str, spec: &Spec, keep: impl Fn(usize, &str) -> bool) -> Mission {
    let mut spec = spec.clone();
    spec.agents = spec.agents.iter().enumerate().filter(|(i, a)| keep(*i, &a.id)).map(|(_, a)| a.clone()).collect();
    Mission::from_spec(name, &spec).expect("a valid derived mission")
}

pub fn load_spec(name: &str) -> Spec {
    let path = root().join(format!("specs/{name}.json"));
    Spec::parse(&orchestrate::spec::read_spec(&path).unwrap()).unwrap()
}

/// The DTMC of a plan at maximum bounds, from the closed-form counts.
#[derive(Debug, Clone, Copy)]
pub struct Size {
    pub states: u128,
    /// Our form (a self-loop command for a stopped agent), as Storm builds it.
    pub transitions: u128,
    /// The paper's form (no command for a stopped agent; see `Stopped::Deadlock`).
    pub paper_transitions: u128,
    /// Product states where every agent has stopped.
    pub all_stopped: u128,
}

pub fn size(model: &RetryModel) -> Size {
    let max = model.max_attempts();
    let per: Vec<AgentSize> = model.agents.iter().map(|a| agent_size(a, &max[a.genes.clone()])).collect();
    let (states, transitions) = product_size_with(&per, Stopped::SelfLoop);
    let (_, paper_transitions) = product_size_with(&per, Stopped::Deadlock);
    let all_stopped = per.iter().fold(1u128, |p, a| p.saturating_mul(a.absorbing as u128));
    Size { states, transitions, paper_transitions, all_stopped }
}

/// What Storm built and how long one check took (build and check, the worker already running).
#[derive(Debug, Clone, Copy)]
pub struct Built {
    pub states: u64,
    pub transitions: u64,
    pub seconds: f64,
}

/// Storm builds the whole product at maximum bounds and checks it once, if its closed-form size is
/// within `limit` states (else None: too large to build here).
pub fn storm_monolithic(model: &RetryModel, stopped: Stopped, limit: u128) -> Option<Built> {
    if size(model).states > limit {
        return None;
    }
    let mut storm = StormChecker::new(1, Duration::from_secs(1200)).unwrap().with_stopped(stopped);
    storm.versions().expect("Storm worker"); // started before the clock
    let start = Instant::now();
    let m = storm.check(model, &[Query { scope: Scope::Mission, attempts: model.max_attempts() }]).expect("Storm");
    Some(Built { states: m[0].states, transitions: m[0].transitions, seconds: start.elapsed().as_secs_f64() })
}

/// Storm builds each agent's chain at maximum bounds: the summed states and transitions.
pub fn storm_per_agent(model: &RetryModel) -> (u64, u64) {
    let mut storm = StormChecker::new(2, Duration::from_secs(600)).unwrap();
    let max = model.max_attempts();
    let queries: Vec<Query> = (0..model.agents.len())
        .map(|i| Query { scope: Scope::Agent(i), attempts: max[model.agents[i].genes.clone()].to_vec() })
        .collect();
    let measures = storm.check(model, &queries).expect("Storm");
    measures.iter().fold((0, 0), |(s, t), m| (s + m.states, t + m.transitions))
}

/// One NSGA-II run as EvoChecker's: its time, the distinct attempt vectors of its final population's
/// first front (the paper's |PS|: its "different verified plans"), and that front's distinct points.
pub struct GaRun {
    pub seconds: f64,
    pub plans: usize,
    pub front: ParetoSet,
}

/// Starts a checker's workers before any clock runs: two distinct queries reach two workers.
pub fn warm_up(model: &RetryModel, checker: &mut dyn Checker, composition: orchestrate::checker::Composition) {
    let ones = vec![1; model.genes.len()];
    let mut other = ones.clone();
    if let Some(g) = model.genes.iter().position(|g| g.max_attempts > 1) {
        other[g] = 2;
    }
    Evaluator::new(model, checker, composition).evaluate(&[ones, other]).expect("warm-up checks");
}

pub fn nsga2_run(evaluator: &mut Evaluator, p_succ: f64, population: usize, seed: u64) -> orchestrate::Result<GaRun> {
    let config = Nsga2Config { population, evaluations: crate::paper::EVALUATIONS, seed };
    let start = Instant::now();
    let last = nsga2::run(evaluator, p_succ, &config, &mut |_, _| {})?;
    let seconds = start.elapsed().as_secs_f64();
    let first: Vec<Point> = nsga2::first_front(&last, p_succ).into_iter().cloned().collect();
    let plans = first.iter().map(|s| &s.attempts).collect::<std::collections::HashSet<_>>().len();
    Ok(GaRun { seconds, plans, front: ParetoSet::from_solutions(&first, p_succ) })
}

/// The header of a results file: the command, the commit, the machine, the date and how long the part
/// took.
pub fn header(quick: bool, took: f64) -> String {
    let git = |args: &[&str]| {
        std::process::Command::new("git")
            .arg("-C")
            .arg(root())
            .args(args)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    let commit = git(&["rev-parse", "--short=12", "HEAD"]).unwrap_or_else(|| "unknown".into());
    // Only what the run reads counts: the code, the scripts and templates, the specs and fixtures (not
    // the results themselves, nor the prose beside them).
    let inputs = ["src", "examples", "scripts", "templates", "specs", "tests", "Cargo.toml", "Cargo.lock"];
    let dirty = git(&[&["status", "--porcelain", "--untracked-files=no", "--"][..], &inputs[..]].concat())
        .is_none_or(|s| !s.is_empty());
    let read = |p: &str| std::fs::read_to_string(p).unwrap_or_default();
    let cpu = read("/proc/cpuinfo")
        .lines()
        .find_map(|l| l.strip_prefix("model name").map(|v| v.trim_start_matches([' ', '\t', ':']).to_string()))
        .unwrap_or_else(|| std::env::consts::ARCH.to_string());
    let mem_kib: f64 = read("/proc/meminfo")
        .lines()
        .find_map(|l| l.strip_prefix("MemTotal:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .unwrap_or(0.0);
    let date = std::process::Command::new("date")
        .args(["-u", "+%Y-%m-%d %H:%M UTC"])
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_default();
    format!(
        "Produced by `bash scripts/reproduce.sh{}` from commit `{commit}`{} on {cpu} ({} cores, {:.0} GiB, Linux {}), {date}; this part took {:.0} s.\n\n",
        if quick { " --quick" } else { "" },
        if dirty { " with uncommitted changes to its code" } else { "" },
        std::thread::available_parallelism().map_or(0, |n| n.get()),
        mem_kib / 1024.0 / 1024.0,
        read("/proc/sys/kernel/osrelease").trim(),
        took
    )
}
