//! NSGA-II (Deb et al. 2002) over integer genes, gene i in 1..=max_attempts, under constrained
//! domination for P >= p_succ.
//!
//! Variation: uniform crossover (with probability 0.9 per pair of parents, each gene swapped between
//! the two children with probability 1/2), so children only take values their parents have; then
//! uniform mutation (each gene, with probability 1/genes, redrawn uniformly among its *other* values),
//! which always moves a mutated gene, however small its range. Both keep every gene in range.

use super::{Evaluator, Solution};
use crate::error::{Error, Result};
use crate::model::Attempts;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::cmp::Ordering;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Nsga2Config {
    /// Individuals kept per generation (and children made per generation).
    pub population: usize,
    /// Attempt vectors evaluated in all, the initial population included.
    pub evaluations: usize,
    pub seed: u64,
}

impl Default for Nsga2Config {
    /// The paper's settings.
    fn default() -> Self {
        Nsga2Config { population: 30, evaluations: 150, seed: 1 }
    }
}

const CROSSOVER_PROBABILITY: f64 = 0.9;

/// A survivor with its non-domination rank (0 is the best front) and crowding distance.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Member {
    pub(super) solution: Solution,
    pub(super) rank: usize,
    pub(super) crowding: f64,
}

/// Runs NSGA-II and returns its final population. Each generation's children go to the evaluator in
/// one batch (so a checker can run them in parallel); `progress(done, total)` follows every batch.
/// A plan without tasks has one attempt vector, the empty one, which is evaluated once. Where no member
/// of the random initial population reaches p_succ, `seeds` join it (the paper's search has none).
pub fn run(
    evaluator: &mut Evaluator,
    p_succ: f64,
    config: &Nsga2Config,
    seeds: &[Attempts],
    progress: &mut dyn FnMut(u64, u64),
) -> Result<Vec<Solution>> {
    if config.population == 0 {
        return Err(Error::setting(crate::error::Setting::Population, Some("0"), "must be at least 1"));
    }
    let maxes: Vec<u32> = evaluator.model().genes.iter().map(|g| g.max_attempts).collect();
    let budget = if maxes.is_empty() { config.evaluations.min(1) } else { config.evaluations };
    let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
    let initial: Vec<Attempts> = (0..config.population.min(budget))
        .map(|_| maxes.iter().map(|&max| rng.random_range(1..=max)).collect())
        .collect();
    let mut done = initial.len();
    let mut evaluated = evaluator.evaluate(&initial)?;
    if !initial.is_empty() && !evaluated.iter().any(|s| s.feasible(p_succ)) {
        evaluated.extend(evaluator.evaluate(seeds)?);
        done += seeds.len();
    }
    progress(done.min(budget) as u64, budget as u64);
    let mut population = survivors(evaluated, config.population, p_succ);
    while done < budget {
        let children = offspring(&mut rng, &population, &maxes, config.population.min(budget - done));
        done += children.len();
        let evaluated = evaluator.evaluate(&children)?;
        progress(done as u64, budget as u64);
        let mut candidates: Vec<Solution> = population.into_iter().map(|m| m.solution).collect();
        candidates.extend(evaluated);
        population = survivors(candidates, config.population, p_succ);
    }
    Ok(population.into_iter().map(|m| m.solution).collect())
}

/// `count` children of `population` (which must not be empty): tournament selection of two parents,
/// crossover, mutation.
pub(super) fn offspring(rng: &mut impl Rng, population: &[Member], maxes: &[u32], count: usize) -> Vec<Attempts> {
    let mut children = Vec::with_capacity(count + 1);
    while children.len() < count {
        let mut a = tournament(rng, population).solution.attempts.clone();
        let mut b = tournament(rng, population).solution.attempts.clone();
        if rng.random_bool(CROSSOVER_PROBABILITY) {
            for (x, y) in a.iter_mut().zip(b.iter_mut()) {
                if rng.random_bool(0.5) {
                    std::mem::swap(x, y);
                }
            }
        }
        mutate(rng, &mut a, maxes);
        mutate(rng, &mut b, maxes);
        children.push(a);
        children.push(b);
    }
    children.truncate(count);
    children
}

/// Binary tournament (with replacement): the lower rank wins, then the larger crowding distance,
/// then a coin.
fn tournament<'a>(rng: &mut impl Rng, population: &'a [Member]) -> &'a Member {
    let a = &population[rng.random_range(0..population.len())];
    let b = &population[rng.random_range(0..population.len())];
    match a.rank.cmp(&b.rank).then(b.crowding.total_cmp(&a.crowding)) {
        Ordering::Less => a,
        Ordering::Greater => b,
        Ordering::Equal if rng.random_bool(0.5) => a,
        Ordering::Equal => b,
    }
}

