//! PHAST trees and Shared Control Templates (thesis §6.4): the SCAN functions' properties, the
//! SCT file, Alg 11 ∘ Alg 12 = id on random SCTs, Alg 12 ∘ Alg 11 = id up to bisimulation on
//! random trees, and the bisimulation checker judged against an independent oracle — the real
//! executor and the SCT semantics simulated under every valuation sequence for k steps.

#![allow(clippy::unwrap_used)]

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use proptest::prelude::*;
use umbra_engine::exec::{BehaviorRegistry, Executor, LeafContext, SharedControlFunction};
use umbra_engine::phast::bisim::{check, same_motion};
use umbra_engine::phast::scan::{ScanFunction, ScanLibrary, ScanState, ScanWorld, Twist, step};
use umbra_engine::phast::sct::{Edge, Phase, Sct, SctError};
use umbra_engine::phast::translate::{sct_to_tree, tree_to_sct};
use umbra_engine::tree::LeafCall;
use umbra_engine::tree::build::{NodeSpec, decorate, fallback, sequence};
use umbra_engine::{INITIAL_PHASE, KnowledgeBase, Limits, NodeKind, TreeDocument};

// ---------------------------------------------------------------------------------------------
// SCAN functions.

#[derive(Debug)]
struct Scene {
    target: Point3<f64>,
    pivot: Point3<f64>,
    axis: Vector3<f64>,
}

impl ScanWorld for Scene {
    fn point(&self, name: &str) -> Option<Point3<f64>> {
        match name {
            "target" => Some(self.target),
            "pivot" => Some(self.pivot),
            _ => None,
        }
    }

    fn axis(&self, name: &str) -> Option<Vector3<f64>> {
        (name == "axis").then_some(self.axis)
    }
}

fn function(name: &str, args: &[&str]) -> ScanFunction {
    ScanFunction::from_call(&LeafCall::new(name, args), &ScanLibrary::new()).unwrap()
}

fn vector(range: f64) -> impl Strategy<Value = Vector3<f64>> {
    (-range..range, -range..range, -range..range).prop_map(|(x, y, z)| Vector3::new(x, y, z))
}

fn pose() -> impl Strategy<Value = Isometry3<f64>> {
    (vector(1.0), vector(3.0))
        .prop_map(|(position, rotation)| Isometry3::from_parts(Translation3::from(position), UnitQuaternion::from_scaled_axis(rotation)))
}

fn twist() -> impl Strategy<Value = Twist> {
    (vector(0.5), vector(2.0)).prop_map(|(linear, angular)| Twist::new(linear, angular))
}

fn scene() -> impl Strategy<Value = Scene> {
    (vector(1.0), vector(1.0), vector(1.0))
        .prop_filter("a usable axis", |(_, _, axis)| axis.norm() > 1e-3)
        .prop_map(|(target, pivot, axis)| Scene { target: Point3::from(target), pivot: Point3::from(pivot), axis })
}

