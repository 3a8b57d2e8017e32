use super::dominance;
use super::exact::{ExactFront, FrontBudget, exhaustive};
use super::front::{hypervolume, igd, non_dominated, quality, reference_cost};
use super::nsga2::{Nsga2Config, first_front, offspring, run, survivors};
use super::*;
use crate::checker::native::NativeChecker;
use crate::model::{AgentModel, Gene, ModelStep, StepKind};
use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The exact front with the reference budget.
fn pareto_front(model: &RetryModel) -> ExactFront {
    super::exact::pareto_front(model, super::exact::REFERENCE_BUDGET, &crate::clock::still()).unwrap()
}

fn solution(attempts: &[u32], p: f64, e: f64) -> Solution {
    Solution { attempts: attempts.to_vec(), probability_of_success: p, expected_cost: e }
}

/// A hand-built step: a move of some distance, or a task (p, cost, max attempts).
#[derive(Debug, Clone)]
enum S {
    Move(f64),
    Task(f64, f64, u32),
}

fn model(agents: &[Vec<S>]) -> RetryModel {
    let mut genes = Vec::new();
    let mut models = Vec::new();
    for (a, steps) in agents.iter().enumerate() {
        let agent = format!("r{a}");
        let first = genes.len();
        let steps = steps
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let kind = match *s {
                    S::Move(distance) => StepKind::Move { from: format!("l{i}"), to: format!("l{}", i + 1), distance },
                    S::Task(probability, cost, max_attempts) => {
                        genes.push(Gene { agent: agent.clone(), task: format!("t{i}"), max_attempts });
                        StepKind::Task { task: format!("t{i}"), probability, cost, gene: genes.len() - 1 }
                    }
                };
                ModelStep { label: format!("{agent}_{i}"), action: i, kind }
            })
            .collect();
        models.push(AgentModel { agent, steps, genes: first..genes.len() });
    }
    RetryModel { mission: "test".into(), agents: models, genes, symbols: Default::default(), worst_case: None }
}

/// Four agents: moves between tasks, certain and unlikely tasks, equal tasks, and a task-free agent.
fn mixed() -> RetryModel {
    model(&[
        vec![S::Move(2.5), S::Task(0.8, 3.0, 3), S::Move(1.0), S::Task(1.0, 2.0, 4), S::Task(0.5, 1.5, 5)],
        vec![S::Task(0.9, 10.0, 4), S::Move(7.25), S::Task(0.3, 0.5, 3), S::Task(0.95, 4.0, 2)],
        vec![S::Move(4.0), S::Move(3.0)],
        vec![S::Task(0.6, 2.0, 3), S::Task(0.6, 2.0, 3), S::Task(0.05, 1.0, 2)],
    ])
}

/// High success probabilities and bounds, whose values round to ties.
fn saturating() -> RetryModel {
    model(&[
        vec![S::Task(0.99, 1.0, 12), S::Move(100.0), S::Task(0.999, 2.0, 8)],
        vec![S::Task(0.9, 3.0, 20), S::Task(1.0, 1.0, 3)],
    ])
}

fn evaluate_all(model: &RetryModel) -> Vec<Solution> {
    let mut checker = NativeChecker;
    let mut evaluator = Evaluator::new(model, &mut checker, Composition::PerAgent);
    exhaustive(&mut evaluator, 1_000_000).unwrap()
}

fn nsga2(model: &RetryModel, p_succ: f64, config: &Nsga2Config) -> (Vec<Solution>, EvaluationStats, Vec<(u64, u64)>) {
    let mut checker = NativeChecker;
    let mut evaluator = Evaluator::new(model, &mut checker, Composition::PerAgent);
    let mut calls = Vec::new();
    let population = run(&mut evaluator, p_succ, config, &[], &mut |done, total| calls.push((done, total))).unwrap();
    (population, evaluator.stats, calls)
}

