//! Diagnostics: the engine's document check ([`umbra_engine::analysis::analyze`], exactly what
//! `umbra check` runs) of the document being edited, in the world it will run in — the loaded
//! PDDL domain with the loaded problem or the run's knowledge base as the initial state, the
//! picked cell's behaviours, the warnings of the last import. The engine owns every check; this
//! module decides when to run it and keeps the result.
//!
//! Natively the check can run off the UI thread ([`Diagnostics::start_worker`]): the frame after
//! the debounce only hands a copy of the document to a worker thread, which keeps the world
//! and the [`AnalysisCache`] and wakes the UI when the report is ready; the last report stays
//! shown meanwhile. In the browser (no threads) the check runs in slices
//! ([`Diagnostics::check_in_slices`]): a few milliseconds of it per frame, until it is done.

use std::collections::HashMap;
use std::rc::Rc;

use umbra_engine::analysis::{AnalysisCache, CheckWorld, SlicedAnalysis, Step, analyze_with_cache};
pub use umbra_engine::analysis::{Code, Diagnostic, Report, Severity};
use umbra_engine::format::btcpp::ImportWarning;
use umbra_engine::{NodeId, TreeDocument};

/// How long after the last edit diagnostics are recomputed.
pub const DIAGNOSTICS_DEBOUNCE_SECS: f64 = 0.3;

/// How much of a frame a check in slices takes ([`Diagnostics::check_in_slices`]) before its
/// last step: with that step, about 4 ms, a quarter of a 60 Hz frame, so editing stays smooth
/// while a large tree is checked.
pub const SLICE_BUDGET_SECS: f64 = 0.003;

/// The labels of the marks a slice leaves in the browser's performance trace at its start and
/// end (`console.timeStamp`), so a profile tells the main thread's CPU time of each slice from
/// the time the thread waited for a core (`web/slice-profile.mjs`).
pub const SLICE_STARTS: &str = "umbra: diagnostics slice starts";
/// See [`SLICE_STARTS`].
pub const SLICE_ENDS: &str = "umbra: diagnostics slice ends";

/// Marks `label` in the browser's performance trace (nothing natively).
fn mark_in_browser_trace(label: &str) {
    #[cfg(target_arch = "wasm32")]
    web_sys::console::time_stamp_with_data(&label.into());
    #[cfg(not(target_arch = "wasm32"))]
    let _ = label;
}

/// The diagnostics of the document, what they were computed for, and when to compute them
/// next.
#[derive(Default)]
pub struct Diagnostics {
    /// The last report, errors first.
    pub report: Report,
    /// The world the checks run in, with the key it was built for.
    world: Option<(u64, Rc<CheckWorld>)>,
    /// What the last check keeps for the next one in the same world: after an edit only the
    /// queries the edit changed are solved again.
    cache: AnalysisCache,
    /// (document revision, world key) of [`Diagnostics::report`].
    checked: Option<(u64, u64)>,
    /// The document revision seen at the end of the last frame, and when it last changed.
    seen: Option<(u64, f64)>,
    /// The thread checking in the background, if started (never in the browser).
    worker: Option<background::Worker>,
    /// The check running in slices, if any (it holds the cache meanwhile).
    sliced: Option<Sliced>,
    /// How the last check in slices went.
    pub last_sliced: Option<SlicedStats>,
}

/// A check running in slices, and what it checks.
struct Sliced {
    analysis: SlicedAnalysis,
    document_revision: u64,
    world_key: u64,
    /// Nodes and steps so far (the per-frame figures come from `slices_secs` at the end).
    stats: SlicedStats,
    /// The time the check took in each frame so far.
    slices_secs: Vec<f64>,
}

/// How a check in slices went: what a front end reports to show that the frames stayed short.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SlicedStats {
    /// Nodes in the checked document.
    pub nodes: usize,
    /// Frames the check ran in.
    pub frames: u32,
    /// Steps of the engine's [`SlicedAnalysis`].
    pub steps: u64,
    /// The longest time the check took in one frame.
    pub longest_slice_secs: f64,
    /// The median time it took in a frame.
    pub median_slice_secs: f64,
    /// The time it took in all frames together.
    pub total_secs: f64,
    /// The longest step (what a frame may exceed its budget by).
    pub longest_step_secs: f64,
    /// The index of that step (0 is the first).
    pub longest_step: u64,
}

impl SlicedStats {
    /// One line for the log: nodes, frames, steps, the longest and the total time.
    pub fn summary(&self) -> String {
        format!(
            "diagnostics: checked {} nodes in {} frames ({} steps), slices of {:.1} ms (median) to {:.1} ms, {:.1} ms in all; longest step {:.1} ms (step {})",
            self.nodes,
            self.frames,
            self.steps,
            self.median_slice_secs * 1e3,
            self.longest_slice_secs * 1e3,
            self.total_secs * 1e3,
            self.longest_step_secs * 1e3,
            self.longest_step
        )
    }
}

