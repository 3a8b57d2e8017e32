//! `run --objective cost,makespan`: the verified trade-off between the plan's cost and its makespan.
//! An epsilon-constraint sweep over S2: the cost objective's plan, the makespan objective's, and
//! the cost objective's under deadlines from the last plan's makespan towards the soonest, a share of
//! the way each (the points left); each plan taken through S3
//! and S4 into a run folder of its own, and the allocations that no other beats on both S2's cost
//! and the nominal makespan listed in tradeoff.json. A deadline no plan meets is a point skipped, with
//! its reason, not an error.

use crate::error::{Error, Result};
use crate::files::SpecFile;
use crate::mission::{Mission, Objective};
use crate::output::{OutputDir, Target};
use crate::pipeline::write;
use crate::plan::schedule::Makespan;
use crate::planner::PlannerConfig;
use crate::record::{Origin, SchemaVersion};
use crate::search::SearchConfig;
use crate::session::Session;
use crate::stages::Stage;
use orchestrate_core::engines::Engines;
use orchestrate_core::pipeline::Artifacts;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// The most allocations a trade-off looks for by default.
pub const POINTS: usize = 5;

/// The sweep plans at most this many times the points.
const SWEEP_RUNS: usize = 3;

/// tradeoff.json: each allocation kept, in order of increasing makespan, and the points skipped.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Tradeoff {
    pub schema_version: SchemaVersion,
    pub mission: String,
    pub allocations: Vec<Allocation>,
    pub skipped: Vec<Skipped>,
}

/// One allocation of the trade-off: its run folder, what S2 planned it for, and what it gives.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Allocation {
    /// Its run folder, inside the trade-off's.
    pub folder: String,
    pub objective: Objective,
    /// The deadline it was planned under (the sweep's, or the spec's).
    pub deadline: Option<f64>,
    /// The travel plus each task's expected cost by its agent at its largest bound (S2's cost).
    pub cost: f64,
    pub travel: f64,
    /// The deployed solution's (absent where none is feasible).
    pub makespan: Makespan,
    pub probability_of_success: Option<f64>,
    pub expected_cost: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Skipped {
    pub objective: Objective,
    pub deadline: Option<f64>,
    pub reason: String,
}

pub struct Outcome {
    pub out: PathBuf,
    pub tradeoff: Tradeoff,
}

/// The sweep of `points` allocations at most (at least 2) for the spec, into `target`.
pub fn run(
    spec: impl Into<SpecFile>,
    target: impl Into<Target>,
    planner: &PlannerConfig,
    search: &SearchConfig,
    points: usize,
    session: &mut Session,
) -> Result<Outcome> {
    let (spec, target) = (spec.into(), target.into());
    let spec_path = spec.path.clone();
    let (_, mission, unknown) = spec.read()?;
    for field in unknown {
        session.progress().warn(field.to_string());
    }
    crate::planner::check_reachable(&mission, planner)?;
    let dir = OutputDir::create(&target.out, target.force, &[&spec_path])?;
    let origin = crate::pipeline::kept_plan(&spec_path, planner);
    let mut sweep = Sweep {
        mission: &mission,
        planner,
        search,
        origin,
        session,
        runs: Vec::new(),
        skipped: Vec::new(),
        bound: None,
    };
    let cheapest = sweep.plan(Objective::Cost, mission.requirements.deadline)?;
    let soonest = sweep.plan(Objective::Makespan, mission.requirements.deadline)?;
    // Each deadline a share of the way from the last plan's makespan to the soonest (the points
    // left, and one): the next plan is the cheapest that finishes by it. A plan as cheap as the last
    // (the cost objective does not care when it finishes) only moves the sweep on; at most
    // SWEEP_RUNS times the points are planned.
    // Towards the makespan plan's, or where it is no sooner than the cheapest, its bound.
    if let (Some((mut last, mut cost)), Some((soonest, _))) = (cheapest, soonest) {
        let fast = if soonest < last { soonest } else { sweep.bound.unwrap_or(soonest) };
        let mut added = 0;
        for _ in 0..SWEEP_RUNS * points {
            let left = points.max(2) - 2 - added;
            let deadline = last - (last - fast) / (left + 1) as f64;
            if left == 0 || deadline <= fast + 1e-9 {
                break;
            }
            match sweep.plan(Objective::Cost, Some(deadline))? {
                Some((makespan, c)) if makespan < last - 1e-9 => {
                    added += usize::from(c > cost * (1.0 + 1e-9) + 1e-9);
                    (last, cost) = (makespan, c);
                }
                _ => break,
            }
        }
    }
    let Sweep { runs, skipped, .. } = sweep;
    if runs.is_empty() {
        let reasons: Vec<String> = skipped.iter().map(|s| format!("{}: {}", s.objective, s.reason)).collect();
        return Err(Error::Unsolvable { reason: format!("no allocation of the trade-off: {}", reasons.join("; ")) });
    }
    let mut allocations = Vec::new();
    for (i, a) in kept(&runs) {
        write(OutputDir::new(&dir.path().join(&a.folder))?, &runs[i].1)?;
        allocations.push(a);
    }
    let tradeoff =
        Tradeoff { schema_version: SchemaVersion::default(), mission: mission.name.clone(), allocations, skipped };
    dir.write("tradeoff.json", crate::record::to_json(&tradeoff)?)?;
    let (svg, html) = page(&tradeoff)?;
    dir.write("tradeoff.svg", svg.clone())?;
    dir.write("report.html", html)?;
    Ok(Outcome { out: dir.commit()?, tradeoff })
}

