//! RQ1: the paper's table "Hybrid approach compared to a full-MDP model", row by row beside ours
//! measured the same way, then our own method (results/RQ1.md and RQ1.svg).

use super::PartResult;
use super::claims::{Facts, Rq1Fact};
use super::common::*;
use super::paper::{self, RQ1, RQ1_TABLE};
use orchestrate::baseline::{BaselineConfig, run_baseline};
use orchestrate::checker::native::NativeChecker;
use orchestrate::checker::{Checker, Composition};
use orchestrate::error::Result;
use orchestrate::mission::Mission;
use orchestrate::model::RetryModel;
use orchestrate::model::prism::Stopped;
use orchestrate::plan::Plan;
use orchestrate::planner::Engine;
use orchestrate::record::BaselineStatus;
use orchestrate::report::compare::{mixture_boundary, mixtures_weakly_dominate};
use orchestrate::report::svg::{Panel, Series, chart_svg};
use orchestrate::search::SearchConfig;
use orchestrate::search::front::{hypervolume, reference_cost};
use orchestrate::search::{Evaluator, SearchKind};
use orchestrate::workers::planner::PlannerWorker;
use orchestrate::workers::storm::StormChecker;
use std::fmt::Write;
use std::time::Duration;

struct Config {
    /// Repetitions of each planner solve and of each full-MDP check (mean and SD).
    planner_runs: usize,
    baseline_runs: usize,
    /// NSGA-II runs (seeds 1..n) per configuration.
    ga_runs: usize,
    /// Monolithic NSGA-II runs on the vineyard's plans (each evaluation builds a product of up to
    /// millions of states): the Example 3 plan and ours.
    m4_monolithic_runs: (usize, usize),
    /// Storm builds a monolithic model at most this large (closed-form states).
    build_limit: u128,
    baseline_max_states: u64,
    /// M4's full MDP with no state cap, under the paper's machine's memory (8 GB) and this time limit;
    /// None: not attempted (quick).
    m4_budget: Option<(u64, Duration)>,
}

impl Config {
    fn new(quick: bool) -> Config {
        if quick {
            Config {
                planner_runs: 1,
                baseline_runs: 1,
                ga_runs: 2,
                m4_monolithic_runs: (0, 0),
                build_limit: 200_000,
                baseline_max_states: 100_000,
                m4_budget: None,
            }
        } else {
            // 30 runs wherever the paper has 30 and a run takes under a minute. A monolithic run on
            // M4 takes more: the Example 3 plan's 66 s on one 2-core host, and 30 of them over 80
            // minutes on another; our enhsp-opt plan's longer still.
            Config {
                planner_runs: paper::RUNS,
                baseline_runs: paper::RUNS,
                ga_runs: paper::RUNS,
                m4_monolithic_runs: (10, 3),
                build_limit: super::BUILD_LIMIT,
                baseline_max_states: 1_000_000,
                m4_budget: Some((8 << 30, Duration::from_secs(1200))),
            }
        }
    }
}

/// The full-MDP baseline checked `runs` times: its status, size, Storm's times and its vertices.
struct Baseline {
    status: BaselineStatus,
    states: Option<u64>,
    transitions: Option<u64>,
    seconds: Vec<f64>,
    /// The last run's seconds, solved or not.
    last_seconds: f64,
    points: Vec<(f64, f64)>,
}

fn baseline(mission: &Mission, bounded_cost: Option<u32>, runs: usize, max_states: u64) -> Result<Baseline> {
    let config = BaselineConfig { max_states, timeout: Duration::from_secs(600), bounded_cost, memory_limit: None };
    baseline_with(mission, &config, runs)
}

fn baseline_with(mission: &Mission, config: &BaselineConfig, runs: usize) -> Result<Baseline> {
    let mut seconds = Vec::new();
    let mut last = None;
    for _ in 0..runs {
        let r = run_baseline(mission, config, &Default::default())?;
        let solved = r.status == BaselineStatus::Solved;
        seconds.push(r.seconds);
        last = Some(r);
        if !solved {
            break; // too large or a timeout: once is enough
        }
    }
    let r = last.ok_or_else(|| orchestrate::Error::Internal("no baseline run".into()))?;
    Ok(Baseline {
        status: r.status,
        states: r.states,
        transitions: r.transitions,
        seconds: if r.status == BaselineStatus::Solved { seconds } else { Vec::new() },
        last_seconds: r.seconds,
        points: r.points.iter().map(|p| (p.probability_of_success, p.expected_cost)).collect(),
    })
}

