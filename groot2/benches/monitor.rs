//! Monitoring a 1,000-node BehaviorTree.CPP 4.8.2 tree published at 100 Hz (a bounded load
//! generator on loopback; run with `scripts/bench-groot2.sh`):
//!
//! - **attach latency**: connect, download the tree, read it into a document with every uid
//!   matched to its node, and fetch every node's status — 20 times;
//! - **update rate**: while the process ticks the tree 100 times a second for 5 s, the client polls the
//!   transitions as `umbra serve` does — every 10 ms while little happens, down to every 1 ms
//!   ([`PollPacer`]) — and every node's status ten times a second;
//!   received against what the process logged itself (its FileLogger2 `.btlog`, the baseline
//!   of the same run). BT.CPP keeps at most 1,000 transitions between two polls, so a tree that
//!   makes more between two polls loses some: the status snapshots still show every node's
//!   current status.
//!
//! Two trees: `dense`, in which every node changes status on every tick (about 2,200
//! transitions a tick, the worst case), and `sparse`, in which a tick reaches one group of 9
//! nodes whose Sleep runs (a task that waits on its actions, the common case).
#![allow(missing_docs, clippy::unwrap_used, clippy::print_stdout, clippy::cast_precision_loss)]

use std::io::{BufRead as _, BufReader, Write as _};
use std::net::SocketAddr;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use umbra_engine::Limits;
use umbra_engine::format::btlog::read_btlog;
use umbra_engine::format::monitored::read_monitored_tree;
use umbra_groot2::{ClientOptions, Groot2Client, PollPacer, TRANSITION_BUFFER};

const NODES: usize = 1_000;
const HZ: u32 = 100;
const SECONDS: u32 = 5;

fn percentile(sorted: &[f64], fraction: f64) -> f64 {
    let index = ((sorted.len() - 1) as f64 * fraction).round();
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    sorted[index as usize]
}

fn describe(name: &str, mut samples: Vec<f64>) {
    samples.sort_by(f64::total_cmp);
    println!(
        "{name}: median {:.2} ms, p95 {:.2} ms, min {:.2} ms, max {:.2} ms ({} samples)",
        percentile(&samples, 0.5),
        percentile(&samples, 0.95),
        samples[0],
        samples[samples.len() - 1],
        samples.len()
    );
}

#[tokio::main(flavor = "current_thread")]
async fn main() {
    for shape in ["dense", "sparse"] {
        println!("== {shape} tree");
        workload(shape).await;
    }
}

async fn workload(shape: &str) {
    let dir = tempfile::tempdir().unwrap();
    let log_path = dir.path().join("bench.btlog");
    let port = umbra_groot2::free_port_pair().unwrap();
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/btcpp_publisher.py");
    let mut process = Command::new("python3")
        .args([script, &port.to_string(), log_path.to_str().unwrap(), &NODES.to_string(), shape])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .expect("python3 with behaviortreepy (scripts/bench-groot2.sh installs it)");
    let mut stdin = process.stdin.take().unwrap();
    let mut stdout = BufReader::new(process.stdout.take().unwrap());
    let mut line = String::new();
    stdout.read_line(&mut line).unwrap();
    assert_eq!(line.trim(), "ready");
    let address: SocketAddr = ([127, 0, 0, 1], port).into();

    let mut attach_msec = Vec::new();
    let mut xml_bytes = 0;
    for _ in 0..20 {
        let started = Instant::now();
        let mut client = Groot2Client::connect(address, ClientOptions::default()).await.unwrap();
        let xml = client.full_tree().await.unwrap();
        let tree = read_monitored_tree(&xml, &Limits::default()).unwrap();
        let statuses = client.statuses().await.unwrap();
        attach_msec.push(started.elapsed().as_secs_f64() * 1000.0);
        assert_eq!((tree.nodes.len(), statuses.len()), (NODES, NODES));
        xml_bytes = xml.len();
    }
    println!("tree: {NODES} nodes, {xml_bytes} bytes of XML");
    describe("attach (connect, tree, read, statuses)", attach_msec);

    let mut client = Groot2Client::connect(address, ClientOptions::default()).await.unwrap();
    client.start_recording().await.unwrap();
    client.transitions().await.unwrap();
    let ticks = HZ * SECONDS;
    writeln!(stdin, "tick {ticks} {}", 1000 / HZ).unwrap();
    stdin.flush().unwrap();
    let ticking = std::thread::spawn(move || {
        let mut line = String::new();
        while line.trim() != "ticked" {
            line.clear();
            assert!(stdout.read_line(&mut line).unwrap() > 0);
        }
    });
    let started = Instant::now();
    let (mut received, mut polls, mut full_polls) = (0_usize, 0_usize, 0_usize);
    let (mut transitions_msec, mut status_msec) = (Vec::new(), Vec::new());
    let mut pacer = PollPacer::new(Duration::from_millis(10));
    let mut statuses_due = Instant::now();
    while !ticking.is_finished() {
        let asked = Instant::now();
        let batch = client.transitions().await.unwrap();
        transitions_msec.push(asked.elapsed().as_secs_f64() * 1000.0);
        full_polls += usize::from(batch.len() >= TRANSITION_BUFFER);
        received += batch.len();
        polls += 1;
        let wait = pacer.next(batch.len());
        // Every node's status ten times a second, as `umbra serve` asks.
        if Instant::now() >= statuses_due {
            statuses_due += Duration::from_millis(100);
            let asked = Instant::now();
            assert_eq!(client.statuses().await.unwrap().len(), NODES);
            status_msec.push(asked.elapsed().as_secs_f64() * 1000.0);
        }
        tokio::time::sleep(wait).await;
    }
    let elapsed = started.elapsed().as_secs_f64();
    received += client.transitions().await.unwrap().len();
    writeln!(stdin, "quit").unwrap();
    drop(stdin);
    process.wait().unwrap();
    let log = read_btlog(&std::fs::read(&log_path).unwrap(), &Limits::default()).unwrap();
    let logged = log.transitions.len();
    println!(
        "{ticks} ticks at {HZ} Hz in {elapsed:.2} s: the process logged {logged} transitions ({:.0}/s); the client received {received} ({:.0}/s, {:.1} % of them)",
        logged as f64 / elapsed,
        received as f64 / elapsed,
        100.0 * received as f64 / logged as f64
    );
    println!(
        "{polls} polls ({:.0}/s, paced between 10 ms and 1 ms by what they return), {full_polls} of them at BT.CPP's 1,000-transition buffer limit; {} snapshots of all {NODES} statuses",
        polls as f64 / elapsed,
        status_msec.len()
    );
    describe("transitions request", transitions_msec);
    describe("status request (1,000 nodes)", status_msec);
}
