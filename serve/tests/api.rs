//! `umbra serve` over HTTP, in process: the session handed only to this machine, runs refused
//! with clear errors (malformed tree, unknown cell, too many ticks, a tree that does not
//! compile, no token, too many at once), a run stopped, a client that disconnects mid-request
//! or right after starting a run, a finished run's recording, entities and publication with
//! provenance found by search, rerun's web viewer and the studio's files, and the seeded store.

#![allow(clippy::unwrap_used, missing_docs)]

use std::io::{Read as _, Write as _};
use std::net::{SocketAddr, TcpStream};
use std::time::{Duration, Instant};

use serde_json::{Value, json};
use umbra_serve::{RunLimits, ServeOptions, Started};

const CONVEYOR: &str = include_str!("../../assets/trees/cells/conveyor.json");
const LAMP: &str = include_str!("../../assets/trees/lamp_assembly.json");

struct Server {
    base: String,
    token: String,
    dir: std::sync::Arc<tempfile::TempDir>,
}

fn start(seed: bool, limits: RunLimits) -> Server {
    start_in(std::sync::Arc::new(tempfile::tempdir().unwrap()), seed, limits)
}

/// A server on the data directory of `dir` (another server may have used it before).
fn start_in(dir: std::sync::Arc<tempfile::TempDir>, seed: bool, limits: RunLimits) -> Server {
    let dist = dir.path().join("dist");
    std::fs::create_dir_all(&dist).unwrap();
    std::fs::write(dist.join("index.html"), "<!doctype html><html><head><title>Umbra Studio</title></head><body></body></html>").unwrap();
    let options = ServeOptions {
        addr: "127.0.0.1:0".parse().unwrap(),
        dist,
        data: dir.path().join("data"),
        store: None,
        runs: limits,
        seed_examples: seed,
        monitors: umbra_serve::monitors::MonitorLimits::default(),
    };
    let (sender, receiver) = std::sync::mpsc::channel::<Started>();
    // The server runs on a thread of its own until the test process ends.
    std::thread::spawn(move || {
        let runtime = tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build().unwrap();
        runtime.block_on(umbra_serve::serve(options, move |started| sender.send(started.clone()).unwrap())).unwrap();
    });
    let started = receiver.recv_timeout(Duration::from_mins(1)).unwrap();
    Server { base: started.url.trim_end_matches('/').to_owned(), token: started.token, dir }
}

struct Answer {
    status: u16,
    body: Vec<u8>,
    content_type: String,
}

impl Answer {
    fn json(&self) -> Value {
        serde_json::from_slice(&self.body).unwrap_or_else(|error| panic!("not JSON ({error}): {}", String::from_utf8_lossy(&self.body)))
    }
}

impl Server {
    fn call(&self, method: &str, path: &str, token: Option<&str>, body: Option<&Value>) -> Answer {
        let agent: ureq::Agent = ureq::Agent::config_builder().http_status_as_error(false).build().into();
        let url = format!("{}{path}", self.base);
        let auth = token.map(|token| format!("Bearer {token}"));
        let result = match (method, body) {
            ("GET", _) => {
                let mut request = agent.get(&url);
                if let Some(auth) = &auth {
                    request = request.header("Authorization", auth);
                }
                request.call()
            }
            ("DELETE", _) => {
                let mut request = agent.delete(&url);
                if let Some(auth) = &auth {
                    request = request.header("Authorization", auth);
                }
                request.call()
            }
            (_, body) => {
                let mut request = agent.post(&url);
                if let Some(auth) = &auth {
                    request = request.header("Authorization", auth);
                }
                request.content_type("application/json").send(body.unwrap_or(&json!({})).to_string().as_bytes())
            }
        };
        let mut response = result.unwrap();
        let content_type = response.headers().get("content-type").and_then(|v| v.to_str().ok()).unwrap_or_default().to_owned();
        let status = response.status().as_u16();
        let body = response.body_mut().with_config().limit(1 << 28).read_to_vec().unwrap();
        Answer { status, body, content_type }
    }

    fn start_run(&self, request: &Value) -> Answer {
        self.call("POST", "/api/runs", Some(&self.token), Some(request))
    }

    /// Waits until run `id` has ended; its info.
    fn ended(&self, id: &str) -> Value {
        let deadline = Instant::now() + Duration::from_mins(3);
        loop {
            let info = self.call("GET", &format!("/api/runs/{id}"), None, None).json();
            if info["state"] != "running" {
                return info;
            }
            assert!(Instant::now() < deadline, "run {id} did not end: {info}");
            std::thread::sleep(Duration::from_millis(50));
        }
    }
}

