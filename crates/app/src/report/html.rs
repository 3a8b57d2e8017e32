//! report.html: one self-contained page for a run's output folder (the front, the timeline, the bounds,
//! the stage timings, the adaptation log). CSS and SVG are inline, so opening it fetches nothing.

use super::svg;
use crate::checker::{CheckerKind, Composition};
use crate::error::{Error, Result};
use crate::plan::schedule::Schedule;
use crate::plan::{Plan, Step};
use crate::record::{AdaptationLog, RunRecord};
use crate::record::{ParetoReport, ReportedSolution};
use crate::run_folder::{Reading, RunFolder};
use crate::search::SearchKind;
use serde::Serialize;
use serde_json::Value;
use std::path::Path;

const TEMPLATE: &str = include_str!("../../../../templates/report.html.j2");

/// What the template lays out; every number is already text so the page shows what the files hold.
#[derive(Serialize)]
struct Page {
    spec: String,
    p_succ: String,
    checker: CheckerKind,
    composition: Composition,
    search: SearchKind,
    solutions: usize,
    /// Solutions plotted and listed (a thinned sample of a huge exact front).
    shown: usize,
    feasible: usize,
    deployed: Option<usize>,
    deployed_p: String,
    deployed_cost: String,
    /// "nominal N, worst case W" where the solution has makespans.
    deployed_makespan: String,
    /// Where the timeline's attempts come from.
    schedule_source: &'static str,
    pareto_svg: String,
    timeline_svg: String,
    /// Agents over their tasks: the two header rows of the bounds table.
    agents: Vec<(String, Vec<String>)>,
    bounds: Vec<Row>,
    /// The words for the tasks whose bounds have no column, if any.
    bounds_left_out: Option<String>,
    stages: Table,
    /// run.json's other top-level entries (config, versions, quality, ...), as key-value lists.
    details: Vec<(String, Vec<(String, String)>)>,
    adaptation: Option<Table>,
    /// After adaptation: the plan deployed last, and the front of the re-plan it came from.
    last: Option<super::adapted::Last>,
    replan_front_svg: Option<String>,
}

#[derive(Serialize)]
struct Table {
    columns: Vec<String>,
    rows: Vec<Row>,
    /// The words for the rows left out, if any.
    left_out: Option<String>,
}

#[derive(Serialize)]
struct Row {
    class: &'static str,
    cells: Vec<String>,
}

/// Writes `dir/pareto.svg` and `dir/report.html` from the folder's pareto.json, plan.json and run.json,
/// with schedule.json (else the nominal schedule) and adaptation.json where present.
pub fn write_report(dir: &Path) -> Result<()> {
    use crate::files::{FileTarget, Owner};
    // A tampered record is refused, not rendered (see RunFolder).
    let mut folder = RunFolder::read(dir, Reading::WithAdaptation)?;
    let adaptation = folder.adaptation.take().map(|log| super::adapted::of(&folder, log));
    let RunFolder { run: planned, record, schedule, .. } = &folder;
    check_targets(dir, &folder.inputs)?;
    let pages =
        render(&planned.mission, &planned.report, &planned.plan, record, schedule.clone(), adaptation.as_ref())?;
    for (name, text) in pages {
        FileTarget { path: &dir.join(name), owner: Owner::Folder, inputs: &folder.inputs }.write(text)?;
    }
    Ok(())
}

/// Whether the report's files may be written into `dir`, which holds `inputs` (see [`FileTarget`]).
pub fn check_targets(dir: &Path, inputs: &[std::path::PathBuf]) -> Result<()> {
    for name in ["pareto.svg", "report.html"] {
        crate::files::FileTarget { path: &dir.join(name), owner: crate::files::Owner::Folder, inputs }.check()?;
    }
    Ok(())
}

