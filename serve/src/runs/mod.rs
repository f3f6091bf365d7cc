//! Simulation runs on the server: a tree document is compiled against a cell of `umbra_cells`
//! and run on a thread of its own, streamed by `umbra_rerun` to a rerun gRPC server of the run's
//! own (on a loopback port, for the web viewer) and to `DATA/runs/ID.rrd`. Bounded: ticks per
//! run, runs at once, recording size, runs kept; a run can be stopped; finished runs keep their
//! recording for download and publication ([`routes`]). An ended run is also written down as
//! `DATA/runs/ID.json` ([`StoredRun`]), so a restarted server lists its runs again.

mod routes;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, PoisonError};

use umbra_cells::remote::{RunInfo, RunRequest, RunState};
use umbra_cells::{CellError, Observer, RunOptions, SimulationReport, SimulationView, find_cell};
use umbra_engine::Limits;
use umbra_engine::format::btcpp::NoIncludes;
use umbra_engine::format::{TreeFormat, read_document};
use umbra_rerun::{RecordingSummary, RerunStreamer, open_served};

pub(crate) use routes::require_owner;
pub use routes::routes;

/// Bounds on runs.
#[derive(Clone, Copy, Debug)]
pub struct RunLimits {
    /// The most ticks a run may ask for.
    pub max_ticks: u64,
    /// Runs ticking at once; more are refused with `429`.
    pub concurrent: usize,
    /// Runs remembered (the oldest ended ones are forgotten; their files stay on disk).
    pub kept: usize,
    /// Ended runs whose gRPC server stays up for late viewers (older ones are viewed from
    /// their `.rrd`).
    pub live: usize,
    /// The largest recording; a run whose `.rrd` grows past it is stopped.
    pub max_recording_bytes: u64,
    /// History each run's gRPC server keeps for viewers that connect late.
    pub live_history_bytes: u64,
    /// The engine's limits for reading and compiling documents.
    pub engine: Limits,
}

impl Default for RunLimits {
    fn default() -> Self {
        Self {
            max_ticks: 100_000,
            concurrent: 4,
            kept: 32,
            // At most 4 × 128 MiB of history held for late viewers.
            live: 4,
            max_recording_bytes: 512 << 20,
            live_history_bytes: 128 << 20,
            engine: Limits::default(),
        }
    }
}

/// Why a run did not start.
#[derive(Debug)]
pub enum StartError {
    /// The request is wrong (unknown cell, too many ticks, a document that does not read or
    /// compile): `422` with the message and, for compile errors, the problems.
    Invalid {
        /// What is wrong.
        message: String,
        /// The compile problems, one per node.
        problems: Vec<String>,
    },
    /// Too many runs at once: `429`.
    Busy(String),
    /// The server could not start it: `500`.
    Internal(String),
}

/// The runs of this server.
pub struct Runs {
    dir: PathBuf,
    limits: RunLimits,
    by_id: Mutex<BTreeMap<String, Arc<Run>>>,
    counter: AtomicU64,
}

/// One run.
pub struct Run {
    id: String,
    cell: String,
    seed: u64,
    max_ticks: u64,
    tree_version: Option<String>,
    config: Option<String>,
    rrd: PathBuf,
    grpc_url: String,
    ticks: AtomicU64,
    stop: AtomicBool,
    ended: Mutex<Option<Ended>>,
    summary: Arc<Mutex<RecordingSummary>>,
    /// The recording stream, kept so its gRPC server stays up for viewers.
    live: Mutex<Option<rerun::RecordingStream>>,
    /// For a run read back from its [`StoredRun`]: the entities it logged.
    stored_entities: Option<serde_json::Value>,
}

/// An ended run as `DATA/runs/ID.json` keeps it: what [`RunInfo`] reports and the entities of
/// its recording.
#[derive(serde::Serialize, serde::Deserialize)]
struct StoredRun {
    id: String,
    cell: String,
    seed: u64,
    max_ticks: u64,
    tree_version: Option<String>,
    config: Option<String>,
    ticks: u64,
    state: RunState,
    message: Option<String>,
    report: Option<serde_json::Value>,
    entities: serde_json::Value,
}

/// How a run ended.
#[derive(Clone, Debug)]
struct Ended {
    state: RunState,
    message: Option<String>,
    report: Option<serde_json::Value>,
}

