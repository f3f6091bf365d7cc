//! Streaming a dispatched run — several trees on one robot (thesis §6.3, Fig 6.7) — to rerun:
//! - `world/…`, `signals/…`: the cell's scene, as for one tree;
//! - `dispatcher/trees/NAME`: a `StateChange` lane per tree (RUNNING while the robot works on
//!   it, READY, PAUSED, SUCCESS, FAILURE), logged when it changes;
//! - `log/dispatcher`: a `TextLog` of the dispatcher's events (paused, resumed by a rule, the
//!   robot taking over from a late human, finished) and of what each paused tree waits for;
//! - `metrics/NAME`: the cell's metrics.

use rerun::RecordingStream;
use umbra_cells::CellError;
use umbra_cells::hrc::{DispatchView, TreeRow, describe_event};
use umbra_engine::dispatch::{DispatchEvent, TreeList};

use crate::observer_error;
use crate::scene_log::SceneLog;

/// Streams a dispatched run: call [`DispatchStreamer::observe`] after every tick.
pub struct DispatchStreamer {
    stream: RecordingStream,
    scene: SceneLog,
    started: bool,
    /// The last logged state of each tree's lane.
    states: Vec<&'static str>,
    /// The last logged waiting text of each tree.
    waits: Vec<String>,
}

impl DispatchStreamer {
    /// A streamer writing to `stream`.
    pub fn new(stream: RecordingStream) -> Self {
        stream.set_log_time_enabled(false);
        stream.set_log_tick_enabled(false);
        Self { stream, scene: SceneLog::default(), started: false, states: Vec::new(), waits: Vec::new() }
    }

    /// Logs the tick `view` shows.
    pub fn observe(&mut self, view: &dyn DispatchView) -> Result<(), CellError> {
        let log = |result: rerun::RecordingStreamResult<()>| result.map_err(|e| observer_error("log", e));
        let trees = view.trees();
        if !self.started {
            self.started = true;
            SceneLog::log_static(&self.stream, |scene| view.static_scene(scene))?;
            let configuration = rerun::StateConfiguration::new()
                .with_values(["RUNNING", "READY", "PAUSED", "SUCCESS", "FAILURE"])
                .with_colors([0xE6A0_14FF_u32, 0x8C8C_8CFF, 0x3878_E6FF, 0x2EA0_43FF, 0xDA36_33FF]);
            for tree in &trees {
                log(self.stream.log_static(lane(&tree.name), &configuration))?;
            }
            self.states = vec![""; trees.len()];
            self.waits = vec![String::new(); trees.len()];
        }
        self.stream.set_time_sequence("tick", i64::try_from(view.tick()).unwrap_or(i64::MAX));
        self.stream.set_duration_secs("sim_time", view.sim_time_secs());
        for (index, tree) in trees.iter().enumerate() {
            let state = state_name(tree);
            if self.states.get(index) != Some(&state) {
                log(self.stream.log(lane(&tree.name), &rerun::StateChange::single(state)))?;
                if let Some(slot) = self.states.get_mut(index) {
                    *slot = state;
                }
            }
            let waits: Vec<String> = tree.waiting.iter().map(|(task, unmet)| format!("{task} needs {}", unmet.join(" "))).collect();
            let text = waits.join("; ");
            if self.waits.get(index).is_some_and(|last| *last != text) {
                if !text.is_empty() {
                    let line = format!("{} waits: {text}", tree.name);
                    log(self.stream.log("log/dispatcher", &rerun::TextLog::new(line).with_level(rerun::TextLogLevel::DEBUG)))?;
                }
                if let Some(slot) = self.waits.get_mut(index) {
                    *slot = text;
                }
            }
        }
        for event in view.events() {
            let level =
                if matches!(event, DispatchEvent::RobotTakesOver { .. }) { rerun::TextLogLevel::WARN } else { rerun::TextLogLevel::INFO };
            let text = describe_event(event, &trees);
            log(self.stream.log("log/dispatcher", &rerun::TextLog::new(text).with_level(level)))?;
        }
        self.scene.log_tick(&self.stream, |scene| view.scene(scene))?;
        for metric in view.metrics() {
            log(self.stream.log(format!("metrics/{}", metric.name), &rerun::Scalars::single(metric.value)))?;
        }
        Ok(())
    }
}

fn lane(name: &str) -> String {
    format!("dispatcher/trees/{}", crate::slug(name))
}

fn state_name(tree: &TreeRow) -> &'static str {
    match tree.list {
        TreeList::Ready if tree.current => "RUNNING",
        TreeList::Ready => "READY",
        TreeList::Paused => "PAUSED",
        TreeList::Finished(umbra_engine::Status::Success) => "SUCCESS",
        TreeList::Finished(_) => "FAILURE",
    }
}