/// The same from data in memory (a run renders its report without reading back what it wrote):
/// pareto.svg and report.html, by name.
pub fn render(
    mission: &crate::mission::Mission,
    full: &ParetoReport,
    plan: &Plan,
    run: &RunRecord,
    schedule: Option<Schedule>,
    adaptation: Option<&super::adapted::Adapted>,
) -> Result<[(String, String); 2]> {
    let view = adaptation.map(|a| super::adapted::view((mission, plan, full), a)).transpose()?.flatten();
    let last = view.as_ref().and_then(|v| v.on_run_front);
    // The page numbers every plan as pareto.json does (what `export --solution N` takes), thinned or not.
    let (report, numbers) = displayed(full, last);
    let (schedule, schedule_source) = match schedule {
        Some(s) => (s, "schedule.json"),
        None => (Schedule::nominal(mission, plan), "the nominal schedule (every task succeeds at its first attempt)"),
    };

    let deployed = report
        .deployed
        .map(|d| {
            report.solutions.get(d).ok_or_else(|| Error::invalid("pareto.json deployed", format!("no solution {d}")))
        })
        .transpose()?;
    let bounds = deployed.map(|s| action_bounds(plan, s)).transpose()?;
    let pareto_svg = svg::pareto_svg(&report, &numbers, last.and_then(|l| numbers.iter().position(|&n| n == l)))?;
    let idle = idle(mission, plan);
    let (timeline_svg, schedule_source, last, replan_front_svg) = match view {
        Some(v) => (v.timeline, "what ran and the failures reported (adaptation.json)", Some(v.last), v.replan_front),
        None => (svg::gantt_svg(mission, plan, &idle, &schedule, bounds.as_deref())?, schedule_source, None, None),
    };

    let (agents, bounds_left_out) = first_tasks(bound_columns(&report));
    let page = Page {
        spec: report.spec.clone(),
        p_succ: crate::template::number(report.mission_probability_of_success),
        checker: report.checker,
        composition: report.composition,
        search: report.search,
        solutions: full.solutions.len(),
        shown: report.solutions.len(),
        feasible: full.solutions.iter().filter(|s| s.feasible).count(),
        deployed: full.deployed,
        deployed_p: deployed.map(|s| format!("{:.9}", s.probability_of_success)).unwrap_or_default(),
        deployed_cost: deployed.map(|s| format!("{:.6}", s.expected_cost)).unwrap_or_default(),
        deployed_makespan: deployed
            .and_then(|s| s.makespan)
            .map(|m| {
                use crate::template::number;
                format!("{} nominal, {} worst case", number(m.nominal), number(m.worst_case))
            })
            .unwrap_or_default(),
        schedule_source,
        pareto_svg: pareto_svg.clone(),
        timeline_svg,
        bounds: bound_rows(&report, &numbers, &agents),
        agents,
        bounds_left_out,
        stages: stage_table(run),
        details: run_details(run),
        adaptation: adaptation.map(|a| adaptation_table(&a.log)),
        last,
        replan_front_svg,
    };
    let html = crate::template::render("report.html.j2", TEMPLATE, crate::template::value(&page))?;
    Ok([("pareto.svg".to_string(), pareto_svg), ("report.html".to_string(), html)])
}

/// The mission's agents the plan gives nothing to do.
fn idle<'a>(mission: &'a crate::mission::Mission, plan: &Plan) -> Vec<&'a str> {
    let in_plan = plan.agents();
    mission.agents.iter().map(|a| a.id.as_str()).filter(|a| !in_plan.contains(a)).collect()
}

/// The timeline of solution `n` of a run folder: its plan, nominal, with the retry slots its bounds
/// allow (what the report draws for the deployed one).
pub fn solution_timeline(folder: &RunFolder, n: usize) -> Result<String> {
    let (full, plan, mission) = (&folder.run.report, &folder.run.plan, &folder.run.mission);
    let solution = full.solutions.get(n).ok_or_else(|| {
        Error::invalid("solution", format!("{n} is not one of the {} solutions", full.solutions.len()))
    })?;
    let bounds = action_bounds(plan, solution)?;
    svg::gantt_svg(mission, plan, &idle(mission, plan), &Schedule::nominal(mission, plan), Some(&bounds))
}

