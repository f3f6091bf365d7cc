//! Every error answer is an RFC 9457 problem document (`application/problem+json`) that says
//! what was wrong and what was expected.

use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use umbra_store::api::{PROBLEM_MEDIA_TYPE, Problem};

/// An error answer.
#[derive(Debug, thiserror::Error)]
#[error("{status}: {detail}")]
pub struct ApiError {
    /// The status.
    pub status: StatusCode,
    /// The problem type's slug (`urn:umbra:problem:<slug>`).
    pub slug: &'static str,
    /// What is wrong.
    pub detail: String,
    /// For refused trees, the check report.
    pub diagnostics: Option<serde_json::Value>,
}

impl ApiError {
    /// An error with `status`, `slug` and `detail`.
    pub fn new(status: StatusCode, slug: &'static str, detail: impl Into<String>) -> Self {
        Self { status, slug, detail: detail.into(), diagnostics: None }
    }

    /// `400`: the request is malformed.
    pub fn bad_request(detail: impl Into<String>) -> Self {
        Self::new(StatusCode::BAD_REQUEST, "bad-request", detail)
    }

    /// `404`: not found, or not visible to the caller (the two are not told apart).
    pub fn not_found(what: &str) -> Self {
        Self::new(StatusCode::NOT_FOUND, "not-found", format!("{what} does not exist or is not visible to you"))
    }

    /// `401`: a token is needed, or the one given is not valid.
    pub fn unauthorized(detail: impl Into<String>) -> Self {
        Self::new(StatusCode::UNAUTHORIZED, "unauthorized", detail)
    }

    /// `403`: the caller may see the resource but not do this.
    pub fn forbidden(detail: impl Into<String>) -> Self {
        Self::new(StatusCode::FORBIDDEN, "forbidden", detail)
    }

    /// `409`: the request conflicts with what is stored.
    pub fn conflict(detail: impl Into<String>) -> Self {
        Self::new(StatusCode::CONFLICT, "conflict", detail)
    }

    /// `422`: the body was read but refused.
    pub fn unprocessable(detail: impl Into<String>) -> Self {
        Self::new(StatusCode::UNPROCESSABLE_ENTITY, "invalid-content", detail)
    }

    /// `500`, with the cause logged to standard error and not shown to the caller.
    pub fn internal(cause: &dyn std::fmt::Display) -> Self {
        #[allow(clippy::print_stderr)]
        {
            eprintln!("umbra store: internal error: {cause}");
        }
        Self::new(StatusCode::INTERNAL_SERVER_ERROR, "internal", "the store failed to answer; the failure was logged")
    }

    fn title(&self) -> String {
        self.status.canonical_reason().unwrap_or("Error").to_owned()
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let problem = Problem {
            problem_type: format!("urn:umbra:problem:{}", self.slug),
            title: self.title(),
            status: self.status.as_u16(),
            detail: self.detail,
            diagnostics: self.diagnostics,
        };
        let body = serde_json::to_vec(&problem).unwrap_or_default();
        let mut response = (self.status, body).into_response();
        response.headers_mut().insert(header::CONTENT_TYPE, HeaderValue::from_static(PROBLEM_MEDIA_TYPE));
        response
    }
}

impl From<crate::db::DbError> for ApiError {
    fn from(error: crate::db::DbError) -> Self {
        Self::internal(&error)
    }
}

impl From<axum::extract::rejection::JsonRejection> for ApiError {
    fn from(rejection: axum::extract::rejection::JsonRejection) -> Self {
        use axum::extract::rejection::JsonRejection;
        let detail = rejection.body_text();
        match rejection {
            JsonRejection::MissingJsonContentType(_) => Self::new(
                StatusCode::UNSUPPORTED_MEDIA_TYPE,
                "unsupported-media-type",
                format!("{detail} (expected `Content-Type: application/json`)"),
            ),
            JsonRejection::BytesRejection(_) => Self::new(rejection.status(), "body-unreadable", detail),
            _ => Self::new(rejection.status(), "invalid-json", detail),
        }
    }
}

impl From<axum::extract::rejection::QueryRejection> for ApiError {
    fn from(rejection: axum::extract::rejection::QueryRejection) -> Self {
        Self::bad_request(rejection.body_text())
    }
}

impl From<axum::extract::rejection::BytesRejection> for ApiError {
    fn from(rejection: axum::extract::rejection::BytesRejection) -> Self {
        Self::new(rejection.status(), "body-unreadable", rejection.body_text())
    }
}
