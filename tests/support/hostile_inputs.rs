#![allow(dead_code)] // each test crate that includes this uses some of the inputs
//! Inputs built to exceed a resource budget (included by path from the engine's and the
//! end-to-end limit tests, so both check the same inputs).

use std::collections::BTreeMap;
use std::fmt::Write as _;

use umbra_engine::tree::{Position, SequenceMode};
use umbra_engine::{NodeKind, Tree, TreeDocument};

/// `depth` inverters chained, ending in a condition (built without recursion).
pub fn inverter_chain(depth: usize) -> TreeDocument {
    let (mut tree, mut parent) = Tree::with_root(NodeKind::Inverter);
    for _ in 1..depth.saturating_sub(1) {
        parent = tree.insert_kind(Position::append(parent), NodeKind::Inverter).unwrap();
    }
    tree.insert_kind(Position::append(parent), NodeKind::Condition { formula: "(free)".to_owned() }).unwrap();
    TreeDocument::single("Chain", tree)
}

/// `levels` trees `Level0…`, each a sequence of two SubTree references to the next: 2^levels
/// instances once inlined.
pub fn doubling_subtrees(levels: usize) -> TreeDocument {
    let mut document = TreeDocument::default();
    for level in 0..levels {
        let (mut tree, root) = Tree::with_root(NodeKind::Sequence { mode: SequenceMode::Memory });
        for _ in 0..2 {
            let kind = if level + 1 < levels {
                NodeKind::SubTree { tree: format!("Level{}", level + 1), ports: BTreeMap::new() }
            } else {
                NodeKind::Condition { formula: "(free)".to_owned() }
            };
            tree.insert_kind(Position::append(root), kind).unwrap();
        }
        document.trees.insert(format!("Level{level}"), tree);
    }
    document.main_tree = Some("Level0".to_owned());
    document
}

/// The same as BT.CPP XML, written by hand (Umbra's writer refuses to write it): the SubTree
/// form of "billion laughs", a few kilobytes for 40 levels.
pub fn doubling_subtrees_xml(levels: usize) -> String {
    let mut xml = String::from("<root BTCPP_format=\"4\" main_tree_to_execute=\"Level0\">\n");
    for level in 0..levels {
        let child = if level + 1 < levels { format!("<SubTree ID=\"Level{}\"/>", level + 1) } else { "<AlwaysSuccess/>".to_owned() };
        let _ = writeln!(xml, "<BehaviorTree ID=\"Level{level}\"><Sequence>{child}{child}</Sequence></BehaviorTree>");
    }
    xml.push_str("</root>\n");
    xml
}
