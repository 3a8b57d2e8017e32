//! What every table of the reproduction shares: its inputs, statistics, number formats, planning,
//! model sizes and Storm builds.

use orchestrate::checker::native::{AgentSize, agent_size, product_size_with};
use orchestrate::checker::{Checker, Query, Scope};
use orchestrate::error::Result;
use orchestrate::mission::{Mission, Spec};
use orchestrate::model::RetryModel;
use orchestrate::model::prism::Stopped;
use orchestrate::plan::Plan;
use orchestrate::planner::{Encoding, Engine, PlannerMode, Solution};
use orchestrate::planner::{PlannerConfig, plan_mission};
use orchestrate::progress::Progress;
use orchestrate::search::nsga2::{self, Nsga2Config};
use orchestrate::search::{Evaluator, ParetoSet, Solution as Point};
use orchestrate::stages::Stages;
use orchestrate::workers::planner::PlannerWorker;
use orchestrate::workers::storm::StormChecker;
use std::time::{Duration, Instant};

/// The paper's missions and the scenario's inputs, compiled in (the files a user reads beside them).
pub const M1: (&str, &str) = ("m1", include_str!("../../../specs/m1.json"));
pub const M2: (&str, &str) = ("m2", include_str!("../../../specs/m2.json"));
pub const M3: (&str, &str) = ("m3", include_str!("../../../specs/m3.json"));
pub const VINEYARD: (&str, &str) = ("vineyard", include_str!("../../../specs/vineyard.json"));
/// The paper's Example 3 plan (tests/fixtures/example3-plan.json, from the authors' artifact).
pub const EXAMPLE3_PLAN: &str = include_str!("../../../tests/fixtures/example3-plan.json");
pub const RQ2_EVENTS: &str = include_str!("../../../specs/vineyard-rq2-events.json");

/// Progress lines of the reproduction (the library never prints; the command line renders them).
#[derive(Clone)]
pub struct Say(pub Progress);

impl Say {
    pub fn line(&self, text: impl Into<String>) {
        self.0.send(orchestrate::progress::Event::Step(text.into()));
    }
}

pub fn load_spec((_, text): (&str, &str)) -> Result<Spec> {
    Spec::parse(text)
}

