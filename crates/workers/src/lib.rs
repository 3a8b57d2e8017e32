//! The effects behind orchestrate-core's ports: process trees ended with orchestrate (`process`), the
//! Python drivers and their interpreter (`python`), one JSON-lines worker client (`client`), the
//! planner worker, a `Solver` (`planner`), and Storm's workers, a `Checker` (`storm`); the machine's
//! monotonic clock (`clock`).

pub mod client;
pub mod clock;
pub mod planner;
pub mod process;
pub mod python;
pub mod storm;
