//! A blocking HTTP client of the WWL store's API (the request and response types are
//! `umbra_store::api`'s). Answers other than 2xx become [`Refused`] (exit 1) or, for malformed
//! requests (`400`, `413`, `415`), a plain error (exit 2), with the problem's detail.

use std::io::Read;
use std::time::Duration;

use std::fmt::Write as _;

use anyhow::{Context as _, Result, anyhow};
use umbra_store::api::Problem;

/// The store refused or could not find what was asked: the command exits with 1.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct Refused(pub String);

/// The environment variable naming the store's URL.
pub const STORE_ENV: &str = "UMBRA_STORE";
/// The environment variable holding a token.
pub const TOKEN_ENV: &str = "UMBRA_TOKEN";

/// A client of one store, with an optional token.
pub struct Client {
    agent: ureq::Agent,
    base: String,
    token: Option<String>,
}

/// An answer: status, selected headers and the body.
pub struct Answer {
    /// The HTTP status.
    pub status: u16,
    /// `Content-Type`.
    pub content_type: String,
    /// The granularity header of a pull.
    pub granularity: Option<String>,
    /// The body.
    pub body: Vec<u8>,
}

impl Client {
    /// A client of `base` (default: `$UMBRA_STORE`), authenticated by `token` (default:
    /// `$UMBRA_TOKEN`, then the token saved by `umbra store login`).
    pub fn new(base: Option<&str>) -> Result<Self> {
        let base = match base {
            Some(base) => base.to_owned(),
            None => std::env::var(STORE_ENV)
                .with_context(|| format!("no store given: set {STORE_ENV} (e.g. http://127.0.0.1:8080) or pass --store"))?,
        };
        if !base.starts_with("http://") {
            anyhow::bail!("the store URL `{base}` must start with http:// (put a TLS-terminating proxy in front of the store for https)");
        }
        let token = match std::env::var(TOKEN_ENV) {
            Ok(token) if !token.is_empty() => Some(token),
            _ => crate::store_cmd::saved_token()?,
        };
        let agent = ureq::Agent::config_builder().http_status_as_error(false).timeout_global(Some(Duration::from_mins(5))).build().into();
        Ok(Self { agent, base: base.trim_end_matches('/').to_owned(), token })
    }

    /// GET `path`.
    pub fn get(&self, path: &str) -> Result<Answer> {
        let mut request = self.agent.get(format!("{}{path}", self.base));
        if let Some(token) = &self.token {
            request = request.header("Authorization", format!("Bearer {token}"));
        }
        self.finish(request.call())
    }

    /// Sends `body` with `method` (`PUT` or `POST`) and `content_type` to `path`.
    pub fn send(&self, method: &str, path: &str, content_type: &str, body: &mut dyn Read) -> Result<Answer> {
        let url = format!("{}{path}", self.base);
        let mut request = if method == "PUT" { self.agent.put(url) } else { self.agent.post(url) };
        if let Some(token) = &self.token {
            request = request.header("Authorization", format!("Bearer {token}"));
        }
        self.finish(request.content_type(content_type).send(ureq::SendBody::from_reader(body)))
    }

    /// Sends JSON.
    pub fn send_json(&self, method: &str, path: &str, value: &impl serde::Serialize) -> Result<Answer> {
        let bytes = serde_json::to_vec(value)?;
        self.send(method, path, "application/json", &mut bytes.as_slice())
    }

    fn finish(&self, result: Result<ureq::http::Response<ureq::Body>, ureq::Error>) -> Result<Answer> {
        let mut response = result.map_err(|error| anyhow!("cannot reach the store at {}: {error}", self.base))?;
        let header = |name: &str| response.headers().get(name).and_then(|value| value.to_str().ok()).map(str::to_owned);
        let content_type = header("content-type").unwrap_or_default();
        let granularity = header(umbra_store::api::GRANULARITY_HEADER);
        let status = response.status().as_u16();
        let body = response
            .body_mut()
            .with_config()
            .limit(1 << 30)
            .read_to_vec()
            .with_context(|| format!("cannot read the store's answer from {}", self.base))?;
        Ok(Answer { status, content_type, granularity, body })
    }
}

impl Answer {
    /// The body as `T` if the status is 2xx, else the problem as an error.
    pub fn json<T: serde::de::DeserializeOwned>(self) -> Result<T> {
        let answer = self.ok()?;
        serde_json::from_slice(&answer.body).context("the store's answer is not the JSON expected")
    }

    /// The answer if its status is 2xx; a problem becomes [`Refused`] or, for malformed
    /// requests, a plain error.
    pub fn ok(self) -> Result<Self> {
        if (200..300).contains(&self.status) {
            return Ok(self);
        }
        let detail = match serde_json::from_slice::<Problem>(&self.body) {
            Ok(problem) => {
                let mut detail = format!("{} ({}): {}", problem.title, problem.status, problem.detail);
                if let Some(diagnostics) = problem.diagnostics {
                    let _ = write!(detail, "\n{}", serde_json::to_string_pretty(&diagnostics).unwrap_or_default());
                }
                detail
            }
            Err(_) => format!("HTTP {}: {}", self.status, String::from_utf8_lossy(&self.body)),
        };
        if matches!(self.status, 400 | 413 | 415) { Err(anyhow!(detail)) } else { Err(Refused(detail).into()) }
    }
}
