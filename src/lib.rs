//! orchestrate: hybrid task planning for human-robot missions with verified probabilistic guarantees.
//!
//! Data flows one way through typed stages (docs/ARCHITECTURE.md, "Data flow"):
//! spec (S0) -> pddl (S1) -> planner (S2) -> plan -> model (S3) -> search with a checker (S4) -> report.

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

/// Display as the value the command line takes (`per-agent`, `nsga2`): the name a user reads.
macro_rules! display_as_flag_value {
    ($($t:ty),* $(,)?) => {$(
        impl std::fmt::Display for $t {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                let value = clap::ValueEnum::to_possible_value(self).expect("every variant is a flag value");
                f.write_str(value.get_name())
            }
        }
    )*};
}

pub mod adapt;
pub mod baseline;
pub mod checker;
pub mod error;
pub mod export;
pub mod files;
pub mod generate;
pub mod model;
pub mod output;
pub mod pddl;
pub mod pipeline;
pub mod plan;
pub mod planner;
pub mod process;
pub mod progress;
pub mod python;
pub mod record;
pub mod report;
pub mod reproduce;
pub mod search;
pub mod session;
pub mod simulate;
pub mod spec;
pub mod stages;
pub mod template;

pub use error::{Error, Result};