fn status_text(b: &Baseline) -> String {
    match b.status {
        BaselineStatus::Solved => mean_sd_text(&b.seconds, 2),
        s => serde_json::to_value(s).unwrap().as_str().unwrap_or("").to_string(),
    }
}

/// NSGA-II runs (seeds 1..runs, the paper's budget) on one plan with a checker and a composition; a
/// fresh evaluator (and cache) per run, as EvoChecker starts each run afresh.
fn ga_runs(
    model: &RetryModel,
    checker: &mut dyn Checker,
    composition: Composition,
    runs: usize,
    p_succ: f64,
) -> Result<Vec<GaRun>> {
    if runs > 0 {
        warm_up(model, checker, composition)?;
    }
    (1..=runs as u64)
        .map(|seed| nsga2_run(&mut Evaluator::new(model, checker, composition), p_succ, paper::POPULATION, seed))
        .collect()
}

fn checks(runs: &[GaRun]) -> Vec<f64> {
    runs.iter().map(|r| r.checks as f64).collect()
}

fn times(runs: &[GaRun]) -> Vec<f64> {
    runs.iter().map(|r| r.seconds).collect()
}

fn plans(runs: &[GaRun]) -> Vec<f64> {
    runs.iter().map(|r| r.plans as f64).collect()
}

fn points(runs: &[GaRun]) -> Vec<f64> {
    runs.iter().map(|r| r.front.solutions.len() as f64).collect()
}

fn planner_times(
    planner: &mut PlannerWorker,
    mission: &Mission,
    engine: Engine,
    runs: usize,
) -> Result<(Plan, Engine, Vec<f64>)> {
    let mut out = Vec::new();
    let mut first = None;
    for _ in 0..runs.max(1) {
        let s = solve(planner, mission, engine, Duration::from_secs(600))?;
        out.push(s.solve_seconds);
        first.get_or_insert((s.plan, s.engine));
    }
    let (plan, engine) = first.expect("at least one solve");
    Ok((plan, engine, out))
}

/// "N" when Storm built it, else the closed form's count marked as such.
fn built_text(built: Option<u64>, formula: u128, limit: u128) -> String {
    match built {
        Some(n) => thousands(n as u128),
        None => format!("too large to build here (> {}; formula: {})", count(limit as f64), count(formula as f64)),
    }
}

