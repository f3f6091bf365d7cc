//! # `umbra serve`
//!
//! One native process and one URL for a user with nothing but a browser:
//! - `/` — the studio's web build (a Trunk `dist/` directory);
//! - `/api/…` — the World Wide Lab store ([`umbra_store_server`]), embedded SQLite in the data
//!   directory or the store's PostgreSQL / S3 configuration;
//! - `/api/session` — the local organisation's owner token, for the studio served from this
//!   origin on this machine only ([`session`]);
//! - `/api/runs…` — simulation runs of `umbra_cells`, each streamed live to a rerun gRPC server
//!   of its own and kept as `.rrd` ([`runs`]);
//! - `/api/monitors…` — running BehaviorTree.CPP processes watched through their Groot2
//!   publishers, for hosts on the allow-list only ([`monitors`]);
//! - `/viewer/` — rerun's own web viewer 0.36.3, whose wasm ships inside the
//!   `re_web_viewer_server` crate (nothing is downloaded), pointed at a run by `?url=`.
//!
//! On first start with an empty data directory the store gets a local organisation and is
//! seeded with the example domains and trees and a library learned from the forging cell
//! ([`seed`]).

pub mod monitors;
pub mod runs;
pub mod seed;
pub mod session;
mod viewer;

use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context as _, Result, bail};
use axum::Router;
use axum::body::Body;
use axum::http::{Request, header};
use axum::response::Response;
use umbra_store_server::{Location, ServerLimits, Store};

pub use runs::RunLimits;

/// The organisation a served store creates for its local user.
pub const LOCAL_ORG: &str = "local";

/// How `umbra serve` is set up.
#[derive(Clone, Debug)]
pub struct ServeOptions {
    /// Where to listen (default `127.0.0.1:8080`).
    pub addr: SocketAddr,
    /// The studio's web build (`index.html` and its assets).
    pub dist: PathBuf,
    /// The local state: the owner token, run recordings and, without `store`, the store itself.
    pub data: PathBuf,
    /// A store elsewhere than in `data` (PostgreSQL and shared blobs).
    pub store: Option<Location>,
    /// Bounds on simulation runs.
    pub runs: RunLimits,
    /// Where monitors may connect, and their bounds.
    pub monitors: monitors::MonitorLimits,
    /// Seed an empty store with the examples and a learned library.
    pub seed_examples: bool,
}

/// What a started server tells its caller.
#[derive(Clone, Debug)]
pub struct Started {
    /// The URL to open.
    pub url: String,
    /// The local organisation's owner token (also in `DATA/owner-token`).
    pub token: String,
    /// `true` if the store was created now (and is being seeded).
    pub created: bool,
}

/// The shared state of the served routes.
pub struct Served {
    /// The local owner token handed to the studio.
    pub token: String,
    /// Simulation runs.
    pub runs: runs::Runs,
    /// Monitors of running BT.CPP processes.
    pub monitors: monitors::Monitors,
    /// The store's router (the seeding and recording publication go through its routes).
    pub store_app: Router,
}

impl Served {
    /// One request to the store's router, in process (its validation, policies and errors),
    /// with `token`.
    pub async fn call_store(
        &self,
        method: &str,
        path: &str,
        token: &str,
        content_type: &str,
        body: Vec<u8>,
    ) -> Result<Response, umbra_store_server::ApiError> {
        use tower::ServiceExt as _;
        let request = Request::builder()
            .method(method)
            .uri(path)
            .header(header::AUTHORIZATION, format!("Bearer {token}"))
            .header(header::CONTENT_TYPE, content_type)
            .body(Body::from(body))
            .map_err(|error| umbra_store_server::ApiError::internal(&error))?;
        self.store_app.clone().oneshot(request).await.map_err(|error| umbra_store_server::ApiError::internal(&error))
    }
}

impl Served {
    /// Uploads `body` and publishes it as `target` with `request` (its digest filled in), as the
    /// local owner, through the store's routes; the store's answer to the publish, or to the
    /// upload when that failed.
    pub async fn publish_to_store(
        &self,
        target: &umbra_store::VersionRef,
        body: Vec<u8>,
        mut request: umbra_store::api::PublishRequest,
    ) -> Result<Response, umbra_store_server::ApiError> {
        let token = &self.token;
        let blobs = format!("/api/orgs/{}/blobs", target.artifact.org());
        let uploaded = self.call_store("POST", &blobs, token, "application/octet-stream", body).await?;
        if uploaded.status() != axum::http::StatusCode::CREATED {
            return Ok(uploaded);
        }
        let receipt: umbra_store::api::BlobReceipt = body_json(uploaded).await?;
        request.digest = receipt.digest;
        let body = serde_json::to_vec(&request).map_err(|error| umbra_store_server::ApiError::internal(&error))?;
        let path = umbra_store::api::version_path(&target.artifact, &target.version.to_string());
        self.call_store("PUT", &path, token, "application/json", body).await
    }
}

