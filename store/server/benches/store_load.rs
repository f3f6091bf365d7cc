//! A bounded load generator on loopback: a store seeded with `UMBRA_BENCH_VERSIONS` (default
//! 10,000) published versions, then GETs of a manifest, pulls of a 100 kB blob and searches (an
//! `achieves` pattern matching a tenth of the versions, and a full-text word) by 1, 16 and 64
//! concurrent keep-alive clients for `UMBRA_BENCH_SECS` (default 3) seconds each: throughput,
//! p50 and p99. `GET /api/health` (no index work) is the baseline each row is compared with.
//! Then the latency of publishing 1,000-node trees, validation included. SQLite always;
//! PostgreSQL too when `UMBRA_TEST_POSTGRES_URL` names a server (scripts/postgres.sh).
//!
//! `cargo bench --workspace --bench store_load` (`UMBRA_BENCH_ONLY=search` runs the rows whose
//! name contains `search`, besides the baseline).

#![allow(clippy::unwrap_used, clippy::print_stdout, clippy::print_stderr, missing_docs)]

#[path = "../tests/support/mod.rs"]
mod support;

use std::time::{Duration, Instant};

use serde_json::json;
use support::{Engine, Server, domain};

const ARTIFACTS: usize = 100;

fn env_number(name: &str, default: u64) -> u64 {
    std::env::var(name).ok().and_then(|value| value.parse().ok()).unwrap_or(default)
}

/// A domain whose one action adds `(fastened ?s)` for every tenth artifact, `(placedN ?s)` else.
fn seed_body(artifact: usize, version: usize) -> Vec<u8> {
    if artifact.is_multiple_of(10) {
        domain(&format!("f{artifact}v{version}"))
    } else {
        format!(
            "(define (domain d{artifact}v{version}) (:requirements :strips :typing) (:types screw) (:predicates (placed{artifact} ?s - screw))\n\
             (:action place{artifact} :parameters (?s - screw) :precondition () :effect (placed{artifact} ?s)))"
        )
        .into_bytes()
    }
}

/// Publishes `versions` versions over `ARTIFACTS` public artifacts, from 8 threads.
fn seed(server: &Server, token: &str, versions: usize) {
    let started = Instant::now();
    let per_thread = versions.div_ceil(8);
    std::thread::scope(|scope| {
        for thread in 0..8 {
            scope.spawn(move || {
                for i in (thread * per_thread)..((thread + 1) * per_thread).min(versions) {
                    let (artifact, version) = (i % ARTIFACTS, i / ARTIFACTS);
                    let extra = json!({
                        "description": format!("seeded behaviour word{artifact}"),
                        "policy": {"visibility": {"type": "public"}, "granularity": {}, "purposes": []},
                    });
                    let answer = server.publish(
                        token,
                        &format!("acme/b{artifact:03}"),
                        &format!("1.0.{version}"),
                        "domain",
                        &seed_body(artifact, version),
                        extra,
                    );
                    assert_eq!(answer.status, 201, "{}", answer.text());
                }
            });
        }
    });
    eprintln!("seeded {versions} versions in {:.1} s", started.elapsed().as_secs_f64());
}

struct Row {
    requests: usize,
    throughput: f64,
    p50_ms: f64,
    p99_ms: f64,
}

/// `clients` threads GET `path` in a loop for `duration`, each over one keep-alive connection.
fn load(base: &str, token: &str, path: &str, clients: usize, duration: Duration) -> Row {
    let deadline = Instant::now() + duration;
    let mut latencies: Vec<Duration> = std::thread::scope(|scope| {
        let workers: Vec<_> = (0..clients)
            .map(|_| {
                scope.spawn(move || {
                    let agent: ureq::Agent = ureq::Agent::config_builder().http_status_as_error(false).build().into();
                    let url = format!("{base}{path}");
                    let bearer = format!("Bearer {token}");
                    let mut latencies = Vec::new();
                    while Instant::now() < deadline {
                        let start = Instant::now();
                        let mut response = agent.get(&url).header("Authorization", &bearer).call().unwrap();
                        assert_eq!(response.status().as_u16(), 200, "{path}");
                        let body = response.body_mut().with_config().limit(1 << 24).read_to_vec().unwrap();
                        std::hint::black_box(body);
                        latencies.push(start.elapsed());
                    }
                    latencies
                })
            })
            .collect();
        workers.into_iter().flat_map(|worker| worker.join().unwrap()).collect()
    });
    latencies.sort_unstable();
    let at = |percent: usize| latencies[(latencies.len() * percent / 100).min(latencies.len() - 1)].as_secs_f64() * 1000.0;
    Row { requests: latencies.len(), throughput: latencies.len() as f64 / duration.as_secs_f64(), p50_ms: at(50), p99_ms: at(99) }
}

