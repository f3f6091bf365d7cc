//! The client side: attach to a process that publishes its tree with BT.CPP's
//! `Groot2Publisher` (a REP socket on its port) and ask it what Groot2 asks.
//!
//! Every request has a timeout; a request that times out or fails drops the connection (a REQ
//! socket cannot send again before it has its answer) and the next request connects anew. A
//! reply whose tree id differs from the first one seen means the process restarted with a new
//! tree: [`ClientError::Restarted`], after which the client follows the new tree.

use std::net::SocketAddr;
use std::time::Duration;

use umbra_engine::Status;
use umbra_engine::format::btlog::Transition;

use crate::protocol::{self, Hook, ProtocolError, PublishedStatus, ReplyHeader, RequestHeader, RequestKind};
use crate::zmtp::{Connection, FrameLimits, SocketType, ZmtpError};

/// The most transitions BT.CPP's publisher keeps between two requests for them; it drops the
/// oldest beyond that.
pub const TRANSITION_BUFFER: usize = 1_000;

/// When to ask for transitions again: often enough that BT.CPP's buffer of
/// [`TRANSITION_BUFFER`] does not overflow between two requests, rarely when little happens.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PollPacer {
    interval: Duration,
    fastest: Duration,
    slowest: Duration,
}

impl PollPacer {
    /// Polls every `slowest` while little happens, down to every millisecond.
    pub fn new(slowest: Duration) -> Self {
        let fastest = Duration::from_millis(1).min(slowest);
        Self { interval: slowest, fastest, slowest }
    }

    /// The wait before the next request, after one that returned `received` transitions: none
    /// after a full buffer (some may be lost already), half as long after a quarter of it,
    /// twice as long after less than a tenth.
    pub fn next(&mut self, received: usize) -> Duration {
        if received >= TRANSITION_BUFFER {
            self.interval = self.fastest;
            return Duration::ZERO;
        }
        if received >= TRANSITION_BUFFER / 4 {
            self.interval = (self.interval / 2).max(self.fastest);
        } else if received < TRANSITION_BUFFER / 10 {
            self.interval = (self.interval * 2).min(self.slowest);
        }
        self.interval
    }
}

/// How long to wait and how much to accept.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ClientOptions {
    /// For the TCP connection and the ZeroMQ handshake.
    pub connect_timeout: Duration,
    /// For each request's answer.
    pub request_timeout: Duration,
    /// The most one answer may hold.
    pub limits: FrameLimits,
}

impl Default for ClientOptions {
    /// 2 s to connect, 2 s per answer (BT.CPP answers within its 100 ms receive loop), 16 MiB.
    fn default() -> Self {
        Self { connect_timeout: Duration::from_secs(2), request_timeout: Duration::from_secs(2), limits: FrameLimits::default() }
    }
}

/// Why a request failed; each says which address and which request.
#[derive(Debug, thiserror::Error)]
pub enum ClientError {
    /// No connection could be made.
    #[error("cannot connect to {address}: {source}")]
    Connect {
        /// The publisher's address.
        address: SocketAddr,
        /// Why.
        source: ZmtpError,
    },
    /// The process did not answer in time.
    #[error("{address} did not answer the {what} request within {timeout_msec} ms")]
    Timeout {
        /// The publisher's address.
        address: SocketAddr,
        /// The request.
        what: &'static str,
        /// The timeout.
        timeout_msec: u128,
    },
    /// The connection broke during the request.
    #[error("the connection to {address} broke during the {what} request: {source}")]
    Connection {
        /// The publisher's address.
        address: SocketAddr,
        /// The request.
        what: &'static str,
        /// Why.
        source: ZmtpError,
    },
    /// The process answered `error`.
    #[error("{address} refused the {what} request: {reason}")]
    Refused {
        /// The publisher's address.
        address: SocketAddr,
        /// The request.
        what: &'static str,
        /// The reason it gave.
        reason: String,
    },
    /// The answer does not follow the protocol.
    #[error("{address} answered the {what} request with {source}")]
    Protocol {
        /// The publisher's address.
        address: SocketAddr,
        /// The request.
        what: &'static str,
        /// What was wrong.
        source: ProtocolError,
    },
    /// The process publishes another tree than before: it restarted.
    #[error("{address} now publishes another tree (the process restarted)")]
    Restarted {
        /// The publisher's address.
        address: SocketAddr,
    },
}

