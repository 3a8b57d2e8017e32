//! What a person reads of a run: the stdout summary, the comparison of two fronts, the SVG figures
//! and the HTML report (the records they show are the core's `record`).

pub mod adapted;
pub mod compare;
pub mod html;
pub mod svg;

use crate::record::ParetoReport;

/// A short table for stdout: the feasible solutions (or, if none, the best infeasible ones).
pub fn summary_table(report: &ParetoReport) -> String {
    let mut out = format!(
        "Pareto set for {} ({} solutions, {} feasible at P >= {}; checker {}, {}, search {})\n",
        report.spec,
        report.solutions.len(),
        report.solutions.iter().filter(|s| s.feasible).count(),
        report.mission_probability_of_success,
        report.checker,
        report.composition,
        report.search,
    );
    out.push_str(&format!("{:>4}  {:>12}  {:>12}  {:>8}  max attempts\n", "#", "P[success]", "E[cost]", "feasible"));
    // A huge exact front would flood the terminal: show the first rows and the deployed plan.
    const ROWS: usize = 30;
    for (i, s) in report.solutions.iter().enumerate() {
        if i >= ROWS && report.deployed != Some(i) {
            continue;
        }
        // Agents that only move (to step aside) have no bounds to show.
        let bounds: Vec<String> = s
            .max_attempts
            .iter()
            .filter(|(_, tasks)| !tasks.is_empty())
            .map(|(agent, tasks)| {
                let t: Vec<String> = tasks.iter().map(|(task, n)| format!("{task}={n}")).collect();
                format!("{agent}[{}]", t.join(" "))
            })
            .collect();
        let mark = if report.deployed == Some(i) { "*" } else { " " };
        // A cost of 10^300 would print 300 digits: past 10^15, exponent form.
        let cost = if s.expected_cost.abs() < 1e15 {
            format!("{:.6}", s.expected_cost)
        } else {
            format!("{:.6e}", s.expected_cost)
        };
        out.push_str(&format!(
            "{mark}{i:>3}  {:>12.9}  {:>12}  {:>8}  {}\n",
            s.probability_of_success,
            cost,
            if s.feasible { "yes" } else { "no" },
            bounds.join(" ")
        ));
    }
    if report.solutions.len() > ROWS {
        out.push_str(&format!("... {} solutions in all: see pareto.json\n", report.solutions.len()));
    }
    if let Some(d) = report.deployed {
        out.push_str(&format!("* deployed: solution {d}\n"));
    }
    out
}
