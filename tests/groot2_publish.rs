//! `umbra tree run --publish`: an Umbra run watched with BehaviorTree.CPP's Groot2 protocol.
//! The tree it publishes numbers and places every node as BT.CPP 4.8.2 itself does for the same
//! file (checked against the tree behaviortreepy logs), and a client sees the run's transitions
//! and its final statuses.

#![allow(clippy::unwrap_used)]

use std::io::{BufRead as _, BufReader};
use std::process::{Command, Stdio};
use std::time::Duration;

use umbra_engine::format::btlog::read_btlog;
use umbra_engine::format::monitored::{MonitoredTree, read_monitored_tree};
use umbra_engine::{Limits, Status};
use umbra_groot2::{ClientOptions, Groot2Client};
use umbra_tests::umbra_binary;

/// Ticks of the published run (10 ms each, so the client attaches during it).
const TICKS: u64 = 200;

const TREE: &str = r#"<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main"><Sequence name="main"><Script code="x:=1"/><SubTree ID="Step"/><SubTree ID="Step" name="again"/><AlwaysFailure/></Sequence></BehaviorTree>
  <BehaviorTree ID="Step"><Sequence><AlwaysSuccess name="step"/><Sleep msec="20"/></Sequence></BehaviorTree>
</root>"#;

/// uid → (node kind, name, tree instance) of a monitored tree.
fn shape(tree: &MonitoredTree) -> Vec<(u16, String, Option<String>, String)> {
    tree.nodes.iter().map(|(uid, node)| (*uid, node.kind.clone(), node.name.clone(), node.tree_path.clone())).collect()
}

/// The tree BT.CPP 4.8.2 logs for `TREE` (its FileLogger2 embeds what its publisher sends).
fn btcpp_tree(dir: &std::path::Path) -> Option<MonitoredTree> {
    if !umbra_tests::have_behaviortreepy("the comparison with BT.CPP") {
        return None;
    }
    let log = dir.join("btcpp.btlog");
    let script = "import sys, behaviortreepy as bt\nfactory = bt.BehaviorTreeFactory()\nfactory.register_behavior_tree_from_text(sys.argv[1])\ntree = factory.create_tree('Main')\nlogger = bt.FileLogger(tree, sys.argv[2])\ndel logger\n";
    assert!(Command::new("python3").args(["-c", script, TREE, log.to_str().unwrap()]).status().unwrap().success());
    Some(read_btlog(&std::fs::read(&log).unwrap(), &Limits::default()).unwrap().tree)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_published_umbra_run_is_watched_as_a_btcpp_one() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("steps.xml");
    std::fs::write(&file, TREE).unwrap();
    let mut run = Command::new(umbra_binary())
        .args(["tree", "run", file.to_str().unwrap(), "--ticks", &TICKS.to_string(), "--tick-msec", "10", "--format", "json"])
        .args(["--publish", "127.0.0.1:0", "--linger-secs", "1"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stderr = BufReader::new(run.stderr.take().unwrap());
    let mut line = String::new();
    stderr.read_line(&mut line).unwrap();
    let address = line.split(" on ").nth(1).and_then(|rest| rest.split(' ').next()).unwrap_or_else(|| panic!("{line}"));
    // The run's JSON lines, as they come.
    let (lines, ticked) = std::sync::mpsc::channel::<serde_json::Value>();
    let stdout = BufReader::new(run.stdout.take().unwrap());
    std::thread::spawn(move || {
        for line in stdout.lines() {
            let _ = lines.send(serde_json::from_str(&line.unwrap()).unwrap());
        }
    });
    let mut client = Groot2Client::connect(address.parse().unwrap(), ClientOptions::default()).await.unwrap();
    client.start_recording().await.unwrap();
    let tree = read_monitored_tree(&client.full_tree().await.unwrap(), &Limits::default()).unwrap();
    assert_eq!(tree.document.trees.keys().map(String::as_str).collect::<Vec<_>>(), ["Main", "Step::3", "again"]);

    let mut transitions = Vec::new();
    for _ in 0..40 {
        transitions.extend(client.transitions().await.unwrap());
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    assert!(!transitions.is_empty() && transitions.iter().all(|transition| tree.nodes.contains_key(&transition.uid)));
    let sleeps: Vec<u16> = tree.nodes.iter().filter(|(_, node)| node.kind == "Sleep").map(|(uid, _)| *uid).collect();
    assert!(transitions.iter().any(|t| sleeps.contains(&t.uid) && t.status == Some(Status::Running)), "the Sleeps run: {transitions:?}");
    if let Some(btcpp) = btcpp_tree(dir.path()) {
        assert_eq!(shape(&tree), shape(&btcpp), "every uid is the node BT.CPP numbers and names so, in the same instance");
    }

    // After the last tick (the run lingers), the statuses are the last tick's.
    let last = tokio::task::spawn_blocking(move || {
        loop {
            let line = ticked.recv_timeout(Duration::from_mins(1)).unwrap();
            if line["tick"] == TICKS {
                return line;
            }
        }
    })
    .await
    .unwrap();
    let statuses = client.statuses().await.unwrap();
    assert!(tokio::task::spawn_blocking(move || run.wait().unwrap()).await.unwrap().success());
    let root = statuses.iter().find(|(uid, _)| *uid == 1).unwrap().1;
    assert_eq!(
        umbra_groot2::protocol::status_name(root.status),
        last["status"].as_str().unwrap().to_ascii_uppercase(),
        "the root as the last tick left it"
    );
}
