//! Knowledge bases built from a domain and problem: the tree executor's initial state.

use super::ast::{Domain, Problem};
use super::ground::{GroundError, GroundTask};
use crate::kb::KnowledgeBase;
use crate::limits::Limits;

impl GroundTask {
    /// The initial state as a knowledge base: the domain's types, the objects (constants and
    /// problem objects), the initial atoms and fluents.
    ///
    /// A [`KnowledgeBase`] has single inheritance and one type per object: a type declared with
    /// `(either a b)` parents gets its first parent, an object of several types its first type.
    pub fn initial_kb(&self) -> KnowledgeBase {
        let mut kb = KnowledgeBase::new();
        // The hierarchy is acyclic and listed parents first, and every object's type is one of
        // its types: these insertions cannot fail, so their results carry no information.
        for (ty, parent) in self.objects.hierarchy().single_parent_order() {
            let _ = kb.add_type(ty, parent);
        }
        for object in self.objects.iter() {
            let _ = kb.add_object(&object.name, object.declared.first().map(String::as_str));
        }
        for atom in &self.init_atoms {
            let args: Vec<&str> = atom.args.iter().map(String::as_str).collect();
            kb.assert_atom(&atom.predicate, &args);
        }
        for ((function, args), value) in &self.init_fluents {
            let args: Vec<&str> = args.iter().map(String::as_str).collect();
            // Values come from the parser, which accepts finite numbers only.
            let _ = kb.set_fluent(function, &args, *value);
        }
        kb
    }
}

/// The initial-state knowledge base of `problem` (checked against `domain`), without grounding
/// the actions. See [`GroundTask::initial_kb`].
pub fn initial_kb(domain: &Domain, problem: &Problem) -> Result<KnowledgeBase, GroundError> {
    Ok(GroundTask::initial(domain, problem, &Limits::default())?.initial_kb())
}