/// The most solutions a page plots and lists; an exact front can hold 10^5 points, which would make the
/// page unreadable and tens of megabytes large. pareto.json always keeps them all.
const SHOWN: usize = 500;

/// The report with at most SHOWN solutions, evenly spaced along the front, the deployed one and
/// `also` always kept (the deployed index remapped), and the index in pareto.json of each.
pub(super) fn displayed(full: &ParetoReport, also: Option<usize>) -> (ParetoReport, Vec<usize>) {
    let n = full.solutions.len();
    if n <= SHOWN {
        return (full.clone(), (0..n).collect());
    }
    let mut keep: Vec<usize> = (0..SHOWN).map(|k| k * (n - 1) / (SHOWN - 1)).collect();
    keep.extend(full.deployed.iter().chain(&also));
    keep.sort_unstable();
    keep.dedup();
    let mut report = full.clone();
    report.deployed = full.deployed.and_then(|d| keep.iter().position(|&i| i == d));
    report.solutions = keep.iter().map(|&i| full.solutions[i].clone()).collect();
    (report, keep)
}

/// The solution's bound for each plan action, in plan order (a move is tried once).
fn action_bounds(plan: &Plan, solution: &ReportedSolution) -> Result<Vec<u32>> {
    plan.actions
        .iter()
        .map(|a| match &a.step {
            Step::Move { .. } => Ok(1),
            Step::Do { task, .. } => {
                solution.max_attempts.get(&a.agent).and_then(|m| m.get(task)).copied().ok_or_else(|| {
                    Error::invalid(
                        format!("pareto.json max_attempts.{}.{task}", a.agent),
                        "no bound for a task of the plan",
                    )
                })
            }
        })
        .collect()
}

/// Every agent with its tasks, over all solutions (agents without tasks have no column).
fn bound_columns(report: &ParetoReport) -> Vec<(String, Vec<String>)> {
    let mut columns: std::collections::BTreeMap<&str, std::collections::BTreeSet<&str>> = Default::default();
    for s in &report.solutions {
        for (agent, tasks) in &s.max_attempts {
            columns.entry(agent).or_default().extend(tasks.keys().map(String::as_str));
        }
    }
    columns
        .into_iter()
        .filter(|(_, tasks)| !tasks.is_empty())
        .map(|(agent, tasks)| (agent.to_string(), tasks.into_iter().map(str::to_string).collect()))
        .collect()
}

/// The most task columns the bounds table has: a front's bounds can name any number of tasks.
const TASK_COLUMNS_SHOWN: usize = 200;

/// The columns of the first TASK_COLUMNS_SHOWN tasks, in order, and the words for the others.
fn first_tasks(columns: Vec<(String, Vec<String>)>) -> (Vec<(String, Vec<String>)>, Option<String>) {
    let all: usize = columns.iter().map(|(_, tasks)| tasks.len()).sum();
    let mut room = TASK_COLUMNS_SHOWN;
    let kept = columns
        .into_iter()
        .map_while(|(agent, mut tasks)| {
            (room > 0).then(|| {
                tasks.truncate(room);
                room -= tasks.len();
                (agent, tasks)
            })
        })
        .collect();
    (kept, showing(all.min(TASK_COLUMNS_SHOWN), all, "tasks' bounds", "pareto.json"))
}

/// The most rows a table lists, and entries a section of run.json: a record can hold any number.
const ROWS_SHOWN: usize = 1000;

/// The most characters a table cell shows of a record's text.
const CELL_CHARS: usize = 300;

/// The words for a list shown as its first `shown` of `all` items; none when it is shown whole.
fn showing(shown: usize, all: usize, what: &str, file: &str) -> Option<String> {
    (shown < all).then(|| format!("Showing the first {shown} of {all} {what}; {file} has them all."))
}

/// A record's text as a table cell: cut after CELL_CHARS characters, saying so.
fn cell(text: String) -> String {
    match text.char_indices().nth(CELL_CHARS) {
        Some((at, _)) => format!("{}… (cut: {} characters in all)", &text[..at], text.chars().count()),
        None => text,
    }
}

