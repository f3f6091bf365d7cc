//! `umbra store …` end to end with the binary: the README's sequence (serve, create orgs, push
//! a tree under a partner policy, search by what it achieves, pull at interface granularity, a
//! refused purpose, an anonymous pull, the producer's access log), and a server killed with
//! SIGKILL while publishers run, restarted, and checked.

#![allow(clippy::unwrap_used, clippy::print_stderr)]

use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use umbra_tests::{stderr, stdout, umbra_binary, workspace};

struct Served {
    child: Child,
    url: String,
}

impl Drop for Served {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

/// `--data DIR` for a data directory.
fn data_args(data: &std::path::Path) -> Vec<String> {
    vec!["--data".to_owned(), data.to_str().unwrap().to_owned()]
}

fn serve(data: &std::path::Path, port: u16) -> Served {
    serve_at(&data_args(data), port)
}

/// `umbra store serve LOCATION --addr 127.0.0.1:PORT`, once it accepts connections.
fn serve_at(location: &[String], port: u16) -> Served {
    let child = Command::new(umbra_binary())
        .args(["store", "serve"])
        .args(location)
        .args(["--addr", &format!("127.0.0.1:{port}")])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let url = format!("http://127.0.0.1:{port}");
    let deadline = Instant::now() + Duration::from_secs(30);
    while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
        assert!(Instant::now() < deadline, "the store did not start");
        std::thread::sleep(Duration::from_millis(20));
    }
    Served { child, url }
}

fn store(url: &str, token: Option<&str>, args: &[&str]) -> std::process::Output {
    let mut command = Command::new(umbra_binary());
    command
        .current_dir(workspace())
        .arg("store")
        .args(args)
        .env("UMBRA_STORE", url)
        .env_remove("UMBRA_TOKEN")
        .env("XDG_CONFIG_HOME", std::env::temp_dir().join("umbra-no-login"));
    if let Some(token) = token {
        command.env("UMBRA_TOKEN", token);
    }
    command.output().unwrap()
}

#[test]
fn the_readme_sequence_shares_an_interface_with_a_partner_under_its_purpose() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("D");
    let server = serve(&data, free_port());
    let create = |org: &str| {
        let output =
            Command::new(umbra_binary()).args(["store", "admin", "create-org", org, "--data", data.to_str().unwrap()]).output().unwrap();
        assert!(output.status.success(), "{}", stderr(&output));
        stdout(&output).trim().to_owned()
    };
    let (t1, t2) = (create("acme"), create("globex"));
    let push = store(
        &server.url,
        Some(&t1),
        &[
            "push",
            "assets/trees/screwing_han.json",
            "--as",
            "acme/screwing@1.0.0",
            "--visibility",
            "partners:globex",
            "--granularity",
            "globex=interface",
            "--purpose",
            "research",
        ],
    );
    assert!(push.status.success(), "{}", stderr(&push));
    assert!(stderr(&push).contains("acme/screwing-domain@1.0.0"), "says what it pushed alongside: {}", stderr(&push));

    let search = store(&server.url, Some(&t2), &["search", "--achieves", "(fastened ?s)", "--format", "json"]);
    assert!(search.status.success(), "{}", stderr(&search));
    let found: serde_json::Value = serde_json::from_str(&stdout(&search)).unwrap();
    assert!(found["hits"].as_array().unwrap().iter().any(|hit| hit["artifact"] == "acme/screwing"), "{found}");

    let out = dir.path().join("x.json");
    let pull = store(&server.url, Some(&t2), &["pull", "acme/screwing@1.0.0", "--purpose", "research", "--out", out.to_str().unwrap()]);
    assert!(pull.status.success(), "{}", stderr(&pull));
    let interface: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(interface["format"], "umbra-interface");

    let refused = store(&server.url, Some(&t2), &["pull", "acme/screwing@1.0.0", "--purpose", "production"]);
    assert_eq!(refused.status.code(), Some(1), "{}", stderr(&refused));
    let anonymous = store(&server.url, None, &["pull", "acme/screwing@1.0.0", "--purpose", "research"]);
    assert_eq!(anonymous.status.code(), Some(1), "{}", stderr(&anonymous));
    assert!(stderr(&anonymous).contains("404"), "{}", stderr(&anonymous));
    let bad = store(&server.url, Some(&t2), &["pull", "acme/Screwing@1.0.0"]);
    assert_eq!(bad.status.code(), Some(2), "bad input: {}", stderr(&bad));

    let log = store(&server.url, Some(&t1), &["log", "acme/screwing", "--format", "json"]);
    assert!(log.status.success(), "{}", stderr(&log));
    let log: serde_json::Value = serde_json::from_str(&stdout(&log)).unwrap();
    assert!(
        log["entries"]
            .as_array()
            .unwrap()
            .iter()
            .any(|e| e["consumer"] == "globex/owner" && e["purpose"] == "research" && e["outcome"] == "interface"),
        "{log}"
    );
}