/// The exhaustive front, grouped by (P, E), equals the exact front point for point, and with `counts`
/// each point's number of vectors.
fn assert_exact_matches_exhaustive(model: &RetryModel, counts: bool) {
    let all = evaluate_all(model);
    assert_eq!(all.len() as u128, model.space_size());
    let mut front = super::front::pareto_sweep(all.clone(), |s| s.value(), (0.0, 0.0));
    front.sort_by(|a, b| compare_solutions(a, b, 0.0));
    let mut groups: Vec<(f64, f64, Vec<Attempts>)> = Vec::new();
    for s in front {
        match groups.last_mut() {
            Some((p, e, vectors)) if *p == s.probability_of_success && *e == s.expected_cost => {
                vectors.push(s.attempts)
            }
            _ => groups.push((s.probability_of_success, s.expected_cost, vec![s.attempts])),
        }
    }
    let ExactFront { solutions, merged } = pareto_front(model);
    let merged_total: u64 = merged.iter().sum();
    assert_eq!(solutions.len(), groups.len(), "front sizes");
    assert_eq!(merged.len(), solutions.len());
    for ((s, &count), (p, e, vectors)) in solutions.iter().zip(&merged).zip(&groups) {
        assert_near!(s.probability_of_success, *p, 1e-12, "{s:?} vs ({p}, {e})");
        assert_near!(s.expected_cost, *e, 1e-12, "{s:?} vs ({p}, {e})");
        assert!(!counts || count == vectors.len() as u64, "{count} vectors at ({p}, {e}), not {}", vectors.len());
        assert!(vectors.contains(&s.attempts), "{:?} does not reach ({p}, {e})", s.attempts);
    }
    // The reported fronts: the exact one made distinct, and the exhaustive set's, point for point.
    let reported = ExactFront { solutions, merged }.distinct();
    let brute = ParetoSet::from_solutions(&all, 0.0).solutions;
    assert_eq!(reported.solutions.len(), brute.len(), "reported sizes");
    for (s, b) in reported.solutions.iter().zip(&brute) {
        assert_eq!(s.value(), b.value());
    }
    assert_eq!(reported.merged.iter().sum::<u64>(), merged_total, "every front vector stands for a reported point");
    assert_distinct(&brute);
}

/// No solution equals or dominates another up to the tolerance.
fn assert_distinct(solutions: &[Solution]) {
    for (i, a) in solutions.iter().enumerate() {
        for b in &solutions[i + 1..] {
            assert!(!dominance::weakly_dominates(a.value(), b.value()), "{a:?} covers {b:?}");
            assert!(!dominance::weakly_dominates(b.value(), a.value()), "{b:?} covers {a:?}");
        }
    }
}

#[test]
fn dominance() {
    let a = solution(&[1], 0.9, 5.0);
    assert!(a.dominates(&solution(&[2], 0.8, 5.0)));
    assert!(a.dominates(&solution(&[2], 0.9, 6.0)));
    assert!(a.dominates(&solution(&[2], 0.5, 9.0)));
    assert!(!a.dominates(&solution(&[2], 0.9, 5.0)), "equal values");
    assert!(!a.dominates(&solution(&[2], 0.95, 6.0)), "a trade-off");
    assert!(!a.dominates(&solution(&[2], 0.8, 4.0)), "a trade-off");
    assert!(!solution(&[2], 0.8, 5.0).dominates(&a));
}

#[test]
fn constrained_dominance() {
    let p_succ = 0.8;
    let feasible = solution(&[1], 0.85, 100.0);
    let infeasible = solution(&[2], 0.7, 1.0);
    assert!(feasible.constrained_dominates(&infeasible, p_succ), "feasible beats infeasible whatever the cost");
    assert!(!infeasible.constrained_dominates(&feasible, p_succ));
    let closer = solution(&[3], 0.75, 50.0);
    assert!(closer.constrained_dominates(&infeasible, p_succ), "the smaller violation wins");
    assert!(!infeasible.constrained_dominates(&closer, p_succ));
    assert!(!infeasible.constrained_dominates(&solution(&[4], 0.7, 9.0), p_succ), "equal violations");
    assert!(
        solution(&[5], 0.8, 10.0).constrained_dominates(&solution(&[6], 0.8, 11.0), p_succ),
        "P = p_succ is feasible"
    );
    assert!(!feasible.constrained_dominates(&solution(&[7], 0.9, 120.0), p_succ), "a feasible trade-off");
}

#[test]
fn first_front_keeps_every_member_on_it_repeats_included() {
    // EvoChecker's Set: the final population's rank-0 members, one row each.
    let p_succ = 0.8;
    let population = vec![
        solution(&[2, 1], 0.9, 5.0),
        solution(&[2, 1], 0.9, 5.0),         // the same vector again: a second row
        solution(&[1, 2], 0.9, 5.0 + 1e-12), // the same point within the tolerance
        solution(&[3, 3], 0.95, 7.0),        // a trade-off
        solution(&[3, 1], 0.9, 6.0),         // dominated
        solution(&[1, 1], 0.7, 1.0),         // infeasible: beaten by any feasible member
    ];
    let front: Vec<&[u32]> = first_front(&population, p_succ).iter().map(|s| s.attempts.as_slice()).collect();
    assert_eq!(front, vec![&[2, 1][..], &[2, 1], &[1, 2], &[3, 3]]);
    // With nothing feasible, the members of least violation.
    let infeasible = vec![solution(&[1], 0.5, 1.0), solution(&[2], 0.6, 9.0), solution(&[3], 0.6, 2.0)];
    let front: Vec<&[u32]> = first_front(&infeasible, p_succ).iter().map(|s| s.attempts.as_slice()).collect();
    assert_eq!(front, vec![&[2][..], &[3]]);
    assert!(first_front(&[], p_succ).is_empty());
}

