//! The API's routes. Each handler carries its OpenAPI description, and the router and the
//! document are built from the same list ([`utoipa_axum`]), so the document cannot miss a route.

mod artifacts;
mod dependencies;
mod orgs;
mod search;

use std::net::SocketAddr;
use std::sync::Arc;

use axum::extract::{ConnectInfo, FromRequestParts};
use axum::http::request::Parts;
use axum::http::{StatusCode, header};
use umbra_store::{OrgName, Principal};
use utoipa::OpenApi as _;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use crate::error::ApiError;
use crate::{Store, auth};

/// The shared state.
pub(crate) type State = Arc<Store>;

#[derive(utoipa::OpenApi)]
#[openapi(
    info(title = "Umbra World Wide Lab store", description = "Share behavior trees, subtrees, node libraries, PDDL domains, recordings and demonstrations across organisations, under each producer's sovereignty policy."),
    components(schemas(umbra_store::api::Problem)),
    modifiers(&BearerAuth)
)]
struct ApiDoc;

struct BearerAuth;

impl utoipa::Modify for BearerAuth {
    fn modify(&self, openapi: &mut utoipa::openapi::OpenApi) {
        use utoipa::openapi::security::{HttpAuthScheme, HttpBuilder, SecurityScheme};
        let components = openapi.components.get_or_insert_with(Default::default);
        components.add_security_scheme(
            "token",
            SecurityScheme::Http(HttpBuilder::new().scheme(HttpAuthScheme::Bearer).bearer_format("umbra_…").build()),
        );
    }
}

/// Every route with its description: the one list both the router and the document come from.
fn api_router() -> OpenApiRouter<State> {
    OpenApiRouter::with_openapi(ApiDoc::openapi())
        .routes(routes!(artifacts::upload_blob))
        .routes(routes!(artifacts::publish, artifacts::manifest))
        .routes(routes!(artifacts::info))
        .routes(routes!(artifacts::pull))
        .routes(routes!(artifacts::yank))
        .routes(routes!(artifacts::set_policy))
        .routes(routes!(artifacts::access_log))
        .routes(routes!(search::search))
        .routes(routes!(orgs::add_member))
        .routes(routes!(orgs::create_token))
        .routes(routes!(orgs::revoke_token))
        .routes(routes!(orgs::whoami))
        .routes(routes!(orgs::health))
}

/// The router and its OpenAPI document.
pub(crate) fn router(store: State) -> (axum::Router, utoipa::openapi::OpenApi) {
    let (router, mut api) = api_router().with_state(store).split_for_parts();
    add_openapi_route(&mut api);
    (router, api)
}

/// Describes `/api/openapi.json` itself (served by [`crate::app`]).
fn add_openapi_route(api: &mut utoipa::openapi::OpenApi) {
    use utoipa::openapi::path::{HttpMethod, OperationBuilder, PathItem};
    use utoipa::openapi::response::ResponseBuilder;
    let operation = OperationBuilder::new()
        .operation_id(Some("openapi"))
        .summary(Some("This OpenAPI 3.1 document"))
        .tag("meta")
        .response("200", ResponseBuilder::new().description("The document").build())
        .build();
    api.paths.paths.insert("/api/openapi.json".to_owned(), PathItem::new(HttpMethod::Get, operation));
}

/// The OpenAPI document (as served at `/api/openapi.json`).
pub fn openapi() -> utoipa::openapi::OpenApi {
    let (_, mut api) = api_router().split_for_parts();
    add_openapi_route(&mut api);
    api
}

/// Every `(METHOD, path)` of a document.
pub fn routes_of(api: &utoipa::openapi::OpenApi) -> Vec<(&'static str, String)> {
    let mut routes = Vec::new();
    for (path, item) in &api.paths.paths {
        for (method, operation) in [
            ("GET", &item.get),
            ("PUT", &item.put),
            ("POST", &item.post),
            ("DELETE", &item.delete),
            ("PATCH", &item.patch),
            ("HEAD", &item.head),
            ("OPTIONS", &item.options),
            ("TRACE", &item.trace),
        ] {
            if operation.is_some() {
                routes.push((method, path.clone()));
            }
        }
    }
    routes
}

/// The authenticated caller of a request.
pub(crate) struct Caller {
    /// Who they are.
    pub principal: Principal,
    /// Their token's id and member id, for members.
    pub token: Option<(i64, i64)>,
}

impl FromRequestParts<State> for Caller {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, store: &State) -> Result<Self, ApiError> {
        let Some(value) = parts.headers.get(header::AUTHORIZATION) else {
            return Ok(Self { principal: Principal::Anonymous, token: None });
        };
        let address = parts.extensions.get::<ConnectInfo<SocketAddr>>().map(|info| info.0.ip());
        if address.is_some_and(|address| store.failures.is_blocked(address)) {
            return Err(ApiError::new(
                StatusCode::TOO_MANY_REQUESTS,
                "too-many-failures",
                "too many invalid tokens from your address; wait a minute",
            ));
        }
        let fail = |detail: &str| {
            if let Some(address) = address {
                store.failures.record_failure(address);
            }
            ApiError::unauthorized(detail.to_owned())
        };
        let Some(token) = value.to_str().ok().and_then(|value| value.strip_prefix("Bearer ")) else {
            return Err(fail("expected `Authorization: Bearer umbra_…`"));
        };
        if !auth::is_well_formed(token) {
            return Err(fail("the token is malformed (expected `umbra_` and 43 base64url characters)"));
        }
        let Some(record) = store.db.token_by_hash(&auth::hash_token(token)).await? else {
            return Err(fail("the token is not valid"));
        };
        if record.revoked_ms.is_some() {
            return Err(ApiError::unauthorized("the token was revoked"));
        }
        if record.expires_ms <= crate::db::now_ms() {
            return Err(ApiError::unauthorized("the token expired"));
        }
        let org = OrgName::new(&record.org).map_err(|error| ApiError::internal(&error))?;
        Ok(Self {
            principal: Principal::Member { org, member: record.member, role: record.role, scope: record.scope },
            token: Some((record.id, record.member_id)),
        })
    }
}

/// Reads an organisation name from a path.
pub(crate) fn org_name(text: &str) -> Result<OrgName, ApiError> {
    OrgName::new(text).map_err(|error| ApiError::bad_request(error.to_string()))
}
