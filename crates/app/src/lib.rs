//! orchestrate, the application: the core's stages (orchestrate-core) with real engines behind its
//! ports (orchestrate-workers), and the edge that reads a spec and writes what the stages return:
//! run folders, reports, the behaviour-tree export, the full-MDP baseline and the adaptation monitor.
//! The core's modules are re-exported here, so that the command line and the tests name one library.

pub use orchestrate_core::{
    Error, Result, adapt, assert_near, checker, clock, engines, error, generate, mission, model, pddl, plan, planner,
    progress, record, search, simulate, stages, template,
};
pub use orchestrate_workers as workers;

pub mod adaptation_log;
pub mod baseline;
pub mod export;
pub mod files;
pub mod monitor;
pub mod output;
pub mod pipeline;
pub mod report;
pub mod run_folder;
pub mod session;
pub mod tradeoff;
