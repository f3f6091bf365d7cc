//! Static analysis of behavior trees: before the tree runs, tell the designer that a branch can
//! never be reached, that a guard is a tautology, or that a sibling undoes another's
//! precondition.
//!
//! - **Structure** ([`Code::Structure`] …): arity, parallel thresholds, SubTree resolution and
//!   recursion, DSN nesting (§6.2.3), PHAST shape (§6.4.2) for trees with metadata
//!   `umbra:phast = "true"`.
//! - **Binding** to a PDDL domain through an [`ActionCatalog`]: unknown actions, wrong arity or
//!   object types, unknown predicates.
//! - **Model inference** (§6.2.3, Alg 3–6 corrected, [`models`]): sequences compose their
//!   children's STRIPS models; fallbacks take one child's model by the strategy in node
//!   metadata `umbra:fallback_model` (`least_resistance` (default), `maximum_utility`,
//!   `real_time`); a node's given model overrides inference; parallel nodes and DSNs need given
//!   models.
//! - **Symbolic execution** over the models: the constraints that must hold when each node is
//!   ticked — successes of earlier sequence siblings, failures of earlier fallback siblings,
//!   inverters, effects of earlier actions — plus invariants inferred from the domain by h²
//!   ([`invariants`]) and declared ones. Conditions are grounded over the KB's finite objects
//!   (closed world, thesis ch. 2.3), Tseitin-encoded and decided by a SAT solver
//!   ([`sat`]); comparisons of a numeric quantity with constants are encoded exactly by the
//!   order encoding ([`numeric`]); unsatisfiable guards, tautologies and dead branches are
//!   reported with the unsat core mapped back to literals and nodes.
//! - **Conflicts**: (a) a precondition an earlier sibling undid, (b) a precondition nothing
//!   establishes, (c) interfering parallel children, (d) an action undoing an effect the
//!   parent's model promises.
//!
//! Assumption: the world changes only by the tree's modelled actions between the moment a
//! guard is checked and the moment the nodes after it run (what a designer assumes when writing
//! `Cond(holding ?x) → Cond(free)`); anything else an action may change is forgotten.

mod blackboard;
pub mod domain;
mod facts;
pub mod invariants;
pub mod models;
pub mod numeric;
mod ports;
pub mod prop;
mod report;
pub mod sat;
mod settle;
mod sliced;
mod structure;
mod symbolic;
mod walk;
mod world;

pub use models::{ActionCatalog, FallbackStrategy, NoCatalog, NodeModel};
pub use report::{
    Code, Diagnostic, Explanation, ExplanationSource, NodeLocations, NodeRef, Report, Severity, TextLocation, describe_node, describe_path,
};
pub use sliced::{SlicedAnalysis, Step, UNITS_PER_STEP};
pub use world::CheckWorld;

use crate::exec::BehaviourCatalogue;
use crate::format::btcpp::ImportWarning;
use crate::kb::KnowledgeBase;
use crate::limits::Limits;
use crate::logic::Formula;
use crate::tree::TreeDocument;
use invariants::InferredInvariants;
use prop::Universe;
use symbolic::SymbolicState;

/// What an analysis looks at.
pub struct AnalysisInput<'a> {
    /// The document (all its trees are checked; the main tree, or every tree no other tree
    /// references, is executed symbolically).
    pub document: &'a TreeDocument,
    /// Libraries SubTree references may resolve to.
    pub libraries: Vec<&'a TreeDocument>,
    /// The bound action models (a PDDL domain), or [`NoCatalog`].
    pub catalog: &'a dyn ActionCatalog,
    /// The initial state: objects and types quantifiers range over (unless `universe` is
    /// given), and the facts that establish preconditions (conflict (b)) and select real-time
    /// fallback children.
    pub initial_state: Option<&'a KnowledgeBase>,
    /// The objects quantifiers range over; by default those of `initial_state`.
    pub universe: Option<prop::Universe>,
    /// Invariants inferred from the domain and initial state ([`invariants::infer_invariants`]).
    pub inferred_invariants: Option<&'a InferredInvariants>,
    /// Invariants the designer declares, with their text.
    pub declared_invariants: Vec<(Formula, String)>,
    /// The goal the root promises (conflict (d)), e.g. a PDDL problem's goal.
    pub goal: Option<&'a Formula>,
    /// The budgets: a tree deeper than [`Limits::max_tree_depth`] or with more than
    /// [`Limits::max_subtree_instances`] instances is not walked; formulas over
    /// [`Limits::max_ground_atoms`] and encodings over [`Limits::max_sat_clauses`] are left out.
    /// Each is reported as [`Code::LimitExceeded`].
    pub limits: Limits,
    /// The behaviours of the runtime the tree will run in (a simulated cell's catalogue), if
    /// known: leaves it does not provide, or with the wrong number of arguments, are errors.
    pub behaviours: Option<&'a BehaviourCatalogue>,
    /// Warnings of the BT.CPP import the document came from; reported with their file
    /// positions ([`Code::ImportWarning`]).
    pub import_warnings: &'a [ImportWarning],
}

