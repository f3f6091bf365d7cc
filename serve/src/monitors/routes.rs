//! The monitors API (see the module above), with hooks: `POST …/{id}/hooks` sets a breakpoint
//! or a status the node returns instead of running ([`MonitorHook`]), `DELETE …/hooks/{uid}`
//! removes it, `POST …/{id}/unlock` releases a node waiting at its breakpoint. Attaching,
//! detaching and hooks need the local owner's token, since a monitor reaches into whatever network the server is on; reading a monitor's
//! updates needs it too, since the process's blackboard may hold anything. Errors are problem
//! details.

use std::sync::Arc;
use std::time::Duration;

use axum::extract::rejection::JsonRejection;
use axum::extract::{Path, Query, State};
use axum::http::{HeaderMap, StatusCode};
use axum::routing::{get, post};
use axum::{Json, Router};
use umbra_engine::format::monitored::{MonitorHook, MonitorUpdate, UnlockRequest};
use umbra_store_server::ApiError;

use super::{AttachError, Command};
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
    /// Send the tree XML too (the first request of a studio).
    #[serde(default)]
    tree: bool,
}

/// The monitors routes.
pub fn routes(served: Arc<Served>) -> Router {
    Router::new()
        .route("/api/monitors", post(attach))
        .route("/api/monitors/{id}", axum::routing::delete(detach))
        .route("/api/monitors/{id}/updates", get(updates))
        .route("/api/monitors/{id}/hooks", post(set_hook))
        .route("/api/monitors/{id}/hooks/{uid}", axum::routing::delete(remove_hook))
        .route("/api/monitors/{id}/unlock", post(unlock))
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
            let update = monitor.update(0, Duration::ZERO, false).await;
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
    let monitor = monitor_of(&served, &id)?;
    let wait = Duration::from_millis(query.wait_msec).min(MAX_WAIT);
    Ok(Json(monitor.update(query.after, wait, query.tree).await))
}

async fn detach(State(served): State<Arc<Served>>, headers: HeaderMap, Path(id): Path<String>) -> Result<StatusCode, ApiError> {
    crate::runs::require_owner(&served, &headers)?;
    if served.monitors.detach(&id) { Ok(StatusCode::NO_CONTENT) } else { Err(ApiError::not_found(&format!("monitor `{id}`"))) }
}

fn monitor_of(served: &Served, id: &str) -> Result<Arc<super::Monitor>, ApiError> {
    served.monitors.get(id).ok_or_else(|| ApiError::not_found(&format!("monitor `{id}`")))
}

/// Has the process do `command`; its refusal is a `409` with its reason.
async fn command(served: &Served, headers: &HeaderMap, id: &str, command: Command) -> Result<StatusCode, ApiError> {
    crate::runs::require_owner(served, headers)?;
    let monitor = monitor_of(served, id)?;
    monitor.command(command).await.map(|()| StatusCode::NO_CONTENT).map_err(ApiError::conflict)
}

async fn set_hook(
    State(served): State<Arc<Served>>,
    headers: HeaderMap,
    Path(id): Path<String>,
    hook: Result<Json<MonitorHook>, JsonRejection>,
) -> Result<StatusCode, ApiError> {
    let Json(hook) = hook.map_err(|rejection| ApiError::new(rejection.status(), "bad-request", rejection.body_text()))?;
    command(&served, &headers, &id, Command::SetHook(hook)).await
}

async fn remove_hook(
    State(served): State<Arc<Served>>,
    headers: HeaderMap,
    Path((id, uid)): Path<(String, u16)>,
) -> Result<StatusCode, ApiError> {
    command(&served, &headers, &id, Command::RemoveHook(uid)).await
}

async fn unlock(
    State(served): State<Arc<Served>>,
    headers: HeaderMap,
    Path(id): Path<String>,
    request: Result<Json<UnlockRequest>, JsonRejection>,
) -> Result<StatusCode, ApiError> {
    let Json(request) = request.map_err(|rejection| ApiError::new(rejection.status(), "bad-request", rejection.body_text()))?;
    command(&served, &headers, &id, Command::Unlock(request)).await
}
