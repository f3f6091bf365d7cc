//! Static-analysis benchmarks: the studio re-checks after every edit, so a 1k-node tree must
//! re-check in < 16 ms and a 10k-node tree in < 200 ms. Trees are generated (seeded) over the
//! lamp domain (thesis Table 6.1) and the human–robot screwing domain (Table 6.2). A second group
//! compares the SAT path against brute-force enumeration of all states on small domains.
//!
//! Run with `cargo bench -p umbra_engine --bench analysis`.

#![allow(clippy::unwrap_used, clippy::print_stderr, missing_docs)]

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use umbra_engine::analysis::invariants::{StripsAction, StripsTask, infer_invariants};
use umbra_engine::analysis::prop::Prop;
use umbra_engine::analysis::sat::{BruteForce, Group, SatSolver};
use umbra_engine::analysis::{AnalysisInput, analyze};
use umbra_engine::model::{ActionModel, ModelAtom};
use umbra_engine::tree::build::{NodeSpec, action, condition, fallback, human_action, inverter, sequence};
use umbra_engine::{KnowledgeBase, TreeDocument};

struct Rng(u64);

impl Rng {
    fn below(&mut self, n: u64) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0 % n.max(1)
    }
}

/// A domain for generated trees: ground leaf models, condition literals, task and KB.
struct Domain {
    actions: Vec<(String, Vec<String>, ActionModel, bool)>,
    literals: Vec<String>,
    task: StripsTask,
    kb: KnowledgeBase,
}

fn atom(text: &str) -> ModelAtom {
    ModelAtom::parse(text).unwrap()
}

fn strips(name: String, model: &ActionModel) -> StripsAction {
    StripsAction {
        name,
        pre: model.pre.iter().filter(|l| l.positive).map(|l| l.atom.clone()).collect(),
        add: model.add.iter().cloned().collect(),
        del: model.del.iter().cloned().collect(),
        may_del: Vec::new(),
    }
}

fn lamp_domain() -> Domain {
    let mut kb = KnowledgeBase::new();
    kb.add_type("part", None).unwrap();
    kb.add_type("location", None).unwrap();
    let mut actions = Vec::new();
    let mut literals = vec!["(free)".to_owned()];
    let mut init = vec![atom("(free)")];
    for i in 1..=4 {
        let (part, location) = (format!("p{i}"), format!("l{i}"));
        kb.add_object(&part, Some("part")).unwrap();
        kb.add_object(&location, Some("location")).unwrap();
        kb.apply_fact(&format!("(at {part} {location})")).unwrap();
        init.push(atom(&format!("(at {part} {location})")));
        literals.push(format!("(holding {part})"));
    }
    kb.apply_fact("(free)").unwrap();
    for i in 1..=4 {
        for j in 1..=4 {
            let (part, location) = (format!("p{i}"), format!("l{j}"));
            literals.push(format!("(at {part} {location})"));
            let at = format!("(at {part} {location})");
            let holding = format!("(holding {part})");
            let pick = ActionModel::parse(&["(free)", &at], &[&holding], &[&at, "(free)"]).unwrap();
            let place = ActionModel::parse(&[&holding], &["(free)", &at], &[&holding]).unwrap();
            actions.push(("pick".to_owned(), vec![part.clone(), location.clone()], pick, false));
            actions.push(("place".to_owned(), vec![part, location], place, false));
        }
    }
    let task = StripsTask {
        vocabulary: std::collections::BTreeSet::new(),
        init: init.into_iter().collect(),
        actions: actions.iter().map(|(name, args, model, _)| strips(format!("{name}({})", args.join(", ")), model)).collect(),
    };
    Domain { actions, literals, task, kb }
}

fn screwing_domain() -> Domain {
    let mut kb = KnowledgeBase::new();
    kb.add_type("screw", None).unwrap();
    let mut actions = Vec::new();
    let mut literals = Vec::new();
    let screws = ["s1", "s2", "s3"];
    for screw in screws {
        kb.add_object(screw, Some("screw")).unwrap();
        kb.apply_fact(&format!("(screw {screw})")).unwrap();
        let fasten =
            ActionModel::parse(&[&format!("(screw {screw})"), &format!("(in-place {screw})")], &[&format!("(fastened {screw})")], &[])
                .unwrap();
        actions.push(("fasten".to_owned(), vec![screw.to_owned()], fasten, false));
        literals.extend([format!("(in-place {screw})"), format!("(fastened {screw})")]);
    }
    let placed: Vec<String> = screws.iter().map(|s| format!("(in-place {s})")).collect();
    let placed: Vec<&str> = placed.iter().map(String::as_str).collect();
    actions.push((
        "place-screws".to_owned(),
        screws.iter().map(|s| (*s).to_owned()).collect(),
        ActionModel::parse(&[], &placed, &[]).unwrap(),
        true,
    ));
    actions.push(("remove-lamp".to_owned(), Vec::new(), ActionModel::parse(&[], &[], &placed).unwrap(), true));
    let task = StripsTask {
        vocabulary: std::collections::BTreeSet::new(),
        init: screws.iter().map(|s| atom(&format!("(screw {s})"))).collect(),
        actions: actions.iter().map(|(name, args, model, _)| strips(format!("{name}({})", args.join(", ")), model)).collect(),
    };
    Domain { actions, literals, task, kb }
}

