//! Where the shared test data lives (`../shared/testdata` beside the clone: IPC PDDL domains, VAL
//! plans, BehaviorTree.CPP XML; never copied into the repository). Included by path from every
//! test crate that reads it, so the rule lives once: a missing directory skips the test with a
//! loud message, except in CI (`CI=true`), where it fails.

use std::path::PathBuf;

/// `../shared/testdata/<sub>` from the repository root, or `None` after a loud message when it
/// is absent (a panic when `CI=true`).
pub fn shared_testdata(sub: &str) -> Option<PathBuf> {
    let dir = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared/testdata")).join(sub);
    if dir.is_dir() {
        return Some(dir);
    }
    assert!(
        std::env::var("CI").as_deref() != Ok("true"),
        "the shared test data is missing at {} (CI=true: this is a failure, not a skip)",
        dir.display()
    );
    #[allow(clippy::print_stderr)]
    {
        eprintln!("SKIPPED: shared test data missing at {} — this test did not run", dir.display());
    }
    None
}
