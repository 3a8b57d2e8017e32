//! Attempt vectors that reach p_succ wherever any does, from the closed form: the largest bounds
//! (P grows with every bound, so they reach p_succ if anything does), and greedy vectors that raise,
//! one attempt at a time, the bound with the best gain in ln P per unit of expected cost, kept as P
//! crosses p_succ and levels evenly spaced from there to the largest P. A random population can miss
//! the feasible corner of the space when p_succ binds; these cannot.

use crate::checker::native::{agent_measure, largest_probability};
use crate::closed_form::useful_bounds;
use crate::model::{Attempts, RetryModel, StepKind};

/// The largest bounds, then up to `greedy` greedy vectors from p_succ up (none when the largest
/// bounds miss p_succ), distinct.
pub fn seeds(model: &RetryModel, p_succ: f64, greedy: usize) -> Vec<Attempts> {
    let max = model.max_attempts();
    let top = largest_probability(model);
    let mut seeds = vec![max.clone()];
    if top < p_succ || greedy == 0 {
        return seeds;
    }
    // The bound beyond which a gene's success no longer grows (larger bounds only add cost).
    let useful: Vec<u32> = model
        .genes
        .iter()
        .enumerate()
        .map(|(g, gene)| {
            let p = model
                .agents
                .iter()
                .flat_map(|a| &a.steps)
                .find_map(|s| match s.kind {
                    StepKind::Task { gene: x, probability, .. } if x == g => Some(probability),
                    _ => None,
                })
                .unwrap_or(1.0);
            useful_bounds(p, gene.max_attempts).0
        })
        .collect();
    let owner: Vec<usize> =
        (0..model.genes.len()).map(|g| model.agents.iter().position(|a| a.genes.contains(&g)).unwrap_or(0)).collect();
    let mut bounds: Attempts = vec![1; model.genes.len()];
    let mut measures: Vec<(f64, f64)> =
        model.agents.iter().map(|a| agent_measure(a, &bounds[a.genes.clone()])).collect();
    let ln_p = |m: &[(f64, f64)]| m.iter().map(|(p, _)| p.ln()).sum::<f64>();
    let levels: Vec<f64> = (0..greedy)
        .map(|k| if greedy == 1 { p_succ } else { p_succ + (top - p_succ) * k as f64 / (greedy - 1) as f64 })
        .collect();
    let mut level = 0;
    while level < levels.len() {
        let now = ln_p(&measures);
        if now >= levels[level].ln() {
            if seeds.last() != Some(&bounds) && !seeds.contains(&bounds) {
                seeds.push(bounds.clone());
            }
            level += 1;
            continue;
        }
        // The raise with the best gain in ln P per unit of expected cost added.
        let mut best: Option<(f64, usize, (f64, f64))> = None;
        for g in 0..bounds.len() {
            if bounds[g] >= useful[g] {
                continue;
            }
            let agent = &model.agents[owner[g]];
            bounds[g] += 1;
            let raised = agent_measure(agent, &bounds[agent.genes.clone()]);
            bounds[g] -= 1;
            let (old_p, old_e) = measures[owner[g]];
            let gain = raised.0.ln() - old_p.ln();
            let cost = raised.1 - old_e;
            let ratio = if cost > 0.0 { gain / cost } else { f64::INFINITY };
            if gain > 0.0 && best.is_none_or(|(r, _, _)| ratio > r) {
                best = Some((ratio, g, raised));
            }
        }
        let Some((_, g, raised)) = best else { break };
        bounds[g] += 1;
        measures[owner[g]] = raised;
    }
    seeds
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{AgentModel, Gene, ModelStep};
    use rand::{Rng, SeedableRng};

    /// A model of random agents: tasks (PSuccess 0.5-0.99, cost 1-5, 1-6 attempts) between moves.
    fn random_model(rng: &mut impl Rng) -> RetryModel {
        let (mut genes, mut agents) = (Vec::new(), Vec::new());
        for a in 0..rng.random_range(1..=4) {
            let agent = format!("r{a}");
            let first = genes.len();
            let steps = (0..rng.random_range(1..=6))
                .map(|i| {
                    let kind = if rng.random_bool(0.3) {
                        StepKind::Move { from: format!("l{i}"), to: format!("l{}", i + 1), distance: 1.0 }
                    } else {
                        genes.push(Gene {
                            agent: agent.clone(),
                            task: format!("t{i}"),
                            max_attempts: rng.random_range(1..=6),
                        });
                        let (probability, cost) = (rng.random_range(0.5..0.99), rng.random_range(1.0..5.0));
                        StepKind::Task { task: format!("t{i}"), probability, cost, gene: genes.len() - 1 }
                    };
                    ModelStep { label: format!("{agent}_{i}"), action: i, kind }
                })
                .collect();
            agents.push(AgentModel { agent, steps, genes: first..genes.len() });
        }
        RetryModel { mission: "m".into(), agents, genes, symbols: Default::default(), worst_case: None }
    }

    fn probability(model: &RetryModel, bounds: &[u32]) -> f64 {
        model.agents.iter().map(|a| agent_measure(a, &bounds[a.genes.clone()]).0).product()
    }

    #[test]
    fn every_seed_reaches_p_succ_wherever_the_largest_bounds_do_and_only_they_where_not() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        for case in 0..200 {
            let model = random_model(&mut rng);
            let top = largest_probability(&model);
            assert_eq!(top, probability(&model, &model.max_attempts()));
            let p_succ = top * rng.random_range(0.5..=1.0);
            let seeds = seeds(&model, p_succ, 4);
            assert_eq!(seeds[0], model.max_attempts(), "case {case}");
            for s in &seeds {
                model.check_attempts(s).unwrap();
                assert!(probability(&model, s) >= p_succ, "case {case}: {s:?} below {p_succ}");
            }
            let mut unique = seeds.clone();
            unique.sort();
            unique.dedup();
            assert_eq!(unique.len(), seeds.len(), "case {case}");
            assert_eq!(super::seeds(&model, top * 1.01 + 1e-9, 4), vec![model.max_attempts()], "case {case}");
        }
    }
}
