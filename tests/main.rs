//! kerf's integration tests: one binary, physics through real scene files.
//! Run with `cargo test --release`.

mod awj;
mod cli;
mod cluster;
mod common;
mod contact;
mod determinism;
mod erosion;
mod failure_modes;
mod fluids;
mod fuzz;
mod materials;
mod memory;
mod plugins;
mod recording;
mod rigid;
mod scenes;
mod shapes;
mod solids;
