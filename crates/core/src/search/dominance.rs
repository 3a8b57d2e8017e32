//! The one place where two (P, E) values are compared: every front, search and report decides
//! dominance and distinctness here, with an explicit tolerance.
//!
//! Values computed along different paths (the same product of per-agent values in another order,
//! Storm against the native checker) differ by rounding, about 1e-16 relative per operation. A
//! difference within the tolerance is noise, not a trade-off: two solutions whose P agree within
//! [`P_TOLERANCE`] and whose E agree within [`E_TOLERANCE`] are the same point.

/// P values (probabilities, in [0, 1]) within this of each other, absolutely, are equal.
pub const P_TOLERANCE: f64 = 1e-12;

/// E values within this of each other, relative to the larger one (absolute below 1), are equal:
/// costs scale with the mission, and so does their rounding.
pub const E_TOLERANCE: f64 = 1e-9;

/// A (P, E) value: P maximised, E minimised.
pub type Value = (f64, f64);

fn e_tolerance(e: f64, f: f64) -> f64 {
    E_TOLERANCE * e.abs().max(f.abs()).max(1.0)
}

/// `p` is a higher probability than `q` beyond the tolerance.
pub fn higher_p(p: f64, q: f64) -> bool {
    p > q + P_TOLERANCE
}

/// `e` is a lower cost than `f` beyond the tolerance.
pub fn lower_e(e: f64, f: f64) -> bool {
    e < f - e_tolerance(e, f)
}

/// `a` is at least as good as `b` in both objectives up to the tolerance (equal values included).
pub fn weakly_dominates(a: Value, b: Value) -> bool {
    !higher_p(b.0, a.0) && !lower_e(b.1, a.1)
}

/// `a` and `b` are the same point up to the tolerance.
pub fn equal(a: Value, b: Value) -> bool {
    weakly_dominates(a, b) && weakly_dominates(b, a)
}

/// `a` weakly dominates `b` and is better beyond the tolerance in one objective.
pub fn dominates(a: Value, b: Value) -> bool {
    weakly_dominates(a, b) && !weakly_dominates(b, a)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn differences_within_the_tolerance_are_noise() {
        // The vineyard's solutions 3 and 4: one product in two orders, and 0.001 apart in cost.
        let (three, four) = ((0.999898990099354, 34.1615), (0.999898990099344, 34.1605));
        assert!(dominates(four, three) && !dominates(three, four));
        assert!(equal((0.5, 10.0), (0.5 + 0.9e-12, 10.0 + 0.9e-8)), "E relative above 1");
        assert!(!equal((0.5, 10.0), (0.5, 10.0 + 1.1e-8)));
        assert!(!equal((0.5, 0.0), (0.5 + 1.1e-12, 0.0)));
        assert!(equal((0.5, 0.0), (0.5, 0.9e-9)) && !equal((0.5, 0.0), (0.5, 1.1e-9)), "E absolute below 1");
        assert!(weakly_dominates((0.5, 1.0), (0.5, 1.0)) && !dominates((0.5, 1.0), (0.5, 1.0)));
        assert!(!dominates((0.9, 2.0), (0.8, 1.0)) && !dominates((0.8, 1.0), (0.9, 2.0)), "a trade-off");
    }
}
