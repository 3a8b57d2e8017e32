//! Reproduces the paper's evaluation (run by scripts/reproduce.sh): results/RQ1.md, RQ2.md and RQ3.md,
//! each with a figure beside it (RQ1.svg, RQ2.svg, RQ3.svg). Every table sets the paper's printed
//! values (paper.rs, typed in with their table and row) beside ours measured the same way, then our own
//! method. `--quick` (part of the test command) runs a few missions and runs and writes to
//! target/reproduce-quick/ instead, leaving the committed results alone.

mod common;
mod paper;
mod rq1;
mod rq2;
mod rq3;

use std::time::Instant;

/// Storm builds a monolithic model of at most this many states (closed form) in the full run: about
/// 1.5 GB in Storm's explicit build here, and half a minute.
pub const BUILD_LIMIT: u128 = 4_000_000;

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let only: Vec<String> = std::env::args().skip(1).filter(|a| a.starts_with("rq")).collect();
    let results = if quick { common::root().join("target/reproduce-quick") } else { common::root().join("results") };
    std::fs::create_dir_all(&results).unwrap();
    // Each part, given --quick, returns its markdown and its figure.
    type Part = fn(bool) -> (String, String);
    let parts: [(&str, Part); 3] = [("RQ1", rq1::run), ("RQ2", rq2::run), ("RQ3", rq3::run)];
    let all = Instant::now();
    for (name, part) in parts {
        if !only.is_empty() && !only.iter().any(|o| o.eq_ignore_ascii_case(name)) {
            continue;
        }
        let start = Instant::now();
        let (text, svg) = part(quick);
        let md = results.join(format!("{name}.md"));
        std::fs::write(&md, format!("{}{text}", common::header(quick, start.elapsed().as_secs_f64()))).unwrap();
        std::fs::write(results.join(format!("{name}.svg")), svg).unwrap();
        eprintln!("wrote {} and its figure ({:.0} s)", md.display(), start.elapsed().as_secs_f64());
    }
    eprintln!("reproduction took {:.0} s", all.elapsed().as_secs_f64());
}
