//! Relaxed reachability: which ground actions can ever apply.
//!
//! A fixpoint over the delete relaxation: starting from the initial atoms `R`, every binding of a
//! schema whose positive top-level precondition atoms are in `R` (joined atom by atom, so
//! parameters are only enumerated over matching facts) is instantiated; it is kept if its
//! precondition can possibly hold — static atoms (of predicates no action changes) and
//! equalities are decided exactly, other atoms are possible when in `R`, their negations,
//! numeric comparisons over changing fluents and disjunctions optimistically — and its effects
//! whose conditions can possibly hold add their atoms to `R`. Repeats until `R` is stable.
//! Every action applicable in some reachable state is kept (the relaxation over-approximates).

use std::collections::{BTreeMap, BTreeSet};

use super::instantiate::{Bindings, Instantiator, Schema};
use super::{GroundAction, GroundError, GroundTask};
use crate::limits::Limits;
use crate::logic::{Expression, Formula, FormulaKind, Term};
use crate::model::ModelAtom;
use crate::pddl::ast::{Domain, Effect, NumericOp, TimeSpecifier};

/// The fluent every `:action-costs` domain increases.
pub(crate) const TOTAL_COST: &str = "total-cost";

pub(crate) struct Reachability {
    pub(crate) actions: Vec<GroundAction>,
    pub(crate) static_predicates: BTreeSet<String>,
    pub(crate) reachable: BTreeSet<ModelAtom>,
}

/// What a schema's precondition says cheaply about its bindings.
struct SchemaFilter<'d> {
    schema: Schema<'d>,
    /// Positive atoms every applicable binding makes true (top-level conjuncts).
    atoms: Vec<&'d crate::logic::Atom>,
}

pub(crate) fn reachable_actions(domain: &Domain, task: &GroundTask, limits: &Limits) -> Result<Reachability, GroundError> {
    let statics = Statics::of(domain, task);
    let filters: Vec<SchemaFilter<'_>> = domain
        .actions
        .iter()
        .map(Schema::Instant)
        .chain(domain.durative_actions.iter().map(Schema::Durative))
        .map(|schema| SchemaFilter { schema, atoms: required_atoms(schema) })
        .collect();

    let mut reachable: BTreeSet<ModelAtom> = task.init_atoms.clone();
    // Timed initial literals can make atoms true later.
    reachable.extend(task.timed_literals.iter().filter(|(_, _, positive)| *positive).map(|(_, atom, _)| atom.clone()));
    // Facts as object positions, by predicate, for the joins.
    let mut by_predicate: BTreeMap<String, Vec<Args>> = BTreeMap::new();
    for atom in &reachable {
        index_fact(&mut by_predicate, task, atom);
    }
    let mut accepted: Vec<BTreeMap<Args, (GroundAction, Vec<bool>)>> = vec![BTreeMap::new(); filters.len()];
    let mut rejected: Vec<BTreeMap<Args, GroundAction>> = vec![BTreeMap::new(); filters.len()];
    let mut accepted_count = 0;
    // Predicates that gained reachable atoms in the last round (`None`: first round).
    let mut grown: Option<BTreeSet<String>> = None;
    loop {
        for (index, filter) in filters.iter().enumerate() {
            // A schema's candidates change only when a predicate it joins on grows; otherwise
            // only its rejected bindings need another look.
            let joins_grown = grown.as_ref().is_none_or(|grown| filter.atoms.iter().any(|atom| grown.contains(&atom.predicate)));
            let candidates = if joins_grown {
                enumerate(filter, task, &by_predicate, &statics, &accepted[index], limits)?
            } else {
                rejected[index].keys().cloned().collect()
            };
            for args in candidates {
                let action = match rejected[index].remove(&args) {
                    Some(action) => action,
                    None => instantiate(task, filter.schema, &args, &statics, limits)?,
                };
                let relaxed = Relaxed { reachable: &reachable, also: &[], statics: &statics };
                let applicable = relaxed.possible(&action.precondition).0
                    && action.end_condition.as_ref().is_none_or(|condition| {
                        // The end condition is checked after the start effects: their adds count.
                        let start_adds: Vec<ModelAtom> = action.effects.iter().flat_map(|e| e.add.iter().cloned()).collect();
                        Relaxed { reachable: &reachable, also: &start_adds, statics: &statics }.possible(condition).0
                    });
                if applicable {
                    if accepted_count >= limits.max_ground_actions {
                        return Err(GroundError::TooManyActions { limit: limits.max_ground_actions });
                    }
                    accepted_count += 1;
                    let fired = vec![false; action.effects.len() + action.end_effects.len()];
                    accepted[index].insert(args, (action, fired));
                } else {
                    rejected[index].insert(args, action);
                }
            }
        }
        let mut new_atoms = Vec::new();
        for (action, fired) in accepted.iter_mut().flat_map(BTreeMap::values_mut) {
            let relaxed = Relaxed { reachable: &reachable, also: &[], statics: &statics };
            for (effect, done) in action.effects.iter().chain(&action.end_effects).zip(fired.iter_mut()) {
                if !*done && effect.condition.as_ref().is_none_or(|c| relaxed.possible(c).0) {
                    *done = true;
                    new_atoms.extend(effect.add.iter().filter(|atom| !reachable.contains(*atom)).cloned());
                }
            }
        }
        if new_atoms.is_empty() {
            break;
        }
        grown = Some(new_atoms.iter().map(|atom| atom.predicate.clone()).collect());
        for atom in new_atoms {
            if !reachable.contains(&atom) {
                index_fact(&mut by_predicate, task, &atom);
                reachable.insert(atom);
            }
        }
    }
    Ok(Reachability {
        actions: accepted.into_iter().flat_map(BTreeMap::into_values).map(|(action, _)| action).collect(),
        static_predicates: statics.predicates,
        reachable,
    })
}

