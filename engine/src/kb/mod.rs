//! The knowledge base (the blackboard, thesis ch. 2.3): typed objects in a type hierarchy,
//! ground atoms under the closed-world assumption, numeric fluents and pose-valued functions.
//!
//! Every entry carries the KB [`KnowledgeBase::version`] at which it last changed, so analysis
//! and rule matching can work incrementally ("what changed since version v?").
//!
//! Names are case-insensitive (as in PDDL) and stored lower-cased. An atom that was never
//! asserted, or was retracted, is false (closed world). Objects named in an asserted atom that
//! were not declared are declared with type `object`.

mod file;
mod symbols;

use nalgebra::Isometry3;
use rustc_hash::FxHashMap;
use thiserror::Error;

pub use file::{KbFileError, KnowledgeBaseFile, PoseValue};
pub use symbols::{Symbol, SymbolTable};

use crate::span::SourceError;

/// The root of every type hierarchy.
pub const OBJECT_TYPE: &str = "object";

/// Why a knowledge-base update was refused.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum KbError {
    /// A type was used before it was declared.
    #[error("unknown type `{0}`")]
    UnknownType(String),
    /// Declaring this parent would make the type hierarchy cyclic.
    #[error("type `{child}` cannot have parent `{parent}`: the hierarchy would become cyclic")]
    TypeCycle {
        /// The type being declared.
        child: String,
        /// Its requested parent.
        parent: String,
    },
    /// An object was declared again with a different type.
    #[error("object `{object}` is already of type `{existing}`, cannot redeclare it as `{requested}`")]
    ObjectTypeConflict {
        /// The object.
        object: String,
        /// Its type.
        existing: String,
        /// The conflicting type.
        requested: String,
    },
    /// A fact or value in text form could not be parsed.
    #[error(transparent)]
    Syntax(#[from] SourceError),
    /// A fluent value is not a finite number.
    #[error("fluent {0} must be a finite number")]
    NotFinite(String),
}

/// A value that remembers the KB version of its last change.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Versioned<T> {
    /// The value.
    pub value: T,
    /// [`KnowledgeBase::version`] right after the change.
    pub version: u64,
}

/// How many atom changes the KB remembers for [`KnowledgeBase::atom_changes_since`].
pub const ATOM_LOG_CAPACITY: usize = 1 << 16;

/// An atom's truth, when it last changed and its number in the change log.
#[derive(Clone, Copy, Debug)]
struct AtomEntry {
    value: bool,
    version: u64,
    id: u32,
}

/// The change log no longer holds every change after the version asked for: the caller
/// must re-read the atoms it watches.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Error)]
#[error("the knowledge base's change log starts after version {asked} (changes through {dropped_through} were dropped)")]
pub struct ChangesDropped {
    /// The version asked for.
    pub asked: u64,
    /// The newest version no longer in the log.
    pub dropped_through: u64,
}

/// The knowledge base. See the module documentation.
#[derive(Clone, Debug)]
pub struct KnowledgeBase {
    symbols: SymbolTable,
    object_type: Symbol,
    /// parent of each declared type (the root maps to itself).
    type_parent: FxHashMap<Symbol, Symbol>,
    /// Declared types in declaration order.
    type_order: Vec<Symbol>,
    /// Objects of each type, including objects of its subtypes, in declaration order.
    objects_by_type: FxHashMap<Symbol, Vec<Symbol>>,
    /// Declared objects and their types, in declaration order.
    objects: Vec<(Symbol, Symbol)>,
    object_type_of: FxHashMap<Symbol, Symbol>,
    /// Atoms keyed by `[predicate, args…]`; `value == false` keeps the version of a retraction.
    atoms: FxHashMap<Box<[Symbol]>, AtomEntry>,
    /// The key of each atom by its number ([`AtomEntry::id`]).
    atom_keys: Vec<Box<[Symbol]>>,
    /// The latest atom changes, oldest first, as `(version, atom number)`; at most
    /// [`ATOM_LOG_CAPACITY`] ([`KnowledgeBase::atom_changes_since`]).
    atom_log: std::collections::VecDeque<(u64, u32)>,
    /// The version of the newest change dropped from `atom_log` (0: none dropped).
    atom_log_dropped_through: u64,
    /// Fluents keyed by `[function, args…]`.
    fluents: FxHashMap<Box<[Symbol]>, Versioned<f64>>,
    /// Poses keyed by `[function, args…]`.
    poses: FxHashMap<Box<[Symbol]>, Versioned<Isometry3<f64>>>,
    version: u64,
}

