//! The World Wide Lab store's server (thesis §4.1.3–4.1.4, §4.3): an axum HTTP API over the
//! index (SQLite embedded, or PostgreSQL shared by stateless replicas) and content-addressed
//! blobs (a directory, or an S3-compatible bucket). Publish validation is the engine's document check; every access decision
//! is [`umbra_store::decide`]; the OpenAPI 3.1 document is generated from the handlers and served
//! at `/api/openapi.json`.

mod access_log;
mod auth;
mod blobs;
mod cache;
pub mod db;
mod error;
pub mod repo;
mod routes;

use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use anyhow::{Context as _, Result};
use axum::Router;
use axum::extract::DefaultBodyLimit;
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use tower_http::limit::RequestBodyLimitLayer;
use tower_http::timeout::TimeoutLayer;
use umbra_engine::Limits;

pub use auth::{MAX_TOKEN_LIFETIME_SECS, hash_token, new_token};
pub use blobs::{BlobLocation, BlobStore};
pub use db::{Backend, Db};
pub use error::ApiError;
pub use routes::{openapi, routes_of};

/// Where the store keeps its index and blobs.
#[derive(Clone, Debug)]
pub enum Location {
    /// Embedded: `DIR/store.db` (SQLite) and `DIR/blobs/`.
    DataDir(PathBuf),
    /// At scale: a PostgreSQL URL and a blob store every replica shares (a directory or an
    /// S3-compatible bucket).
    Database {
        /// `postgres://…`.
        url: String,
        /// The shared blobs.
        blobs: BlobLocation,
    },
}

impl Location {
    /// The database URL and blob location.
    fn resolve(&self) -> Result<(String, BlobLocation)> {
        match self {
            Self::DataDir(dir) => {
                std::fs::create_dir_all(dir).with_context(|| format!("cannot create the data directory {}", dir.display()))?;
                let dir = dir.canonicalize().with_context(|| format!("cannot resolve {}", dir.display()))?;
                let db = dir.join("store.db");
                let path = db.to_str().with_context(|| format!("the data directory {} is not UTF-8", dir.display()))?;
                Ok((format!("sqlite://{path}?mode=rwc"), BlobLocation::Directory(dir.join("blobs"))))
            }
            Self::Database { url, blobs } => Ok((url.clone(), blobs.clone())),
        }
    }
}

/// The server's bounds on requests.
#[derive(Clone, Copy, Debug)]
pub struct ServerLimits {
    /// The largest request body (a blob upload); larger ones get `413` before they are read.
    pub max_body_bytes: usize,
    /// The engine's limits for reading and checking bodies.
    pub engine: Limits,
    /// How long a request may take.
    pub request_timeout: Duration,
    /// Validations (document checks) running at once; more wait.
    pub concurrent_validations: usize,
    /// Failed token attempts per client address and minute before it is refused.
    pub token_failures_per_minute: u32,
}

impl Default for ServerLimits {
    fn default() -> Self {
        Self {
            max_body_bytes: 64 * 1024 * 1024,
            engine: Limits { max_nodes: 20_000, max_tree_depth: 256, ..Limits::default() },
            request_timeout: Duration::from_mins(1),
            concurrent_validations: 2,
            token_failures_per_minute: 30,
        }
    }
}

/// The shared state of every request.
pub struct Store {
    db: Db,
    blobs: BlobStore,
    limits: ServerLimits,
    failures: auth::FailureLimiter,
    validations: Arc<tokio::sync::Semaphore>,
    abandoned_checks: std::sync::atomic::AtomicU64,
    manifests: cache::ManifestCache,
    access_log: access_log::AccessLogWriter,
}

impl Store {
    /// Opens the store at `location` (creating and migrating it).
    pub async fn open(location: &Location, limits: ServerLimits) -> Result<Arc<Self>> {
        let (url, blob_location) = location.resolve()?;
        let connections = if url.starts_with("sqlite:") { 8 } else { 16 };
        let db = Db::connect(&url, connections).await.with_context(|| format!("cannot open the store's database {}", redact(&url)))?;
        let blobs = BlobStore::open(&blob_location).await.with_context(|| format!("cannot open the blob store {blob_location}"))?;
        let access_log = access_log::AccessLogWriter::start(db.clone());
        Ok(Arc::new(Self {
            access_log,
            db,
            blobs,
            limits,
            failures: auth::FailureLimiter::new(limits.token_failures_per_minute, Duration::from_mins(1)),
            abandoned_checks: std::sync::atomic::AtomicU64::new(0),
            validations: Arc::new(tokio::sync::Semaphore::new(limits.concurrent_validations.max(1))),
            // About 2 kB each: ~200 MB at most.
            manifests: cache::ManifestCache::new(100_000),
        }))
    }

