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

/// A tree outside a SubTree cycle entering it after a sibling: the analysis computed the context
/// after the SubTree's success through the cycle without end (a stack overflow); it now stops
/// where the path re-enters a tree.
#[test]
fn a_subtree_cycle_entered_after_a_sibling() {
    umbra_fuzz::btcpp_xml(&regression("btcpp_xml", "subtree-cycle-entered-after-a-sibling.xml"));
}

/// An action undoing a literal that a self-referencing SubTree's model needs: naming the leaf
/// that needs it followed the cycle forever (a hang).
#[test]
fn the_leaf_needing_a_literal_through_a_cycle() {
    umbra_fuzz::btcpp_xml(&regression("btcpp_xml", "leaf-needing-a-literal-through-a-cycle.xml"));
}

/// Two nested `Repeat num_cycles="4294967295"` over a child that succeeds at once looped
/// ~1.8·10¹⁹ times in one tick (a hang); the loops of a tick now share a budget of re-ticks.
#[test]
fn nested_repeats_of_four_billion_cycles() {
    umbra_fuzz::btcpp_xml(&regression("btcpp_xml", "nested-repeats-of-four-billion-cycles.xml"));
}