fn main() {
    // `cargo bench` passes `--bench`; this harness takes no arguments.
    let seconds = env_number("UMBRA_BENCH_SECS", 3);
    let versions = usize::try_from(env_number("UMBRA_BENCH_VERSIONS", 10_000)).unwrap();
    let set = |variable: &str| std::env::var(variable).is_ok_and(|value| !value.is_empty());
    let mut engines = vec![Engine::Sqlite];
    if set(support::POSTGRES_ENV) {
        engines.push(Engine::Postgres);
        if set(support::S3_ENV) {
            engines.push(Engine::PostgresS3);
        } else {
            eprintln!("PostgreSQL with S3 blobs skipped: {} is not set", support::S3_ENV);
        }
    } else {
        eprintln!("PostgreSQL skipped: {} is not set", support::POSTGRES_ENV);
    }
    for engine in engines {
        let server = Server::start(engine);
        let producer = server.create_org("acme");
        let consumer = server.create_org("globex");
        seed(&server, &producer, versions);
        let blob = json!({"padding": "x".repeat(100 * 1024 - 16)}).to_string();
        let extra = json!({"policy": {"visibility": {"type": "public"}, "granularity": {}, "purposes": []}});
        assert_eq!(server.publish(&producer, "acme/report", "1.0.0", "report", blob.as_bytes(), extra).status, 201);
        println!("\n{engine:?}, {versions} versions, {seconds} s per row; ratio = throughput / health's at the same clients");
        println!("{:<34} {:>7} {:>9} {:>10} {:>8} {:>8} {:>7}", "request", "clients", "requests", "req/s", "p50 ms", "p99 ms", "ratio");
        let scenarios = [
            ("health (baseline)", "/api/health".to_owned()),
            ("manifest GET", "/api/artifacts/acme/b042/versions/1.0.7".to_owned()),
            ("100 kB blob pull", "/api/artifacts/acme/report/versions/1.0.0/pull".to_owned()),
            ("search achieves (fastened ?s)", "/api/search?achieves=%28fastened%20%3Fs%29".to_owned()),
            ("search text (100 hits)", "/api/search?q=word42".to_owned()),
        ];
        let duration = Duration::from_secs(seconds);
        let mut baseline = [0.0; 3];
        let only = std::env::var("UMBRA_BENCH_ONLY").unwrap_or_default();
        for (name, path) in scenarios.iter().filter(|(name, path)| path == "/api/health" || name.contains(only.as_str())) {
            for (slot, clients) in [1, 16, 64].into_iter().enumerate() {
                let row = load(&server.base, &consumer, path, clients, duration);
                if path == "/api/health" {
                    baseline[slot] = row.throughput;
                }
                let ratio = row.throughput / baseline[slot];
                println!(
                    "{name:<34} {clients:>7} {:>9} {:>10.0} {:>8.2} {:>8.2} {ratio:>7.2}",
                    row.requests, row.throughput, row.p50_ms, row.p99_ms
                );
            }
        }
        let mut publish_ms: Vec<f64> = (0..20)
            .map(|i| {
                let body = support::fallback_chain_tree(333, i);
                let start = Instant::now();
                let answer = server.publish(&producer, "acme/big", &format!("1.0.{i}"), "tree", &body, json!({}));
                assert_eq!(answer.status, 201, "{}", answer.text());
                start.elapsed().as_secs_f64() * 1000.0
            })
            .collect();
        publish_ms.sort_by(f64::total_cmp);
        println!(
            "publish of a 1,000-node tree (upload + validation + commit), 20 runs: median {:.1} ms, max {:.1} ms",
            publish_ms[10], publish_ms[19]
        );
    }
}
