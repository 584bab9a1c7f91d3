//! Helpers for the end-to-end tests of this workspace: where the workspace is, and where the
//! `lsp-check` binary is (building it first when needed).
//!
//! The binary belongs to another package (`anyscript-lsp`), so `CARGO_BIN_EXE_*` does not name
//! it here. [`lsp_check`] finds the target directory of the running test (the test executable
//! sits in `<target>/<profile>/deps/`), runs `cargo build -p anyscript-lsp --bin lsp-check` for
//! the same profile once per test process (a no-op when it is up to date), and returns
//! `<target>/<profile>/lsp-check`. Set `LSP_CHECK_BIN` to test another binary instead.

pub mod lsp;
pub mod mocap;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

/// The workspace root (the parent of this crate).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("the tests crate lies inside the workspace")
        .to_owned()
}

/// The path of the `lsp-check` binary, built for the profile of the running test.
///
/// # Panics
/// When the binary cannot be built; the panic message holds cargo's output.
pub fn lsp_check() -> &'static Path {
    static BINARY: OnceLock<PathBuf> = OnceLock::new();
    BINARY.get_or_init(|| package_binary("lsp-check", "LSP_CHECK_BIN"))
}

/// A binary of the `anyscript-lsp` package, built with `cargo build` for the profile of the
/// running test or example (a no-op when it is up to date), or the path in the environment
/// variable `override_var` when that is set.
///
/// # Panics
/// When the binary cannot be built; the panic message holds cargo's output.
pub fn package_binary(name: &str, override_var: &str) -> PathBuf {
    if let Some(path) = std::env::var_os(override_var) {
        return PathBuf::from(path);
    }
    let exe = std::env::current_exe().expect("the test knows its own path");
    // Tests live in <target>/<profile>/deps, examples in <target>/<profile>/examples.
    let profile_dir = exe
        .parent()
        .and_then(Path::parent)
        .expect("test executables live in <target>/<profile>/deps");
    let profile = match profile_dir.file_name().and_then(|name| name.to_str()) {
        Some("debug") | None => "dev",
        Some(other) => other,
    };
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let output = Command::new(cargo)
        .args(["build", "--quiet", "-p", "anyscript-lsp", "--bin", name])
        .args(["--profile", profile])
        .current_dir(workspace_root())
        .output()
        .expect("cargo can be started");
    assert!(
        output.status.success(),
        "cargo build -p anyscript-lsp --bin {name} failed:\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let binary = profile_dir.join(format!("{name}{}", std::env::consts::EXE_SUFFIX));
    assert!(binary.is_file(), "{} was not built", binary.display());
    binary
}

/// The result of one `lsp-check` run.
#[derive(Debug)]
pub struct Run {
    /// Exit status; `None` when killed by a signal.
    pub code: Option<i32>,
    /// Standard output, lossily decoded.
    pub stdout: String,
    /// Standard error, lossily decoded.
    pub stderr: String,
}

/// Runs `lsp-check` with `args` in `dir`.
pub fn run_lsp_check<I, S>(dir: &Path, args: I) -> Run
where
    I: IntoIterator<Item = S>,
    S: AsRef<std::ffi::OsStr>,
{
    let Output {
        status,
        stdout,
        stderr,
    } = Command::new(lsp_check())
        .args(args)
        .current_dir(dir)
        .env("NO_COLOR", "1")
        .output()
        .expect("lsp-check can be started");
    Run {
        code: status.code(),
        stdout: String::from_utf8_lossy(&stdout).into_owned(),
        stderr: String::from_utf8_lossy(&stderr).into_owned(),
    }
}