fn bound_rows(report: &ParetoReport, numbers: &[usize], agents: &[(String, Vec<String>)]) -> Vec<Row> {
    report
        .solutions
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let mut cells = vec![
                numbers[i].to_string(),
                format!("{:.9}", s.probability_of_success),
                format!("{:.6}", s.expected_cost),
                if s.feasible { "yes" } else { "no" }.to_string(),
                s.makespan.map_or_else(|| "–".to_string(), |m| crate::template::number(m.worst_case)),
            ];
            for (agent, tasks) in agents {
                for task in tasks {
                    let n = s.max_attempts.get(agent).and_then(|m| m.get(task));
                    cells.push(n.map_or_else(|| "–".to_string(), u32::to_string));
                }
            }
            let class = match (report.deployed == Some(i), s.feasible) {
                (true, _) => "deployed",
                (false, true) => "feasible",
                (false, false) => "infeasible",
            };
            Row { class, cells }
        })
        .collect()
}

/// One row per stage of run.json: its seconds, S2's engine and travel, S4's counts.
fn stage_table(run: &RunRecord) -> Table {
    let columns = [
        "stage",
        "seconds",
        "engine",
        "travel",
        "proven optimal",
        "evaluations",
        "cache hits",
        "checks",
        "states",
        "transitions",
    ];
    let rows = run
        .stages
        .iter()
        .map(|(stage, r)| {
            let mut cells = vec![stage.to_string(), short(r.seconds)];
            cells.extend(match &r.planner {
                Some(p) => [p.engine.to_string(), short(p.travel), p.proven_optimal.to_string()],
                None => Default::default(),
            });
            cells.extend(match &r.counts {
                Some(c) => [
                    c.evaluations.to_string(),
                    c.cache_hits.to_string(),
                    c.checks.to_string(),
                    c.states.to_string(),
                    c.transitions.to_string(),
                ],
                None => Default::default(),
            });
            Row { class: "", cells }
        })
        .collect();
    Table { columns: columns.map(String::from).to_vec(), rows, left_out: None }
}

/// run.json's entries other than the stages: the run's own, then config, versions and quality, each
/// as a list of keys and values (at most ROWS_SHOWN, then the words for the rest).
fn run_details(run: &RunRecord) -> Vec<(String, Vec<(String, String)>)> {
    let entries = |value: serde_json::Value| match value {
        Value::Object(map) => {
            let mut entries: Vec<_> =
                map.iter().take(ROWS_SHOWN).map(|(k, v)| (cell(k.clone()), cell(text(v)))).collect();
            entries.extend(showing(entries.len(), map.len(), "entries", "run.json").map(|s| ("…".to_string(), s)));
            entries
        }
        other => vec![(String::new(), cell(text(&other)))],
    };
    let section = |name: &str, value: serde_json::Result<Value>| (name.to_string(), entries(value.unwrap_or_default()));
    vec![
        ("run".into(), vec![("mission".into(), run.mission.clone()), ("seed".into(), run.seed.to_string())]),
        section("config", serde_json::to_value(&run.config)),
        section("versions", serde_json::to_value(&run.versions)),
        section("quality", serde_json::to_value(&run.quality)),
    ]
}

/// The log's first ROWS_SHOWN decisions, a row each, and the words for the others.
fn adaptation_table(adaptation: &AdaptationLog) -> Table {
    let decisions = &adaptation.decisions;
    let shown = &decisions[..decisions.len().min(ROWS_SHOWN)];
    let rows = shown.iter().map(|d| Row { class: "", cells: d.cells().map(cell).to_vec() }).collect();
    let left_out = showing(shown.len(), decisions.len(), "decisions", "adaptation.json");
    Table { columns: AdaptationLog::COLUMNS.map(String::from).to_vec(), rows, left_out }
}

/// A JSON value as table text: strings bare, lists comma-separated, numbers short, objects as JSON.
fn text(value: &Value) -> String {
    match value {
        Value::Null => String::new(),
        Value::String(s) => s.clone(),
        Value::Array(items) => items.iter().map(text).collect::<Vec<_>>().join(", "),
        Value::Number(n) if n.is_f64() => short(n.as_f64().unwrap_or(f64::NAN)),
        other => other.to_string(),
    }
}

