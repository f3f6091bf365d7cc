//! Maximally Specific Trees from patterns (thesis §5.3.1, Fig 5.9 and 5.10).
//!
//! An MST is a sequence root whose children are the pattern's actions in order (it over-fits
//! the pattern on purpose). Refinements:
//! - a repeated unit becomes a Repeat decorator (`NodeKind::Repeat`, times = the median count
//!   over the occurrences) over the action, or over a sequence of the unit's actions (Fig 5.10);
//! - for library patterns p′ ⊂ p (contiguous, shorter), the part of p equal to p′ becomes a
//!   SubTree reference to p′'s tree (Fig 5.9): p = (a1, a2, a3, a4), p′ = (a3, a4) → (a1, a2, p′).
//!   At each position the longest matching library pattern wins.

use umbra_engine::Tree;
use umbra_engine::tree::NodeKind;
use umbra_engine::tree::build::{NodeSpec, action, decorate, sequence, subtree};

use super::{Pattern, PatternItem};

/// An element of a pattern after sub-pattern references were introduced.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum MstItem {
    /// An action (id into the alphabet).
    Action(u32),
    /// A repeated unit of actions.
    Repeat {
        /// The unit.
        unit: Vec<u32>,
        /// Repetitions (median over the occurrences).
        times: u32,
    },
    /// A reference to another pattern (index into the pattern list).
    Reference(usize),
}

/// Replaces contained library patterns by references, for every pattern.
pub fn with_references(patterns: &[Pattern]) -> Vec<Vec<MstItem>> {
    patterns
        .iter()
        .enumerate()
        .map(|(index, pattern)| {
            let mut items = Vec::new();
            let mut position = 0;
            while position < pattern.items.len() {
                let rest = &pattern.items[position..];
                let reference = patterns
                    .iter()
                    .enumerate()
                    .filter(|(other, candidate)| {
                        *other != index && candidate.items.len() < pattern.items.len() && rest.starts_with(&candidate.items)
                    })
                    .max_by_key(|(other, candidate)| (candidate.items.len(), std::cmp::Reverse(*other)));
                if let Some((other, candidate)) = reference {
                    items.push(MstItem::Reference(other));
                    position += candidate.items.len();
                } else {
                    items.push(plain_item(&pattern.items[position], pattern.median_times(position)));
                    position += 1;
                }
            }
            items
        })
        .collect()
}

fn plain_item(item: &PatternItem, times: u32) -> MstItem {
    match (item.repeated, item.unit.as_slice()) {
        (false, [action]) => MstItem::Action(*action),
        _ => MstItem::Repeat { unit: item.unit.clone(), times: times.max(1) },
    }
}

/// The MST of `items`: a memory sequence of the actions, Repeat decorators and SubTree
/// references. `action_names[id]` names the leaves; `tree_names[k]` names pattern k's tree.
pub fn build_mst(items: &[MstItem], action_names: &[String], tree_names: &[String]) -> Tree {
    let name = |id: &u32| action_names.get(*id as usize).map_or("unknown", String::as_str);
    let children: Vec<NodeSpec> = items
        .iter()
        .map(|item| match item {
            MstItem::Action(id) => action(name(id), &[]),
            MstItem::Repeat { unit, times } => {
                let body = match unit.as_slice() {
                    [single] => action(name(single), &[]),
                    many => sequence(many.iter().map(|id| action(name(id), &[]))),
                };
                decorate(NodeKind::Repeat { times: Some(*times) }, body)
            }
            MstItem::Reference(index) => subtree(tree_names.get(*index).map_or("unknown", String::as_str)),
        })
        .collect();
    sequence(children).build()
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::patterns::Occurrence;

    fn pattern(items: &[(u32, bool)], times: u32) -> Pattern {
        Pattern {
            items: items.iter().map(|&(a, repeated)| PatternItem { unit: vec![a], repeated }).collect(),
            occurrences: vec![Occurrence { demo: 0, token: 0, times: vec![times; items.len()] }],
            pair_support: 1,
        }
    }

    #[test]
    fn figure_5_9_sub_pattern_becomes_a_reference() {
        let p = pattern(&[(1, false), (2, false), (3, false), (4, false)], 1);
        let q = pattern(&[(3, false), (4, false)], 1);
        let items = with_references(&[p, q]);
        assert_eq!(items[0], [MstItem::Action(1), MstItem::Action(2), MstItem::Reference(1)]);
        assert_eq!(items[1], [MstItem::Action(3), MstItem::Action(4)]);
        let names: Vec<String> = ["a0", "a1", "a2", "a3", "a4"].iter().map(|s| (*s).to_owned()).collect();
        let tree = build_mst(&items[0], &names, &["p".to_owned(), "q".to_owned()]);
        assert!(tree.structure_problems().is_empty());
        let root = tree.root().unwrap();
        let kinds: Vec<String> = tree.children(root).iter().map(|&c| tree.get(c).unwrap().kind.summary()).collect();
        assert_eq!(kinds, ["a1", "a2", "SubTree q"]);
    }

    #[test]
    fn figure_5_10_repeat_becomes_a_decorator() {
        let q = pattern(&[(5, true)], 3);
        let items = with_references(std::slice::from_ref(&q));
        assert_eq!(items[0], [MstItem::Repeat { unit: vec![5], times: 3 }]);
        let names: Vec<String> = (0..6).map(|i| format!("a{i}")).collect();
        let tree = build_mst(&items[0], &names, &[]);
        let root = tree.root().unwrap();
        let repeat = tree.children(root)[0];
        assert_eq!(tree.get(repeat).unwrap().kind, NodeKind::Repeat { times: Some(3) });
        assert_eq!(tree.get(tree.children(repeat)[0]).unwrap().kind.summary(), "a5");
    }
}
