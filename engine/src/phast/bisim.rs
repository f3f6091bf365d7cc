//! Is a PHAST tree bisimilar to an SCT (thesis Def 6.4.3–6.4.4)? Decided exactly for the finite
//! label structure, with a distinguishing trace when not.
//!
//! Both systems are deterministic given which conditions hold: the tree by its tick semantics
//! (the root fallback enters the first phase whose δ guard holds, [`crate::exec`]), the SCT by
//! the semantics of [`super::sct`]. A state is a pair (tree phase, SCT phase), starting at
//! (p₀, p₀); a step is a *valuation* of the atoms of the conditions that matter in that pair
//! (each maximal non-Boolean sub-formula — a predicate, a comparison, a quantified formula — is
//! one atom; `and`/`or`/`not`/`imply` combine them), and what a step shows is the list of SCAN
//! functions applied. The systems are bisimilar iff every reachable pair shows the same under
//! every valuation: then the reachable pairs are a bisimulation, and otherwise the first
//! difference found (breadth first: a shortest trace) distinguishes them.
//!
//! **Where the thesis's proof is loose, and what the checker does.** (1) Overlapping labels: when
//! several edges out of a phase are enabled, Theorem 1's case split (eq 6.13/6.14) does not say
//! which is taken; the tree takes its first root child, the SCT the last-listed phase (the same
//! one, after Alg 11's reversal), and the checker compares exactly that. (2) Eq 6.13 asks only
//! that *some* edge into a phase has a true label (∃pₓ), ignoring the current phase; δ nodes do
//! check it, and so does the checker. (3) Atoms are taken as independent, so a valuation that no
//! world can produce (`(> d 0.5)` true and `(> d 0.2)` false) may be the one that distinguishes —
//! the trace names the atoms so a reader can judge it. (4) Function lists equal as data show the
//! same; lists that differ as data are compared by the next pose on sampled frames, inputs and
//! scenes ([`same_motion`]), so `[identity, project_to(cup)]` equals `[project_to(cup)]`.

use std::collections::{BTreeSet, HashMap, VecDeque};
use std::fmt::Write as _;

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

use super::scan::{ScanFunction, ScanLibrary, ScanWorld, Twist, step};
use super::sct::Sct;
use crate::INITIAL_PHASE;
use crate::hash::Fnv1a;
use crate::logic::{Formula, FormulaKind, parse_formula};
use crate::tree::{LeafCall, NodeId, NodeKind, Tree, TreeDocument};

/// The most atoms one state pair may depend on (2^n valuations are tried).
pub const MAX_ATOMS: usize = 16;
/// The most steps (state pair × valuation) one check compares before it gives up.
pub const MAX_STEPS: usize = 10_000_000;
/// Samples per comparison of two function lists that differ as data.
pub const MOTION_SAMPLES: usize = 32;

/// One step of a distinguishing trace.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TraceStep {
    /// The atoms that hold in this step (the others do not).
    pub holding: Vec<String>,
    /// The tree's phase after the step and the functions it applied.
    pub tree: (String, Vec<LeafCall>),
    /// The SCT's phase after the step and the functions it applied.
    pub sct: (String, Vec<LeafCall>),
}

/// The checker's answer.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Verdict {
    /// `None`: bisimilar. Otherwise a shortest trace from (p₀, p₀) whose last step differs.
    pub counterexample: Option<Vec<TraceStep>>,
    /// Reachable (tree phase, SCT phase) pairs explored.
    pub pairs: usize,
    /// Steps (pair × valuation) compared.
    pub steps: usize,
}

impl Verdict {
    /// `true` when no trace distinguishes the two.
    pub fn is_bisimilar(&self) -> bool {
        self.counterexample.is_none()
    }

    /// The counterexample as text, one step per line (empty when bisimilar).
    pub fn describe(&self) -> String {
        let Some(trace) = &self.counterexample else { return String::new() };
        let calls = |calls: &[LeafCall]| {
            if calls.is_empty() { "nothing".to_owned() } else { calls.iter().map(ToString::to_string).collect::<Vec<_>>().join(" → ") }
        };
        let mut text = String::new();
        for (index, step) in trace.iter().enumerate() {
            let holding = if step.holding.is_empty() { "no atom holds".to_owned() } else { step.holding.join(" ") };
            let mark = if index + 1 == trace.len() { " ✗" } else { "" };
            let _ = writeln!(
                text,
                "step {}: {holding} — tree: phase {} applies {}; SCT: phase {} applies {}{mark}",
                index + 1,
                step.tree.0,
                calls(&step.tree.1),
                step.sct.0,
                calls(&step.sct.1)
            );
        }
        text
    }
}

