//! The three ways of writing the desk-lamp task that thesis §6.2.5 compares:
//! - [`dynamic`] (Fig 6.6, the shipped `lamp_dsn.json`): one Dynamic Sequence Node over the
//!   four "bring pᵢ" sequences, ordered at run time;
//! - [`fixed_order`] (Fig 6.3, generated): a memory sequence bringing the parts in one given order — one
//!   of 24 trees;
//! - [`guarded`] (Fig 6.4, generated): a fallback over all 24 orders, each guarded by conditions that it
//!   is the nearest-first order (`(nearer a b)` for each pair, which the lamp cell's
//!   perception keeps), so the tree picks an order from the world state when it starts.
//!
//! Every "bring" is `pick(pᵢ, lᵢ)` then `place(pᵢ, fixture)` with the models of Table 6.1.

use umbra_engine::tree::build::{NodeSpec, action, condition, fallback, sequence};
use umbra_engine::{ActionModel, TreeDocument};

use super::lamp::PARTS;

/// `pick(part, location)` then `place(part, fixture)`, with their models.
fn bring(part: usize) -> NodeSpec {
    let (name, location) = (PARTS[part], format!("l{}", part + 1));
    let pick = ActionModel::parse(
        &["(free)", &format!("(at {name} {location})")],
        &[&format!("(holding {name})")],
        &[&format!("(at {name} {location})"), "(free)"],
    );
    let place =
        ActionModel::parse(&[&format!("(holding {name})")], &["(free)", &format!("(at {name} fixture)")], &[&format!("(holding {name})")]);
    let mut pick_node = action("pick", &[name, &location]).label(format!("pick({name}, {location})"));
    let mut place_node = action("place", &[name, "fixture"]).label(format!("place({name}, fixture)"));
    // The texts above are fixed and parse; a failure would only drop the model.
    pick_node.node.model = pick.ok();
    place_node.node.model = place.ok();
    sequence([pick_node, place_node]).label(format!("bring {name}"))
}

fn document(name: &str, root: NodeSpec, source: &str) -> TreeDocument {
    super::design_document(name, root, source, "lamp")
}

/// Fig 6.6: the DSN tree, the shipped `lamp_dsn.json`.
pub fn dynamic() -> Result<TreeDocument, crate::CellError> {
    crate::cell::load_reference_tree("lamp", include_str!("../../../assets/trees/cells/lamp_dsn.json"))
}

/// Fig 6.3: the parts in `order` (indices into [`PARTS`]).
pub fn fixed_order(order: [usize; 4]) -> TreeDocument {
    let name = order.iter().map(|&part| PARTS[part]).collect::<Vec<_>>().join("-");
    let root = sequence(order.map(bring)).label(format!("assemble lamp {name}"));
    document(&format!("Lamp_{}", name.replace('-', "_")), root, "thesis Fig 6.3: one fixed assembly order")
}

/// Every order of the four parts, lexicographically.
pub fn all_orders() -> Vec<[usize; 4]> {
    let mut orders = Vec::with_capacity(24);
    for a in 0..4 {
        for b in (0..4).filter(|&b| b != a) {
            for c in (0..4).filter(|&c| c != a && c != b) {
                let d = 6 - a - b - c;
                orders.push([a, b, c, d]);
            }
        }
    }
    orders
}

/// Fig 6.4: a fallback over the 24 orders, each behind its nearest-first guard.
pub fn guarded() -> TreeDocument {
    let branches = all_orders().into_iter().map(|order| {
        let mut pairs = Vec::new();
        for i in 0..4 {
            for j in i + 1..4 {
                pairs.push(format!("(nearer {} {})", PARTS[order[i]], PARTS[order[j]]));
            }
        }
        let name = order.iter().map(|&part| PARTS[part]).collect::<Vec<_>>().join("-");
        let guard = condition(&format!("(and {})", pairs.join(" "))).label(format!("{name} nearest first?"));
        sequence(std::iter::once(guard).chain(order.map(bring))).label(format!("assemble {name}"))
    });
    let root = fallback(branches).label("assemble lamp (24 guarded orders)");
    document("LampGuarded", root, "thesis Fig 6.4: every assembly order behind conditions on which parts are nearer")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_designs_have_the_expected_sizes() {
        assert_eq!(all_orders().len(), 24);
        let count = |document: &TreeDocument| document.trees.values().map(umbra_engine::Tree::len).sum::<usize>();
        assert_eq!(count(&dynamic().unwrap_or_default()), 13);
        assert_eq!(count(&fixed_order([3, 2, 1, 0])), 13);
        assert_eq!(count(&guarded()), 1 + 24 * 14);
    }
}
