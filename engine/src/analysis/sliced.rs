//! [`SlicedAnalysis`]: the document check cut into short steps, for a front end without a thread
//! to run it on (the studio in the browser), which gives it a few milliseconds per frame.
//!
//! The check is one `async` function ([`super::analyze_in_slices`]) whose per-node checks and
//! walk count units of work ([`Pacer`]) and are pending after every [`UNITS_PER_STEP`] of them;
//! nothing is awaited but those pauses, so no executor is needed: a step polls the future once.
//! [`super::analyze_with_cache`] polls the same function without pauses, so both give the same
//! report.

use std::pin::Pin;
use std::rc::Rc;
use std::task::{Context, Poll, Waker};

use super::{AnalysisCache, CheckWorld, Report, analyze_in_slices};
use crate::format::btcpp::ImportWarning;
use crate::tree::TreeDocument;

/// The most units of work — nodes checked for structure and binding, nodes visited by the walk,
/// node models or effects inferred — a step does (with their SAT queries). Between them a step
/// may also measure the SubTree expansion, build the symbolic state when the world changed, or
/// run the checks of whole trees (PHAST shape, SubTree recursion).
pub const UNITS_PER_STEP: u32 = 16;

/// The check of one document in one world, a step at a time ([`SlicedAnalysis::step`]). It owns
/// what it checks, so it can live across frames; its report is the one
/// [`super::analyze_with_cache`] gives for the same input and cache.
pub struct SlicedAnalysis {
    running: Pin<Box<dyn Future<Output = (Report, AnalysisCache)>>>,
    steps: u64,
}

/// What a step of a [`SlicedAnalysis`] left.
#[allow(
    clippy::large_enum_variant,
    reason = "returned by each step and matched at once; boxing the finished check only adds an allocation"
)]
pub enum Step {
    /// More steps are needed.
    Running(SlicedAnalysis),
    /// The check finished.
    Done {
        /// The diagnostics, errors first.
        report: Report,
        /// What the check kept, for the next check in the same world.
        cache: AnalysisCache,
        /// How many steps the check took.
        steps: u64,
    },
}

impl SlicedAnalysis {
    /// Prepares the check of `document` (imported with `import_warnings`) in `world`, reusing
    /// `cache` from an earlier check in the same world; nothing runs before the first step.
    /// The document is shared: an editor that changes it meanwhile copies it first.
    pub fn new(world: Rc<CheckWorld>, document: Rc<TreeDocument>, import_warnings: Vec<ImportWarning>, mut cache: AnalysisCache) -> Self {
        let running = Box::pin(async move {
            let input = world.input(&document, &import_warnings);
            let report = analyze_in_slices(&input, &mut cache, Some(UNITS_PER_STEP)).await;
            (report, cache)
        });
        Self { running, steps: 0 }
    }

    /// Runs the check up to its next pause (see [`UNITS_PER_STEP`]).
    #[must_use]
    pub fn step(mut self) -> Step {
        self.steps += 1;
        match self.running.as_mut().poll(&mut Context::from_waker(Waker::noop())) {
            Poll::Ready((report, cache)) => Step::Done { report, cache, steps: self.steps },
            Poll::Pending => Step::Running(self),
        }
    }
}

/// Polls `future` until it is ready (it only ever waits for a [`Pause`], which is ready when
/// polled again).
pub(super) fn run_to_end<T>(future: impl Future<Output = T>) -> T {
    let mut future = std::pin::pin!(future);
    let mut context = Context::from_waker(Waker::noop());
    loop {
        if let Poll::Ready(value) = future.as_mut().poll(&mut context) {
            return value;
        }
    }
}

/// Polls `future` until it is ready, or until `stop()` (asked before every poll) is true: `None`
/// then.
pub(super) fn run_unless<T>(future: impl Future<Output = T>, mut stop: impl FnMut() -> bool) -> Option<T> {
    let mut future = std::pin::pin!(future);
    let mut context = Context::from_waker(Waker::noop());
    loop {
        if stop() {
            return None;
        }
        if let Poll::Ready(value) = future.as_mut().poll(&mut context) {
            return Some(value);
        }
    }
}

/// Counts units of work of an analysis and pauses it once per `every` units (never without).
pub(super) struct Pacer {
    every: Option<u32>,
    since: u32,
}

impl Pacer {
    /// Pauses every `every` units, or never.
    pub fn new(every: Option<u32>) -> Self {
        Self { every, since: 0 }
    }

    /// Counts one unit of work; pauses if it completes a step.
    pub async fn unit(&mut self) {
        let Some(every) = self.every else { return };
        self.since += 1;
        if self.since >= every {
            self.pause().await;
        }
    }

    /// Ends the step here (between phases of the check), if it pauses at all.
    pub async fn pause(&mut self) {
        if self.every.is_some() {
            self.since = 0;
            Pause::default().await;
        }
    }

    /// `true` if it pauses.
    pub fn pauses(&self) -> bool {
        self.every.is_some()
    }
}

/// A future that is pending once: where a sliced analysis gives control back to its caller.
#[derive(Default)]
struct Pause {
    paused: bool,
}

impl Future for Pause {
    type Output = ();

    fn poll(mut self: Pin<&mut Self>, context: &mut Context<'_>) -> Poll<()> {
        if self.paused {
            return Poll::Ready(());
        }
        self.paused = true;
        context.waker().wake_by_ref();
        Poll::Pending
    }
}