proptest! {
    /// Eq 6.17 corrected is a projection: applying it again changes nothing.
    #[test]
    fn projection_onto_the_line_is_idempotent(frame in pose(), input in twist(), scene in scene()) {
        let project = function("project_to", &["target"]);
        let once = project.apply(ScanState::new(frame, input, 0.01), &scene);
        let twice = project.apply(once, &scene);
        prop_assert!((once.command.linear_m_per_s - twice.command.linear_m_per_s).norm() < 1e-12);
        // And the frame moves along the line to the target only.
        let here = frame.translation.vector;
        let moved = once.finish().translation.vector - here;
        let direction = (scene.target.coords - here).normalize();
        prop_assert!((moved - direction * moved.dot(&direction)).norm() < 1e-12);
    }

    /// Eq 6.18/6.19 corrected is a rotation about the pivot: the frame keeps its distance to it.
    #[test]
    fn rotating_about_a_point_keeps_the_distance_to_it(frame in pose(), input in twist(), scene in scene()) {
        let rotate = function("rotate_around", &["pivot", "axis"]);
        let next = step(&[rotate], input, frame, 0.05, &scene);
        let before = (frame.translation.vector - scene.pivot.coords).norm();
        let after = (next.translation.vector - scene.pivot.coords).norm();
        prop_assert!((before - after).abs() < 1e-9, "{before} vs {after}");
        // By the angular command's component along the normalised axis.
        let axis = scene.axis.normalize();
        let angle = input.angular_rad_per_s.dot(&axis) * 0.05;
        prop_assert!(((next.rotation * frame.rotation.inverse()).angle() - angle.abs()).abs() < 1e-9);
    }

    /// Eq 6.12: the functions of a phase compose in order, and the order matters.
    #[test]
    fn composition_order_matters(frame in pose(), input in twist(), scene in scene()) {
        prop_assume!(input.angular_rad_per_s.dot(&scene.axis.normalize()).abs() > 0.05);
        let (scale, rotate) = (function("scale", &["2"]), function("rotate_around", &["pivot", "axis"]));
        let scaled_first = step(&[scale.clone(), rotate.clone()], input, frame, 0.05, &scene);
        let rotated_first = step(&[rotate, scale], input, frame, 0.05, &scene);
        prop_assert!(scaled_first.rotation.angle_to(&rotated_first.rotation) > 1e-6);
        // Scaling before a rotation doubles its angle; after it there is nothing left to scale.
        let double = step(&[function("rotate_around", &["pivot", "axis"])], Twist::new(input.linear_m_per_s, input.angular_rad_per_s * 2.0), frame, 0.05, &scene);
        prop_assert!(scaled_first.rotation.angle_to(&double.rotation) < 1e-9);
    }

    /// 𝓘 moves the frame by the input over the step; restricting to all axes is 𝓘.
    #[test]
    fn identity_applies_the_input(frame in pose(), input in twist(), scene in scene()) {
        let moved = step(&[function("identity", &[])], input, frame, 0.02, &scene);
        prop_assert!((moved.translation.vector - frame.translation.vector - input.linear_m_per_s * 0.02).norm() < 1e-12);
        let all = step(&[function("restrict_axes", &["x y z rx ry rz"])], input, frame, 0.02, &scene);
        prop_assert!((all.translation.vector - moved.translation.vector).norm() < 1e-12);
        prop_assert!(all.rotation.angle_to(&moved.rotation) < 1e-12);
    }
}

#[test]
fn bad_scan_calls_say_what_was_expected() {
    let library = ScanLibrary::new();
    let error = |name: &str, args: &[&str]| ScanFunction::from_call(&LeafCall::new(name, args), &library).unwrap_err();
    assert!(error("restrict_axes", &["x w"]).contains("`w` is not an axis"));
    assert!(error("rotate_around", &["neck"]).contains("the pivot point and the axis"));
    assert!(error("scale", &["fast"]).contains("`fast` is not a finite number"));
    assert!(error("wobble", &[]).contains("known: identity, restrict_axes"));
}

#[test]
fn more_functions_can_be_registered() {
    struct Freeze;
    impl umbra_engine::phast::scan::CustomScan for Freeze {
        fn apply(&self, state: ScanState, _world: &dyn ScanWorld) -> ScanState {
            ScanState { command: Twist::zero(), ..state }
        }
    }
    let mut library = ScanLibrary::new();
    library.register("freeze", |args| if args.is_empty() { Ok(std::rc::Rc::new(Freeze)) } else { Err("freeze takes nothing".to_owned()) });
    let freeze = ScanFunction::from_call(&LeafCall::new("freeze", &[]), &library).unwrap();
    let frame = Isometry3::translation(0.1, 0.2, 0.3);
    let scene = Scene { target: Point3::origin(), pivot: Point3::origin(), axis: Vector3::z() };
    assert_eq!(step(&[freeze], Twist::new(Vector3::x(), Vector3::y()), frame, 0.1, &scene), frame);
    assert!(library.names().contains(&"freeze"));
}

// ---------------------------------------------------------------------------------------------
// The SCT file and the translations.

fn pouring() -> TreeDocument {
    umbra_engine::format::json::from_json(include_str!("../../assets/trees/cells/pouring_phast.json")).unwrap()
}

