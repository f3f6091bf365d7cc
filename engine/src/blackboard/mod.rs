//! The typed blackboard of BehaviorTree.CPP trees and its script language.
//!
//! A [`Blackboard`] holds one scope per tree instance: the main tree's (the root scope) and one
//! per SubTree node, as BT.CPP 4 creates them. A SubTree's scope sees its parent's entries only
//! through its remapped ports (`<SubTree ID="T" goal="{target}"/>`: `goal` in `T` is `target`
//! outside) or, with `_autoremap="true"`, through every key that is not private (`_key`); a key
//! written `@key` is always the root scope's. Entries hold [`Value`]s; an entry may exist
//! without a value (created by `x := y` before `y` failed).
//!
//! Scripts ([`Program`], the language of [`script`]) run against a scope with
//! [`Program::run`], with BT.CPP 4.8's semantics (checked against BT.CPP itself by the
//! differential harness): arithmetic yields reals, `:=` creates an entry and fixes its type at
//! the first value, later assignments convert to that type or fail.

mod eval;
pub mod script;
mod value;

use std::collections::BTreeMap;

pub use eval::ScriptRuntimeError;
pub use script::{Program, ScriptSyntaxError};
pub use value::Value;

/// A BT.CPP port value that names a blackboard entry (`{key}`): the key.
pub(crate) fn entry_reference(value: &str) -> Option<&str> {
    value.strip_prefix('{').and_then(|rest| rest.strip_suffix('}'))
}

/// The entry port `port` names when its text is `value`: `{key}` names `key`, `{=}` the entry
/// of the port's own name; `None` for a text.
pub(crate) fn port_entry<'a>(port: &'a str, value: &'a str) -> Option<&'a str> {
    entry_reference(value).map(|key| if key == "=" { port } else { key })
}

/// A BT.CPP boolean attribute (`true`, `True`, `TRUE`, `1` and the `false` spellings); `None`
/// for anything else.
pub(crate) fn parse_flag(value: &str) -> Option<bool> {
    match value {
        "true" | "True" | "TRUE" | "1" => Some(true),
        "false" | "False" | "FALSE" | "0" => Some(false),
        _ => None,
    }
}

/// A port's text: written in the attribute, or the value of a blackboard entry (`{key}`).
#[derive(Clone, Debug)]
pub(crate) enum PortText {
    Text(String),
    Entry(String),
}

impl PortText {
    pub(crate) fn of(value: &str) -> Self {
        match entry_reference(value) {
            Some(key) => Self::Entry(key.to_owned()),
            None => Self::Text(value.to_owned()),
        }
    }

    /// The text, as BT.CPP's `getInput<std::string>` gives it (`None`: no such entry, or no value).
    pub(crate) fn read(&self, board: &Blackboard, scope: ScopeId) -> Option<String> {
        match self {
            Self::Text(text) => Some(text.clone()),
            Self::Entry(key) => board.get(scope, key).map(ToString::to_string),
        }
    }
}

/// Index of a scope of a [`Blackboard`]; [`Blackboard::ROOT`] is the main tree's.
pub type ScopeId = u32;

/// The entries of every tree instance of a run, and the enum names scripts may use.
#[derive(Clone, Debug, PartialEq)]
pub struct Blackboard {
    scopes: Vec<Scope>,
    enums: BTreeMap<String, i64>,
}

#[derive(Clone, Debug, PartialEq)]
struct Scope {
    entries: BTreeMap<String, Entry>,
    parent: Option<ScopeId>,
    /// Internal key → the parent's key (a SubTree port remapped to `{key}`).
    remapped: BTreeMap<String, String>,
    autoremap: bool,
}

/// An entry: its value, if it has one, and how many times a value was stored in it (BT.CPP's
/// `sequence_id`, which `WasEntryUpdated` and `SkipUnlessUpdated` compare).
#[derive(Clone, Debug, Default, PartialEq)]
struct Entry {
    value: Option<Value>,
    updates: u64,
}

impl Scope {
    fn new(parent: Option<ScopeId>, autoremap: bool) -> Self {
        Self { entries: BTreeMap::new(), parent, remapped: BTreeMap::new(), autoremap }
    }
}

/// Where an entry lives: its scope and its name there.
pub(crate) type Location = (ScopeId, String);

impl Default for Blackboard {
    fn default() -> Self {
        Self::new()
    }
}

