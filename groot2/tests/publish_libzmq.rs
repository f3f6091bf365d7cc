//! Umbra's Groot2 publisher against ZeroMQ's own implementation (libzmq 4.3 through pyzmq, as
//! Groot2 and BT.CPP link it): a libzmq REQ socket gets the tree, the statuses and the
//! recorded transitions, a libzmq SUB socket subscribes to the breakpoint port, and a request
//! with a wrong header gets BT.CPP's `error` answer.
#![allow(clippy::unwrap_used)]

use std::io::{BufRead as _, BufReader, Write as _};
use std::process::Command;

use umbra_engine::Status;
use umbra_groot2::Publisher;
use umbra_groot2::zmtp::FrameLimits;

const CLIENT: &str = r#"
import json, struct, sys, zmq
port = int(sys.argv[1])
context = zmq.Context()
req = context.socket(zmq.REQ)
req.setsockopt(zmq.RCVTIMEO, 5000)
req.connect(f"tcp://127.0.0.1:{port}")
sub = context.socket(zmq.SUB)
sub.setsockopt(zmq.SUBSCRIBE, b"")
sub.connect(f"tcp://127.0.0.1:{port + 1}")
def ask(kind, *parts):
    req.send_multipart([struct.pack("<BBI", 2, ord(kind), 7)] + list(parts))
    return req.recv_multipart()
out = {}
tree = ask("T")
out["header"] = list(tree[0][:6])
out["tree"] = tree[1].decode()
status = ask("S")[1]
out["status"] = [list(struct.unpack_from("<HB", status, i)) for i in range(0, len(status), 3)]
start = ask("r", b"start")
out["started"] = int(start[1])
sys.stdout.write("recording\n"); sys.stdout.flush()
sys.stdin.readline()
transitions = ask("t")[1]
out["transitions"] = [[struct.unpack_from("<H", transitions, i + 6)[0], transitions[i + 8]] for i in range(0, len(transitions), 9)]
req.send_multipart([b"bad"])
out["error"] = [part.decode() for part in req.recv_multipart()]
print(json.dumps(out))
"#;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_libzmq_client_reads_what_an_umbra_run_publishes() {
    if !Command::new("python3").args(["-c", "import zmq"]).status().is_ok_and(|status| status.success()) {
        assert!(std::env::var_os("CI").is_none(), "CI must have pyzmq (pip install pyzmq==27.3.0)");
        #[allow(clippy::print_stderr)]
        {
            eprintln!("SKIPPED: python3 with pyzmq is not installed");
        }
        return;
    }
    let xml = r#"<root BTCPP_format="4"><BehaviorTree ID="M" _fullpath=""><Sequence name="main" _uid="1"><AlwaysSuccess name="AlwaysSuccess" _uid="2"/></Sequence></BehaviorTree></root>"#;
    let publisher = Publisher::bind("127.0.0.1:0".parse().unwrap(), xml.to_owned(), 2, FrameLimits::default()).await.unwrap();
    publisher.update([Some(Status::Running), None]);
    let port = publisher.address().port().to_string();
    let mut client = Command::new("python3")
        .args(["-c", CLIENT, &port])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = client.stdin.take().unwrap();
    let mut stdout = BufReader::new(client.stdout.take().unwrap());
    let (mut stdout, line) = tokio::task::spawn_blocking(move || {
        let mut line = String::new();
        stdout.read_line(&mut line).unwrap();
        (stdout, line)
    })
    .await
    .unwrap();
    assert_eq!(line.trim(), "recording");
    publisher.update([Some(Status::Success), Some(Status::Success)]);
    publisher.update([Some(Status::Success), None]);
    writeln!(stdin, "go").unwrap();
    stdin.flush().unwrap();
    let (line, status) = tokio::task::spawn_blocking(move || {
        let mut line = String::new();
        stdout.read_line(&mut line).unwrap();
        (line, client.wait().unwrap())
    })
    .await
    .unwrap();
    assert!(status.success());
    let out: serde_json::Value = serde_json::from_str(&line).unwrap_or_else(|error| panic!("{error}: {line}"));
    assert_eq!(out["header"], serde_json::json!([2, u32::from(b'T'), 7, 0, 0, 0]), "the reply repeats the request header");
    assert_eq!(out["tree"], xml);
    assert_eq!(out["status"], serde_json::json!([[1, 1], [2, 0]]));
    assert!(out["started"].as_u64().unwrap() > 1_700_000_000_000_000, "µs since the epoch");
    assert_eq!(out["transitions"], serde_json::json!([[1, 2], [2, 2], [2, 0]]));
    assert_eq!(out["error"], serde_json::json!(["error", "a request header of 3 bytes; expected 6"]));
}
