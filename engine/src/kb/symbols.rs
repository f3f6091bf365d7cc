//! Interned names: predicates, functions, types and objects share one table per knowledge base.

use rustc_hash::FxHashMap;

/// An interned, lower-cased name (PDDL names are case-insensitive).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Symbol(pub u32);

/// The name ↔ [`Symbol`] table.
#[derive(Clone, Debug, Default)]
pub struct SymbolTable {
    names: Vec<String>,
    index: FxHashMap<String, Symbol>,
}

impl SymbolTable {
    /// Interns `name` (lower-cased) and returns its symbol.
    pub fn intern(&mut self, name: &str) -> Symbol {
        if let Some(&symbol) = self.index.get(name) {
            return symbol;
        }
        let lower = name.to_lowercase();
        if let Some(&symbol) = self.index.get(&lower) {
            return symbol;
        }
        let symbol = Symbol(self.names.len() as u32);
        self.names.push(lower.clone());
        self.index.insert(lower, symbol);
        symbol
    }

    /// The symbol of `name` if it was interned.
    pub fn lookup(&self, name: &str) -> Option<Symbol> {
        self.index.get(name).copied().or_else(|| self.index.get(&name.to_lowercase()).copied())
    }

    /// The name of `symbol` (empty for a symbol of another table).
    pub fn name(&self, symbol: Symbol) -> &str {
        self.names.get(symbol.0 as usize).map_or("", String::as_str)
    }

    /// Number of interned names.
    pub fn len(&self) -> usize {
        self.names.len()
    }

    /// `true` if nothing was interned.
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }
}
