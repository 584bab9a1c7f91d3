//! The AnyScript front end: from a main file to a checked model.
//!
//! - [`preprocess`]: the include graph, `#path`, `#define`, conditionals and class templates,
//!   giving the *unit* (the main file's preprocessed text) with a source map back to files;
//! - [`model`]: the model tree built from the unit parse, with names resolved per AnyScript's
//!   scoping;
//! - [`catalog`]: the built-in classes, functions and constants;
//! - [`eval`]: load-time values of expressions, lazily and with cycle detection;
//! - [`interp`]: interpolation in time (`AnyFunInterpol`, the interpolation drivers), shared
//!   by load-time calls and the mechanics;
//! - [`check`]: the diagnostics of every layer;
//! - [`datafile`], [`inputfile`], [`mocap`] and [`bvh`]: the data files, `AnyInputFile`
//!   tables, C3D and BVH inputs a model reads at load time;
//! - [`analysis`]: the API: [`analysis::analyze`] and the incremental
//!   [`analysis::analyze_after`];
//! - [`enclosing`]: the object each diagnostic belongs to, for AnyBody's message lines;
//! - [`workspace`]: which files of a folder are models, and the walk that finds them.

pub mod analysis;
pub mod bvh;
pub mod catalog;
pub mod check;
pub mod datafile;
pub mod enclosing;
pub mod eval;
pub mod inputfile;
pub mod interp;
pub mod mocap;
pub mod model;
pub mod preprocess;
pub mod workspace;