fn mutate(rng: &mut impl Rng, genes: &mut [u32], maxes: &[u32]) {
    let rate = 1.0 / genes.len() as f64;
    for (x, &max) in genes.iter_mut().zip(maxes) {
        if max > 1 && rng.random_bool(rate) {
            // A uniform draw from the max - 1 values other than x.
            let v = rng.random_range(1..max);
            *x = if v >= *x { v + 1 } else { v };
        }
    }
}

/// The best `size` candidates: whole fronts of the constrained non-dominated sort in rank order, the
/// last one cut by decreasing crowding distance.
pub(super) fn survivors(candidates: Vec<Solution>, size: usize, p_succ: f64) -> Vec<Member> {
    let mut chosen: Vec<(usize, usize, f64)> = Vec::with_capacity(size);
    for (rank, front) in fronts(&candidates, p_succ).iter().enumerate() {
        if chosen.len() >= size {
            break;
        }
        let crowding = crowding_distances(&candidates, front);
        let mut order: Vec<usize> = (0..front.len()).collect();
        // Stable, so equal distances keep the front's deterministic order.
        order.sort_by(|&a, &b| crowding[b].total_cmp(&crowding[a]));
        order.truncate(size - chosen.len());
        chosen.extend(order.into_iter().map(|k| (front[k], rank, crowding[k])));
    }
    let mut slots: Vec<Option<Solution>> = candidates.into_iter().map(Some).collect();
    chosen
        .into_iter()
        .filter_map(|(i, rank, crowding)| slots[i].take().map(|solution| Member { solution, rank, crowding }))
        .collect()
}

/// The members of a population that no other member dominates under constrained domination: what
/// EvoChecker writes as its Pareto Set (the rank-0 front of its final population, one row per member,
/// so a vector held by two members is written twice). The paper's |PS|, its "different verified plans",
/// counts the distinct vectors among them.
pub fn first_front(population: &[Solution], p_succ: f64) -> Vec<&Solution> {
    fronts(population, p_succ).first().map_or_else(Vec::new, |f| f.iter().map(|&i| &population[i]).collect())
}

/// Fast non-dominated sort under constrained domination: indices of the candidates, front by front.
fn fronts(candidates: &[Solution], p_succ: f64) -> Vec<Vec<usize>> {
    let n = candidates.len();
    let mut beaten_by = vec![0usize; n];
    let mut beats: Vec<Vec<usize>> = vec![Vec::new(); n];
    for i in 0..n {
        for j in i + 1..n {
            if candidates[i].constrained_dominates(&candidates[j], p_succ) {
                beats[i].push(j);
                beaten_by[j] += 1;
            } else if candidates[j].constrained_dominates(&candidates[i], p_succ) {
                beats[j].push(i);
                beaten_by[i] += 1;
            }
        }
    }
    let mut fronts = Vec::new();
    let mut current: Vec<usize> = (0..n).filter(|&i| beaten_by[i] == 0).collect();
    while !current.is_empty() {
        let mut next = Vec::new();
        for &i in &current {
            for &j in &beats[i] {
                beaten_by[j] -= 1;
                if beaten_by[j] == 0 {
                    next.push(j);
                }
            }
        }
        fronts.push(current);
        current = next;
    }
    fronts
}

/// Crowding distance of each member of a front (indexed like `front`): the boundary points of each
/// objective are infinitely far, the others sum their neighbours' gaps relative to the objective's range.
fn crowding_distances(candidates: &[Solution], front: &[usize]) -> Vec<f64> {
    let mut distance = vec![0.0; front.len()];
    let objectives: [fn(&Solution) -> f64; 2] = [|s| s.probability_of_success, |s| s.expected_cost];
    for objective in objectives {
        let value = |k: usize| objective(&candidates[front[k]]);
        let mut order: Vec<usize> = (0..front.len()).collect();
        order.sort_by(|&a, &b| value(a).total_cmp(&value(b)));
        let (Some(&lo), Some(&hi)) = (order.first(), order.last()) else { return distance };
        distance[lo] = f64::INFINITY;
        distance[hi] = f64::INFINITY;
        let range = value(hi) - value(lo);
        if range > 0.0 {
            for w in order.windows(3) {
                distance[w[1]] += (value(w[2]) - value(w[0])) / range;
            }
        }
    }
    distance
}
