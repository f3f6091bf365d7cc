//! The studio's one HTTP boundary: a request goes out, its answer arrives later in an inbox the
//! studio drains every frame. In the browser it is `fetch` (same origin as the served studio);
//! natively a thread per request with `ureq`; in tests a function that answers at once.

use std::sync::{Arc, Mutex, PoisonError};

/// A request to the server.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct HttpRequest {
    /// `GET`, `POST`, `PUT` or `DELETE`.
    pub method: &'static str,
    /// The path and query (`/api/search?q=…`), relative to the server.
    pub path: String,
    /// The bearer token, if signed in.
    pub token: Option<String>,
    /// The body's media type and bytes.
    pub body: Option<(&'static str, Vec<u8>)>,
}

/// The server's answer, or why there is none.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum HttpReply {
    /// An answer (any status).
    Answer {
        /// The HTTP status.
        status: u16,
        /// The body.
        body: Vec<u8>,
    },
    /// No answer: the server is unreachable, or the request could not be sent.
    Unreachable(String),
}

impl HttpReply {
    /// The body as JSON of `T` if the status is 2xx; otherwise the problem's `detail` (or the
    /// status) as the error.
    pub fn json<T: serde::de::DeserializeOwned>(&self) -> Result<T, String> {
        match self {
            Self::Answer { status, body } if (200..300).contains(status) => {
                serde_json::from_slice(body).map_err(|error| format!("the server's answer is not what the studio expects: {error}"))
            }
            Self::Answer { .. } => Err(self.problem().0),
            Self::Unreachable(reason) => Err(reason.clone()),
        }
    }

    /// The problem details of an error answer: its `detail` (or status) and `diagnostics`.
    pub fn problem(&self) -> (String, Option<serde_json::Value>) {
        match self {
            Self::Answer { status, body } => {
                let problem: serde_json::Value = serde_json::from_slice(body).unwrap_or_default();
                let detail = problem["detail"].as_str().map_or_else(|| format!("the server answered {status}"), str::to_owned);
                (detail, problem.get("diagnostics").cloned())
            }
            Self::Unreachable(reason) => (reason.clone(), None),
        }
    }

    /// The status, if there was an answer.
    pub fn status(&self) -> Option<u16> {
        match self {
            Self::Answer { status, .. } => Some(*status),
            Self::Unreachable(_) => None,
        }
    }
}

/// Answers that arrived, by the tag they were sent with.
pub type Inbox = Arc<Mutex<Vec<(u64, HttpReply)>>>;

/// Sends requests; answers land in the inbox with the request's tag.
pub trait Http {
    /// Sends `request`; its answer is pushed to `inbox` as `(tag, reply)`, after which
    /// `wake` asks for a frame.
    fn send(&self, tag: u64, request: HttpRequest, inbox: Inbox, wake: Box<dyn Fn() + Send>);
}

/// A test double at the HTTP boundary: answers each request at once with `answer`.
pub struct FakeHttp<F: Fn(&HttpRequest) -> HttpReply> {
    /// Answers a request.
    pub answer: F,
    /// Every request sent, oldest first.
    pub sent: Arc<Mutex<Vec<HttpRequest>>>,
}

impl<F: Fn(&HttpRequest) -> HttpReply> Http for FakeHttp<F> {
    fn send(&self, tag: u64, request: HttpRequest, inbox: Inbox, wake: Box<dyn Fn() + Send>) {
        let reply = (self.answer)(&request);
        self.sent.lock().unwrap_or_else(PoisonError::into_inner).push(request);
        inbox.lock().unwrap_or_else(PoisonError::into_inner).push((tag, reply));
        wake();
    }
}

/// The transport of this platform for a server at `base` (`""`: the page's own origin).
pub fn platform_http(base: &str) -> Box<dyn Http> {
    #[cfg(target_arch = "wasm32")]
    {
        Box::new(web::FetchHttp { base: base.trim_end_matches('/').to_owned() })
    }
    #[cfg(not(target_arch = "wasm32"))]
    {
        Box::new(native::ThreadHttp { base: base.trim_end_matches('/').to_owned() })
    }
}

#[cfg(not(target_arch = "wasm32"))]
mod native {
    //! A thread per request, with `ureq` (plain HTTP, as the CLI's client).
    use std::sync::PoisonError;

    use super::{Http, HttpReply, HttpRequest, Inbox};

    pub struct ThreadHttp {
        pub base: String,
    }