impl Blackboard {
    /// The main tree's scope.
    pub const ROOT: ScopeId = 0;

    /// A blackboard with an empty root scope and no enums.
    pub fn new() -> Self {
        Self { scopes: vec![Scope::new(None, false)], enums: BTreeMap::new() }
    }

    /// Adds the scope of a SubTree instance under `parent`; `autoremap` is `_autoremap="true"`.
    pub fn add_scope(&mut self, parent: ScopeId, autoremap: bool) -> ScopeId {
        self.scopes.push(Scope::new(Some(parent), autoremap));
        (self.scopes.len() - 1) as ScopeId
    }

    /// Makes `internal` in `scope` the parent's `external` (a port remapped to `{external}`).
    pub fn remap(&mut self, scope: ScopeId, internal: &str, external: &str) {
        if let Some(scope) = self.scopes.get_mut(scope as usize) {
            scope.remapped.insert(internal.to_owned(), external.to_owned());
        }
    }

    /// Names an enum value scripts may use as a number (BT.CPP's scripting enums).
    pub fn set_enum(&mut self, name: &str, value: i64) {
        self.enums.insert(name.to_owned(), value);
    }

    /// The value of `key` as seen from `scope` (`None`: no such entry, or it has no value).
    pub fn get(&self, scope: ScopeId, key: &str) -> Option<&Value> {
        let (scope, key) = self.resolve(scope, key)?;
        self.value_in(scope, key)
    }

    /// The value of the entry `key` of `scope` itself (a place [`Blackboard::resolve`] gave).
    pub(crate) fn value_in(&self, scope: ScopeId, key: &str) -> Option<&Value> {
        self.scopes.get(scope as usize)?.entries.get(key)?.value.as_ref()
    }

    /// How many times a value was stored in the entry `key` seen from `scope` (`None`: no such
    /// entry). An entry created without a value has 0; removing an entry forgets its count.
    pub fn updates(&self, scope: ScopeId, key: &str) -> Option<u64> {
        let (scope, key) = self.resolve(scope, key)?;
        Some(self.scopes[scope as usize].entries.get(key)?.updates)
    }

    /// Removes the entry `key` of `scope` itself, as BT.CPP's `UnsetBlackboard` does: a key the
    /// scope sees only through remapping, or `@key`, is left alone. Whether there was one.
    pub fn unset(&mut self, scope: ScopeId, key: &str) -> bool {
        self.scopes.get_mut(scope as usize).is_some_and(|scope| scope.entries.remove(key).is_some())
    }

    /// Sets `key` as seen from `scope` to `value`, creating the entry where BT.CPP creates it
    /// (the root for `@key`, the parent for a remapped or autoremapped key). No type check: this
    /// is how a caller seeds a blackboard, and how literal SubTree ports are set.
    pub fn set(&mut self, scope: ScopeId, key: &str, value: Value) {
        let location = self.create(scope, key);
        self.store(&location, value);
    }

    /// The entries of `scope` itself (not those it sees through remapping), by key.
    pub fn entries(&self, scope: ScopeId) -> impl Iterator<Item = (&str, Option<&Value>)> {
        self.scopes
            .get(scope as usize)
            .into_iter()
            .flat_map(|scope| scope.entries.iter().map(|(key, entry)| (key.as_str(), entry.value.as_ref())))
    }

    /// Number of scopes (1 + the SubTree instances).
    pub fn scope_count(&self) -> usize {
        self.scopes.len()
    }