/// A connection to one Groot2 publisher.
#[derive(Debug)]
pub struct Groot2Client {
    address: SocketAddr,
    options: ClientOptions,
    connection: Option<Connection>,
    next_id: u32,
    tree_id: Option<[u8; 16]>,
}

impl Groot2Client {
    /// Connects to the publisher at `address` (BT.CPP's default port is 1667).
    pub async fn connect(address: SocketAddr, options: ClientOptions) -> Result<Self, ClientError> {
        let mut client = Self { address, options, connection: None, next_id: 1, tree_id: None };
        client.connection = Some(client.open().await?);
        Ok(client)
    }

    /// The publisher's address.
    pub fn address(&self) -> SocketAddr {
        self.address
    }

    /// The id of the published tree, once an answer has been received.
    pub fn tree_id(&self) -> Option<[u8; 16]> {
        self.tree_id
    }

    async fn open(&self) -> Result<Connection, ClientError> {
        let connect = Connection::connect(self.address, SocketType::Req, self.options.limits);
        match tokio::time::timeout(self.options.connect_timeout, connect).await {
            Ok(Ok(connection)) => Ok(connection),
            Ok(Err(source)) => Err(ClientError::Connect { address: self.address, source }),
            Err(_) => Err(ClientError::Connect {
                address: self.address,
                source: ZmtpError::Io(std::io::Error::new(
                    std::io::ErrorKind::TimedOut,
                    format!("no ZeroMQ handshake within {} ms", self.options.connect_timeout.as_millis()),
                )),
            }),
        }
    }

    /// Sends one request and returns the parts of its answer after the reply header.
    async fn request(&mut self, kind: RequestKind, what: &'static str, argument: Option<&[u8]>) -> Result<Vec<Vec<u8>>, ClientError> {
        let mut connection = match self.connection.take() {
            Some(connection) => connection,
            None => self.open().await?,
        };
        let header = RequestHeader { id: self.next_id, kind };
        self.next_id = self.next_id.wrapping_add(1);
        let encoded = header.encode();
        let mut frames: Vec<&[u8]> = vec![b"", &encoded];
        frames.extend(argument);
        let exchange = async {
            connection.send(&frames).await?;
            connection.receive().await
        };
        let answer = match tokio::time::timeout(self.options.request_timeout, exchange).await {
            Ok(Ok(answer)) => answer,
            Ok(Err(source)) => return Err(ClientError::Connection { address: self.address, what, source }),
            Err(_) => {
                return Err(ClientError::Timeout { address: self.address, what, timeout_msec: self.options.request_timeout.as_millis() });
            }
        };
        let protocol_error = |message: String| ClientError::Protocol { address: self.address, what, source: ProtocolError(message) };
        let mut parts = answer.into_iter();
        if parts.next().is_none_or(|delimiter| !delimiter.is_empty()) {
            return Err(protocol_error("a reply without ZeroMQ's empty delimiter frame".to_owned()));
        }
        let first = parts.next().ok_or_else(|| protocol_error("an empty reply".to_owned()))?;
        if first == b"error" {
            let reason = parts.next().map(|reason| String::from_utf8_lossy(&reason).into_owned()).unwrap_or_default();
            self.connection = Some(connection);
            return Err(ClientError::Refused { address: self.address, what, reason });
        }
        let reply = ReplyHeader::decode(&first).map_err(|source| ClientError::Protocol { address: self.address, what, source })?;
        if reply.request != header {
            return Err(protocol_error(format!(
                "the answer to request {} ({:?}) instead of {} ({kind:?})",
                reply.request.id, reply.request.kind, header.id
            )));
        }
        self.connection = Some(connection);
        match self.tree_id.replace(reply.tree_id) {
            Some(previous) if previous != reply.tree_id => Err(ClientError::Restarted { address: self.address }),
            _ => Ok(parts.collect()),
        }
    }

    async fn one_part(&mut self, kind: RequestKind, what: &'static str, argument: Option<&[u8]>) -> Result<Vec<u8>, ClientError> {
        let mut parts = self.request(kind, what, argument).await?;
        if parts.len() != 1 {
            let count = parts.len();
            return Err(ClientError::Protocol {
                address: self.address,
                what,
                source: ProtocolError(format!("{count} parts after the header; expected 1")),
            });
        }
        Ok(parts.remove(0))
    }

