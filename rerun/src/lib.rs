//! # Umbra rerun
//!
//! Streams a simulation of `umbra_cells` to the rerun viewer 0.36 (native only; its own crate so
//! that neither the cells nor any wasm crate carries the rerun SDK).
//!
//! Entities (timelines `tick` and `sim_time`):
//! - `world/static/…`, `world/objects/…`, `world/robot/…`, `world/human/…`: the cell's
//!   [`Scene`] as `Boxes3D` / `Points3D` / `LineStrips3D` with colours (static parts logged once;
//!   objects that disappear are cleared);
//! - `world/robot/tcp`: the end-effector pose (`Transform3D` + `TransformAxes3D`) and
//!   `world/robot/trail`: its path (`LineStrips3D`);
//! - `tree/graph`: the executed tree as `GraphNodes` (top-down layout, re-coloured by status
//!   whenever a status changes) and `GraphEdges`;
//! - `tree/status/NN_name`: one `StateChange` lane per node instance (SUCCESS, FAILURE, RUNNING,
//!   PAUSED, IDLE), logged when the status changes;
//! - `log/events`: a `TextLog` of status changes, knowledge-base changes and world events;
//! - `log/dsn/NN`: a `TextLog` of Dynamic Sequence Node `NN`'s order (done, running, planned,
//!   cost, method) or its failure's reason, logged when it changes;
//! - `log/humans`: a `TextLog` of what the tree waits for from the human (each paused HAN and
//!   the literals of its eq 6.8 rule that do not hold), logged when it changes;
//! - `safety/NAME/h` and `safety/NAME/boundary`: `Scalars` of each CBF's h(x) and its 0 boundary;
//! - `signals/NAME`: the cell's extra signals; `metrics/NAME`: its metrics (`Scalars`).
//!
//! [`dispatch::DispatchStreamer`] streams a run of several trees through the HRC dispatcher
//! (`umbra sim CELL --tree A --tree B`). The blueprint ([`blueprint`]) arranges the 3D view, the tree graph, the status lanes, the
//! plots and the log. Sinks: [`Sink`].

pub mod dispatch;
mod inspect;
mod layout;
mod scene_log;
mod served;

use std::collections::BTreeMap;
use std::path::PathBuf;

use rerun::blueprint::{Blueprint, GraphView, Horizontal, Spatial3DView, StateTimelineView, Tabs, TextLogView, TimeSeriesView, Vertical};
use rerun::{RecordingStream, RecordingStreamBuilder};
use umbra_engine::Status;

pub use inspect::{EntitySummary, RecordingSummary};
pub use layout::{slug, status_color, status_name, tree_positions};
pub use served::{ServedRecording, open_served};

use scene_log::{SceneLog, rgba};
use umbra_cells::{CellError, EventLevel, Observer, SimulationReport, SimulationView};

/// Where a recording goes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Sink {
    /// An `.rrd` file.
    Save(PathBuf),
    /// A running viewer (gRPC); `None` is rerun's default `rerun+http://127.0.0.1:9876/proxy`.
    Connect(Option<String>),
    /// Spawn the `rerun` viewer from `PATH` and stream to it.
    Spawn,
}

fn observer_error(context: &str, error: impl std::fmt::Display) -> CellError {
    CellError::Observer(format!("rerun {context}: {error}"))
}

/// The recording id of a run: the same cell and seed give the same id.
pub fn recording_id(cell: &str, seed: u64) -> String {
    format!("umbra-{cell}-seed-{seed}")
}

fn builder(cell: &str, seed: u64) -> RecordingStreamBuilder {
    builder_with_id(cell, &recording_id(cell, seed))
}

fn builder_with_id(cell: &str, recording_id: &str) -> RecordingStreamBuilder {
    RecordingStreamBuilder::new(rerun::ApplicationId::new_or_unknown(format!("umbra_{cell}")))
        .recording_id(recording_id)
        .with_blueprint(blueprint())
}

