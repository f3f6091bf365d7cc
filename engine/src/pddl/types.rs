//! The type hierarchy of a domain and the typed objects of a problem.

use std::collections::{BTreeMap, BTreeSet};

use super::ast::{Domain, Problem, TypedName};
use super::check::CheckError;
use crate::kb::{KnowledgeBase, OBJECT_TYPE};

/// A domain's types with their parents (`either` parents allowed); `object` is the root.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct TypeHierarchy {
    /// Each declared type with its direct parents (`object` for a top-level type).
    parents: BTreeMap<String, Vec<String>>,
    /// Each type with itself and all its ancestors.
    ancestors: BTreeMap<String, BTreeSet<String>>,
}

impl TypeHierarchy {
    /// The hierarchy of `domain`'s `:types`. Parents must be declared (or `object`); cycles are
    /// errors.
    pub fn from_domain(domain: &Domain) -> Result<Self, CheckError> {
        Self::from_declarations(&domain.types)
    }

    /// The hierarchy of type declarations `name - parent(s)`.
    pub fn from_declarations(declarations: &[TypedName]) -> Result<Self, CheckError> {
        let mut parents: BTreeMap<String, Vec<String>> = BTreeMap::new();
        parents.insert(OBJECT_TYPE.to_owned(), Vec::new());
        for declaration in declarations {
            if declaration.name == OBJECT_TYPE {
                continue;
            }
            let entry = parents.entry(declaration.name.clone()).or_default();
            let declared = if declaration.types.is_empty() { vec![OBJECT_TYPE.to_owned()] } else { declaration.types.clone() };
            for parent in declared {
                if !entry.contains(&parent) {
                    entry.push(parent);
                }
            }
        }
        for declaration in declarations {
            for parent in &declaration.types {
                if !parents.contains_key(parent) {
                    return Err(CheckError::new(declaration.span, format!("a declared parent type (`{parent}` is not declared)")));
                }
            }
        }
        // Ancestor closure by depth-first search; a type reached from itself is a cycle.
        let mut ancestors: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
        for ty in parents.keys() {
            let mut seen: BTreeSet<String> = BTreeSet::new();
            let mut stack: Vec<&String> = parents[ty].iter().collect();
            while let Some(current) = stack.pop() {
                if current == ty {
                    let span = declarations.iter().find(|d| &d.name == ty).map(|d| d.span).unwrap_or_default();
                    return Err(CheckError::new(span, format!("an acyclic type hierarchy (`{ty}` is its own ancestor)")));
                }
                if seen.insert(current.clone()) {
                    stack.extend(parents.get(current).into_iter().flatten());
                }
            }
            seen.insert(ty.clone());
            seen.insert(OBJECT_TYPE.to_owned());
            ancestors.insert(ty.clone(), seen);
        }
        Ok(Self { parents, ancestors })
    }

    /// `true` if `ty` is declared (or is `object`).
    pub fn is_declared(&self, ty: &str) -> bool {
        self.parents.contains_key(ty)
    }

    /// The declared types (including `object`), sorted.
    pub fn types(&self) -> impl Iterator<Item = &str> {
        self.parents.keys().map(String::as_str)
    }

    /// The direct parents of `ty` (empty for `object` and unknown types).
    pub fn parents(&self, ty: &str) -> &[String] {
        self.parents.get(ty).map_or(&[], Vec::as_slice)
    }

    /// `ty` with all its ancestors (including `object`); just `{ty, object}` if undeclared.
    pub fn ancestors(&self, ty: &str) -> BTreeSet<String> {
        self.ancestors.get(ty).cloned().unwrap_or_else(|| [ty.to_owned(), OBJECT_TYPE.to_owned()].into())
    }

    /// `true` if `ty` is `ancestor` or one of its descendants.
    pub fn is_subtype(&self, ty: &str, ancestor: &str) -> bool {
        ty == ancestor || ancestor == OBJECT_TYPE || self.ancestors.get(ty).is_some_and(|set| set.contains(ancestor))
    }

    /// `true` if a term of type `types` (a union; empty means `object`) may stand where
    /// `allowed` (a union; empty means `object`) is required: every alternative of `types` is a
    /// subtype of some alternative of `allowed`.
    pub fn conforms(&self, types: &[String], allowed: &[String]) -> bool {
        if allowed.is_empty() || allowed.iter().any(|a| a == OBJECT_TYPE) {
            return true;
        }
        if types.is_empty() {
            return false;
        }
        types.iter().all(|ty| allowed.iter().any(|a| self.is_subtype(ty, a)))
    }

    /// The types in topological order (parents first), each with its first parent — the form a
    /// [`KnowledgeBase`] (single inheritance) can hold.
    pub fn single_parent_order(&self) -> Vec<(&str, Option<&str>)> {
        let mut order: Vec<(&str, Option<&str>)> = Vec::new();
        let mut placed: BTreeSet<&str> = BTreeSet::new();
        placed.insert(OBJECT_TYPE);
        while placed.len() < self.parents.len() {
            let before = placed.len();
            for (ty, parents) in &self.parents {
                if placed.contains(ty.as_str()) || !parents.iter().all(|p| placed.contains(p.as_str())) {
                    continue;
                }
                placed.insert(ty);
                order.push((ty, parents.first().map(String::as_str).filter(|p| *p != OBJECT_TYPE)));
            }
            if placed.len() == before {
                break; // unreachable for a hierarchy built by `from_declarations` (acyclic)
            }
        }
        order
    }
}