    /// The tree XML (see [`umbra_engine::format::monitored`]).
    pub async fn full_tree(&mut self) -> Result<String, ClientError> {
        let bytes = self.one_part(RequestKind::FullTree, "full tree", None).await?;
        String::from_utf8(bytes).map_err(|_| ClientError::Protocol {
            address: self.address,
            what: "full tree",
            source: ProtocolError("tree XML that is not UTF-8".to_owned()),
        })
    }

    /// Every node's status, by uid.
    pub async fn statuses(&mut self) -> Result<Vec<(u16, PublishedStatus)>, ClientError> {
        let bytes = self.one_part(RequestKind::Status, "status", None).await?;
        protocol::decode_statuses(&bytes).map_err(|source| ClientError::Protocol { address: self.address, what: "status", source })
    }

    /// The blackboards of the named tree instances (the main tree's ID, a SubTree's
    /// `_fullpath`); instances the process does not know are left out.
    pub async fn blackboards(&mut self, instances: &[&str]) -> Result<serde_json::Map<String, serde_json::Value>, ClientError> {
        let names = instances.join(";");
        let bytes = self.one_part(RequestKind::Blackboard, "blackboard", Some(names.as_bytes())).await?;
        protocol::decode_blackboards(&bytes).map_err(|source| ClientError::Protocol { address: self.address, what: "blackboard", source })
    }

    /// Starts recording transitions; returns the process's clock at the start, µs since the
    /// Unix epoch (transition offsets count from about then).
    pub async fn start_recording(&mut self) -> Result<i64, ClientError> {
        let bytes = self.one_part(RequestKind::ToggleRecording, "start recording", Some(b"start")).await?;
        let text = String::from_utf8_lossy(&bytes);
        text.trim().parse().map_err(|_| ClientError::Protocol {
            address: self.address,
            what: "start recording",
            source: ProtocolError(format!("the start time {text:?}; expected microseconds")),
        })
    }

    /// Stops recording transitions.
    pub async fn stop_recording(&mut self) -> Result<(), ClientError> {
        self.request(RequestKind::ToggleRecording, "stop recording", Some(b"stop")).await.map(drop)
    }

    /// The transitions recorded since the last call (BT.CPP keeps the last 1,000).
    pub async fn transitions(&mut self) -> Result<Vec<Transition>, ClientError> {
        let bytes = self.one_part(RequestKind::GetTransitions, "transitions", None).await?;
        protocol::decode_transitions(&bytes).map_err(|source| ClientError::Protocol { address: self.address, what: "transitions", source })
    }

    /// Inserts or updates a hook: a breakpoint, or a status the node returns instead of running.
    pub async fn insert_hook(&mut self, hook: &Hook) -> Result<(), ClientError> {
        let json = hook.to_json().to_string();
        self.request(RequestKind::HookInsert, "hook insert", Some(json.as_bytes())).await.map(drop)
    }

    /// Removes the hook of `uid`.
    pub async fn remove_hook(&mut self, uid: u16) -> Result<(), ClientError> {
        let json = serde_json::json!({ "uid": uid, "position": 0 }).to_string();
        self.request(RequestKind::HookRemove, "hook remove", Some(json.as_bytes())).await.map(drop)
    }

    /// Releases the node `uid` waiting at its breakpoint with `status` (`Skipped`: tick it).
    pub async fn unlock_breakpoint(&mut self, uid: u16, status: Status, remove: bool) -> Result<(), ClientError> {
        let json = protocol::unlock_json(uid, status, remove).to_string();
        self.request(RequestKind::BreakpointUnlock, "breakpoint unlock", Some(json.as_bytes())).await.map(drop)
    }

    /// The hooks the process has.
    pub async fn hooks(&mut self) -> Result<Vec<Hook>, ClientError> {
        let bytes = self.one_part(RequestKind::HooksDump, "hooks dump", None).await?;
        let broken = |message: String| ClientError::Protocol { address: self.address, what: "hooks dump", source: ProtocolError(message) };
        let value: serde_json::Value =
            serde_json::from_slice(&bytes).map_err(|error| broken(format!("hooks that are not JSON: {error}")))?;
        let hooks = value.as_array().ok_or_else(|| broken("hooks that are not a JSON array".to_owned()))?;
        hooks.iter().map(|hook| Hook::from_json(hook).map_err(|source| broken(source.0))).collect()
    }

    /// Removes every hook (releasing nodes waiting at breakpoints); do this before leaving.
    pub async fn remove_all_hooks(&mut self) -> Result<(), ClientError> {
        self.request(RequestKind::RemoveAllHooks, "remove all hooks", None).await.map(drop)
    }
}
