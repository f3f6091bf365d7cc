//! The native studio (`umbra-studio --store URL`: the same client as in the browser, over
//! `ureq`) against a real `umbra serve`: it signs in from the session, lists the palette's store
//! section from a tree pushed with `umbra store push`, inserts it as a SubTree pinned to its
//! version, pulls the body and checks the document against it. The browser's side is covered by
//! `web/serve-e2e.mjs`.

#![allow(clippy::unwrap_used)]

use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use umbra_studio::StudioApp;
use umbra_studio::actions::Action;
use umbra_tests::{stderr, umbra_binary, workspace};

struct Served(Child);

impl Drop for Served {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Draws frames of `app` until `done` holds (at most a minute).
fn frames_until(app: &mut StudioApp, ctx: &egui::Context, what: &str, done: impl Fn(&StudioApp) -> bool) {
    let deadline = Instant::now() + Duration::from_mins(1);
    while !done(app) {
        assert!(Instant::now() < deadline, "timed out waiting for {what}: {:?}", app.log);
        // Nothing draws these frames: their textures are dropped on purpose.
        ctx.run_ui(egui::RawInput::default(), |ui| app.show(ui)).textures_delta.clear();
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Starts `umbra serve` on a free port with its data in `dir`; the server, its URL and the
/// local owner's token.
fn start_serve(dir: &std::path::Path) -> (Served, String, String) {
    let (data, dist) = (dir.join("data"), dir.join("dist"));
    std::fs::create_dir_all(&dist).unwrap();
    std::fs::write(dist.join("index.html"), "<!doctype html><html><head><title>Umbra Studio</title></head><body></body></html>").unwrap();
    let port = std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
    let child = Command::new(umbra_binary())
        .args([
            "serve",
            "--no-seed",
            "--addr",
            &format!("127.0.0.1:{port}"),
            "--data",
            data.to_str().unwrap(),
            "--dist",
            dist.to_str().unwrap(),
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let served = Served(child);
    let url = format!("http://127.0.0.1:{port}");
    let deadline = Instant::now() + Duration::from_secs(30);
    while !data.join("owner-token").is_file() || std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
        assert!(Instant::now() < deadline, "umbra serve did not start");
        std::thread::sleep(Duration::from_millis(20));
    }
    let token = std::fs::read_to_string(data.join("owner-token")).unwrap().trim().to_owned();
    (served, url, token)
}

#[test]
fn the_native_studio_builds_on_a_tree_of_a_real_umbra_serve() {
    let dir = tempfile::tempdir().unwrap();
    let (_served, url, token) = start_serve(dir.path());
    let push = Command::new(umbra_binary())
        .current_dir(workspace())
        .args(["store", "push", "assets/trees/screwing_han.json", "--as", "local/screwing@1.0.0"])
        .env("UMBRA_STORE", &url)
        .env("UMBRA_TOKEN", &token)
        .output()
        .unwrap();
    assert!(push.status.success(), "{}", stderr(&push));

    let ctx = egui::Context::default();
    let mut app = StudioApp::empty();
    app.connect(umbra_studio::remote::http::platform_http(&url), &ctx);
    frames_until(&mut app, &ctx, "the session", |app| app.remote.as_ref().unwrap().session().is_some());
    frames_until(&mut app, &ctx, "the palette's store section", |app| app.sources.store_items.contains_key("local/screwing@1.0.0"));
    let entries = umbra_studio::store_palette::store_entries(app.sources.store_items.values());
    let fasten = entries.iter().find(|entry| entry.title == "FastenLamp").unwrap_or_else(|| panic!("{entries:#?}"));
    app.perform(Action::Insert(fasten.drag(), None), &ctx);
    assert_eq!(app.editor.document().libraries, ["wwl:local/screwing@1.0.0"]);
    frames_until(&mut app, &ctx, "the pinned version's body", |app| app.sources.store_libraries.contains_key("local/screwing@1.0.0"));
    app.refresh_diagnostics();
    let unresolved: Vec<_> = app.diagnostics.all().iter().filter(|d| d.message.contains("names no tree")).collect();
    assert!(unresolved.is_empty(), "the SubTree resolves in the pulled tree: {unresolved:?}");
}

/// *Attach to a running tree…* from the native studio through a real `umbra serve`: a
/// BehaviorTree.CPP 4.8.2 process (behaviortreepy's Groot2Publisher) ticks; its tree becomes
/// the document, every transition it logs itself arrives on the timeline, its blackboard is
/// shown, a status injected from the studio changes what its tree returns, and its end is
/// reported.
#[test]
fn the_native_studio_watches_a_running_btcpp_process_through_umbra_serve() {
    use std::io::{BufRead as _, Write as _};
    if !umbra_tests::have_behaviortreepy("watching a BT.CPP process") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (_served, url, _token) = start_serve(dir.path());
    let port = umbra_groot2::free_port_pair().unwrap();
    let log_path = dir.path().join("robot.btlog");
    let mut robot = Command::new("python3")
        .args([workspace().join("groot2/tests/btcpp_publisher.py").to_str().unwrap(), &port.to_string(), log_path.to_str().unwrap()])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut robot_in = robot.stdin.take().unwrap();
    let mut robot_out = std::io::BufReader::new(robot.stdout.take().unwrap());
    // Killed if the test fails half-way.
    let mut robot = Served(robot);
    let mut said = move |word: &str| {
        let mut line = String::new();
        while line.trim() != word {
            line.clear();
            assert!(robot_out.read_line(&mut line).unwrap() > 0, "the BT.CPP process ended before `{word}`");
        }
    };
    said("ready");

    let ctx = egui::Context::default();
    let mut app = StudioApp::empty();
    app.connect(umbra_studio::remote::http::platform_http(&url), &ctx);
    frames_until(&mut app, &ctx, "the session", |app| app.remote.as_ref().unwrap().session().is_some());
    app.perform(Action::Attach("10.1.2.3:1667".to_owned()), &ctx);
    frames_until(&mut app, &ctx, "the refusal", |app| app.log.iter().any(|line| line.text.contains("allow-list")));
    app.perform(Action::Attach(format!("127.0.0.1:{port}")), &ctx);
    frames_until(&mut app, &ctx, "the process's tree", |app| app.monitor.as_ref().is_some_and(|monitor| monitor.live.is_some()));
    let trees: Vec<&str> = app.editor.document().trees.keys().map(String::as_str).collect();
    assert_eq!(trees, ["Main", "Step::3", "again"]);

    writeln!(robot_in, "tick 30 5").unwrap();
    robot_in.flush().unwrap();
    said("ticked");
    let log = umbra_engine::format::btlog::read_btlog(&std::fs::read(&log_path).unwrap(), &umbra_engine::Limits::default()).unwrap();
    let expected = log.transitions.len();
    frames_until(&mut app, &ctx, "every transition", |app| app.monitor.as_ref().is_some_and(|monitor| monitor.len() >= expected));
    let monitor = app.monitor.as_ref().unwrap();
    assert_eq!(monitor.len(), expected);
    for (index, logged) in log.transitions.iter().enumerate() {
        let (_, uid, _, status) = monitor.transition(index).unwrap();
        assert_eq!((uid, status), (logged.uid, logged.status), "transition {index}");
    }
    frames_until(&mut app, &ctx, "the blackboard", |app| {
        app.monitor.as_ref().and_then(|monitor| monitor.live.as_ref()).is_some_and(|live| live.blackboards.contains_key("Main"))
    });

    // Status injection from the studio: `give_up` returns SUCCESS, so the root succeeds.
    let give_up = app.monitor.as_ref().unwrap().find("give_up")[0].0;
    let hook = umbra_engine::format::monitored::MonitorHook {
        uid: give_up,
        breakpoint: false,
        status: umbra_engine::Status::Success,
        once: false,
    };
    app.perform(Action::SetHook(hook), &ctx);
    frames_until(&mut app, &ctx, "the hook", |app| {
        app.monitor.as_ref().and_then(|monitor| monitor.live.as_ref()).is_some_and(|live| live.hooks == [hook])
    });
    let before = app.monitor.as_ref().unwrap().len();
    writeln!(robot_in, "tick 24 5").unwrap();
    robot_in.flush().unwrap();
    said("ticked");
    frames_until(&mut app, &ctx, "the root's success", |app| {
        let monitor = app.monitor.as_ref().unwrap();
        (before..monitor.len()).any(|index| {
            monitor.transition(index).is_some_and(|(_, uid, _, status)| uid == 1 && status == Some(umbra_engine::Status::Success))
        })
    });
    app.perform(Action::RemoveHook(give_up), &ctx);
    frames_until(&mut app, &ctx, "the hook removed", |app| {
        app.monitor.as_ref().and_then(|monitor| monitor.live.as_ref()).is_some_and(|live| live.hooks.is_empty())
    });

    writeln!(robot_in, "quit").unwrap();
    drop(robot_in);
    robot.0.wait().unwrap();
    frames_until(&mut app, &ctx, "the process's end", |app| {
        app.monitor
            .as_ref()
            .and_then(|monitor| monitor.live.as_ref())
            .is_some_and(|live| live.phase == umbra_engine::format::monitored::MonitorPhase::Lost)
    });
    assert!(
        app.log.iter().any(|line| line.text.contains("Lost the running tree: ") && line.text.contains(&port.to_string())),
        "{:?}",
        app.log
    );
}
