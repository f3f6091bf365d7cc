//! Attaching to a real BehaviorTree.CPP 4.8.2 process (`behaviortreepy`'s Groot2Publisher and
//! FileLogger2, started from `btcpp_publisher.py`): the tree, every transition and the final
//! statuses Umbra receives are what the process logs itself.
#![allow(clippy::unwrap_used)]

use std::io::{BufRead, BufReader, Write};
use std::net::SocketAddr;
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};
use std::time::Duration;

use umbra_engine::Limits;
use umbra_engine::format::btlog::read_btlog;
use umbra_engine::format::monitored::read_monitored_tree;
use umbra_groot2::protocol::{Hook, HookMode, HookPosition};
use umbra_groot2::{ClientError, ClientOptions, Groot2Client};

struct Process {
    child: Child,
    stdin: ChildStdin,
    stdout: BufReader<ChildStdout>,
}

impl Process {
    fn start(port: u16, log: &std::path::Path) -> Self {
        let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/btcpp_publisher.py");
        let mut child = Command::new("python3")
            .args([script, &port.to_string(), log.to_str().unwrap()])
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .spawn()
            .unwrap();
        let stdin = child.stdin.take().unwrap();
        let stdout = BufReader::new(child.stdout.take().unwrap());
        let mut process = Self { child, stdin, stdout };
        process.expect("ready");
        process
    }

    fn say(&mut self, line: &str) {
        writeln!(self.stdin, "{line}").unwrap();
        self.stdin.flush().unwrap();
    }

    fn expect(&mut self, word: &str) {
        let mut line = String::new();
        // Groot2Publisher prints nothing in 4.8.2, but skip any other output.
        loop {
            line.clear();
            assert!(self.stdout.read_line(&mut line).unwrap() > 0, "the BT.CPP process ended before `{word}`");
            if line.trim() == word {
                return;
            }
        }
    }
}

