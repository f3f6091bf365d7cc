//! BehaviorTree.CPP's run logs: the `.btlog` files its `FileLogger2` writes (and Groot2
//! replays). The one reader of the format; all integers are little-endian:
//!
//! | Bytes | What |
//! |---|---|
//! | 18 | `BTCPP4-FileLogger2` |
//! | 1 | the protocol version (1) |
//! | 4 | the length of the XML that follows (signed) |
//! | n | the tree as BT.CPP's `WriteTreeToXML` writes it: every node with a `_uid`, one `<BehaviorTree>` per tree instance with its `_fullpath` |
//! | 8 | when the log started, in microseconds since the Unix epoch |
//! | 9 each | a status transition: microseconds since the start (6 bytes), the node's uid (2), its new status (1: 0 IDLE, 1 RUNNING, 2 SUCCESS, 3 FAILURE, 4 SKIPPED) |
//!
//! A log cut short (the process was killed while it wrote) keeps the transitions before the cut
//! and says how many bytes were left over.

use thiserror::Error;

use super::monitored::{MonitoredTree, MonitoredTreeError, read_monitored_tree};

use crate::limits::{LimitExceeded, Limits};
use crate::status::Status;

/// The magic bytes a `.btlog` starts with.
pub const MAGIC: &[u8; 18] = b"BTCPP4-FileLogger2";

/// A `.btlog`, read.
#[derive(Clone, Debug, PartialEq)]
pub struct BtLog {
    /// The protocol version byte (1 for BT.CPP 4).
    pub protocol: u8,
    /// The tree the log embeds, with its nodes by uid.
    pub tree: MonitoredTree,
    /// When the log started, microseconds since the Unix epoch.
    pub start_usec: i64,
    /// The status transitions, in the order they were logged.
    pub transitions: Vec<Transition>,
    /// Bytes after the last whole transition (a log cut short); 0 normally.
    pub trailing_bytes: usize,
}

/// One status change of one node.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Transition {
    /// Microseconds since [`BtLog::start_usec`].
    pub offset_usec: u64,
    /// The node's uid ([`MonitoredTree::nodes`]).
    pub uid: u16,
    /// Its new status; `None` for IDLE (the node was reset or halted).
    pub status: Option<Status>,
}

/// Why a `.btlog` could not be read: where in the file, and what was expected there.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum BtLogError {
    /// The file breaks the format at `offset`.
    #[error("byte {offset}: {message}")]
    Format {
        /// Byte offset in the file.
        offset: usize,
        /// What was expected.
        message: String,
    },
    /// The file is larger than the limits allow.
    #[error(transparent)]
    Limit(#[from] LimitExceeded),
    /// The embedded tree XML cannot be read.
    #[error("the tree XML at byte {offset}: {source}")]
    Tree {
        /// Where the XML starts in the file.
        offset: usize,
        /// Why it cannot be read.
        source: MonitoredTreeError,
    },
}

fn format_error(offset: usize, message: impl Into<String>) -> BtLogError {
    BtLogError::Format { offset, message: message.into() }
}

/// Reads a `.btlog` within `limits` (its size is checked against [`Limits::max_file_bytes`]).
pub fn read_btlog(bytes: &[u8], limits: &Limits) -> Result<BtLog, BtLogError> {
    limits.check_bytes(|| "the .btlog".to_owned(), bytes.len())?;
    if !bytes.starts_with(MAGIC) {
        return Err(format_error(0, "expected `BTCPP4-FileLogger2` (a log written by BehaviorTree.CPP 4's FileLogger2)"));
    }
    let mut at = MAGIC.len();
    let protocol = *bytes.get(at).ok_or_else(|| format_error(at, "expected the protocol byte"))?;
    if protocol != 1 {
        return Err(format_error(at, format!("protocol {protocol}; this reader knows protocol 1 (BehaviorTree.CPP 4)")));
    }
    at += 1;
    let xml_length = take::<4>(bytes, at, "the length of the tree XML")?;
    let xml_length =
        usize::try_from(i32::from_le_bytes(xml_length)).map_err(|_| format_error(at, "the length of the tree XML is negative"))?;
    at += 4;
    let xml_bytes = bytes
        .get(at..at + xml_length)
        .ok_or_else(|| format_error(at, format!("expected {xml_length} bytes of tree XML, found {}", bytes.len() - at)))?;
    let xml = String::from_utf8(xml_bytes.to_vec())
        .map_err(|error| format_error(at + error.utf8_error().valid_up_to(), "the tree XML is not UTF-8"))?;
    let tree = read_monitored_tree(&xml, limits).map_err(|source| BtLogError::Tree { offset: at, source })?;
    at += xml_length;
    let start_usec = i64::from_le_bytes(take::<8>(bytes, at, "the start time")?);
    at += 8;
    let records = &bytes[at..];
    let mut transitions = Vec::with_capacity(records.len() / 9);
    for (index, record) in records.chunks_exact(9).enumerate() {
        let mut offset = [0_u8; 8];
        offset[..6].copy_from_slice(&record[..6]);
        let status = status_from_byte(record[8])
            .map_err(|other| format_error(at + index * 9 + 8, format!("status {other}; expected 0 (IDLE) to 4 (SKIPPED)")))?;
        transitions.push(Transition { offset_usec: u64::from_le_bytes(offset), uid: u16::from_le_bytes([record[6], record[7]]), status });
    }
    Ok(BtLog { protocol, tree, start_usec, transitions, trailing_bytes: records.len() % 9 })
}