impl Diagnostics {
    /// Records the document revision at the end of a frame at time `now_secs`; `true` if the
    /// document changed since the last frame (an edit: the debounce restarts).
    pub fn note_revision(&mut self, document_revision: u64, now_secs: f64) -> bool {
        match self.seen {
            Some((seen, _)) if seen == document_revision => false,
            Some(_) => {
                self.seen = Some((document_revision, now_secs));
                true
            }
            None => {
                self.seen = Some((document_revision, f64::NEG_INFINITY));
                false
            }
        }
    }

    /// Seconds to wait before checking `document_revision` at `now_secs`: 0 when the check is
    /// due — the debounce after the last edit has passed, or only the world changed (another
    /// cell, seed, knowledge base or domain is checked at once).
    pub fn wait_secs(&self, document_revision: u64, now_secs: f64) -> f64 {
        let only_the_world_changed = self.checked_revision().is_none_or(|checked| checked == document_revision);
        let edited_at = self.seen.map_or(f64::NEG_INFINITY, |(_, at)| at);
        if only_the_world_changed { 0.0 } else { (edited_at + DIAGNOSTICS_DEBOUNCE_SECS - now_secs).max(0.0) }
    }
    /// `true` if the report is for this document revision in this world.
    pub fn is_current(&self, document_revision: u64, world_key: u64) -> bool {
        self.checked == Some((document_revision, world_key))
    }

    /// The document revision the report was computed for (`None` before the first check or
    /// after [`Diagnostics::invalidate`]).
    pub fn checked_revision(&self) -> Option<u64> {
        self.checked.map(|(revision, _)| revision)
    }

    /// Forgets that the report is current (it stays shown until the next check).
    pub fn invalidate(&mut self) {
        self.checked = None;
    }

    /// Checks `document`; the world is rebuilt (by `world`) only when `world_key` changed.
    pub fn check(
        &mut self,
        document: &TreeDocument,
        import_warnings: &[ImportWarning],
        document_revision: u64,
        world_key: u64,
        world: impl FnOnce() -> CheckWorld,
    ) {
        let world = self.world_for(world_key, world);
        self.report = analyze_with_cache(&world.input(document, import_warnings), &mut self.cache);
        self.checked = Some((document_revision, world_key));
    }

    /// The world for `world_key`, built by `world` (and the cache emptied) when the key changed.
    fn world_for(&mut self, world_key: u64, world: impl FnOnce() -> CheckWorld) -> Rc<CheckWorld> {
        match &self.world {
            Some((key, kept)) if *key == world_key => Rc::clone(kept),
            _ => {
                let built = Rc::new(world());
                self.world = Some((world_key, Rc::clone(&built)));
                self.cache = AnalysisCache::new();
                built
            }
        }
    }

    /// Checks `document` in slices, for a front end without threads: runs the check until
    /// `clock()` (seconds) is `budget_secs` past the call, and carries on with it at the next
    /// call. A check that started runs to its end even if the document changes meanwhile (it
    /// holds the cache the next one reuses); then, if its report is not current, the next call
    /// checks the current revision. Returns `true` while more calls are needed (ask for another
    /// frame).
    #[allow(clippy::too_many_arguments, reason = "the arguments of `check`, the clock and the budget")]
    pub fn check_in_slices(
        &mut self,
        document: &Rc<TreeDocument>,
        import_warnings: &[ImportWarning],
        document_revision: u64,
        world_key: u64,
        world: impl FnOnce() -> CheckWorld,
        clock: impl Fn() -> f64,
        budget_secs: f64,
    ) -> bool {
        let started_secs = clock();
        let mut sliced = match self.sliced.take() {
            Some(sliced) => sliced,
            None if self.is_current(document_revision, world_key) => return false,
            None => {
                let world = self.world_for(world_key, world);
                let cache = std::mem::take(&mut self.cache);
                let analysis = SlicedAnalysis::new(world, Rc::clone(document), import_warnings.to_vec(), cache);
                let stats = SlicedStats { nodes: document.node_count(), ..SlicedStats::default() };
                Sliced { analysis, document_revision, world_key, stats, slices_secs: Vec::new() }
            }
        };
        let mut analysis = sliced.analysis;
        mark_in_browser_trace(SLICE_STARTS);
        let mut step_started_secs = clock();
        let finished = loop {
            let step = analysis.step();
            let now_secs = clock();
            if now_secs - step_started_secs > sliced.stats.longest_step_secs {
                sliced.stats.longest_step_secs = now_secs - step_started_secs;
                sliced.stats.longest_step = sliced.stats.steps;
            }
            sliced.stats.steps += 1;
            step_started_secs = now_secs;
            match step {
                Step::Running(next) if now_secs - started_secs >= budget_secs => break Err(next),
                Step::Running(next) => analysis = next,
                Step::Done { report, cache, .. } => break Ok((report, cache)),
            }
        };
        let slice_secs = clock() - started_secs;
        mark_in_browser_trace(SLICE_ENDS);
        sliced.slices_secs.push(slice_secs);
        match finished {
            Err(running) => {
                self.sliced = Some(Sliced { analysis: running, ..sliced });
                true
            }
            Ok((report, cache)) => {
                self.report = report;
                self.cache = cache;
                self.checked = Some((sliced.document_revision, sliced.world_key));
                let mut sorted = sliced.slices_secs;
                sorted.sort_by(f64::total_cmp);
                self.last_sliced = Some(SlicedStats {
                    frames: u32::try_from(sorted.len()).unwrap_or(u32::MAX),
                    median_slice_secs: sorted[sorted.len() / 2],
                    longest_slice_secs: sorted.last().copied().unwrap_or_default(),
                    total_secs: sorted.iter().sum(),
                    ..sliced.stats
                });
                !self.is_current(document_revision, world_key)
            }
        }
    }