#[test]
fn a_bt_cpp_tree_is_pushed_with_the_subtree_files_it_includes_nested_ones_first() {
    let dir = tempfile::tempdir().unwrap();
    let files = dir.path().join("files");
    std::fs::create_dir_all(files.join("child/child")).unwrap();
    // The layout of BT.CPP's own include tests: the parent includes `child/…`, which includes
    // `child/…` relative to itself.
    std::fs::write(
        files.join("parent.xml"),
        r#"<root BTCPP_format="4" main_tree_to_execute="Parent"><include path="child/middle.xml"/>
           <BehaviorTree ID="Parent"><Sequence><SubTree ID="Middle"/><AlwaysSuccess/></Sequence></BehaviorTree></root>"#,
    )
    .unwrap();
    std::fs::write(
        files.join("child/middle.xml"),
        r#"<root BTCPP_format="4"><include path="child/leaf.xml"/>
           <BehaviorTree ID="Middle"><Sequence><SubTree ID="Leaf"/><AlwaysSuccess/></Sequence></BehaviorTree></root>"#,
    )
    .unwrap();
    std::fs::write(
        files.join("child/child/leaf.xml"),
        r#"<root BTCPP_format="4"><BehaviorTree ID="Leaf"><AlwaysSuccess/></BehaviorTree></root>"#,
    )
    .unwrap();
    let port = free_port();
    let server = serve(&dir.path().join("D"), port);
    let created =
        Command::new(umbra_binary()).args(["store", "admin", "create-org", "acme"]).args(data_args(&dir.path().join("D"))).output();
    let token = stdout(&created.unwrap()).trim().to_owned();
    let parent = files.join("parent.xml");
    let pushed = store(&server.url, Some(&token), &["push", parent.to_str().unwrap(), "--as", "acme/parent@1.0.0"]);
    assert!(pushed.status.success(), "{}", stderr(&pushed));
    let said = stderr(&pushed);
    let (leaf, middle) = (said.find("pushed acme/leaf@1.0.0").unwrap(), said.find("pushed acme/middle@1.0.0").unwrap());
    assert!(leaf < middle && middle < said.find("pushed acme/parent@1.0.0").unwrap(), "nested includes first: {said}");

    let info = |artifact: &str| {
        let output = store(&server.url, Some(&token), &["info", artifact, "--format", "json"]);
        assert!(output.status.success(), "{}", stderr(&output));
        serde_json::from_str::<serde_json::Value>(&stdout(&output)).unwrap()
    };
    let pinned = |artifact: &str| info(&format!("{artifact}@1.0.0"))["dependencies"].clone();
    assert_eq!(pinned("acme/parent")[0]["artifact"], "acme/middle");
    assert_eq!(pinned("acme/parent")[0]["file"], "child/middle.xml");
    assert_eq!(pinned("acme/middle")[0]["artifact"], "acme/leaf");
    assert_eq!(pinned("acme/middle")[0]["file"], "child/leaf.xml");

    // Pushing again is idempotent all the way down.
    let again = store(&server.url, Some(&token), &["push", parent.to_str().unwrap(), "--as", "acme/parent@1.0.0"]);
    assert!(again.status.success(), "{}", stderr(&again));
    assert!(stderr(&again).contains("already published: acme/leaf@1.0.0"), "{}", stderr(&again));

    // An include that is missing on disk is named, and nothing of the tree is published.
    std::fs::remove_file(files.join("child/child/leaf.xml")).unwrap();
    let missing = store(&server.url, Some(&token), &["push", parent.to_str().unwrap(), "--as", "acme/parent@2.0.0"]);
    assert_eq!(missing.status.code(), Some(2), "{}", stderr(&missing));
    assert!(stderr(&missing).contains("leaf.xml"), "{}", stderr(&missing));
    let versions = info("acme/parent")["versions"].as_array().unwrap().len();
    assert_eq!(versions, 1, "2.0.0 was not published");
}