/// The JSON body of an answer of the store.
pub(crate) async fn body_json<T: serde::de::DeserializeOwned>(response: Response) -> Result<T, umbra_store_server::ApiError> {
    let bytes =
        axum::body::to_bytes(response.into_body(), 16 << 20).await.map_err(|error| umbra_store_server::ApiError::internal(&error))?;
    serde_json::from_slice(&bytes).map_err(|error| umbra_store_server::ApiError::internal(&error))
}

/// Opens everything and serves until Ctrl-C or SIGTERM; `ready` is called once it listens.
pub async fn serve(options: ServeOptions, ready: impl FnOnce(&Started)) -> Result<()> {
    if !options.dist.join("index.html").is_file() {
        bail!(
            "{} has no index.html: build the studio for the web first (`scripts/run.sh` does; or `trunk build --release`), or give --dist DIR",
            options.dist.display()
        );
    }
    std::fs::create_dir_all(&options.data).with_context(|| format!("cannot create the data directory {}", options.data.display()))?;
    let location = options.store.clone().unwrap_or_else(|| Location::DataDir(options.data.clone()));
    let store = Store::open(&location, ServerLimits::default()).await?;
    let (token, created) = session::local_owner_token(&store, &options.data).await?;
    let store_app = umbra_store_server::app(Arc::clone(&store));
    let runs = runs::Runs::open(&options.data.join("runs"), options.runs)?;
    let monitors = monitors::Monitors::new(options.monitors.clone());
    let served = Arc::new(Served { token: token.clone(), runs, monitors, store_app: store_app.clone() });
    if created && options.seed_examples {
        let seeding = Arc::clone(&served);
        tokio::spawn(async move {
            if let Err(error) = seed::seed(&seeding).await {
                eprintln_error(&format!("seeding the store failed: {error:#}"));
            }
        });
    }
    let app = app(&served, &options.dist, store_app)?;
    let listener = tokio::net::TcpListener::bind(options.addr).await.with_context(|| format!("cannot listen on {}", options.addr))?;
    let bound = listener.local_addr()?;
    ready(&Started { url: format!("http://{bound}/"), token, created });
    axum::serve(listener, app.into_make_service_with_connect_info::<SocketAddr>())
        .with_graceful_shutdown(umbra_store_server::shutdown_signal())
        .await
        .context("the server failed")?;
    Ok(())
}

/// The marker the served `index.html` carries, by which the studio knows that its origin is a
/// server with a store and runs (a static file server's page has none, and the studio then
/// asks nothing).
pub const SERVED_MARKER: &str = r#"<meta name="umbra-serve" content="1">"#;

/// The whole router: session, runs and viewer routes, the store's API, and the studio's files
/// (`index.html` with [`SERVED_MARKER`], for every path that is no file, as a single-page app).
pub fn app(served: &Arc<Served>, dist: &Path, store_app: Router) -> Result<Router> {
    let page = std::fs::read_to_string(dist.join("index.html")).with_context(|| format!("cannot read {}/index.html", dist.display()))?;
    let page = match page.find("</head>") {
        Some(at) => format!("{}{SERVED_MARKER}{}", &page[..at], &page[at..]),
        None => bail!("{}/index.html has no </head>; is it the studio's web build?", dist.display()),
    };
    let index = axum::routing::get(move || std::future::ready(axum::response::Html(page.clone())));
    let studio = tower_http::services::ServeDir::new(dist).fallback(index.clone());
    Ok(Router::new()
        .merge(session::routes(Arc::clone(served)))
        .merge(runs::routes(Arc::clone(served)))
        .merge(monitors::routes(Arc::clone(served)))
        .merge(viewer::routes())
        .merge(store_app)
        .route("/", index.clone())
        .route("/index.html", index)
        .fallback_service(studio))
}

pub(crate) fn eprintln_error(message: &str) {
    #[allow(clippy::print_stderr, reason = "a background task's failure has no caller to return to")]
    {
        eprintln!("umbra serve: {message}");
    }
}
