//! Binding the analysis to a PDDL domain: action leaves get the models of their ground PDDL
//! actions, conditions are checked against the declared predicates, and the ground task gives
//! the STRIPS relaxation that invariants are inferred from.

use std::collections::BTreeSet;
use std::sync::Arc;

use super::invariants::{StripsAction, StripsTask};
use super::models::{ActionCatalog, ModelOrigin, NodeModel, conjunctive_literals};
use super::prop::Universe;
use crate::logic::{Formula, FormulaKind};
use crate::model::{ActionModel, Literal, ModelAtom};
use crate::pddl::{Domain, GroundAction, GroundEffect, GroundError, GroundTask, TypedObjects, ground_action};
use crate::tree::LeafCall;

/// An [`ActionCatalog`] over a PDDL domain and the objects of a problem (or KB).
pub struct DomainCatalog {
    domain: Arc<Domain>,
    objects: TypedObjects,
}

impl DomainCatalog {
    /// A catalog for `domain` whose actions are grounded over `objects`.
    pub fn new(domain: Arc<Domain>, objects: TypedObjects) -> Self {
        Self { domain, objects }
    }

    /// The objects actions are grounded over.
    pub fn objects(&self) -> &TypedObjects {
        &self.objects
    }
}

impl ActionCatalog for DomainCatalog {
    fn model(&self, call: &LeafCall) -> Result<Option<NodeModel>, String> {
        let args: Vec<&str> = call.args.iter().map(String::as_str).collect();
        match ground_action(&self.domain, &self.objects, &call.name, &args) {
            Ok(action) => Ok(Some(model_of_ground_action(&action))),
            Err(GroundError::UnknownAction { .. }) => Ok(None),
            Err(error) => Err(error.to_string()),
        }
    }

    fn predicate_arity(&self, predicate: &str) -> Option<usize> {
        self.domain.predicates.iter().find(|p| p.name.eq_ignore_ascii_case(predicate)).map(|p| p.parameters.len())
    }

    fn has_actions(&self) -> bool {
        !self.domain.actions.is_empty() || !self.domain.durative_actions.is_empty()
    }
}

/// The analysis model of a ground action: its precondition's literals (the full formula when it
/// is more than a conjunction), unconditional effects as add/del, conditional and numeric
/// effects as uncertain. A durative action's `at start` effects come before its `at end` ones.
pub fn model_of_ground_action(action: &GroundAction) -> NodeModel {
    let (pre, precondition) = match conjunctive_literals(&action.precondition) {
        Some(literals) => (literals, None),
        None => (conjunct_literals(&action.precondition), Some(action.precondition.clone())),
    };
    let mut model = ActionModel { pre, ..ActionModel::default() };
    let mut uncertain = BTreeSet::new();
    for effects in [&action.effects, &action.end_effects] {
        apply_effects(effects, &mut model, &mut uncertain);
    }
    NodeModel { model, precondition, uncertain, origin: ModelOrigin::Domain(action.to_string()), opaque: false }
}

fn apply_effects(effects: &[GroundEffect], model: &mut ActionModel, uncertain: &mut BTreeSet<ModelAtom>) {
    for effect in effects {
        for numeric in &effect.numeric {
            uncertain.insert(ModelAtom { predicate: numeric.function.clone(), args: numeric.args.clone() });
        }
        if effect.condition.is_some() {
            for atom in effect.add.iter().chain(&effect.del) {
                model.add.remove(atom);
                model.del.remove(atom);
                uncertain.insert(atom.clone());
            }
            continue;
        }
        for atom in &effect.del {
            if !effect.add.contains(atom) {
                model.add.remove(atom);
                uncertain.remove(atom);
                model.del.insert(atom.clone());
            }
        }
        for atom in &effect.add {
            model.del.remove(atom);
            uncertain.remove(atom);
            model.add.insert(atom.clone());
        }
    }
}

/// The literal conjuncts of a formula that is not entirely a conjunction of literals.
fn conjunct_literals(formula: &Formula) -> BTreeSet<Literal> {
    match &formula.kind {
        FormulaKind::And(items) => items.iter().filter_map(conjunctive_literals).flatten().collect(),
        _ => BTreeSet::new(),
    }
}