/// Solutions over few values and vectors, so that ties and repeated vectors are common.
fn solutions_strategy() -> impl Strategy<Value = Vec<Solution>> {
    prop::collection::vec((prop::collection::vec(1u32..=3, 2), 0u8..=5, 0u8..=5), 0..40)
        .prop_map(|xs| xs.into_iter().map(|(a, p, e)| solution(&a, p as f64 / 5.0, e as f64)).collect())
}

proptest! {
    #[test]
    fn non_dominated_matches_brute_force(solutions in solutions_strategy()) {
        // Values k/5 and integers lie far apart beyond the tolerance: one solution per non-dominated
        // value, the least attempt vector of its first occurrences.
        let mut distinct: Vec<&Solution> = Vec::new();
        for s in &solutions {
            if !distinct.iter().any(|d| d.attempts == s.attempts) {
                distinct.push(s);
            }
        }
        let mut expected: Vec<Solution> = Vec::new();
        for s in distinct.iter().filter(|s| !distinct.iter().any(|o| o.dominates(s))) {
            match expected.iter_mut().find(|x| x.value() == s.value()) {
                Some(x) if s.attempts < x.attempts => *x = (*s).clone(),
                Some(_) => {}
                None => expected.push((*s).clone()),
            }
        }
        let mut got = non_dominated(&solutions);
        let by_vector = |a: &Solution, b: &Solution| a.attempts.cmp(&b.attempts);
        expected.sort_by(by_vector);
        got.sort_by(by_vector);
        prop_assert_eq!(got, expected);
    }

    #[test]
    fn pareto_set_is_sorted_and_distinct(solutions in solutions_strategy(), p_succ in 0.0..1.0f64) {
        let set = ParetoSet::from_solutions(&solutions, p_succ);
        let mut sorted = set.solutions.clone();
        sort_solutions(&mut sorted, p_succ);
        prop_assert_eq!(&sorted, &set.solutions);
        for (i, s) in set.solutions.iter().enumerate() {
            prop_assert!(set.solutions[i + 1..].iter().all(|o| o.attempts != s.attempts));
        }
    }
}

#[test]
fn non_dominated_merges_ties_and_zero_signs() {
    let front = non_dominated(&[
        solution(&[2], 0.5, -0.0),
        solution(&[1], 0.5, 0.0),
        solution(&[1], 0.9, 9.0),
        solution(&[3], 0.4, 0.0),
    ]);
    assert_eq!(front, vec![solution(&[1], 0.5, 0.0)], "the least vector of a tie; the first occurrence of a vector");
}

/// The vineyard's solutions 3 and 4 (one product in two orders): the cheaper one stays, and a
/// chain of points each within the tolerance of the next keeps points that are trade-offs beyond it.
#[test]
fn non_dominated_within_the_tolerance() {
    let front = non_dominated(&[
        solution(&[3], 0.999898990099354, 34.1615),
        solution(&[4], 0.999898990099344, 34.1605),
        solution(&[5], 0.9, 30.0),
    ]);
    assert_eq!(front.iter().map(|s| s.attempts[0]).collect::<Vec<_>>(), vec![4, 5]);
    let chain: Vec<Solution> =
        (0..10).map(|k| solution(&[k], 0.5 + k as f64 * 0.6e-12, 1.0 + k as f64 * 0.6e-9)).collect();
    let kept = non_dominated(&chain);
    assert_eq!(kept.iter().map(|s| s.attempts[0]).collect::<Vec<_>>(), vec![9, 7, 5, 3, 1]);
    assert_distinct(&kept);
}