/// A float in at most six decimals (scientific below a thousandth, where decimals would show 0).
fn short(x: f64) -> String {
    if x != 0.0 && x.abs() < 1e-3 {
        return format!("{x:.3e}");
    }
    let s = format!("{x:.6}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_values_read_as_short_text() {
        assert_eq!(text(&serde_json::json!(0.25)), "0.25");
        assert_eq!(text(&serde_json::json!(12)), "12");
        assert_eq!(text(&serde_json::json!(2.0)), "2");
        assert_eq!(text(&serde_json::json!(0.0000123)), "1.230e-5");
        assert_eq!(text(&serde_json::json!(["S3", "S4"])), "S3, S4");
        assert_eq!(text(&serde_json::json!({"a": 1})), "{\"a\":1}");
        assert_eq!(text(&Value::Null), "");
    }

    #[test]
    fn long_tables_columns_and_cells_are_cut_saying_so() {
        let decision = serde_json::json!({"time": 3, "changes": [], "decision": "A2", "stages": [],
            "probability_of_success": null, "expected_cost": null, "latency_ms": 1.0,
            "deployed": {"plan": "plan.json", "max_attempts": {}}});
        let log = serde_json::json!({"schema_version": crate::record::SCHEMA_VERSION,
            "decisions": vec![decision; ROWS_SHOWN + 5]});
        let table = adaptation_table(&serde_json::from_value(log).unwrap());
        assert_eq!(table.rows.len(), ROWS_SHOWN);
        let words =
            format!("Showing the first {ROWS_SHOWN} of {} decisions; adaptation.json has them all.", ROWS_SHOWN + 5);
        assert_eq!(table.left_out, Some(words));
        let agent = |a: usize| (format!("a{a}"), (0..150).map(|t| format!("t{t}")).collect::<Vec<_>>());
        let (kept, words) = first_tasks((0..3).map(agent).collect());
        assert_eq!(kept.iter().map(|(_, tasks)| tasks.len()).collect::<Vec<_>>(), [150, TASK_COLUMNS_SHOWN - 150]);
        assert!(words.unwrap().starts_with(&format!("Showing the first {TASK_COLUMNS_SHOWN} of 450 tasks' bounds")));
        let long = "é".repeat(CELL_CHARS + 10);
        assert_eq!(cell(long), format!("{}… (cut: {} characters in all)", "é".repeat(CELL_CHARS), CELL_CHARS + 10));
        assert_eq!(cell("short".into()), "short");
    }

    #[test]
    fn a_thinned_front_keeps_the_numbers_of_pareto_json() {
        let solution = |i: usize| ReportedSolution {
            probability_of_success: 1.0 - i as f64 * 1e-6,
            expected_cost: 100.0 - i as f64 * 1e-3,
            feasible: true,
            merged: None,
            makespan: None,
            max_attempts: Default::default(),
        };
        let full = ParetoReport {
            schema_version: Default::default(),
            spec: "m".into(),
            mission_probability_of_success: 0.5,
            checker: CheckerKind::Native,
            composition: Composition::PerAgent,
            search: SearchKind::Exact,
            deployed: Some(1703),
            solutions: (0..1704).map(solution).collect(),
        };
        let (shown, numbers) = displayed(&full, Some(7));
        assert!(shown.solutions.len() <= SHOWN + 1 && shown.solutions.len() == numbers.len());
        for (s, &n) in shown.solutions.iter().zip(&numbers) {
            assert_eq!(s, &full.solutions[n]);
        }
        assert_eq!(numbers[shown.deployed.unwrap()], 1703);
        assert!(numbers.contains(&7), "the plan deployed last is kept");
        let rows = bound_rows(&shown, &numbers, &[]);
        assert!(rows.iter().zip(&numbers).all(|(r, n)| r.cells[0] == n.to_string()));
    }
}
