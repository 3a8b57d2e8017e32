use super::*;
use crate::checker::native::agent_measure;
use crate::plan::tests::{example3, vineyard};

/// The authors' published front for the Example 3 plan: (P, E) rounded to 3 decimals, and the bounds
/// in the order worker2: t1l4 t3l4 t1l7 t3l7 t3l9 t1l6b t1l6a, r1: t2l5 t2l8a t2l8b.
const REFERENCE: [(f64, f64, [u32; 10]); 6] = [
    (1.0, 38.178, [2, 2, 5, 2, 5, 3, 4, 7, 7, 3]),
    (0.97, 37.741, [2, 1, 4, 1, 1, 5, 3, 2, 3, 2]),
    (0.99, 37.949, [5, 1, 5, 2, 5, 3, 4, 7, 4, 8]),
    (0.98, 37.811, [2, 1, 4, 1, 5, 3, 4, 7, 7, 3]),
    (1.0, 38.178, [2, 2, 5, 2, 5, 1, 1, 7, 4, 8]),
    (1.0, 38.178, [4, 2, 5, 2, 5, 3, 4, 7, 4, 8]),
];

fn evaluate(model: &RetryModel, attempts: &[u32]) -> (f64, f64) {
    model.agents.iter().fold((1.0, 0.0), |(p, e), a| {
        let (q, c) = agent_measure(a, &attempts[a.genes.clone()]);
        (p * q, e + c)
    })
}

#[test]
fn genes_follow_the_published_set_order() {
    let model = RetryModel::new(&vineyard(), &example3()).unwrap();
    let names: Vec<String> = (0..model.genes.len()).map(|g| model.gene_name(g)).collect();
    assert_eq!(
        names.join(" "),
        "worker2_maxRetry_t1l4 worker2_maxRetry_t3l4 worker2_maxRetry_t1l7 worker2_maxRetry_t3l7 worker2_maxRetry_t3l9 \
         worker2_maxRetry_t1l6b worker2_maxRetry_t1l6a r1_maxRetry_t2l5 r1_maxRetry_t2l8a r1_maxRetry_t2l8b"
    );
    assert_eq!(model.max_attempts(), vec![5, 5, 5, 5, 5, 5, 5, 10, 10, 10]);
    assert_eq!(model.space_size(), 5u128.pow(7) * 1000);
}

#[test]
fn the_published_front_is_reproduced_on_the_published_plan() {
    let model = RetryModel::new(&vineyard(), &example3()).unwrap();
    for (p, e, attempts) in REFERENCE {
        let (ours_p, ours_e) = evaluate(&model, &attempts);
        assert_near!(ours_p, p, 0.0005 + 1e-12, "{attempts:?}: P {ours_p} vs {p}");
        assert_near!(ours_e, e, 0.0005 + 1e-12, "{attempts:?}: E {ours_e} vs {e}");
    }
}

#[test]
fn closed_form_of_the_whole_mission() {
    // Independent of the backward pass: every task succeeds w.p. q_i = 1-(1-p_i)^n_i; the agent pays
    // for action i only if all its earlier tasks succeeded.
    let model = RetryModel::new(&vineyard(), &example3()).unwrap();
    let attempts = [2, 2, 5, 2, 5, 3, 4, 7, 7, 3];
    let mut p_total = 1.0;
    let mut e_total = 0.0;
    for a in &model.agents {
        let mut reach = 1.0;
        for s in &a.steps {
            match &s.kind {
                StepKind::Move { distance, .. } => e_total += reach * distance,
                StepKind::Task { probability, cost, gene, .. } => {
                    let n = attempts[*gene] as i32;
                    let f = 1.0 - probability;
                    let expected_attempts: f64 = (0..n).map(|k| f.powi(k)).sum();
                    e_total += reach * cost * (expected_attempts + f.powi(n));
                    reach *= 1.0 - f.powi(n);
                }
            }
        }
        p_total *= reach;
    }
    let (p, e) = evaluate(&model, &attempts);
    assert_near!(p, p_total, 1e-12);
    assert_near!(e, e_total, 1e-12);
}