/// The status BT.CPP's `NodeStatus` byte names (0 IDLE → `None`, 1 RUNNING, 2 SUCCESS, 3 FAILURE,
/// 4 SKIPPED); the byte itself if it names none. The one reading of the byte, for logs and for
/// the Groot2 protocol.
pub fn status_from_byte(byte: u8) -> Result<Option<Status>, u8> {
    match byte {
        0 => Ok(None),
        1 => Ok(Some(Status::Running)),
        2 => Ok(Some(Status::Success)),
        3 => Ok(Some(Status::Failure)),
        4 => Ok(Some(Status::Skipped)),
        other => Err(other),
    }
}

/// BT.CPP's `NodeStatus` byte of a status (`None` is IDLE). PAUSED, which BT.CPP does not have,
/// is RUNNING: the node has not finished.
pub fn status_byte(status: Option<Status>) -> u8 {
    match status {
        None => 0,
        Some(Status::Running | Status::Paused) => 1,
        Some(Status::Success) => 2,
        Some(Status::Failure) => 3,
        Some(Status::Skipped) => 4,
    }
}

fn take<const N: usize>(bytes: &[u8], at: usize, what: &str) -> Result<[u8; N], BtLogError> {
    bytes
        .get(at..at + N)
        .and_then(|slice| <[u8; N]>::try_from(slice).ok())
        .ok_or_else(|| format_error(at, format!("expected {what} ({N} bytes); the file ends")))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;

    fn log(records: &[(u64, u16, u8)], trailing: &[u8]) -> Vec<u8> {
        let xml = br#"<root BTCPP_format="4"><BehaviorTree ID="M" _fullpath=""><Sequence name="main" _uid="1"><SubTree ID="S" _fullpath="S::2" _uid="2"/></Sequence></BehaviorTree><BehaviorTree ID="S" _fullpath="S::2"><Action ID="Go" _uid="3"/></BehaviorTree></root>"#;
        let mut bytes = MAGIC.to_vec();
        bytes.push(1);
        bytes.extend_from_slice(&i32::try_from(xml.len()).unwrap().to_le_bytes());
        bytes.extend_from_slice(xml);
        bytes.extend_from_slice(&1_000_i64.to_le_bytes());
        for &(offset, uid, status) in records {
            bytes.extend_from_slice(&offset.to_le_bytes()[..6]);
            bytes.extend_from_slice(&uid.to_le_bytes());
            bytes.push(status);
        }
        bytes.extend_from_slice(trailing);
        bytes
    }

    #[test]
    fn a_log_gives_its_tree_nodes_and_transitions() {
        let read = read_btlog(&log(&[(5, 1, 1), (9, 3, 2), (1 << 40, 3, 0)], &[7, 7]), &Limits::default()).unwrap();
        assert_eq!(read.start_usec, 1_000);
        let node = |uid: u16| {
            let node = &read.tree.nodes[&uid];
            (node.kind.as_str(), node.name.as_deref(), node.tree_path.as_str(), node.tree.as_str())
        };
        assert_eq!(node(1), ("Sequence", Some("main"), "", "M"));
        assert_eq!(node(3), ("Go", None, "S::2", "S::2"));
        assert_eq!(read.transitions[1], Transition { offset_usec: 9, uid: 3, status: Some(Status::Success) });
        assert_eq!(read.transitions[2], Transition { offset_usec: 1 << 40, uid: 3, status: None });
        assert_eq!(read.trailing_bytes, 2, "a log cut short keeps what came before");
    }

    #[test]
    fn broken_logs_say_where_and_what_was_expected() {
        let error = |bytes: &[u8]| read_btlog(bytes, &Limits::default()).unwrap_err().to_string();
        assert!(error(b"BTCPP3-FileLogger").starts_with("byte 0: expected `BTCPP4-FileLogger2`"));
        let mut bytes = log(&[], &[]);
        bytes[18] = 2;
        assert_eq!(error(&bytes), "byte 18: protocol 2; this reader knows protocol 1 (BehaviorTree.CPP 4)");
        assert!(error(&log(&[], &[])[..30]).starts_with("byte 23: expected "), "{}", error(&log(&[], &[])[..30]));
        assert!(error(&log(&[(1, 1, 9)], &[])).ends_with("status 9; expected 0 (IDLE) to 4 (SKIPPED)"));
        let limits = Limits { max_file_bytes: 10, ..Limits::default() };
        assert!(read_btlog(&log(&[], &[]), &limits).is_err());
    }

    #[test]
    fn every_cut_and_every_changed_byte_is_read_or_refused_without_a_panic() {
        let whole = log(&[(5, 1, 1), (9, 3, 2)], &[]);
        for length in 0..=whole.len() {
            let _ = read_btlog(&whole[..length], &Limits::default());
        }
        for at in 0..whole.len() {
            for byte in [0x00, 0x01, 0x7f, 0x80, 0xff, b'<', b'"'] {
                let mut changed = whole.clone();
                changed[at] = byte;
                let _ = read_btlog(&changed, &Limits::default());
            }
        }
    }
}
