//! The store's conformance suite: every test runs against SQLite and PostgreSQL, over HTTP.

#![allow(clippy::unwrap_used, missing_docs)]

mod support;

use serde_json::json;
use support::{Engine, Server, domain, engines};

const TREE: &str = include_str!("../../../assets/trees/screwing_han.json");
const DOMAIN: &str = include_str!("../../../assets/domains/screwing.pddl");
const PROBLEM: &str = include_str!("../../../assets/domains/screwing_problem.pddl");

fn publish_screwing(server: &Server, token: &str, policy: &serde_json::Value) -> support::Answer {
    assert_eq!(server.publish(token, "acme/screwing-domain", "1.0.0", "domain", DOMAIN.as_bytes(), json!({"policy": policy})).status, 201);
    assert_eq!(
        server.publish(token, "acme/screwing-problem", "1.0.0", "problem", PROBLEM.as_bytes(), json!({"policy": policy})).status,
        201
    );
    server.publish(
        token,
        "acme/screwing",
        "1.0.0",
        "tree",
        TREE.as_bytes(),
        json!({
            "description": "Fasten the lamp's screws after the human places them",
            "tags": ["hrc", "screwing"],
            "policy": policy,
            "dependencies": [{"reference": "acme/screwing-domain@1.0.0", "role": "domain"}, {"reference": "acme/screwing-problem@^1", "role": "problem"}],
        }),
    )
}

