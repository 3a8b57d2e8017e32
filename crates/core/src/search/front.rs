//! Pareto fronts for (max P, min E): the non-dominated filter every search's solutions go through
//! (exact on the floating-point values, then made distinct up to the tolerance of [`dominance`]), and
//! the quality indicators (hypervolume, IGD) that compare a searched front with the exact one.
//! Values must not be NaN (checkers never answer NaN).

use super::Solution;
use super::dominance::{self, Value};
use serde::{Deserialize, Serialize};
use std::cmp::Ordering;

/// Orders floats as `<` and `==` do: -0.0 == 0.0.
fn cmp(a: f64, b: f64) -> Ordering {
    (a + 0.0).total_cmp(&(b + 0.0))
}

/// Keeps the items that no other item dominates by more than `slack` (relative in P, absolute in E):
/// an item goes when another dominates it with a P above P (1 + slack.0) or an E below E - slack.1.
/// Zero slack keeps exactly the non-dominated items. Ordered by decreasing P then increasing E; the
/// sort is stable, so items with equal (P, E) all stay or all go, adjacent and in input order. O(n log n).
pub(super) fn pareto_sweep<T>(mut items: Vec<T>, value: impl Fn(&T) -> (f64, f64), slack: (f64, f64)) -> Vec<T> {
    items.sort_by(|a, b| {
        let ((p, e), (q, f)) = (value(a), value(b));
        cmp(q, p).then(cmp(e, f))
    });
    let values: Vec<(f64, f64)> = items.iter().map(&value).collect();
    // Every earlier item has a P at least this one's. `least_e` is their least E; `least_far_e` that
    // of the prefix items[..far] whose P is above P (1 + slack.0), a prefix that only grows.
    let (mut least_e, mut least_far_e, mut far) = (f64::INFINITY, f64::INFINITY, 0);
    let keep: Vec<bool> = values
        .iter()
        .map(|&(p, e)| {
            while far < values.len() && values[far].0 > p * (1.0 + slack.0) {
                least_far_e = least_far_e.min(values[far].1);
                far += 1;
            }
            let kept = least_far_e > e && least_e >= e - slack.1;
            least_e = least_e.min(e);
            kept
        })
        .collect();
    items.into_iter().zip(keep).filter_map(|(x, kept)| kept.then_some(x)).collect()
}

/// The reported front of some solutions: one per attempt vector, exactly non-dominated, then made
/// [`distinct`] (of exact ties, the least attempt vector stays). Ordered by decreasing P and E.
pub fn non_dominated(solutions: &[Solution]) -> Vec<Solution> {
    let mut vectors: Vec<&Solution> = solutions.iter().collect();
    vectors.sort_by(|a, b| a.attempts.cmp(&b.attempts));
    vectors.dedup_by(|later, earlier| later.attempts == earlier.attempts);
    let front = pareto_sweep(vectors, |s| s.value(), (0.0, 0.0));
    distinct(front, |s| s.value(), |_, _| ()).into_iter().cloned().collect()
}

/// The points of an exactly non-dominated front, ordered by decreasing P (as `pareto_sweep` leaves
/// it), that no other point equals or dominates up to the tolerance of [`dominance`]: a point goes
/// into the last one kept when that one weakly dominates it within the tolerance, and replaces it
/// when as likely within the tolerance and cheaper beyond it; `absorb(keeper, gone)` sees both. The
/// points kept are pairwise trade-offs beyond the tolerance in both objectives, so one pass suffices
/// (a replacement is a trade-off with the point before the one it replaced). O(n).
pub(super) fn distinct<T>(front: Vec<T>, value: impl Fn(&T) -> Value, mut absorb: impl FnMut(&mut T, T)) -> Vec<T> {
    let mut kept: Vec<T> = Vec::with_capacity(front.len());
    for mut y in front {
        let last = kept.last().map(|x| (value(x), value(&y)));
        match last {
            Some((x, v)) if dominance::weakly_dominates(x, v) => absorb(kept.last_mut().expect("a last point"), y),
            Some((x, v)) if dominance::weakly_dominates(v, x) => {
                absorb(&mut y, kept.pop().expect("a last point"));
                kept.push(y);
            }
            _ => kept.push(y),
        }
    }
    kept
}

/// The area of the (P, E) region that the points with P >= p_ref and E <= e_ref dominate, bounded by
/// the reference point (p_ref, e_ref).
pub fn hypervolume(points: &[(f64, f64)], p_ref: f64, e_ref: f64) -> f64 {
    let mut inside: Vec<(f64, f64)> = points.iter().copied().filter(|&(p, e)| p >= p_ref && e <= e_ref).collect();
    inside.sort_by(|a, b| cmp(b.0, a.0));
    // Slabs between consecutive P values; each is covered from the least E at or above it to e_ref.
    let mut area = 0.0;
    let mut least_e = e_ref;
    for (i, &(p, e)) in inside.iter().enumerate() {
        least_e = least_e.min(e);
        let below = inside.get(i + 1).map_or(p_ref, |next| next.0);
        area += (p - below) * (e_ref - least_e);
    }
    area
}

