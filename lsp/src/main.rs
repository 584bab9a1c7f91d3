//! `anyscript-lsp`: the AnyScript language server over stdio. Not written yet: this placeholder
//! says so and exits with status 2, so no client mistakes it for a working server.

use std::process::ExitCode;

fn main() -> ExitCode {
    eprintln!("anyscript-lsp: not yet implemented: language server arrives with issue 4");
    ExitCode::from(2)
}