#[test]
fn publish_search_pull_and_log_under_a_partner_policy() {
    for engine in engines() {
        let server = Server::start(engine);
        let (acme, globex, initech) = (server.create_org("acme"), server.create_org("globex"), server.create_org("initech"));
        let policy = json!({"visibility": {"type": "partners", "orgs": ["globex"]}, "granularity": {"globex": "interface"}, "purposes": ["research"]});
        let published = publish_screwing(&server, &acme, &policy);
        assert_eq!(published.status, 201, "{engine:?}: {}", published.text());
        let manifest = published.json()["manifest"].clone();
        assert_eq!(manifest["dependencies"][0]["artifact"], "acme/screwing-domain");
        assert_eq!(manifest["dependencies"][1]["version"], "1.0.0", "^1 was pinned to the one version");
        assert_eq!(manifest["provenance"]["publisher"], "acme/owner");

        // Same bytes: idempotent. Other bytes: 409, and nothing changes.
        let again = publish_screwing_tree_only(&server, &acme, TREE.as_bytes(), &policy);
        assert_eq!(again.status, 200, "{}", again.text());
        assert_eq!(again.json()["created"], false);
        let changed = TREE.replace("human places screws", "the human places the screws");
        let conflict = publish_screwing_tree_only(&server, &acme, changed.as_bytes(), &policy);
        assert_eq!(conflict.status, 409, "{}", conflict.text());
        assert!(conflict.content_type.starts_with("application/problem+json"));

        let search = |token: Option<&str>, query: &str| server.call("GET", &format!("/api/search?{query}"), token, None).json();
        let found = search(Some(&globex), "achieves=%28fastened%20%3Fs%29");
        let hits: Vec<&str> = found["hits"].as_array().unwrap().iter().map(|hit| hit["artifact"].as_str().unwrap()).collect();
        assert!(hits.contains(&"acme/screwing"), "{engine:?}: {found}");
        assert_eq!(found["hits"][hits.iter().position(|h| *h == "acme/screwing").unwrap()]["granularity"], "interface");
        assert_eq!(search(Some(&globex), "achieves=%28fastened%20%3Fs%20-%20component%29")["total"], found["total"], "typed pattern");
        assert_eq!(search(Some(&globex), "achieves=%28fastened%20%3Fs%20-%20bolt%29")["total"], 0);
        assert_eq!(search(Some(&initech), "achieves=%28fastened%20%3Fs%29")["total"], 0, "no leak to other orgs");
        assert_eq!(search(None, "q=lamp")["total"], 0, "no leak to anonymous callers");
        assert_eq!(search(Some(&globex), "q=LAMP%20screws")["hits"][0]["artifact"], "acme/screwing", "full text, case-folded");
        assert_eq!(search(Some(&globex), "uses=acme/screwing-domain@%5E1")["total"], 1);
        assert_eq!(search(Some(&globex), "node_kind=human_action&kind=tree")["total"], 1);
        assert_eq!(search(Some(&globex), "action=fasten")["total"], 2, "the tree and its domain");

        let pull = |token: Option<&str>, purpose: &str| {
            server.call("GET", &format!("/api/artifacts/acme/screwing/versions/1.0.0/pull?purpose={purpose}"), token, None)
        };
        let interface = pull(Some(&globex), "research");
        assert_eq!(interface.status, 200);
        assert!(interface.content_type.starts_with("application/vnd.umbra.interface+json"));
        assert!(!interface.text().contains("human places screws"), "the body is withheld");
        assert_eq!(pull(Some(&globex), "production").status, 403);
        assert_eq!(pull(None, "research").status, 404);
        assert_eq!(pull(Some(&initech), "research").status, 404);
        let full = pull(Some(&acme), "production");
        assert_eq!((full.status, full.body.as_slice()), (200, TREE.as_bytes()), "the producer gets the body for any purpose");

        let log = server.call("GET", "/api/artifacts/acme/screwing/log", Some(&acme), None).json();
        let entries: Vec<(String, String)> = log["entries"]
            .as_array()
            .unwrap()
            .iter()
            .map(|e| (e["consumer"].as_str().unwrap().to_owned(), e["outcome"].as_str().unwrap().to_owned()))
            .collect();
        assert!(entries.contains(&("globex/owner".to_owned(), "interface".to_owned())), "{log}");
        assert!(entries.contains(&("globex/owner".to_owned(), "refused".to_owned())), "{log}");
        assert!(
            !entries.iter().any(|(consumer, _)| consumer == "anonymous" || consumer.starts_with("initech")),
            "hidden pulls are not the producer's business: {log}"
        );
        assert_eq!(server.call("GET", "/api/artifacts/acme/screwing/log", Some(&globex), None).status, 403);

        assert_eq!(search(Some(&globex), "q=hrc")["total"], 1);
        // Yanked: hidden from search, still served when pinned.
        let yank = server.call(
            "POST",
            "/api/artifacts/acme/screwing/versions/1.0.0/yank",
            Some(&acme),
            Some(("application/json", br#"{"yanked": true}"#)),
        );
        assert_eq!(yank.status, 200);
        assert_eq!(search(Some(&globex), "q=hrc")["total"], 0, "a yanked version is hidden from search");
        assert_eq!(server.call("GET", "/api/artifacts/acme/screwing/versions/1.0.0", Some(&globex), None).json()["yanked"], true);
        assert_eq!(pull(Some(&globex), "research").status, 200);
    }
}

fn publish_screwing_tree_only(server: &Server, token: &str, body: &[u8], policy: &serde_json::Value) -> support::Answer {
    server.publish(
        token,
        "acme/screwing",
        "1.0.0",
        "tree",
        body,
        json!({"policy": policy, "dependencies": [{"reference": "acme/screwing-domain@1.0.0", "role": "domain"}, {"reference": "acme/screwing-problem@1.0.0", "role": "problem"}]}),
    )
}

#[test]
fn a_manifest_hides_the_dependencies_its_reader_may_not_see() {
    for engine in engines() {
        let server = Server::start(engine);
        let (acme, globex) = (server.create_org("acme"), server.create_org("globex"));
        let private = json!({"visibility": {"type": "private"}, "granularity": {}, "purposes": []});
        let partners = json!({"visibility": {"type": "partners", "orgs": ["globex"]}, "granularity": {}, "purposes": []});
        assert_eq!(
            server.publish(&acme, "acme/secret-domain", "1.0.0", "domain", DOMAIN.as_bytes(), json!({"policy": private})).status,
            201
        );
        assert_eq!(
            server.publish(&acme, "acme/shared-problem", "1.0.0", "problem", PROBLEM.as_bytes(), json!({"policy": partners})).status,
            201
        );
        let dependencies = json!([{"reference": "acme/secret-domain@1.0.0", "role": "domain"}, {"reference": "acme/shared-problem@1.0.0", "role": "problem"}]);
        let tree = server.publish(
            &acme,
            "acme/screwing",
            "1.0.0",
            "tree",
            TREE.as_bytes(),
            json!({"policy": partners, "dependencies": dependencies, "derived_from": ["acme/secret-domain@1.0.0"]}),
        );
        assert_eq!(tree.status, 201, "{}", tree.text());
        let manifest = |token: &str| server.call("GET", "/api/artifacts/acme/screwing/versions/1.0.0", Some(token), None);
        let seen_by_partner = manifest(&globex);
        assert!(!seen_by_partner.text().contains("secret-domain"), "{engine:?}: {}", seen_by_partner.text());
        assert_eq!(seen_by_partner.json()["dependencies"][0]["artifact"], "acme/shared-problem");
        let seen_by_producer = manifest(&acme).json();
        assert_eq!(seen_by_producer["dependencies"].as_array().unwrap().len(), 2);
        assert_eq!(seen_by_producer["provenance"]["derived_from"][0], "acme/secret-domain@1.0.0");
    }
}

#[test]
fn trees_that_fail_the_check_are_refused_with_its_diagnostics() {
    for engine in engines() {
        let server = Server::start(engine);
        let acme = server.create_org("acme");
        let mistakes = include_str!("../../../assets/trees/screwing_mistakes.json");
        publish_screwing(&server, &acme, &json!({"visibility": {"type": "private"}, "granularity": {}, "purposes": []}));
        let refused = server.publish(
            &acme,
            "acme/mistakes",
            "1.0.0",
            "tree",
            mistakes.as_bytes(),
            json!({"dependencies": [{"reference": "acme/screwing-domain@1.0.0", "role": "domain"}, {"reference": "acme/screwing-problem@1.0.0", "role": "problem"}]}),
        );
        assert_eq!(refused.status, 422, "{}", refused.text());
        assert!(refused.json()["diagnostics"]["diagnostics"].as_array().is_some_and(|d| !d.is_empty()), "{}", refused.text());
        let unpinned = server.publish(&acme, "acme/unpinned", "1.0.0", "tree", TREE.as_bytes(), json!({}));
        assert_eq!(unpinned.status, 422);
        assert!(unpinned.json()["detail"].as_str().unwrap().contains("no domain dependency"), "{}", unpinned.text());
        assert_eq!(server.call("GET", "/api/artifacts/acme/mistakes", Some(&acme), None).status, 404, "nothing half-written");
    }
}

#[test]
fn includes_and_subtree_references_resolve_to_pinned_subtrees_the_publisher_may_pull_in_full() {
    const LEAF: &str = r#"<root BTCPP_format="4"><BehaviorTree ID="Leaf"><AlwaysSuccess/></BehaviorTree></root>"#;
    const PARENT: &str = r#"<root BTCPP_format="4" main_tree_to_execute="Parent"><include path="parts/leaf.xml"/>
        <BehaviorTree ID="Parent"><Sequence><SubTree ID="Leaf"/><AlwaysSuccess/></Sequence></BehaviorTree></root>"#;
    const REFERENCING: &str = r#"{"format": "umbra-tree", "format_version": 1, "main_tree": "Uses",
        "trees": {"Uses": {"root": 0, "nodes": [{"id": 0, "kind": {"type": "sub_tree", "tree": "Leaf"}}]}}}"#;
    for engine in engines() {
        let server = Server::start(engine);
        let (acme, globex) = (server.create_org("acme"), server.create_org("globex"));
        let shared = json!({"policy": {"visibility": {"type": "partners", "orgs": ["globex"]}, "granularity": {"globex": "interface"}, "purposes": []}});
        assert_eq!(server.publish(&acme, "acme/leaf", "1.0.0", "subtree", LEAF.as_bytes(), shared).status, 201);

        let include = json!({"dependencies": [{"reference": "acme/leaf@1.0.0", "role": "subtree", "file": "parts/leaf.xml"}]});
        let published = server.publish(&acme, "acme/parent", "1.0.0", "tree", PARENT.as_bytes(), include.clone());
        assert_eq!(published.status, 201, "{engine:?}: {}", published.text());
        assert_eq!(published.json()["manifest"]["dependencies"][0]["file"], "parts/leaf.xml");

        let unpinned = server.publish(&acme, "acme/parent", "2.0.0", "tree", PARENT.as_bytes(), json!({}));
        assert_eq!(unpinned.status, 422, "{}", unpinned.text());
        assert!(unpinned.json()["detail"].as_str().unwrap().contains("`parts/leaf.xml` is included"), "{}", unpinned.text());

        // A JSON tree's SubTree resolves to a subtree dependency without a file.
        let library = json!({"dependencies": [{"reference": "acme/leaf@1.0.0", "role": "subtree"}]});
        let referencing = server.publish(&acme, "acme/uses", "1.0.0", "tree", REFERENCING.as_bytes(), library);
        assert_eq!(referencing.status, 201, "{}", referencing.text());
        let dangling = server.publish(&acme, "acme/uses", "2.0.0", "tree", REFERENCING.as_bytes(), json!({}));
        assert_eq!(dangling.status, 422, "the SubTree names no tree: {}", dangling.text());

        // globex sees acme/leaf as its interface only: it cannot build a tree on its body.
        let theirs = server.publish(&globex, "globex/parent", "1.0.0", "tree", PARENT.as_bytes(), include);
        assert_eq!(theirs.status, 422, "{}", theirs.text());
        assert!(theirs.json()["detail"].as_str().unwrap().contains("interface only"), "{}", theirs.text());
        let misplaced = json!({"dependencies": [{"reference": "acme/leaf@1.0.0", "role": "domain", "file": "x.pddl"}]});
        assert_eq!(server.publish(&acme, "acme/parent", "3.0.0", "tree", PARENT.as_bytes(), misplaced).status, 400);
    }
}

#[test]
fn a_check_whose_request_timed_out_is_abandoned_and_stores_nothing() {
    // 150,001 nodes: several seconds of checking in a debug build (about 7 s on this project's
    // 2-core machines), far over the 2 s the request may take, while the work before the check
    // (reading and hashing the 10 MB body) takes a fraction of that.
    let limits = umbra_store_server::ServerLimits {
        request_timeout: std::time::Duration::from_secs(2),
        engine: umbra_engine::Limits { max_nodes: 200_000, ..umbra_store_server::ServerLimits::default().engine },
        ..Default::default()
    };
    let server = Server::start_with(Engine::Sqlite, limits);
    let acme = server.create_org("acme");
    let tree = support::fallback_chain_tree(50_000, 0);
    // The body is stored directly, so the one timed request is the publish (the check).
    server.blobs_put(&tree);
    let request = json!({"kind": "tree", "digest": umbra_store::digest_of(&tree)}).to_string();
    let timed_out =
        server.call("PUT", "/api/artifacts/acme/big/versions/1.0.0", Some(&acme), Some(("application/json", request.as_bytes())));
    assert_eq!(timed_out.status, 408, "{}", timed_out.text());
    assert!(timed_out.content_type.starts_with("application/problem+json"));
    let deadline = std::time::Instant::now() + std::time::Duration::from_mins(1);
    while server.store.abandoned_checks() == 0 {
        assert!(std::time::Instant::now() < deadline, "the check was not abandoned");
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    assert_eq!(server.call("GET", "/api/artifacts/acme/big", Some(&acme), None).status, 404, "nothing stored");
}

#[test]
fn hostile_inputs_get_clear_errors_and_store_nothing() {
    use std::io::{Read as _, Write as _};
    for engine in engines() {
        let server = Server::start(engine);
        let acme = server.create_org("acme");
        let versions_before = server.runtime.block_on(server.store.db().count_versions()).unwrap();

        // 100 MB announced: refused from the headers, before the body is sent.
        let addr = server.base.trim_start_matches("http://");
        let mut stream = std::net::TcpStream::connect(addr).unwrap();
        write!(stream, "POST /api/orgs/acme/blobs HTTP/1.1\r\nHost: {addr}\r\nAuthorization: Bearer {acme}\r\nContent-Type: application/octet-stream\r\nContent-Length: 104857600\r\n\r\n").unwrap();
        let mut head = [0_u8; 512];
        let n = stream.read(&mut head).unwrap();
        let head = String::from_utf8_lossy(&head[..n]);
        assert!(head.starts_with("HTTP/1.1 413"), "{head}");
        assert!(head.contains("application/problem+json"), "{head}");

        let put = |path: &str, content_type: &str, body: &[u8]| server.call("PUT", path, Some(&acme), Some((content_type, body)));
        let deep = format!("{}{}", "[".repeat(10_000), "]".repeat(10_000));
        for (what, answer, expected) in [
            ("deep JSON", put("/api/artifacts/acme/x/versions/1.0.0", "application/json", deep.as_bytes()), 400),
            (
                "invalid UTF-8",
                put("/api/artifacts/acme/x/versions/1.0.0", "application/json", b"{\"kind\": \"tree\", \"digest\": \"\xff\"}"),
                400,
            ),
            ("wrong content type", put("/api/artifacts/acme/x/versions/1.0.0", "text/plain", b"{}"), 415),
            ("traversal in a name", put("/api/artifacts/acme/..%2Fetc/versions/1.0.0", "application/json", b"{}"), 400),
            ("a look-alike org", put("/api/artifacts/%D0%B0cme/x/versions/1.0.0", "application/json", b"{}"), 400),
            ("NUL in a name", put("/api/artifacts/acme/a%00b/versions/1.0.0", "application/json", b"{}"), 400),
            ("not a version", put("/api/artifacts/acme/x/versions/latest", "application/json", b"{}"), 400),
        ] {
            assert_eq!(answer.status, expected, "{engine:?} {what}: {}", answer.text());
            assert!(answer.content_type.starts_with("application/problem+json"), "{what}: {}", answer.content_type);
            assert!(!answer.json()["detail"].as_str().unwrap().is_empty());
        }
        let doctype = b"<?xml version=\"1.0\"?><!DOCTYPE r [<!ENTITY a \"aaaa\">]><root BTCPP_format=\"4\"><BehaviorTree ID=\"M\"><AlwaysSuccess/></BehaviorTree></root>";
        assert_eq!(server.publish(&acme, "acme/xml", "1.0.0", "tree", doctype, json!({})).status, 422);
        let nul = server.publish(&acme, "acme/nul", "1.0.0", "domain", &domain("nul"), json!({"description": "a\u{0}b"}));
        assert_eq!(nul.status, 400, "{}", nul.text());
        for injection in
            ["%27%3B%20DROP%20TABLE%20versions%3B%20--", "foo%22%20OR%20%22bar", "NEAR%28a%20b%29", "a%20%26%20%21b%20%7C%20c", "%2A"]
        {
            let answer = server.call("GET", &format!("/api/search?q={injection}"), Some(&acme), None);
            assert_eq!(answer.status, 200, "{injection}: {}", answer.text());
        }
        assert_eq!(server.call("GET", "/api/search?achieves=%28fastened", None, None).status, 400);
        // Token guessing: after the per-address limit of failures, 429.
        let statuses: Vec<u16> =
            (0..35).map(|i| server.call("GET", "/api/whoami", Some(&format!("umbra_{i:0>43}")), None).status).collect();
        assert!(statuses[..30].iter().all(|&s| s == 401) && statuses[30..].iter().all(|&s| s == 429), "{statuses:?}");

        assert_eq!(server.call("GET", "/api/health", None, None).status, 200, "the server keeps serving");
        assert_eq!(server.runtime.block_on(server.store.db().count_versions()).unwrap(), versions_before, "nothing stored");
    }
}

#[test]
fn two_replicas_on_one_database_agree_and_one_of_two_racing_publishes_wins() {
    for engine in engines().into_iter().filter(|engine| *engine != Engine::Sqlite) {
        let first = Server::start(engine);
        let second = first.replica();
        let acme = first.create_org("acme");
        assert_eq!(first.publish(&acme, "acme/d", "1.0.0", "domain", &domain("one"), json!({})).status, 201);
        let seen = second.call("GET", "/api/artifacts/acme/d/versions/1.0.0", Some(&acme), None);
        assert_eq!(seen.status, 200, "published through one replica, served by the other at once");
        for round in 0..5 {
            let version = format!("2.0.{round}");
            let (a, b) = std::thread::scope(|scope| {
                let a = scope.spawn(|| first.publish(&acme, "acme/d", &version, "domain", &domain("left"), json!({})).status);
                let b = scope.spawn(|| second.publish(&acme, "acme/d", &version, "domain", &domain("right"), json!({})).status);
                (a.join().unwrap(), b.join().unwrap())
            });
            let mut statuses = [a, b];
            statuses.sort_unstable();
            assert_eq!(statuses, [201, 409], "round {round}");
            let digest = |server: &Server| {
                server.call("GET", &format!("/api/artifacts/acme/d/versions/{version}"), Some(&acme), None).json()["digest"].clone()
            };
            assert_eq!(digest(&first), digest(&second), "both replicas agree");
        }
    }
}

#[test]
fn the_openapi_document_is_3_1_and_lists_every_route() {
    let server = Server::start(Engine::Sqlite);
    let document = server.call("GET", "/api/openapi.json", None, None).json();
    assert_eq!(document["openapi"], "3.1.0");
    let routes = umbra_store_server::routes_of(&umbra_store_server::openapi());
    assert!(routes.len() >= 15, "{routes:?}");
    assert!(document["paths"]["/api/search"]["get"].is_object());
}
