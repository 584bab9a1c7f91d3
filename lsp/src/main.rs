//! `anyscript-lsp`: the AnyScript language server, speaking LSP over stdin/stdout.

#[tokio::main]
async fn main() {
    anyscript_lsp::server::run_stdio().await;
}
