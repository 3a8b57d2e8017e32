//! The binary as a user meets it: its contract of exit codes and messages (`contract`), the whole
//! pipeline end to end (`pipeline`), a user's files and processes kept safe (`trust`), a hostile world
//! (`hostile`), generated ids and numbers (`fuzz_ids`), and the report in a browser (`report`).

#[path = "../common/mod.rs"]
mod common;

mod contract;
mod editor;
mod editor_browser;
mod fuzz_ids;
mod hostile;
mod pipeline;
mod report;
mod trust;
