//! Every input the fuzz targets (or their replay) ever failed on, by name, with what went wrong.
//! The files live in `fuzz/regressions/TARGET/`; the replay test runs them too, these tests say
//! why each one is there.

#![allow(clippy::unwrap_used)]

fn regression(target: &str, name: &str) -> Vec<u8> {
    std::fs::read(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("regressions").join(target).join(name)).unwrap()
}

/// Ticking an action with the default script (no `--script` for `umbra tree run`) indexed an
/// empty status pattern and panicked: the default script now succeeds every action.
#[test]
fn an_action_ticked_without_a_script() {
    umbra_fuzz::tree_json(&regression("tree_json", "action-without-a-script-pattern.json"));
}
