use super::*;
use std::path::Path;

fn mission(name: &str) -> Mission {
    Mission::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("specs/{name}.json"))).unwrap()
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
    let pddl = render_pddl_with(&m1, Some(&Budget::new(&m1))).unwrap();
    insta::assert_snapshot!("m1_psucc_domain", pddl.domain);
    insta::assert_snapshot!("m1_psucc_problem", pddl.problem);
    // One attempt each: risk(r1, t3l4) = -ln 0.97, the goal bounds the risk by -ln 0.95.
    assert!(pddl.problem.contains(&format!("(= (neg_log_best r1 t3l4) {})", number(-(0.97f64.ln())))));
    assert!(pddl.problem.contains(&format!("(<= (risk) {})))", number(-(0.95f64.ln())))));
}
