//! End-to-end tests of `lsp-check` and `anyscript-lsp`, one binary: each module one front or
//! one client (the command line's modes, the server's features, headless Neovim) or one corpus
//! check (`ANYSCRIPT_CORPUS`).

mod ammr_kinematics;
mod check_cli;
mod class_catalog_cli;
mod corpus_check;
mod corpus_syntax;
mod faults;
mod limits;
mod lsp_background;
mod lsp_completion;
mod lsp_extension;
mod lsp_navigation;
mod lsp_server;
mod lsp_standing_model;
mod lsp_studies;
mod lsp_uris;
mod neovim;
mod run_cli;
mod security;
mod soak;
mod syntax_cli;
mod temp_models;
mod windows_wine;
