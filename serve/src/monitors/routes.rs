//! The monitors API (see the module above): attaching and detaching need the local owner's
//! token, since a monitor reaches into whatever network the server is on; reading a monitor's
//! updates needs it too, since the process's blackboard may hold anything. Errors are problem
//! details.

use std::sync::Arc;
use std::time::Duration;

use axum::extract::rejection::JsonRejection;
use axum::extract::{Path, Query, State};
use axum::http::{HeaderMap, StatusCode};
use axum::routing::{get, post};
use axum::{Json, Router};
use umbra_engine::format::monitored::MonitorUpdate;
use umbra_store_server::ApiError;

use super::AttachError;
use crate::Served;

/// The longest an update request waits for news.
const MAX_WAIT: Duration = Duration::from_secs(2);

/// `POST /api/monitors`'s body.
#[derive(serde::Deserialize)]
struct AttachRequest {
    /// `host:port` of the process's Groot2 publisher.
    address: String,
}

/// `GET …/updates`'s query.
#[derive(serde::Deserialize)]
struct UpdateQuery {
    /// The number of transitions the caller has.
    #[serde(default)]
    after: u64,
    /// How long to wait for something new (ms, at most 2,000; default 0: answer at once).
    #[serde(default)]
    wait_msec: u64,
}

/// The monitors routes.
pub fn routes(served: Arc<Served>) -> Router {
    Router::new()
        .route("/api/monitors", post(attach))
        .route("/api/monitors/{id}", axum::routing::delete(detach))
        .route("/api/monitors/{id}/updates", get(updates))
        .layer(axum::extract::DefaultBodyLimit::max(64 << 10))
        .layer(axum::middleware::map_response(umbra_store_server::problem_for_plain_errors))
        .with_state(served)
}

async fn attach(
    State(served): State<Arc<Served>>,
    headers: HeaderMap,
    request: Result<Json<AttachRequest>, JsonRejection>,
) -> Result<(StatusCode, Json<serde_json::Value>), ApiError> {
    crate::runs::require_owner(&served, &headers)?;
    let Json(request) = request.map_err(|rejection| ApiError::new(rejection.status(), "bad-request", rejection.body_text()))?;
    match served.monitors.attach(&request.address).await {
        Ok((id, monitor)) => {
            let update = monitor.update(0, Duration::ZERO).await;
            Ok((StatusCode::CREATED, Json(serde_json::json!({ "id": id, "address": update.address, "phase": update.phase }))))
        }
        Err(error @ AttachError::Address(_)) => Err(ApiError::bad_request(error.to_string())),
        Err(error @ AttachError::NotAllowed { .. }) => Err(ApiError::new(StatusCode::FORBIDDEN, "not-allowed", error.to_string())),
        Err(error @ AttachError::Busy(_)) => Err(ApiError::new(StatusCode::TOO_MANY_REQUESTS, "too-many-monitors", error.to_string())),
    }
}

async fn updates(
    State(served): State<Arc<Served>>,
    headers: HeaderMap,
    Path(id): Path<String>,
    query: Result<Query<UpdateQuery>, axum::extract::rejection::QueryRejection>,
) -> Result<Json<MonitorUpdate>, ApiError> {
    crate::runs::require_owner(&served, &headers)?;
    let Query(query) = query.map_err(|rejection| ApiError::bad_request(rejection.body_text()))?;
    let monitor = served.monitors.get(&id).ok_or_else(|| ApiError::not_found(&format!("monitor `{id}`")))?;
    let wait = Duration::from_millis(query.wait_msec).min(MAX_WAIT);
    Ok(Json(monitor.update(query.after, wait).await))
}

async fn detach(State(served): State<Arc<Served>>, headers: HeaderMap, Path(id): Path<String>) -> Result<StatusCode, ApiError> {
    crate::runs::require_owner(&served, &headers)?;
    if served.monitors.detach(&id) { Ok(StatusCode::NO_CONTENT) } else { Err(ApiError::not_found(&format!("monitor `{id}`"))) }
}
