//! The `umbra-studio` binary: a thin native or web entry point around [`umbra_studio::StudioApp`].

#![cfg_attr(not(debug_assertions), windows_subsystem = "windows")]

#[cfg(not(target_arch = "wasm32"))]
fn main() -> eframe::Result {
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("Umbra Studio")
            .with_inner_size([1400.0, 880.0])
            .with_min_inner_size([800.0, 500.0]),
        ..Default::default()
    };
    eframe::run_native(
        "umbra-studio",
        options,
        Box::new(|cc| {
            let mut app = umbra_studio::StudioApp::from_creation_context(cc);
            // `--store URL`: a World Wide Lab store (or `umbra serve`) to publish to and open from.
            let arguments: Vec<String> = std::env::args().collect();
            if let Some(url) = arguments.windows(2).find(|pair| pair[0] == "--store").map(|pair| pair[1].clone()) {
                app.connect(umbra_studio::remote::http::platform_http(&url), &cc.egui_ctx);
            }
            // Diagnostics of large trees are checked off the UI thread.
            let ctx = cc.egui_ctx.clone();
            if let Err(error) = app.diagnostics.start_worker(app.limits.stack_bytes(), move || ctx.request_repaint()) {
                app.error(format!("diagnostics are checked in the frame: no worker thread ({error})"));
            }
            Ok(Box::new(app))
        }),
    )
}

#[cfg(target_arch = "wasm32")]
fn main() {
    use wasm_bindgen::JsCast as _;

    wasm_bindgen_futures::spawn_local(async {
        let Some(document) = web_sys::window().and_then(|window| window.document()) else { return };
        let Some(canvas) =
            document.get_element_by_id("umbra_canvas").and_then(|element| element.dyn_into::<web_sys::HtmlCanvasElement>().ok())
        else {
            return;
        };
        let result = eframe::WebRunner::new()
            .start(
                canvas,
                eframe::WebOptions::default(),
                Box::new(|cc| {
                    let mut app = umbra_studio::StudioApp::from_creation_context(cc);
                    // Served by `umbra serve` (its page carries the marker), the page's own origin
                    // is the store and the runs; served by anything else, the studio asks nothing
                    // and works offline.
                    if served_by_umbra() {
                        app.connect(umbra_studio::remote::http::platform_http(""), &cc.egui_ctx);
                    }
                    // `?open=org/name@version` opens a tree from the store (a link to share).
                    if let Some(reference) = query_parameter("open") {
                        app.open_from_store_link(&decode_component(&reference));
                    }
                    // `?attach=host:port` watches a running BehaviorTree.CPP process (through the
                    // server; a link a robot's dashboard can give).
                    if let Some(address) = query_parameter("attach") {
                        app.attach_link(&decode_component(&address));
                    }
                    // `?cell=NAME` links straight to running a simulated cell.
                    if let Some(name) = query_parameter("cell") {
                        app.open_cell(&name, &cc.egui_ctx);
                    }
                    // `?generated=NODES` opens a generated work line of about NODES nodes, to try
                    // the studio on a large tree.
                    if let Some(nodes) = query_parameter("generated") {
                        match nodes.parse() {
                            Ok(nodes) => app.perform(umbra_studio::actions::Action::LoadGenerated(nodes), &cc.egui_ctx),
                            Err(_) => app.error(format!("?generated={nodes}: expected a number of nodes")),
                        }
                    }
                    Ok(Box::new(app))
                }),
            )
            .await;
        if let Some(loading) = document.get_element_by_id("umbra_loading") {
            match result {
                Ok(()) => loading.remove(),
                Err(error) => loading.set_inner_html(&format!("<p>Umbra Studio could not start: {error:?}</p>")),
            }
        }
    });
}

/// `true` if the page came from `umbra serve` (`<meta name="umbra-serve">`).
#[cfg(target_arch = "wasm32")]
fn served_by_umbra() -> bool {
    web_sys::window()
        .and_then(|window| window.document())
        .and_then(|document| document.query_selector(r#"meta[name="umbra-serve"]"#).ok().flatten())
        .is_some()
}

/// `text` with its `%XX` escapes decoded (a query parameter's value).
#[cfg(target_arch = "wasm32")]
fn decode_component(text: &str) -> String {
    js_sys::decode_uri_component(text).ok().and_then(|decoded| decoded.as_string()).unwrap_or_else(|| text.to_owned())
}

/// The value of `name` in the page URL's query string (`?cell=conveyor`).
#[cfg(target_arch = "wasm32")]
fn query_parameter(name: &str) -> Option<String> {
    let search = web_sys::window()?.location().search().ok()?;
    search.trim_start_matches('?').split('&').find_map(|pair| {
        let (key, value) = pair.split_once('=')?;
        (key == name && !value.is_empty()).then(|| value.to_owned())
    })
}