    /// Starts the worker thread that [`Diagnostics::check_in_background`] hands checks to, with
    /// a stack of `stack_bytes` (the walk recurses once per tree level: see
    /// [`umbra_engine::Limits::stack_bytes`]); `wake` is called (from that thread) when a report
    /// is ready, e.g. to request a repaint.
    ///
    /// # Errors
    /// The thread could not be spawned.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn start_worker(&mut self, stack_bytes: usize, wake: impl Fn() + Send + 'static) -> std::io::Result<()> {
        self.worker = Some(background::Worker::spawn(stack_bytes, Box::new(wake))?);
        Ok(())
    }

    /// Hands the check of `document` to the worker thread (see [`Diagnostics::check`]);
    /// `false` (nothing done) without a worker. The report arrives through
    /// [`Diagnostics::receive`]; asking again for the same revision and world does nothing.
    pub fn check_in_background(
        &mut self,
        document: &TreeDocument,
        import_warnings: &[ImportWarning],
        document_revision: u64,
        world_key: u64,
        world: impl FnOnce() -> CheckWorld,
    ) -> bool {
        let Some(worker) = &mut self.worker else { return false };
        worker.submit(document, import_warnings, document_revision, world_key, world);
        true
    }

    /// Takes the newest report the worker finished, if any; `true` if the report changed.
    pub fn receive(&mut self) -> bool {
        let Some(done) = self.worker.as_mut().and_then(background::Worker::receive) else { return false };
        self.report = done.report;
        self.checked = Some((done.document_revision, done.world_key));
        true
    }

    /// `true` while a check runs in slices ([`Diagnostics::check_in_slices`]).
    pub fn is_slicing(&self) -> bool {
        self.sliced.is_some()
    }

    /// `true` while the worker, or a check in slices, checks a revision the report is not for
    /// yet.
    pub fn is_checking(&self) -> bool {
        self.sliced.is_some()
            || self.worker.as_ref().and_then(background::Worker::submitted).is_some_and(|submitted| Some(submitted) != self.checked)
    }

    /// The diagnostics, errors first.
    pub fn all(&self) -> &[Diagnostic] {
        &self.report.diagnostics
    }

    /// Counts by severity: (errors, warnings, infos).
    pub fn counts(&self) -> (usize, usize, usize) {
        (self.report.count(Severity::Error), self.report.count(Severity::Warning), self.report.count(Severity::Info))
    }

    /// The worst severity marking each node of tree `tree`.
    pub fn marks(&self, tree: &str) -> HashMap<NodeId, Severity> {
        let mut marks: HashMap<NodeId, Severity> = HashMap::new();
        for diagnostic in self.all().iter().filter(|d| d.tree() == Some(tree)) {
            for node in diagnostic.nodes_in_tree() {
                let entry = marks.entry(node).or_insert(diagnostic.severity);
                *entry = (*entry).min(diagnostic.severity);
            }
        }
        marks
    }
}

/// A check the worker finished.
// The browser has no worker, so nothing constructs it there.
#[cfg_attr(target_arch = "wasm32", allow(dead_code))]
struct Done {
    report: Report,
    document_revision: u64,
    world_key: u64,
}