pub fn run(quick: bool, say: &Say) -> Result<PartResult> {
    let c = Config::new(quick);
    let mut facts = Facts::default();
    let mut planner = warm_planner(Engine::EnhspOpt)?;
    solve(&mut planner, &mission(M1)?, Engine::SymkOpt, Duration::from_secs(300))?;
    let mut same = String::new();
    let mut ours = String::new();
    let mut fronts = String::new();
    let mut single = String::new();
    let mut notes = Vec::new();
    let mut wins = Vec::new();
    let mut per_agent_checks = Vec::new();
    let mut panels = Vec::new();
    for (k, input) in [M1, M2, M3, VINEYARD].into_iter().enumerate() {
        let name = input.0;
        let p = &RQ1[k];
        let mission = mission(input)?;
        let p_succ = mission.requirements.mission_probability_of_success;
        say.line(format!("RQ1 {}: full MDP x{}", p.id, c.baseline_runs));
        let mut paper_mdp = baseline(&mission, Some(paper::RQ1_COST_BOUND), c.baseline_runs, c.baseline_max_states)?;
        let our_mdp = baseline(&mission, None, c.baseline_runs, c.baseline_max_states)?;
        // Where our state cap stops the full MDP, it runs again as the paper's did: no cap, the
        // paper's machine's memory.
        if let (BaselineStatus::TooLarge, Some((memory, timeout))) = (paper_mdp.status, c.m4_budget) {
            say.line(format!(
                "RQ1 {}: full MDP without a state cap, within {} GiB and {} s",
                p.id,
                memory >> 30,
                timeout.as_secs()
            ));
            let config = BaselineConfig {
                max_states: orchestrate::baseline::MAX_STATES,
                timeout,
                bounded_cost: Some(paper::RQ1_COST_BOUND),
                memory_limit: Some(memory),
            };
            paper_mdp = baseline_with(&mission, &config, 1)?;
            let status = serde_json::to_value(paper_mdp.status)?.as_str().unwrap_or("").to_string();
            facts.m4_full_mdp = Some(format!(
                "{status} after {:.0} s (no state cap, {} GiB of address space for Storm, limit {} s)",
                paper_mdp.last_seconds,
                memory >> 30,
                timeout.as_secs()
            ));
        }
        writeln!(
            same,
            "| {} | paper ({RQ1_TABLE}, row {}) | {} tasks, {} locations, retries {}, {} | {} | {} | {} | {} | {} | {} | {} | {} | - | {} |",
            p.id,
            p.id,
            p.tasks,
            p.locations,
            p.retries,
            p.agents,
            p.mdp_states,
            p.mdp_transitions,
            p.mdp_seconds,
            p.mdp_ps,
            thousands(p.dtmc_states as u128),
            thousands(p.dtmc_transitions as u128),
            format_args!("{:.2} ({:.2})", p.planner.mean, p.planner.sd),
            format_args!("{:.1} ({:.2})", p.search.mean, p.search.sd),
            format_args!("{:.2} ({:.2})", p.ps.mean, p.ps.sd),
        )
        .unwrap();

        // S2 as the paper: ENHSP's optimal search on the paper's numeric domain, cost-only, timed in-process.
        say.line(format!("RQ1 {}: planner enhsp-opt x{}", p.id, c.planner_runs));
        let (enhsp_plan, _, enhsp_s) = planner_times(&mut planner, &mission, Engine::EnhspOpt, c.planner_runs)?;
        // Who could do it alone: each agent's own least-travel plan and its chain (explains M3's size).
        let mut paper_allocation = None;
        if name != "vineyard" {
            let spec = load_spec(input)?;
            let mut matched = None;
            for agent in &spec.agents {
                let alone = with_agents(&format!("{name}-{}", agent.id), &spec, |_, id| id == agent.id)?;
                let Ok(s) = solve(&mut planner, &alone, Engine::EnhspOpt, Duration::from_secs(300)) else {
                    writeln!(single, "| {} | {} | cannot do every task alone | - | - |", p.id, agent.id).unwrap();
                    continue;
                };
                let model = RetryModel::new(&mission, &s.plan)?;
                let Some(b) = storm_monolithic(&model, Stopped::SelfLoop, c.build_limit)? else { continue };
                writeln!(
                    single,
                    "| {} | {} | {} | {} | {} |",
                    p.id,
                    agent.id,
                    s.plan.travel(&mission),
                    thousands(b.states as u128),
                    thousands(b.transitions as u128)
                )
                .unwrap();
                if (b.states, b.transitions) == (p.dtmc_states, p.dtmc_transitions) {
                    matched = Some((agent.id.clone(), s.plan.travel(&mission), b, s.plan));
                }
            }
            let ours_model = RetryModel::new(&mission, &enhsp_plan)?;
            let ours_agents: Vec<&str> = enhsp_plan.agents();
            let ours_size = size(&ours_model);
            match matched {
                Some((agent, travel, b, plan)) if (b.states as u128) != ours_size.states => {
                    paper_allocation = Some((agent.clone(), plan));
                    notes.push(format!(
                    "**{}'s size.** The paper's {} states and {} transitions are those of {agent}'s chain alone: given the mission with {agent} only, ENHSP plans a route of travel {travel} and Storm builds {} states and {} transitions for it. With every agent, our enhsp-opt plan deploys {} (travel {}), whose chain has {} states and {} transitions. The cost-only planner minimises travel only, so between allocations of equal travel its tie-break decides: the paper's sizes are those of the allocation to {agent}, measured the same way in the table.",
                    p.id,
                    thousands(p.dtmc_states as u128),
                    thousands(p.dtmc_transitions as u128),
                    thousands(b.states as u128),
                    thousands(b.transitions as u128),
                    ours_agents.join(" and "),
                    enhsp_plan.travel(&mission),
                    thousands(ours_size.states),
                    thousands(ours_size.transitions),
                ))
                }
                Some(_) => {}
                None => notes.push(format!(
                    "**{}'s size.** No single agent's plan has the paper's {} states and {} transitions.",
                    p.id, p.dtmc_states, p.dtmc_transitions
                )),
            }
        }

        let mut measured: Vec<(String, Plan, Option<Vec<f64>>, usize)> = Vec::new();
        if let Some((agent, plan)) = paper_allocation {
            measured.push((
                format!("a fitted hypothesis: {agent} alone (the allocation whose chain has the paper's size)"),
                plan,
                None,
                c.ga_runs,
            ));
        }
        if name == "vineyard" {
            let example3: Plan = serde_json::from_str(EXAMPLE3_PLAN)?;
            measured.push(("the paper's Example 3 plan".into(), example3, None, c.m4_monolithic_runs.0));
            measured.push(("our enhsp-opt plan".into(), enhsp_plan.clone(), Some(enhsp_s), c.m4_monolithic_runs.1));
        } else {
            measured.push(("our enhsp-opt plan".into(), enhsp_plan.clone(), Some(enhsp_s), c.ga_runs));
        }
        let mut sizes_match: Option<bool> = None;
        let mut ps_same = None;
        for (what, plan, planner_s, runs) in &measured {
            let model = RetryModel::new(&mission, plan)?;
            let sz = size(&model);
            say.line(format!("RQ1 {}: Storm builds the product of {what} ({} states)", p.id, sz.states));
            let built = storm_monolithic(&model, Stopped::SelfLoop, c.build_limit)?;
            let several = model.agents.len() > 1;
            // The paper's form differs only when several agents interleave; Storm builds it for the
            // Example 3 plan (the paper's own) and the closed form gives it otherwise.
            let paper_form = if several && planner_s.is_none() {
                storm_monolithic(&model, Stopped::Deadlock, c.build_limit)?
            } else {
                None
            };
            let transitions = match (built, several) {
                (Some(b), false) => thousands(b.transitions as u128),
                (Some(b), true) => format!(
                    "{} (paper's form: {}{})",
                    thousands(b.transitions as u128),
                    thousands(paper_form.map_or(sz.paper_transitions, |b| b.transitions as u128)),
                    if paper_form.is_some() { ", Storm-built" } else { ", formula" }
                ),
                (None, _) => format!(
                    "formula: {} (paper's form: {})",
                    count(sz.transitions as f64),
                    count(sz.paper_transitions as f64)
                ),
            };
            if let (Some(b), Some(f)) = (built, paper_form) {
                let equal = |x: u64, y: u64| if x == y { ", the paper's" } else { "" };
                notes.push(format!(
                    "**M4's transitions.** Storm builds {} states for the product of the Example 3 plan at maximum bounds{}, and {} transitions where the paper prints {}: our model gives a stopped agent a self-loop command, so each of the {} product states where one agent has stopped and the other has not has one transition more. Written without that command (`Stopped::Deadlock`: only the {} states where both have stopped are deadlocks, which Storm closes with a self-loop), Storm builds {} transitions{}. P and E are the same in both forms (tests/checking/storm.rs builds both).",
                    thousands(b.states as u128),
                    equal(b.states, p.dtmc_states),
                    thousands(b.transitions as u128),
                    thousands(p.dtmc_transitions as u128),
                    thousands((b.transitions - f.transitions) as u128),
                    thousands(sz.all_stopped),
                    thousands(f.transitions as u128),
                    equal(f.transitions, p.dtmc_transitions),
                ));
            }
            say.line(format!("RQ1 {}: NSGA-II x{runs} on {what}, Storm monolithic and per agent", p.id));
            let mut mono = StormChecker::new(2, Duration::from_secs(1200))?;
            let mono_runs = ga_runs(&model, &mut mono, Composition::Monolithic, *runs, p_succ)?;
            let mut per = StormChecker::new(2, Duration::from_secs(600))?;
            let per_runs = ga_runs(&model, &mut per, Composition::PerAgent, *runs, p_succ)?;
            let ps = |r: &[GaRun]| if r.is_empty() { "not run in --quick".into() } else { mean_sd_text(&plans(r), 2) };
            let form = paper_form.map_or(sz.paper_transitions, |b| b.transitions as u128);
            let matched = built.is_some_and(|b| {
                b.states == p.dtmc_states && (b.transitions == p.dtmc_transitions || form == p.dtmc_transitions as u128)
            });
            sizes_match = Some(sizes_match.unwrap_or(false) || matched);
            if ps_same.is_none() && !mono_runs.is_empty() {
                ps_same = Some(mean_sd(&plans(&mono_runs)).0);
            }
            writeln!(
                same,
                "| {} | ours, same way | {what}, travel {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                p.id,
                plan.travel(&mission),
                paper_mdp
                    .states
                    .map_or_else(|| status_text(&paper_mdp), |s| format!("{} (our encoding)", thousands(s as u128))),
                paper_mdp.transitions.map_or("-".into(), |s| thousands(s as u128)),
                status_text(&paper_mdp),
                if paper_mdp.status == BaselineStatus::Solved {
                    paper_mdp.points.len().to_string()
                } else {
                    "-".into()
                },
                built_text(built.map(|b| b.states), sz.states, c.build_limit),
                transitions,
                planner_s.as_ref().map_or("-".into(), |t| mean_sd_text(t, 2)),
                if mono_runs.is_empty() {
                    "not run in --quick".into()
                } else {
                    format!(
                        "{}; {:.1} Storm checks a run",
                        mean_sd_text(&times(&mono_runs), 2),
                        mean_sd(&checks(&mono_runs)).0
                    )
                },
                if per_runs.is_empty() { "not run in --quick".into() } else { mean_sd_text(&times(&per_runs), 2) },
                ps(&mono_runs),
            )
            .unwrap();
            if p.id == "M3" {
                notes.push(format!(
                    "**M3's front ({what}).** The paper's RQ1 text gives {} front points and {} verified plans on average for M3; ours, same way: {:.2} points and {:.2} plans (means of {} runs).",
                    paper::RQ1_M3_FRONT_POINTS,
                    paper::RQ1_M3_PLANS,
                    mean_sd(&points(&mono_runs)).0,
                    mean_sd(&plans(&mono_runs)).0,
                    mono_runs.len()
                ));
            }
        }

        // Our method: the default planner, Storm per agent, the native checker, the exact front.
        say.line(format!("RQ1 {}: our method", p.id));
        let (plan, engine, auto_s) =
            plan_default_runs(&mut planner, &mission, c.planner_runs, Duration::from_secs(600))?;
        let model = RetryModel::new(&mission, &plan)?;
        let sz = size(&model);
        let (ps, pt) = storm_per_agent(&model)?;
        let mut per = StormChecker::new(2, Duration::from_secs(600))?;
        let per_runs = ga_runs(&model, &mut per, Composition::PerAgent, c.ga_runs, p_succ)?;
        let native_runs = ga_runs(&model, &mut NativeChecker, Composition::PerAgent, c.ga_runs, p_succ)?;
        let exact_config = SearchConfig { search: SearchKind::Exact, ..SearchConfig::default() };
        let start = std::time::Instant::now();
        let (exact, _, _) = orchestrate::search::synthesis::run(
            &model,
            &mut NativeChecker,
            &exact_config,
            p_succ,
            &Default::default(),
            &orchestrate::workers::clock::monotonic(),
        )?;
        let exact_s = start.elapsed().as_secs_f64();
        let exact_plans: u64 = exact.merged.iter().sum();
        let (planner_mean, per_mean) = (mean_sd(&auto_s).0, mean_sd(&times(&per_runs)).0);
        writeln!(
            ours,
            "| {} | {engine} (travel {}, {}) | {} | {} / {} | {} | {} | {} | {} | {} | {} | {} ({exact_plans}) | {} |",
            p.id,
            plan.travel(&mission),
            plan.agents().join(", "),
            mean_sd_text(&auto_s, 2),
            thousands(ps as u128),
            thousands(pt as u128),
            count(sz.states as f64),
            mean_sd_text(&times(&per_runs), 3),
            mean_sd_text(&plans(&per_runs), 2),
            mean_sd_text(&points(&per_runs), 2),
            seconds(mean_sd(&times(&native_runs)).0),
            seconds(exact_s),
            exact.solutions.len(),
            match our_mdp.status {
                BaselineStatus::Solved => format!(
                    "{} states, {} s",
                    thousands(our_mdp.states.unwrap_or(0) as u128),
                    mean_sd_text(&our_mdp.seconds, 2)
                ),
                s => serde_json::to_value(s).unwrap().as_str().unwrap_or("").to_string(),
            },
        )
        .unwrap();
        let hybrid = planner_mean + per_mean;
        let mdp_seconds = (our_mdp.status == BaselineStatus::Solved).then(|| mean_sd(&our_mdp.seconds).0);
        wins.push((p.id, hybrid, mdp_seconds, our_mdp.states.unwrap_or(0)));
        per_agent_checks.extend(checks(&per_runs));
        let vectors: u128 = model.genes.iter().map(|g| g.max_attempts as u128).product();
        let best_p = |xs: &[(f64, f64)]| xs.iter().map(|x| x.0).fold(f64::NAN, f64::max);
        match p.id {
            "M1" => notes.push(format!(
                "**M1's probabilities.** The paper's text: the full MDP's plans reach P = 0.99 (the human, whose P of success is 0.99) where the hybrid's robot plan reaches 0.97. Ours: the full MDP's largest P is {:.4} (the paper's property) and our {engine} plan ({}) reaches {:.4} at most.",
                best_p(&paper_mdp.points),
                plan.agents().join(", "),
                exact.solutions.iter().map(|s| s.probability_of_success).fold(f64::NAN, f64::max),
            )),
            "M2" => notes.push(format!(
                "**M2's vectors.** The paper's text: the plan's 3^2 = 9 attempt vectors, of which 4 are non-dominated. Ours: our {engine} plan has {vectors} attempt vectors, of which {} are on the exact front (the paper's 4 is its |PS|; our |PS| is the distinct vectors of the final population's first front, {}).",
                exact.solutions.len(),
                mean_sd_text(&plans(&per_runs), 2),
            )),
            _ => {}
        }

        let exact_points: Vec<(f64, f64)> =
            exact.solutions.iter().map(|s| (s.probability_of_success, s.expected_cost)).collect();
        let ga: Vec<(f64, f64)> = per_runs
            .last()
            .map(|r| r.front.solutions.iter().map(|s| (s.probability_of_success, s.expected_cost)).collect())
            .unwrap_or_default();
        let flip = |xs: &[(f64, f64)]| xs.iter().map(|&(p, e)| (e, p)).collect::<Vec<_>>();
        let mut series = Vec::new();
        let (mut hv_ratio, mut dominated) = (None, None);
        if our_mdp.status == BaselineStatus::Solved {
            let curve = &our_mdp.points;
            let all: Vec<(f64, f64)> = curve.iter().chain(&exact_points).copied().collect();
            let e_ref = reference_cost(&all, p_succ);
            writeln!(
                fronts,
                "| {} | {} | {:.9} | {:.9} | {:.9} | {} | {} |",
                p.id,
                curve.len(),
                hypervolume(&mixture_boundary(curve), p_succ, e_ref),
                hypervolume(&exact_points, p_succ, e_ref),
                hypervolume(&ga, p_succ, e_ref),
                mixtures_weakly_dominate(curve, &exact_points),
                mixtures_weakly_dominate(curve, &ga)
            )
            .unwrap();
            series.push(Series { name: "full MDP (Storm's vertices)".into(), points: flip(curve), line: true });
            let hv = hypervolume(&mixture_boundary(curve), p_succ, e_ref);
            hv_ratio = (hv > 0.0).then(|| hypervolume(&exact_points, p_succ, e_ref) / hv);
            dominated = Some(mixtures_weakly_dominate(curve, &exact_points));
        } else {
            writeln!(fronts, "| {} | {} | - | - | - | - | - |", p.id, status_text(&our_mdp)).unwrap();
            // An empty series keeps the colours of the others as in every panel.
            series.push(Series {
                name: format!("full MDP ({})", status_text(&our_mdp)),
                points: Vec::new(),
                line: true,
            });
        }
        series.push(Series { name: "exact front of our plan".into(), points: flip(&exact_points), line: false });
        series.push(Series { name: "NSGA-II, Storm per agent (last run)".into(), points: flip(&ga), line: false });
        facts.rq1.push(Rq1Fact {
            model: p.id,
            hybrid_seconds: hybrid,
            mdp_seconds,
            hv_ratio,
            dominated,
            plans: exact.solutions.len(),
            feasible: exact.has_feasible(),
            sizes_match,
            ps: ps_same,
            paper_ps: p.ps.mean,
        });
        panels.push(Panel {
            title: format!("{} ({engine} plan)", p.id),
            x_title: "E[cost]".into(),
            y_title: "P[success]".into(),
            x_log: false,
            y_log: false,
            series,
        });
    }

    let mut out = String::new();
    writeln!(out, "# RQ1: effectiveness against the full-MDP baseline\n").unwrap();
    writeln!(out, "![Pareto fronts](RQ1.svg)\n\n[RQ1.svg](RQ1.svg): per model, the full MDP's vertices (ours), the exact front of our plan and the last NSGA-II run, as the paper's figure of fronts.\n").unwrap();
    writeln!(out, "## The paper's table, like for like\n").unwrap();
    writeln!(out, "Each model has the paper's printed row, then ours measured the same way: the paper's full-MDP property (multi(Pmax=?[F \"success\"], R{{\"cost\"}}min=?[C<={}])) on our full MDP with Storm's multi-objective engine (runs: {}); the planner as the paper's, ENHSP's optimal search (`enhsp-opt`) on the paper's numeric domain, cost-only, its solve timed in-process (runs: {}); the DTMC at maximum bounds as Storm builds it; verification and search as EvoChecker's: NSGA-II with population {} and {} evaluations, each distinct attempt vector one Storm check of the whole product (the evaluator keeps each answer, so a vector met again is not checked again; the column gives the checks a run made) (runs: {}, seeds 1, 2, ...; {} and {} on the vineyard's two plans, whose products have millions of states and whose runs take minutes each), with the same runs checked per agent beside it, the Storm workers started before the clock; |PS| as the paper's: the distinct attempt vectors on the first front of the final population (EvoChecker's Set). Times are seconds, mean (SD).\n",
        paper::RQ1_COST_BOUND, c.baseline_runs, c.planner_runs, paper::POPULATION, paper::EVALUATIONS, c.ga_runs, c.m4_monolithic_runs.0, c.m4_monolithic_runs.1).unwrap();
    writeln!(out, "| model | row | problem / plan | full MDP states | full MDP transitions | full MDP time s | full MDP \\|PS\\| | DTMC states* | DTMC transitions* | planner s | verif. & search s (monolithic) | same runs per agent s | \\|PS\\| |").unwrap();
    writeln!(out, "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|").unwrap();
    out.push_str(&same);
    writeln!(out, "\n\\* at maximum bounds. The paper's full MDP (PRISM) tracks more than ours: ours follows only the task an agent is attempting and its counter, chooses the bound with the first attempt and stops once every task is done, so its states and times measure a smaller model of the same mission (M3 fits in it; the paper's timed out). The paper's times are from its machine (Intel Core i5 at 2.40 GHz, 8 GB) and PRISM/EvoChecker; ours from Storm on this one.\n").unwrap();
    for n in &notes {
        writeln!(out, "{n}\n").unwrap();
    }
    let logged: Vec<String> = paper::LOGGED_SEARCH_SECONDS.iter().map(|(m, s, f)| format!("{m} {s} s ({f})")).collect();
    let planner_logged: Vec<String> = paper::LOGGED_PLANNER_SECONDS.iter().map(|(m, s)| format!("{m} {s} s")).collect();
    writeln!(out, "**The paper's search times.** The authors' published logs (their artifact's timings, read by hand, not at run time) give EvoChecker's seconds per run as {}: the printed verification-and-search column is 60 times those means, with M3's and M4's values those of the other model's log. Their planner logs give {}; the printed M1 and M2 planner times are the other way round.\n", logged.join(", "), planner_logged.join(", ")).unwrap();
    writeln!(out, "**The full MDP's property.** The paper's text and our rows use R{{\"cost\"}}min=?[C<={}]; the authors' published full-MDP property file bounds the cost by C<=50 instead. Which one produced the printed row is not known; ours follows the text.\n", paper::RQ1_COST_BOUND).unwrap();
    writeln!(out, "**M3's agents.** The paper's M3 has 2 humans and 2 robots; specs/m3.json, made from the authors' published M3 problem, has one of each. The row \"a fitted hypothesis\" is the one allocation whose chain has the paper's printed size: a plan chosen because its size matches, not one the paper names.\n").unwrap();
    writeln!(out, "**|PS|.** The first front of a population of {} holds at most {} distinct vectors, so the paper's 47.80 (M3) and 39.93 (M4) cannot be EvoChecker's Set of one run at the stated population; ours are.\n", paper::POPULATION, paper::POPULATION).unwrap();

    writeln!(out, "## Our method\n").unwrap();
    writeln!(out, "The default planner (`auto`: cpsat where distances scale to integers, as on these models; the plan column names the engine), cost-only as the paper; S4 per agent (exact: P is the product and E the sum of the agents' values), NSGA-II at the paper's budget ({} runs), with Storm and with the native checker; the exact front by dynamic programming (native). Sizes: each agent's chain at maximum bounds as Storm builds it (summed), and the product's (closed form). Our full MDP with our property, R{{\"cost\"}}min=?[F \"done\"].\n", c.ga_runs).unwrap();
    writeln!(out, "| model | plan | planner s | DTMC per agent states / transitions | monolithic states | NSGA-II Storm per agent s | \\|PS\\| | front points | NSGA-II native s (mean) | exact front s | \\|PF\\| exact (vectors) | our full MDP |").unwrap();
    writeln!(out, "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|").unwrap();
    out.push_str(&ours);
    let slower: Vec<String> = wins
        .iter()
        .filter_map(|(m, h, b, n)| {
            b.filter(|b| h > b).map(|b| {
                format!("{m} ({} s against {} s for {} states)", seconds(*h), seconds(b), thousands(*n as u128))
            })
        })
        .collect();
    let faster: Vec<String> = wins
        .iter()
        .filter_map(|(m, h, b, _)| {
            b.filter(|b| h <= b).map(|b| format!("{m} ({} s against {} s)", seconds(*h), seconds(b)))
        })
        .collect();
    let unsolved: Vec<&str> = wins.iter().filter(|(_, _, b, _)| b.is_none()).map(|(m, _, _, _)| *m).collect();
    writeln!(out).unwrap();
    if !slower.is_empty() {
        writeln!(out, "**Hybrid against our baseline.** On {} our hybrid pipeline (planner solve plus NSGA-II with Storm per agent, means) is slower than our full-MDP baseline: our encoding keeps these MDPs small, and Storm's multi-objective engine solves each in one call, while the hybrid pays a planner solve and {:.0} Storm checks a run on average (each distinct per-agent query once: the evaluator keeps answers). {}The hybrid wins where the full MDP cannot be solved: {} (beyond {} states).\n",
            slower.join(", "),
            mean_sd(&per_agent_checks).0,
            if faster.is_empty() { String::new() } else { format!("It is faster on {}. ", faster.join(", ")) },
            if unsolved.is_empty() { "none here".into() } else { unsolved.join(", ") },
            thousands(c.baseline_max_states as u128)).unwrap();
    }
    writeln!(out, "## Single-agent plans\n").unwrap();
    writeln!(out, "Each agent's least-travel plan with the other agents left out (enhsp-opt), and its chain as Storm builds it at maximum bounds.\n").unwrap();
    writeln!(out, "| model | agent | travel | states | transitions |").unwrap();
    writeln!(out, "|---|---|---:|---:|---:|").unwrap();
    out.push_str(&single);
    writeln!(out, "\n## Baseline vertices against our fronts\n").unwrap();
    writeln!(out, "Storm's multi-objective engine optimises over randomised schedulers, so its curve is the convex boundary through the vertices it reports; a point of ours is dominated when some mix of two vertices reaches its P for no more cost. Hypervolume: reference P = p_succ, E = the largest feasible cost of both + 1.\n").unwrap();
    writeln!(out, "| model | baseline vertices | HV baseline | HV exact front (our plan) | HV NSGA-II (last run) | baseline weakly dominates exact | baseline weakly dominates NSGA-II |").unwrap();
    writeln!(out, "|---|---:|---:|---:|---:|---|---|").unwrap();
    out.push_str(&fronts);
    let svg = chart_svg("rq1", "RQ1: Pareto fronts, full MDP and ours", &panels, 2);
    Ok(PartResult { text: out, svg, facts })
}