fn conveyor(max_ticks: u64) -> Value {
    json!({"document": CONVEYOR, "cell": "conveyor", "seed": 2, "max_ticks": max_ticks})
}

#[test]
fn the_session_goes_only_to_a_browser_on_this_machine_that_named_it_by_a_loopback_name() {
    let server = start(false, RunLimits::default());
    let session = server.call("GET", "/api/session", None, None);
    assert_eq!(session.status, 200);
    assert_eq!(session.json()["token"], server.token.as_str());
    assert!(session.json()["cells"].as_array().unwrap().iter().any(|cell| cell == "conveyor"));
    // A page elsewhere whose name was rebound to 127.0.0.1 sends its own Host.
    let address: SocketAddr = server.base.trim_start_matches("http://").parse().unwrap();
    let mut stream = TcpStream::connect(address).unwrap();
    stream.write_all(b"GET /api/session HTTP/1.1\r\nHost: attacker.example:8080\r\nConnection: close\r\n\r\n").unwrap();
    let mut answer = String::new();
    stream.read_to_string(&mut answer).unwrap();
    assert!(answer.starts_with("HTTP/1.1 404"), "{answer}");
    assert!(!answer.contains(&server.token));
}

#[test]
fn bad_run_requests_get_clear_errors_and_the_server_keeps_serving() {
    let server = start(false, RunLimits { concurrent: 1, ..RunLimits::default() });
    let refused = |request: Value, status: u16, words: &str| {
        let answer = server.start_run(&request);
        assert_eq!(answer.status, status, "{request}: {}", String::from_utf8_lossy(&answer.body));
        assert!(answer.content_type.starts_with("application/problem+json"));
        let detail = answer.json()["detail"].as_str().unwrap().to_owned();
        assert!(detail.contains(words), "{detail}");
        answer.json()
    };
    refused(json!({"document": "{\"format\": ", "cell": "conveyor"}), 422, "does not read");
    refused(json!({"document": "<root><BehaviorTree", "cell": "conveyor"}), 422, "does not read");
    refused(json!({"document": CONVEYOR, "cell": "warp-drive"}), 422, "no cell named `warp-drive`");
    refused(json!({"document": CONVEYOR, "cell": "conveyor", "max_ticks": 1_000_000_000}), 422, "max_ticks must be 1 to 100000");
    let compile = refused(json!({"document": LAMP, "cell": "conveyor"}), 422, "does not compile");
    assert_eq!(compile["type"], "urn:umbra:problem:compile-failed");
    assert!(compile["diagnostics"]["problems"][0].as_str().unwrap().contains("pick"), "{compile}");
    refused(json!({"document": CONVEYOR, "cell": "conveyor", "warp": 9}), 422, "unknown field");
    let huge = json!({"document": "x".repeat(33 << 20), "cell": "conveyor"});
    let too_big = server.start_run(&huge);
    assert_eq!(too_big.status, 413);
    assert!(too_big.content_type.starts_with("application/problem+json"), "{}", too_big.content_type);
    let anonymous = server.call("POST", "/api/runs", None, Some(&conveyor(10)));
    assert_eq!(anonymous.status, 401);
    let wrong = server.call("POST", "/api/runs", Some("umbra_not-the-token"), Some(&conveyor(10)));
    assert_eq!(wrong.status, 401);

    // One run at a time here: a second one is refused until the first is stopped.
    let first = server.start_run(&conveyor(100_000));
    assert_eq!(first.status, 201);
    let id = first.json()["id"].as_str().unwrap().to_owned();
    refused(conveyor(10), 429, "runs are ticking");
    assert_eq!(server.call("DELETE", &format!("/api/runs/{id}"), None, None).status, 401, "stopping needs the token too");
    assert_eq!(server.call("DELETE", &format!("/api/runs/{id}"), Some(&server.token), None).status, 202);
    let stopped = server.ended(&id);
    assert_eq!(stopped["state"], "stopped", "{stopped}");
    assert!(stopped["ticks"].as_u64().unwrap() < 100_000);
    assert_eq!(server.start_run(&conveyor(10)).status, 201, "the slot is free again");
    assert_eq!(server.call("GET", "/api/runs/run-0-0", None, None).status, 404);
    assert_eq!(server.call("GET", "/api/health", None, None).status, 200);
}