/// The ground action of `schema` with `args`, annotated with its cost and duration.
fn instantiate(
    task: &GroundTask,
    schema: Schema<'_>,
    args: &[u32],
    statics: &Statics,
    limits: &Limits,
) -> Result<GroundAction, GroundError> {
    let name = |&index: &u32| task.objects.at(index as usize).map(|object| object.name.clone()).unwrap_or_default();
    let bindings: Bindings = schema.parameters().iter().map(|p| p.name.clone()).zip(args.iter().map(name)).collect();
    let mut instantiator = Instantiator {
        objects: &task.objects,
        action: schema.name(),
        budget: limits.max_ground_formula_nodes,
        limit: limits.max_ground_formula_nodes,
    };
    let mut action = instantiator.action(schema, &bindings)?;
    annotate_with(&mut action, statics);
    Ok(action)
}

/// Predicates and functions no action changes, with the initial facts about them.
pub(crate) struct Statics {
    pub(crate) predicates: BTreeSet<String>,
    init: BTreeSet<ModelAtom>,
    functions: BTreeSet<String>,
    pub(crate) fluents: BTreeMap<(String, Vec<String>), f64>,
}

impl Statics {
    pub(crate) fn of(domain: &Domain, task: &GroundTask) -> Self {
        let mut changed_predicates: BTreeSet<&str> = BTreeSet::new();
        let mut changed_functions: BTreeSet<&str> = BTreeSet::new();
        let effects = domain
            .actions
            .iter()
            .filter_map(|a| a.effect.as_ref())
            .chain(domain.durative_actions.iter().flat_map(|a| a.effect.iter().map(|(_, e)| e)));
        for effect in effects {
            changed_predicates.extend(effect.atoms().into_iter().map(|(atom, _)| atom.predicate.as_str()));
            changed_functions.extend(effect.changed_functions());
        }
        changed_predicates.extend(task.timed_literals.iter().map(|(_, atom, _)| atom.predicate.as_str()));
        let predicates: BTreeSet<String> =
            domain.predicates.iter().map(|p| p.name.clone()).filter(|name| !changed_predicates.contains(name.as_str())).collect();
        let functions: BTreeSet<String> =
            domain.functions.iter().map(|f| f.name.clone()).filter(|name| !changed_functions.contains(name.as_str())).collect();
        Self {
            init: task.init_atoms.iter().filter(|atom| predicates.contains(&atom.predicate)).cloned().collect(),
            fluents: task
                .init_fluents
                .iter()
                .filter(|((function, _), _)| functions.contains(function))
                .map(|(k, v)| (k.clone(), *v))
                .collect(),
            predicates,
            functions,
        }
    }
}