#[test]
fn every_action_gets_its_own_label() {
    let model = RetryModel::new(&vineyard(), &example3()).unwrap();
    let mut labels: Vec<&str> = model.agents.iter().flat_map(|a| a.steps.iter().map(|s| s.label.as_str())).collect();
    let n = labels.len();
    labels.sort();
    labels.dedup();
    assert_eq!(labels.len(), n);
    assert_eq!(n, 18);
}

#[test]
fn evochecker_model_and_properties_snapshots() {
    let model = RetryModel::new(&vineyard(), &example3()).unwrap();
    insta::assert_snapshot!("vineyard_model_pm", prism::evochecker_model(&model).unwrap());
    insta::assert_snapshot!("vineyard_model_props", prism::evochecker_properties(0.95).unwrap());
}

#[test]
fn the_storm_instantiation_differs_only_in_the_bounds() {
    let model = RetryModel::new(&vineyard(), &example3()).unwrap();
    let evo = prism::evochecker_model(&model).unwrap();
    let storm = prism::render(&model, &prism::all_agents(&model), prism::Dialect::Prism, None).unwrap();
    let strip = |s: &str| -> Vec<String> {
        s.lines()
            .filter(|l| !l.starts_with("evolve") && !l.starts_with("const int") && !l.starts_with("// "))
            .map(String::from)
            .collect()
    };
    assert_eq!(strip(&evo), strip(&storm));
    assert!(storm.contains("const int worker2_maxRetry_t1l4;"));
    assert!(evo.contains("evolve int worker2_maxRetry_t1l4 [1..5];"));
    let fixed = prism::render(&model, &[1], prism::Dialect::Prism, Some(&model.max_attempts())).unwrap();
    assert!(fixed.contains("const int r1_maxRetry_t2l5 = 10;") && !fixed.contains("worker2"));
}

#[test]
fn the_monolithic_vineyard_model_at_maximum_bounds_has_the_papers_state_count() {
    // Storm builds 1,825,976 states and 4,706,646 transitions for the product (the paper's RQ3 table
    // reports the same states for 10 tasks and 4 agents); the analytic count must agree.
    let model = RetryModel::new(&vineyard(), &example3()).unwrap();
    let max = model.max_attempts();
    let sizes: Vec<_> =
        model.agents.iter().map(|a| crate::checker::native::agent_size(a, &max[a.genes.clone()])).collect();
    assert_eq!(crate::checker::native::product_size(&sizes), (1_825_976, 4_706_646));
    // Without a command for a stopped agent only the 156 x 1,111 states where both have stopped keep a
    // self-loop: the paper's 3,822,145 transitions.
    assert_eq!((sizes[0].absorbing, sizes[1].absorbing), (156, 1111));
    let deadlock = crate::checker::native::product_size_with(&sizes, prism::Stopped::Deadlock);
    assert_eq!(deadlock, (1_825_976, 3_822_145));
}

#[test]
fn the_deadlock_form_only_drops_the_stopped_agents_commands() {
    let model = RetryModel::new(&vineyard(), &example3()).unwrap();
    let agents = prism::all_agents(&model);
    let ours = prism::render(&model, &agents, prism::Dialect::Prism, None).unwrap();
    let paper = prism::render_with(&model, &agents, prism::Dialect::Prism, None, prism::Stopped::Deadlock).unwrap();
    let commands = |s: &str| -> Vec<String> {
        s.lines().filter(|l| !l.trim_start().starts_with("//")).map(String::from).collect()
    };
    let dropped: Vec<String> = commands(&ours).into_iter().filter(|l| !commands(&paper).contains(l)).collect();
    assert_eq!(dropped, vec!["  [] worker2_c>=worker2_Final -> true;", "  [] r1_c>=r1_Final -> true;"]);
}
