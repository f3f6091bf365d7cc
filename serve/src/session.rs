//! The local user's session: an organisation ([`crate::LOCAL_ORG`]) and an owner token created on
//! first start and kept in `DATA/owner-token` (mode 0600), handed by `GET /api/session` to the
//! studio served from the same origin — only to a browser on this machine (a loopback peer
//! that addressed the server by a loopback name, so a page elsewhere that rebinds a name to
//! 127.0.0.1 gets nothing either).

use std::net::SocketAddr;
use std::path::Path;
use std::sync::Arc;

use anyhow::{Context as _, Result};
use axum::extract::{ConnectInfo, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::{Json, Router};
use serde::Serialize;
use umbra_store::Role;
use umbra_store_server::{MAX_TOKEN_LIFETIME_SECS, Store, hash_token, new_token};

use crate::{LOCAL_ORG, Served};

/// The file the owner token is kept in.
const TOKEN_FILE: &str = "owner-token";

/// What the studio learns about the server it was served by.
#[derive(Clone, Debug, Serialize)]
pub struct Session {
    /// The local organisation.
    pub org: String,
    /// Its owner's token.
    pub token: String,
    /// The cells runs may use.
    pub cells: Vec<String>,
}

/// The local owner token, and `true` if the organisation was created now. An existing
/// organisation whose token file is missing or no longer valid gets a new owner member, so a
/// restart never locks the local user out.
pub async fn local_owner_token(store: &Store, data: &Path) -> Result<(String, bool)> {
    let file = data.join(TOKEN_FILE);
    if let Some(token) = store.create_org_if_new(LOCAL_ORG, "owner").await? {
        write_token(&file, &token)?;
        return Ok((token, true));
    }
    if let Ok(text) = std::fs::read_to_string(&file) {
        let token = text.trim().to_owned();
        let valid = store.db().token_by_hash(&hash_token(&token)).await?.is_some_and(|record| {
            record.revoked_ms.is_none() && record.expires_ms > umbra_store_server::db::now_ms() && record.org == LOCAL_ORG
        });
        if valid {
            return Ok((token, false));
        }
    }
    let (token, hash) = new_token()?;
    let now = umbra_store_server::db::now_ms();
    let expires = now.saturating_add(i64::try_from(MAX_TOKEN_LIFETIME_SECS * 1000).unwrap_or(i64::MAX));
    store
        .db()
        .add_member(LOCAL_ORG, &format!("owner-{now}"), Role::Owner, &hash, expires)
        .await?
        .context("a new owner member of the local organisation exists already")?;
    write_token(&file, &token)?;
    Ok((token, false))
}

fn write_token(file: &Path, token: &str) -> Result<()> {
    let temporary = file.with_extension("tmp");
    std::fs::write(&temporary, format!("{token}\n")).with_context(|| format!("cannot write {}", temporary.display()))?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt as _;
        std::fs::set_permissions(&temporary, std::fs::Permissions::from_mode(0o600))?;
    }
    std::fs::rename(&temporary, file).with_context(|| format!("cannot write {}", file.display()))?;
    Ok(())
}

/// `GET /api/session`.
pub fn routes(served: Arc<Served>) -> Router {
    Router::new().route("/api/session", get(session)).with_state(served)
}

async fn session(State(served): State<Arc<Served>>, ConnectInfo(peer): ConnectInfo<SocketAddr>, headers: HeaderMap) -> Response {
    let local_peer = peer.ip().is_loopback();
    if !local_peer || !addressed_by_loopback_name(&headers) {
        return (StatusCode::NOT_FOUND, "the session is only handed to a browser on this machine").into_response();
    }
    let cells = umbra_cells::cell_entries().iter().map(|entry| entry.info().name.to_string()).collect();
    let mut response = Json(Session { org: LOCAL_ORG.to_owned(), token: served.token.clone(), cells }).into_response();
    response.headers_mut().insert(header::CACHE_CONTROL, HeaderValue::from_static("no-store"));
    response
}

/// `true` if the `Host` header names a loopback host (`127.0.0.1`, `localhost`, `[::1]`).
fn addressed_by_loopback_name(headers: &HeaderMap) -> bool {
    let Some(host) = headers.get(header::HOST).and_then(|value| value.to_str().ok()) else { return false };
    let name = match host.strip_prefix('[') {
        Some(rest) => rest.split(']').next().unwrap_or_default(),
        None => host.rsplit_once(':').map_or(host, |(name, _)| name),
    };
    matches!(name, "127.0.0.1" | "localhost" | "::1")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_loopback_names_count_as_this_machine() {
        let with_host = |host: &str| {
            let mut headers = HeaderMap::new();
            headers.insert(header::HOST, HeaderValue::from_str(host).unwrap_or(HeaderValue::from_static("")));
            addressed_by_loopback_name(&headers)
        };
        assert!(with_host("127.0.0.1:8080") && with_host("localhost:8080") && with_host("[::1]:8080") && with_host("localhost"));
        assert!(!with_host("evil.example:8080") && !with_host("127.0.0.1.evil.example") && !with_host("192.168.1.4:8080"));
        assert!(!addressed_by_loopback_name(&HeaderMap::new()));
    }
}
