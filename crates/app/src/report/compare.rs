//! `orchestrate compare A.json B.json`: two Pareto fronts side by side (hypervolume, IGD, dominance).

use crate::record::ParetoReport;
use crate::search::dominance;
use crate::search::front::{hypervolume, igd, reference_cost};
use serde::Serialize;

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Comparison {
    /// The hypervolume reference point: P = p_succ of A, E = the largest feasible cost of both + 1.
    pub reference_point: (f64, f64),
    pub a: FrontSummary,
    pub b: FrontSummary,
    /// IGD of A measured against B, and of B against A.
    pub igd_a_to_b: f64,
    pub igd_b_to_a: f64,
    /// Every point of the other front is dominated by or equal to some point of this one.
    pub a_weakly_dominates_b: bool,
    pub b_weakly_dominates_a: bool,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrontSummary {
    pub file: String,
    pub points: usize,
    pub feasible: usize,
    pub hypervolume: f64,
}

fn points(r: &ParetoReport) -> Vec<(f64, f64)> {
    r.solutions.iter().map(|s| (s.probability_of_success, s.expected_cost)).collect()
}

/// Whether each point of `other` is weakly dominated by a point of `front` (max P, min E), up to the
/// tolerance of `dominance`.
pub fn weakly_dominates(front: &[(f64, f64)], other: &[(f64, f64)]) -> bool {
    other.iter().all(|&x| front.iter().any(|&f| dominance::weakly_dominates(f, x)))
}

/// The least expected cost with which mixing two vertices of a Pareto curve (randomised schedulers, as
/// Storm's multi-objective engine allows) reaches probability `p`; infinite if no mix does.
fn mixed_cost(vertices: &[(f64, f64)], p: f64) -> f64 {
    let mut best = f64::INFINITY;
    for &(p1, e1) in vertices {
        for &(p2, e2) in vertices {
            if p1 <= p && p <= p2 {
                let e = if p2 > p1 { e1 + (e2 - e1) * (p - p1) / (p2 - p1) } else { e1.min(e2) };
                best = best.min(e);
            }
        }
        if p1 >= p {
            best = best.min(e1);
        }
    }
    best
}

/// Whether each point is weakly dominated by a mix of the curve's vertices (up to the tolerance of
/// `dominance`).
pub fn mixtures_weakly_dominate(vertices: &[(f64, f64)], points: &[(f64, f64)]) -> bool {
    points
        .iter()
        .all(|&(p, e)| dominance::weakly_dominates((p, mixed_cost(vertices, p - dominance::P_TOLERANCE)), (p, e)))
}

/// The curve's boundary, densely sampled between consecutive vertices (for its hypervolume).
pub fn mixture_boundary(vertices: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut v = vertices.to_vec();
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out = v.clone();
    for w in v.windows(2) {
        for k in 1..1000 {
            let t = k as f64 / 1000.0;
            out.push((w[0].0 + t * (w[1].0 - w[0].0), w[0].1 + t * (w[1].1 - w[0].1)));
        }
    }
    out
}

pub fn compare(a_file: &str, a: &ParetoReport, b_file: &str, b: &ParetoReport) -> Comparison {
    let (pa, pb) = (points(a), points(b));
    let p_succ = a.mission_probability_of_success;
    let both: Vec<(f64, f64)> = pa.iter().chain(&pb).copied().collect();
    let e_ref = reference_cost(&both, p_succ);
    let summary = |file: &str, r: &ParetoReport, pts: &[(f64, f64)]| FrontSummary {
        file: file.to_string(),
        points: pts.len(),
        feasible: r.solutions.iter().filter(|s| s.feasible).count(),
        hypervolume: hypervolume(pts, p_succ, e_ref),
    };
    Comparison {
        reference_point: (p_succ, e_ref),
        a: summary(a_file, a, &pa),
        b: summary(b_file, b, &pb),
        igd_a_to_b: igd(&pa, &pb),
        igd_b_to_a: igd(&pb, &pa),
        a_weakly_dominates_b: weakly_dominates(&pa, &pb),
        b_weakly_dominates_a: weakly_dominates(&pb, &pa),
    }
}

impl Comparison {
    pub fn table(&self) -> String {
        let mut out = format!("reference point: P = {}, E = {}\n", self.reference_point.0, self.reference_point.1);
        out.push_str(&format!("{:<40} {:>7} {:>9} {:>14}\n", "front", "points", "feasible", "hypervolume"));
        for f in [&self.a, &self.b] {
            out.push_str(&format!("{:<40} {:>7} {:>9} {:>14.9}\n", f.file, f.points, f.feasible, f.hypervolume));
        }
        out.push_str(&format!("IGD of A against B: {:.9}; of B against A: {:.9}\n", self.igd_a_to_b, self.igd_b_to_a));
        out.push_str(&format!(
            "A weakly dominates B: {}; B weakly dominates A: {}\n",
            self.a_weakly_dominates_b, self.b_weakly_dominates_a
        ));
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assert_near;

    #[test]
    fn weak_dominance() {
        let exact = [(1.0, 10.0), (0.9, 5.0)];
        assert!(weakly_dominates(&exact, &[(0.95, 10.0), (0.9, 5.0)]));
        assert!(!weakly_dominates(&exact, &[(0.95, 6.0)]));
        assert!(weakly_dominates(&exact, &exact));
    }

    #[test]
    fn mixtures_of_curve_vertices() {
        let curve = [(0.0, 0.0), (1.0, 10.0)];
        // Half-and-half reaches P = 0.5 for cost 5.
        assert!(mixtures_weakly_dominate(&curve, &[(0.5, 5.0), (0.9, 9.5)]));
        assert!(!mixtures_weakly_dominate(&curve, &[(0.5, 4.0)]));
        assert!(!weakly_dominates(&curve, &[(0.5, 5.0)]));
        let hv = crate::search::front::hypervolume(&mixture_boundary(&curve), 0.0, 10.0);
        assert_near!(hv, 5.0, 0.01, "{hv}");
    }
}
