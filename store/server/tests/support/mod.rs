//! A store server per test, on SQLite (a temporary data directory) or on the PostgreSQL server
//! that `scripts/test.sh` starts (`UMBRA_TEST_POSTGRES_URL`; each server gets a fresh database),
//! with blobs in a directory or in the local S3-compatible server the script starts
//! (`UMBRA_TEST_S3_URL`; each server gets a fresh key prefix), and a small HTTP client.

#![allow(dead_code, clippy::unwrap_used, clippy::print_stderr, missing_docs)]

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

use umbra_store_server::{BlobLocation, Location, ServerLimits, Store};

/// The environment variable naming a PostgreSQL server the tests may create databases on.
pub const POSTGRES_ENV: &str = "UMBRA_TEST_POSTGRES_URL";

/// The environment variable naming a bucket (`s3://bucket`) on the S3-compatible server the
/// test script starts; the `AWS_*` variables it exports reach it.
pub const S3_ENV: &str = "UMBRA_TEST_S3_URL";

/// Which engine a server runs on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Engine {
    /// SQLite and a blob directory (the embedded store).
    Sqlite,
    /// PostgreSQL and a blob directory.
    Postgres,
    /// PostgreSQL and an S3-compatible bucket (the scale-out store).
    PostgresS3,
}

/// The engines to run on: SQLite always; PostgreSQL, and PostgreSQL with S3 blobs, when the test
/// script started them (in CI it must have).
pub fn engines() -> Vec<Engine> {
    let mut engines = vec![Engine::Sqlite];
    if is_set(POSTGRES_ENV) {
        engines.push(Engine::Postgres);
    } else if std::env::var("CI").is_ok_and(|ci| ci == "true") {
        panic!("CI=true but {POSTGRES_ENV} is not set: scripts/test.sh starts PostgreSQL for these tests");
    } else {
        eprintln!("SKIPPING the PostgreSQL half of this test: {POSTGRES_ENV} is not set (scripts/test.sh sets it)");
    }
    if is_set(POSTGRES_ENV) && is_set(S3_ENV) {
        engines.push(Engine::PostgresS3);
    } else if std::env::var("CI").is_ok_and(|ci| ci == "true") {
        panic!("CI=true but {S3_ENV} is not set: scripts/test.sh starts a local S3 server for these tests");
    } else {
        eprintln!("SKIPPING the S3 part of this test: {S3_ENV} is not set (scripts/test.sh sets it)");
    }
    engines
}

fn is_set(variable: &str) -> bool {
    std::env::var(variable).is_ok_and(|value| !value.is_empty())
}

/// A fresh key prefix in the test bucket.
pub fn fresh_s3_prefix() -> String {
    let bucket = std::env::var(S3_ENV).unwrap();
    format!("{}/umbra-test-{}-{}", bucket.trim_end_matches('/'), std::process::id(), DATABASES.fetch_add(1, Ordering::Relaxed))
}

static DATABASES: AtomicU64 = AtomicU64::new(0);

/// A fresh PostgreSQL database on the test server; its URL.
pub fn fresh_postgres_database(runtime: &tokio::runtime::Runtime) -> String {
    let server = std::env::var(POSTGRES_ENV).unwrap();
    let name = format!("umbra_test_{}_{}", std::process::id(), DATABASES.fetch_add(1, Ordering::Relaxed));
    runtime.block_on(async {
        sqlx::any::install_default_drivers();
        let pool = sqlx::AnyPool::connect(&server).await.unwrap();
        sqlx::query(&format!("CREATE DATABASE {name}")).execute(&pool).await.unwrap();
        pool.close().await;
    });
    let (base, _) = server.rsplit_once('/').unwrap();
    format!("{base}/{name}")
}

/// A running server.
pub struct Server {
    pub engine: Engine,
    pub base: String,
    pub store: Arc<Store>,
    pub runtime: tokio::runtime::Runtime,
    pub location: Location,
    _dir: tempfile::TempDir,
}

impl Server {
    /// A server on `engine` with default limits.
    pub fn start(engine: Engine) -> Self {
        Self::start_with(engine, ServerLimits::default())
    }

    /// A server on `engine` with `limits`.
    pub fn start_with(engine: Engine, limits: ServerLimits) -> Self {
        let runtime = tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build().unwrap();
        let dir = tempfile::tempdir().unwrap();
        let location = match engine {
            Engine::Sqlite => Location::DataDir(dir.path().join("data")),
            Engine::Postgres => {
                Location::Database { url: fresh_postgres_database(&runtime), blobs: BlobLocation::Directory(dir.path().join("blobs")) }
            }
            Engine::PostgresS3 => Location::Database { url: fresh_postgres_database(&runtime), blobs: BlobLocation::S3(fresh_s3_prefix()) },
        };
        Self::start_at(engine, location, limits, runtime, dir)
    }

    /// Another server (a replica) on the same database and blobs.
    pub fn replica(&self) -> Self {
        let runtime = tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build().unwrap();
        Self::start_at(self.engine, self.location.clone(), ServerLimits::default(), runtime, tempfile::tempdir().unwrap())
    }

    fn start_at(
        engine: Engine,
        location: Location,
        limits: ServerLimits,
        runtime: tokio::runtime::Runtime,
        dir: tempfile::TempDir,
    ) -> Self {
        let store = runtime.block_on(Store::open(&location, limits)).unwrap();
        let (sender, receiver) = std::sync::mpsc::channel();
        let serving = Arc::clone(&store);
        runtime.spawn(async move {
            umbra_store_server::serve(serving, "127.0.0.1:0".parse().unwrap(), move |addr| sender.send(addr).unwrap()).await.unwrap();
        });
        let addr = receiver.recv_timeout(Duration::from_secs(30)).unwrap();
        Self { engine, base: format!("http://{addr}"), store, runtime, location, _dir: dir }
    }