#[test]
fn hypervolume_of_hand_computed_fronts() {
    assert_eq!(hypervolume(&[], 0.5, 10.0), 0.0);
    assert_near!(hypervolume(&[(0.9, 2.0)], 0.5, 10.0), 0.4 * 8.0, 1e-12);
    // Two rectangles, 0.4 x 5 and 0.2 x 8, overlapping in 0.2 x 5.
    let two = [(0.9, 5.0), (0.7, 2.0)];
    assert_near!(hypervolume(&two, 0.5, 10.0), 2.6, 1e-12);
    // Points outside the reference box, on its edges, or dominated add nothing.
    let more = [(0.9, 5.0), (0.4, 1.0), (0.95, 12.0), (0.7, 2.0), (0.6, 3.0), (0.5, 0.0), (1.0, 10.0)];
    assert_near!(hypervolume(&more, 0.5, 10.0), 2.6, 1e-12);
}

#[test]
fn igd_of_hand_computed_fronts() {
    let reference = [(1.0, 10.0), (0.5, 0.0), (0.8, 4.0)];
    assert_eq!(igd(&reference, &reference), 0.0);
    // Ranges 1 (P) and 1 (E): distances 0 and sqrt 2.
    assert_near!(igd(&[(1.0, 0.0)], &[(1.0, 0.0), (0.0, 1.0)]), 2f64.sqrt() / 2.0, 1e-12);
    // A zero range (one reference point) divides by 1.
    assert_near!(igd(&[(0.5, 3.0)], &[(0.5, 7.0)]), 4.0, 1e-12);
    assert_eq!(igd(&[], &reference), f64::INFINITY);
    assert_eq!(igd(&reference, &[]), 0.0);
}

#[test]
fn reference_cost_and_quality() {
    let front = [(0.9, 5.0), (0.95, 7.0), (0.5, 20.0)];
    assert_eq!(reference_cost(&front, 0.8), 8.0);
    assert_eq!(reference_cost(&front, 0.99), 1.0);
    let exact = [solution(&[1], 0.95, 7.0), solution(&[2], 0.9, 5.0), solution(&[3], 0.5, 1.0)];
    let same = quality(&exact, Some((&exact[..], 0.0)), 0.8);
    assert_eq!((same.hypervolume_ratio, same.igd), (Some(1.0), Some(0.0)));
    let worse = quality(&exact[..1], Some((&exact[..], 0.0)), 0.8);
    // Reference cost 8: 0.15 x 1 against 0.05 x 1 + 0.1 x 3.
    assert_near!(worse.hypervolume, 0.15, 1e-12);
    assert_near!(worse.reference_hypervolume.unwrap(), 0.35, 1e-12);
    assert_near!(worse.hypervolume_ratio.unwrap(), 0.15 / 0.35, 1e-12);
    let alone = quality(&exact, None, 0.8);
    assert_eq!((alone.reference_hypervolume, alone.hypervolume_ratio, alone.igd), (None, None, None));
    assert_eq!(quality(&exact, Some((&exact[..], 0.0)), 0.99).hypervolume_ratio, None, "nothing feasible");
}

#[test]
fn nsga2_is_deterministic() {
    let model = mixed();
    for seed in [1, 7] {
        let config = Nsga2Config { seed, ..Nsga2Config::default() };
        assert_eq!(nsga2(&model, 0.3, &config).0, nsga2(&model, 0.3, &config).0);
    }
}

#[test]
fn nsga2_respects_the_budget() {
    let model = mixed();
    let (population, stats, calls) = nsga2(&model, 0.3, &Nsga2Config { population: 30, evaluations: 100, seed: 3 });
    assert_eq!(stats.evaluations, 100);
    assert_eq!(calls, vec![(30, 100), (60, 100), (90, 100), (100, 100)]);
    assert_eq!(population.len(), 30);
    // A budget below the population size evaluates only the initial vectors it allows.
    let (population, stats, calls) = nsga2(&model, 0.3, &Nsga2Config { population: 30, evaluations: 7, seed: 3 });
    assert_eq!((population.len(), stats.evaluations, calls), (7, 7, vec![(7, 7)]));
    let (population, stats, _) = nsga2(&model, 0.3, &Nsga2Config { population: 30, evaluations: 0, seed: 3 });
    assert_eq!((population.len(), stats.evaluations), (0, 0));
}

#[test]
fn nsga2_edge_cases() {
    let model = mixed();
    let (population, stats, _) = nsga2(&model, 0.3, &Nsga2Config { population: 1, evaluations: 20, seed: 5 });
    assert_eq!((population.len(), stats.evaluations), (1, 20));
    let mut checker = NativeChecker;
    let mut evaluator = Evaluator::new(&model, &mut checker, Composition::PerAgent);
    let zero = Nsga2Config { population: 0, ..Nsga2Config::default() };
    assert!(matches!(run(&mut evaluator, 0.3, &zero, &[], &mut |_, _| ()), Err(Error::Setting { .. })));
    // No tasks: the one (empty) vector, evaluated once.
    let taskless = model_without_tasks();
    let (population, stats, calls) = nsga2(&taskless, 0.3, &Nsga2Config::default());
    assert_eq!(population, vec![solution(&[], 1.0, 5.0)]);
    assert_eq!((stats.evaluations, calls), (1, vec![(1, 1)]));
}