impl<'a> AnalysisInput<'a> {
    /// An input with only the document: structure and guard checks without a domain.
    pub fn new(document: &'a TreeDocument) -> Self {
        Self {
            document,
            libraries: Vec::new(),
            catalog: &NoCatalog,
            initial_state: None,
            universe: None,
            inferred_invariants: None,
            declared_invariants: Vec::new(),
            goal: None,
            limits: Limits::default(),
            behaviours: None,
            import_warnings: &[],
        }
    }
}

/// Document metadata keys starting with this declare invariants: `"invariant:one-part-held":
/// "(not (and (holding p1) (holding p2)))"` (FOL over the KB, holding in every state).
pub const INVARIANT_METADATA_PREFIX: &str = "invariant:";

/// The invariants declared in the document's metadata, and diagnostics for those that do not
/// parse.
pub fn declared_invariants(document: &TreeDocument) -> (Vec<(Formula, String)>, Vec<Diagnostic>) {
    let mut invariants = Vec::new();
    let mut problems = Vec::new();
    for (key, text) in &document.metadata {
        let Some(name) = key.strip_prefix(INVARIANT_METADATA_PREFIX) else { continue };
        match crate::logic::parse_formula(text) {
            Ok(formula) => invariants.push((formula, format!("{text} (declared invariant `{name}`)"))),
            Err(error) => {
                let tree = document.main_tree_name().unwrap_or_default().to_owned();
                let node = NodeRef { tree, node: crate::NodeId(0) };
                let message = format!("declared invariant `{name}` {text:?}: {error}");
                problems.push(Diagnostic::new(Severity::Error, Code::ConditionSyntax, message, node.clone(), vec![node]));
            }
        }
    }
    (invariants, problems)
}

/// What an analysis keeps for the next analysis of another version of the document in the same
/// world — the studio re-checks after every edit: the interned atoms and constraints and the
/// answer of every SAT query. Only the queries an edit changes (those of the edited subtrees,
/// and of the guards downstream whose context it changes) are solved again; the walk over the
/// tree itself runs again in full. The report is the one an analysis from scratch gives (each
/// query is decided on its own, in a solver holding only its constraints and the invariants
/// over their atoms). A cache is dropped when the world changes (universe, invariants, limits)
/// or when it grows past [`AnalysisCache::MAX_ENTRIES`].
#[derive(Default)]
pub struct AnalysisCache {
    kept: Option<(u64, SymbolicState)>,
    /// The walk's (empty) memo tables, whose allocations the next analysis reuses.
    memo: walk::Memo,
}

impl AnalysisCache {
    /// The largest state (constraints and atoms) kept between analyses.
    pub const MAX_ENTRIES: usize = 2_000_000;

    /// An empty cache.
    pub fn new() -> Self {
        Self::default()
    }