/// An object (problem object or domain constant) with its declared type(s) and all of their
/// ancestors.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TypedObject {
    /// The object name.
    pub name: String,
    /// The declared type(s) (`object` when untyped).
    pub declared: Vec<String>,
    /// The declared types and all their ancestors, including `object`.
    pub types: BTreeSet<String>,
}

impl TypedObject {
    /// `true` if the object may stand where one of `allowed` (empty: `object`) is required.
    pub fn conforms(&self, allowed: &[String]) -> bool {
        allowed.is_empty() || allowed.iter().any(|ty| self.types.contains(ty))
    }

    /// The declared type as text: `crate` or `(either a b)`.
    pub fn declared_text(&self) -> String {
        match self.declared.as_slice() {
            [single] => single.clone(),
            many => format!("(either {})", many.join(" ")),
        }
    }
}

/// The objects of a task (domain constants, then problem objects) with their types.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct TypedObjects {
    hierarchy: TypeHierarchy,
    objects: Vec<TypedObject>,
    index: BTreeMap<String, usize>,
}

impl TypedObjects {
    /// Domain constants and problem objects. Types must be declared; an object declared twice
    /// gets the union of its types.
    pub fn new(domain: &Domain, problem: Option<&Problem>) -> Result<Self, CheckError> {
        let mut objects = Self { hierarchy: TypeHierarchy::from_domain(domain)?, objects: Vec::new(), index: BTreeMap::new() };
        let problem_objects = problem.map_or(&[][..], |p| p.objects.as_slice());
        for declared in domain.constants.iter().chain(problem_objects) {
            if let Some(ty) = declared.types.iter().find(|ty| !objects.hierarchy.is_declared(ty)) {
                return Err(CheckError::new(declared.span, format!("a declared type for `{}` (`{ty}` is not declared)", declared.name)));
            }
            objects.add(&declared.name, &declared.types);
        }
        Ok(objects)
    }

    /// The objects of a knowledge base, with the KB's types.
    pub fn from_kb(kb: &KnowledgeBase) -> Self {
        let declarations: Vec<TypedName> = kb
            .types()
            .filter(|(ty, _)| *ty != OBJECT_TYPE)
            .map(|(ty, parent)| TypedName::new(ty, &parent.into_iter().collect::<Vec<_>>()))
            .collect();
        let hierarchy = TypeHierarchy::from_declarations(&declarations).unwrap_or_default();
        let mut objects = Self { hierarchy, objects: Vec::new(), index: BTreeMap::new() };
        for (name, ty) in kb.objects() {
            objects.add(name, &[ty.to_owned()]);
        }
        objects
    }

    /// Adds an object of `types` (empty: `object`), or widens the types of an existing one.
    pub fn add(&mut self, name: &str, types: &[String]) {
        let declared: Vec<String> = if types.is_empty() { vec![OBJECT_TYPE.to_owned()] } else { types.to_vec() };
        let mut closure = BTreeSet::new();
        for ty in &declared {
            closure.extend(self.hierarchy.ancestors(ty));
        }
        let name = name.to_lowercase();
        if let Some(&index) = self.index.get(&name) {
            let object = &mut self.objects[index];
            for ty in declared {
                if !object.declared.contains(&ty) && ty != OBJECT_TYPE {
                    object.declared.retain(|t| t != OBJECT_TYPE);
                    object.declared.push(ty);
                }
            }
            object.types.extend(closure);
            return;
        }
        self.index.insert(name.clone(), self.objects.len());
        self.objects.push(TypedObject { name, declared, types: closure });
    }

    /// The type hierarchy.
    pub fn hierarchy(&self) -> &TypeHierarchy {
        &self.hierarchy
    }

    /// The object named `name`.
    pub fn get(&self, name: &str) -> Option<&TypedObject> {
        self.index.get(name).or_else(|| self.index.get(&name.to_lowercase())).map(|&i| &self.objects[i])
    }

    /// The position of `name` in declaration order (see [`TypedObjects::at`]).
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.index.get(name).or_else(|| self.index.get(&name.to_lowercase())).copied()
    }

    /// The object at a position in declaration order.
    pub fn at(&self, index: usize) -> Option<&TypedObject> {
        self.objects.get(index)
    }

    /// All objects, constants first, in declaration order.
    pub fn iter(&self) -> impl Iterator<Item = &TypedObject> {
        self.objects.iter()
    }

    /// Number of objects.
    pub fn len(&self) -> usize {
        self.objects.len()
    }

    /// `true` if there are no objects.
    pub fn is_empty(&self) -> bool {
        self.objects.is_empty()
    }

    /// The objects that may stand where `allowed` (a union; empty: `object`) is required.
    pub fn of_types<'s>(&'s self, allowed: &'s [String]) -> impl Iterator<Item = &'s TypedObject> + 's {
        self.objects.iter().filter(move |object| object.conforms(allowed))
    }
}
