//! CLAIMS.md: each claim of the paper's evaluation with its verdict, judged from what the parts
//! measured (never typed in), the evidence named by its table and, for each verdict short of
//! "reproduced", the reason in one line.

use super::common::seconds;
use super::table::{Align, Row, Table};
use std::fmt::Write;

/// RQ1, one model.
pub struct Rq1Fact {
    pub model: &'static str,
    /// Our method: the default planner plus NSGA-II with Storm per agent, mean seconds.
    pub hybrid_seconds: f64,
    /// Our full MDP (our property), mean seconds, if solved within the state cap.
    pub mdp_seconds: Option<f64>,
    /// The exact front's hypervolume over the full MDP's (its mixtures), where the full MDP solved.
    pub hv_ratio: Option<f64>,
    /// Whether the full MDP's front (its mixtures) weakly dominates our exact front, where it solved.
    pub dominated: Option<bool>,
    /// The points of our plan's exact front, and whether one meets p_succ.
    pub plans: usize,
    pub feasible: bool,
    /// The DTMC that Storm builds for the paper's plan (or the fitted one) has the paper's size.
    pub sizes_match: Option<bool>,
    /// |PS| measured the paper's way (monolithic NSGA-II), mean; the paper's.
    pub ps: Option<f64>,
    pub paper_ps: f64,
}

/// RQ2: each decision ours against the paper's, and the latencies.
pub struct Rq2Fact {
    pub decisions: Vec<(String, String)>,
    /// Mean latency of the incremental decisions (A1, A2) and of re-planning (A3), ms.
    pub incremental_ms: Vec<f64>,
    pub replan_ms: Vec<f64>,
}

/// RQ3, one task row: medians of what grows.
pub struct Rq3Fact {
    pub tasks: usize,
    pub agents: usize,
    pub states: f64,
    /// ENHSP-opt (the paper's planner): solved of tried, and the median with time-outs counted at
    /// the limit.
    pub enhsp_solved: (usize, usize),
    pub enhsp_censored_median: Option<f64>,
    pub default_planner: f64,
    pub exact_front: f64,
}

#[derive(Default)]
pub struct Facts {
    pub rq1: Vec<Rq1Fact>,
    /// M4's full MDP without a state cap under the paper's memory: what happened.
    pub m4_full_mdp: Option<String>,
    pub rq2: Option<Rq2Fact>,
    pub rq3: Vec<Rq3Fact>,
    /// The agent rows: agents and the paper's planner's mean seconds on the vineyard.
    pub rq3_agents: Vec<(usize, f64)>,
}

impl Facts {
    pub fn merge(&mut self, other: Facts) {
        self.rq1.extend(other.rq1);
        self.m4_full_mdp = self.m4_full_mdp.take().or(other.m4_full_mdp);
        self.rq2 = self.rq2.take().or(other.rq2);
        self.rq3.extend(other.rq3);
        self.rq3_agents.extend(other.rq3_agents);
    }
}

#[derive(Clone, Copy, PartialEq)]
enum Verdict {
    Reproduced,
    Partly,
    NotReproduced,
    NotTestable,
    /// A measurement of ours that the paper makes no claim about: nothing to reproduce.
    Shown,
}

impl Verdict {
    fn text(self) -> &'static str {
        match self {
            Verdict::Reproduced => "reproduced",
            Verdict::Partly => "partly reproduced",
            Verdict::NotReproduced => "not reproduced",
            Verdict::NotTestable => "not testable here",
            Verdict::Shown => "shown (ours, not a claim of the paper)",
        }
    }
}

struct Claim {
    claim: &'static str,
    verdict: Verdict,
    evidence: String,
    reason: String,
}

impl Row for Claim {
    /// The claim, its verdict in bold, the evidence and the reason ("-" where none). Cells are
    /// written as given: a claim's "|PS|" stays unescaped, as CLAIMS.md has always printed it.
    fn cells(&self) -> Vec<String> {
        let reason = if self.reason.is_empty() { "-".to_string() } else { self.reason.clone() };
        vec![self.claim.to_string(), format!("**{}**", self.verdict.text()), self.evidence.clone(), reason]
    }
}