    impl Http for ThreadHttp {
        fn send(&self, tag: u64, request: HttpRequest, inbox: Inbox, wake: Box<dyn Fn() + Send>) {
            let url = format!("{}{}", self.base, request.path);
            let spawned = std::thread::Builder::new().name("umbra-studio-http".to_owned()).spawn(move || {
                let reply = call(&url, &request);
                inbox.lock().unwrap_or_else(PoisonError::into_inner).push((tag, reply));
                wake();
            });
            if let Err(error) = spawned {
                // The inbox was moved into the closure that failed to start: report nothing
                // lost by logging to standard error (there is no other channel here).
                #[allow(clippy::print_stderr, reason = "the request's inbox went with the thread that failed to start")]
                {
                    eprintln!("umbra-studio: cannot start a request thread: {error}");
                }
            }
        }
    }

    fn call(url: &str, request: &HttpRequest) -> HttpReply {
        let agent: ureq::Agent = ureq::Agent::config_builder()
            .http_status_as_error(false)
            .timeout_global(Some(std::time::Duration::from_mins(2)))
            .build()
            .into();
        let bearer = request.token.as_ref().map(|token| format!("Bearer {token}"));
        let result = match (request.method, &request.body) {
            ("GET" | "DELETE", _) => {
                let mut call = if request.method == "GET" { agent.get(url) } else { agent.delete(url) };
                if let Some(bearer) = &bearer {
                    call = call.header("Authorization", bearer);
                }
                call.call()
            }
            (method, body) => {
                let mut call = if method == "PUT" { agent.put(url) } else { agent.post(url) };
                if let Some(bearer) = &bearer {
                    call = call.header("Authorization", bearer);
                }
                let (content_type, bytes) =
                    body.as_ref().map_or(("application/json", &b"{}"[..]), |(kind, bytes)| (*kind, bytes.as_slice()));
                call.content_type(content_type).send(bytes)
            }
        };
        match result {
            Ok(mut response) => {
                let status = response.status().as_u16();
                match response.body_mut().with_config().limit(256 << 20).read_to_vec() {
                    Ok(body) => HttpReply::Answer { status, body },
                    Err(error) => HttpReply::Unreachable(format!("the answer broke off: {error}")),
                }
            }
            Err(error) => HttpReply::Unreachable(format!("cannot reach the server: {error}")),
        }
    }
}

#[cfg(target_arch = "wasm32")]
mod web {
    //! `fetch`, answered on the browser's event loop.
    use std::sync::PoisonError;

    use wasm_bindgen::{JsCast as _, JsValue};
    use wasm_bindgen_futures::JsFuture;

    use super::{Http, HttpReply, HttpRequest, Inbox};

    pub struct FetchHttp {
        pub base: String,
    }

    fn text(value: &JsValue) -> String {
        value.as_string().unwrap_or_else(|| format!("{value:?}"))
    }

    async fn fetch(url: String, request: HttpRequest) -> HttpReply {
        let init = web_sys::RequestInit::new();
        init.set_method(request.method);
        if let Some((_, bytes)) = &request.body {
            init.set_body(&js_sys::Uint8Array::from(bytes.as_slice()).into());
        }
        let Ok(fetch_request) = web_sys::Request::new_with_str_and_init(&url, &init) else {
            return HttpReply::Unreachable(format!("cannot make a request to {url}"));
        };
        let headers = fetch_request.headers();
        if let Some((content_type, _)) = &request.body {
            let _ = headers.set("Content-Type", content_type);
        }
        if let Some(token) = &request.token {
            let _ = headers.set("Authorization", &format!("Bearer {token}"));
        }
        let Some(window) = web_sys::window() else { return HttpReply::Unreachable("no browser window".to_owned()) };
        let response = match JsFuture::from(window.fetch_with_request(&fetch_request)).await {
            Ok(response) => response,
            Err(error) => return HttpReply::Unreachable(format!("cannot reach the server: {}", text(&error))),
        };
        let Ok(response) = response.dyn_into::<web_sys::Response>() else {
            return HttpReply::Unreachable("fetch gave no response".to_owned());
        };
        let status = response.status();
        let buffer = match response.array_buffer() {
            Ok(promise) => JsFuture::from(promise).await,
            Err(error) => Err(error),
        };
        match buffer {
            Ok(buffer) => HttpReply::Answer { status, body: js_sys::Uint8Array::new(&buffer).to_vec() },
            Err(error) => HttpReply::Unreachable(format!("the answer broke off: {}", text(&error))),
        }
    }

    impl Http for FetchHttp {
        fn send(&self, tag: u64, request: HttpRequest, inbox: Inbox, wake: Box<dyn Fn() + Send>) {
            let url = format!("{}{}", self.base, request.path);
            wasm_bindgen_futures::spawn_local(async move {
                let reply = fetch(url, request).await;
                inbox.lock().unwrap_or_else(PoisonError::into_inner).push((tag, reply));
                wake();
            });
        }
    }
}