#[test]
fn alg_11_translates_the_pouring_tree_of_fig_6_13() {
    let document = pouring();
    let name = document.main_tree_name().unwrap().to_owned();
    let sct = tree_to_sct(&document, &name).unwrap();
    let names: Vec<&str> = sct.phases.iter().map(|phase| phase.name.as_str()).collect();
    // p₀ first, then the root's children reversed: the last phase has the highest priority.
    assert_eq!(names, [INITIAL_PHASE, "approach", "t", "b", "n"]);
    assert!(sct.phase(INITIAL_PHASE).unwrap().functions.is_empty(), "the tree has no fall-back child");
    assert_eq!(sct.phase("t").unwrap().functions, [LeafCall::new("project_to", &["cup"])]);
    let edge = |from: &str, to: &str| sct.edges.iter().filter(|edge| edge.from == from && edge.to == to).count();
    assert_eq!(
        (edge("p0", "approach"), edge("approach", "t"), edge("t", "t"), edge("t", "b"), edge("b", "n"), edge("n", "n")),
        (1, 1, 1, 1, 1, 1)
    );
    // Alg 12 gives back a tree bisimilar to the shipped one.
    let again = sct_to_tree(&sct);
    assert!(check(&document, &name, &sct, &ScanLibrary::new()).unwrap().is_bisimilar());
    assert!(check(&again, again.main_tree_name().unwrap(), &sct, &ScanLibrary::new()).unwrap().is_bisimilar());
    // The file round-trips.
    assert_eq!(Sct::from_json(&sct.to_json(), &Limits::default()).unwrap(), sct);
}

