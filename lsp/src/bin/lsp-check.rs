//! `lsp-check`: the language server's analysis for a terminal or CI. See
//! [`anyscript_lsp::check`] for what it does; this is only the process entry point.

use std::process::ExitCode;

use clap::Parser as _;

// Loading a model allocates many small objects; mimalloc is faster at it than the system
// allocator.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> ExitCode {
    let args = anyscript_lsp::check::Args::parse();
    let status = anyscript_lsp::check::run(&args);
    ExitCode::from(status.code())
}
