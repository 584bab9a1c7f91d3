//! The AnyScript engine as one namespace: a facade over the layer crates, so that the front ends
//! (`lsp-check`, `anyscript-lsp`), the benchmarks and the examples name every layer the same way.
//!
//! The layers, each a crate of its own (ARCHITECTURE.md gives their rules):
//! `anyscript-syntax` ([`text`], [`source`], [`diagnostics`], [`edit`], [`syntax`]: the file
//! parse), `anyscript-formats` ([`c3d`], [`stl`], [`filter`]), `anyscript-model` ([`preprocess`],
//! [`model`], [`catalog`], [`eval`], [`check`], [`datafile`], [`mocap`], [`analysis`],
//! [`enclosing`], [`workspace`]),
//! `anyscript-fmt` ([`format`]), `anyscript-ide` ([`ide`]) and `anyscript-mech` ([`mech`]).
//!
//! The engine does no IO: callers hand it text through a [`source::FileProvider`] and get plain
//! data back. Positions inside the engine are byte offsets; [`text::LineIndex`] converts them to
//! lines and columns at the edges.

pub use anyscript_formats::{c3d, filter, stl};
pub use anyscript_model::{
    analysis, catalog, check, datafile, enclosing, eval, mocap, model, preprocess, workspace,
};
pub use anyscript_syntax::parse as syntax;
pub use anyscript_syntax::{diagnostics, edit, lexer, source, text};

/// The formatter (the `anyscript-fmt` crate).
pub use anyscript_fmt as format;
/// Editor queries (the `anyscript-ide` crate).
pub use anyscript_ide as ide;
/// The mechanics of studies (the `anyscript-mech` crate).
pub use anyscript_mech as mech;