fn claims_table() -> Table {
    use Align::Left;
    Table::new(&[("claim", Left), ("verdict", Left), ("evidence", Left), ("reason (where not reproduced)", Left)])
}

fn increasing(xs: &[f64]) -> bool {
    xs.windows(2).all(|w| w[1] >= w[0])
}

fn rq1_claims(f: &Facts) -> Vec<Claim> {
    let mut out = Vec::new();
    let generated = f.rq1.iter().filter(|r| r.plans > 0).count();
    let judged: Vec<&Rq1Fact> = f.rq1.iter().filter(|r| r.dominated.is_some()).collect();
    let dominated = judged.iter().filter(|r| r.dominated == Some(true)).count();
    let feasible: Vec<&str> = f.rq1.iter().filter(|r| r.feasible).map(|r| r.model).collect();
    let ratios: Vec<String> =
        judged.iter().map(|r| format!("{} {:.3}", r.model, r.hv_ratio.unwrap_or(f64::NAN))).collect();
    out.push(Claim {
        claim: "RQ1: the hybrid approach generates verified plans for every model, and where the full MDP solves, its optimal front dominates them",
        verdict: match (generated == f.rq1.len(), dominated == judged.len()) {
            (true, true) => Verdict::Reproduced,
            (false, false) => Verdict::NotReproduced,
            _ => Verdict::Partly,
        },
        evidence: format!(
            "RQ1.md, \"Our method\" and \"Baseline vertices against our fronts\": plans on {generated} of {} models (meeting p_succ on {}); the full MDP's front weakly dominates ours on {dominated} of the {} it solves; our exact front's hypervolume over the full MDP's: {}",
            f.rq1.len(),
            if feasible.is_empty() { "none".into() } else { feasible.join(", ") },
            judged.len(),
            ratios.join(", ")
        ),
        reason: if generated == f.rq1.len() && dominated == judged.len() {
            String::new()
        } else {
            "where ours is not dominated, our plan reaches a point the full MDP's front misses (a numerical tolerance or the bounded cost)".into()
        },
    });
    let solved: Vec<&Rq1Fact> = f.rq1.iter().filter(|r| r.mdp_seconds.is_some()).collect();
    let faster: Vec<String> = solved
        .iter()
        .filter(|r| r.mdp_seconds.is_some_and(|m| r.hybrid_seconds < m))
        .map(|r| r.model.to_string())
        .collect();
    let times: Vec<String> = solved
        .iter()
        .map(|r| {
            format!("{} {} s against {} s", r.model, seconds(r.hybrid_seconds), seconds(r.mdp_seconds.unwrap_or(0.0)))
        })
        .collect();
    let unsolved: Vec<&str> = f.rq1.iter().filter(|r| r.mdp_seconds.is_none()).map(|r| r.model).collect();
    out.push(Claim {
        claim: "RQ1: the hybrid approach takes less time than the full MDP",
        verdict: if faster.len() == solved.len() {
            Verdict::Reproduced
        } else if unsolved.is_empty() && faster.is_empty() {
            Verdict::NotReproduced
        } else {
            Verdict::Partly
        },
        evidence: format!(
            "RQ1.md, \"Our method\" (hybrid: planner plus NSGA-II with Storm per agent, means; our full MDP): {}; the full MDP not solved within our cap on {}",
            times.join(", "),
            if unsolved.is_empty() { "none".into() } else { unsolved.join(", ") }
        ),
        reason: if faster.len() == solved.len() {
            String::new()
        } else {
            "our full MDP tracks only the task each agent attempts, so on M1-M3 it stays small and Storm solves it in one call faster than a planner solve plus a search".into()
        },
    });
    out.push(match &f.m4_full_mdp {
        Some(what) => {
            let failed = !what.starts_with("solved");
            Claim {
                claim: "RQ1: the full MDP fails on M4 (out of memory on the paper's 8 GB machine)",
                verdict: if failed { Verdict::Reproduced } else { Verdict::NotReproduced },
                evidence: format!("RQ1.md, row M4 \"ours, same way\": our full MDP of the vineyard: {what}"),
                reason: if failed {
                    String::new()
                } else {
                    "our encoding's full MDP fits in the paper's memory".into()
                },
            }
        }
        None => Claim {
            claim: "RQ1: the full MDP fails on M4 (out of memory on the paper's 8 GB machine)",
            verdict: Verdict::NotTestable,
            evidence: "not run: the quick reproduction caps the full MDP's states".into(),
            reason: "the quick run does not build M4's full MDP".into(),
        },
    });
    let sized: Vec<&Rq1Fact> = f.rq1.iter().filter(|r| r.sizes_match.is_some()).collect();
    let matched: Vec<&str> = sized.iter().filter(|r| r.sizes_match == Some(true)).map(|r| r.model).collect();
    out.push(Claim {
        claim: "RQ1: the DTMC of a plan is orders of magnitude smaller than the full MDP (the paper's DTMC sizes)",
        verdict: if !sized.is_empty() && matched.len() == sized.len() { Verdict::Reproduced } else { Verdict::Partly },
        evidence: format!(
            "RQ1.md, column \"DTMC states*\": Storm builds the paper's sizes on {} of {} models ({}); M3's only for the fitted allocation",
            matched.len(),
            sized.len(),
            matched.join(", ")
        ),
        reason: if matched.len() == sized.len() {
            String::new()
        } else {
            "where the sizes differ, our planner's plan is another allocation of equal travel".into()
        },
    });
    let ps: Vec<String> = f
        .rq1
        .iter()
        .filter_map(|r| r.ps.map(|ps| format!("{} {:.2} (paper {:.2})", r.model, ps, r.paper_ps)))
        .collect();
    let equal = f.rq1.iter().filter(|r| r.ps.is_some_and(|ps| (ps - r.paper_ps).abs() < 0.5)).count();
    out.push(Claim {
        claim: "RQ1: |PS|, the number of verified plans found",
        verdict: if equal == f.rq1.len() {
            Verdict::Reproduced
        } else if equal > 0 {
            Verdict::Partly
        } else {
            Verdict::NotReproduced
        },
        evidence: format!("RQ1.md, column |PS|: {}", ps.join(", ")),
        reason: if equal == f.rq1.len() {
            String::new()
        } else {
            "the paper's 47.80 and 39.93 exceed the population of 30 a first front can hold; the small models' counts depend on the allocation".into()
        },
    });
    out
}