impl Default for KnowledgeBase {
    fn default() -> Self {
        Self::new()
    }
}

impl KnowledgeBase {
    /// An empty KB with the root type `object`.
    pub fn new() -> Self {
        let mut symbols = SymbolTable::default();
        let object_type = symbols.intern(OBJECT_TYPE);
        let mut type_parent = FxHashMap::default();
        type_parent.insert(object_type, object_type);
        let mut objects_by_type = FxHashMap::default();
        objects_by_type.insert(object_type, Vec::new());
        Self {
            symbols,
            object_type,
            type_parent,
            type_order: vec![object_type],
            objects_by_type,
            objects: Vec::new(),
            object_type_of: FxHashMap::default(),
            atoms: FxHashMap::default(),
            atom_keys: Vec::new(),
            atom_log: std::collections::VecDeque::new(),
            atom_log_dropped_through: 0,
            fluents: FxHashMap::default(),
            poses: FxHashMap::default(),
            version: 0,
        }
    }

    /// The version counter: incremented by every change.
    pub fn version(&self) -> u64 {
        self.version
    }

    /// The symbol table (for compiling formulas against this KB).
    pub fn symbols(&self) -> &SymbolTable {
        &self.symbols
    }

    /// Interns a name in this KB's symbol table.
    pub fn intern(&mut self, name: &str) -> Symbol {
        self.symbols.intern(name)
    }

    /// The name of a symbol.
    pub fn name(&self, symbol: Symbol) -> &str {
        self.symbols.name(symbol)
    }

    // ---- types and objects ----------------------------------------------------------------

    /// Declares `name` as a subtype of `parent` (default `object`). Redeclaring with the same
    /// parent is a no-op.
    pub fn add_type(&mut self, name: &str, parent: Option<&str>) -> Result<Symbol, KbError> {
        let parent_symbol = match parent {
            Some(parent) => self.type_symbol(parent)?,
            None => self.object_type,
        };
        let symbol = self.symbols.intern(name);
        if symbol == self.object_type {
            return Ok(symbol);
        }
        if let std::collections::hash_map::Entry::Vacant(entry) = self.type_parent.entry(symbol) {
            // A new type has no subtypes and no objects yet: no cycle is possible and the
            // index only gains an empty entry (so a chain of n types loads in O(n)).
            entry.insert(parent_symbol);
            self.type_order.push(symbol);
            self.objects_by_type.insert(symbol, Vec::new());
            self.bump();
            return Ok(symbol);
        }
        if self.is_subtype(parent_symbol, symbol) {
            return Err(KbError::TypeCycle { child: name.to_lowercase(), parent: self.name(parent_symbol).to_owned() });
        }
        if self.type_parent.get(&symbol) == Some(&parent_symbol) {
            return Ok(symbol);
        }
        self.type_parent.insert(symbol, parent_symbol);
        self.rebuild_type_index();
        self.bump();
        Ok(symbol)
    }

    /// `true` if `ty` is `ancestor` or one of its descendants.
    pub fn is_subtype(&self, ty: Symbol, ancestor: Symbol) -> bool {
        let mut current = ty;
        for _ in 0..=self.type_parent.len() {
            if current == ancestor {
                return true;
            }
            match self.type_parent.get(&current) {
                Some(&parent) if parent != current => current = parent,
                _ => return false,
            }
        }
        false
    }

    /// Declared types (in declaration order) with their parents; `object` has none.
    pub fn types(&self) -> impl Iterator<Item = (&str, Option<&str>)> {
        self.type_order.iter().map(|&ty| {
            let parent = self.type_parent.get(&ty).copied().filter(|&p| p != ty);
            (self.name(ty), parent.map(|p| self.name(p)))
        })
    }

    /// The symbol of a declared type.
    pub fn type_symbol(&self, name: &str) -> Result<Symbol, KbError> {
        self.symbols
            .lookup(name)
            .filter(|symbol| self.type_parent.contains_key(symbol))
            .ok_or_else(|| KbError::UnknownType(name.to_lowercase()))
    }