    /// Where `key`, seen from `scope`, lives, if the entry exists (BT.CPP's `getEntry`): its
    /// scope and its name there, borrowed (no allocation on the tick's hot path).
    pub(crate) fn resolve<'a>(&'a self, scope: ScopeId, key: &'a str) -> Option<(ScopeId, &'a str)> {
        if let Some(root_key) = key.strip_prefix('@') {
            return self.resolve(Self::ROOT, root_key);
        }
        let here = self.scopes.get(scope as usize)?;
        if here.entries.contains_key(key) {
            return Some((scope, key));
        }
        let parent = here.parent?;
        if let Some(external) = here.remapped.get(key) {
            return self.resolve(parent, external);
        }
        if here.autoremap && !key.starts_with('_') {
            return self.resolve(parent, key);
        }
        None
    }

    /// Where `key`, seen from `scope`, lives, creating the entry (without a value) if it does
    /// not exist (BT.CPP's `createEntry`: remapped and autoremapped keys in the parent).
    pub(crate) fn create(&mut self, scope: ScopeId, key: &str) -> Location {
        if let Some(root_key) = key.strip_prefix('@') {
            return self.create(Self::ROOT, root_key);
        }
        let index = (scope as usize).min(self.scopes.len() - 1);
        let here = &self.scopes[index];
        if !here.entries.contains_key(key)
            && let Some(parent) = here.parent
        {
            if let Some(external) = here.remapped.get(key).cloned() {
                return self.create(parent, &external);
            }
            if here.autoremap && !key.starts_with('_') {
                return self.create(parent, key);
            }
        }
        self.scopes[index].entries.entry(key.to_owned()).or_default();
        (index as ScopeId, key.to_owned())
    }

    pub(crate) fn value_at(&self, location: &Location) -> Option<&Value> {
        self.scopes.get(location.0 as usize)?.entries.get(&location.1)?.value.as_ref()
    }

    /// Stores `value` in the entry at `location` (creating it if it was removed) and counts the
    /// update, whether or not the value changed (as BT.CPP does).
    pub(crate) fn store(&mut self, location: &Location, value: Value) {
        self.store_at(location.0, &location.1, value);
    }

    /// [`Blackboard::store`] into the entry `key` of `scope` itself (a key [`Blackboard::resolve`]
    /// gave); allocates only to create the entry.
    pub(crate) fn store_at(&mut self, scope: ScopeId, key: &str, value: Value) {
        let Some(scope) = self.scopes.get_mut(scope as usize) else { return };
        let entry = match scope.entries.get_mut(key) {
            Some(entry) => entry,
            None => scope.entries.entry(key.to_owned()).or_default(),
        };
        entry.value = Some(value);
        entry.updates += 1;
    }

    /// Replaces the value at `location` without counting an update (a loop taking an element
    /// out of the queue in its entry, which BT.CPP changes in place).
    pub(crate) fn rewrite(&mut self, location: &Location, value: Value) {
        if let Some(entry) = self.scopes.get_mut(location.0 as usize).and_then(|scope| scope.entries.get_mut(&location.1)) {
            entry.value = Some(value);
        }
    }

    /// Stores `value` as a node's output port does: converted to the type of the entry's
    /// current value, as a script's `=` converts, or an error naming the entry.
    pub(crate) fn store_output(&mut self, location: &Location, value: Value) -> Result<(), ScriptRuntimeError> {
        let value = match self.value_at(location) {
            Some(current) => eval::converted(&location.1, current, value, false)?,
            None => value,
        };
        self.store(location, value);
        Ok(())
    }

    pub(crate) fn enum_value(&self, name: &str) -> Option<i64> {
        self.enums.get(name).copied()
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::float_cmp)]

    use super::*;

    #[test]
    fn subtree_scopes_see_the_parent_through_remapping_or_autoremapping() {
        let mut board = Blackboard::new();
        board.set(Blackboard::ROOT, "target", Value::Int(3));
        let remapped = board.add_scope(Blackboard::ROOT, false);
        board.remap(remapped, "goal", "target");
        assert_eq!(board.get(remapped, "goal"), Some(&Value::Int(3)));
        assert_eq!(board.get(remapped, "target"), None, "an isolated scope does not see unremapped keys");
        board.set(remapped, "goal", Value::Int(4));
        assert_eq!(board.get(Blackboard::ROOT, "target"), Some(&Value::Int(4)), "a remapped key is written outside");
        board.set(remapped, "local", Value::Int(5));
        assert_eq!(board.get(Blackboard::ROOT, "local"), None);

        let auto = board.add_scope(Blackboard::ROOT, true);
        assert_eq!(board.get(auto, "target"), Some(&Value::Int(4)));
        board.set(auto, "made_inside", Value::Int(6));
        assert_eq!(board.get(Blackboard::ROOT, "made_inside"), Some(&Value::Int(6)), "autoremapping creates entries outside");
        board.set(auto, "_private", Value::Int(7));
        assert_eq!(board.get(Blackboard::ROOT, "_private"), None, "private keys stay inside");
        board.set(remapped, "@global", Value::Int(8));
        assert_eq!(board.get(Blackboard::ROOT, "global"), Some(&Value::Int(8)));
        assert_eq!(board.get(auto, "@global"), Some(&Value::Int(8)));
    }
}
