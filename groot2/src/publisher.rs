//! The publisher side: an Umbra run served with the Groot2 protocol, as BT.CPP's
//! `Groot2Publisher` serves a BT.CPP tree, so Groot2 and other Groot2-protocol tools (and
//! Umbra's own monitor) can watch it.
//!
//! [`Publisher::bind`] listens on a port (REP: requests) and the next one (PUB: where BT.CPP
//! announces reached breakpoints; Umbra's runs have none, but clients subscribe). The run calls
//! [`Publisher::update`] after each tick with every node's status; the publisher answers the
//! tree, status, blackboard, recording and transitions requests from that. Hooks (breakpoints
//! and status injection) are refused with a reason: they would pause Umbra's executor from
//! outside, which its deterministic runs do not allow.

use std::collections::VecDeque;
use std::net::SocketAddr;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Instant, SystemTime, UNIX_EPOCH};

use tokio::net::TcpListener;
use tokio::task::JoinHandle;
use umbra_engine::Status;
use umbra_engine::format::btlog::Transition;

use crate::client::TRANSITION_BUFFER;
use crate::protocol::{self, PublishedStatus, ReplyHeader, RequestHeader, RequestKind};
use crate::zmtp::{Connection, FrameLimits, SocketType, ZmtpError};

/// What the publisher serves, shared with its connections.
struct Published {
    xml: String,
    tree_id: [u8; 16],
    /// By uid − 1.
    statuses: Vec<PublishedStatus>,
    recording_since: Option<Instant>,
    transitions: VecDeque<Transition>,
    blackboards: serde_json::Map<String, serde_json::Value>,
}

/// A run published with the Groot2 protocol; stops serving when dropped.
pub struct Publisher {
    shared: Arc<Mutex<Published>>,
    address: SocketAddr,
    /// The listeners' and every connection's tasks, stopped on drop.
    tasks: Tasks,
}

/// The tasks to stop, and whether the publisher is dropped (a task tracked after that stops at
/// once).
type Tasks = Arc<Mutex<(bool, Vec<tokio::task::AbortHandle>)>>;

/// How long a connecting client may take for the ZeroMQ handshake.
const HANDSHAKE_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(5);
/// A client that sends nothing this long is disconnected (Groot2 polls many times a second).
const IDLE_TIMEOUT: std::time::Duration = std::time::Duration::from_mins(1);
/// Clients connected at once, per port.
const MAX_CONNECTIONS: usize = 32;

impl Publisher {
    /// Serves `xml` (written by [`umbra_engine::format::monitored::write_monitored_tree`]) for
    /// a tree of `nodes` node instances (uids 1..=nodes) on `address` and the port after it
    /// (port 0 picks a free pair).
    pub async fn bind(address: SocketAddr, xml: String, nodes: usize, limits: FrameLimits) -> std::io::Result<Self> {
        let (requests, publications) = bind_pair(address).await?;
        let mut tree_id = [0_u8; 16];
        getrandom::fill(&mut tree_id).map_err(|error| std::io::Error::other(error.to_string()))?;
        let shared = Arc::new(Mutex::new(Published {
            xml,
            tree_id,
            statuses: vec![PublishedStatus { status: None, before_idle: None }; nodes],
            recording_since: None,
            transitions: VecDeque::new(),
            blackboards: serde_json::Map::new(),
        }));
        let address = requests.local_addr()?;
        let tasks: Tasks = Arc::default();
        let listeners = [
            tokio::spawn(serve_requests(requests, Arc::clone(&shared), limits, Arc::clone(&tasks))).abort_handle(),
            tokio::spawn(serve_subscribers(publications, limits, Arc::clone(&tasks))).abort_handle(),
        ];
        tasks.lock().unwrap_or_else(PoisonError::into_inner).1.extend(listeners);
        Ok(Self { shared, address, tasks })
    }

    /// The request port's address (the next port publishes).
    pub fn address(&self) -> SocketAddr {
        self.address
    }

    /// Takes in every node's status after a tick (`statuses[uid − 1]`); a node whose status
    /// changed is recorded as a transition while a client records.
    pub fn update(&self, statuses: impl IntoIterator<Item = Option<Status>>) {
        let mut published = self.shared.lock().unwrap_or_else(PoisonError::into_inner);
        let since = published.recording_since;
        let Published { statuses: current, transitions, .. } = &mut *published;
        for (index, (status, now)) in current.iter_mut().zip(statuses).enumerate() {
            if status.status == now {
                continue;
            }
            status.before_idle = if now.is_none() { status.status } else { None };
            status.status = now;
            if let Some(since) = since {
                let uid = u16::try_from(index + 1).unwrap_or(u16::MAX);
                let offset_usec = u64::try_from(since.elapsed().as_micros()).unwrap_or(u64::MAX);
                transitions.push_back(Transition { offset_usec, uid, status: now });
                if transitions.len() > TRANSITION_BUFFER {
                    transitions.pop_front();
                }
            }
        }
    }