/// The positive atoms a schema's precondition requires at its top level: conjuncts of the
/// precondition (durative: `at start`, and `over all` atoms of predicates the start effects do
/// not add).
fn required_atoms(schema: Schema<'_>) -> Vec<&crate::logic::Atom> {
    let mut atoms = Vec::new();
    match schema {
        Schema::Instant(action) => {
            if let Some(precondition) = &action.precondition {
                top_level_atoms(precondition, &mut atoms);
            }
        }
        Schema::Durative(action) => {
            let added_at_start: BTreeSet<&str> = action
                .effect
                .iter()
                .filter(|(time, _)| *time == TimeSpecifier::AtStart)
                .flat_map(|(_, effect)| effect.atoms())
                .filter(|(_, added)| *added)
                .map(|(atom, _)| atom.predicate.as_str())
                .collect();
            for (time, condition) in &action.condition {
                let mut found = Vec::new();
                if *time != TimeSpecifier::AtEnd {
                    top_level_atoms(condition, &mut found);
                }
                if *time == TimeSpecifier::OverAll {
                    found.retain(|atom| !added_at_start.contains(atom.predicate.as_str()));
                }
                atoms.extend(found);
            }
        }
    }
    atoms
}

fn top_level_atoms<'f>(formula: &'f Formula, out: &mut Vec<&'f crate::logic::Atom>) {
    match &formula.kind {
        FormulaKind::And(items) => items.iter().for_each(|item| top_level_atoms(item, out)),
        FormulaKind::Atom(atom) => out.push(atom),
        _ => {}
    }
}

/// Arguments as positions in [`crate::pddl::TypedObjects`].
type Args = Vec<u32>;

/// Records a reachable fact for the joins (facts naming undeclared objects cannot match).
fn index_fact(by_predicate: &mut BTreeMap<String, Vec<Args>>, task: &GroundTask, atom: &ModelAtom) {
    let args: Option<Args> = atom.args.iter().map(|arg| task.objects.index_of(arg).map(|i| i as u32)).collect();
    if let Some(args) = args {
        by_predicate.entry(atom.predicate.clone()).or_default().push(args);
    }
}

/// An argument of a required atom.
#[derive(Clone, Copy)]
enum Slot {
    /// The schema parameter at this position.
    Parameter(usize),
    /// A constant (its object position).
    Constant(u32),
    /// A name that is no object: matches nothing.
    Nothing,
}

/// The bindings of `filter`'s schema whose required atoms are all reachable, except those in
/// `known`.
fn enumerate<V>(
    filter: &SchemaFilter<'_>,
    task: &GroundTask,
    by_predicate: &BTreeMap<String, Vec<Args>>,
    statics: &Statics,
    known: &BTreeMap<Args, V>,
    limits: &Limits,
) -> Result<Vec<Args>, GroundError> {
    let parameters = filter.schema.parameters();
    let empty: Vec<Args> = Vec::new();
    // Most selective atoms first: static ones, then by the number of matching facts.
    let mut atoms: Vec<(&crate::logic::Atom, &Vec<Args>)> =
        filter.atoms.iter().map(|atom| (*atom, by_predicate.get(&atom.predicate).unwrap_or(&empty))).collect();
    atoms.sort_by_key(|(atom, facts)| (!statics.predicates.contains(&atom.predicate), facts.len()));
    let slots: Vec<Vec<Slot>> = atoms
        .iter()
        .map(|(atom, _)| {
            atom.args
                .iter()
                .map(|arg| match parameters.iter().position(|p| p.name == arg.name) {
                    Some(position) => Slot::Parameter(position),
                    None => task.objects.index_of(&arg.name).map_or(Slot::Nothing, |i| Slot::Constant(i as u32)),
                })
                .collect()
        })
        .collect();
    // allowed[p][o]: object o fits parameter p's type.
    let allowed: Vec<Vec<bool>> =
        parameters.iter().map(|p| task.objects.iter().map(|object| object.conforms(&p.types)).collect()).collect();
    let mut search = Search {
        atoms: &atoms,
        slots: &slots,
        allowed: &allowed,
        known,
        binding: vec![UNBOUND; parameters.len()],
        out: Vec::new(),
        examined: 0,
        limit: limits.max_ground_candidates,
        action: filter.schema.name(),
    };
    search.join(0)?;
    Ok(search.out)
}

