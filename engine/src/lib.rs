//! The AnyScript analysis engine. Today it holds the file parse ([`syntax`]) and the text
//! helpers that every layer shares ([`text`]); the preprocessor, model, evaluation and mechanics
//! layers of `DESIGN.md` grow on top of them.
//!
//! The engine does no IO: callers hand it text (or bytes to [`text::decode`]) and get plain
//! data back. Positions inside the engine are byte offsets; [`text::LineIndex`] converts them to
//! lines and columns at the edges.

pub mod analysis;
pub mod c3d;
pub mod catalog;
pub mod check;
pub mod datafile;
pub mod diagnostics;
pub mod edit;
pub mod eval;
pub mod filter;
pub mod format;
pub mod ide;
pub mod mech;
pub mod mocap;
pub mod model;
pub mod preprocess;
pub mod source;
pub mod stl;
pub mod syntax;
pub mod text;