/// Why the check could not run.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum CheckError {
    /// The tree uses a node the checker has no semantics for, or does not exist.
    #[error("tree `{tree}`{}: {message}", node.map(|node| format!(", node {node}")).unwrap_or_default())]
    Tree {
        /// The tree.
        tree: String,
        /// The node.
        node: Option<NodeId>,
        /// What is wrong.
        message: String,
    },
    /// A condition does not parse.
    #[error("condition {text:?}: {message}")]
    Condition {
        /// The formula text.
        text: String,
        /// The parser's message.
        message: String,
    },
    /// The check would compare more than [`MAX_STEPS`] steps.
    #[error("the check needs more than {MAX_STEPS} steps (phase pairs × valuations); split the activity into smaller trees")]
    TooManySteps,
    /// A state pair depends on more than [`MAX_ATOMS`] atoms.
    #[error("phases ({tree_phase}, {sct_phase}) depend on {count} atoms; the checker enumerates at most {MAX_ATOMS}")]
    TooManyAtoms {
        /// The tree's phase.
        tree_phase: String,
        /// The SCT's phase.
        sct_phase: String,
        /// How many.
        count: usize,
    },
}

/// Decides whether tree `name` of `document` and `sct` are bisimilar; `library` resolves
/// functions beyond the built-ins when two lists must be compared by motion.
pub fn check(document: &TreeDocument, name: &str, sct: &Sct, library: &ScanLibrary) -> Result<Verdict, CheckError> {
    let tree_error = |node: Option<NodeId>, message: &str| CheckError::Tree { tree: name.to_owned(), node, message: message.to_owned() };
    let tree = document.tree(name).ok_or_else(|| tree_error(None, "no such tree in the document"))?;
    let root = tree.root().ok_or_else(|| tree_error(None, "the tree is empty"))?;
    // The tree must have Fig 6.11's shape (distinct phase labels, δs under a fallback …).
    super::translate::tree_to_sct(document, name).map_err(|error| CheckError::Tree {
        tree: name.to_owned(),
        node: error.node,
        message: error.message,
    })?;
    let system = TreeSystem::new(name, tree, root)?;
    let labels: HashMap<&str, Formula> =
        sct.edges.iter().map(|edge| parse(&edge.label).map(|formula| (edge.label.as_str(), formula))).collect::<Result<_, _>>()?;

    let start = (INITIAL_PHASE.to_owned(), INITIAL_PHASE.to_owned());
    let mut pairs: Vec<Explored> = vec![(start.clone(), None)];
    let mut index_of: HashMap<PhasePair, usize> = HashMap::from([(start, 0)]);
    let mut queue = VecDeque::from([0]);
    let mut motion = MotionCache::new(library);
    let mut steps = 0;
    while let Some(current) = queue.pop_front() {
        let (tree_phase, sct_phase) = pairs[current].0.clone();
        let mut atoms = BTreeSet::new();
        system.atoms_from(&tree_phase, &mut atoms);
        for edge in sct.edges.iter().filter(|edge| edge.from == sct_phase) {
            collect_atoms(&labels[edge.label.as_str()], &mut atoms);
        }
        let atoms: Vec<String> = atoms.into_iter().collect();
        if atoms.len() > MAX_ATOMS {
            return Err(CheckError::TooManyAtoms { tree_phase, sct_phase, count: atoms.len() });
        }
        for valuation in 0u32..(1 << atoms.len()) {
            steps += 1;
            if steps > MAX_STEPS {
                return Err(CheckError::TooManySteps);
            }
            let holds = |atom: &str| atoms.iter().position(|known| known == atom).is_some_and(|bit| valuation & (1 << bit) != 0);
            let (tree_next, tree_calls) = system.step(&tree_phase, &holds);
            let sct_next = sct.next_phase(&sct_phase, &mut |label| evaluate(&labels[label], &holds)).to_owned();
            let sct_calls = sct.phase(&sct_next).map(|phase| phase.functions.clone()).unwrap_or_default();
            let step = TraceStep {
                holding: atoms.iter().enumerate().filter(|(bit, _)| valuation & (1 << bit) != 0).map(|(_, atom)| atom.clone()).collect(),
                tree: (tree_next.clone(), tree_calls),
                sct: (sct_next.clone(), sct_calls),
            };
            if !motion.same(&step.tree.1, &step.sct.1) {
                let mut trace = vec![step];
                let mut at = current;
                while let Some((parent, step)) = &pairs[at].1 {
                    trace.push(step.clone());
                    at = *parent;
                }
                trace.reverse();
                return Ok(Verdict { counterexample: Some(trace), pairs: pairs.len(), steps });
            }
            let next = (tree_next, sct_next);
            if !index_of.contains_key(&next) {
                index_of.insert(next.clone(), pairs.len());
                queue.push_back(pairs.len());
                pairs.push((next, Some((current, step))));
            }
        }
    }
    Ok(Verdict { counterexample: None, pairs: pairs.len(), steps })
}