fn model_without_tasks() -> RetryModel {
    model(&[vec![S::Move(2.0), S::Move(3.0)], vec![]])
}

#[test]
fn survivors_rank_feasible_first() {
    let candidates = vec![
        solution(&[1], 0.5, 1.0),
        solution(&[2], 0.9, 9.0),
        solution(&[3], 0.85, 4.0),
        solution(&[4], 0.8, 5.0),
        solution(&[5], 0.6, 0.5),
    ];
    let kept = survivors(candidates, 3, 0.8);
    let vectors: Vec<u32> = kept.iter().map(|m| m.solution.attempts[0]).collect();
    // Feasible front {2, 3}, then feasible {4}; the infeasible ones rank below.
    assert_eq!(vectors, vec![2, 3, 4]);
    assert_eq!(kept.iter().map(|m| m.rank).collect::<Vec<_>>(), vec![0, 0, 1]);
}

fn maxes_and_population() -> impl Strategy<Value = (Vec<u32>, Vec<Solution>)> {
    prop::collection::vec(1u32..=6, 1..8).prop_flat_map(|maxes| {
        let vector = maxes.iter().map(|&m| 1..=m).collect::<Vec<_>>();
        let population = prop::collection::vec((vector, 0.0..=1.0f64, 0.0..100.0f64), 1..12)
            .prop_map(|xs| xs.into_iter().map(|(a, p, e)| solution(&a, p, e)).collect::<Vec<_>>());
        (Just(maxes), population)
    })
}

proptest! {
    #[test]
    fn variation_keeps_genes_in_range((maxes, population) in maxes_and_population(), seed: u64, count in 0usize..40) {
        let members = survivors(population, 8, 0.5);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let children = offspring(&mut rng, &members, &maxes, count);
        prop_assert_eq!(children.len(), count);
        for child in &children {
            prop_assert_eq!(child.len(), maxes.len());
            prop_assert!(child.iter().zip(&maxes).all(|(&x, &max)| (1..=max).contains(&x)), "{:?} outside {:?}", child, maxes);
        }
    }
}

#[test]
fn exact_equals_exhaustive_on_hand_built_models() {
    assert_exact_matches_exhaustive(&mixed(), true);
    assert_exact_matches_exhaustive(&saturating(), true);
    assert_exact_matches_exhaustive(&model_without_tasks(), true);
    assert_exact_matches_exhaustive(
        &model(&[vec![S::Task(1.0, 2.0, 3)], vec![S::Task(1.0, 1.0, 2), S::Move(1.0)]]),
        true,
    );
    // Found by the random test: values strictly dominated in an agent's front that tie once the agents
    // are composed, so without slack the counts fall short.
    assert_exact_matches_exhaustive(
        &model(&[vec![S::Task(0.01, 0.1, 2)], vec![S::Task(0.5, 0.1, 12), S::Task(0.99, 0.1, 9)]]),
        true,
    );
}

/// A task that cannot succeed makes every P of its agent 0, so values that differed only in P tie
/// after it: the points still match, but not every such tie is counted (see ExactFront::merged).
#[test]
fn exact_points_with_a_hopeless_task() {
    let hopeless = model(&[
        vec![S::Task(0.5, 1.0, 3), S::Task(0.0, 2.0, 2), S::Task(0.7, 1.0, 2)],
        vec![S::Task(0.9, 1.0, 3), S::Move(1.0)],
    ]);
    assert_exact_matches_exhaustive(&hopeless, false);
}

/// Small random models: up to three agents of up to four steps, at most `SPACE` vectors.
fn model_strategy() -> impl Strategy<Value = RetryModel> {
    // Plans assign only tasks with P >= min_assignment_probability > 0; high P and bounds round to ties.
    let p = prop_oneof![Just(1.0), Just(0.5), Just(0.99), Just(0.999999), 0.01..1.0f64];
    let step = prop_oneof![
        (0.0..20.0f64).prop_map(S::Move),
        (p, 0.1..10.0f64, 1u32..=14).prop_map(|(p, c, n)| S::Task(p, c, n))
    ];
    prop::collection::vec(prop::collection::vec(step, 0..=4), 1..=3).prop_map(|agents| {
        let mut model = model(&agents);
        // Halve the largest bound until the space is small enough to enumerate.
        while model.space_size() > SPACE {
            let largest = model.genes.iter_mut().max_by_key(|g| g.max_attempts).unwrap();
            largest.max_attempts /= 2;
        }
        model
    })
}