impl Drop for Process {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn have_behaviortreepy() -> bool {
    if Command::new("python3").args(["-c", "import behaviortreepy"]).status().is_ok_and(|status| status.success()) {
        return true;
    }
    assert!(std::env::var_os("CI").is_none(), "CI must have behaviortreepy (pip install behaviortreepy==0.1.4)");
    #[allow(clippy::print_stderr)]
    {
        eprintln!("SKIPPED: python3 with behaviortreepy is not installed");
    }
    false
}

#[tokio::test]
async fn attaching_receives_the_tree_and_every_transition_the_process_logs() {
    if !have_behaviortreepy() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let log_path = dir.path().join("run.btlog");
    let port = umbra_groot2::free_port_pair().unwrap();
    let mut process = Process::start(port, &log_path);
    let address: SocketAddr = ([127, 0, 0, 1], port).into();
    let mut client = Groot2Client::connect(address, ClientOptions::default()).await.unwrap();

    let xml = client.full_tree().await.unwrap();
    let tree = read_monitored_tree(&xml, &Limits::default()).unwrap();
    let trees: Vec<&str> = tree.document.trees.keys().map(String::as_str).collect();
    assert_eq!(trees, ["Main", "Step::3", "again"]);
    assert_eq!(tree.nodes.len(), 13, "{xml}");
    let before = client.statuses().await.unwrap();
    assert_eq!(before.len(), 13);
    assert!(before.iter().all(|(_, published)| published.status.is_none()), "nothing ran yet: {before:?}");

    client.start_recording().await.unwrap();
    process.say("tick 40 5");
    let mut received = Vec::new();
    let ticked = tokio::task::spawn_blocking(move || {
        process.expect("ticked");
        process
    });
    while !ticked.is_finished() {
        received.extend(client.transitions().await.unwrap());
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    let mut process = ticked.await.unwrap();
    received.extend(client.transitions().await.unwrap());

    let log = read_btlog(&std::fs::read(&log_path).unwrap(), &Limits::default()).unwrap();
    assert_eq!(log.tree.xml, xml, "the log and the monitor get the same tree");
    let steps = |transitions: &[umbra_engine::format::btlog::Transition]| -> Vec<(u16, Option<umbra_engine::Status>)> {
        transitions.iter().map(|transition| (transition.uid, transition.status)).collect()
    };
    assert!(log.transitions.len() > 100, "{} transitions", log.transitions.len());
    assert_eq!(steps(&received), steps(&log.transitions), "the same transitions, in the same order");
    // Both stamp a transition with the same callback time: the offsets differ by a constant.
    let shift = i128::from(log.transitions[0].offset_usec) - i128::from(received[0].offset_usec);
    for (logged, live) in log.transitions.iter().zip(&received) {
        assert!((i128::from(logged.offset_usec) - i128::from(live.offset_usec) - shift).abs() <= 1, "{logged:?} vs {live:?}");
    }

    // The final statuses are the last logged transition of each node.
    let now = client.statuses().await.unwrap();
    for (uid, published) in &now {
        let last = log.transitions.iter().rev().find(|transition| transition.uid == *uid).map(|transition| transition.status);
        match last {
            Some(Some(status)) => assert_eq!(published.status, Some(status), "node {uid}"),
            Some(None) => assert!(published.status.is_none() && published.before_idle.is_some(), "node {uid}: {published:?}"),
            None => assert_eq!(published.status, None, "node {uid} never ran"),
        }
    }

    // Blackboards by instance: the main tree's ID and a SubTree's path.
    let blackboards = client.blackboards(&["Main", "again", "nobody"]).await.unwrap();
    let script = tree.nodes.iter().find(|(_, node)| node.kind == "Script").map(|(uid, _)| *uid).unwrap();
    let cycles = log.transitions.iter().filter(|t| t.uid == script && t.status == Some(umbra_engine::Status::Success)).count();
    assert!(cycles >= 2);
    assert_eq!(blackboards["Main"]["count"], serde_json::json!(cycles), "{blackboards:?}");
    assert_eq!(blackboards["Main"]["label"], serde_json::json!("cycle"));
    assert!(blackboards.contains_key("again") && !blackboards.contains_key("nobody"), "{blackboards:?}");

    // Status injection: `give_up` returns SUCCESS instead of running, so the tree succeeds.
    let give_up = tree.nodes.iter().find(|(_, node)| node.name.as_deref() == Some("give_up")).map(|(uid, _)| *uid).unwrap();
    let hook = Hook {
        uid: give_up,
        position: HookPosition::Pre,
        mode: HookMode::Replace,
        once: false,
        enabled: true,
        desired_status: umbra_engine::Status::Success,
    };
    client.insert_hook(&hook).await.unwrap();
    assert_eq!(client.hooks().await.unwrap(), [hook]);
    client.transitions().await.unwrap();
    process.say("tick 24 5");
    process.expect("ticked");
    let injected = client.transitions().await.unwrap();
    let root = tree.nodes.iter().find(|(_, node)| node.name.as_deref() == Some("main")).map(|(uid, _)| *uid).unwrap();
    assert!(
        injected.iter().any(|transition| transition.uid == root && transition.status == Some(umbra_engine::Status::Success)),
        "{injected:?}"
    );
    client.remove_all_hooks().await.unwrap();
    assert!(client.hooks().await.unwrap().is_empty());

    let refused = client.remove_hook(9999).await.unwrap_err();
    assert!(matches!(refused, ClientError::Refused { .. }), "{refused}");
    assert!(refused.to_string().contains("Node ID not found"), "{refused}");

    // When the process goes away, requests fail within their timeout and say so.
    process.say("quit");
    drop(process);
    let options = ClientOptions { request_timeout: Duration::from_millis(300), ..ClientOptions::default() };
    let mut late = Groot2Client::connect(address, options).await;
    if let Ok(client) = &mut late {
        late = client.statuses().await.map(|_| unreachable!("the process has quit"));
    }
    let error = late.unwrap_err().to_string();
    assert!(error.contains("127.0.0.1"), "{error}");
}