/// Opens a recording stream to `sink`.
pub fn open(sink: &Sink, cell: &str, seed: u64) -> Result<RecordingStream, CellError> {
    let builder = builder(cell, seed);
    let stream = match sink {
        Sink::Save(path) => builder.save(path).map_err(|e| observer_error(&format!("cannot write {}", path.display()), e))?,
        Sink::Connect(url) => {
            let url = url.clone().unwrap_or_else(|| rerun::DEFAULT_CONNECT_URL.to_owned());
            if let Some(address) = socket_address(&url)
                && !reachable(&address, 3)
            {
                return Err(CellError::Observer(format!(
                    "no rerun viewer is listening at {url}; start one with `rerun` (or use --spawn / --save)"
                )));
            }
            builder.connect_grpc_opts(url.clone()).map_err(|e| observer_error(&format!("cannot connect to {url}"), e))?
        }
        Sink::Spawn => {
            require_viewer(std::env::var_os("PATH").as_deref())?;
            // Waiting for the viewer to listen here rather than with `wait_for_bind`, which
            // debug-asserts when the viewer cannot start.
            let spawned = rerun::spawn(&rerun::SpawnOptions::default()).map_err(|e| observer_error("cannot spawn the viewer", e))?;
            let address = format!("127.0.0.1:{}", spawned.port);
            if !reachable(&address, 20) {
                return Err(CellError::Observer(format!(
                    "the spawned rerun viewer is not listening on {address} (it needs a display; use --save FILE.rrd and open it later)"
                )));
            }
            builder
                .connect_grpc_opts(format!("rerun+http://{address}/proxy"))
                .map_err(|e| observer_error("cannot connect to the viewer", e))?
        }
    };
    Ok(stream)
}

/// A recording kept in memory (for tests), with its storage.
pub fn open_memory(cell: &str, seed: u64) -> Result<(RecordingStream, rerun::sink::MemorySinkStorage), CellError> {
    builder(cell, seed).memory().map_err(|e| observer_error("memory sink", e))
}

/// `host:port` of a `rerun+http://host:port/proxy` URL.
fn socket_address(url: &str) -> Option<String> {
    let rest = url.split_once("://").map_or(url, |(_, rest)| rest);
    rest.split('/').next().filter(|address| address.contains(':')).map(str::to_owned)
}

/// `true` if something accepts TCP connections at `address` within `attempts` tries.
fn reachable(address: &str, attempts: u32) -> bool {
    use std::net::ToSocketAddrs as _;
    let Ok(mut addresses) = address.to_socket_addrs() else { return false };
    let Some(address) = addresses.next() else { return false };
    (0..attempts).any(|attempt| {
        if attempt > 0 {
            std::thread::sleep(std::time::Duration::from_millis(300));
        }
        std::net::TcpStream::connect_timeout(&address, std::time::Duration::from_secs(1)).is_ok()
    })
}

/// `--spawn` runs `rerun` from `path` (the `PATH` variable): a clear error when it is not there.
fn require_viewer(path: Option<&std::ffi::OsStr>) -> Result<(), CellError> {
    if path.is_some_and(|paths| std::env::split_paths(paths).any(|dir| dir.join("rerun").is_file())) {
        Ok(())
    } else {
        Err(CellError::Observer(
            "--spawn needs the `rerun` viewer on PATH (`pip install rerun-sdk==0.36.3` provides it); or use --save FILE.rrd / --connect URL"
                .to_owned(),
        ))
    }
}