impl Runs {
    /// The runs, recording into `dir` (created), with the ended runs of earlier starts read
    /// back (the newest [`RunLimits::kept`]; a file that does not read is skipped and said).
    pub fn open(dir: &Path, limits: RunLimits) -> anyhow::Result<Self> {
        std::fs::create_dir_all(dir).map_err(|error| anyhow::anyhow!("cannot create {}: {error}", dir.display()))?;
        let runs = Self { dir: dir.to_owned(), limits, by_id: Mutex::new(BTreeMap::new()), counter: AtomicU64::new(0) };
        let mut stored: Vec<PathBuf> = std::fs::read_dir(dir)
            .map_err(|error| anyhow::anyhow!("cannot read {}: {error}", dir.display()))?
            .filter_map(|entry| entry.ok().map(|entry| entry.path()))
            .filter(|path| path.extension().is_some_and(|extension| extension == "json"))
            .collect();
        stored.sort();
        let mut by_id = runs.by_id.lock().unwrap_or_else(PoisonError::into_inner);
        for path in stored.iter().rev().take(limits.kept) {
            match std::fs::read_to_string(path)
                .map_err(|error| error.to_string())
                .and_then(|text| serde_json::from_str::<StoredRun>(&text).map_err(|error| error.to_string()))
            {
                Ok(stored) if runs.dir.join(format!("{}.rrd", stored.id)).is_file() => {
                    let run = Run::restored(stored, &runs.dir);
                    by_id.insert(run.id.clone(), Arc::new(run));
                }
                Ok(stored) => crate::eprintln_error(&format!("run {} is listed without its recording; skipped", stored.id)),
                Err(error) => crate::eprintln_error(&format!("{} does not read as an ended run ({error}); skipped", path.display())),
            }
        }
        drop(by_id);
        Ok(runs)
    }

    /// The run `id`.
    pub fn get(&self, id: &str) -> Option<Arc<Run>> {
        self.by_id.lock().unwrap_or_else(PoisonError::into_inner).get(id).cloned()
    }

    /// Every remembered run, newest first.
    pub fn list(&self) -> Vec<Arc<Run>> {
        self.by_id.lock().unwrap_or_else(PoisonError::into_inner).values().rev().cloned().collect()
    }

    /// Compiles the request's document against its cell and starts the run on its own thread;
    /// returns once it ticks (or why it cannot).
    pub fn start(&self, request: &RunRequest) -> Result<Arc<Run>, StartError> {
        let invalid = |message: String| StartError::Invalid { message, problems: Vec::new() };
        let entry = find_cell(&request.cell).map_err(|error| invalid(error.to_string()))?;
        let max_ticks = request.max_ticks.unwrap_or(entry.info().default_max_ticks);
        if max_ticks == 0 || max_ticks > self.limits.max_ticks {
            return Err(invalid(format!("max_ticks must be 1 to {} (got {max_ticks})", self.limits.max_ticks)));
        }
        let format = if request.document.trim_start().starts_with('<') { TreeFormat::BtCppXml } else { TreeFormat::Json };
        let document = read_document(&request.document, Some("document"), format, &mut NoIncludes, &self.limits.engine)
            .map_err(|error| invalid(format!("the document does not read: {error}")))?
            .document;
        let config = request.config.as_ref().map(serde_json::Value::to_string);
        let options = RunOptions { seed: request.seed, max_ticks: Some(max_ticks), restart_on_finish: true, limits: self.limits.engine };
        // Compiled here, on the caller's thread, so a bad tree is refused before anything starts.
        let simulation = entry.build(config.as_deref(), Some(document.clone()), options.clone()).map_err(|error| match error {
            CellError::Compile(compile) => StartError::Invalid {
                message: format!("the tree does not compile against cell `{}`", request.cell),
                problems: compile.problems.iter().map(ToString::to_string).collect(),
            },
            other => invalid(other.to_string()),
        })?;
        drop(simulation);
        // Counting and registering under one lock, so two requests cannot both take the last slot.
        let mut runs = self.by_id.lock().unwrap_or_else(PoisonError::into_inner);
        let running = runs.values().filter(|run| run.ended().is_none()).count();
        if running >= self.limits.concurrent {
            return Err(StartError::Busy(format!("{running} runs are ticking, the most this server runs at once; stop one or wait")));
        }
        let id = format!("run-{}-{}", now_ms(), self.counter.fetch_add(1, Ordering::Relaxed));
        let rrd = self.dir.join(format!("{id}.rrd"));
        let served = open_served(&request.cell, &id, &rrd, self.limits.live_history_bytes)
            .map_err(|error| StartError::Internal(format!("cannot open the run's recording: {error}")))?;
        let run = Arc::new(Run {
            id: id.clone(),
            cell: request.cell.clone(),
            seed: request.seed,
            max_ticks,
            tree_version: request.tree_version.clone(),
            config,
            rrd,
            grpc_url: served.grpc_url.clone(),
            ticks: AtomicU64::new(0),
            stop: AtomicBool::new(false),
            ended: Mutex::new(None),
            summary: Arc::clone(&served.summary),
            live: Mutex::new(Some(served.stream.clone())),
            stored_entities: None,
        });
        let ticking = Arc::clone(&run);
        let max_recording_bytes = self.limits.max_recording_bytes;
        std::thread::Builder::new()
            .name(format!("umbra {id}"))
            .spawn(move || {
                // Built again on this thread: a simulation is not `Send`.
                let result = entry.build(ticking.config.as_deref(), Some(document), options).and_then(|mut simulation| {
                    let streamer = RerunStreamer::new(served.stream.clone());
                    simulation.run(&mut RunObserver { run: &ticking, streamer, max_recording_bytes })
                });
                served.close_file();
                ticking.end(result);
                if let Err(error) = ticking.write_down() {
                    crate::eprintln_error(&format!("run {} will not be listed after a restart: {error}", ticking.id));
                }
            })
            .map_err(|error| StartError::Internal(format!("cannot start the run's thread: {error}")))?;
        runs.insert(id, Arc::clone(&run));
        self.forget_old(&mut runs);
        Ok(run)
    }