    /// Declares an object of type `ty` (default `object`).
    pub fn add_object(&mut self, name: &str, ty: Option<&str>) -> Result<Symbol, KbError> {
        let ty = match ty {
            Some(ty) => self.type_symbol(ty)?,
            None => self.object_type,
        };
        let symbol = self.symbols.intern(name);
        if let Some(&existing) = self.object_type_of.get(&symbol) {
            if existing == ty {
                return Ok(symbol);
            }
            if existing == self.object_type {
                // Auto-declared as `object` by an atom: refine its type.
                self.object_type_of.insert(symbol, ty);
                if let Some(entry) = self.objects.iter_mut().find(|(object, _)| *object == symbol) {
                    entry.1 = ty;
                }
                self.rebuild_type_index();
                self.bump();
                return Ok(symbol);
            }
            return Err(KbError::ObjectTypeConflict {
                object: self.name(symbol).to_owned(),
                existing: self.name(existing).to_owned(),
                requested: self.name(ty).to_owned(),
            });
        }
        self.object_type_of.insert(symbol, ty);
        self.objects.push((symbol, ty));
        self.index_object(symbol, ty);
        self.bump();
        Ok(symbol)
    }

    /// The type of a declared object.
    pub fn object_type(&self, object: &str) -> Option<&str> {
        let symbol = self.symbols.lookup(object)?;
        self.object_type_of.get(&symbol).map(|&ty| self.name(ty))
    }

    /// Declared objects (in declaration order) with their types.
    pub fn objects(&self) -> impl Iterator<Item = (&str, &str)> {
        self.objects.iter().map(|&(object, ty)| (self.name(object), self.name(ty)))
    }

    /// Objects of type `ty` or one of its subtypes, in declaration order (no allocation).
    pub fn objects_of_type_ids(&self, ty: Symbol) -> &[Symbol] {
        self.objects_by_type.get(&ty).map_or(&[], Vec::as_slice)
    }

    /// The root type `object`.
    pub fn object_type_symbol(&self) -> Symbol {
        self.object_type
    }

    // ---- atoms ------------------------------------------------------------------------------

    /// Makes `(predicate args…)` true.
    pub fn assert_atom(&mut self, predicate: &str, args: &[&str]) {
        self.set_atom(predicate, args, true);
    }

    /// Makes `(predicate args…)` false.
    pub fn retract_atom(&mut self, predicate: &str, args: &[&str]) {
        self.set_atom(predicate, args, false);
    }

    /// Sets the truth of `(predicate args…)`. Undeclared objects are declared as `object`.
    pub fn set_atom(&mut self, predicate: &str, args: &[&str], value: bool) {
        let mut key = Vec::with_capacity(args.len() + 1);
        key.push(self.symbols.intern(predicate));
        for arg in args {
            let symbol = self.symbols.intern(arg);
            if value && !self.object_type_of.contains_key(&symbol) {
                self.object_type_of.insert(symbol, self.object_type);
                self.objects.push((symbol, self.object_type));
                self.index_object(symbol, self.object_type);
            }
            key.push(symbol);
        }
        self.set_atom_ids(&key, value);
    }

    /// Sets the truth of the atom `key = [predicate, args…]` given as symbols.
    pub fn set_atom_ids(&mut self, key: &[Symbol], value: bool) {
        let current = self.atoms.get(key).is_some_and(|entry| entry.value);
        if current == value {
            return;
        }
        let version = self.bump();
        let id = if let Some(entry) = self.atoms.get_mut(key) {
            entry.value = value;
            entry.version = version;
            entry.id
        } else {
            let id = self.atom_keys.len() as u32;
            self.atom_keys.push(key.into());
            self.atoms.insert(key.into(), AtomEntry { value, version, id });
            id
        };
        if self.atom_log.len() == ATOM_LOG_CAPACITY
            && let Some((dropped, _)) = self.atom_log.pop_front()
        {
            self.atom_log_dropped_through = dropped;
        }
        self.atom_log.push_back((version, id));
    }

