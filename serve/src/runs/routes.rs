//! The runs API: `POST /api/runs` starts one, `GET /api/runs[/{id}]` reports them,
//! `DELETE /api/runs/{id}` stops one, `GET /api/runs/{id}/recording.rrd` downloads its
//! recording, `GET /api/runs/{id}/entities` lists what it logged, and
//! `POST /api/runs/{id}/publish` publishes the recording to the store with the run's provenance.
//! Starting, stopping and publishing need the local owner's token; errors are problem details.

use std::sync::Arc;

use axum::extract::rejection::JsonRejection;
use axum::extract::{DefaultBodyLimit, Path, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use umbra_cells::remote::{PublishRunRequest, RunInfo, RunRequest};
use umbra_store::api::PublishRequest;
use umbra_store::{ArtifactKind, Policy, VersionRef};
use umbra_store_server::ApiError;

use super::StartError;
use crate::Served;

/// The largest run request (a document of the engine's largest size, as JSON).
const MAX_REQUEST_BYTES: usize = 32 << 20;

/// The runs routes.
pub fn routes(served: Arc<Served>) -> Router {
    Router::new()
        .route("/api/runs", post(start).get(list))
        .route("/api/runs/{id}", get(one).delete(stop))
        .route("/api/runs/{id}/recording.rrd", get(recording))
        .route("/api/runs/{id}/entities", get(entities))
        .route("/api/runs/{id}/publish", post(publish))
        .layer(DefaultBodyLimit::max(MAX_REQUEST_BYTES))
        .layer(axum::middleware::map_response(umbra_store_server::problem_for_plain_errors))
        .with_state(served)
}

/// `http://host:port` of the request, for absolute links.
fn origin(headers: &HeaderMap) -> String {
    let host = headers.get(header::HOST).and_then(|value| value.to_str().ok()).unwrap_or("127.0.0.1");
    format!("http://{host}")
}

/// `401` unless the request carries the local owner's token.
pub(crate) fn require_owner(served: &Served, headers: &HeaderMap) -> Result<(), ApiError> {
    let bearer = headers.get(header::AUTHORIZATION).and_then(|value| value.to_str().ok()).and_then(|value| value.strip_prefix("Bearer "));
    match bearer {
        Some(token) if umbra_store_server::hash_token(token) == umbra_store_server::hash_token(&served.token) => Ok(()),
        Some(_) => Err(ApiError::unauthorized("runs and monitors need the local owner's token (GET /api/session gives it to the studio)")),
        None => Err(ApiError::unauthorized("runs and monitors need `Authorization: Bearer` with the local owner's token")),
    }
}

fn run_of(served: &Served, id: &str) -> Result<Arc<super::Run>, ApiError> {
    served.runs.get(id).ok_or_else(|| ApiError::not_found(&format!("run `{id}`")))
}

async fn start(
    State(served): State<Arc<Served>>,
    headers: HeaderMap,
    request: Result<Json<RunRequest>, JsonRejection>,
) -> Result<(StatusCode, Json<RunInfo>), ApiError> {
    require_owner(&served, &headers)?;
    let Json(request) = request.map_err(|rejection| ApiError::new(rejection.status(), "bad-request", rejection.body_text()))?;
    let starting = Arc::clone(&served);
    let started = tokio::task::spawn_blocking(move || starting.runs.start(&request)).await.map_err(|error| ApiError::internal(&error))?;
    match started {
        Ok(run) => Ok((StatusCode::CREATED, Json(run.info(&origin(&headers))))),
        Err(StartError::Invalid { message, problems }) => {
            let mut error = ApiError::unprocessable(message);
            if !problems.is_empty() {
                error.slug = "compile-failed";
                error.diagnostics = Some(serde_json::json!({ "problems": problems }));
            }
            Err(error)
        }
        Err(StartError::Busy(message)) => Err(ApiError::new(StatusCode::TOO_MANY_REQUESTS, "too-many-runs", message)),
        Err(StartError::Internal(message)) => Err(ApiError::internal(&message)),
    }
}

async fn list(State(served): State<Arc<Served>>, headers: HeaderMap) -> Json<Vec<RunInfo>> {
    let origin = origin(&headers);
    Json(served.runs.list().iter().map(|run| run.info(&origin)).collect())
}

async fn one(State(served): State<Arc<Served>>, headers: HeaderMap, Path(id): Path<String>) -> Result<Json<RunInfo>, ApiError> {
    Ok(Json(run_of(&served, &id)?.info(&origin(&headers))))
}

async fn stop(
    State(served): State<Arc<Served>>,
    headers: HeaderMap,
    Path(id): Path<String>,
) -> Result<(StatusCode, Json<RunInfo>), ApiError> {
    require_owner(&served, &headers)?;
    let run = run_of(&served, &id)?;
    run.stop();
    Ok((StatusCode::ACCEPTED, Json(run.info(&origin(&headers)))))
}

async fn entities(State(served): State<Arc<Served>>, Path(id): Path<String>) -> Result<Json<serde_json::Value>, ApiError> {
    Ok(Json(run_of(&served, &id)?.entities()))
}

async fn recording(State(served): State<Arc<Served>>, Path(id): Path<String>) -> Result<Response, ApiError> {
    let bytes = recording_bytes(&served, &id).await?;
    let mut response = bytes.into_response();
    let headers = response.headers_mut();
    headers.insert(header::CONTENT_TYPE, HeaderValue::from_static("application/octet-stream"));
    if let Ok(disposition) = HeaderValue::from_str(&format!("attachment; filename=\"{id}.rrd\"")) {
        headers.insert(header::CONTENT_DISPOSITION, disposition);
    }
    Ok(response)
}

/// The bytes of an ended run's recording (`409` while it runs).
async fn recording_bytes(served: &Served, id: &str) -> Result<Vec<u8>, ApiError> {
    let run = run_of(served, id)?;
    let Some(path) = run.recording().map(std::path::Path::to_owned) else {
        return Err(ApiError::conflict(format!("run `{id}` is still running; its recording is complete once it ends (DELETE stops it)")));
    };
    tokio::fs::read(&path).await.map_err(|error| ApiError::internal(&format!("cannot read {}: {error}", path.display())))
}

/// Uploads the recording and publishes it through the store's own routes (its validation and
/// policies), as the caller, with the run's provenance; answers with the store's answer.
async fn publish(
    State(served): State<Arc<Served>>,
    headers: HeaderMap,
    Path(id): Path<String>,
    request: Result<Json<PublishRunRequest>, JsonRejection>,
) -> Result<Response, ApiError> {
    require_owner(&served, &headers)?;
    let Json(request) = request.map_err(|rejection| ApiError::new(rejection.status(), "bad-request", rejection.body_text()))?;
    let target: VersionRef = request.artifact.parse().map_err(|error: umbra_store::NameError| ApiError::bad_request(error.to_string()))?;
    let policy: Option<Policy> = request
        .policy
        .map(serde_json::from_value)
        .transpose()
        .map_err(|error| ApiError::bad_request(format!("`policy` is not a store policy: {error}")))?;
    let run = run_of(&served, &id)?;
    let bytes = recording_bytes(&served, &id).await?;
    let info = run.info("");
    let publish = PublishRequest {
        kind: ArtifactKind::Recording,
        digest: String::new(),
        description: if request.description.is_empty() {
            format!("Simulation of the {} cell, seed {}, {} ticks", info.cell, info.seed, info.ticks)
        } else {
            request.description
        },
        tags: vec!["recording".to_owned(), info.cell],
        licence: None,
        dependencies: Vec::new(),
        derived_from: run.tree_version().map(str::to_owned).into_iter().collect(),
        learned_from: Vec::new(),
        produced_by: Some(format!("umbra {} serve", env!("CARGO_PKG_VERSION"))),
        parameters: run.parameters(),
        policy,
    };
    served.publish_to_store(&target, bytes, publish).await
}