/// (tree phase, SCT phase).
type PhasePair = (String, String);
/// An explored pair and how it was reached (the parent pair's index and that step).
type Explored = (PhasePair, Option<(usize, TraceStep)>);

fn parse(text: &str) -> Result<Formula, CheckError> {
    parse_formula(text).map_err(|error| CheckError::Condition { text: text.to_owned(), message: error.to_string() })
}

/// Adds the atoms of `formula` (its maximal non-Boolean sub-formulas, as text).
fn collect_atoms(formula: &Formula, atoms: &mut BTreeSet<String>) {
    match &formula.kind {
        FormulaKind::And(items) | FormulaKind::Or(items) => items.iter().for_each(|item| collect_atoms(item, atoms)),
        FormulaKind::Not(inner) => collect_atoms(inner, atoms),
        FormulaKind::Imply(premise, conclusion) => {
            collect_atoms(premise, atoms);
            collect_atoms(conclusion, atoms);
        }
        _ => {
            atoms.insert(formula.to_string());
        }
    }
}

/// `formula` under the valuation `holds` of its atoms.
fn evaluate(formula: &Formula, holds: &dyn Fn(&str) -> bool) -> bool {
    match &formula.kind {
        FormulaKind::And(items) => items.iter().all(|item| evaluate(item, holds)),
        FormulaKind::Or(items) => items.iter().any(|item| evaluate(item, holds)),
        FormulaKind::Not(inner) => !evaluate(inner, holds),
        FormulaKind::Imply(premise, conclusion) => !evaluate(premise, holds) || evaluate(conclusion, holds),
        _ => holds(&formula.to_string()),
    }
}

/// The tree as the checker runs it: the node kinds of PHAST trees (fallbacks, sequences, δ
/// nodes, condition formulas, SCANs), evaluated as the executor ticks them — nothing in them
/// returns RUNNING, so each tick starts afresh.
struct TreeSystem<'t> {
    tree: &'t Tree,
    root: NodeId,
    /// Per root child, the phase it stands for (its label, or p₀; see `Executor::phase`).
    phases: Vec<String>,
    formulas: HashMap<NodeId, Formula>,
}

impl<'t> TreeSystem<'t> {
    fn new(name: &str, tree: &'t Tree, root: NodeId) -> Result<Self, CheckError> {
        let mut formulas = HashMap::new();
        for id in tree.depth_first(root) {
            let Some(node) = tree.get(id) else { continue };
            match &node.kind {
                NodeKind::Fallback { .. } | NodeKind::Sequence { .. } | NodeKind::Delta { .. } | NodeKind::SharedControl(_) => {}
                NodeKind::Condition { formula } => {
                    formulas.insert(id, parse(formula)?);
                }
                other => {
                    return Err(CheckError::Tree {
                        tree: name.to_owned(),
                        node: Some(id),
                        message: format!(
                            "a {} node: the checker knows the nodes of PHAST trees (fallback, sequence, δ, condition, SCAN)",
                            other.type_name()
                        ),
                    });
                }
            }
        }
        let phases = tree
            .children(root)
            .iter()
            .map(|&child| super::phase_of_label(tree.get(child).and_then(|node| node.label.as_deref())).unwrap_or(INITIAL_PHASE).to_owned())
            .collect();
        Ok(Self { tree, root, phases, formulas })
    }

    /// Adds the atoms of every condition that may be evaluated in phase `phase`: those under a
    /// δ of that phase and those under no δ.
    fn atoms_from(&self, phase: &str, atoms: &mut BTreeSet<String>) {
        let mut stack = vec![(self.root, true)];
        while let Some((id, live)) = stack.pop() {
            let Some(node) = self.tree.get(id) else { continue };
            let live = match &node.kind {
                NodeKind::Delta { phase: waits_for } => live && waits_for == phase,
                _ => live,
            };
            if live && let Some(formula) = self.formulas.get(&id) {
                collect_atoms(formula, atoms);
            }
            stack.extend(node.children().iter().map(|&child| (child, live)));
        }
    }

