//! The wire format of `umbra serve`'s monitors of running BT.CPP processes, shared by the
//! server (which writes it) and the studio (which reads it).

/// Where a monitor of a running process is (`umbra serve`'s `/api/monitors`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MonitorPhase {
    /// Connecting and downloading the tree.
    Attaching,
    /// Receiving statuses and transitions.
    Attached,
    /// The process went away, refused, or broke the protocol ([`MonitorUpdate::error`] says
    /// which); nothing more will arrive.
    Lost,
    /// Stopped by the user.
    Stopped,
}

/// What `umbra serve` sends a studio watching a process: the one wire format of the browser
/// bridge (`GET /api/monitors/{id}/updates?after=N`), written by the server and read by the
/// studio.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MonitorUpdate {
    /// The process's `host:port`.
    pub address: String,
    /// Where the monitor is.
    pub phase: MonitorPhase,
    /// Why it was lost.
    pub error: Option<String>,
    /// The tree XML ([`super::read_monitored_tree`]), when asked for (`tree=true`).
    pub tree_xml: Option<String>,
    /// The process's clock when recording started, µs since the Unix epoch.
    pub started_usec: i64,
    /// The index of the first transition in `transitions` (transitions the server no longer
    /// keeps are skipped: then it is more than `after`).
    pub first: u64,
    /// Transitions as `[µs since started, uid, status byte]` (BT.CPP's bytes: 0 IDLE … 4
    /// SKIPPED).
    pub transitions: Vec<[u64; 3]>,
    /// Every node's status as last polled: `[uid, status byte]` (10 + s: IDLE after s).
    pub statuses: Vec<[u16; 2]>,
    /// The blackboards by tree instance, as last polled.
    pub blackboards: serde_json::Map<String, serde_json::Value>,
    /// Requests for transitions that came back with BT.CPP's whole buffer (1,000): some
    /// transitions before them may be missing (the statuses are right regardless).
    #[serde(default)]
    pub full_buffers: u64,
    /// The hooks the process has (breakpoints and status injections).
    #[serde(default)]
    pub hooks: Vec<MonitorHook>,
    /// The node waiting at its breakpoint, if one is (the process's tick is blocked until it
    /// is released: [`UnlockRequest`]).
    #[serde(default)]
    pub waiting_at: Option<u16>,
    /// The number of transitions there were when `statuses` was polled: a node with a
    /// transition from this index on has changed since.
    #[serde(default)]
    pub statuses_at: u64,
}

/// A hook on one node of the process (BT.CPP acts before the node is ticked): a breakpoint,
/// or a status the node returns instead of running (status injection). `POST
/// /api/monitors/{id}/hooks` takes one; updates list them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct MonitorHook {
    /// The node's uid.
    pub uid: u16,
    /// `true`: the node waits until released; `false`: it returns `status` without running.
    pub breakpoint: bool,
    /// What it returns (for a breakpoint: when released without another status; `skipped`
    /// ticks it as usual).
    pub status: crate::status::Status,
    /// Removed after it acted once.
    #[serde(default)]
    pub once: bool,
}

/// `POST /api/monitors/{id}/unlock`: release the node waiting at its breakpoint, with the status
/// it returns (`skipped`: tick it as usual), removing the breakpoint if `remove`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct UnlockRequest {
    /// The node's uid.
    pub uid: u16,
    /// What it returns.
    pub status: crate::status::Status,
    /// Remove its breakpoint too.
    #[serde(default)]
    pub remove: bool,
}

impl MonitorUpdate {
    /// The polled statuses decoded: `None` for IDLE, also after a status (bytes outside
    /// BT.CPP's are dropped).
    pub fn decoded_statuses(&self) -> Vec<(u16, Option<crate::status::Status>)> {
        self.statuses
            .iter()
            .filter_map(|&[uid, byte]| {
                let byte = u8::try_from(byte).ok()?;
                let status = if byte >= 10 { Ok(None) } else { crate::format::btlog::status_from_byte(byte) };
                Some((uid, status.ok()?))
            })
            .collect()
    }

    /// The transitions decoded (statuses outside BT.CPP's bytes are dropped).
    pub fn decoded_transitions(&self) -> Vec<crate::format::btlog::Transition> {
        self.transitions
            .iter()
            .filter_map(|&[offset_usec, uid, status]| {
                let uid = u16::try_from(uid).ok()?;
                let status = crate::format::btlog::status_from_byte(u8::try_from(status).ok()?).ok()?;
                Some(crate::format::btlog::Transition { offset_usec, uid, status })
            })
            .collect()
    }
}
