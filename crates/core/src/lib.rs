//! orchestrate's core: hybrid task planning for human-robot missions with verified probabilistic
//! guarantees, as pure code. Data flows one way through typed stages (docs/ARCHITECTURE.md):
//! mission (S0) -> pddl (S1) -> planner (S2) -> plan -> model (S3) -> search with a checker (S4),
//! and adaptation (Algorithm 1) over them. Effects (files, processes, the clock) come in through the
//! ports: [`planner::Solver`], [`checker::Checker`], [`engines::Engines`] and [`clock::Clock`].
#![deny(clippy::print_stdout, clippy::print_stderr, clippy::dbg_macro)]

/// Asserts that `actual` is within `tolerance` of `expected` (absolutely), naming both: the tests' one
/// comparison with a tolerance. An optional message follows, as assert!'s.
#[doc(hidden)]
#[macro_export]
macro_rules! assert_near {
    ($actual:expr, $expected:expr, $tolerance:expr $(,)?) => {
        $crate::assert_near!($actual, $expected, $tolerance, "")
    };
    ($actual:expr, $expected:expr, $tolerance:expr, $($message:tt)+) => {{
        let (actual, expected, tolerance): (f64, f64, f64) = ($actual, $expected, $tolerance);
        assert!(
            (actual - expected).abs() <= tolerance,
            "{actual} is not within {tolerance} of {expected}: {}",
            format_args!($($message)+)
        );
    }};
}

/// Display as the name serde gives the value, the one the command line takes (`per-agent`, `nsga2`).
macro_rules! display_by_serde_name {
    ($($t:ty),* $(,)?) => {$(
        impl std::fmt::Display for $t {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                match serde_json::to_value(self) {
                    Ok(serde_json::Value::String(name)) => f.write_str(&name),
                    _ => write!(f, "{self:?}"),
                }
            }
        }
    )*};
}

pub mod adapt;
pub mod checker;
pub mod clock;
pub mod closed_form;
pub mod engines;
pub mod error;
pub mod generate;
pub mod mission;
pub mod model;
pub mod pddl;
pub mod pipeline;
pub mod plan;
pub mod planner;
pub mod progress;
pub mod record;
pub mod search;
pub mod simulate;
pub mod stages;
pub mod template;
#[cfg(any(test, feature = "testing"))]
pub mod testing;

pub use error::{Error, Result};