const SPACE: u128 = 5000;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]
    #[test]
    fn exact_equals_exhaustive_on_random_models(model in model_strategy()) {
        assert_exact_matches_exhaustive(&model, true);
    }
}

#[test]
fn exact_witnesses_evaluate_to_their_points() {
    let model = mixed();
    let front = pareto_front(&model);
    let mut checker = NativeChecker;
    let mut evaluator = Evaluator::new(&model, &mut checker, Composition::PerAgent);
    let vectors: Vec<Attempts> = front.solutions.iter().map(|s| s.attempts.clone()).collect();
    assert_eq!(evaluator.evaluate(&vectors).unwrap(), front.solutions, "bit-identical values");
}

#[test]
fn exact_front_weakly_dominates_nsga2() {
    for model in [mixed(), saturating()] {
        let exact = pareto_front(&model).solutions;
        for seed in 1..=5 {
            let (population, _, _) = nsga2(&model, 0.5, &Nsga2Config { seed, ..Nsga2Config::default() });
            for s in &population {
                assert!(exact.iter().any(|x| dominance::weakly_dominates(x.value(), s.value())), "seed {seed}: {s:?}");
            }
        }
    }
}

#[test]
fn exhaustive_enumerates_each_vector_once_within_the_limit() {
    let model = mixed();
    let all = evaluate_all(&model);
    assert_eq!(all.len() as u128, model.space_size());
    assert!(all.windows(2).all(|w| w[0].attempts < w[1].attempts), "distinct, in lexicographic order");
    let mut checker = NativeChecker;
    let mut evaluator = Evaluator::new(&model, &mut checker, Composition::PerAgent);
    assert!(matches!(exhaustive(&mut evaluator, model.space_size() - 1), Err(Error::Setting { .. })));
    assert_eq!(evaluator.stats.evaluations, 0);
}

/// Agents of up to three steps with bounds up to 3, high and certain probabilities among them.
fn agents_strategy() -> impl Strategy<Value = Vec<Vec<S>>> {
    let p = prop_oneof![Just(1.0), Just(0.5), Just(0.99), Just(0.999999), 0.01..1.0f64];
    let step = prop_oneof![
        (0.0..20.0f64).prop_map(S::Move),
        (p, 0.1..10.0f64, 1u32..=3).prop_map(|(p, c, n)| S::Task(p, c, n))
    ];
    prop::collection::vec(prop::collection::vec(step, 0..=3), 1..=3)
}

/// The reported set of every attempt vector of the agents, as values.
fn reported_values(agents: &[Vec<S>]) -> Vec<(f64, f64)> {
    let front = ParetoSet::from_solutions(&evaluate_all(&model(agents)), 0.0).solutions;
    assert_distinct(&front);
    front.iter().map(Solution::value).collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    /// The Evaluator multiplies per-agent P in the model's agent order: another order rounds
    /// differently but reports the same points, up to the tolerance.
    #[test]
    fn the_order_of_the_agents_never_changes_the_reported_set(agents in agents_strategy()) {
        let forward = reported_values(&agents);
        let backward = reported_values(&agents.iter().rev().cloned().collect::<Vec<_>>());
        prop_assert_eq!(forward.len(), backward.len(), "{:?} vs {:?}", forward, backward);
        for (a, b) in forward.iter().zip(&backward) {
            prop_assert!(dominance::equal(*a, *b), "{:?} vs {:?}", a, b);
        }
    }

    /// Noise below the tolerance on well-separated values changes nothing but the values.
    #[test]
    fn noise_below_the_tolerance_is_merged(solutions in solutions_strategy(), noise in prop::collection::vec(-1e-13..1e-13f64, 40)) {
        let noisy: Vec<Solution> = solutions
            .iter()
            .zip(&noise)
            .map(|(s, d)| solution(&s.attempts, s.probability_of_success * (1.0 + d), s.expected_cost + d))
            .collect();
        let (clean, noisy) = (non_dominated(&solutions), non_dominated(&noisy));
        assert_distinct(&noisy);
        prop_assert_eq!(clean.len(), noisy.len());
        for (a, b) in clean.iter().zip(&noisy) {
            prop_assert!(dominance::equal(a.value(), b.value()), "{:?} vs {:?}", a, b);
        }
    }
}