    /// Forgets the oldest ended runs beyond [`RunLimits::kept`], and stops serving the oldest
    /// ended runs beyond [`RunLimits::live`] over gRPC.
    fn forget_old(&self, runs: &mut BTreeMap<String, Arc<Run>>) {
        let ended: Vec<String> = runs.iter().filter(|(_, run)| run.ended().is_some()).map(|(id, _)| id.clone()).collect();
        for (index, id) in ended.iter().rev().enumerate() {
            if index >= self.limits.kept {
                runs.remove(id);
            } else if index >= self.limits.live
                && let Some(run) = runs.get(id)
            {
                run.live.lock().unwrap_or_else(PoisonError::into_inner).take();
            }
        }
    }
}

impl Run {
    /// A run of an earlier start, from its [`StoredRun`]: ended, viewed from its `.rrd`.
    fn restored(stored: StoredRun, dir: &Path) -> Self {
        Self {
            rrd: dir.join(format!("{}.rrd", stored.id)),
            id: stored.id,
            cell: stored.cell,
            seed: stored.seed,
            max_ticks: stored.max_ticks,
            tree_version: stored.tree_version,
            config: stored.config,
            grpc_url: String::new(),
            ticks: AtomicU64::new(stored.ticks),
            stop: AtomicBool::new(false),
            ended: Mutex::new(Some(Ended { state: stored.state, message: stored.message, report: stored.report })),
            summary: Arc::new(Mutex::new(RecordingSummary::default())),
            live: Mutex::new(None),
            stored_entities: Some(stored.entities),
        }
    }

    /// Writes the ended run down as `ID.json` next to its recording (through a temporary file,
    /// so a crash leaves the old state or the new, never half a file).
    fn write_down(&self) -> std::io::Result<()> {
        let Some(ended) = self.ended() else { return Ok(()) };
        let stored = StoredRun {
            id: self.id.clone(),
            cell: self.cell.clone(),
            seed: self.seed,
            max_ticks: self.max_ticks,
            tree_version: self.tree_version.clone(),
            config: self.config.clone(),
            ticks: self.ticks.load(Ordering::Relaxed),
            state: ended.state,
            message: ended.message,
            report: ended.report,
            entities: self.entities(),
        };
        let path = self.rrd.with_extension("json");
        let temporary = self.rrd.with_extension("json.tmp");
        std::fs::write(&temporary, serde_json::to_vec(&stored).map_err(std::io::Error::other)?)?;
        std::fs::rename(&temporary, &path)
    }

    /// The run's id.
    pub fn id(&self) -> &str {
        &self.id
    }

    /// Asks the run to stop at its next tick.
    pub fn stop(&self) {
        self.stop.store(true, Ordering::Relaxed);
    }

    fn ended(&self) -> Option<Ended> {
        self.ended.lock().unwrap_or_else(PoisonError::into_inner).clone()
    }

