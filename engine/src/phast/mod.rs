//! PHAST trees — PHAse Switching Teleoperation behavior trees (thesis §6.4) — and Shared
//! Control Templates:
//! - [`scan`]: the functions of Shared Control Action Nodes on SE(3) poses and 6-D operator
//!   input, composed in order within a phase (eq 6.12), with the corrected eq 6.17–6.19;
//! - [`sct`]: the SCT data model ⟨P, Λ, E⟩, its JSON file and its step semantics;
//! - [`translate`]: Alg 11 (tree → SCT) and Alg 12 (SCT → tree), corrected;
//! - [`bisim`]: whether a tree and an SCT are bisimilar (Def 6.4.3–6.4.4), with a
//!   distinguishing trace when they are not.
//!
//! The executor keeps the current phase (δ nodes compare against it, [`crate::exec::Executor::phase_name`]);
//! a world whose frame SCANs move implements [`SharedControlWorld`] and gets the built-in
//! functions as behaviours from [`register_scans`].

pub mod bisim;
pub mod scan;
pub mod sct;
pub mod translate;

use scan::{ScanFunction, ScanLibrary, ScanState, ScanWorld};

/// Tree metadata marking a PHAST tree (§6.4.2): `umbra:phast = "true"` makes the analysis
/// check its shape.
pub const PHAST_METADATA_KEY: &str = "umbra:phast";
/// `true` if `tree` is marked as a PHAST tree ([`PHAST_METADATA_KEY`] = `true`).
pub fn is_phast(tree: &crate::Tree) -> bool {
    tree.metadata.get(PHAST_METADATA_KEY).is_some_and(|value| value == "true")
}

/// Tree metadata: the SCT a PHAST tree implements (its `umbra-sct` JSON text), e.g. the one it
/// was made from (Alg 12); the analysis checks that the tree stays bisimilar to it.
pub const SCT_METADATA_KEY: &str = "umbra:sct";

use crate::exec::{BehaviorRegistry, BehaviourCatalogue, BehaviourKind, LeafContext, SharedControlFunction};

/// The phase a child of a PHAST root stands for, by its label: the label, or `None` for the
/// initial phase p₀ (unlabelled, or labelled `p0`). The executor, the translations and the
/// checker all name phases this way.
pub fn phase_of_label(label: Option<&str>) -> Option<&str> {
    label.filter(|label| *label != crate::INITIAL_PHASE)
}

/// A world whose controlled frame the SCANs of a tick move: at the start of a tick it sets the
/// state (the frame's pose, the operator's input, the step), each SCAN ticked maps it in turn
/// (eq 6.12), and after the tick the world moves the frame to [`ScanState::finish`].
pub trait SharedControlWorld: ScanWorld {
    /// The state the SCANs of this tick pass along.
    fn scan_state(&self) -> ScanState;
    /// Stores the state a SCAN produced.
    fn set_scan_state(&mut self, state: ScanState);
}

/// Registers every function of `library` (the built-ins and the registered ones) as a SCAN
/// behaviour of worlds `W`; a call with bad arguments is a compile error on its node.
pub fn register_scans<W: SharedControlWorld + 'static>(registry: &mut BehaviorRegistry<W>, library: &ScanLibrary) {
    for name in library.names() {
        let library = library.clone();
        registry.register_shared_control(name, move |call| {
            ScanFunction::from_call(call, &library).map(|function| Box::new(Scan(function)) as Box<dyn SharedControlFunction<W>>)
        });
    }
}

/// `catalogue` with the built-in functions [`register_scans`] registers, described (for checking
/// a tree against a cell without running it); the cell's documentation names its points.
pub fn with_scans(catalogue: BehaviourCatalogue) -> BehaviourCatalogue {
    let kind = BehaviourKind::SharedControl;
    catalogue
        .with(kind, "identity", &[], "passes the operator's command through (𝓘)")
        .with(kind, "restrict_axes", &["axes"], "keeps the command along the named world axes (x y z rx ry rz)")
        .with(kind, "project_to", &["target"], "moves the frame's position only along the line to the named point (eq 6.17)")
        .with(kind, "rotate_around", &["pivot", "axis"], "turns the frame about the named point around the named axis (eq 6.18/6.19)")
        .with_optional(
            kind,
            "scale",
            &["factor", "angular_factor"],
            1,
            "scales the operator's command (its angular part by the second factor, if given)",
        )
}

/// A SCAN node's function, applied to the world's [`ScanState`].
struct Scan(ScanFunction);

impl<W: SharedControlWorld> SharedControlFunction<W> for Scan {
    fn apply(&mut self, ctx: &mut LeafContext<'_, W>) {
        let world = &mut *ctx.world;
        let next = self.0.apply(world.scan_state(), world);
        world.set_scan_state(next);
    }
}
