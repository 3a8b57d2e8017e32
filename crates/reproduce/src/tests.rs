use super::claims::{Facts, Rq1Fact, Rq2Fact, render};
use super::common::{geo_sd, mean_sd_text, median, median_text, seconds};
use super::provenance::Provenance;
use std::collections::BTreeMap;

#[test]
fn a_spread_of_one_value_says_n_instead_of_zero() {
    assert_eq!(mean_sd_text(&[2.5], 2), "2.50 (n = 1)");
    assert_eq!(mean_sd_text(&[1.0, 3.0], 2), "2.00 (1.41)");
    assert_eq!(mean_sd_text(&[], 2), "-");
    assert_eq!(median_text(&[4.0], seconds), "4.00 (n = 1)");
    assert_eq!(median(&[1.0, 9.0, 3.0, 4.0]), 3.5);
    // exp(SD of ln 1, ln e^2) = exp(sqrt(2)).
    assert!((geo_sd(&[1.0, std::f64::consts::E.powi(2)]) - 2f64.sqrt().exp()).abs() < 1e-12);
}

fn stamp(build_tree: &str, run_tree: Option<&str>) -> Provenance {
    Provenance {
        command: "orchestrate reproduce".into(),
        quick: false,
        commit: "0123456789abcdef".into(),
        build_tree: build_tree.into(),
        run_tree: run_tree.map(str::to_string),
        machine: "m".into(),
        date: "d".into(),
        versions: BTreeMap::from([("storm".to_string(), "2.0.0".to_string())]),
        image: None,
    }
}

#[test]
fn results_are_exact_only_from_a_clean_build_of_the_commit_in_a_clean_checkout() {
    assert!(stamp("clean", None).exact());
    assert!(stamp("clean", Some("0123456789abcdef, clean")).exact());
    assert!(!stamp("2 uncommitted files", None).exact());
    // A clean binary run in a checkout that moved on, or one with an untracked file, is not exact.
    assert!(!stamp("clean", Some("fedcba9876543210, clean")).exact());
    assert!(!stamp("clean", Some("0123456789abcdef, 1 files differ: notes.txt")).exact());
    assert!(stamp("clean", None).line().contains("`0123456789ab` from a clean tree"));
    assert!(stamp("clean", Some("0123456789abcdef, 1 files differ: notes.txt")).line().contains("notes.txt"));
}

#[test]
fn a_stamped_figure_keeps_the_chart_and_grows_by_the_stamp_line() {
    let chart = "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"480\" height=\"300\"><rect/></svg>";
    let svg = stamp("clean", None).into_svg(chart);
    assert!(svg.starts_with("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"480\" height=\"330\""));
    assert!(svg.contains(chart));
    assert!(svg.contains("<text x=\"8\" y=\"318\""));
    assert!(svg.contains("orchestrate reproduce at commit 0123456789ab"));
}

fn rq1(model: &'static str, hybrid: f64, mdp: Option<f64>, ps: f64, paper_ps: f64) -> Rq1Fact {
    Rq1Fact {
        model,
        hybrid_seconds: hybrid,
        mdp_seconds: mdp,
        hv_ratio: mdp.map(|_| 1.0),
        dominated: mdp.map(|_| true),
        plans: 3,
        feasible: true,
        sizes_match: Some(true),
        ps: Some(ps),
        paper_ps,
    }
}

fn verdict<'a>(claims: &'a str, claim: &str) -> &'a str {
    let line = claims.lines().find(|l| l.contains(claim)).unwrap_or_else(|| panic!("no claim {claim:?} in {claims}"));
    line.split("**").nth(1).expect("a verdict in bold")
}

#[test]
fn verdicts_follow_the_measured_values() {
    let mut facts = Facts {
        rq1: vec![rq1("M1", 0.6, Some(0.2), 1.0, 1.0), rq1("M4", 3.0, None, 28.0, 39.93)],
        m4_full_mdp: Some("out of memory after 300 s".into()),
        rq2: Some(Rq2Fact {
            decisions: vec![("N/A".into(), "N/A (a retry)".into()), ("A1".into(), "A1 (Plan B)".into())],
            incremental_ms: vec![0.2],
            replan_ms: vec![300.0],
        }),
        ..Facts::default()
    };
    let claims = render(&facts, false);
    assert_eq!(verdict(&claims, "generates verified plans for every model"), "reproduced");
    // Slower than the full MDP where it solves, faster where it cannot: partly.
    assert_eq!(verdict(&claims, "takes less time than the full MDP"), "partly reproduced");
    assert_eq!(verdict(&claims, "fails on M4"), "reproduced");
    assert_eq!(verdict(&claims, "|PS|"), "partly reproduced");
    assert_eq!(verdict(&claims, "scenario's decisions"), "reproduced");
    assert_eq!(verdict(&claims, "saves time"), "reproduced");
    facts.rq1[1].plans = 0;
    assert_eq!(verdict(&render(&facts, false), "generates verified plans for every model"), "partly reproduced");
    facts.m4_full_mdp = Some("solved after 30 s".into());
    facts.rq2.as_mut().unwrap().decisions[1].0 = "A2".into();
    let claims = render(&facts, false);
    assert_eq!(verdict(&claims, "fails on M4"), "not reproduced");
    assert_eq!(verdict(&claims, "scenario's decisions"), "partly reproduced");
    facts.m4_full_mdp = None;
    assert_eq!(verdict(&render(&facts, true), "fails on M4"), "not testable here");
}

#[test]
fn growth_with_tasks_is_judged_on_the_paper_grid_and_censored_medians() {
    use super::claims::Rq3Fact;
    let row = |tasks, states, enhsp: Option<f64>| Rq3Fact {
        tasks,
        agents: 4,
        states,
        enhsp_solved: (10, 10),
        enhsp_censored_median: enhsp,
        default_planner: 0.01,
        exact_front: 0.1,
    };
    let mut facts = Facts {
        rq3: vec![row(10, 1e7, Some(12.2)), row(11, 3e7, Some(40.7)), row(12, 9e7, Some(72.6))],
        rq3_agents: vec![(2, 0.9), (4, 3.9), (6, 13.9)],
        ..Facts::default()
    };
    assert_eq!(verdict(&render(&facts, false), "grow with tasks"), "reproduced");
    // A row whose median falls, or a row where the paper's planner never ran, is only partly so.
    facts.rq3[1].states = 5e6;
    assert_eq!(verdict(&render(&facts, false), "grow with tasks"), "partly reproduced");
    facts.rq3[1].states = 3e7;
    facts.rq3[2].enhsp_censored_median = None;
    assert_eq!(verdict(&render(&facts, false), "grow with tasks"), "partly reproduced");
    // Rows beyond the grid do not enter the paper's claim but are the evidence of ours.
    facts.rq3[2].enhsp_censored_median = Some(72.6);
    facts.rq3.push(Rq3Fact { agents: 6, ..row(30, 1e13, None) });
    let claims = render(&facts, false);
    assert_eq!(verdict(&claims, "grow with tasks"), "reproduced");
    assert!(claims.contains("30 x 6: planner 0.010 s, exact front 0.100 s"), "{claims}");
    // The paper claims nothing there: ours is shown, not "reproduced".
    assert_eq!(verdict(&claims, "Beyond the paper"), "shown (ours, not a claim of the paper)");
    facts.rq3.pop();
    assert_eq!(verdict(&render(&facts, true), "Beyond the paper"), "not testable here");
}