    fn end(&self, result: Result<SimulationReport, CellError>) {
        let ended = match result {
            Ok(report) => Ended { state: RunState::Finished, message: None, report: serde_json::to_value(&report).ok() },
            Err(_) if self.stop.load(Ordering::Relaxed) => {
                Ended { state: RunState::Stopped, message: Some("stopped on request".to_owned()), report: None }
            }
            Err(error) => Ended { state: RunState::Failed, message: Some(error.to_string()), report: None },
        };
        *self.ended.lock().unwrap_or_else(PoisonError::into_inner) = Some(ended);
    }

    /// The `.rrd` file, once the run has ended (`None` while it runs).
    pub fn recording(&self) -> Option<&Path> {
        self.ended().map(|_| self.rrd.as_path())
    }

    /// The entities logged so far, with their row counts, components and timelines.
    pub fn entities(&self) -> serde_json::Value {
        if let Some(stored) = &self.stored_entities {
            return stored.clone();
        }
        let summary = self.summary.lock().unwrap_or_else(PoisonError::into_inner);
        let entities: serde_json::Map<String, serde_json::Value> = summary
            .entities
            .iter()
            .map(|(path, entity)| {
                (path.clone(), serde_json::json!({"rows": entity.rows, "components": entity.components, "timelines": entity.timelines}))
            })
            .collect();
        serde_json::json!({"entities": entities, "blueprint_messages": summary.blueprint_messages, "undecodable": summary.undecodable})
    }

    /// How the recording was made, for its provenance.
    pub fn parameters(&self) -> BTreeMap<String, String> {
        let mut parameters = BTreeMap::from([
            ("cell".to_owned(), self.cell.clone()),
            ("seed".to_owned(), self.seed.to_string()),
            ("max_ticks".to_owned(), self.max_ticks.to_string()),
            ("ticks".to_owned(), self.ticks.load(Ordering::Relaxed).to_string()),
        ]);
        if let Some(config) = &self.config {
            parameters.insert("config".to_owned(), config.clone());
        }
        parameters
    }

    /// The store version the document came from.
    pub fn tree_version(&self) -> Option<&str> {
        self.tree_version.as_deref()
    }

    /// What the API reports; `origin` (`http://host:port`) makes the viewer's link to a
    /// recording absolute, as the viewer needs.
    pub fn info(&self, origin: &str) -> RunInfo {
        let ended = self.ended();
        let live = self.live.lock().unwrap_or_else(PoisonError::into_inner).is_some();
        let recording_url = format!("/api/runs/{}/recording.rrd", self.id);
        let viewer_source = if live { self.grpc_url.clone() } else { format!("{origin}{recording_url}") };
        RunInfo {
            id: self.id.clone(),
            cell: self.cell.clone(),
            seed: self.seed,
            state: ended.as_ref().map_or(RunState::Running, |ended| ended.state),
            ticks: self.ticks.load(Ordering::Relaxed),
            max_ticks: self.max_ticks,
            viewer_url: format!("/viewer/?url={}", umbra_store::api::percent_encode(&viewer_source)),
            grpc_url: live.then(|| self.grpc_url.clone()),
            recording_url,
            tree_version: self.tree_version.clone(),
            message: ended.as_ref().and_then(|ended| ended.message.clone()),
            report: ended.and_then(|ended| ended.report),
        }
    }
}

/// Streams the run, counts its ticks, and stops it on request or when its recording is too big.
struct RunObserver<'a> {
    run: &'a Run,
    streamer: RerunStreamer,
    max_recording_bytes: u64,
}

impl Observer for RunObserver<'_> {
    fn start(&mut self, view: &dyn SimulationView) -> Result<(), CellError> {
        self.streamer.start(view)
    }

    fn tick(&mut self, view: &dyn SimulationView) -> Result<(), CellError> {
        self.run.ticks.store(view.tick(), Ordering::Relaxed);
        if self.run.stop.load(Ordering::Relaxed) {
            return Err(CellError::Observer("stopped on request".to_owned()));
        }
        if view.tick().is_multiple_of(256)
            && std::fs::metadata(&self.run.rrd).is_ok_and(|metadata| metadata.len() > self.max_recording_bytes)
        {
            return Err(CellError::Observer(format!("the recording grew past {} bytes, the server's limit", self.max_recording_bytes)));
        }
        self.streamer.tick(view)
    }

    fn finish(&mut self, view: &dyn SimulationView, report: &SimulationReport) -> Result<(), CellError> {
        self.streamer.finish(view, report)
    }
}

fn now_ms() -> u128 {
    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |elapsed| elapsed.as_millis())
}
