//! Runs on a server (`umbra serve`'s `/api/runs`): what a front end sends to start one and what
//! it gets back. Only data, so the studio in the browser and the server share one definition.

use serde::{Deserialize, Serialize};

/// `POST /api/runs`: run a tree document in a cell.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunRequest {
    /// The tree document: Umbra JSON or BehaviorTree.CPP XML text.
    pub document: String,
    /// The cell's name (`conveyor`, `lamp`, …).
    pub cell: String,
    /// The seed of every random stream of the cell.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// The cell's configuration (its JSON schema; default: the cell's defaults).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub config: Option<serde_json::Value>,
    /// Stop after this many ticks (default: the cell's; at most the server's limit).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_ticks: Option<u64>,
    /// The store version the document was opened from (`org/name@version`), recorded as the
    /// provenance of the run's recording.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tree_version: Option<String>,
}

fn default_seed() -> u64 {
    1
}

/// Where a run is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RunState {
    /// Ticking.
    Running,
    /// Ran to its end (the task finished or the tick budget was spent).
    Finished,
    /// Stopped on request.
    Stopped,
    /// Stopped by an error (the message says which).
    Failed,
}

/// A run, as the server reports it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunInfo {
    /// The run's id (`run-…`), also its recording's id.
    pub id: String,
    /// The cell.
    pub cell: String,
    /// The seed.
    pub seed: u64,
    /// Where it is.
    pub state: RunState,
    /// Ticks done so far.
    pub ticks: u64,
    /// The tick budget.
    pub max_ticks: u64,
    /// The rerun web viewer, connected to this run (a path on the same server).
    pub viewer_url: String,
    /// The run's rerun gRPC server (`rerun+http://127.0.0.1:PORT/proxy`) while it is kept live.
    pub grpc_url: Option<String>,
    /// The `.rrd` recording (a path on the same server), complete once the run has ended.
    pub recording_url: String,
    /// The store version the document came from, if any.
    pub tree_version: Option<String>,
    /// Why it failed, or what stopped it.
    pub message: Option<String>,
    /// The simulation report (as `umbra sim --format json` prints it), once it has ended.
    pub report: Option<serde_json::Value>,
}

/// `POST /api/runs/{id}/publish`: publish a run's recording to the store as a `recording`
/// artifact, with the run's provenance.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PublishRunRequest {
    /// `org/name@version` to publish as.
    pub artifact: String,
    /// What it shows.
    #[serde(default)]
    pub description: String,
    /// The sovereignty policy (JSON of the store's `Policy`; default: private).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub policy: Option<serde_json::Value>,
}
