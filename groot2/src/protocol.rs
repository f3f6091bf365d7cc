//! The messages of the Groot2 protocol (BehaviorTree.CPP 4's `groot2_protocol.h` and
//! `Groot2Publisher`), protocol version 2. Pure encoding and decoding; the one reader and
//! writer of each message for both the client and the publisher.
//!
//! A request is a multipart message whose first part is a 6-byte header — protocol (1 byte, 2),
//! request type (1 byte, an ASCII letter), request id (4 bytes, little-endian, random) — and
//! whose second part, where the type has one, is its argument. A reply starts with the same 6
//! bytes followed by the 16-byte id of the published tree (a UUID drawn when the publisher
//! starts: a new id means the process restarted), then the answer. A refused request is
//! answered by the two parts `error`, *reason*.
//!
//! | Request | Argument | Answer |
//! |---|---|---|
//! | `T` full tree | — | the tree XML ([`umbra_engine::format::monitored`]) |
//! | `S` status | — | 3 bytes per node: uid (2), status (1; 10 + s for IDLE after s) |
//! | `B` blackboard | instance names joined by `;` | MessagePack of `{instance: {entry: value}}` |
//! | `I` / `R` hook insert / remove | a hook as JSON ([`Hook`]) | — |
//! | `U` breakpoint unlock | `{uid, desired_status, position, remove_when_done}` | — |
//! | `D` hooks dump | — | JSON array of hooks |
//! | `A` / `X` remove / disable all hooks | — | — |
//! | `r` toggle recording | `start` or `stop` | on start: the process's time, µs since the epoch |
//! | `t` transitions | — | 9 bytes per transition since the last request (at most 1,000): µs since recording started (6), uid (2), status (1) |
//!
//! The publisher's second socket (port + 1, PUB) announces a reached breakpoint as a message of
//! a request header (type `N`) and the node's uid in decimal.

use umbra_engine::Status;
use umbra_engine::format::btlog::{Transition, status_byte, status_from_byte};

/// The protocol version of BT.CPP 4.
pub const PROTOCOL_ID: u8 = 2;

/// The reply header's size: the request header and the tree id.
pub const REPLY_HEADER_BYTES: usize = 22;

/// The kinds of request.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum RequestKind {
    /// The tree XML.
    FullTree,
    /// Every node's status.
    Status,
    /// Blackboards by instance name.
    Blackboard,
    /// Insert or update a hook (breakpoint or status injection).
    HookInsert,
    /// Remove a hook.
    HookRemove,
    /// Sent by the publisher (PUB socket): a breakpoint was reached.
    BreakpointReached,
    /// Release a node waiting at a breakpoint.
    BreakpointUnlock,
    /// The hooks.
    HooksDump,
    /// Remove every hook (a monitor does this before it leaves).
    RemoveAllHooks,
    /// Disable every hook.
    DisableAllHooks,
    /// Start or stop recording transitions.
    ToggleRecording,
    /// The transitions recorded since the last such request.
    GetTransitions,
}

impl RequestKind {
    /// The type byte.
    pub fn byte(self) -> u8 {
        match self {
            Self::FullTree => b'T',
            Self::Status => b'S',
            Self::Blackboard => b'B',
            Self::HookInsert => b'I',
            Self::HookRemove => b'R',
            Self::BreakpointReached => b'N',
            Self::BreakpointUnlock => b'U',
            Self::HooksDump => b'D',
            Self::RemoveAllHooks => b'A',
            Self::DisableAllHooks => b'X',
            Self::ToggleRecording => b'r',
            Self::GetTransitions => b't',
        }
    }

    /// The kind a type byte names.
    pub fn from_byte(byte: u8) -> Option<Self> {
        Some(match byte {
            b'T' => Self::FullTree,
            b'S' => Self::Status,
            b'B' => Self::Blackboard,
            b'I' => Self::HookInsert,
            b'R' => Self::HookRemove,
            b'N' => Self::BreakpointReached,
            b'U' => Self::BreakpointUnlock,
            b'D' => Self::HooksDump,
            b'A' => Self::RemoveAllHooks,
            b'X' => Self::DisableAllHooks,
            b'r' => Self::ToggleRecording,
            b't' => Self::GetTransitions,
            _ => return None,
        })
    }
}

/// Why a message could not be decoded.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct ProtocolError(pub String);

fn error(message: impl Into<String>) -> ProtocolError {
    ProtocolError(message.into())
}

/// The first part of a request.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RequestHeader {
    /// Chosen by the requester; the reply repeats it.
    pub id: u32,
    /// What is asked.
    pub kind: RequestKind,
}