/// The viewer layout: 3D view and tree graph side by side, status lanes below (node statuses,
/// or the dispatched trees' lists); plots and log on the right.
pub fn blueprint() -> Blueprint {
    Blueprint::new(Horizontal::new([
        Vertical::new([
            Horizontal::new([
                Spatial3DView::new("cell").with_origin("/world").into(),
                GraphView::new("tree").with_origin("/tree/graph").into(),
            ])
            .into(),
            Tabs::new([
                StateTimelineView::new("node status").with_origin("/tree/status").into(),
                StateTimelineView::new("dispatched trees").with_origin("/dispatcher").into(),
            ])
            .into(),
        ])
        .with_row_shares([0.65, 0.35])
        .into(),
        Vertical::new([
            Tabs::new([
                TimeSeriesView::new("safety (CBF h)").with_origin("/safety").into(),
                TimeSeriesView::new("signals").with_origin("/signals").into(),
                TimeSeriesView::new("metrics").with_origin("/metrics").into(),
            ])
            .into(),
            TextLogView::new("events").with_origin("/log").into(),
        ])
        .into(),
    ]))
    .with_auto_views(false)
}

/// What `log/humans` says when the tree waits for no human (not logged before the first wait).
const WAITING_FOR_NOTHING: &str = "waiting for nothing";

/// Streams a simulation to a recording: an [`Observer`].
pub struct RerunStreamer {
    stream: RecordingStream,
    positions: Vec<[f32; 2]>,
    lanes: Vec<String>,
    statuses: Vec<(Option<Status>, bool)>,
    cbf: Vec<(u32, String)>,
    kb_version: u64,
    /// The last logged text of each DSN's order.
    dsn_orders: BTreeMap<u32, String>,
    /// The last logged text of what the tree waits for from the human.
    human_waits: String,
    scene: SceneLog,
}

impl RerunStreamer {
    /// A streamer writing to `stream`.
    pub fn new(stream: RecordingStream) -> Self {
        stream.set_log_time_enabled(false);
        stream.set_log_tick_enabled(false);
        Self {
            stream,
            positions: Vec::new(),
            lanes: Vec::new(),
            statuses: Vec::new(),
            cbf: Vec::new(),
            kb_version: 0,
            dsn_orders: BTreeMap::new(),
            human_waits: WAITING_FOR_NOTHING.to_owned(),
            scene: SceneLog::default(),
        }
    }

    /// The recording stream.
    pub fn stream(&self) -> &RecordingStream {
        &self.stream
    }

    fn log_graph(&self, view: &dyn SimulationView) -> Result<(), CellError> {
        let ids: Vec<String> = view.nodes().iter().map(|node| node.index.to_string()).collect();
        let labels: Vec<String> = view.nodes().iter().map(|node| node.name.clone()).collect();
        let colors: Vec<rerun::Color> = self.statuses.iter().map(|&(status, now)| rgba(status_color(status, now))).collect();
        let nodes = rerun::GraphNodes::new(ids)
            .with_labels(labels)
            .with_positions(self.positions.clone())
            .with_colors(colors)
            .with_radii([18.0_f32]);
        self.stream.log("tree/graph", &nodes).map_err(|e| observer_error("log", e))
    }
}

impl Observer for RerunStreamer {
    fn start(&mut self, view: &dyn SimulationView) -> Result<(), CellError> {
        let nodes = view.nodes();
        self.positions = tree_positions(nodes);
        self.lanes = nodes.iter().map(|node| format!("tree/status/{:02}_{}", node.index, slug(&node.name))).collect();
        self.statuses = vec![(None, false); nodes.len()];
        self.cbf = nodes
            .iter()
            .filter(|node| node.kind == "cbf")
            .map(|node| (node.index, format!("safety/{:02}_{}", node.index, slug(&node.name))))
            .collect();
        self.kb_version = view.kb().version();
        let log = |result: rerun::RecordingStreamResult<()>| result.map_err(|e| observer_error("log", e));
        let edges: Vec<(String, String)> =
            nodes.iter().filter_map(|node| node.parent.map(|parent| (parent.to_string(), node.index.to_string()))).collect();
        log(self.stream.log_static("tree/graph", &rerun::GraphEdges::new(edges).with_directed_edges()))?;
        let configuration = rerun::StateConfiguration::new()
            .with_values(["SUCCESS", "FAILURE", "RUNNING", "PAUSED", "IDLE"])
            .with_colors([0x2EA0_43FF_u32, 0xDA36_33FF, 0xE6A0_14FF, 0x3878_E6FF, 0x8C8C_8CFF]);
        for lane in &self.lanes {
            log(self.stream.log_static(lane.as_str(), &configuration))?;
        }
        for (_, path) in &self.cbf {
            log(self
                .stream
                .log_static(format!("{path}/h"), &rerun::SeriesLines::new().with_names(["h(x)"]).with_colors([0x3878_E6FF_u32])))?;
            log(self
                .stream
                .log_static(format!("{path}/boundary"), &rerun::SeriesLines::new().with_names(["h = 0"]).with_colors([0xDA36_33FF_u32])))?;
        }
        let info = view.info();
        log(self.stream.log_static(
            "log/events",
            &rerun::TextLog::new(format!("{} ({}): tree `{}`", info.title, info.thesis, view.tree_name()))
                .with_level(rerun::TextLogLevel::INFO),
        ))?;
        SceneLog::log_static(&self.stream, |scene| view.static_scene(scene))?;
        self.stream.set_time_sequence("tick", 0);
        self.stream.set_duration_secs("sim_time", 0.0);
        self.log_graph(view)
    }

