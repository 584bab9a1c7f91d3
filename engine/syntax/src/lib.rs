//! The bottom layer of the AnyScript engine: what every other layer shares and what needs no
//! model.
//!
//! - [`text`]: decoding of file bytes (UTF-8, BOM dropped, else Latin-1) and [`text::LineIndex`]
//!   (byte offset to line and UTF-8 or UTF-16 column);
//! - [`source`]: the files of a model ([`source::SourceDb`]) and the [`source::FileProvider`]
//!   through which every layer reads them (the engine does no IO of its own);
//! - [`diagnostics`]: a finding with file, range, severity and code;
//! - [`edit`]: one text replacement and how it moves offsets;
//! - [`lexer`]: AnyScript's tokens, shared by the preprocessor and the formatter;
//! - [`parse`]: the *file parse*, each file on its own with tree-sitter, incremental;
//! - [`strsim`]: the edit distance behind every "did you mean" suggestion.
//!
//! Positions are byte offsets into original files; lines and columns are computed at the edges.

pub mod diagnostics;
pub mod edit;
pub mod lexer;
pub mod parse;
pub mod source;
pub mod strsim;
pub mod text;