#[test]
fn a_client_that_disconnects_mid_request_starts_nothing_and_one_that_leaves_after_starting_leaves_a_run_that_ends() {
    let server = start(false, RunLimits::default());
    let address: SocketAddr = server.base.trim_start_matches("http://").parse().unwrap();
    let body = json!({"document": CONVEYOR, "cell": "conveyor", "max_ticks": 300}).to_string();
    let head = format!(
        "POST /api/runs HTTP/1.1\r\nHost: 127.0.0.1\r\nAuthorization: Bearer {}\r\nContent-Type: application/json\r\nContent-Length: {}\r\n\r\n",
        server.token,
        body.len()
    );
    // Half the body, then gone.
    let mut half = TcpStream::connect(address).unwrap();
    half.write_all(head.as_bytes()).unwrap();
    half.write_all(&body.as_bytes()[..body.len() / 2]).unwrap();
    drop(half);
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(server.call("GET", "/api/runs", None, None).json().as_array().unwrap().len(), 0, "nothing started");
    // The whole request; gone as soon as the answer's status line arrives, mid-run.
    let mut whole = TcpStream::connect(address).unwrap();
    whole.write_all(head.as_bytes()).unwrap();
    whole.write_all(body.as_bytes()).unwrap();
    let mut status = [0_u8; 12];
    whole.read_exact(&mut status).unwrap();
    assert_eq!(&status, b"HTTP/1.1 201");
    drop(whole);
    let runs = server.call("GET", "/api/runs", None, None).json();
    let id = runs[0]["id"].as_str().unwrap().to_owned();
    let ended = server.ended(&id);
    assert_eq!(ended["state"], "finished", "{ended}");
    assert_eq!(ended["ticks"], 300);
    assert_eq!(server.call("GET", "/api/health", None, None).status, 200);
}

#[test]
fn a_restarted_server_lists_its_ended_runs_again_with_their_recordings() {
    let first = start(false, RunLimits::default());
    let id = first.start_run(&conveyor(150)).json()["id"].as_str().unwrap().to_owned();
    let ended = first.ended(&id);
    assert_eq!(ended["state"], "finished", "{ended}");
    let entities = first.call("GET", &format!("/api/runs/{id}/entities"), None, None).json();
    let recording = first.call("GET", &format!("/api/runs/{id}/recording.rrd"), None, None).body;
    // A broken file next to the recordings is skipped, not fatal.
    std::fs::write(first.dir.path().join("data/runs/run-0-broken.json"), "{").unwrap();

    let second = start_in(std::sync::Arc::clone(&first.dir), false, RunLimits::default());
    let listed = second.call("GET", "/api/runs", None, None).json();
    let again = listed.as_array().unwrap().iter().find(|run| run["id"] == id.as_str()).unwrap_or_else(|| panic!("{listed}"));
    for field in ["state", "ticks", "cell", "seed", "report"] {
        assert_eq!(again[field], ended[field], "{field}");
    }
    assert!(again["viewer_url"].as_str().unwrap().contains("recording.rrd"), "viewed from its .rrd: {again}");
    assert_eq!(second.call("GET", &format!("/api/runs/{id}/entities"), None, None).json(), entities);
    assert_eq!(second.call("GET", &format!("/api/runs/{id}/recording.rrd"), None, None).body, recording);
    assert_eq!(listed.as_array().unwrap().len(), 1, "{listed}");
}