/// Inverted generational distance: the mean, over the reference points, of the distance to the nearest
/// front point, each objective divided by the reference front's range (1 where that range is zero).
/// 0 for an empty reference, infinite for an empty front.
pub fn igd(front: &[(f64, f64)], reference: &[(f64, f64)]) -> f64 {
    if reference.is_empty() {
        return 0.0;
    }
    let range = |objective: fn(&(f64, f64)) -> f64| {
        let (lo, hi) = reference
            .iter()
            .map(objective)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| (lo.min(x), hi.max(x)));
        if hi > lo { hi - lo } else { 1.0 }
    };
    let (p_range, e_range) = (range(|x| x.0), range(|x| x.1));
    // Nearest neighbours by a sweep over the front sorted on the first objective: from the insertion
    // point, walk outwards until the gap in P alone exceeds the best distance (fronts reach 10^5 points).
    let mut sorted: Vec<(f64, f64)> = front.iter().map(|f| (f.0 / p_range, f.1 / e_range)).collect();
    sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
    let nearest = |r: &(f64, f64)| {
        let (x, y) = (r.0 / p_range, r.1 / e_range);
        let start = sorted.partition_point(|f| f.0 < x);
        let mut best = f64::INFINITY;
        for f in sorted[start..].iter() {
            if f.0 - x > best {
                break;
            }
            best = best.min((f.0 - x).hypot(f.1 - y));
        }
        for f in sorted[..start].iter().rev() {
            if x - f.0 > best {
                break;
            }
            best = best.min((f.0 - x).hypot(f.1 - y));
        }
        best
    };
    reference.iter().map(nearest).sum::<f64>() / reference.len() as f64
}

/// The hypervolume's reference cost: the largest E among the points with P >= p_succ, plus 1 (so the
/// costliest feasible point still adds area). 1 when no point is feasible, as costs are non-negative.
pub fn reference_cost(front: &[(f64, f64)], p_succ: f64) -> f64 {
    front.iter().filter(|x| x.0 >= p_succ).map(|x| x.1).fold(0.0, f64::max) + 1.0
}

/// How close a searched front comes to the exact one (run.json), or to an epsilon front where the
/// exact one was too large.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FrontQuality {
    /// Hypervolume from the reference point (p_succ, reference cost).
    pub hypervolume: f64,
    /// The reference front's hypervolume from the same reference point.
    pub reference_hypervolume: Option<f64>,
    /// hypervolume / reference_hypervolume, where the latter is positive: the ratio to the exact
    /// front's, or an upper bound on it against an epsilon front (whose points the exact front dominates).
    pub hypervolume_ratio: Option<f64>,
    /// A lower bound on the ratio to the exact front's hypervolume: against the epsilon front's points
    /// moved by its epsilon (which then dominate every exact point); the ratio itself for an exact one.
    pub hypervolume_ratio_at_least: Option<f64>,
    /// The reference's epsilon (0: the exact front).
    pub epsilon: Option<f64>,
    /// IGD of the front from the reference front.
    pub igd: Option<f64>,
}

/// The quality of `front`, against a reference front and its epsilon when given. Both hypervolumes
/// share one reference cost, that of the two fronts together, so their ratio compares like with like.
pub fn quality(front: &[Solution], reference: Option<(&[Solution], f64)>, p_succ: f64) -> FrontQuality {
    let points = |s: &[Solution]| s.iter().map(|x| (x.probability_of_success, x.expected_cost)).collect::<Vec<_>>();
    let searched = points(front);
    let epsilon = reference.map(|(_, e)| e);
    let reference = reference.map(|(r, _)| points(r));
    let e_ref = reference.iter().fold(reference_cost(&searched, p_succ), |e, r| e.max(reference_cost(r, p_succ)));
    let hv = hypervolume(&searched, p_succ, e_ref);
    let reference_hv = reference.as_deref().map(|r| hypervolume(r, p_succ, e_ref));
    // An exact point (P, E) with P >= p_succ has a reference point with P' >= P (1 - ln(1 + epsilon))
    // and E' <= E (1 + epsilon) (exact::epsilon_front): moved back by those factors, the reference
    // points dominate the whole exact front.
    let inflated_hv = reference.as_deref().zip(epsilon).map(|(r, epsilon)| {
        let moved: Vec<(f64, f64)> =
            r.iter().map(|&(p, e)| ((p / (1.0 - (1.0 + epsilon).ln())).min(1.0), e / (1.0 + epsilon))).collect();
        hypervolume(&moved, p_succ, e_ref)
    });
    FrontQuality {
        hypervolume: hv,
        reference_hypervolume: reference_hv,
        hypervolume_ratio: reference_hv.filter(|&h| h > 0.0).map(|h| hv / h),
        hypervolume_ratio_at_least: inflated_hv.filter(|&h| h > 0.0).map(|h| hv / h),
        epsilon,
        igd: reference.as_deref().map(|r| igd(&searched, r)),
    }
}