    /// The blackboards a client may ask for, by tree instance name.
    pub fn set_blackboards(&self, blackboards: serde_json::Map<String, serde_json::Value>) {
        self.shared.lock().unwrap_or_else(PoisonError::into_inner).blackboards = blackboards;
    }
}

impl Drop for Publisher {
    fn drop(&mut self) {
        let mut tasks = self.tasks.lock().unwrap_or_else(PoisonError::into_inner);
        tasks.0 = true;
        for task in tasks.1.drain(..) {
            task.abort();
        }
    }
}

/// Keeps `task`'s handle (forgetting those of finished tasks) so dropping the publisher stops it;
/// stops it at once if the publisher is dropped already.
fn track(tasks: &Tasks, task: &JoinHandle<()>) {
    let mut tasks = tasks.lock().unwrap_or_else(PoisonError::into_inner);
    if tasks.0 {
        task.abort();
        return;
    }
    tasks.1.retain(|task| !task.is_finished());
    tasks.1.push(task.abort_handle());
}

/// `true` if another client may connect (the listeners' two tasks aside).
fn room(tasks: &Tasks) -> bool {
    let mut tasks = tasks.lock().unwrap_or_else(PoisonError::into_inner);
    tasks.1.retain(|task| !task.is_finished());
    tasks.1.len() < MAX_CONNECTIONS + 2
}

/// The handshake within [`HANDSHAKE_TIMEOUT`].
async fn handshake(stream: tokio::net::TcpStream, socket_type: SocketType, limits: FrameLimits) -> Option<Connection> {
    tokio::time::timeout(HANDSHAKE_TIMEOUT, Connection::handshake(stream, socket_type, limits)).await.ok()?.ok()
}

/// Two listeners on consecutive ports (a free pair for port 0).
async fn bind_pair(address: SocketAddr) -> std::io::Result<(TcpListener, TcpListener)> {
    if address.port() != 0 {
        let next = address.port().checked_add(1).ok_or_else(|| std::io::Error::other("the port after 65535 does not exist"))?;
        return Ok((TcpListener::bind(address).await?, TcpListener::bind(SocketAddr::new(address.ip(), next)).await?));
    }
    for _ in 0..64 {
        let first = TcpListener::bind(address).await?;
        let port = first.local_addr()?.port();
        if let Some(next) = port.checked_add(1)
            && let Ok(second) = TcpListener::bind(SocketAddr::new(address.ip(), next)).await
        {
            return Ok((first, second));
        }
    }
    Err(std::io::Error::other("no two free consecutive ports"))
}

async fn serve_requests(listener: TcpListener, shared: Arc<Mutex<Published>>, limits: FrameLimits, tasks: Tasks) {
    while let Ok((stream, _)) = listener.accept().await {
        if !room(&tasks) {
            continue;
        }
        let shared = Arc::clone(&shared);
        let task = tokio::spawn(async move {
            if let Some(mut connection) = handshake(stream, SocketType::Rep, limits).await {
                let _ = answer_requests(&mut connection, &shared).await;
            }
        });
        track(&tasks, &task);
    }
}

/// Subscribers connect and subscribe; nothing is published (Umbra's runs have no breakpoints).
async fn serve_subscribers(listener: TcpListener, limits: FrameLimits, tasks: Tasks) {
    while let Ok((stream, _)) = listener.accept().await {
        if !room(&tasks) {
            continue;
        }
        let task = tokio::spawn(async move {
            if let Some(mut connection) = handshake(stream, SocketType::Pub, limits).await {
                while connection.receive().await.is_ok() {}
            }
        });
        track(&tasks, &task);
    }
}

async fn answer_requests(connection: &mut Connection, shared: &Mutex<Published>) -> Result<(), ZmtpError> {
    loop {
        let Ok(frames) = tokio::time::timeout(IDLE_TIMEOUT, connection.receive()).await else { return Ok(()) };
        let frames = frames?;
        // REP: the envelope (routing frames up to the empty delimiter) goes back with the answer.
        let split = frames.iter().position(Vec::is_empty).map_or(0, |delimiter| delimiter + 1);
        let (envelope, body) = frames.split_at(split);
        let answer = answer(body, shared);
        let mut reply: Vec<&[u8]> = envelope.iter().map(Vec::as_slice).collect();
        reply.extend(answer.iter().map(Vec::as_slice));
        connection.send(&reply).await?;
    }
}

fn refuse(reason: &str) -> Vec<Vec<u8>> {
    vec![b"error".to_vec(), reason.as_bytes().to_vec()]
}