#[test]
fn a_finished_run_is_recorded_viewed_and_published_with_its_provenance() {
    let server = start(false, RunLimits::default());
    // The tree comes from the store, so the recording derives from that version.
    let upload = ureq::Agent::config_builder().http_status_as_error(false).build();
    let agent: ureq::Agent = upload.into();
    let receipt = agent
        .post(&format!("{}/api/orgs/local/blobs", server.base))
        .header("Authorization", &format!("Bearer {}", server.token))
        .content_type("application/octet-stream")
        .send(CONVEYOR.as_bytes())
        .unwrap()
        .body_mut()
        .read_to_vec()
        .unwrap();
    let receipt: Value = serde_json::from_slice(&receipt).unwrap();
    let published = agent
        .put(&format!("{}/api/artifacts/local/conveyor/versions/1.0.0", server.base))
        .header("Authorization", &format!("Bearer {}", server.token))
        .content_type("application/json")
        .send(json!({"kind": "tree", "digest": receipt["digest"]}).to_string().as_bytes())
        .unwrap();
    assert_eq!(published.status().as_u16(), 201);

    let mut request = conveyor(400);
    request["tree_version"] = json!("local/conveyor@1.0.0");
    let started = server.start_run(&request);
    assert_eq!(started.status, 201, "{}", String::from_utf8_lossy(&started.body));
    let info = started.json();
    let id = info["id"].as_str().unwrap().to_owned();
    assert!(info["viewer_url"].as_str().unwrap().starts_with("/viewer/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A"), "{info}");
    let running = server.call("GET", &format!("/api/runs/{id}/recording.rrd"), None, None);
    let ended = server.ended(&id);
    assert_eq!(ended["state"], "finished", "{ended}");
    assert_eq!(ended["report"]["ticks"], 400);
    assert!(running.status == 409 || running.status == 200, "{}", running.status);

    let recording = server.call("GET", &format!("/api/runs/{id}/recording.rrd"), None, None);
    assert_eq!(recording.status, 200);
    assert_eq!(&recording.body[..4], b"RRF2");
    let entities = server.call("GET", &format!("/api/runs/{id}/entities"), None, None).json();
    let paths: Vec<&String> = entities["entities"].as_object().unwrap().keys().collect();
    for expected in ["/tree/graph", "/log/events", "/world/robot/tcp", "/metrics/cubes_placed"] {
        assert!(paths.iter().any(|path| path.as_str() == expected), "{expected} in {paths:?}");
    }
    assert!(paths.iter().any(|path| path.starts_with("/tree/status/")), "{paths:?}");
    assert!(entities["blueprint_messages"].as_u64().unwrap() > 0, "the blueprint went along");

    let published = server.call(
        "POST",
        &format!("/api/runs/{id}/publish"),
        Some(&server.token),
        Some(&json!({"artifact": "local/conveyor-run@1.0.0"})),
    );
    assert_eq!(published.status, 201, "{}", String::from_utf8_lossy(&published.body));
    let manifest = &published.json()["manifest"];
    assert_eq!(manifest["kind"], "recording");
    assert_eq!(manifest["provenance"]["derived_from"][0], "local/conveyor@1.0.0");
    assert_eq!(manifest["provenance"]["parameters"]["cell"], "conveyor");
    assert_eq!(manifest["provenance"]["parameters"]["seed"], "2");
    let found = server.call("GET", "/api/search?derived_from=local%2Fconveyor%401.0.0", Some(&server.token), None).json();
    assert_eq!(found["hits"][0]["artifact"], "local/conveyor-run", "{found}");

    let viewer = server.call("GET", "/viewer/", None, None);
    assert!(viewer.content_type.starts_with("text/html") && String::from_utf8_lossy(&viewer.body).contains("re_viewer"));
    let wasm = server.call("GET", "/viewer/re_viewer_bg.wasm", None, None);
    assert_eq!((wasm.status, wasm.content_type.as_str(), &wasm.body[..4]), (200, "application/wasm", &b"\0asm"[..]));
    for path in ["/", "/index.html", "/some/studio/path"] {
        let page = String::from_utf8_lossy(&server.call("GET", path, None, None).body).into_owned();
        assert!(page.contains("Umbra Studio") && page.contains(umbra_serve::SERVED_MARKER), "{path}: {page}");
    }
}

#[test]
fn a_new_store_is_seeded_with_the_examples_and_a_library_learned_from_the_forging_cell() {
    let server = start(true, RunLimits::default());
    let deadline = Instant::now() + Duration::from_mins(5);
    loop {
        let found = server.call("GET", "/api/search?kind=library", None, None).json();
        if found["hits"].as_array().is_some_and(|hits| hits.iter().any(|hit| hit["artifact"] == "local/forging-library")) {
            break;
        }
        assert!(Instant::now() < deadline, "no learned library after 5 minutes: {found}");
        std::thread::sleep(Duration::from_millis(500));
    }
    let library = server.call("GET", "/api/artifacts/local/forging-library/versions/1.0.0", None, None).json();
    assert_eq!(library["provenance"]["learned_from"].as_array().unwrap().len(), 6, "{library}");
    let achieves = server.call("GET", "/api/search?achieves=%28fastened%20%3Fs%29", None, None).json();
    assert!(achieves["hits"].as_array().unwrap().iter().any(|hit| hit["artifact"] == "local/screwing-han"), "{achieves}");
    let trees = server.call("GET", "/api/search?kind=tree&per_page=100", None, None).json();
    assert!(trees["hits"].as_array().unwrap().len() >= 10, "{trees}");
}