#[test]
fn the_budget_gives_up_instead_of_running_away() {
    let big = model(&[vec![S::Task(0.3, 1.0, 2000), S::Task(0.4, 2.0, 2000)], vec![S::Task(1e-7, 1.0, 1_000_000_000)]]);
    let tight = FrontBudget { points: 1000, time: std::time::Duration::from_secs(60) };
    let e = super::exact::pareto_front(&big, tight, &crate::clock::still()).unwrap_err();
    assert!(e.points > 1000 && e.to_string().starts_with("points budget 1000 exceeded"), "{e}");
    let no_time = FrontBudget { points: 1_000_000, time: std::time::Duration::ZERO };
    let clock = crate::testing::ticking(std::time::Duration::from_millis(1));
    assert!(super::exact::pareto_front(&big, no_time, &clock).unwrap_err().to_string().starts_with("time budget 0 s"));
}

/// A bound of 10^9 on a likely task is clamped where its success rounds to 1, and the tail counted.
#[test]
fn huge_bounds_are_clamped_exactly() {
    let huge = model(&[vec![S::Task(0.9, 1.0, 1_000_000_000), S::Move(2.0)], vec![S::Task(0.5, 3.0, 4)]]);
    let front = pareto_front(&huge);
    let (useful, ties) = crate::closed_form::useful_bounds(0.9, 1_000_000_000);
    let small = model(&[vec![S::Task(0.9, 1.0, useful), S::Move(2.0)], vec![S::Task(0.5, 3.0, 4)]]);
    let reference = pareto_front(&small);
    assert_eq!(front.solutions, reference.solutions);
    // Point for point: a point at the useful bound stands for `ties` vectors of the huge model.
    let mut at_useful = 0;
    for ((s, &count), &small_count) in front.solutions.iter().zip(&front.merged).zip(&reference.merged) {
        let expected = if s.attempts[0] == useful { small_count * ties as u64 } else { small_count };
        assert_eq!(count, expected, "{s:?}");
        at_useful += usize::from(s.attempts[0] == useful);
    }
    assert!(at_useful > 0, "no point at the useful bound: the clamp is untested");
}

/// Witnesses are rebuilt from links at the end: where each front point has one vector, the rebuilt
/// vector is the brute-force one, across agents, moves and tasks of every agent.
#[test]
fn rebuilt_witnesses_are_the_brute_force_vectors() {
    let distinct = model(&[
        vec![S::Task(0.7, 3.0, 4), S::Move(1.5), S::Task(0.55, 1.25, 3)],
        vec![S::Move(2.0)],
        vec![S::Task(0.83, 2.5, 3), S::Task(0.61, 0.75, 4), S::Move(0.5), S::Task(0.92, 4.0, 2)],
    ]);
    let all = evaluate_all(&distinct);
    let front = pareto_front(&distinct);
    assert!(front.solutions.len() > 10, "a front worth checking: {}", front.solutions.len());
    for (s, &count) in front.solutions.iter().zip(&front.merged) {
        let brute: Vec<&Attempts> = all.iter().filter(|b| b.value() == s.value()).map(|b| &b.attempts).collect();
        assert_eq!((count, brute), (1, vec![&s.attempts]), "{s:?}");
    }
}

/// An agent of 100,000 tasks: its witness is a chain of that many choices, rebuilt to the vector that
/// the evaluator agrees with.
#[test]
fn a_long_agent_keeps_its_witness() {
    let tasks: Vec<S> = (0..100_000).map(|i| S::Task(0.999, 1.0, if i == 0 { 2 } else { 1 })).collect();
    let long = model(&[tasks]);
    let front = pareto_front(&long);
    assert_eq!(front.solutions.len(), 2, "the first task at 2 or at 1, the others at 1");
    let mut checker = NativeChecker;
    let mut evaluator = Evaluator::new(&long, &mut checker, Composition::PerAgent);
    let vectors: Vec<Attempts> = front.solutions.iter().map(|s| s.attempts.clone()).collect();
    assert_eq!(evaluator.evaluate(&vectors).unwrap(), front.solutions, "bit-identical values");
    for (v, first) in vectors.iter().zip([2, 1]) {
        assert!(v.len() == 100_000 && v[0] == first && v[1..].iter().all(|&n| n == 1), "{:?}", &v[..3]);
    }
}