    fn tick(&mut self, view: &dyn SimulationView) -> Result<(), CellError> {
        let tick = view.tick();
        self.stream.set_time_sequence("tick", i64::try_from(tick).unwrap_or(i64::MAX));
        self.stream.set_duration_secs("sim_time", view.sim_time_secs());
        let log = |result: rerun::RecordingStreamResult<()>| result.map_err(|e| observer_error("log", e));
        // Tree statuses: lanes and log lines on change, the graph re-coloured if anything changed.
        let mut changed = false;
        for node in view.nodes() {
            let (status, ticked_at) = view.node_status(node.index);
            let now = ticked_at == tick;
            let slot = &mut self.statuses[node.index as usize];
            if slot.0 != status {
                log(self.stream.log(self.lanes[node.index as usize].as_str(), &rerun::StateChange::single(status_name(status))))?;
                let text = format!("{}: {} → {}", node.name, status_name(slot.0), status_name(status));
                log(self.stream.log("log/events", &rerun::TextLog::new(text).with_level(rerun::TextLogLevel::DEBUG)))?;
            }
            if *slot != (status, now) {
                changed = true;
                *slot = (status, now);
            }
        }
        if changed {
            self.log_graph(view)?;
        }
        for (index, path) in &self.cbf {
            if let Some(value) = view.barrier_value(*index).filter(|v| v.is_finite()) {
                log(self.stream.log(format!("{path}/h"), &rerun::Scalars::single(value)))?;
                log(self.stream.log(format!("{path}/boundary"), &rerun::Scalars::single(0.0)))?;
            }
        }
        for order in view.dsn_orders() {
            let (text, level) = match &order.failure {
                Some(failure) if order.waits_for_world => (format!("waiting for the world: {failure}"), rerun::TextLogLevel::INFO),
                Some(failure) => (failure.clone(), rerun::TextLogLevel::WARN),
                None => (dsn_order_text(&order), rerun::TextLogLevel::INFO),
            };
            if self.dsn_orders.get(&order.index) != Some(&text) {
                log(self.stream.log(format!("log/dsn/{:02}", order.index), &rerun::TextLog::new(text.clone()).with_level(level)))?;
                self.dsn_orders.insert(order.index, text);
            }
        }
        let waits: Vec<String> =
            view.waiting_for_humans().iter().map(|wait| format!("{} needs {}", wait.task, wait.unmet.join(" "))).collect();
        let waits = if waits.is_empty() { WAITING_FOR_NOTHING.to_owned() } else { waits.join("; ") };
        if waits != self.human_waits {
            log(self.stream.log("log/humans", &rerun::TextLog::new(waits.clone()).with_level(rerun::TextLogLevel::INFO)))?;
        }
        self.human_waits = waits;
        // Knowledge-base events.
        let kb = view.kb();
        if kb.version() != self.kb_version {
            for (key, now_true) in kb.atoms_changed_since(self.kb_version) {
                let names: Vec<&str> = key.iter().map(|&symbol| kb.name(symbol)).collect();
                let text = format!("KB {} ({})", if now_true { "+" } else { "−" }, names.join(" "));
                log(self.stream.log("log/events", &rerun::TextLog::new(text).with_level(rerun::TextLogLevel::INFO)))?;
            }
            self.kb_version = kb.version();
        }
        for event in view.events() {
            let level = if event.level == EventLevel::Warning { rerun::TextLogLevel::WARN } else { rerun::TextLogLevel::INFO };
            log(self.stream.log("log/events", &rerun::TextLog::new(event.message.clone()).with_level(level)))?;
        }
        // The scene.
        self.scene.log_tick(&self.stream, |scene| view.scene(scene))?;
        let metrics: BTreeMap<&str, f64> = view.metrics().into_iter().map(|metric| (metric.name, metric.value)).collect();
        for (name, value) in metrics {
            log(self.stream.log(format!("metrics/{name}"), &rerun::Scalars::single(value)))?;
        }
        Ok(())
    }

