//! The closed forms of one task, the one home of the arithmetic that every stage deciding on P and E
//! shares, so that all round alike: the p_succ pre-check and the risk-aware PDDL (`mission::psucc`),
//! S2's check of a plan, the native checker's backward pass over an agent's chain
//! (`checker::native`), the seeds and the exact front of S4.

/// 1 - (1-p)^m as -expm1(m ln(1-p)): accurate where 1 - p rounds (a tiny p), exactly 1 at p = 1 and
/// once (1-p)^m falls below rounding, and non-decreasing in m. The one form of a task's success, so
/// that every stage that decides on it (the p_succ pre-check, S2's check, S4) rounds alike.
pub fn success(p: f64, m: f64) -> f64 {
    -(m * (-p).ln_1p()).exp_m1()
}

/// Probability of success and expected cost of one task with `n` attempts at most, in O(1) whatever
/// `n`: the attempts and the give-up step sum to sum_{k<=n} (1-p)^k = success(p, n + 1) / p.
pub fn task_measure(p: f64, cost: f64, n: u32) -> (f64, f64) {
    let attempts = if p > 0.0 { success(p, n as f64 + 1.0) / p } else { n as f64 + 1.0 };
    (success(p, n as f64), cost * attempts)
}

/// The bounds of a task worth trying, 1..=useful, where `max` attempts are allowed: from the least n
/// whose success rounds to 1, every larger bound has exactly its (P, E) (both are functions of
/// success(p, n) and success(p, n + 1)), so those `max - useful` vectors are ties; with p = 0 every
/// bound above 1 only adds cost. Returns (useful, the number of bounds tied with it).
pub fn useful_bounds(p: f64, max: u32) -> (u32, u32) {
    if p <= 0.0 {
        return (1, 1);
    }
    if success(p, max as f64) < 1.0 {
        return (max, 1);
    }
    let (mut lo, mut hi) = (0u32, max); // success(lo) < 1 (or lo = 0), success(hi) == 1
    while hi - lo > 1 {
        let mid = lo + (hi - lo) / 2;
        if success(p, mid as f64) < 1.0 { lo = mid } else { hi = mid }
    }
    (hi, max - hi + 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn task_measure_closed_form() {
        let (q, c) = task_measure(0.97, 1.0, 3);
        assert_near!(q, (1.0 - 0.03f64.powi(3)), 1e-15);
        assert_near!(c, (1.0 + 0.03 + 0.0009 + 0.000027), 1e-15);
        assert_eq!(task_measure(1.0, 3.0, 5), (1.0, 3.0));
        // One attempt: pay it, and with probability 1-p the give-up step too.
        let (q, c) = task_measure(0.9, 2.0, 1);
        assert_near!(q, 0.9, 1e-15);
        assert_near!(c, 2.2, 1e-15);
    }

    /// The closed form against the sum it replaces, and O(1) at a bound of 10^9.
    #[test]
    fn task_measure_is_the_geometric_sum_in_constant_time() {
        for &(p, n) in &[(0.5, 1), (0.5, 7), (0.99, 3), (1.0, 5), (0.0, 4), (1e-9, 1000), (0.3, 200)] {
            let f: f64 = 1.0 - p;
            let sum: f64 = (0..=n).map(|k| f.powi(k)).sum();
            let (q, e) = task_measure(p, 2.0, n as u32);
            assert_near!(q, (1.0 - f.powi(n)), 1e-12, "p {p} n {n}: {q}");
            assert_near!(e, 2.0 * sum, 1e-9 * sum, "p {p} n {n}: {e} vs {}", 2.0 * sum);
        }
        let (q, e) = task_measure(0.25, 3.0, 1_000_000_000);
        assert_eq!((q, e), (1.0, 12.0), "saturated at (1, c / p)");
    }

    #[test]
    fn useful_bounds_end_where_success_rounds_to_one() {
        for &(p, max) in &[(0.5, 1_000_000_000u32), (0.99, 20), (0.9, 1_000_000_000), (1e-6, 1_000)] {
            let (useful, ties) = useful_bounds(p, max);
            assert_eq!(useful as u64 + ties as u64, max as u64 + 1);
            let at = |n: u32| task_measure(p, 1.0, n);
            if useful < max {
                assert_eq!(at(useful).0, 1.0);
                assert!(useful == 1 || at(useful - 1).0 < 1.0, "p {p}: the least such bound");
                assert_eq!(at(useful), at(max), "p {p}: every larger bound ties");
                assert_eq!(at(useful), at(useful + 1));
            } else {
                assert!(at(max).0 < 1.0);
            }
        }
        assert_eq!(useful_bounds(1.0, 5), (1, 5), "a certain task needs one attempt");
        assert_eq!(useful_bounds(0.0, 5), (1, 1), "a hopeless one only costs more with more");
        assert_eq!(useful_bounds(0.5, 1_000_000_000).0, 54);
    }
}