/// In the browser there are no threads, so never a worker.
#[cfg(target_arch = "wasm32")]
mod background {
    use umbra_engine::TreeDocument;
    use umbra_engine::analysis::CheckWorld;
    use umbra_engine::format::btcpp::ImportWarning;

    use super::Done;

    /// Has no values.
    pub(super) enum Worker {}

    impl Worker {
        pub fn submit(&mut self, _: &TreeDocument, _: &[ImportWarning], _: u64, _: u64, _: impl FnOnce() -> CheckWorld) {
            match *self {}
        }

        pub fn receive(&mut self) -> Option<Done> {
            match *self {}
        }

        pub fn submitted(&self) -> Option<(u64, u64)> {
            match *self {}
        }
    }
}

/// The worker thread of [`Diagnostics::check_in_background`].
#[cfg(not(target_arch = "wasm32"))]
mod background {
    use std::sync::mpsc::{Receiver, Sender, channel};
    use std::thread::JoinHandle;

    use umbra_engine::TreeDocument;
    use umbra_engine::analysis::{AnalysisCache, CheckWorld, analyze_with_cache};
    use umbra_engine::format::btcpp::ImportWarning;

    use super::Done;

    /// A check to run: a copy of the document, and the world when it changed.
    struct Job {
        document: TreeDocument,
        import_warnings: Vec<ImportWarning>,
        document_revision: u64,
        world_key: u64,
        world: Option<CheckWorld>,
    }

    /// The thread and its two channels. Dropping it closes the job channel, which ends the
    /// thread after its current check.
    pub(super) struct Worker {
        jobs: Option<Sender<Job>>,
        done: Receiver<Done>,
        /// (document revision, world key) of the last job sent, and the world key the worker
        /// has a world for.
        submitted: Option<(u64, u64)>,
        world_sent: Option<u64>,
        thread: Option<JoinHandle<()>>,
    }

    impl Worker {
        pub fn spawn(stack_bytes: usize, wake: Box<dyn Fn() + Send>) -> std::io::Result<Self> {
            let (jobs, incoming) = channel::<Job>();
            let (finished, done) = channel::<Done>();
            let thread = std::thread::Builder::new()
                .name("umbra-diagnostics".to_owned())
                .stack_size(stack_bytes)
                .spawn(move || run(&incoming, &finished, &*wake))?;
            Ok(Self { jobs: Some(jobs), done, submitted: None, world_sent: None, thread: Some(thread) })
        }

        pub fn submit(
            &mut self,
            document: &TreeDocument,
            import_warnings: &[ImportWarning],
            document_revision: u64,
            world_key: u64,
            world: impl FnOnce() -> CheckWorld,
        ) {
            if self.submitted == Some((document_revision, world_key)) {
                return;
            }
            let world = (self.world_sent != Some(world_key)).then(world);
            let job = Job { document: document.clone(), import_warnings: import_warnings.to_vec(), document_revision, world_key, world };
            if let Some(jobs) = &self.jobs
                && jobs.send(job).is_ok()
            {
                self.submitted = Some((document_revision, world_key));
                self.world_sent = Some(world_key);
            }
        }

        /// The newest finished check, if any.
        pub fn receive(&mut self) -> Option<Done> {
            let mut newest = None;
            while let Ok(done) = self.done.try_recv() {
                newest = Some(done);
            }
            newest
        }

        pub fn submitted(&self) -> Option<(u64, u64)> {
            self.submitted
        }
    }

    impl Drop for Worker {
        fn drop(&mut self) {
            self.jobs = None;
            if let Some(thread) = self.thread.take() {
                let _ = thread.join();
            }
        }
    }

    /// Checks jobs until the job channel closes; of jobs that queued up meanwhile only the
    /// newest is checked (with the newest world among them).
    fn run(incoming: &Receiver<Job>, finished: &Sender<Done>, wake: &dyn Fn()) {
        let mut world: Option<(u64, CheckWorld)> = None;
        let mut cache = AnalysisCache::new();
        while let Ok(mut job) = incoming.recv() {
            let mut new_world = job.world.take().map(|world| (job.world_key, world));
            while let Ok(mut newer) = incoming.try_recv() {
                if let Some(world) = newer.world.take() {
                    new_world = Some((newer.world_key, world));
                }
                job = newer;
            }
            if let Some(new_world) = new_world {
                world = Some(new_world);
                cache = AnalysisCache::new();
            }
            let Some((key, world)) = &world else { continue };
            if *key != job.world_key {
                continue;
            }
            let report = analyze_with_cache(&world.input(&job.document, &job.import_warnings), &mut cache);
            if finished.send(Done { report, document_revision: job.document_revision, world_key: job.world_key }).is_err() {
                return;
            }
            wake();
        }
    }
}