    /// One tick from `phase` under `holds`: the phase after it and the SCANs ticked, in order.
    fn step(&self, phase: &str, holds: &dyn Fn(&str) -> bool) -> (String, Vec<LeafCall>) {
        let mut calls = Vec::new();
        let mut entered = None;
        for (position, &child) in self.tree.children(self.root).iter().enumerate() {
            if self.tick(child, phase, holds, &mut calls) {
                entered = Some(position);
                break;
            }
        }
        let next = entered.map_or(INITIAL_PHASE, |position| self.phases[position].as_str());
        (next.to_owned(), calls)
    }

    /// Ticks `id`: `true` for SUCCESS. SCANs ticked are appended to `calls`.
    fn tick(&self, id: NodeId, phase: &str, holds: &dyn Fn(&str) -> bool, calls: &mut Vec<LeafCall>) -> bool {
        let Some(node) = self.tree.get(id) else { return false };
        match &node.kind {
            NodeKind::Fallback { .. } => node.children().iter().any(|&child| self.tick(child, phase, holds, calls)),
            NodeKind::Sequence { .. } => node.children().iter().all(|&child| self.tick(child, phase, holds, calls)),
            NodeKind::Delta { phase: waits_for } => {
                waits_for == phase && node.children().first().is_some_and(|&child| self.tick(child, phase, holds, calls))
            }
            NodeKind::Condition { .. } => self.formulas.get(&id).is_some_and(|formula| evaluate(formula, holds)),
            NodeKind::SharedControl(call) => {
                calls.push(call.clone());
                true
            }
            _ => false,
        }
    }
}

/// Compares function lists by the motion they produce, remembering verdicts.
struct MotionCache<'l> {
    library: &'l ScanLibrary,
    known: HashMap<(Vec<LeafCall>, Vec<LeafCall>), bool>,
}

impl<'l> MotionCache<'l> {
    fn new(library: &'l ScanLibrary) -> Self {
        Self { library, known: HashMap::new() }
    }

    fn same(&mut self, a: &[LeafCall], b: &[LeafCall]) -> bool {
        if a == b {
            return true;
        }
        let key = (a.to_vec(), b.to_vec());
        if let Some(&same) = self.known.get(&key) {
            return same;
        }
        let same = same_motion(a, b, self.library, MOTION_SAMPLES);
        self.known.insert(key, same);
        same
    }
}

/// `true` if the function lists `a` and `b` move the frame to the same pose (within 1e-9 m and
/// rad) on `samples` seeded random frames, inputs and scenes (named points and axes); a list
/// with a function the library does not know is the same only as data.
pub fn same_motion(a: &[LeafCall], b: &[LeafCall], library: &ScanLibrary, samples: usize) -> bool {
    let resolve = |calls: &[LeafCall]| calls.iter().map(|call| ScanFunction::from_call(call, library)).collect::<Result<Vec<_>, _>>();
    let (Ok(first), Ok(second)) = (resolve(a), resolve(b)) else { return a == b };
    (0..samples as u64).all(|sample| {
        let scene = SampledScene { sample };
        let frame = scene.pose();
        let input = Twist::new(scene.vector("input linear", 0.5), scene.vector("input angular", 1.0));
        let (one, other) = (step(&first, input, frame, 0.01, &scene), step(&second, input, frame, 0.01, &scene));
        (one.translation.vector - other.translation.vector).norm() < 1e-9 && one.rotation.angle_to(&other.rotation) < 1e-9
    })
}

/// A scene whose every named point and axis is a seeded pseudo-random vector.
struct SampledScene {
    sample: u64,
}

impl SampledScene {
    /// A vector with coordinates in ±`scale`, fixed for (`name`, sample).
    fn vector(&self, name: &str, scale: f64) -> Vector3<f64> {
        let mut hash = Fnv1a::new();
        hash.write(name.as_bytes());
        hash.write(&self.sample.to_le_bytes());
        let mut state = hash.finish();
        Vector3::from_fn(|_, _| {
            state = splitmix64(state);
            #[allow(clippy::cast_precision_loss)] // 53 random bits of a u64, exactly representable
            let unit = (state >> 11) as f64 / (1u64 << 53) as f64;
            (unit * 2.0 - 1.0) * scale
        })
    }

    fn pose(&self) -> Isometry3<f64> {
        let rotation = UnitQuaternion::from_scaled_axis(self.vector("frame rotation", 3.0));
        Isometry3::from_parts(Translation3::from(self.vector("frame position", 1.0)), rotation)
    }
}

impl ScanWorld for SampledScene {
    fn point(&self, name: &str) -> Option<Point3<f64>> {
        Some(Point3::from(self.vector(&format!("point {name}"), 1.0)))
    }

    fn axis(&self, name: &str) -> Option<Vector3<f64>> {
        Some(self.vector(&format!("axis {name}"), 1.0))
    }
}

fn splitmix64(state: u64) -> u64 {
    let mut z = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}
