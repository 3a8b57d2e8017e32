use super::*;

fn mission(name: &str) -> Mission {
    crate::testing::spec(name)
}

#[test]
fn m2_domain_and_problem_snapshots() {
    let pddl = render_pddl(&mission("m2")).unwrap();
    insta::assert_snapshot!("m2_domain", pddl.domain);
    insta::assert_snapshot!("m2_problem", pddl.problem);
}

#[test]
fn occupancy_counts_agents_sharing_the_start() {
    let pddl = render_pddl(&mission("vineyard")).unwrap();
    assert!(pddl.problem.contains("(= (agents_at l1) 4)"));
    assert!(pddl.problem.contains("(= (agents_at l2) 0) (empty l2)"));
    assert!(!pddl.problem.contains("(empty l1)"));
    // Paths are symmetric, with their distance both ways.
    assert!(pddl.problem.contains("(path l1 l2) (path l2 l1) (= (distance l1 l2) 1) (= (distance l2 l1) 1)"));
    // Agents that cannot do a task get PSuccess 0, so gamma excludes them.
    assert!(pddl.problem.contains("(= (p_success r1 t1l4) 0)"));
    assert!(pddl.problem.contains("(= (p_success worker1 t3l9) 0.99)"));
    assert!(pddl.domain.contains("(>= (p_success ?a ?t) 0.5)"));
}

#[test]
fn m1_budgeted_domain_and_problem_snapshots() {
    let m1 = mission("m1");
    let pddl = render_pddl_with(&m1, Some(&RiskBudget::new(&m1))).unwrap();
    insta::assert_snapshot!("m1_psucc_domain", pddl.domain);
    insta::assert_snapshot!("m1_psucc_problem", pddl.problem);
    // One attempt each: risk(r1, t3l4) = -ln 0.97, the goal bounds the risk by -ln 0.95.
    assert!(pddl.problem.contains(&format!("(= (neg_log_best r1 t3l4) {})", number(-(0.97f64.ln())))));
    assert!(pddl.problem.contains(&format!("(<= (risk) {})))", number(-(0.95f64.ln())))));
}

#[test]
fn m2_classical_domain_and_problem_snapshots() {
    let pddl = classical::render_classical(&mission("m2"), None).unwrap();
    insta::assert_snapshot!("m2_classical_domain", pddl.domain);
    insta::assert_snapshot!("m2_classical_problem", pddl.problem);
}

#[test]
fn classical_units_of_risk_round_each_task_down_or_up() {
    use classical::{Rounding, Units};
    let m1 = mission("m1");
    let budget = RiskBudget::new(&m1);
    // r1 does t3l4 at PSuccess 0.97, one attempt: -ln 0.97 of the budget -ln 0.95, in 64 units.
    let scaled = -(0.97f64.ln()) / budget.bound * 64.0;
    for (rounding, units) in [(Rounding::Down, scaled.floor()), (Rounding::Up, scaled.ceil())] {
        let pddl = classical::render_classical(&m1, Some(Units { units: 64, rounding })).unwrap();
        let step = format!("(risk_step r1 t3l4 risk_0 risk_{units})");
        assert!(pddl.problem.contains(&step), "{rounding:?}: no {step}");
        // No step past the budget: the last one ends at the last level.
        assert!(pddl.problem.contains(&format!("(risk_step r1 t3l4 risk_{} risk_64)", 64 - units as u32)));
        assert!(!pddl.problem.contains(&format!("(risk_step r1 t3l4 risk_{} ", 65 - units as u32)));
        assert!(pddl.problem.contains("(risk_at risk_0)") && pddl.domain.contains("(:action do_risky_task"));
    }
}

#[test]
fn distances_become_integer_costs_or_a_clear_refusal() {
    let spec = |distance: &str| {
        let text = crate::testing::read("specs/m2.json");
        Mission::parse("m2", &text.replacen("\"distance\": 1", &format!("\"distance\": {distance}"), 1)).unwrap()
    };
    let (scale, costs) = classical::integer_costs(&spec("1.25")).unwrap();
    assert_eq!((scale, costs[0], costs[1]), (100, 125, 100));
    let pddl = classical::render_classical(&spec("1.25"), None).unwrap();
    assert!(pddl.problem.contains("(= (distance l1 l2) 125) (= (distance l2 l1) 125)"), "{}", pddl.problem);
    assert!(pddl.problem.contains("; paths are bidirectional; a move costs the path's distance times 100"));
    let third = classical::integer_costs(&spec("0.3333333333333333")).unwrap_err().to_string();
    assert!(
        third.starts_with("planner: the path \"l1\"-\"l2\" has distance 0.3333333333333333, more than 6 decimals"),
        "{third}"
    );
    let huge = classical::integer_costs(&spec("2000000")).unwrap_err().to_string();
    assert!(huge.contains("which times 1 exceeds 1000000"), "{huge}");
}
