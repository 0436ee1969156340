//! The library's integration tests, one module a file under `tests/`, in one test binary:
//! one link and one copy of the generic code they instantiate, instead of one binary each
//! (each linked the whole library and its debug information, and compiled its own copies of
//! the simulation loop: that was most of `cargo test`'s build). `no_alloc.rs` stays a binary
//! of its own: its counting global allocator is the whole binary's.
//!
//! Run one file's tests with `cargo test -p deadzone --test integration <file>::`.

mod acceptance;
mod bare_loop;
mod control_law;
mod lyapunov;
mod model_error;
mod robust_mode;
#[cfg(feature = "scenario-files")]
mod sensing;
mod streaming;

// Scenario files (TOML) and the studies defined in them.
#[cfg(feature = "scenario-files")]
mod cancel;
#[cfg(feature = "scenario-files")]
mod example_plants;
#[cfg(feature = "scenario-files")]
mod examples;
#[cfg(feature = "scenario-files")]
mod fuzz;
#[cfg(feature = "scenario-files")]
mod mimo;
#[cfg(feature = "scenario-files")]
mod mimo_run;
#[cfg(feature = "scenario-files")]
mod studies;
#[cfg(feature = "scenario-files")]
mod theorem;
#[cfg(feature = "scenario-files")]
mod tuning;
#[cfg(feature = "scenario-files")]
mod user_plants;
