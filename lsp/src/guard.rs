//! What keeps the server and `lsp-check` alive on hostile input: the stack size of every thread
//! that analyses, and the catching of a panic in one piece of work so that the rest goes on.

use std::panic::{AssertUnwindSafe, catch_unwind};

/// The stack of every thread that analyses a model or answers a request (the rayon pools of
/// `lsp-check`, the async and blocking threads of the server).
///
/// Why: the engine's walks over syntax trees and model trees recurse, one frame or a few per
/// level. The depth they meet is bounded (`anyscript_syntax::parse::MAX_TREE_DEPTH`, the
/// preprocessor's frame limit), but the default stacks are small and differ by platform (1 MiB
/// for Windows' main thread, 2 MiB for Rust's threads), and debug builds use far more stack per
/// frame than release builds. 64 MiB holds a model at the depth limit in a debug build with room
/// to spare; it is address space reserved, not memory used, until a walk goes that deep.
pub const THREAD_STACK_SIZE: usize = 64 * 1024 * 1024;

/// Gives rayon's global pool threads with [`THREAD_STACK_SIZE`]. The engine's parallel loops
/// (the checks, the kinematics' rows, the muscles' paths) run on that pool wherever no pool of
/// ours is installed: in the server's analyses and runs, and in `lsp-check --run`. Its default
/// stack is the platform's thread stack (2 MiB), far below what the depth limits are measured
/// against, and a stack overflow there ends the whole process. Call it at start-up, before
/// any parallel work.
pub fn size_rayon_threads() {
    // It fails only when the global pool already exists (a second call), which then keeps the
    // threads the first call gave it.
    let _ = rayon::ThreadPoolBuilder::new()
        .stack_size(THREAD_STACK_SIZE)
        .build_global();
}

/// Runs `work`; a panic in it becomes `Err` with the panic's message instead of unwinding into
/// the caller, so that one bad request or analysis does not take the process down.
pub fn catch_panic<T>(work: impl FnOnce() -> T) -> Result<T, String> {
    catch_unwind(AssertUnwindSafe(work)).map_err(|payload| panic_message(payload.as_ref()))
}

/// The message of a panic's payload (`panic!` with a string or a formatted message).
pub fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(message) = payload.downcast_ref::<&str>() {
        (*message).to_owned()
    } else if let Some(message) = payload.downcast_ref::<String>() {
        message.clone()
    } else {
        "a panic without a message".to_owned()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panic_becomes_an_error_with_its_message() {
        assert_eq!(catch_panic(|| 1 + 1), Ok(2));
        let caught = catch_panic(|| -> u32 { panic!("on purpose {}", 7) });
        assert_eq!(caught, Err("on purpose 7".to_owned()));
        assert_eq!(
            catch_panic(|| -> u32 { panic!("plain") }),
            Err("plain".to_owned())
        );
    }
}
