//! Bit sets over a DSN's atoms, so that simulating STRIPS models while ordering does not
//! allocate.

use rustc_hash::FxHashMap;

use crate::kb::{KnowledgeBase, Symbol};
use crate::model::ModelAtom;

/// The ground atoms a DSN's models mention, numbered.
#[derive(Clone, Debug, Default)]
pub(crate) struct AtomUniverse {
    keys: Vec<Box<[Symbol]>>,
    index: FxHashMap<Box<[Symbol]>, usize>,
}

impl AtomUniverse {
    /// The number of `atom`, numbering it if it is new.
    pub fn index(&mut self, atom: &ModelAtom, kb: &mut KnowledgeBase) -> usize {
        let key = super::atom_key(atom, kb);
        if let Some(&index) = self.index.get(&key) {
            return index;
        }
        self.keys.push(key.clone());
        self.index.insert(key, self.keys.len() - 1);
        self.keys.len() - 1
    }

    /// The atoms' KB keys, by number.
    pub fn keys(&self) -> &[Box<[Symbol]>] {
        &self.keys
    }

    /// Words of a set over this universe.
    pub fn words(&self) -> usize {
        self.keys.len().div_ceil(64).max(1)
    }
}

/// A set of atom numbers.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct AtomSet {
    words: Vec<u64>,
}

impl AtomSet {
    /// An empty set of `words` 64-bit words.
    pub(crate) fn with_words(words: usize) -> Self {
        Self { words: vec![0; words] }
    }

    /// Grows (never shrinks) the set to `words` words.
    pub(crate) fn resize(&mut self, words: usize) {
        if self.words.len() < words {
            self.words.resize(words, 0);
        }
    }

    /// Adds atom `index`, growing the set if needed.
    pub(crate) fn insert(&mut self, index: usize) {
        let word = index / 64;
        if word >= self.words.len() {
            self.words.resize(word + 1, 0);
        }
        self.words[word] |= 1 << (index % 64);
    }

    /// Whether atom `index` is in the set.
    pub fn contains(&self, index: usize) -> bool {
        self.words.get(index / 64).is_some_and(|word| word & (1 << (index % 64)) != 0)
    }

    pub(crate) fn clear(&mut self) {
        self.words.fill(0);
    }

    pub(crate) fn fill(&mut self) {
        self.words.fill(u64::MAX);
    }

    pub(crate) fn copy_from(&mut self, other: &Self) {
        self.words.copy_from_slice(&other.words);
    }

    pub(crate) fn insert_all(&mut self, other: &Self) {
        for (word, add) in self.words.iter_mut().zip(&other.words) {
            *word |= add;
        }
    }

    pub(crate) fn remove_all(&mut self, other: &Self) {
        for (word, del) in self.words.iter_mut().zip(&other.words) {
            *word &= !del;
        }
    }

    /// `self ⊆ superset ∪ unknown`.
    pub(crate) fn subset_of_or(&self, superset: &Self, unknown: &Self) -> bool {
        self.words.iter().zip(&superset.words).zip(&unknown.words).all(|((word, sup), unk)| word & !(sup | unk) == 0)
    }

    /// `self ∩ other ⊆ unknown`.
    pub(crate) fn disjoint_or(&self, other: &Self, unknown: &Self) -> bool {
        self.words.iter().zip(&other.words).zip(&unknown.words).all(|((word, oth), unk)| word & oth & !unk == 0)
    }

    /// `self ∩ other = ∅`.
    pub(crate) fn disjoint(&self, other: &Self) -> bool {
        self.words.iter().zip(&other.words).all(|(word, oth)| word & oth == 0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_operations_follow_strips() {
        let mut state = AtomSet::with_words(2);
        let unknown = AtomSet::with_words(2);
        state.insert(3);
        state.insert(70);
        let mut needs = AtomSet::with_words(2);
        needs.insert(70);
        assert!(needs.subset_of_or(&state, &unknown));
        needs.insert(5);
        assert!(!needs.subset_of_or(&state, &unknown));
        let mut unknown_five = unknown.clone();
        unknown_five.insert(5);
        assert!(needs.subset_of_or(&state, &unknown_five), "an unknown atom may hold");
        state.remove_all(&needs);
        assert!(!state.contains(70) && state.contains(3));
        assert!(needs.disjoint(&state));
    }
}
