//! # Umbra end-to-end tests
//!
//! The tests that cross crates live here: the `umbra` binary on the shipped assets and the
//! shared test data, simulated cells recorded for the rerun viewer, demonstrations learned into a
//! library the engine accepts, and the command line and the studio agreeing on the same files.
//! This library holds what they share.
//!
//! The binary under test is the one `cargo nextest run --workspace` (the README's test command)
//! builds into the same target directory as these tests: cargo builds a package's binaries for
//! its own integration tests, and `cli/tests/binary.rs` is one.

#![allow(clippy::unwrap_used, clippy::missing_panics_doc)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

#[path = "support/shared_testdata.rs"]
mod testdata;

#[path = "support/hostile_inputs.rs"]
pub mod hostile_inputs;

#[path = "support/btcpp_oracle.rs"]
pub mod btcpp_oracle;

pub use testdata::shared_testdata;

/// The repository root (commands run there, so asset paths are relative to it).
pub fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The `umbra` binary of this build: beside the test executable's `deps/` directory.
pub fn umbra_binary() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let profile_dir = exe.parent().and_then(Path::parent).unwrap();
    let binary = profile_dir.join(format!("umbra{}", std::env::consts::EXE_SUFFIX));
    assert!(binary.is_file(), "{} is missing: build the workspace (`cargo nextest run --workspace` builds it)", binary.display());
    binary
}

/// `true` if `python3` has `behaviortreepy` (BT.CPP 4.8.2); otherwise says that `what` is
/// skipped — and fails in CI, which installs it.
pub fn have_behaviortreepy(what: &str) -> bool {
    if Command::new("python3").args(["-c", "import behaviortreepy"]).status().is_ok_and(|status| status.success()) {
        return true;
    }
    assert!(std::env::var_os("CI").is_none(), "CI must have behaviortreepy (pip install behaviortreepy==0.1.4)");
    #[allow(clippy::print_stderr)]
    {
        eprintln!("SKIPPED ({what}): python3 with behaviortreepy is not installed");
    }
    false
}

/// Runs `umbra ARGS…` in the repository root.
pub fn umbra(args: &[&str]) -> Output {
    Command::new(umbra_binary()).args(args).current_dir(workspace()).output().unwrap()
}

/// The standard output as text.
pub fn stdout(output: &Output) -> String {
    String::from_utf8_lossy(&output.stdout).into_owned()
}

/// The standard error as text.
pub fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

/// Both streams, for assertion messages.
pub fn both(output: &Output) -> String {
    format!("stdout:\n{}\nstderr:\n{}", stdout(output), stderr(output))
}