    /// The index.
    pub fn db(&self) -> &Db {
        &self.db
    }

    /// How many publish checks were stopped because their request was gone (timed out or
    /// disconnected) before they finished.
    pub fn abandoned_checks(&self) -> u64 {
        self.abandoned_checks.load(std::sync::atomic::Ordering::Relaxed)
    }

    /// The blobs.
    pub fn blobs(&self) -> &BlobStore {
        &self.blobs
    }

    /// Creates organisation `org` with an owner member `owner`; returns the owner's token
    /// (shown once). Errors if the organisation exists.
    pub async fn create_org(&self, org: &str, owner: &str) -> Result<String> {
        self.create_org_if_new(org, owner).await?.with_context(|| format!("organisation `{org}` exists already"))
    }

    /// [`Self::create_org`], with `None` if the organisation exists.
    pub async fn create_org_if_new(&self, org: &str, owner: &str) -> Result<Option<String>> {
        umbra_store::OrgName::new(org)?;
        umbra_store::names::check_segment("member", owner)?;
        let (token, hash) = new_token()?;
        let expires = db::now_ms().saturating_add(i64::try_from(MAX_TOKEN_LIFETIME_SECS * 1000).unwrap_or(i64::MAX));
        Ok(self.db.create_org(org, owner, &hash, expires).await?.map(|_| token))
    }
}

/// A database URL without its password, for messages.
fn redact(url: &str) -> String {
    match (url.find("://"), url.rfind('@')) {
        (Some(scheme), Some(at)) if at > scheme => format!("{}://…@{}", &url[..scheme], &url[at + 1..]),
        _ => url.to_owned(),
    }
}

/// The router: the API's routes with body limits, timeouts, and problem details for every error.
pub fn app(store: Arc<Store>) -> Router {
    let limits = store.limits;
    let (router, api) = routes::router(store);
    router
        .route("/api/openapi.json", axum::routing::get(move || std::future::ready(axum::Json(api.clone()))))
        .layer(DefaultBodyLimit::max(limits.max_body_bytes))
        .layer(RequestBodyLimitLayer::new(limits.max_body_bytes))
        .layer(TimeoutLayer::with_status_code(StatusCode::REQUEST_TIMEOUT, limits.request_timeout))
        // Outermost, so the answers of the layers above become problem details too.
        .layer(axum::middleware::map_response(problem_for_plain_errors))
}

/// Rewrites error answers made outside the handlers (unknown route, wrong method, body too
/// large, timeout, a path that does not decode) as problem details; a layer for any router that
/// answers with them (`axum::middleware::map_response`).
pub async fn problem_for_plain_errors(response: Response) -> Response {
    let status = response.status();
    let is_problem =
        response.headers().get(header::CONTENT_TYPE).is_some_and(|value| value.as_bytes().starts_with(b"application/problem+json"));
    if !(status.is_client_error() || status.is_server_error()) || is_problem {
        return response;
    }
    let (slug, detail) = match status {
        StatusCode::NOT_FOUND => ("not-found", "no such route (see /api/openapi.json)".to_owned()),
        StatusCode::METHOD_NOT_ALLOWED => ("method-not-allowed", "the route does not take this method (see /api/openapi.json)".to_owned()),
        StatusCode::PAYLOAD_TOO_LARGE => ("body-too-large", "the request body is larger than the store accepts".to_owned()),
        StatusCode::REQUEST_TIMEOUT => ("timeout", "the request took longer than the store allows".to_owned()),
        _ => {
            let bytes = axum::body::to_bytes(response.into_body(), 4096).await.unwrap_or_default();
            ("bad-request", String::from_utf8_lossy(&bytes).into_owned())
        }
    };
    ApiError::new(status, slug, detail).into_response()
}

/// Serves the store on `addr` until Ctrl-C or SIGTERM; `ready` is called with the bound address.
pub async fn serve(store: Arc<Store>, addr: SocketAddr, ready: impl FnOnce(SocketAddr)) -> Result<()> {
    let listener = tokio::net::TcpListener::bind(addr).await.with_context(|| format!("cannot listen on {addr}"))?;
    ready(listener.local_addr()?);
    let app = app(store).into_make_service_with_connect_info::<SocketAddr>();
    axum::serve(listener, app).with_graceful_shutdown(shutdown_signal()).await.context("the server failed")?;
    Ok(())
}

/// Resolves on Ctrl-C or SIGTERM: the graceful-shutdown signal of every server of the project.
pub async fn shutdown_signal() {
    let interrupt = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let terminate = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut signal) => {
                signal.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let terminate = std::future::pending::<()>();
    tokio::select! {
        () = interrupt => {}
        () = terminate => {}
    }
}