const UNBOUND: u32 = u32::MAX;

struct Search<'s, V> {
    atoms: &'s [(&'s crate::logic::Atom, &'s Vec<Args>)],
    slots: &'s [Vec<Slot>],
    allowed: &'s [Vec<bool>],
    known: &'s BTreeMap<Args, V>,
    binding: Args,
    out: Vec<Args>,
    examined: u64,
    limit: u64,
    action: &'s str,
}

impl<V> Search<'_, V> {
    fn count(&mut self) -> Result<(), GroundError> {
        self.examined += 1;
        if self.examined > self.limit {
            return Err(GroundError::TooManyCandidates { action: self.action.to_owned(), limit: self.limit });
        }
        Ok(())
    }

    /// Matches atom `level` against the reachable facts, then the next atom.
    fn join(&mut self, level: usize) -> Result<(), GroundError> {
        let Some(&(atom, facts)) = self.atoms.get(level) else {
            return self.free(0);
        };
        let mut newly_bound = Vec::with_capacity(atom.args.len());
        for fact in facts {
            self.count()?;
            if fact.len() != atom.args.len() {
                continue;
            }
            newly_bound.clear();
            let mut matches = true;
            for (slot, &value) in self.slots[level].iter().zip(fact) {
                matches = match *slot {
                    Slot::Constant(constant) => constant == value,
                    Slot::Nothing => false,
                    Slot::Parameter(position) if self.binding[position] != UNBOUND => self.binding[position] == value,
                    Slot::Parameter(position) => {
                        let fits = self.allowed[position].get(value as usize).copied().unwrap_or(false);
                        if fits {
                            self.binding[position] = value;
                            newly_bound.push(position);
                        }
                        fits
                    }
                };
                if !matches {
                    break;
                }
            }
            if matches {
                self.join(level + 1)?;
            }
            for &position in &newly_bound {
                self.binding[position] = UNBOUND;
            }
        }
        Ok(())
    }

    /// Enumerates the parameters no required atom binds over the objects of their types.
    fn free(&mut self, position: usize) -> Result<(), GroundError> {
        if position == self.binding.len() {
            self.count()?;
            if !self.known.contains_key(&self.binding[..]) {
                self.out.push(self.binding.clone());
            }
            return Ok(());
        }
        if self.binding[position] != UNBOUND {
            return self.free(position + 1);
        }
        for object in 0..self.allowed[position].len() {
            if self.allowed[position][object] {
                self.binding[position] = object as u32;
                self.free(position + 1)?;
            }
        }
        self.binding[position] = UNBOUND;
        Ok(())
    }
}

/// Evaluation in the delete relaxation: `(may be true, may be false)`.
struct Relaxed<'a> {
    reachable: &'a BTreeSet<ModelAtom>,
    /// Further atoms that count as reachable (an action's own start effects).
    also: &'a [ModelAtom],
    statics: &'a Statics,
}

