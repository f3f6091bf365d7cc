//! rerun's web viewer 0.36.3 under `/viewer/`: the files of the `re_web_viewer_server` crate
//! (its wasm is compiled into the crate, so nothing is downloaded), served from the same origin
//! as the studio. A run is opened with `/viewer/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3APORT%2Fproxy`
//! (the run's gRPC server) or `?url=` of its `.rrd`.

use std::sync::OnceLock;

use axum::Router;
use axum::extract::Path;
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Redirect, Response};
use axum::routing::get;
use re_web_viewer_server::WebViewerData;

/// The viewer's files, loaded once (they are compiled into the binary).
fn data() -> Option<&'static WebViewerData> {
    static DATA: OnceLock<Option<WebViewerData>> = OnceLock::new();
    DATA.get_or_init(|| WebViewerData::load(None).ok()).as_ref()
}

/// `GET /viewer` (redirect), `/viewer/` and `/viewer/{file}`.
pub fn routes() -> Router {
    Router::new()
        .route("/viewer", get(|| async { Redirect::permanent("/viewer/") }))
        .route("/viewer/", get(|| file(Path("index.html".to_owned()))))
        .route("/viewer/{file}", get(file))
}

async fn file(Path(name): Path<String>) -> Response {
    let Some(data) = data() else {
        return (StatusCode::SERVICE_UNAVAILABLE, "this build has no rerun web viewer").into_response();
    };
    let (mime, bytes): (&str, &'static [u8]) = match name.as_str() {
        "index.html" => ("text/html; charset=utf-8", data.index_html()),
        "favicon.ico" => ("image/x-icon", data.favicon()),
        "apple-touch-icon.png" => ("image/png", data.apple_touch_icon()),
        "sw.js" => ("text/javascript", data.sw_js()),
        "re_viewer.js" => ("text/javascript", data.viewer_js()),
        "re_viewer_bg.wasm" => ("application/wasm", data.viewer_wasm()),
        "signed-in" => ("text/html; charset=utf-8", data.signed_in_html()),
        "signed-out" => ("text/html; charset=utf-8", data.signed_out_html()),
        _ => return (StatusCode::NOT_FOUND, "no such file of the rerun web viewer").into_response(),
    };
    let mut response = bytes.into_response();
    let headers = response.headers_mut();
    headers.insert(header::CONTENT_TYPE, HeaderValue::from_static(mime));
    // The files change only with the binary.
    headers.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-cache"));
    // The viewer's loader shows progress from this header (it is what rerun's own server sends).
    if let Ok(length) = HeaderValue::from_str(&bytes.len().to_string()) {
        headers.insert("rerun-final-length", length);
    }
    response
}
