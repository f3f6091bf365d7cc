//! In the browser the studio checks a document in slices, a few milliseconds per frame
//! (`Diagnostics::check_in_slices`): driven here by a clock that advances a millisecond each
//! time it is read, the check spreads over many calls, the report that arrives is the one the
//! check in one go gives, and an edit during the check is checked right after it.

#![allow(clippy::unwrap_used)]

use std::cell::Cell;
use std::rc::Rc;

use umbra_engine::analysis::{CheckWorld, Code};
use umbra_engine::tree::Position;
use umbra_engine::{Limits, NodeKind, TreeDocument};
use umbra_studio::diagnostics::{Diagnostic, Diagnostics};
use umbra_studio::examples::generated_document;

const BUDGET_SECS: f64 = 0.004;

fn world() -> CheckWorld {
    CheckWorld::new(Limits::default())
}

fn with_contradiction(mut document: TreeDocument, station: usize) -> TreeDocument {
    let tree = document.trees.values_mut().next().unwrap();
    let root = tree.root().unwrap();
    let formula = format!("(and (ready station{station}) (not (ready station{station})))");
    tree.insert_kind(Position::append(root), NodeKind::Condition { formula }).unwrap();
    document
}

fn in_one_go(document: &TreeDocument) -> Vec<Diagnostic> {
    let mut diagnostics = Diagnostics::default();
    diagnostics.check(document, &[], 1, 1, world);
    diagnostics.all().to_vec()
}

#[test]
fn a_check_in_slices_spreads_over_frames_and_reports_what_the_check_in_one_go_reports() {
    let now = Cell::new(0.0);
    let clock = || {
        now.set(now.get() + 0.001);
        now.get()
    };
    let first = with_contradiction(generated_document(2_000), 3);
    let mut diagnostics = Diagnostics::default();
    let mut calls = 1;
    assert!(
        diagnostics.check_in_slices(&Rc::new(first.clone()), &[], 1, 7, world, clock, BUDGET_SECS),
        "one slice does not check 2,000 nodes"
    );
    assert!(diagnostics.is_checking() && diagnostics.is_slicing());
    // An edit while the check runs: the running check (of revision 1) goes on to its end.
    let second = with_contradiction(first.clone(), 5);
    let shared_second = Rc::new(second.clone());
    while diagnostics.check_in_slices(&shared_second, &[], 2, 7, world, clock, BUDGET_SECS) {
        calls += 1;
        if diagnostics.checked_revision() == Some(1) {
            break;
        }
    }
    assert_eq!(diagnostics.checked_revision(), Some(1), "the first check finished first");
    assert_eq!(diagnostics.all(), in_one_go(&first).as_slice());
    let stats = diagnostics.last_sliced.unwrap();
    assert!(stats.frames > 10 && stats.steps > u64::from(stats.frames), "{stats:?}");
    assert!(stats.longest_slice_secs <= BUDGET_SECS + 0.002, "{stats:?}");
    assert!(!diagnostics.is_current(2, 7) && !diagnostics.is_slicing());
    // Then the edited revision.
    while diagnostics.check_in_slices(&shared_second, &[], 2, 7, world, clock, BUDGET_SECS) {
        calls += 1;
    }
    assert!(diagnostics.is_current(2, 7) && !diagnostics.is_checking());
    let expected = in_one_go(&second);
    assert_eq!(diagnostics.all(), expected.as_slice());
    // The second contradiction follows the first, so it is reported as never ticked.
    assert!(expected.iter().any(|d| d.code == Code::UnsatisfiableGuard && d.message.contains("station5")), "{expected:?}");
    assert!(calls > 20, "{calls} calls");
    // Nothing more to do for a current report.
    assert!(!diagnostics.check_in_slices(&shared_second, &[], 2, 7, world, clock, BUDGET_SECS));
}