/// A random tree of about `size` nodes over `domain`.
fn generate(domain: &Domain, size: usize, seed: u64) -> TreeDocument {
    fn grow(domain: &Domain, rng: &mut Rng, budget: &mut isize) -> NodeSpec {
        *budget -= 1;
        if *budget <= 0 || rng.below(100) < 45 {
            if rng.below(100) < 50 {
                let (name, args, model, human) = &domain.actions[rng.below(domain.actions.len() as u64) as usize];
                let args: Vec<&str> = args.iter().map(String::as_str).collect();
                let leaf = if *human { human_action(name, &args) } else { action(name, &args) };
                return leaf.model(model.clone());
            }
            let first = &domain.literals[rng.below(domain.literals.len() as u64) as usize];
            let formula = match rng.below(4) {
                0 => format!("(not {first})"),
                1 => format!("(and {first} {})", domain.literals[rng.below(domain.literals.len() as u64) as usize]),
                _ => first.clone(),
            };
            return condition(&formula);
        }
        let arity = 2 + rng.below(4);
        let children: Vec<NodeSpec> = (0..arity).map(|_| grow(domain, rng, budget)).collect();
        match rng.below(5) {
            0 | 1 => sequence(children),
            2 | 3 => fallback(children),
            _ => inverter(children.into_iter().next().unwrap()),
        }
    }
    let mut rng = Rng(seed);
    let mut roots = Vec::new();
    let mut total = 0;
    while total < size {
        let mut budget = (size - total).min(200).cast_signed();
        let subtree = grow(domain, &mut rng, &mut budget).build();
        total += subtree.len();
        roots.push(subtree);
    }
    let (mut tree, root) =
        umbra_engine::Tree::with_root(umbra_engine::NodeKind::Sequence { mode: umbra_engine::tree::SequenceMode::Memory });
    for subtree in &roots {
        tree.insert_tree(Some(umbra_engine::tree::Position::append(root)), subtree).unwrap();
    }
    TreeDocument::single("Generated", tree)
}

fn bench_analysis(c: &mut Criterion) {
    let mut group = c.benchmark_group("analyze");
    group.sample_size(20);
    for (name, domain) in [("lamp", lamp_domain()), ("screwing", screwing_domain())] {
        let invariants = infer_invariants(&domain.task);
        for size in [1_000, 10_000] {
            let document = generate(&domain, size, 42);
            let mut input = AnalysisInput::new(&document);
            input.inferred_invariants = Some(&invariants);
            input.initial_state = Some(&domain.kb);
            let report = analyze(&input);
            eprintln!(
                "{name} {size}: {} nodes, {} diagnostics, {} mutexes",
                document.node_count(),
                report.diagnostics.len(),
                invariants.mutexes.len()
            );
            group.bench_function(BenchmarkId::new(name, size), |b| b.iter(|| black_box(analyze(&input).diagnostics.len())));
        }
    }
    group.finish();
}

/// Random constraint sets over ≤ 12 variables: SAT vs enumerating all 2^n assignments.
fn bench_sat_vs_brute_force(c: &mut Criterion) {
    let mut rng = Rng(7);
    let mut group = c.benchmark_group("guard_queries");
    for variables in [8_u32, 12] {
        let mut sat = SatSolver::new();
        let mut brute = BruteForce::default();
        let mut groups: Vec<(Group, Group)> = Vec::new();
        for _ in 0..16 {
            let clause: Vec<Prop> = (0..3)
                .map(|_| {
                    let var = Prop::Var(rng.below(u64::from(variables)) as u32);
                    if rng.below(2) == 0 { var } else { var.negate() }
                })
                .collect();
            let prop = Prop::or(clause);
            groups.push((sat.add_group(&prop), brute.add_group(&prop)));
        }
        let queries: Vec<Vec<usize>> = (0..64).map(|_| (0..groups.len()).filter(|_| rng.below(100) < 70).collect()).collect();
        let sat_queries: Vec<Vec<Group>> = queries.iter().map(|q| q.iter().map(|&i| groups[i].0).collect()).collect();
        let brute_queries: Vec<Vec<Group>> = queries.iter().map(|q| q.iter().map(|&i| groups[i].1).collect()).collect();
        for (s, b) in sat_queries.iter().zip(&brute_queries) {
            assert_eq!(sat.solve(s).is_sat(), brute.solve(b).unwrap());
        }
        group.bench_function(BenchmarkId::new("sat", variables), |bench| {
            bench.iter(|| sat_queries.iter().filter(|q| sat.solve(q).is_sat()).count());
        });
        group.bench_function(BenchmarkId::new("brute_force", variables), |bench| {
            bench.iter(|| brute_queries.iter().filter(|q| brute.solve(q).unwrap_or(false)).count());
        });
    }
    group.finish();
}

criterion_group!(benches, bench_analysis, bench_sat_vs_brute_force);
criterion_main!(benches);