#[test]
fn bad_sct_files_are_refused_with_the_reason() {
    let read = |text: &str| Sct::from_json(text, &Limits::default()).unwrap_err().to_string();
    assert!(read("{").contains("line 1"));
    assert!(read(r#"{"format": "umbra-tree", "format_version": 1, "phases": []}"#).contains("expected `\"format\": \"umbra-sct\"`"));
    assert!(read(r#"{"format": "umbra-sct", "format_version": 9, "phases": []}"#).contains("newer"));
    assert!(read(r#"{"format": "umbra-sct", "format_version": 1, "phases": [{"name": "t"}]}"#).contains("initial phase `p0` is missing"));
    let edges = |edges: &str| {
        format!(r#"{{"format": "umbra-sct", "format_version": 1, "phases": [{{"name": "p0"}}, {{"name": "t"}}], "edges": [{edges}]}}"#)
    };
    assert!(read(&edges(r#"{"from": "p0", "label": "(a)", "to": "x"}"#)).contains("edge 1 (p0 → x): `x` is not a phase"));
    assert!(read(&edges(r#"{"from": "t", "label": "(a)", "to": "p0"}"#)).contains("no edge may enter the initial phase"));
    assert!(read(&edges(r#"{"from": "p0", "label": "(a", "to": "t"}"#)).contains("edge 1 (p0 → t): label"));
    assert!(
        read(r#"{"format": "umbra-sct", "format_version": 1, "phases": [{"name": "p0"}], "edge": []}"#).contains("unknown field `edge`")
    );
    let typo = Sct::from_json(
        r#"{"format": "umbra-sct", "format_version": 1, "phases": [{"name": "p0", "functions": [{"name": "projct_to", "args": ["cup"]}]}]}"#,
        &Limits::default(),
    )
    .unwrap();
    let error = typo.check_functions(&ScanLibrary::new()).unwrap_err().to_string();
    assert!(error.contains("phase `p0`, function `projct_to(cup)`: `projct_to` is not a shared-control function"), "{error}");
    let limits = Limits { max_file_bytes: 10, ..Limits::default() };
    assert!(matches!(Sct::from_json(&edges(""), &limits), Err(SctError::Limit(_))));
}

/// A labelled SCAN as the root's last child is a phase of its own, as the executor sees it —
/// so Alg 11 refuses it (a phase needs δ guards) rather than calling it p₀.
#[test]
fn a_labelled_last_scan_is_not_the_fall_back_phase() {
    let guarded = sequence([
        fallback([decorate(
            NodeKind::Delta { phase: INITIAL_PHASE.to_owned() },
            NodeSpec::new(NodeKind::Condition { formula: "(a0)".to_owned() }),
        )]),
        scan("identity", &[]),
    ])
    .label("approach");
    let labelled = TreeDocument::single("T", fallback([guarded.clone(), scan("identity", &[]).label("direct")]).build());
    assert!(tree_to_sct(&labelled, "T").unwrap_err().to_string().contains("must be a sequence"));
    let unlabelled = TreeDocument::single("T", fallback([guarded, scan("identity", &[])]).build());
    let sct = tree_to_sct(&unlabelled, "T").unwrap();
    assert_eq!(sct.phase(INITIAL_PHASE).unwrap().functions, [LeafCall::new("identity", &[])]);
    assert!(check(&unlabelled, "T", &sct, &ScanLibrary::new()).unwrap().is_bisimilar());
}

#[test]
fn alg_11_refuses_what_is_not_a_phast_tree() {
    let not_phast = TreeDocument::single("T", sequence([NodeSpec::new(NodeKind::SharedControl(LeafCall::new("identity", &[])))]).build());
    assert!(tree_to_sct(&not_phast, "T").unwrap_err().to_string().contains("root must be a fallback"));
    let unlabelled = TreeDocument::single("T", fallback([sequence([fallback([])]), scan("identity", &[])]).build());
    assert!(tree_to_sct(&unlabelled, "T").unwrap_err().to_string().contains("needs a label"));
}

// ---------------------------------------------------------------------------------------------
// Random SCTs and trees.

const ATOMS: [&str; 2] = ["(a0)", "(a1)"];
const LABELS: [&str; 6] = ["(a0)", "(a1)", "(not (a0))", "(and (a0) (a1))", "(or (a0) (a1))", "(and)"];
const FUNCTIONS: [(&str, &[&str]); 5] =
    [("identity", &[]), ("scale", &["2"]), ("restrict_axes", &["x"]), ("restrict_axes", &["y rz"]), ("project_to", &["target"])];

fn scan(name: &str, args: &[&str]) -> NodeSpec {
    NodeSpec::new(NodeKind::SharedControl(LeafCall::new(name, args)))
}

/// An SCT of p₀ and up to `extra` phases, with random edges, labels and functions.
fn random_sct(extra: usize, labels: usize) -> impl Strategy<Value = Sct> {
    (1..=extra).prop_flat_map(move |count| {
        let names: Vec<String> = std::iter::once(INITIAL_PHASE.to_owned()).chain((1..=count).map(|i| format!("q{i}"))).collect();
        let functions = proptest::collection::vec(proptest::collection::vec(0..FUNCTIONS.len(), 0..3), count + 1);
        // An edge into every phase (a phase without one is refused), then more at random.
        let entries = proptest::collection::vec((0..=count, 0..labels), count);
        let edges = proptest::collection::vec((0..=count, 1..=count, 0..labels), 0..=count + 1);
        (Just(names), functions, entries, edges).prop_map(|(names, functions, entries, edges)| {
            let edges = entries.into_iter().enumerate().map(|(to, (from, label))| (from, to + 1, label)).chain(edges);
            let phases = names
                .iter()
                .zip(functions)
                .map(|(name, picks)| Phase {
                    name: name.clone(),
                    functions: picks.into_iter().map(|pick| LeafCall::new(FUNCTIONS[pick].0, FUNCTIONS[pick].1)).collect(),
                })
                .collect();
            let mut sct = Sct { name: "Random".to_owned(), phases, edges: Vec::new() };
            for (from, to, label) in edges {
                let edge = Edge { from: names[from].clone(), label: LABELS[label].to_owned(), to: names[to].clone() };
                if !sct.edges.contains(&edge) {
                    sct.edges.push(edge);
                }
            }
            sct
        })
    })
}

/// What Alg 12's tree is normalised to when read back: edges grouped by target phase in phase
/// order (the tree keeps each phase's δs together).
fn grouped(sct: &Sct) -> Sct {
    let mut edges = Vec::new();
    for phase in &sct.phases {
        edges.extend(sct.edges.iter().filter(|edge| edge.to == phase.name).cloned());
    }
    Sct { edges, ..sct.clone() }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1000, ..ProptestConfig::default() })]

    /// Alg 11 ∘ Alg 12 = id: an SCT through a tree and back is the same data, up to the order of
    /// E (a set; the tree keeps each phase's incoming edges together).
    #[test]
    fn alg_11_after_alg_12_is_the_identity(sct in random_sct(4, LABELS.len())) {
        sct.validate().unwrap();
        let document = sct_to_tree(&sct);
        let back = tree_to_sct(&document, document.main_tree_name().unwrap()).unwrap();
        prop_assert_eq!(back, grouped(&sct));
    }
}

// ---------------------------------------------------------------------------------------------
// The oracle: the real executor and the SCT semantics under every valuation sequence.

/// The world of the oracle's executor: the SCANs ticked this tick, in order.
#[derive(Default)]
struct Log {
    calls: Vec<LeafCall>,
}

struct Record(LeafCall);

impl SharedControlFunction<Log> for Record {
    fn apply(&mut self, ctx: &mut LeafContext<'_, Log>) {
        ctx.world.calls.push(self.0.clone());
    }
}

fn oracle_registry() -> BehaviorRegistry<Log> {
    let mut registry = BehaviorRegistry::new();
    for (name, _) in FUNCTIONS {
        registry.register_shared_control(name, |call| Ok(Box::new(Record(call.clone())) as Box<dyn SharedControlFunction<Log>>));
    }
    registry
}

fn set_valuation(kb: &mut KnowledgeBase, valuation: usize) {
    for (bit, atom) in ATOMS.iter().enumerate() {
        let predicate = atom.trim_matches(['(', ')']);
        if valuation & (1 << bit) != 0 { kb.assert_atom(predicate, &[]) } else { kb.retract_atom(predicate, &[]) }
    }
}

/// Runs tree and SCT side by side on a KB whose atoms follow valuations, step by step.
struct SideBySide<'a> {
    sct: &'a Sct,
    kb: KnowledgeBase,
    executor: Executor<Log>,
    labels: Vec<(String, umbra_engine::logic::CompiledFormula)>,
    library: ScanLibrary,
}

impl<'a> SideBySide<'a> {
    fn new(document: &TreeDocument, sct: &'a Sct) -> Self {
        let mut kb = KnowledgeBase::new();
        let executor = Executor::new(document, &oracle_registry(), &mut kb).unwrap();
        let labels = sct
            .labels()
            .into_iter()
            .map(|label| {
                let formula = umbra_engine::logic::parse_formula(label).unwrap();
                (label.to_owned(), umbra_engine::logic::CompiledFormula::compile(&formula, label, &mut kb).unwrap())
            })
            .collect();
        Self { sct, kb, executor, labels, library: ScanLibrary::new() }
    }

    /// The first step of `valuations` at which the two apply different motions.
    fn first_difference(&mut self, valuations: impl IntoIterator<Item = usize>) -> Option<usize> {
        let mut log = Log::default();
        self.executor.reset(&mut self.kb, &mut log);
        let mut phase = INITIAL_PHASE.to_owned();
        for (at, valuation) in valuations.into_iter().enumerate() {
            set_valuation(&mut self.kb, valuation);
            log.calls.clear();
            self.executor.tick(&mut self.kb, &mut log);
            let (kb, labels) = (&self.kb, &mut self.labels);
            let mut holds =
                |label: &str| labels.iter_mut().find(|(text, _)| text == label).is_some_and(|(_, formula)| formula.evaluate(kb));
            phase = self.sct.next_phase(&phase, &mut holds).to_owned();
            let applied = &self.sct.phase(&phase).unwrap().functions;
            if !same_motion(&log.calls, applied, &self.library, 8) {
                return Some(at + 1);
            }
        }
        None
    }
}

/// The oracle: the first step at which tree and SCT apply different motions over every
/// valuation sequence of `depth` steps (`None`: none within `depth`).
fn oracle(document: &TreeDocument, sct: &Sct, depth: u32) -> Option<usize> {
    let valuations = 1usize << ATOMS.len();
    let mut runs = SideBySide::new(document, sct);
    (0..valuations.pow(depth))
        .filter_map(|sequence| runs.first_difference((0..depth).map(|at| (sequence / valuations.pow(at)) % valuations)))
        .min()
}

/// Replays a checker's trace through the executor: the first step that differs.
fn replay(document: &TreeDocument, sct: &Sct, trace: &[umbra_engine::phast::bisim::TraceStep]) -> Option<usize> {
    let valuation = |holding: &[String]| {
        ATOMS.iter().enumerate().filter(|(_, atom)| holding.iter().any(|held| held == *atom)).map(|(bit, _)| 1 << bit).sum()
    };
    SideBySide::new(document, sct).first_difference(trace.iter().map(|step| valuation(&step.holding)))
}

/// Variants of Alg 12's tree that are not its normal form.
#[derive(Clone, Copy, Debug)]
enum Mutation {
    None,
    SwapFirstTwoPhases,
    ScanBeforeGuard,
    DropFallBack,
    RetargetFirstDelta,
}

fn mutate(document: &TreeDocument, mutation: Mutation) -> TreeDocument {
    let sct = tree_to_sct(document, document.main_tree_name().unwrap()).unwrap();
    let mut phases: Vec<NodeSpec> = Vec::new();
    for (index, phase) in sct.phases.iter().enumerate().rev().filter(|(_, phase)| phase.name != INITIAL_PHASE) {
        let deltas = sct.edges.iter().filter(|edge| edge.to == phase.name).enumerate().map(|(position, edge)| {
            let from = match mutation {
                Mutation::RetargetFirstDelta if index == sct.phases.len() - 1 && position == 0 => {
                    if edge.from == INITIAL_PHASE {
                        phase.name.clone()
                    } else {
                        INITIAL_PHASE.to_owned()
                    }
                }
                _ => edge.from.clone(),
            };
            decorate(NodeKind::Delta { phase: from }, NodeSpec::new(NodeKind::Condition { formula: edge.label.clone() }))
        });
        let mut steps: Vec<NodeSpec> = vec![fallback(deltas)];
        if matches!(mutation, Mutation::ScanBeforeGuard) && index == sct.phases.len() - 1 {
            steps.insert(0, scan("scale", &["2"]));
        }
        steps.extend(phase.functions.iter().map(|call| scan(&call.name, &call.args.iter().map(String::as_str).collect::<Vec<_>>())));
        phases.push(sequence(steps).label(phase.name.clone()));
    }
    if matches!(mutation, Mutation::SwapFirstTwoPhases) && phases.len() >= 2 {
        phases.swap(0, 1);
    }
    let initial = sct.phase(INITIAL_PHASE).unwrap();
    if !initial.functions.is_empty() && !matches!(mutation, Mutation::DropFallBack) {
        phases.push(
            sequence(initial.functions.iter().map(|call| scan(&call.name, &call.args.iter().map(String::as_str).collect::<Vec<_>>())))
                .label(INITIAL_PHASE),
        );
    }
    TreeDocument::single("Mutated", fallback(phases).build())
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        Just(Mutation::None),
        Just(Mutation::SwapFirstTwoPhases),
        Just(Mutation::ScanBeforeGuard),
        Just(Mutation::DropFallBack),
        Just(Mutation::RetargetFirstDelta),
    ]
}

/// The oracle looks this many steps ahead.
const DEPTH: u32 = 3;

fn agree(document: &TreeDocument, sct: &Sct) -> Result<(), TestCaseError> {
    let name = document.main_tree_name().unwrap();
    let verdict = match check(document, name, sct, &ScanLibrary::new()) {
        Ok(verdict) => verdict,
        // Only a tree without Fig 6.11's shape is refused, and Alg 11 refuses it too.
        Err(error) => {
            prop_assert!(tree_to_sct(document, name).is_err(), "{error}");
            return Ok(());
        }
    };
    let found = oracle(document, sct, DEPTH);
    match (&verdict.counterexample, found) {
        (None, None) => Ok(()),
        (Some(trace), found) => {
            // The checker's trace is real — the executor differs exactly at its last step — and a
            // shortest one.
            prop_assert_eq!(replay(document, sct, trace), Some(trace.len()), "{}", verdict.describe());
            match found {
                Some(depth) => prop_assert_eq!(trace.len(), depth, "{}", verdict.describe()),
                None => {
                    prop_assert!(
                        trace.len() > DEPTH as usize,
                        "the oracle found no difference in {} steps:\n{}",
                        DEPTH,
                        verdict.describe()
                    );
                }
            }
            Ok(())
        }
        (None, Some(depth)) => Err(TestCaseError::fail(format!("the checker says bisimilar; the oracle differs at step {depth}"))),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    /// Alg 12 ∘ Alg 11 = id up to bisimulation on trees (Alg 12's normal form and mutations of
    /// it), and the checker's verdict agrees with the oracle on every one.
    #[test]
    fn the_checker_agrees_with_the_oracle_on_mutated_pairs(sct in random_sct(3, 4), mutation in mutation()) {
        let tree = mutate(&sct_to_tree(&sct), mutation);
        agree(&tree, &sct)?;
        // The tree against its own translation: always bisimilar (Alg 12 ∘ Alg 11 = id up to ~).
        // A SCAN before the guards is not the shape of Fig 6.11: Alg 11 refuses it.
        let own = match tree_to_sct(&tree, "Mutated") {
            Ok(own) => own,
            Err(error) => {
                prop_assert!(matches!(mutation, Mutation::ScanBeforeGuard), "{error}");
                return Ok(());
            }
        };
        prop_assert!(check(&tree, "Mutated", &own, &ScanLibrary::new()).unwrap().is_bisimilar());
        let again = sct_to_tree(&own);
        prop_assert!(check(&again, again.main_tree_name().unwrap(), &own, &ScanLibrary::new()).unwrap().is_bisimilar());
        agree(&tree, &own)?;
    }

    /// Unrelated random pairs: mostly not bisimilar; the checker and the oracle agree.
    #[test]
    fn the_checker_agrees_with_the_oracle_on_random_pairs(first in random_sct(3, 4), second in random_sct(3, 4)) {
        agree(&sct_to_tree(&first), &second)?;
    }
}

/// p0 (𝓘) and t (`project_to(target)`), entered on `(a0)` and kept while `stay` holds.
fn two_phases(stay: &str) -> Sct {
    Sct {
        name: "Two".to_owned(),
        phases: vec![
            Phase { name: INITIAL_PHASE.to_owned(), functions: vec![LeafCall::new("identity", &[])] },
            Phase { name: "t".to_owned(), functions: vec![LeafCall::new("project_to", &["target"])] },
        ],
        edges: vec![
            Edge { from: INITIAL_PHASE.to_owned(), label: "(a0)".to_owned(), to: "t".to_owned() },
            Edge { from: "t".to_owned(), label: stay.to_owned(), to: "t".to_owned() },
        ],
    }
}

#[test]
fn a_counterexample_names_the_atoms_and_phases_that_differ() {
    let sct = two_phases("(a1)");
    let tree = mutate(&sct_to_tree(&sct), Mutation::RetargetFirstDelta);
    let verdict = check(&tree, "Mutated", &sct, &ScanLibrary::new()).unwrap();
    assert!(!verdict.is_bisimilar());
    let text = verdict.describe();
    assert!(text.contains("step 1: (a0)"), "{text}");
    assert!(text.contains("tree: phase p0 applies identity"), "{text}");
    assert!(text.contains("SCT: phase t applies project_to(target) ✗"), "{text}");
}

/// The mutated pairs above are not all trivially alike: over 300 deterministic samples both
/// verdicts occur for the mutations that can be harmless, a SCAN ticked before the guards is
/// refused (not a PHAST tree), and counterexamples of several lengths occur.
#[test]
fn mutated_pairs_give_both_verdicts() {
    use proptest::strategy::ValueTree as _;
    use proptest::test_runner::TestRunner;
    let mut runner = TestRunner::deterministic();
    let mut verdicts = std::collections::BTreeMap::<String, (usize, usize)>::new();
    let mut lengths = std::collections::BTreeSet::new();
    for _ in 0..300 {
        let sct = random_sct(3, 4).new_tree(&mut runner).unwrap().current();
        let mutation = mutation().new_tree(&mut runner).unwrap().current();
        let tree = mutate(&sct_to_tree(&sct), mutation);
        let entry = verdicts.entry(format!("{mutation:?}")).or_default();
        let Ok(verdict) = check(&tree, "Mutated", &sct, &ScanLibrary::new()) else {
            // A SCAN before the guards is not Fig 6.11's shape: the checker refuses the tree.
            assert!(matches!(mutation, Mutation::ScanBeforeGuard), "{mutation:?} refused");
            entry.1 += 1;
            continue;
        };
        if let Some(trace) = &verdict.counterexample {
            entry.1 += 1;
            lengths.insert(trace.len());
        } else {
            entry.0 += 1;
        }
    }
    assert_eq!(verdicts["None"].1, 0, "Alg 12's own tree is always bisimilar: {verdicts:?}");
    assert_eq!(verdicts["ScanBeforeGuard"].0, 0, "{verdicts:?}");
    for mutation in ["SwapFirstTwoPhases", "DropFallBack", "RetargetFirstDelta"] {
        let (same, different) = verdicts[mutation];
        assert!(same > 0 && different > 0, "{mutation}: {same} bisimilar, {different} not");
    }
    assert!(lengths.len() >= 2, "counterexample lengths {lengths:?}");
}

/// A PHAST tree that keeps its SCT (`umbra:sct`) is checked against it by the analysis: no
/// finding while they are bisimilar, a warning with the distinguishing trace after an edit.
#[test]
fn the_analysis_warns_when_a_tree_stops_implementing_its_sct() {
    use umbra_engine::analysis::{AnalysisInput, Code, ExplanationSource, analyze};
    use umbra_engine::phast::SCT_METADATA_KEY;
    let sct = Sct::from_json(include_str!("../../assets/sct/drawer.json"), &Limits::default()).unwrap();
    let mut document = sct_to_tree(&sct);
    let name = document.main_tree_name().unwrap().to_owned();
    document.trees.get_mut(&name).unwrap().metadata.insert(SCT_METADATA_KEY.to_owned(), sct.to_json());
    let findings = |document: &TreeDocument| {
        analyze(&AnalysisInput::new(document)).diagnostics.into_iter().filter(|d| d.code == Code::PhastStructure).collect::<Vec<_>>()
    };
    assert!(findings(&document).is_empty(), "{:?}", findings(&document));
    // Edit the tree: the approach now starts only within 5 cm.
    let tree = document.trees.get_mut(&name).unwrap();
    let condition = tree
        .iter()
        .find(|(_, node)| matches!(&node.kind, NodeKind::Condition { formula } if formula == "(> (distance tcp handle) 0.01)"))
        .map(|(id, _)| id)
        .unwrap();
    tree.get_mut(condition).unwrap().kind = NodeKind::Condition { formula: "(> (distance tcp handle) 0.05)".to_owned() };
    let warnings = findings(&document);
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(warnings[0].message.contains("not bisimilar to the SCT it keeps in `umbra:sct`"), "{}", warnings[0].message);
    assert!(!warnings[0].explanation.is_empty());
    assert!(warnings[0].explanation.iter().all(|step| step.source == ExplanationSource::DistinguishingStep));
    // A broken SCT in the metadata is said so.
    document.trees.get_mut(&name).unwrap().metadata.insert(SCT_METADATA_KEY.to_owned(), "{".to_owned());
    assert!(findings(&document)[0].message.contains("`umbra:sct` cannot be checked"));
}

/// The executor keeps a PHAST tree's phase on the root blackboard (`umbra_phase`).
#[test]
fn the_phase_is_on_the_blackboard() {
    use umbra_engine::blackboard::{Blackboard, Value};
    use umbra_engine::exec::PHASE_ENTRY;
    let sct = two_phases("(a0)");
    let document = sct_to_tree(&sct);
    let mut kb = KnowledgeBase::new();
    let mut executor = Executor::new(&document, &oracle_registry(), &mut kb).unwrap();
    let mut log = Log::default();
    let phase = |executor: &Executor<Log>| executor.blackboard().get(Blackboard::ROOT, PHASE_ENTRY).cloned();
    executor.tick(&mut kb, &mut log);
    assert_eq!(phase(&executor), Some(Value::Str("p0".to_owned())));
    set_valuation(&mut kb, 1);
    executor.tick(&mut kb, &mut log);
    assert_eq!(phase(&executor), Some(Value::Str("t".to_owned())));
    assert_eq!(executor.phase_name(), "t");
    set_valuation(&mut kb, 0);
    executor.tick(&mut kb, &mut log);
    assert_eq!(phase(&executor), Some(Value::Str("p0".to_owned())), "no edge enabled: back to p0");
}