impl Relaxed<'_> {
    fn possible(&self, formula: &Formula) -> (bool, bool) {
        match &formula.kind {
            FormulaKind::And(items) => {
                let results: Vec<(bool, bool)> = items.iter().map(|item| self.possible(item)).collect();
                (results.iter().all(|r| r.0), results.iter().any(|r| r.1))
            }
            FormulaKind::Or(items) => {
                let results: Vec<(bool, bool)> = items.iter().map(|item| self.possible(item)).collect();
                (results.iter().any(|r| r.0), results.iter().all(|r| r.1))
            }
            FormulaKind::Not(inner) => {
                let (t, f) = self.possible(inner);
                (f, t)
            }
            FormulaKind::Imply(a, b) => {
                let (at, af) = self.possible(a);
                let (bt, bf) = self.possible(b);
                (af || bt, at && bf)
            }
            FormulaKind::Atom(atom) => {
                let key = ModelAtom { predicate: atom.predicate.clone(), args: atom.args.iter().map(|a| a.name.clone()).collect() };
                if self.statics.predicates.contains(&atom.predicate) {
                    let holds = self.statics.init.contains(&key);
                    (holds, !holds)
                } else {
                    (self.reachable.contains(&key) || self.also.contains(&key), true)
                }
            }
            FormulaKind::Equal(a, b) => {
                let same = a.name == b.name;
                (same, !same)
            }
            FormulaKind::Compare(op, a, b) => match (static_value(a, self.statics), static_value(b, self.statics)) {
                (Value::Known(x), Value::Known(y)) => {
                    let holds = op.apply(x, y);
                    (holds, !holds)
                }
                (Value::Undefined, _) | (_, Value::Undefined) => (false, true),
                _ => (true, true),
            },
            FormulaKind::Forall(..) | FormulaKind::Exists(..) => (true, true),
        }
    }
}

enum Value {
    Known(f64),
    Undefined,
    Unknown,
}

/// The value of a ground expression if it depends only on numbers and static fluents.
fn static_value(expression: &Expression, statics: &Statics) -> Value {
    let fluent = |function: &str, args: &[Term]| {
        if !statics.functions.contains(function) {
            return Value::Unknown;
        }
        let key = (function.to_owned(), args.iter().map(|a| a.name.clone()).collect::<Vec<_>>());
        statics.fluents.get(&key).map_or(Value::Undefined, |v| Value::Known(*v))
    };
    match expression {
        Expression::Number(value, _) => Value::Known(*value),
        Expression::Fluent { function, args, .. } => fluent(function, args),
        Expression::Distance(a, b, _) => fluent("distance", &[a.clone(), b.clone()]),
        Expression::Binary(op, a, b, _) => match (static_value(a, statics), static_value(b, statics)) {
            (Value::Known(x), Value::Known(y)) => Value::Known(op.apply(x, y)),
            (Value::Undefined, _) | (_, Value::Undefined) => Value::Undefined,
            _ => Value::Unknown,
        },
        Expression::Negate(inner, _) => match static_value(inner, statics) {
            Value::Known(x) => Value::Known(-x),
            other => other,
        },
    }
}

/// Fills in the constant duration values and the cost of a ground action, given the values of
/// the static fluents (used for a single action grounded without a problem).
pub(crate) fn annotate(domain: &Domain, action: &mut GroundAction, static_fluents: &BTreeMap<(String, Vec<String>), f64>) {
    let changed: BTreeSet<&str> = domain
        .actions
        .iter()
        .filter_map(|a| a.effect.as_ref())
        .chain(domain.durative_actions.iter().flat_map(|a| a.effect.iter().map(|(_, e)| e)))
        .flat_map(Effect::changed_functions)
        .collect();
    let statics = Statics {
        predicates: BTreeSet::new(),
        init: BTreeSet::new(),
        functions: domain.functions.iter().map(|f| f.name.clone()).filter(|f| !changed.contains(f.as_str())).collect(),
        fluents: static_fluents.clone(),
    };
    annotate_with(action, &statics);
}

/// [`annotate`] with the statics already computed.
fn annotate_with(action: &mut GroundAction, statics: &Statics) {
    let constant = |expression: &Expression| match static_value(expression, statics) {
        Value::Known(value) if value.is_finite() => Some(value),
        _ => None,
    };
    if let Some(constraints) = &mut action.duration {
        for constraint in constraints {
            constraint.constant = constant(&constraint.value);
        }
    }
    let increases: Vec<Option<f64>> = action
        .effects
        .iter()
        .chain(&action.end_effects)
        .filter(|effect| effect.condition.is_none())
        .flat_map(|effect| &effect.numeric)
        .filter(|numeric| numeric.function == TOTAL_COST && numeric.args.is_empty() && numeric.op == NumericOp::Increase)
        .map(|numeric| constant(&numeric.value))
        .collect();
    action.cost = if increases.is_empty() { action.fixed_duration() } else { increases.into_iter().sum::<Option<f64>>() };
}
