//! The `umbra` binary starts, names its subcommands and its version, and refuses an unknown
//! subcommand with a usage error.
//!
//! Being an integration test of this package, it also makes `cargo nextest run --workspace`
//! build `target/<profile>/umbra`, which the end-to-end tests of the `tests/` crate run.

use std::process::Command;

fn umbra(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_umbra")).args(args).output().expect("the umbra binary starts")
}

#[test]
fn help_lists_every_subcommand() {
    let output = umbra(&["--help"]);
    assert!(output.status.success());
    let help = String::from_utf8_lossy(&output.stdout);
    for subcommand in ["tree", "check", "pddl", "learn", "sim"] {
        assert!(help.lines().any(|line| line.trim_start().starts_with(subcommand)), "`{subcommand}` missing from:\n{help}");
    }
}

#[test]
fn version_is_the_package_version() {
    let output = umbra(&["--version"]);
    assert!(output.status.success());
    assert_eq!(String::from_utf8_lossy(&output.stdout).trim(), format!("umbra {}", env!("CARGO_PKG_VERSION")));
}

#[test]
fn an_unknown_subcommand_is_a_usage_error() {
    let output = umbra(&["frobnicate"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&output.stderr).contains("unrecognized subcommand 'frobnicate'"));
}