impl RequestHeader {
    /// The 6 bytes on the wire.
    pub fn encode(self) -> [u8; 6] {
        let id = self.id.to_le_bytes();
        [PROTOCOL_ID, self.kind.byte(), id[0], id[1], id[2], id[3]]
    }

    /// Reads the 6 bytes of a header.
    pub fn decode(bytes: &[u8]) -> Result<Self, ProtocolError> {
        let bytes: [u8; 6] = bytes.try_into().map_err(|_| error(format!("a request header of {} bytes; expected 6", bytes.len())))?;
        if bytes[0] != PROTOCOL_ID {
            return Err(error(format!("protocol {}; expected {PROTOCOL_ID} (BehaviorTree.CPP 4)", bytes[0])));
        }
        let kind =
            RequestKind::from_byte(bytes[1]).ok_or_else(|| error(format!("the request type {:?} is not known", char::from(bytes[1]))))?;
        Ok(Self { id: u32::from_le_bytes([bytes[2], bytes[3], bytes[4], bytes[5]]), kind })
    }
}

/// The first part of a reply.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ReplyHeader {
    /// The request answered.
    pub request: RequestHeader,
    /// The published tree's id (new when the process restarts).
    pub tree_id: [u8; 16],
}

impl ReplyHeader {
    /// The 22 bytes on the wire.
    pub fn encode(self) -> [u8; REPLY_HEADER_BYTES] {
        let mut bytes = [0; REPLY_HEADER_BYTES];
        bytes[..6].copy_from_slice(&self.request.encode());
        bytes[6..].copy_from_slice(&self.tree_id);
        bytes
    }

    /// Reads the 22 bytes of a reply header.
    pub fn decode(bytes: &[u8]) -> Result<Self, ProtocolError> {
        if bytes.len() != REPLY_HEADER_BYTES {
            return Err(error(format!("a reply header of {} bytes; expected {REPLY_HEADER_BYTES}", bytes.len())));
        }
        let request = RequestHeader::decode(&bytes[..6])?;
        let mut tree_id = [0; 16];
        tree_id.copy_from_slice(&bytes[6..]);
        Ok(Self { request, tree_id })
    }
}

/// A node's status as the publisher reports it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PublishedStatus {
    /// The status now (`None`: IDLE).
    pub status: Option<Status>,
    /// For an idle node that was reset after it ran: what it returned last (Groot2 shows it
    /// faded).
    pub before_idle: Option<Status>,
}

impl PublishedStatus {
    /// The status byte: BT.CPP's `NodeStatus`, or 10 + the status before an IDLE.
    pub fn byte(self) -> u8 {
        match (self.status, self.before_idle) {
            (None, Some(before)) if before != Status::Skipped => 10 + status_byte(Some(before)),
            (status, _) => status_byte(status),
        }
    }
}

/// Reads a status answer: 3 bytes per node.
pub fn decode_statuses(bytes: &[u8]) -> Result<Vec<(u16, PublishedStatus)>, ProtocolError> {
    if !bytes.len().is_multiple_of(3) {
        return Err(error(format!("a status answer of {} bytes; expected 3 per node", bytes.len())));
    }
    bytes
        .chunks_exact(3)
        .map(|entry| {
            let uid = u16::from_le_bytes([entry[0], entry[1]]);
            let unknown = |byte: u8| error(format!("node {uid} has the status byte {byte}; expected 0–4 or 11–13"));
            let status = match entry[2] {
                idle_after @ 11..=13 => PublishedStatus { status: None, before_idle: status_from_byte(idle_after - 10).map_err(unknown)? },
                byte => PublishedStatus { status: status_from_byte(byte).map_err(unknown)?, before_idle: None },
            };
            Ok((uid, status))
        })
        .collect()
}

/// Writes a status answer.
pub fn encode_statuses(statuses: impl IntoIterator<Item = (u16, PublishedStatus)>) -> Vec<u8> {
    let mut bytes = Vec::new();
    for (uid, published) in statuses {
        bytes.extend_from_slice(&uid.to_le_bytes());
        bytes.push(published.byte());
    }
    bytes
}