/// tradeoff.svg (the deployed plans' E and P against their makespans) and report.html around it.
fn page(tradeoff: &Tradeoff) -> Result<(String, String)> {
    use crate::report::svg::{Panel, Series, chart_svg};
    use crate::template::number;
    let verified: Vec<&Allocation> = tradeoff.allocations.iter().filter(|a| a.expected_cost.is_some()).collect();
    let series = |name: &str, of: &dyn Fn(&Allocation) -> (f64, f64)| Series {
        name: name.to_string(),
        points: verified.iter().map(|a| of(a)).collect(),
        line: true,
    };
    let panel = |title: &str, y_title: &str, y: &dyn Fn(&Allocation) -> f64| Panel {
        title: title.to_string(),
        x_title: "makespan".to_string(),
        y_title: y_title.to_string(),
        x_log: false,
        y_log: false,
        series: vec![
            series("nominal", &|a| (a.makespan.nominal, y(a))),
            series("worst case", &|a| (a.makespan.worst_case, y(a))),
        ],
    };
    let svg = chart_svg(
        "tradeoff",
        &format!("The trade-off of cost and makespan: {}", tradeoff.mission),
        &[
            panel("Expected cost against makespan", "E[cost]", &|a| a.expected_cost.unwrap_or(f64::NAN)),
            panel("Probability of success against makespan", "P[success]", &|a| {
                a.probability_of_success.unwrap_or(f64::NAN)
            }),
        ],
        2,
    );
    let or_dash = |x: Option<f64>| x.map_or_else(|| "–".to_string(), number);
    let allocations: Vec<minijinja::Value> = tradeoff
        .allocations
        .iter()
        .map(|a| {
            minijinja::context! {
                folder => &a.folder,
                objective => a.objective.to_string(),
                cells => vec![
                    or_dash(a.deadline),
                    number(a.cost),
                    number(a.travel),
                    number(a.makespan.nominal),
                    number(a.makespan.worst_case),
                    or_dash(a.probability_of_success),
                    or_dash(a.expected_cost),
                ],
            }
        })
        .collect();
    let skipped: Vec<String> =
        tradeoff.skipped.iter().map(|s| format!("{} by {}: {}", s.objective, or_dash(s.deadline), s.reason)).collect();
    let html = crate::template::render(
        "tradeoff.html.j2",
        include_str!("../../../templates/tradeoff.html.j2"),
        minijinja::context! { mission => &tradeoff.mission, svg => &svg, allocations => allocations, skipped => skipped },
    )?;
    Ok((svg, html))
}