fn rq2_claims(f: &Facts) -> Vec<Claim> {
    let Some(r) = &f.rq2 else { return Vec::new() };
    let same = r.decisions.iter().filter(|(ours, paper)| paper.starts_with(ours.as_str())).count();
    let sequence: Vec<String> = r.decisions.iter().map(|(o, p)| format!("{o} (paper: {p})")).collect();
    let mean = |xs: &[f64]| xs.iter().sum::<f64>() / xs.len().max(1) as f64;
    let (inc, re) = (mean(&r.incremental_ms), mean(&r.replan_ms));
    vec![
        Claim {
            claim: "RQ2: the scenario's decisions (N/A, A1, N/A, A2, A3)",
            verdict: if same == r.decisions.len() { Verdict::Reproduced } else { Verdict::Partly },
            evidence: format!("RQ2.md, column \"ours\": {}", sequence.join(", ")),
            reason: if same == r.decisions.len() {
                String::new()
            } else {
                "the decisions differ where marked; RQ2.md explains each".into()
            },
        },
        Claim {
            claim: "RQ2: incremental adaptation (A1, A2) saves time against re-planning from S0 (A3)",
            verdict: if !r.replan_ms.is_empty() && inc < re { Verdict::Reproduced } else { Verdict::NotReproduced },
            evidence: format!("RQ2.md, column \"latency ms\": A1 and A2 {inc:.3} ms on average, A3 {re:.3} ms"),
            reason: if inc < re { String::new() } else { "A3's re-planning was not slower here".into() },
        },
    ]
}

