//! `orchestrate reproduce`: the paper's evaluation into a results folder: RQ1.md, RQ2.md and RQ3.md,
//! each with its figure (RQ1.svg, RQ2.svg, RQ3.svg), CLAIMS.md (each claim of the paper's evaluation
//! with its verdict and evidence) and provenance.json (the commit, the machine, the date, each tool's
//! version). Every table sets the paper's printed values (paper.rs, typed in with their table and row)
//! beside ours measured the same way, then our own method. `quick` (part of the test command) runs a
//! few missions and runs. Its inputs (the paper's missions, the Example 3 plan, the RQ2 events) are
//! compiled in, so the command runs from an installed binary or the Docker image.

mod claims;
mod common;
mod paper;
mod provenance;
mod rq1;
mod rq2;
mod rq3;
mod table;

use orchestrate::error::{Error, Result};
use orchestrate::files::{Owner, write_own};
use orchestrate::progress::Progress;
use std::path::PathBuf;
use std::time::Instant;

pub use provenance::Provenance;

/// Storm builds a monolithic model of at most this many states (closed form) in the full run: about
/// 1.5 GB in Storm's explicit build here, and half a minute.
const BUILD_LIMIT: u128 = 4_000_000;

/// One part of the evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Part {
    Rq1,
    Rq2,
    Rq3,
}

impl Part {
    pub const ALL: [Part; 3] = [Part::Rq1, Part::Rq2, Part::Rq3];

    pub fn name(self) -> &'static str {
        match self {
            Part::Rq1 => "RQ1",
            Part::Rq2 => "RQ2",
            Part::Rq3 => "RQ3",
        }
    }
}

pub struct ReproduceConfig {
    /// A few missions and runs (CI), not the full evaluation.
    pub quick: bool,
    pub parts: Vec<Part>,
    /// The results folder: created if absent; each file in it written anew.
    pub out: PathBuf,
    /// The command line as the user gave it, for the stamp.
    pub command: String,
}

/// What a part measured: its markdown, its figure and the facts CLAIMS.md judges.
pub struct PartResult {
    pub text: String,
    pub svg: String,
    pub facts: claims::Facts,
}

/// Runs the parts and writes their files; returns the paths written.
pub fn reproduce(config: &ReproduceConfig, progress: &Progress) -> Result<Vec<PathBuf>> {
    let out = &config.out;
    if out.is_symlink() {
        return Err(Error::invalid(out.display().to_string(), "is a link; give the results folder itself"));
    }
    orchestrate::output::make_folders(out, out)?;
    // Every file it will write is checked before hours of work: no FIFO or device at its name.
    let names = config.parts.iter().flat_map(|p| [format!("{}.md", p.name()), format!("{}.svg", p.name())]);
    for name in names.chain(["CLAIMS.md".to_string(), "provenance.json".to_string()]) {
        orchestrate::files::FileTarget { path: &out.join(name), owner: Owner::Folder, inputs: &[] }.check()?;
    }
    let stamp = Provenance::now(&config.command, config.quick, out)?;
    let say = common::Say(progress.clone());
    say.line(format!("reproduce: {}", stamp.line()));
    let all = Instant::now();
    let mut written = Vec::new();
    let mut facts = claims::Facts::default();
    let mut seconds = Vec::new();
    // RQ3's slowest column starts first and runs beside the other parts.
    let mut enhsp_column = config.parts.contains(&Part::Rq3).then(|| rq3::EnhspColumn::start(config.quick, &say));
    for &part in &config.parts {
        let start = Instant::now();
        let result = match part {
            Part::Rq1 => rq1::run(config.quick, &say)?,
            Part::Rq2 => rq2::run(config.quick, &say)?,
            Part::Rq3 => rq3::run(config.quick, &say, enhsp_column.take().expect("started above"))?,
        };
        let took = start.elapsed().as_secs_f64();
        seconds.push((part.name(), took));
        let md = out.join(format!("{}.md", part.name()));
        write_own(&md, format!("{}{}", stamp.header(took), result.text))?;
        let svg = out.join(format!("{}.svg", part.name()));
        write_own(&svg, stamp.into_svg(&result.svg))?;
        facts.merge(result.facts);
        say.line(format!("wrote {} and its figure ({took:.0} s)", md.display()));
        written.extend([md, svg]);
    }
    if config.parts == Part::ALL {
        let path = out.join("CLAIMS.md");
        write_own(&path, format!("{}{}", stamp.header(0.0), claims::render(&facts, config.quick)))?;
        written.push(path);
    }
    let path = out.join("provenance.json");
    write_own(&path, stamp.json(&seconds, all.elapsed().as_secs_f64())?)?;
    written.push(path);
    say.line(format!("reproduction took {:.0} s", all.elapsed().as_secs_f64()));
    Ok(written)
}

#[cfg(test)]
mod tests;