pub fn mission(input: (&str, &str)) -> Result<Mission> {
    Mission::from_spec(input.0, &load_spec(input)?)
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

/// "mean (SD)" with `d` decimals; "mean (n = 1)" where one value has no spread, "-" for none.
pub fn mean_sd_text(xs: &[f64], d: usize) -> String {
    let (m, sd) = mean_sd(xs);
    match xs.len() {
        0 => "-".into(),
        1 => format!("{m:.d$} (n = 1)"),
        _ => format!("{m:.d$} ({sd:.d$})"),
    }
}

/// "median (geometric SD)", values in `fmt`; "value (n = 1)" for one value, "-" for none.
pub fn median_text(xs: &[f64], fmt: fn(f64) -> String) -> String {
    match xs.len() {
        0 => "-".into(),
        1 => format!("{} (n = 1)", fmt(xs[0])),
        _ => format!("{} (x{:.2})", fmt(median(xs)), geo_sd(xs)),
    }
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
pub fn solve(planner: &mut PlannerWorker, mission: &Mission, engine: Engine, timeout: Duration) -> Result<Solution> {
    let engine = engine.resolve();
    planner.solve(&engine.cost_only_pddl(mission)?, engine, timeout)
}

/// The default planner (`auto`) as `orchestrate run` plans, cost-only as the paper's: the whole S1-S2
/// procedure (its solves, the realisation under occupancy, the replay), timed by the wall clock.
pub fn plan_default(planner: &mut PlannerWorker, mission: &Mission, timeout: Duration) -> Result<(Plan, Engine, f64)> {
    let config =
        PlannerConfig { engine: Engine::Auto, timeout, mode: PlannerMode::Paper, anytime: None, objective: None };
    let start = Instant::now();
    let kept = plan_mission(
        mission,
        &config,
        planner,
        &mut Stages::new(Progress::default(), orchestrate::workers::clock::monotonic()),
    )
    .0?;
    Ok((kept.plan, kept.engine, start.elapsed().as_secs_f64()))
}

/// `plan_default` `runs` times (at least once): the first plan, its engine, and each run's seconds.
pub fn plan_default_runs(
    planner: &mut PlannerWorker,
    mission: &Mission,
    runs: usize,
    timeout: Duration,
) -> Result<(Plan, Engine, Vec<f64>)> {
    let (plan, engine, first) = plan_default(planner, mission, timeout)?;
    let mut seconds = vec![first];
    for _ in 1..runs {
        seconds.push(plan_default(planner, mission, timeout)?.2);
    }
    Ok((plan, engine, seconds))
}

/// A planner whose worker has started and loaded `engine` (one untimed solve of M1), so that no timed
/// solve pays for either.
pub fn warm_planner(engine: Engine) -> Result<PlannerWorker> {
    let mut planner = PlannerWorker::new();
    let m1 = mission(M1)?;
    match engine.encoding() {
        Encoding::Routing => plan_default(&mut planner, &m1, Duration::from_secs(300)).map(drop)?,
        _ => solve(&mut planner, &m1, engine, Duration::from_secs(300)).map(drop)?,
    }
    Ok(planner)
}

/// The mission's spec with only the agents that `keep` accepts, under a new name.
pub fn with_agents(name: &str, spec: &Spec, keep: impl Fn(usize, &str) -> bool) -> Result<Mission> {
    let mut spec = spec.clone();
    spec.agents = spec.agents.iter().enumerate().filter(|(i, a)| keep(*i, &a.id)).map(|(_, a)| a.clone()).collect();
    Mission::from_spec(name, &spec)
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
pub fn storm_monolithic(model: &RetryModel, stopped: Stopped, limit: u128) -> Result<Option<Built>> {
    if size(model).states > limit {
        return Ok(None);
    }
    let mut storm = StormChecker::new(1, Duration::from_secs(1200))?.with_stopped(stopped);
    storm.versions()?; // started before the clock
    let start = Instant::now();
    let m = storm.check(model, &[Query { scope: Scope::Mission, attempts: model.max_attempts() }])?;
    Ok(Some(Built { states: m[0].states, transitions: m[0].transitions, seconds: start.elapsed().as_secs_f64() }))
}

/// Storm builds each agent's chain at maximum bounds: the summed states and transitions.
pub fn storm_per_agent(model: &RetryModel) -> Result<(u64, u64)> {
    let mut storm = StormChecker::new(2, Duration::from_secs(600))?;
    let max = model.max_attempts();
    let queries: Vec<Query> = (0..model.agents.len())
        .map(|i| Query { scope: Scope::Agent(i), attempts: max[model.agents[i].genes.clone()].to_vec() })
        .collect();
    let measures = storm.check(model, &queries)?;
    Ok(measures.iter().fold((0, 0), |(s, t), m| (s + m.states, t + m.transitions)))
}

/// One NSGA-II run as EvoChecker's: its time, the distinct attempt vectors of its final population's
/// first front (the paper's |PS|: its "different verified plans"), that front's distinct points, and
/// the checker queries sent (each distinct query once: the evaluator caches answers).
pub struct GaRun {
    pub seconds: f64,
    pub plans: usize,
    pub front: ParetoSet,
    pub checks: u64,
}

/// Starts a checker's workers before any clock runs: two distinct queries reach two workers.
pub fn warm_up(
    model: &RetryModel,
    checker: &mut dyn Checker,
    composition: orchestrate::checker::Composition,
) -> Result<()> {
    let ones = vec![1; model.genes.len()];
    let mut other = ones.clone();
    if let Some(g) = model.genes.iter().position(|g| g.max_attempts > 1) {
        other[g] = 2;
    }
    Evaluator::new(model, checker, composition).evaluate(&[ones, other])?;
    Ok(())
}

pub fn nsga2_run(evaluator: &mut Evaluator, p_succ: f64, population: usize, seed: u64) -> Result<GaRun> {
    let config = Nsga2Config { population, evaluations: super::paper::EVALUATIONS, seed };
    let before = evaluator.stats.checks;
    let start = Instant::now();
    let last = nsga2::run(evaluator, p_succ, &config, &[], &mut |_, _| {})?;
    let seconds = start.elapsed().as_secs_f64();
    let first: Vec<Point> = nsga2::first_front(&last, p_succ).into_iter().cloned().collect();
    let plans = first.iter().map(|s| &s.attempts).collect::<std::collections::HashSet<_>>().len();
    let checks = evaluator.stats.checks - before;
    Ok(GaRun { seconds, plans, front: ParetoSet::from_solutions(&first, p_succ), checks })
}