    /// The state for `input` (whose declared invariants include the document's): the kept one
    /// if it was built for the same world, else a new one; and the walk's memo tables.
    fn state_for(&mut self, input: &AnalysisInput<'_>, universe: Universe) -> (&mut SymbolicState, &mut walk::Memo) {
        use std::hash::{Hash as _, Hasher as _};
        let mut hasher = rustc_hash::FxHasher::default();
        universe.hash(&mut hasher);
        input.inferred_invariants.hash(&mut hasher);
        for (_, text) in &input.declared_invariants {
            text.hash(&mut hasher);
        }
        (input.limits.max_ground_atoms, input.limits.max_sat_clauses).hash(&mut hasher);
        let key = hasher.finish();
        let reusable = self.kept.as_ref().is_some_and(|(kept, state)| *kept == key && state.size() <= Self::MAX_ENTRIES);
        if !reusable {
            self.kept = None;
        }
        let (_, state) = self.kept.get_or_insert_with(|| {
            (key, SymbolicState::new(universe, input.inferred_invariants.cloned(), &input.declared_invariants, &input.limits))
        });
        (state, &mut self.memo)
    }
}

/// Runs every check and returns the diagnostics, errors first: the one document check of every
/// front end (the `umbra check` command, the studio's diagnostics, the store's publish
/// validation). Invariants declared in the document's metadata are added to
/// `input.declared_invariants`.
pub fn analyze(input: &AnalysisInput<'_>) -> Report {
    analyze_with_cache(input, &mut AnalysisCache::new())
}

/// [`analyze`], reusing what an earlier analysis in the same world kept in `cache` (and
/// keeping this one's for the next).
pub fn analyze_with_cache(input: &AnalysisInput<'_>, cache: &mut AnalysisCache) -> Report {
    sliced::run_to_end(analyze_in_slices(input, cache, None))
}

/// [`analyze`], abandoned as soon as `stop()` says so: it is asked between steps of
/// [`UNITS_PER_STEP`] units of work, so a server can give up the check of a request that timed
/// out instead of finishing it for nobody. `None` when stopped.
pub fn analyze_unless(input: &AnalysisInput<'_>, stop: impl FnMut() -> bool) -> Option<Report> {
    let mut cache = AnalysisCache::new();
    sliced::run_unless(analyze_in_slices(input, &mut cache, Some(UNITS_PER_STEP)), stop)
}

/// [`analyze_with_cache`] as a future that, with `pause_every`, is pending after that many units
/// of work (see [`UNITS_PER_STEP`]) and continues where it stopped when polled again; without
/// it, it is ready at the first poll.
async fn analyze_in_slices(input: &AnalysisInput<'_>, cache: &mut AnalysisCache, pause_every: Option<u32>) -> Report {
    let (declared, mut diagnostics) = declared_invariants(input.document);
    let owned;
    let input = if declared.is_empty() {
        input
    } else {
        let mut all = input.declared_invariants.clone();
        all.extend(declared);
        owned = AnalysisInput {
            document: input.document,
            libraries: input.libraries.clone(),
            catalog: input.catalog,
            initial_state: input.initial_state,
            universe: input.universe.clone(),
            inferred_invariants: input.inferred_invariants,
            declared_invariants: all,
            goal: input.goal,
            limits: input.limits,
            behaviours: input.behaviours,
            import_warnings: input.import_warnings,
        };
        &owned
    };
    let mut pacer = sliced::Pacer::new(pause_every);
    diagnostics.extend(structure::check(input, &mut pacer).await);
    pacer.pause().await;
    let universe = input.universe.clone().or_else(|| input.initial_state.map(Universe::from_kb)).unwrap_or_default();
    let (state, memo) = cache.state_for(input, universe);
    pacer.pause().await;
    diagnostics.extend(walk::run(input, state, &mut pacer, memo).await);
    for warning in input.import_warnings {
        let location = TextLocation { file: warning.file.clone(), at: warning.location, span: None };
        diagnostics.push(Diagnostic::in_file(Severity::Warning, Code::ImportWarning, warning.message.clone(), location));
    }
    // A subtree instance walked from two places may report the same finding twice.
    let mut seen = std::collections::BTreeSet::new();
    diagnostics.retain(|d: &Diagnostic| seen.insert((d.code, d.node.clone(), d.message.clone())));
    diagnostics.sort_by(|a, b| (a.severity, a.tree(), &a.path, a.code).cmp(&(b.severity, b.tree(), &b.path, b.code)));
    Report { diagnostics }
}