/// The clock is read between a few thousand candidates, so a front that would grow for long stops
/// soon after its time: 0.5 s of slack, where a check per step overran by seconds.
#[test]
fn the_time_budget_stops_soon_after_its_time() {
    let tasks: Vec<S> =
        (0..3000).map(|i| S::Task(0.5 + 0.49 * ((i * 7919) % 1000) as f64 / 1000.0, 1.0 + (i % 7) as f64, 6)).collect();
    let budget = FrontBudget { points: usize::MAX, time: std::time::Duration::from_millis(200) };
    // One millisecond a look: the budget stops the product at its first look past 0.2 s.
    let clock = crate::testing::ticking(std::time::Duration::from_millis(1));
    let e = super::exact::pareto_front(&model(&[tasks]), budget, &clock).unwrap_err();
    assert!(e.to_string().starts_with("time budget 0.2 s exceeded"), "{e}");
    assert!(e.seconds > 0.2 && e.seconds <= 0.202, "{e}");
}

/// A long agent whose front keeps thousands of points: its entries make far more choices than the
/// 2^16 that trigger a compaction, most of them dropped with their entries, and every witness rebuilt
/// after the renumbering still evaluates to its point.
#[test]
fn compacted_choices_still_rebuild_their_vectors() {
    let tasks: Vec<S> =
        (0..60).map(|i| S::Task(0.5 + 0.49 * ((i * 7919) % 1000) as f64 / 1000.0, 1.0 + (i % 7) as f64, 3)).collect();
    let long = model(&[tasks]);
    let front = pareto_front(&long);
    assert!(front.solutions.len() > 10_000, "{} points", front.solutions.len());
    let mut checker = NativeChecker;
    let mut evaluator = Evaluator::new(&long, &mut checker, Composition::PerAgent);
    let vectors: Vec<Attempts> = front.solutions.iter().map(|s| s.attempts.clone()).collect();
    assert_eq!(evaluator.evaluate(&vectors).unwrap(), front.solutions, "bit-identical values");
}

#[test]
fn an_epsilon_front_covers_every_feasible_point_of_the_exact_front_within_its_epsilon() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut thinned = 0;
    for case in 0..60 {
        use rand::Rng;
        let agents: Vec<Vec<S>> = (0..rng.random_range(1..=4))
            .map(|_| {
                (0..rng.random_range(1..=5))
                    .map(|_| {
                        if rng.random_bool(0.2) {
                            S::Move(rng.random_range(0.0..3.0))
                        } else {
                            S::Task(rng.random_range(0.3..0.99), rng.random_range(0.5..5.0), rng.random_range(1..=6))
                        }
                    })
                    .collect()
            })
            .collect();
        let m = model(&agents);
        let exact = pareto_front(&m).solutions;
        let top = exact.iter().map(|s| s.probability_of_success).fold(0.0, f64::max);
        let p_succ = top * rng.random_range(0.3..1.0);
        let epsilon = [0.05, 0.01, 1e-3][case % 3];
        let front =
            super::exact::epsilon_front(&m, super::exact::REFERENCE_BUDGET, epsilon, p_succ, &crate::clock::still())
                .unwrap();
        assert!(front.solutions.len() <= exact.len(), "case {case}");
        thinned += usize::from(front.solutions.len() < exact.iter().filter(|s| s.feasible(p_succ)).count());
        // Every reported point is an attempt vector with its exact values.
        let mut checker = NativeChecker;
        let mut evaluator = Evaluator::new(&m, &mut checker, Composition::PerAgent);
        let values =
            evaluator.evaluate(&front.solutions.iter().map(|s| s.attempts.clone()).collect::<Vec<_>>()).unwrap();
        assert_eq!(values, front.solutions, "case {case}");
        let p_factor = 1.0 - (1.0 + epsilon).ln();
        for x in exact.iter().filter(|s| s.feasible(p_succ)) {
            let covered = front.solutions.iter().any(|y| {
                y.probability_of_success >= x.probability_of_success * p_factor
                    && y.expected_cost <= x.expected_cost * (1.0 + epsilon) + 1e-12
            });
            assert!(covered, "case {case}: {x:?} is not covered by {:?}", front.solutions);
        }
    }
    assert!(thinned > 10, "the thinning dropped points in {thinned} cases only");
}

#[test]
fn a_count_that_does_not_fit_says_so_and_reads_back() {
    for (count, json) in [(Count(12), "12"), (Count(u64::MAX), "\"more than 18446744073709551614\"")] {
        assert_eq!(serde_json::to_string(&count).unwrap(), json);
        assert_eq!(serde_json::from_str::<Count>(json).unwrap(), count);
    }
    assert_eq!(Count(u64::MAX).to_string(), "more than 18446744073709551614");
    assert!(serde_json::from_str::<Count>("18446744073709551615").is_err(), "a saturated number is refused");
}