/// The answer to one request (its parts).
fn answer(body: &[Vec<u8>], shared: &Mutex<Published>) -> Vec<Vec<u8>> {
    let Some(first) = body.first() else { return refuse("wrong request header") };
    let header = match RequestHeader::decode(first) {
        Ok(header) => header,
        Err(error) => return refuse(&error.0),
    };
    let argument = body.get(1).map(|part| String::from_utf8_lossy(part).into_owned());
    let mut published = shared.lock().unwrap_or_else(PoisonError::into_inner);
    let reply = ReplyHeader { request: header, tree_id: published.tree_id }.encode().to_vec();
    let content = match header.kind {
        RequestKind::FullTree => Some(published.xml.as_bytes().to_vec()),
        RequestKind::Status => Some(protocol::encode_statuses(
            published.statuses.iter().enumerate().map(|(index, status)| (u16::try_from(index + 1).unwrap_or(u16::MAX), *status)),
        )),
        RequestKind::Blackboard => {
            let Some(names) = argument else { return refuse("must be 2 parts message") };
            let wanted: serde_json::Map<String, serde_json::Value> =
                names.split(';').filter_map(|name| Some((name.to_owned(), published.blackboards.get(name)?.clone()))).collect();
            Some(protocol::encode_blackboards(&wanted))
        }
        RequestKind::ToggleRecording => match argument.as_deref() {
            Some("start") => {
                published.recording_since = Some(Instant::now());
                published.transitions.clear();
                let now = SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |since| since.as_micros());
                Some(now.to_string().into_bytes())
            }
            Some("stop") => {
                published.recording_since = None;
                None
            }
            _ => return refuse("must be 2 parts message"),
        },
        RequestKind::GetTransitions => {
            let transitions: Vec<Transition> = published.transitions.drain(..).collect();
            Some(protocol::encode_transitions(&transitions))
        }
        RequestKind::HooksDump => Some(b"[]".to_vec()),
        RequestKind::RemoveAllHooks | RequestKind::DisableAllHooks => None,
        RequestKind::HookInsert | RequestKind::HookRemove | RequestKind::BreakpointUnlock => {
            return refuse("Umbra's publisher takes no hooks: its runs are deterministic and are not paused from outside");
        }
        RequestKind::BreakpointReached => return refuse("Request not recognized"),
    };
    let mut parts = vec![reply];
    parts.extend(content);
    parts
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;
    use crate::{ClientError, ClientOptions, Groot2Client};

    #[tokio::test]
    async fn a_client_reads_what_the_run_publishes() {
        let xml = r#"<root BTCPP_format="4"><BehaviorTree ID="M" _fullpath=""><Sequence _uid="1"><AlwaysSuccess _uid="2"/></Sequence></BehaviorTree></root>"#;
        let publisher = Publisher::bind("127.0.0.1:0".parse().unwrap(), xml.to_owned(), 2, FrameLimits::default()).await.unwrap();
        let mut client = Groot2Client::connect(publisher.address(), ClientOptions::default()).await.unwrap();
        assert_eq!(client.full_tree().await.unwrap(), xml);
        client.start_recording().await.unwrap();
        publisher.update([Some(Status::Running), Some(Status::Success)]);
        publisher.update([Some(Status::Success), None]);
        let statuses = client.statuses().await.unwrap();
        assert_eq!(statuses[0].1.status, Some(Status::Success));
        assert_eq!(statuses[1].1, PublishedStatus { status: None, before_idle: Some(Status::Success) });
        let steps: Vec<(u16, Option<Status>)> = client.transitions().await.unwrap().iter().map(|t| (t.uid, t.status)).collect();
        assert_eq!(steps, [(1, Some(Status::Running)), (2, Some(Status::Success)), (1, Some(Status::Success)), (2, None)]);
        assert!(client.transitions().await.unwrap().is_empty(), "each transition is sent once");
        let mut blackboards = serde_json::Map::new();
        blackboards.insert("M".to_owned(), serde_json::json!({ "x": 3 }));
        publisher.set_blackboards(blackboards);
        assert_eq!(client.blackboards(&["M", "other"]).await.unwrap()["M"]["x"], 3);
        let hook = crate::protocol::Hook {
            uid: 1,
            position: crate::protocol::HookPosition::Pre,
            mode: crate::protocol::HookMode::Breakpoint,
            once: true,
            enabled: true,
            desired_status: Status::Success,
        };
        assert!(matches!(client.insert_hook(&hook).await, Err(ClientError::Refused { .. })));
        assert!(client.hooks().await.unwrap().is_empty());
        // A dropped publisher is gone for its clients, connected or not.
        drop(publisher);
        tokio::task::yield_now().await;
        assert!(client.statuses().await.is_err(), "the open connection is closed");
        assert!(Groot2Client::connect(client.address(), ClientOptions::default()).await.is_err(), "nothing listens any more");
    }
}