    /// Creates an organisation; its owner's token.
    pub fn create_org(&self, org: &str) -> String {
        self.runtime.block_on(self.store.create_org(org, "owner")).unwrap()
    }

    /// Stores a blob directly (as an upload would).
    pub fn blobs_put(&self, bytes: &[u8]) {
        self.runtime.block_on(self.store.blobs().put(bytes.to_vec().into())).unwrap();
    }

    /// A request.
    pub fn call(&self, method: &str, path: &str, token: Option<&str>, body: Option<(&str, &[u8])>) -> Answer {
        call(&self.base, method, path, token, body)
    }

    /// Uploads `body` for `org` and publishes it as `artifact@version`; the answer.
    pub fn publish(&self, token: &str, artifact: &str, version: &str, kind: &str, body: &[u8], extra: serde_json::Value) -> Answer {
        let org = artifact.split('/').next().unwrap();
        let receipt = self.call("POST", &format!("/api/orgs/{org}/blobs"), Some(token), Some(("application/octet-stream", body)));
        if receipt.status != 201 {
            return receipt;
        }
        let digest = receipt.json()["digest"].as_str().unwrap().to_owned();
        let mut request = serde_json::json!({"kind": kind, "digest": digest});
        if let serde_json::Value::Object(extra) = extra {
            for (key, value) in extra {
                request[key] = value;
            }
        }
        let (org, name) = artifact.split_once('/').unwrap();
        self.call(
            "PUT",
            &format!("/api/artifacts/{org}/{name}/versions/{version}"),
            Some(token),
            Some(("application/json", request.to_string().as_bytes())),
        )
    }
}

/// An answer.
#[derive(Debug)]
pub struct Answer {
    pub status: u16,
    pub content_type: String,
    pub body: Vec<u8>,
}

impl Answer {
    pub fn json(&self) -> serde_json::Value {
        serde_json::from_slice(&self.body).unwrap_or_else(|error| panic!("not JSON ({error}): {}", self.text()))
    }

    pub fn text(&self) -> String {
        String::from_utf8_lossy(&self.body).into_owned()
    }
}

/// One HTTP request.
pub fn call(base: &str, method: &str, path: &str, token: Option<&str>, body: Option<(&str, &[u8])>) -> Answer {
    let agent: ureq::Agent =
        ureq::Agent::config_builder().http_status_as_error(false).timeout_global(Some(Duration::from_mins(1))).build().into();
    let url = format!("{base}{path}");
    let bearer = token.map(|token| format!("Bearer {token}"));
    let result = match (method, body) {
        ("GET", _) => {
            let mut request = agent.get(&url);
            if let Some(bearer) = &bearer {
                request = request.header("Authorization", bearer);
            }
            request.call()
        }
        ("DELETE", _) => {
            let mut request = agent.delete(&url);
            if let Some(bearer) = &bearer {
                request = request.header("Authorization", bearer);
            }
            request.call()
        }
        (method, body) => {
            let mut request = if method == "PUT" { agent.put(&url) } else { agent.post(&url) };
            if let Some(bearer) = &bearer {
                request = request.header("Authorization", bearer);
            }
            let (content_type, bytes) = body.unwrap_or(("application/json", b"{}"));
            request.content_type(content_type).send(bytes)
        }
    };
    let mut response = result.unwrap_or_else(|error| panic!("{method} {path}: {error}"));
    let content_type = response.headers().get("content-type").and_then(|v| v.to_str().ok()).unwrap_or_default().to_owned();
    let status = response.status().as_u16();
    let body = response.body_mut().with_config().limit(1 << 28).read_to_vec().unwrap();
    Answer { status, content_type, body }
}

/// A small valid PDDL domain whose description word is `word`.
pub fn domain(word: &str) -> Vec<u8> {
    format!(
        "(define (domain d{word}) (:requirements :strips :typing) (:types screw) (:predicates (fastened ?s - screw) (placed ?s - screw))\n\
         (:action fasten-{word} :parameters (?s - screw) :precondition (placed ?s) :effect (fastened ?s)))"
    )
    .into_bytes()
}

/// A tree of `3 * fallbacks + 1` nodes: a sequence of fallbacks, each a condition on its own atom
/// and an action (no domain, so the check is structure and guard satisfiability over the
/// guards); `seed` makes its atoms, and so its bytes, distinct.
pub fn fallback_chain_tree(fallbacks: usize, seed: usize) -> Vec<u8> {
    let mut nodes = Vec::new();
    let mut children = Vec::new();
    for i in 0..fallbacks {
        let (condition, action, fallback) = (3 * i, 3 * i + 1, 3 * i + 2);
        nodes.push(serde_json::json!({"id": condition, "kind": {"type": "condition", "formula": format!("(done{seed}x{i})")}}));
        nodes.push(serde_json::json!({"id": action, "kind": {"type": "action", "name": format!("step{i}"), "args": []}}));
        nodes.push(serde_json::json!({"id": fallback, "kind": {"type": "fallback", "mode": "memory"}, "children": [condition, action]}));
        children.push(fallback);
    }
    let root = 3 * fallbacks;
    nodes.push(serde_json::json!({"id": root, "kind": {"type": "sequence", "mode": "memory"}, "children": children}));
    let document = serde_json::json!({"format": "umbra-tree", "format_version": 1, "main_tree": "Big", "trees": {"Big": {"root": root, "nodes": nodes}}});
    serde_json::to_vec(&document).unwrap()
}