/// The STRIPS relaxation of a ground task, for [`super::invariants::infer_invariants`]:
/// positive literal preconditions, every add (conditional ones too), certain deletes, and
/// conditional deletes as "may delete".
pub fn strips_relaxation(task: &GroundTask) -> StripsTask {
    let actions = task
        .actions
        .iter()
        .map(|action| {
            let model = model_of_ground_action(action);
            let mut add: BTreeSet<ModelAtom> = model.model.add.clone();
            let mut may_del = Vec::new();
            for effect in action.effects.iter().chain(&action.end_effects).filter(|effect| effect.condition.is_some()) {
                add.extend(effect.add.iter().cloned());
                may_del.extend(effect.del.iter().cloned());
            }
            StripsAction {
                name: action.to_string(),
                pre: model.model.pre.iter().filter(|l| l.positive).map(|l| l.atom.clone()).collect(),
                add: add.into_iter().collect(),
                del: model.model.del.into_iter().collect(),
                may_del,
            }
        })
        .collect();
    StripsTask { init: task.init_atoms.clone(), actions, vocabulary: BTreeSet::new() }
}

impl Universe {
    /// The objects of a PDDL task by type (every object belongs to all its ancestor types).
    pub fn from_objects(objects: &TypedObjects) -> Self {
        let mut universe = Universe::default();
        for object in objects.iter() {
            for ty in &object.types {
                universe.insert(ty, &object.name);
            }
        }
        universe
    }
}

/// Everything the analysis derives from a PDDL domain and an initial state (a problem or a
/// knowledge base): the catalog, the ground task, the invariants, the initial KB, the universe
/// and the goal. Build once per domain/problem; [`DomainContext::input`] makes the analysis
/// input for any document.
pub struct DomainContext {
    catalog: DomainCatalog,
    task: Option<GroundTask>,
    invariants: Option<super::invariants::InferredInvariants>,
    kb: Option<crate::KnowledgeBase>,
}

impl DomainContext {
    /// From a domain and a PDDL problem: grounds it (within `limits`) and infers invariants by
    /// h².
    pub fn with_problem(domain: Arc<Domain>, problem: &crate::pddl::Problem, limits: &crate::Limits) -> Result<Self, GroundError> {
        let task = GroundTask::with_limits(&domain, problem, limits)?;
        let mut strips = strips_relaxation(&task);
        strips.vocabulary = domain.predicates.iter().map(|p| p.name.clone()).collect();
        let invariants = super::invariants::infer_invariants(&strips);
        let kb = task.initial_kb();
        let catalog = DomainCatalog::new(domain, task.objects.clone());
        Ok(Self { catalog, task: Some(task), invariants: Some(invariants), kb: Some(kb) })
    }

    /// From a domain and (optionally) a knowledge base as the initial state: no grounding, so no
    /// inferred invariants.
    pub fn with_kb(domain: Arc<Domain>, kb: Option<crate::KnowledgeBase>) -> Self {
        let objects = kb.as_ref().map(TypedObjects::from_kb).unwrap_or_default();
        Self { catalog: DomainCatalog::new(domain, objects), task: None, invariants: None, kb }
    }

    /// The inferred invariants, if a problem was grounded.
    pub fn invariants(&self) -> Option<&super::invariants::InferredInvariants> {
        self.invariants.as_ref()
    }

    /// The initial state.
    pub fn initial_state(&self) -> Option<&crate::KnowledgeBase> {
        self.kb.as_ref()
    }

    /// The analysis input for `document` in this context.
    pub fn input<'s>(&'s self, document: &'s crate::TreeDocument) -> super::AnalysisInput<'s> {
        let mut input = super::AnalysisInput::new(document);
        input.catalog = &self.catalog;
        input.initial_state = self.kb.as_ref();
        input.universe = Some(Universe::from_objects(self.catalog.objects()));
        input.inferred_invariants = self.invariants.as_ref();
        input.goal = self.task.as_ref().and_then(|task| task.goal.as_ref());
        input
    }
}
