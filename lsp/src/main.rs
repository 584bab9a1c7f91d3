//! `anyscript-lsp`: the AnyScript language server, speaking LSP over stdin/stdout.

use std::time::Duration;

// A re-analysis copies and frees tens of thousands of small objects per keystroke: mimalloc
// does that faster than the system allocator and gives freed memory back.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() {
    anyscript_lsp::guard::size_rayon_threads();
    // Requests and analyses walk syntax and model trees recursively: every thread of the
    // runtime (async workers and the blocking pool) gets the stack the engine's depth limits
    // are measured against.
    let runtime = match tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .thread_stack_size(anyscript_lsp::guard::THREAD_STACK_SIZE)
        .build()
    {
        Ok(runtime) => runtime,
        Err(error) => {
            eprintln!("anyscript-lsp: cannot start the async runtime: {error}");
            std::process::exit(2);
        }
    };
    runtime.block_on(anyscript_lsp::server::run_stdio());
    // Reading stdin blocks a thread that cannot be cancelled: after `exit`, waiting for it would
    // keep the process alive until the client closes the pipe.
    runtime.shutdown_timeout(Duration::from_millis(200));
}
