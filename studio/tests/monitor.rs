//! BehaviorTree.CPP run logs in the studio: a `.btlog` written by BT.CPP 4.8.2 itself
//! (`behaviortreepy`'s FileLogger, BT.CPP's FileLogger2) opens as its tree, one tree per tree
//! instance, with its transitions on the Run tab's timeline; scrubbing shows every node's
//! status at that moment and which nodes were running.

#![allow(clippy::unwrap_used)]

mod common;

use egui_kittest::kittest::Queryable as _;
use umbra_engine::Status;
use umbra_engine::format::btlog::MAGIC;
use umbra_studio::StudioApp;
use umbra_studio::actions::Action;
use umbra_studio::app::BottomTab;

/// The tree of `btcpp_log`'s run as BT.CPP 4.8.2 logs it (built-in models left out).
const LOGGED_XML: &str = r#"<root BTCPP_format="4">
    <BehaviorTree ID="Main" _fullpath="">
        <Sequence name="main" _uid="1">
            <Script name="Script" _uid="2" code="x:=1"/>
            <SubTree ID="Step" _fullpath="Step::3" _uid="3"/>
            <SubTree ID="Step" _fullpath="again" _uid="7"/>
            <AlwaysFailure name="AlwaysFailure" _uid="11"/>
        </Sequence>
    </BehaviorTree>
    <BehaviorTree ID="Step" _fullpath="Step::3">
        <Sequence name="Sequence" _uid="4">
            <AlwaysSuccess name="step" _uid="5"/>
            <Sleep name="Sleep" _uid="6" msec="50"/>
        </Sequence>
    </BehaviorTree>
    <BehaviorTree ID="Step" _fullpath="again">
        <Sequence name="Sequence" _uid="8">
            <AlwaysSuccess name="step" _uid="9"/>
            <Sleep name="Sleep" _uid="10" msec="50"/>
        </Sequence>
    </BehaviorTree>
</root>"#;

/// A `.btlog` of `xml` with `transitions` (µs, uid, status byte), as FileLogger2 writes it.
fn btlog(xml: &str, transitions: &[(u64, u16, u8)]) -> Vec<u8> {
    let mut bytes = MAGIC.to_vec();
    bytes.push(1);
    bytes.extend_from_slice(&i32::try_from(xml.len()).unwrap().to_le_bytes());
    bytes.extend_from_slice(xml.as_bytes());
    bytes.extend_from_slice(&1_766_500_000_000_000_i64.to_le_bytes());
    for &(offset, uid, status) in transitions {
        bytes.extend_from_slice(&offset.to_le_bytes()[..6]);
        bytes.extend_from_slice(&uid.to_le_bytes());
        bytes.push(status);
    }
    bytes
}

/// The log BT.CPP writes for this tree ticked every 10 ms, as BT.CPP 4.8.2 ordered it: the
/// first instance's Sleep running.
const FIRST_TICKS: &[(u64, u16, u8)] = &[(12, 1, 1), (15, 2, 2), (18, 3, 1), (20, 4, 1), (22, 5, 2), (25, 6, 1), (10_040, 6, 1)];

fn open(harness: &mut egui_kittest::Harness<'static, StudioApp>, name: &str, bytes: Vec<u8>) {
    let ctx = harness.ctx.clone();
    harness.state_mut().perform(Action::OpenBytes { name: name.to_owned(), bytes }, &ctx);
    common::settle(harness);
}

#[test]
fn a_replayed_run_shows_each_moment_and_the_running_nodes() {
    let mut harness = common::harness(StudioApp::new());
    open(&mut harness, "run.btlog", btlog(LOGGED_XML, FIRST_TICKS));
    let app = harness.state();
    let monitor = app.monitor.as_ref().expect("the log is replayed");
    assert_eq!(app.view.bottom_tab, BottomTab::Run);
    let trees: Vec<&str> = app.editor.document().trees.keys().map(String::as_str).collect();
    assert_eq!(trees, ["Main", "Step::3", "again"]);
    assert_eq!(app.editor.current_tree_name(), "Main");
    assert_eq!(monitor.len(), 7);
    assert!(!app.editor.is_dirty() && app.editor.file_name.is_none(), "saving asks for a name: the log is not overwritten");
    assert!(harness.query_by_label_contains("Running at this moment (4)").is_some());

    // Scrub back to before the SubTree started: only the Script has finished.
    let ctx = harness.ctx.clone();
    harness.state_mut().perform(Action::ShowTransition(Some(2)), &ctx);
    common::settle(&mut harness);
    let app = harness.state();
    let statuses = app.monitor.as_ref().unwrap().shown_statuses("Main");
    let status_of = |label: &str| {
        let tree = app.editor.document().tree("Main").unwrap();
        let id = tree.iter().find(|(_, node)| node.label.as_deref() == Some(label)).map(|(id, _)| id).unwrap();
        statuses.get(&id).map(|shown| shown.status)
    };
    assert_eq!(status_of("main"), Some(Status::Running));
    assert_eq!(status_of("Script"), Some(Status::Success));
    assert_eq!(status_of("AlwaysFailure"), None);
    assert!(harness.query_by_label_contains("Running at this moment (1)").is_some());

    // A running node in a SubTree instance: the button opens that instance's tree.
    harness.state_mut().perform(Action::ShowTransition(None), &ctx);
    common::settle(&mut harness);
    harness.get_by_label("#6 Sleep in Step::3").click();
    common::settle(&mut harness);
    assert_eq!(harness.state().editor.current_tree_name(), "Step::3");
    harness.remove_cursor();
    common::settle(&mut harness);
    common::snapshot(&mut harness, "monitor_btlog");

    harness.state_mut().perform(Action::CloseMonitor, &ctx);
    common::settle(&mut harness);
    assert!(harness.state().monitor.is_none() && harness.state().editor.document().trees.len() == 3, "the tree stays");
}