    /// `true` iff `(predicate args…)` was asserted (closed world).
    pub fn holds(&self, predicate: &str, args: &[&str]) -> bool {
        let Some(key) = self.lookup_key(predicate, args) else { return false };
        self.holds_ids(&key)
    }

    /// `true` iff the atom `key = [predicate, args…]` holds. Does not allocate.
    pub fn holds_ids(&self, key: &[Symbol]) -> bool {
        self.atoms.get(key).is_some_and(|entry| entry.value)
    }

    /// The version at which the atom last changed (0 if never).
    pub fn atom_version_ids(&self, key: &[Symbol]) -> u64 {
        self.atoms.get(key).map_or(0, |entry| entry.version)
    }

    /// The atoms that changed after `version`, oldest change first, as `(key, true now)` (an
    /// atom changed twice appears twice) — what an incremental rule matcher reads instead of
    /// re-evaluating its rules. Costs O(changes), not O(atoms). Fails when the log no longer
    /// reaches back to `version` (more than [`ATOM_LOG_CAPACITY`] changes since).
    pub fn atom_changes_since(&self, version: u64) -> Result<impl Iterator<Item = (&[Symbol], bool)> + '_, ChangesDropped> {
        if version < self.atom_log_dropped_through {
            return Err(ChangesDropped { asked: version, dropped_through: self.atom_log_dropped_through });
        }
        let start = self.atom_log.partition_point(|&(changed, _)| changed <= version);
        Ok(self.atom_log.range(start..).map(|&(_, id)| {
            let key = &*self.atom_keys[id as usize];
            (key, self.atoms.get(key).is_some_and(|entry| entry.value))
        }))
    }

    /// All true atoms as `(predicate, args)` name lists, sorted.
    pub fn true_atoms(&self) -> Vec<(String, Vec<String>)> {
        let mut atoms: Vec<(String, Vec<String>)> =
            self.atoms.iter().filter(|(_, entry)| entry.value).map(|(key, _)| self.key_names(key)).collect();
        atoms.sort();
        atoms
    }

    /// Atoms (true or retracted) that changed after `version`, as `(key, now_true)`.
    pub fn atoms_changed_since(&self, version: u64) -> Vec<(&[Symbol], bool)> {
        let mut changed: Vec<(&[Symbol], bool)> =
            self.atoms.iter().filter(|(_, entry)| entry.version > version).map(|(key, entry)| (&**key, entry.value)).collect();
        changed.sort_by(|a, b| a.0.cmp(b.0));
        changed
    }

    // ---- fluents and poses ------------------------------------------------------------------

    /// Sets the numeric fluent `(function args…)`.
    pub fn set_fluent(&mut self, function: &str, args: &[&str], value: f64) -> Result<(), KbError> {
        if !value.is_finite() {
            return Err(KbError::NotFinite(format!("({function} {})", args.join(" "))));
        }
        let key = self.intern_key(function, args);
        self.set_fluent_ids(&key, value);
        Ok(())
    }

    /// Sets the fluent `key = [function, args…]`; non-finite values are ignored.
    pub fn set_fluent_ids(&mut self, key: &[Symbol], value: f64) {
        if !value.is_finite() || self.fluents.get(key).is_some_and(|entry| entry.value.to_bits() == value.to_bits()) {
            return;
        }
        let version = self.bump();
        match self.fluents.get_mut(key) {
            Some(entry) => *entry = Versioned { value, version },
            None => {
                self.fluents.insert(key.into(), Versioned { value, version });
            }
        }
    }

    /// The value of `(function args…)`, `None` if undefined.
    pub fn fluent(&self, function: &str, args: &[&str]) -> Option<f64> {
        self.fluent_ids(&self.lookup_key(function, args)?)
    }

    /// The value of the fluent `key`, `None` if undefined. Does not allocate.
    pub fn fluent_ids(&self, key: &[Symbol]) -> Option<f64> {
        self.fluents.get(key).map(|entry| entry.value)
    }

    /// All defined fluents as `(function, args, value)`, sorted by name.
    pub fn fluents(&self) -> Vec<(String, Vec<String>, f64)> {
        let mut fluents: Vec<(String, Vec<String>, f64)> = self
            .fluents
            .iter()
            .map(|(key, entry)| {
                let (function, args) = self.key_names(key);
                (function, args, entry.value)
            })
            .collect();
        fluents.sort_by(|a, b| (&a.0, &a.1).cmp(&(&b.0, &b.1)));
        fluents
    }

    /// Sets the pose-valued function `(function args…)`, e.g. `(pose cup)`.
    pub fn set_pose(&mut self, function: &str, args: &[&str], pose: Isometry3<f64>) {
        let key = self.intern_key(function, args);
        self.set_pose_ids(&key, pose);
    }

    /// Sets the pose `key = [function, args…]`.
    pub fn set_pose_ids(&mut self, key: &[Symbol], pose: Isometry3<f64>) {
        if self.poses.get(key).is_some_and(|entry| entry.value == pose) {
            return;
        }
        let version = self.bump();
        match self.poses.get_mut(key) {
            Some(entry) => *entry = Versioned { value: pose, version },
            None => {
                self.poses.insert(key.into(), Versioned { value: pose, version });
            }
        }
    }

    /// The pose `(function args…)`, `None` if undefined.
    pub fn pose(&self, function: &str, args: &[&str]) -> Option<Isometry3<f64>> {
        self.pose_ids(&self.lookup_key(function, args)?)
    }

    /// The pose `key`, `None` if undefined. Does not allocate.
    pub fn pose_ids(&self, key: &[Symbol]) -> Option<Isometry3<f64>> {
        self.poses.get(key).map(|entry| entry.value)
    }

    /// All defined poses as `(function, args, pose)`, sorted by name.
    pub fn poses(&self) -> Vec<(String, Vec<String>, Isometry3<f64>)> {
        let mut poses: Vec<(String, Vec<String>, Isometry3<f64>)> = self
            .poses
            .iter()
            .map(|(key, entry)| {
                let (function, args) = self.key_names(key);
                (function, args, entry.value)
            })
            .collect();
        poses.sort_by(|a, b| (&a.0, &a.1).cmp(&(&b.0, &b.1)));
        poses
    }

    // ---- text ----------------------------------------------------------------------------

    /// Applies a fact written as text: `(at p1 l1)` asserts, `(not (at p1 l1))` retracts,
    /// `(= (battery r1) 0.5)` sets a fluent.
    pub fn apply_fact(&mut self, text: &str) -> Result<(), KbError> {
        let fact = file::parse_fact(text)?;
        file::apply_parsed_fact(self, &fact)
    }

    /// A sorted, one-fact-per-line rendering of the state (objects, true atoms, fluents, poses).
    pub fn describe(&self) -> String {
        file::describe(self)
    }

    // ---- internals -----------------------------------------------------------------------

    fn bump(&mut self) -> u64 {
        self.version += 1;
        self.version
    }

    fn intern_key(&mut self, head: &str, args: &[&str]) -> Vec<Symbol> {
        let mut key = Vec::with_capacity(args.len() + 1);
        key.push(self.symbols.intern(head));
        key.extend(args.iter().map(|arg| self.symbols.intern(arg)));
        key
    }

    fn lookup_key(&self, head: &str, args: &[&str]) -> Option<Vec<Symbol>> {
        let mut key = Vec::with_capacity(args.len() + 1);
        key.push(self.symbols.lookup(head)?);
        for arg in args {
            key.push(self.symbols.lookup(arg)?);
        }
        Some(key)
    }

    fn key_names(&self, key: &[Symbol]) -> (String, Vec<String>) {
        let head = key.first().map(|&s| self.name(s).to_owned()).unwrap_or_default();
        let args = key.iter().skip(1).map(|&s| self.name(s).to_owned()).collect();
        (head, args)
    }

    fn index_object(&mut self, object: Symbol, ty: Symbol) {
        let mut current = ty;
        for _ in 0..=self.type_parent.len() {
            self.objects_by_type.entry(current).or_default().push(object);
            match self.type_parent.get(&current) {
                Some(&parent) if parent != current => current = parent,
                _ => break,
            }
        }
    }

    fn rebuild_type_index(&mut self) {
        self.objects_by_type.clear();
        for &ty in &self.type_order {
            self.objects_by_type.insert(ty, Vec::new());
        }
        let objects = std::mem::take(&mut self.objects);
        for &(object, ty) in &objects {
            self.index_object(object, ty);
        }
        self.objects = objects;
    }
}