fn rq3_claims(f: &Facts) -> Vec<Claim> {
    if f.rq3.is_empty() {
        return Vec::new();
    }
    let grid: Vec<&Rq3Fact> = f.rq3.iter().filter(|r| r.agents == 4 && r.tasks <= 13).collect();
    let states: Vec<f64> = grid.iter().map(|r| r.states).collect();
    let enhsp: Vec<f64> = grid.iter().filter_map(|r| r.enhsp_censored_median).collect();
    let solved: Vec<String> =
        grid.iter().map(|r| format!("{} tasks {}/{}", r.tasks, r.enhsp_solved.0, r.enhsp_solved.1)).collect();
    let agents: Vec<f64> = f.rq3_agents.iter().map(|a| a.1).collect();
    let beyond: Vec<String> = f
        .rq3
        .iter()
        .filter(|r| r.tasks > 13 || r.agents != 4)
        .map(|r| {
            format!(
                "{} x {}: planner {} s, exact front {} s",
                r.tasks,
                r.agents,
                seconds(r.default_planner),
                seconds(r.exact_front)
            )
        })
        .collect();
    let grows = increasing(&states) && increasing(&enhsp) && increasing(&agents);
    vec![
        Claim {
            claim: "RQ3: model sizes and the paper's planner's time grow with tasks (10-13) and agents (2-6)",
            verdict: if grows && enhsp.len() == grid.len() { Verdict::Reproduced } else { Verdict::Partly },
            evidence: format!(
                "RQ3.md, \"The paper's table, like for like\": median states {}; ENHSP-opt solved {}, median with time-outs at the limit {}; agent rows' ENHSP-opt mean {}",
                states.iter().map(|s| format!("{s:.3e}")).collect::<Vec<_>>().join(", "),
                solved.join(", "),
                enhsp.iter().map(|s| seconds(*s)).collect::<Vec<_>>().join(", "),
                agents.iter().map(|s| seconds(*s)).collect::<Vec<_>>().join(", ")
            ),
            reason: if grows {
                String::new()
            } else {
                "a median does not grow from one row to the next where the paper's does (RQ3.md gives the rows)".into()
            },
        },
        Claim {
            claim: "RQ3: the monolithic verification and search time (EvoChecker over PRISM, up to 348,623 s a mission)",
            verdict: Verdict::NotTestable,
            evidence: "RQ3.md, column \"verif. & search s\": a projection (one Storm check of the whole product x 150) on the missions whose product Storm builds here".into(),
            reason: "neither PRISM nor EvoChecker can be installed here, and a real monolithic search of these products would take days".into(),
        },
        Claim {
            claim: "Beyond the paper: our method past the paper's scale (to 30 tasks x 6 agents)",
            verdict: if beyond.is_empty() { Verdict::NotTestable } else { Verdict::Shown },
            evidence: if beyond.is_empty() {
                "not run in the quick reproduction".into()
            } else {
                format!("RQ3.md, \"Our method beyond the paper's grid\" (medians): {}", beyond.join("; "))
            },
            reason: if beyond.is_empty() { "the quick run stays on the paper's grid".into() } else { String::new() },
        },
    ]
}

pub fn render(facts: &Facts, quick: bool) -> String {
    let claims: Vec<Claim> = [rq1_claims(facts), rq2_claims(facts), rq3_claims(facts)].into_iter().flatten().collect();
    let mut out = String::new();
    writeln!(out, "# The paper's claims, judged\n").unwrap();
    if quick {
        writeln!(out, "A quick reproduction: few missions and runs, so these verdicts only show the form; the committed results/CLAIMS.md comes from the full run.\n").unwrap();
    }
    writeln!(out, "Each verdict is computed from the measured values of RQ1.md, RQ2.md and RQ3.md by the rule its line states (`orchestrate reproduce`, src/reproduce/claims.rs), never typed in.\n").unwrap();
    out.push_str(&claims_table().rows(&claims).render());
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_claim_row_is_the_line_of_the_current_table() {
        let claims = [
            Claim {
                claim: "RQ1: |PS|, a claim",
                verdict: Verdict::Reproduced,
                evidence: "RQ1.md".into(),
                reason: String::new(),
            },
            Claim {
                claim: "RQ3: another",
                verdict: Verdict::NotTestable,
                evidence: "not run".into(),
                reason: "the quick run".into(),
            },
        ];
        assert_eq!(
            claims_table().rows(&claims).render(),
            "| claim | verdict | evidence | reason (where not reproduced) |\n\
             |---|---|---|---|\n\
             | RQ1: |PS|, a claim | **reproduced** | RQ1.md | - |\n\
             | RQ3: another | **not testable here** | not run | the quick run |\n"
        );
    }
}
