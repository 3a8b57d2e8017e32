use super::*;
use crate::model::{Gene, ModelStep};

/// An agent with the given steps: `Some((p, cost, max))` is a task, `None` a move of distance 1.
fn agent(name: &str, steps: &[Option<(f64, f64, u32)>], first_gene: usize) -> (AgentModel, Vec<Gene>) {
    let mut genes = Vec::new();
    let steps = steps
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let kind = match s {
                None => StepKind::Move { from: format!("l{i}"), to: format!("l{}", i + 1), distance: 1.0 },
                Some((p, c, max)) => {
                    genes.push(Gene { agent: name.into(), task: format!("t{i}"), max_attempts: *max });
                    StepKind::Task {
                        task: format!("t{i}"),
                        probability: *p,
                        cost: *c,
                        gene: first_gene + genes.len() - 1,
                    }
                }
            };
            ModelStep { label: format!("{name}_{i}"), action: i, kind }
        })
        .collect();
    (AgentModel { agent: name.into(), steps, genes: first_gene..first_gene + genes.len() }, genes)
}

/// P and E of an explicit chain by value iteration to convergence in topological order (the chain is
/// acyclic apart from absorbing self-loops, so processing states by decreasing counter is exact).
fn solve(chain: &ExplicitChain) -> (f64, f64) {
    let n = chain.states.len();
    let (mut p, mut e) = (vec![0.0; n], vec![0.0; n]);
    let mut order: Vec<usize> = (0..n).collect();
    // Later counters first; within a task, more failures first.
    order.sort_by_key(|&i| {
        (std::cmp::Reverse(chain.states[i].0), std::cmp::Reverse(chain.states[i].1.iter().sum::<u32>()))
    });
    for &s in &order {
        let (c, _) = &chain.states[s];
        if *c == chain.final_counter {
            p[s] = 1.0;
            continue;
        }
        if *c > chain.final_counter {
            continue;
        }
        let (mut ps, mut es) = (0.0, 0.0);
        for &(from, to, prob, cost) in &chain.transitions {
            if from == s {
                ps += prob * p[to];
                es += prob * (cost + e[to]);
            }
        }
        p[s] = ps;
        e[s] = es;
    }
    (p[0], e[0])
}

#[test]
fn backward_pass_matches_the_explicit_chain() {
    let (a, _) = agent("w", &[None, Some((0.99, 5.0, 5)), Some((1.0, 3.0, 5)), None, Some((0.97, 1.0, 10)), None], 0);
    for bounds in [[1, 1, 1], [2, 1, 3], [5, 5, 10], [3, 2, 7]] {
        let chain = ExplicitChain::build(&a, &bounds);
        let (p, e) = solve(&chain);
        let (p2, e2) = agent_measure(&a, &bounds);
        assert_near!(p, p2, 1e-12, "{bounds:?}: {p} {e} vs {p2} {e2}");
        assert_near!(e, e2, 1e-12, "{bounds:?}: {p} {e} vs {p2} {e2}");
        let size = agent_size(&a, &bounds);
        assert_eq!(
            (size.states as usize, size.transitions as usize),
            (chain.states.len(), chain.transitions.len()),
            "{bounds:?}"
        );
    }
}

#[test]
fn the_papers_m1_model_has_14_states_and_17_transitions() {
    // M1: the robot moves l1-l4, does t3l4, l4-l7, t3l7, l7-l8, l8-l9, t3l9; one attempt each.
    let t = Some((0.97, 1.0, 1));
    let (a, _) = agent("r1", &[None, t, None, t, None, None, t], 0);
    let size = agent_size(&a, &[1, 1, 1]);
    assert_eq!((size.states, size.transitions), (14, 17));
}

#[test]
fn product_size_matches_an_explicit_product() {
    let (a, mut genes) = agent("a", &[None, Some((0.9, 1.0, 3)), None], 0);
    let (b, more) = agent("b", &[Some((0.8, 2.0, 2)), Some((1.0, 1.0, 2)), None], 1);
    genes.extend(more);
    let chains = [ExplicitChain::build(&a, &[2]), ExplicitChain::build(&b, &[2, 1])];
    // Product: a state per pair; successors of each live component (others fixed), plus one merged
    // self-loop when any component is absorbing.
    let terminal = |c: &ExplicitChain, s: usize| c.states[s].0 >= c.final_counter;
    let mut transitions = 0u128;
    for i in 0..chains[0].states.len() {
        for j in 0..chains[1].states.len() {
            let mut targets = std::collections::BTreeSet::new();
            for &(f, t, _, _) in &chains[0].transitions {
                if f == i {
                    targets.insert((t, j));
                }
            }
            for &(f, t, _, _) in &chains[1].transitions {
                if f == j {
                    targets.insert((i, t));
                }
            }
            if !terminal(&chains[0], i) && !terminal(&chains[1], j) {
                assert!(!targets.contains(&(i, j)));
            }
            transitions += targets.len() as u128;
        }
    }
    let sizes = [agent_size(&a, &[2]), agent_size(&b, &[2, 1])];
    let states = (chains[0].states.len() * chains[1].states.len()) as u128;
    assert_eq!(product_size(&sizes), (states, transitions));
}

#[test]
fn mission_scope_composes_agents() {
    let (a, mut genes) = agent("a", &[None, Some((0.9, 1.0, 3))], 0);
    let (b, more) = agent("b", &[Some((0.8, 2.0, 2)), None], 1);
    genes.extend(more);
    let model = RetryModel {
        mission: "m".into(),
        agents: vec![a.clone(), b.clone()],
        genes,
        symbols: Default::default(),
        worst_case: None,
    };
    let mut checker = NativeChecker;
    let q = |scope, attempts: Vec<u32>| Query { scope, attempts };
    let m = checker
        .check(&model, &[q(Scope::Mission, vec![2, 1]), q(Scope::Agent(0), vec![2]), q(Scope::Agent(1), vec![1])])
        .unwrap();
    assert_eq!(m[0].probability, m[1].probability * m[2].probability);
    assert_eq!(m[0].expected_cost, m[1].expected_cost + m[2].expected_cost);
    assert_near!(m[0].probability, 0.99 * 0.8, 1e-15);
    assert_eq!(m[0].states, m[1].states * m[2].states);
}

#[test]
fn sizes_saturate_at_huge_bounds() {
    let (a, _) = agent("r", &[Some((0.5, 1.0, u32::MAX)), Some((0.5, 1.0, u32::MAX)), Some((0.5, 1.0, u32::MAX))], 0);
    let size = agent_size(&a, &[u32::MAX; 3]);
    assert_eq!(size.states, u64::MAX);
    assert_eq!(product_size(&[size, size, size]).0, u128::MAX);
}