#[test]
fn a_broken_log_is_refused_and_the_document_stays() {
    let mut harness = common::harness(StudioApp::new());
    let before = harness.state().editor.document().clone();
    let mut cut = btlog(LOGGED_XML, &[]);
    cut.truncate(40);
    open(&mut harness, "cut.btlog", cut);
    let app = harness.state();
    assert!(app.monitor.is_none());
    assert_eq!(*app.editor.document(), before);
    let last = &app.log.last().unwrap().text;
    assert!(last.starts_with("Could not open cut.btlog: byte 23: expected "), "{last}");

    open(&mut harness, "binary.xml", vec![0xff, 0xfe, 0x00]);
    let last = &harness.state().log.last().unwrap().text;
    assert!(last.contains("byte 0 is not UTF-8 text"), "{last}");
}

/// A log written by BT.CPP itself in this test run.
#[test]
fn a_log_written_by_btcpp_replays_every_transition() {
    if std::process::Command::new("python3").args(["-c", "import behaviortreepy"]).status().map_or(true, |status| !status.success()) {
        assert!(std::env::var_os("CI").is_none(), "CI must have behaviortreepy (pip install behaviortreepy==0.1.4)");
        #[allow(clippy::print_stderr)]
        {
            eprintln!("SKIPPED: python3 with behaviortreepy is not installed");
        }
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.btlog");
    let script = r#"
import sys, time, behaviortreepy as bt
factory = bt.BehaviorTreeFactory()
factory.register_behavior_tree_from_text('''<root BTCPP_format="4">
  <BehaviorTree ID="Main"><Sequence name="main"><Script code="x:=1"/><SubTree ID="Step"/><SubTree ID="Step" name="again"/><AlwaysFailure/></Sequence></BehaviorTree>
  <BehaviorTree ID="Step"><Sequence><AlwaysSuccess name="step"/><Sleep msec="20"/></Sequence></BehaviorTree></root>''')
tree = factory.create_tree("Main")
logger = bt.FileLogger(tree, sys.argv[1])
for _ in range(30):
    tree.tick_once()
    time.sleep(0.005)
time.sleep(0.1)  # FileLogger2 drops what its writer thread (every 10 ms) has not written when destroyed
del logger
"#;
    assert!(std::process::Command::new("python3").args(["-c", script, path.to_str().unwrap()]).status().unwrap().success());
    let bytes = std::fs::read(&path).unwrap();
    let log = umbra_engine::format::btlog::read_btlog(&bytes, &umbra_engine::Limits::default()).unwrap();
    let mut harness = common::harness(StudioApp::new());
    open(&mut harness, path.to_str().unwrap(), bytes);
    let app = harness.state();
    let monitor = app.monitor.as_ref().unwrap();
    assert_eq!(monitor.len(), log.transitions.len());
    assert_eq!(monitor.unknown_transitions, 0);
    // Every moment: a node's shown status is its last logged one.
    for count in (0..=monitor.len()).step_by(7) {
        let moments = monitor.moments_at(count);
        for (index, (uid, _)) in log.tree.nodes.iter().enumerate() {
            let logged_now = log.transitions[..count].iter().rev().find(|t| t.uid == *uid).map(|t| t.status);
            assert_eq!(moments[index].now, logged_now.flatten(), "node {uid} after {count}");
        }
    }
    let sleeps = log.tree.nodes.values().filter(|node| node.kind == "Sleep").count();
    assert_eq!(sleeps, 2, "each instance's Sleep is a node of its own tree");
}
