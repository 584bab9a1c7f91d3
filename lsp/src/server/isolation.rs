//! Panic isolation: a panic while answering one message answers that message with an internal
//! error and leaves the server serving (as rust-analyzer does), instead of unwinding through
//! the transport and ending the process. Analyses run on the blocking pool, where a panic ends
//! only that task: the server logs it and publishes nothing for that analysis.
//!
//! For tests there is one hidden request, `anyscript/testPanic`: with the environment variable
//! [`TEST_PANICS`] set to `1` it panics on purpose (and so does every analysis of a main file
//! whose path contains `panic-on-purpose`); without it the request answers "method not found"
//! and analyses are left alone. It is not part of the server's contract.

use std::future::Future;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::pin::Pin;
use std::task::{Context, Poll};

use serde_json::Value;
use tower::Service;
use tower_lsp_server::jsonrpc::{Error, ErrorCode, Request, Response, Result};

use super::Backend;
use crate::guard::{catch_panic, panic_message};

/// The environment variable that arms the test-only panics.
pub const TEST_PANICS: &str = "ANYSCRIPT_LSP_TEST_PANICS";

/// The hidden request that panics on purpose when [`TEST_PANICS`] is set.
pub const TEST_PANIC_METHOD: &str = "anyscript/testPanic";

fn test_panics_armed() -> bool {
    std::env::var_os(TEST_PANICS).is_some_and(|value| value == "1")
}

impl Backend {
    /// The handler of [`TEST_PANIC_METHOD`].
    pub(super) async fn test_panic(&self) -> Result<Value> {
        if test_panics_armed() {
            panic!("{TEST_PANIC_METHOD}: a panic on purpose, for the tests");
        }
        Err(Error::method_not_found())
    }
}

/// Called at the start of each analysis (on the blocking pool): panics on purpose for a main
/// file named for it when [`TEST_PANICS`] is set, so that tests can see an analysis fail.
pub(super) fn test_panic_in_analysis(main: &str) {
    if test_panics_armed() && main.contains("panic-on-purpose") {
        panic!("analysis of {main}: a panic on purpose, for the tests");
    }
}

/// A service that answers a request whose handler panicked with an internal error.
pub struct CatchPanic<S> {
    inner: S,
}

impl<S> CatchPanic<S> {
    /// Wraps `inner`.
    pub fn new(inner: S) -> Self {
        CatchPanic { inner }
    }
}

/// The answer to a message whose handler panicked: an internal error for a request, nothing
/// for a notification (it has no one to answer).
fn internal_error(
    id: Option<tower_lsp_server::jsonrpc::Id>,
    method: &str,
    message: &str,
) -> Option<Response> {
    eprintln!("anyscript-lsp: internal error in {method}: {message}");
    id.map(|id| {
        Response::from_error(
            id,
            Error {
                code: ErrorCode::InternalError,
                message: format!("internal error in {method}: {message}").into(),
                data: None,
            },
        )
    })
}

impl<S> Service<Request> for CatchPanic<S>
where
    S: Service<Request, Response = Option<Response>>,
    S::Future: Send + 'static,
    S::Error: Send + 'static,
{
    type Response = Option<Response>;
    type Error = S::Error;
    type Future =
        Pin<Box<dyn Future<Output = std::result::Result<Self::Response, S::Error>> + Send>>;

    fn poll_ready(&mut self, cx: &mut Context<'_>) -> Poll<std::result::Result<(), S::Error>> {
        self.inner.poll_ready(cx)
    }

    fn call(&mut self, request: Request) -> Self::Future {
        let id = request.id().cloned();
        let method = request.method().to_owned();
        match catch_panic(|| self.inner.call(request)) {
            Ok(future) => Box::pin(async move {
                let future = Box::pin(future);
                match (CatchUnwind { future }).await {
                    Ok(answer) => answer,
                    Err(message) => Ok(internal_error(id, &method, &message)),
                }
            }),
            Err(message) => {
                let answer = internal_error(id, &method, &message);
                Box::pin(async move { Ok(answer) })
            }
        }
    }
}

/// A future that turns a panic while it is polled into `Err` with the panic's message. It is
/// never polled again after it panicked.
struct CatchUnwind<F> {
    future: F,
}

impl<F: Future + Unpin> Future for CatchUnwind<F> {
    type Output = std::result::Result<F::Output, String>;

    fn poll(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<Self::Output> {
        let future = &mut self.future;
        match catch_unwind(AssertUnwindSafe(|| Pin::new(future).poll(cx))) {
            Ok(Poll::Pending) => Poll::Pending,
            Ok(Poll::Ready(output)) => Poll::Ready(Ok(output)),
            Err(payload) => Poll::Ready(Err(panic_message(payload.as_ref()))),
        }
    }
}