/// Reads a transitions answer: 9 bytes each.
pub fn decode_transitions(bytes: &[u8]) -> Result<Vec<Transition>, ProtocolError> {
    if !bytes.len().is_multiple_of(9) {
        return Err(error(format!("a transitions answer of {} bytes; expected 9 per transition", bytes.len())));
    }
    bytes
        .chunks_exact(9)
        .map(|record| {
            let mut offset = [0_u8; 8];
            offset[..6].copy_from_slice(&record[..6]);
            let uid = u16::from_le_bytes([record[6], record[7]]);
            let status =
                status_from_byte(record[8]).map_err(|byte| error(format!("a transition of node {uid} to the status byte {byte}")))?;
            Ok(Transition { offset_usec: u64::from_le_bytes(offset), uid, status })
        })
        .collect()
}

/// Writes a transitions answer (offsets beyond 6 bytes, 8.9 years, are cut as BT.CPP cuts them).
pub fn encode_transitions(transitions: &[Transition]) -> Vec<u8> {
    let mut bytes = Vec::with_capacity(transitions.len() * 9);
    for transition in transitions {
        bytes.extend_from_slice(&transition.offset_usec.to_le_bytes()[..6]);
        bytes.extend_from_slice(&transition.uid.to_le_bytes());
        bytes.push(status_byte(transition.status));
    }
    bytes
}

/// Reads a blackboard answer: MessagePack of `{instance: {entry: value}}` (an empty answer, as
/// BT.CPP sends for no known instance, is an empty object).
pub fn decode_blackboards(bytes: &[u8]) -> Result<serde_json::Map<String, serde_json::Value>, ProtocolError> {
    if bytes.is_empty() {
        return Ok(serde_json::Map::new());
    }
    match rmp_serde::from_slice::<serde_json::Value>(bytes)
        .map_err(|source| error(format!("the blackboards are not MessagePack: {source}")))?
    {
        serde_json::Value::Object(map) => Ok(map),
        serde_json::Value::Null => Ok(serde_json::Map::new()),
        other => Err(error(format!("the blackboards are {other}; expected a map of instances"))),
    }
}

/// Writes a blackboard answer.
pub fn encode_blackboards(blackboards: &serde_json::Map<String, serde_json::Value>) -> Vec<u8> {
    rmp_serde::to_vec(blackboards).unwrap_or_default()
}

/// Where a hook acts: before the node is ticked (the only position BT.CPP 4.8 executes).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HookPosition {
    /// Before the tick.
    Pre,
    /// After the tick.
    Post,
}

/// What a hook does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HookMode {
    /// The node waits until a monitor unlocks it, then returns the status it is given.
    Breakpoint,
    /// The node is not ticked and returns `desired_status` (status injection).
    Replace,
}

/// A hook on one node, as JSON in `I`, `R` and `D` messages.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Hook {
    /// The node's uid.
    pub uid: u16,
    /// Where it acts.
    pub position: HookPosition,
    /// What it does.
    pub mode: HookMode,
    /// Removed after it acted once.
    pub once: bool,
    /// Acts only while enabled.
    pub enabled: bool,
    /// What the node returns (`Skipped` lets it tick normally after a breakpoint).
    pub desired_status: Status,
}

impl Hook {
    /// The JSON BT.CPP's `from_json` reads.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "uid": self.uid,
            "position": match self.position { HookPosition::Pre => 0, HookPosition::Post => 1 },
            "mode": match self.mode { HookMode::Breakpoint => 0, HookMode::Replace => 1 },
            "once": self.once,
            "enabled": self.enabled,
            "desired_status": status_name(Some(self.desired_status)),
        })
    }

    /// Reads a hook as BT.CPP's `to_json` writes it.
    pub fn from_json(value: &serde_json::Value) -> Result<Self, ProtocolError> {
        let field = |name: &str| value.get(name).ok_or_else(|| error(format!("a hook without `{name}`: {value}")));
        let uid =
            field("uid")?.as_u64().and_then(|uid| u16::try_from(uid).ok()).ok_or_else(|| error("a hook's uid is not a 16-bit number"))?;
        let position = match field("position")?.as_u64() {
            Some(0) => HookPosition::Pre,
            Some(1) => HookPosition::Post,
            _ => return Err(error("a hook's position is not 0 (PRE) or 1 (POST)")),
        };
        let mode = match field("mode")?.as_u64() {
            Some(0) => HookMode::Breakpoint,
            Some(1) => HookMode::Replace,
            _ => return Err(error("a hook's mode is not 0 (BREAKPOINT) or 1 (REPLACE)")),
        };
        let flag = |name: &str| field(name)?.as_bool().ok_or_else(|| error(format!("a hook's `{name}` is not true or false")));
        let desired = field("desired_status")?.as_str().unwrap_or_default();
        let desired_status = status_by_name(desired)
            .flatten()
            .ok_or_else(|| error(format!("a hook's desired status {desired:?}; expected SUCCESS, FAILURE, RUNNING or SKIPPED")))?;
        Ok(Self { uid, position, mode, once: flag("once")?, enabled: flag("enabled")?, desired_status })
    }
}

