//! Organisations' members and tokens, and who-am-I.

use axum::Json;
use axum::extract::rejection::JsonRejection;
use axum::extract::{Path, State as StateOf};
use axum::http::StatusCode;
use umbra_store::Principal;
use umbra_store::api::{AddMemberRequest, CreateTokenRequest, Problem, TokenCreated, WhoAmI};
use umbra_store::names::check_segment;
use umbra_store::policy::{Role, Scope};

use super::{Caller, State, org_name};
use crate::auth::{MAX_TOKEN_LIFETIME_SECS, new_token};
use crate::db::now_ms;
use crate::error::ApiError;

fn expiry(secs: Option<u64>) -> Result<i64, ApiError> {
    let secs = secs.unwrap_or(MAX_TOKEN_LIFETIME_SECS);
    if secs == 0 || secs > MAX_TOKEN_LIFETIME_SECS {
        return Err(ApiError::bad_request(format!("expires_in_secs must be between 1 and {MAX_TOKEN_LIFETIME_SECS}")));
    }
    Ok(now_ms().saturating_add(i64::try_from(secs * 1000).unwrap_or(i64::MAX)))
}

/// Adds a member to the organisation (owners only); answers with the member's first token
/// (`publish` for maintainers and owners, `read` for readers), shown once.
#[utoipa::path(post, path = "/api/orgs/{org}/members", tag = "organisations",
    params(("org" = String, Path)), request_body = AddMemberRequest,
    responses((status = 201, body = TokenCreated), (status = 400, body = Problem), (status = 401, body = Problem), (status = 403, body = Problem), (status = 404, body = Problem), (status = 409, body = Problem)),
    security(("token" = [])))]
pub(super) async fn add_member(
    StateOf(store): StateOf<State>,
    caller: Caller,
    Path(org): Path<String>,
    request: Result<Json<AddMemberRequest>, JsonRejection>,
) -> Result<(StatusCode, Json<TokenCreated>), ApiError> {
    let org = org_name(&org)?;
    match caller.principal.org() {
        None => return Err(ApiError::unauthorized("adding members needs an owner's token")),
        Some(own) if *own != org => return Err(ApiError::not_found(&format!("organisation `{org}`"))),
        Some(_) if !caller.principal.may_act_for(&org, Role::Owner, true) => {
            return Err(ApiError::forbidden("only owners with a publish token add members"));
        }
        Some(_) => {}
    }
    let Json(request) = request?;
    check_segment("member", &request.member).map_err(|error| ApiError::bad_request(error.to_string()))?;
    let (token, hash) = new_token().map_err(|error| ApiError::internal(&error))?;
    let expires_at_ms = expiry(None)?;
    let Some(id) = store.db.add_member(org.as_str(), &request.member, request.role, &hash, expires_at_ms).await? else {
        return Err(ApiError::conflict(format!("`{}` is a member of `{org}` already", request.member)));
    };
    let scope = if request.role >= Role::Maintainer { Scope::Publish } else { Scope::Read };
    Ok((StatusCode::CREATED, Json(TokenCreated { id, token, holder: format!("{org}/{}", request.member), scope, expires_at_ms })))
}

/// Creates another token for the caller's own membership (a `read` token cannot create a
/// `publish` one).
#[utoipa::path(post, path = "/api/tokens", tag = "organisations", request_body = CreateTokenRequest,
    responses((status = 201, body = TokenCreated), (status = 400, body = Problem), (status = 401, body = Problem), (status = 403, body = Problem)),
    security(("token" = [])))]
pub(super) async fn create_token(
    StateOf(store): StateOf<State>,
    caller: Caller,
    request: Result<Json<CreateTokenRequest>, JsonRejection>,
) -> Result<(StatusCode, Json<TokenCreated>), ApiError> {
    let (Principal::Member { scope, .. }, Some((_, member_id))) = (&caller.principal, caller.token) else {
        return Err(ApiError::unauthorized("creating a token needs a token"));
    };
    let Json(request) = request?;
    if request.scope > *scope {
        return Err(ApiError::forbidden("a read token cannot create a publish token"));
    }
    if request.label.len() > 256 || request.label.chars().any(char::is_control) {
        return Err(ApiError::bad_request("the label must be at most 256 bytes without control characters"));
    }
    let expires_at_ms = expiry(request.expires_in_secs)?;
    let (token, hash) = new_token().map_err(|error| ApiError::internal(&error))?;
    let id = store.db.create_token(member_id, &hash, request.scope, &request.label, expires_at_ms).await?;
    Ok((
        StatusCode::CREATED,
        Json(TokenCreated { id, token, holder: caller.principal.display_name(), scope: request.scope, expires_at_ms }),
    ))
}

/// Revokes a token: one's own, or (owners) any token of the organisation.
#[utoipa::path(delete, path = "/api/tokens/{id}", tag = "organisations", params(("id" = i64, Path)),
    responses((status = 204), (status = 400, body = Problem), (status = 401, body = Problem), (status = 404, body = Problem)),
    security(("token" = [])))]
pub(super) async fn revoke_token(StateOf(store): StateOf<State>, caller: Caller, Path(id): Path<String>) -> Result<StatusCode, ApiError> {
    let Some((_, member_id)) = caller.token else { return Err(ApiError::unauthorized("revoking a token needs a token")) };
    let id: i64 =
        id.parse().map_err(|_| ApiError::bad_request(format!("`{}` is not a token id (expected an integer)", id.escape_debug())))?;
    let not_found = || ApiError::not_found(&format!("token {id}"));
    let target = store.db.token_by_id(id).await?.ok_or_else(not_found)?;
    let own = target.member_id == member_id;
    let owner_of_org = caller.principal.org().is_some_and(|org| org.as_str() == target.org)
        && caller.principal.may_act_for(caller.principal.org().ok_or_else(not_found)?, Role::Owner, true);
    if !own && !owner_of_org {
        return Err(not_found());
    }
    store.db.revoke_token(id).await?;
    Ok(StatusCode::NO_CONTENT)
}

/// Who the caller is.
#[utoipa::path(get, path = "/api/whoami", tag = "organisations",
    responses((status = 200, body = WhoAmI), (status = 401, body = Problem)), security((), ("token" = [])))]
pub(super) async fn whoami(caller: Caller) -> Json<WhoAmI> {
    let (role, scope) = match &caller.principal {
        Principal::Anonymous => (None, None),
        Principal::Member { role, scope, .. } => (Some(*role), Some(*scope)),
    };
    Json(WhoAmI { principal: caller.principal.display_name(), role, scope })
}

/// Liveness for load balancers: `ok` once the index answers.
#[utoipa::path(get, path = "/api/health", tag = "meta", responses((status = 200, body = String), (status = 500, body = Problem)))]
pub(super) async fn health(StateOf(store): StateOf<State>) -> Result<&'static str, ApiError> {
    store.db.ping().await?;
    Ok("ok")
}