#[test]
fn every_acknowledged_version_survives_a_killed_server() {
    let dir = tempfile::tempdir().unwrap();
    survives_kills(&data_args(&dir.path().join("D")), "acme", dir.path());
    // The same on PostgreSQL (the cluster scripts/test.sh starts), with a blob directory and with
    // an S3 bucket, each under an organisation of its own.
    match std::env::var("UMBRA_TEST_POSTGRES_URL") {
        Ok(url) if !url.is_empty() => {
            let blobs = dir.path().join("pg-blobs").to_str().unwrap().to_owned();
            let org = format!(
                "crash-{}-{}",
                std::process::id(),
                std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap().as_millis()
            );
            survives_kills(&["--database".to_owned(), url.clone(), "--blobs".to_owned(), blobs], &org, dir.path());
            // And with the blobs in the S3-compatible server scripts/test.sh starts.
            match std::env::var("UMBRA_TEST_S3_URL") {
                Ok(bucket) if !bucket.is_empty() => {
                    let blobs = format!("{bucket}/{org}");
                    survives_kills(&["--database".to_owned(), url, "--blobs".to_owned(), blobs], &format!("{org}-s3"), dir.path());
                }
                _ if std::env::var("CI").is_ok_and(|ci| ci == "true") => {
                    panic!("CI=true but UMBRA_TEST_S3_URL is not set (scripts/test.sh sets it)")
                }
                _ => eprintln!("SKIPPING the S3 half: UMBRA_TEST_S3_URL is not set (scripts/test.sh sets it)"),
            }
        }
        _ if std::env::var("CI").is_ok_and(|ci| ci == "true") => {
            panic!("CI=true but UMBRA_TEST_POSTGRES_URL is not set (scripts/test.sh sets it)")
        }
        _ => eprintln!("SKIPPING the PostgreSQL half: UMBRA_TEST_POSTGRES_URL is not set (scripts/test.sh sets it)"),
    }
}

/// Publishers push while the server at `location` is killed with SIGKILL three times; after a
/// restart every acknowledged version is there with its digest, and every listed one is whole.
fn survives_kills(location: &[String], org: &str, scratch: &std::path::Path) {
    let token = {
        let output = Command::new(umbra_binary()).args(["store", "admin", "create-org", org]).args(location).output().unwrap();
        assert!(output.status.success(), "{}", stderr(&output));
        stdout(&output).trim().to_owned()
    };
    let port = free_port();
    let mut acknowledged: Vec<(String, String)> = Vec::new();
    for round in 0..3 {
        let server = serve_at(location, port);
        let url = server.url.clone();
        let publishers: Vec<_> = (0..3)
            .map(|publisher| {
                let (url, token, org) = (url.clone(), token.clone(), org.to_owned());
                std::thread::spawn(move || {
                    let mut done = Vec::new();
                    for i in 0..200 {
                        let file = std::env::temp_dir().join(format!("umbra-crash-{}-{round}-{publisher}-{i}.pddl", std::process::id()));
                        let body = format!("(define (domain d{round}x{publisher}x{i}) (:requirements :strips) (:predicates (p)) (:action a :parameters () :precondition () :effect (p)))");
                        std::fs::write(&file, &body).unwrap();
                        let version = format!("{round}.{publisher}.{i}");
                        let output = store(&url, Some(&token), &["push", file.to_str().unwrap(), "--as", &format!("{org}/crash@{version}")]);
                        let _ = std::fs::remove_file(&file);
                        if !output.status.success() {
                            break;
                        }
                        done.push((version, umbra_store::digest_of(body.as_bytes())));
                    }
                    done
                })
            })
            .collect();
        std::thread::sleep(Duration::from_millis(700 + 300 * round));
        drop(server); // SIGKILL
        for publisher in publishers {
            acknowledged.extend(publisher.join().unwrap());
        }
    }
    assert!(acknowledged.len() >= 3, "the publishers got versions through before the kills");
    let server = serve_at(location, port);
    let info = store(&server.url, Some(&token), &["info", &format!("{org}/crash"), "--format", "json"]);
    assert!(info.status.success(), "{}", stderr(&info));
    let info: serde_json::Value = serde_json::from_str(&stdout(&info)).unwrap();
    let listed: std::collections::BTreeMap<String, String> = info["versions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| (v["version"].as_str().unwrap().to_owned(), v["digest"].as_str().unwrap().to_owned()))
        .collect();
    for (version, digest) in &acknowledged {
        assert_eq!(listed.get(version), Some(digest), "acknowledged {version} is missing or changed after the kills");
    }
    // Every listed version (acknowledged or not) is whole: its body pulls and hashes to its digest.
    for (version, digest) in &listed {
        let out = scratch.join("pulled");
        let pull = store(&server.url, Some(&token), &["pull", &format!("{org}/crash@{version}"), "--out", out.to_str().unwrap()]);
        assert!(pull.status.success(), "{version}: {}", stderr(&pull));
        assert_eq!(&umbra_store::digest_of(&std::fs::read(&out).unwrap()), digest);
    }
}