/// Reads `out` up to the line `word` (what the BT.CPP process says when it is done).
fn expect(out: &mut impl std::io::BufRead, word: &str) {
    let mut line = String::new();
    while line.trim() != word {
        line.clear();
        assert!(out.read_line(&mut line).unwrap() > 0, "the BT.CPP process ended before `{word}`");
    }
}

/// The studio's view of a BT.CPP process through the server: attached by the owner only, to
/// allowed hosts only; the tree and every transition the process logs itself arrive through
/// the long-polled updates; a status injected into a node changes what the tree returns, a
/// breakpoint holds the process's tick until it is released (and the update says where it
/// waits); the process quitting is reported with its address.
#[test]
#[allow(clippy::too_many_lines)] // one flow with one process: attach, watch, inject, break, lose
fn a_running_btcpp_process_is_watched_through_the_server() {
    if !std::process::Command::new("python3").args(["-c", "import behaviortreepy"]).status().is_ok_and(|status| status.success()) {
        assert!(std::env::var_os("CI").is_none(), "CI must have behaviortreepy (pip install behaviortreepy==0.1.4)");
        #[allow(clippy::print_stderr)]
        {
            eprintln!("SKIPPED: python3 with behaviortreepy is not installed");
        }
        return;
    }
    let server = start(false, RunLimits::default());
    let port = umbra_groot2::free_port_pair().unwrap();
    let log_path = server.dir.path().join("robot.btlog");
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/../groot2/tests/btcpp_publisher.py");
    let mut robot = std::process::Command::new("python3")
        .args([script, &port.to_string(), log_path.to_str().unwrap()])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut robot_in = robot.stdin.take().unwrap();
    let mut robot_out = std::io::BufReader::new(robot.stdout.take().unwrap());
    expect(&mut robot_out, "ready");

    let address = json!({ "address": format!("127.0.0.1:{port}") });
    assert_eq!(server.call("POST", "/api/monitors", None, Some(&address)).status, 401);
    let refused = server.call("POST", "/api/monitors", Some(&server.token), Some(&json!({ "address": "10.1.2.3:1667" })));
    assert_eq!(refused.status, 403);
    assert!(refused.json()["detail"].as_str().unwrap().contains("allow-list"), "{}", refused.json());
    let bad = server.call("POST", "/api/monitors", Some(&server.token), Some(&json!({ "address": "no port here" })));
    assert_eq!(bad.status, 400, "{}", bad.json());
    let attached = server.call("POST", "/api/monitors", Some(&server.token), Some(&address));
    assert_eq!(attached.status, 201, "{}", attached.json());
    let id = attached.json()["id"].as_str().unwrap().to_owned();
    let updates_with = |after: u64, tree: bool| {
        let path = format!("/api/monitors/{id}/updates?after={after}&wait_msec=500&tree={tree}");
        let answer = server.call("GET", &path, Some(&server.token), None);
        assert_eq!(answer.status, 200, "{}", answer.json());
        serde_json::from_slice::<umbra_engine::format::monitored::MonitorUpdate>(&answer.body).unwrap()
    };
    let updates = |after: u64| updates_with(after, false);
    let mut first = updates_with(0, true);
    for _ in 0..20 {
        if first.tree_xml.is_some() {
            break;
        }
        first = updates_with(0, true);
    }
    assert!(updates(0).tree_xml.is_none(), "the tree only when asked for");
    let xml = first.tree_xml.clone().expect("the tree arrives once attached");
    let tree = umbra_engine::format::monitored::read_monitored_tree(&xml, &umbra_engine::Limits::default()).unwrap();
    assert_eq!(tree.nodes.len(), 13);

    writeln!(robot_in, "tick 30 5").unwrap();
    robot_in.flush().unwrap();
    let ticking = std::thread::spawn(move || {
        expect(&mut robot_out, "ticked");
        robot_out
    });
    let mut received = Vec::new();
    while !ticking.is_finished() {
        let update = updates(received.len() as u64);
        assert_eq!(update.first, received.len() as u64, "nothing is skipped");
        received.extend(update.decoded_transitions());
    }
    let mut robot_out = ticking.join().unwrap();
    // Polled every 10 ms: after 100 ms the server has everything.
    std::thread::sleep(Duration::from_millis(100));
    received.extend(updates(received.len() as u64).decoded_transitions());
    let log = umbra_engine::format::btlog::read_btlog(&std::fs::read(&log_path).unwrap(), &umbra_engine::Limits::default()).unwrap();
    let steps = |transitions: &[umbra_engine::format::btlog::Transition]| -> Vec<(u16, Option<umbra_engine::Status>)> {
        transitions.iter().map(|transition| (transition.uid, transition.status)).collect()
    };
    assert!(log.transitions.len() > 50);
    assert_eq!(steps(&received), steps(&log.transitions), "the same transitions as the process logged");

    // Status injection: `give_up` returns SUCCESS instead of running, so the root succeeds.
    let uid_of = |name: &str| {
        tree.nodes.iter().find(|(_, node)| node.name.as_deref() == Some(name) || node.kind == name).map(|(uid, _)| *uid).unwrap()
    };
    let (give_up, main) = (uid_of("give_up"), uid_of("main"));
    let hooks = format!("/api/monitors/{id}/hooks");
    let inject = json!({ "uid": give_up, "breakpoint": false, "status": "success" });
    assert_eq!(server.call("POST", &hooks, None, Some(&inject)).status, 401);
    assert_eq!(server.call("POST", &hooks, Some(&server.token), Some(&inject)).status, 204);
    assert_eq!(updates(received.len() as u64).hooks.len(), 1);
    writeln!(robot_in, "tick 24 5").unwrap();
    robot_in.flush().unwrap();
    expect(&mut robot_out, "ticked");
    std::thread::sleep(Duration::from_millis(100));
    let injected = updates(received.len() as u64);
    received.extend(injected.decoded_transitions());
    assert!(
        injected.decoded_transitions().iter().any(|t| t.uid == main && t.status == Some(umbra_engine::Status::Success)),
        "the root succeeds with give_up injected: {:?}",
        injected.transitions
    );
    assert_eq!(server.call("DELETE", &format!("{hooks}/{give_up}"), Some(&server.token), None).status, 204);
    let refused = server.call("DELETE", &format!("{hooks}/9999"), Some(&server.token), None);
    assert_eq!(refused.status, 409, "{}", refused.json());
    assert!(refused.json()["detail"].as_str().unwrap().contains("Node ID not found"), "{}", refused.json());

    // A breakpoint on the root (ticked by every tick): the process's tick waits there until the
    // studio releases it.
    let breakpoint = json!({ "uid": main, "breakpoint": true, "status": "skipped" });
    assert_eq!(server.call("POST", &hooks, Some(&server.token), Some(&breakpoint)).status, 204);
    writeln!(robot_in, "tick 1 5").unwrap();
    robot_in.flush().unwrap();
    let mut waiting = updates(received.len() as u64);
    for _ in 0..40 {
        if waiting.waiting_at.is_some() {
            break;
        }
        waiting = updates(received.len() as u64);
    }
    assert_eq!(waiting.waiting_at, Some(main), "the studio learns where the process waits");
    let unlock = json!({ "uid": main, "status": "skipped", "remove": true });
    assert_eq!(server.call("POST", &format!("/api/monitors/{id}/unlock"), Some(&server.token), Some(&unlock)).status, 204);
    expect(&mut robot_out, "ticked");
    // The monitor learns of the removed hook when it next polls the process (not before the
    // unlock's answer): wait for it, keeping the transitions that arrive meanwhile.
    let mut released = updates(received.len() as u64);
    for _ in 0..40 {
        if released.waiting_at.is_none() && released.hooks.is_empty() {
            break;
        }
        received.extend(released.decoded_transitions());
        released = updates(received.len() as u64);
    }
    assert!(released.waiting_at.is_none() && released.hooks.is_empty(), "{released:?}");
    received.extend(released.decoded_transitions());

    // The process quits: the monitor is lost, and says where.
    writeln!(robot_in, "quit").unwrap();
    drop(robot_in);
    robot.wait().unwrap();
    let mut last = updates(received.len() as u64);
    for _ in 0..40 {
        if last.phase == umbra_engine::format::monitored::MonitorPhase::Lost {
            break;
        }
        last = updates(received.len() as u64);
    }
    assert_eq!(last.phase, umbra_engine::format::monitored::MonitorPhase::Lost, "{last:?}");
    assert!(last.error.as_deref().unwrap().contains(&format!("127.0.0.1:{port}")), "{last:?}");
    assert_eq!(server.call("DELETE", &format!("/api/monitors/{id}"), Some(&server.token), None).status, 204);
    assert_eq!(server.call("GET", &format!("/api/monitors/{id}/updates"), Some(&server.token), None).status, 404);
}
