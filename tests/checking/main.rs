//! S4's numbers against independent ones: the native checker and the exact front against Storm and
//! exhaustive search (`storm`), the full-MDP baseline against policies evaluated by hand
//! (`baseline`), and work bounded on large missions and huge bounds (`bounded`).

#[path = "../common/mod.rs"]
mod common;

mod baseline;
mod bounded;
mod storm;
