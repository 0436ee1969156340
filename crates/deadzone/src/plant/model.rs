//! Plants written as text in a scenario file: `f`, `g`, `h` (and the zero-dynamics
//! coordinates `η`) as expressions over the states and named parameters, parsed once and
//! evaluated over any dual-number type, so the engine differentiates them exactly.
//!
//! ```toml
//! [model]
//! name = "maglev"
//! states = ["y", "v", "i"]
//! f = ["v", "g - (k/m)*i^2/y^2", "-(R/L)*i"]
//! g = ["0", "0", "1/L"]
//! h = "y"
//! [model.params]
//! g = 9.81
//! k = 1e-4
//! m = 0.05
//! R = 1.0
//! L = 0.01
//! ```
//!
//! The text as written, with the checks of its names and units, is a [`ModelSpec`] (in
//! `spec`); compiled, a [`ModelPlant`] (in `compiled`); a plant that remembers its last
//! fields for a run is a `Remembering` (in `remembering`).

mod compiled;
mod remembering;
mod shape;
mod spec;

#[cfg(test)]
pub(crate) use compiled::tests;
pub use compiled::{ModelPlant, MAX_STATES};
pub(crate) use remembering::Remembering;
pub use shape::{InputField, OutputMap};
pub(crate) use spec::is_identifier;
pub use spec::{ModelError, ModelSpec, UnitsSpec};
