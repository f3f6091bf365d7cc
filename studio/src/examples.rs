//! Embedded defaults: the example trees, knowledge bases and scripts of `assets/`, compiled into
//! the binary so the web build opens with a tree to look at and a scenario to run; plus large
//! generated trees for trying (and benchmarking) the canvas at scale.

use umbra_engine::format::json::from_json;
use umbra_engine::tree::build::{NodeSpec, action, condition, fallback, inverter, reactive_sequence, sequence};
use umbra_engine::{Tree, TreeDocument};

use crate::run::Scenario;

/// An embedded example file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Embedded {
    /// What the menu shows.
    pub title: &'static str,
    /// The file name (as under `assets/`).
    pub file_name: &'static str,
    /// The contents.
    pub text: &'static str,
}

/// The example trees.
pub const TREES: &[Embedded] = &[
    Embedded {
        title: "Pick and place, reacting to missing cubes (thesis Fig 2.5)",
        file_name: "pick_and_place_reactive.json",
        text: include_str!("../../assets/trees/pick_and_place_reactive.json"),
    },
    Embedded {
        title: "Pick and place (thesis Fig 2.4)",
        file_name: "pick_and_place_simple.json",
        text: include_str!("../../assets/trees/pick_and_place_simple.json"),
    },
    Embedded {
        title: "Pick and place, BehaviorTree.CPP XML",
        file_name: "pick_and_place_reactive.xml",
        text: include_str!("../../assets/trees/pick_and_place_reactive.xml"),
    },
    Embedded {
        title: "Screwing: a lamp tree and a gearbox tree on one robot, dispatched (thesis Fig 6.10a; run in the screwing cell)",
        file_name: "screwing_dispatched.json",
        text: include_str!("../../assets/trees/cells/screwing_dispatched.json"),
    },
];

/// The example knowledge bases.
pub const KNOWLEDGE_BASES: &[Embedded] = &[
    Embedded {
        title: "Conveyor: the green cube arrives late",
        file_name: "conveyor_missing_green.json",
        text: include_str!("../../assets/kb/conveyor_missing_green.json"),
    },
    Embedded {
        title: "Conveyor: all cubes present",
        file_name: "conveyor_all_cubes.json",
        text: include_str!("../../assets/kb/conveyor_all_cubes.json"),
    },
];

/// The example leaf scripts.
pub const SCRIPTS: &[Embedded] = &[Embedded {
    title: "Conveyor: pick and place take two ticks; green arrives at tick 12",
    file_name: "conveyor.json",
    text: include_str!("../../assets/scripts/conveyor.json"),
}];

/// The document the studio opens with: the Fig 2.5 pick-and-place tree.
pub fn default_document() -> TreeDocument {
    // The embedded asset is tested to parse (see the tests below); fall back to an empty tree
    // rather than panic if a broken asset was ever embedded.
    from_json(TREES[0].text).unwrap_or_else(|_| TreeDocument::single("MainTree", Tree::new()))
}

/// The scenario the studio runs by default: the conveyor whose green cube arrives late.
pub fn default_scenario() -> Scenario {
    scenario(&KNOWLEDGE_BASES[0], &SCRIPTS[0])
}

/// A scenario from an embedded KB and script.
pub fn scenario(kb: &Embedded, script: &Embedded) -> Scenario {
    Scenario {
        kb_name: kb.file_name.to_owned(),
        kb_text: kb.text.to_owned(),
        script_name: script.file_name.to_owned(),
        script_text: script.text.to_owned(),
    }
}

/// A generated tree of about `target_nodes` nodes that looks like a real task tree: stations
/// (a reactive sequence guarding a fallback of pick-and-place variants, 11 nodes each) grouped
/// eight at a time into cells, cells into lines, and so on up to the root.
pub fn generated_document(target_nodes: usize) -> TreeDocument {
    const GROUP: usize = 8;
    let stations = (target_nodes / 11).max(1);
    let station = |index: usize| -> NodeSpec {
        let part = format!("part{index}");
        reactive_sequence([
            condition(&format!("(ready station{index})")),
            fallback([
                sequence([inverter(condition(&format!("(has {part})"))), action("wait", &[&part])]),
                sequence([action("pick", &[&part]), action("inspect", &[&part]), action("place", &[&part])]),
            ]),
        ])
        .label(format!("station {index}"))
    };
    let mut level: Vec<NodeSpec> = (0..stations).map(station).collect();
    let names = ["cell", "line", "area", "site"];
    let mut depth = 0;
    while level.len() > GROUP {
        let name = names.get(depth).copied().unwrap_or("group");
        let mut groups = Vec::new();
        let mut rest = level.into_iter().peekable();
        while rest.peek().is_some() {
            let members: Vec<NodeSpec> = rest.by_ref().take(GROUP).collect();
            groups.push(sequence(members).label(format!("{name} {}", groups.len() + 1)));
        }
        level = groups;
        depth += 1;
    }
    let tree = sequence(level).label(format!("work site ({stations} stations)")).build();
    TreeDocument::single("WorkSite", tree)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn embedded_trees_parse() {
        for example in TREES
            .iter()
            .filter(|example| std::path::Path::new(example.file_name).extension().is_some_and(|ext| ext.eq_ignore_ascii_case("json")))
        {
            from_json(example.text).unwrap();
        }
        assert_eq!(default_document().main_tree_name(), Some("PickAndPlace"));
    }

    #[test]
    fn generated_tree_has_about_the_requested_size() {
        for target in [1_000, 10_000] {
            let count = generated_document(target).node_count();
            assert!(count.abs_diff(target) < target / 20, "{count} nodes for {target}");
        }
    }
}