/// The sweep so far: each plan taken through S3-S4, and the points without one.
struct Sweep<'a> {
    mission: &'a Mission,
    planner: &'a PlannerConfig,
    search: &'a SearchConfig,
    origin: Origin,
    session: &'a mut Session,
    runs: Vec<(Allocation, Artifacts)>,
    skipped: Vec<Skipped>,
    /// The makespan objective's lower bound (S2's), once planned.
    bound: Option<f64>,
}

impl Sweep<'_> {
    /// S1-S4 for the objective under the deadline; the plan's nominal makespan and S2 cost, or None
    /// where S2 found no plan (a point skipped).
    fn plan(&mut self, objective: Objective, deadline: Option<f64>) -> Result<Option<(f64, f64)>> {
        let mut mission = self.mission.clone();
        mission.requirements.objective = objective;
        mission.requirements.deadline = deadline;
        let text = crate::record::to_json(&mission.to_spec())?;
        let config = PlannerConfig { objective: Some(objective), ..self.planner.clone() };
        let stages = self.session.stages();
        let ran = orchestrate_core::pipeline::run(
            &mission,
            text,
            &config,
            self.search,
            self.origin.clone(),
            stages,
            self.session,
        );
        let artifacts = match ran {
            Ok(artifacts) => artifacts,
            Err(i)
                if !i.stages.contains(&Stage::S3)
                    && matches!(i.error, Error::Unsolvable { .. } | Error::GaveUp { .. } | Error::Timeout { .. }) =>
            {
                self.skipped.push(Skipped { objective, deadline, reason: i.error.to_string() });
                return Ok(None);
            }
            Err(i) => return Err(i.error),
        };
        let plan = &artifacts.plan;
        let deployed = artifacts.report.deployed.map(|d| &artifacts.report.solutions[d]);
        let nominal = artifacts.schedule.makespan;
        let allocation = Allocation {
            folder: String::new(),
            objective,
            deadline,
            cost: Objective::Cost.value(&mission, plan.travel(&mission), plan.tasks()),
            travel: plan.travel(&mission),
            makespan: deployed.and_then(|s| s.makespan).unwrap_or(Makespan { nominal, worst_case: nominal }),
            probability_of_success: deployed.map(|s| s.probability_of_success),
            expected_cost: deployed.map(|s| s.expected_cost),
        };
        let cost = allocation.cost;
        if objective == Objective::Makespan {
            self.bound = artifacts.run.stages.get(&Stage::S2).and_then(|s| s.planner.as_ref()).map(|p| p.lower_bound);
        }
        self.runs.push((allocation, artifacts));
        Ok(Some((nominal, cost)))
    }
}

/// The allocations no other beats on both S2's cost and the nominal makespan (the first of equal
/// ones), by increasing makespan, each with its run's place and named for its folder.
fn kept(runs: &[(Allocation, Artifacts)]) -> Vec<(usize, Allocation)> {
    const TOLERANCE: f64 = 1e-9;
    let beats = |a: &Allocation, b: &Allocation| {
        a.cost <= b.cost + TOLERANCE && a.makespan.nominal <= b.makespan.nominal + TOLERANCE
    };
    let mut kept: Vec<(usize, Allocation)> = Vec::new();
    for (i, (a, _)) in runs.iter().enumerate() {
        let beaten = runs.iter().enumerate().any(|(j, (b, _))| j != i && beats(b, a) && (!beats(a, b) || j < i));
        if !beaten {
            kept.push((i, a.clone()));
        }
    }
    kept.sort_by(|a, b| a.1.makespan.nominal.total_cmp(&b.1.makespan.nominal));
    for (k, (_, a)) in kept.iter_mut().enumerate() {
        a.folder = format!("allocation-{}", k + 1);
    }
    kept
}
