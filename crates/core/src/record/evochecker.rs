//! The EvoChecker Front and Set files, as EvoChecker writes them (the paper's artifact reads them).

use crate::model::RetryModel;
use crate::search::ParetoSet;

/// The EvoChecker Front file: one row of objective values per solution.
pub fn front(set: &ParetoSet) -> String {
    let mut out = String::from("P=? [ F \"success\" ]\tR=? [ F \"done\" ]\n");
    for s in &set.solutions {
        out.push_str(&format!("{}\t{}\n", s.probability_of_success, s.expected_cost));
    }
    out
}

/// The EvoChecker Set file: the gene names, a blank line, then row i holds the bounds of front row i.
pub fn set(model: &RetryModel, set: &ParetoSet) -> String {
    let names: Vec<String> = (0..model.genes.len()).map(|g| model.gene_name(g)).collect();
    let mut out = format!("{}\n\n", names.join(" "));
    for s in &set.solutions {
        for n in &s.attempts {
            out.push_str(&format!("{n} "));
        }
        out.push('\n');
    }
    out
}