/// The `breakpoint unlock` argument: release `uid` with `desired_status` (`Skipped`: tick it as
/// usual), removing its hook if `remove`.
pub fn unlock_json(uid: u16, desired_status: Status, remove: bool) -> serde_json::Value {
    serde_json::json!({ "uid": uid, "desired_status": status_name(Some(desired_status)), "position": 0, "remove_when_done": remove })
}

/// BT.CPP's spelling of a status (`IDLE` for `None`).
pub fn status_name(status: Option<Status>) -> &'static str {
    match status {
        None => "IDLE",
        Some(Status::Running | Status::Paused) => "RUNNING",
        Some(Status::Success) => "SUCCESS",
        Some(Status::Failure) => "FAILURE",
        Some(Status::Skipped) => "SKIPPED",
    }
}

/// The status BT.CPP spells `name` (`Some(None)` for IDLE; `None` if it is not a status).
pub fn status_by_name(name: &str) -> Option<Option<Status>> {
    Some(match name {
        "IDLE" => None,
        "RUNNING" => Some(Status::Running),
        "SUCCESS" => Some(Status::Success),
        "FAILURE" => Some(Status::Failure),
        "SKIPPED" => Some(Status::Skipped),
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;

    #[test]
    fn headers_round_trip_and_bad_ones_say_what_was_expected() {
        let header = RequestHeader { id: 0xdead_beef, kind: RequestKind::Blackboard };
        assert_eq!(header.encode(), [2, b'B', 0xef, 0xbe, 0xad, 0xde]);
        assert_eq!(RequestHeader::decode(&header.encode()).unwrap(), header);
        let reply = ReplyHeader { request: header, tree_id: [9; 16] };
        assert_eq!(ReplyHeader::decode(&reply.encode()).unwrap(), reply);
        assert!(RequestHeader::decode(&[1, b'T', 0, 0, 0, 0]).unwrap_err().0.contains("protocol 1"));
        assert!(RequestHeader::decode(&[2, b'?', 0, 0, 0, 0]).unwrap_err().0.contains("'?'"));
        assert!(ReplyHeader::decode(b"error").unwrap_err().0.contains("5 bytes"));
        for byte in 0..=u8::MAX {
            if let Some(kind) = RequestKind::from_byte(byte) {
                assert_eq!(kind.byte(), byte);
            }
        }
    }

    #[test]
    fn statuses_and_transitions_round_trip() {
        let statuses = vec![
            (1, PublishedStatus { status: Some(Status::Running), before_idle: None }),
            (2, PublishedStatus { status: None, before_idle: Some(Status::Failure) }),
            (700, PublishedStatus { status: None, before_idle: None }),
        ];
        let bytes = encode_statuses(statuses.clone());
        assert_eq!(bytes, [1, 0, 1, 2, 0, 13, 188, 2, 0]);
        assert_eq!(decode_statuses(&bytes).unwrap(), statuses);
        assert!(decode_statuses(&[1, 0, 9]).unwrap_err().0.contains("status byte 9"));
        assert!(decode_statuses(&[1, 0]).is_err());
        let transitions = vec![
            Transition { offset_usec: 1 << 40, uid: 3, status: Some(Status::Success) },
            Transition { offset_usec: 5, uid: 9, status: None },
        ];
        assert_eq!(decode_transitions(&encode_transitions(&transitions)).unwrap(), transitions);
        assert!(decode_transitions(&[0; 10]).is_err());
    }

    #[test]
    fn blackboards_and_hooks_round_trip() {
        let mut blackboards = serde_json::Map::new();
        blackboards.insert("MainTree".to_owned(), serde_json::json!({ "x": 1, "name": "a" }));
        assert_eq!(decode_blackboards(&encode_blackboards(&blackboards)).unwrap(), blackboards);
        assert!(decode_blackboards(&[]).unwrap().is_empty());
        assert!(decode_blackboards(&[0xc1]).is_err());
        let hook = Hook {
            uid: 4,
            position: HookPosition::Pre,
            mode: HookMode::Replace,
            once: true,
            enabled: true,
            desired_status: Status::Failure,
        };
        assert_eq!(Hook::from_json(&hook.to_json()).unwrap(), hook);
        assert!(Hook::from_json(&serde_json::json!({ "uid": 1 })).unwrap_err().0.contains("without `position`"));
    }
}