    fn finish(&mut self, _view: &dyn SimulationView, report: &SimulationReport) -> Result<(), CellError> {
        let text = format!(
            "finished: {:?} after {} ticks ({:.1} s simulated), trace digest {:016x}",
            report.outcome, report.ticks, report.sim_time_secs, report.trace_digest
        );
        self.stream
            .log("log/events", &rerun::TextLog::new(text).with_level(rerun::TextLogLevel::INFO))
            .map_err(|e| observer_error("log", e))?;
        // Bounded: a viewer that went away (or a spawned one that could not open a window) must
        // not hang the command.
        let flushed = self.stream.flush_with_timeout(std::time::Duration::from_secs(15));
        if flushed.is_err() {
            // Dropping a stream flushes without a limit: detach the dead sink first.
            self.stream.disconnect();
        }
        flushed.map_err(|e| observer_error("flushing the recording (is the viewer still running?)", e))
    }
}

/// `done: a, b · running: c · then: d, e · cost 1.234 (exact (Held–Karp))`.
fn dsn_order_text(order: &umbra_cells::DsnOrder) -> String {
    let (running, then) = order.planned.split_first().map_or((None, &[][..]), |(first, rest)| (Some(first), rest));
    let mut parts = Vec::new();
    if !order.done.is_empty() {
        parts.push(format!("done: {}", order.done.join(", ")));
    }
    if let Some(running) = running {
        parts.push(format!("running: {running}"));
    }
    if !then.is_empty() {
        parts.push(format!("then: {}", then.join(", ")));
    }
    if let Some(method) = order.method {
        parts.push(format!("cost {:.3} ({method})", order.cost));
    }
    parts.join(" · ")
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn spawning_without_a_viewer_on_path_is_a_clear_error() {
        let error = require_viewer(Some(std::ffi::OsStr::new("/nonexistent-dir"))).err().map(|e| e.to_string()).unwrap_or_default();
        assert!(error.contains("pip install rerun-sdk==0.36.3"), "{error}");
        assert!(require_viewer(None).is_err());
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("rerun"), "").unwrap();
        assert!(require_viewer(Some(dir.path().as_os_str())).is_ok());
    }

    #[test]
    fn connect_urls_name_a_socket_address() {
        assert_eq!(socket_address("rerun+http://127.0.0.1:9876/proxy").as_deref(), Some("127.0.0.1:9876"));
        assert_eq!(socket_address("localhost:9000").as_deref(), Some("localhost:9000"));
        assert_eq!(socket_address("rerun+http://viewer/proxy"), None);
        // Port 9 (discard) on loopback: nothing listens there in a test environment.
        assert!(!reachable("127.0.0.1:9", 1));
    }

    #[test]
    fn the_blueprint_and_recording_id_are_stable() {
        assert_eq!(recording_id("lamp", 3), "umbra-lamp-seed-3");
        let _ = blueprint();
    }
}
