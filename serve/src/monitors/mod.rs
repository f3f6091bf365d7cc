//! Watching running BehaviorTree.CPP processes from the browser: `umbra serve` attaches to a
//! process's Groot2 publisher ([`umbra_groot2`]) and hands what it sees to the studio.
//!
//! `POST /api/monitors {"address": "host:port"}` attaches (the local owner's token; only to
//! hosts on the allow-list given at start — by default loopback — so a shared server is no way
//! into the plant network from a browser), `GET /api/monitors/{id}/updates?after=N` answers
//! with the tree (with `tree=true`), the transitions from the `N`-th on, the last statuses
//! and blackboards ([`MonitorUpdate`]); it waits up to `wait_msec` (at most 2 s) for something
//! new, so a studio polling it in a loop sees a transition within one poll of the process.
//! `DELETE /api/monitors/{id}` detaches (removing any hooks first).
//!
//! The bridge is this long poll rather than a WebSocket or server-sent events: the studio talks
//! to its server through one request/response boundary (fetch in the browser, a thread
//! natively, a fake in tests), and the poll goes through it with the same authentication,
//! limits and errors as every other route.

mod routes;

pub use routes::routes;

use std::collections::BTreeMap;
use std::net::{IpAddr, SocketAddr};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

use umbra_engine::Limits;
use umbra_engine::format::btlog::{Transition, status_byte};
use umbra_engine::format::monitored::{MonitorHook, MonitorPhase, MonitorUpdate, UnlockRequest, read_monitored_tree};
use umbra_groot2::protocol::PublishedStatus;
use umbra_groot2::protocol::{RequestHeader, RequestKind};
use umbra_groot2::zmtp::{Connection, SocketType};
use umbra_groot2::{ClientError, ClientOptions, Groot2Client, PollPacer, TRANSITION_BUFFER};

/// How often every node's status is fetched (besides after a full transition buffer).
const STATUS_INTERVAL: Duration = Duration::from_millis(100);
/// How often the blackboards are fetched.
const BLACKBOARD_INTERVAL: Duration = Duration::from_millis(500);
/// A monitor no studio asked for updates this long stops (removing its hooks).
const IDLE_TIMEOUT: Duration = Duration::from_secs(15);

/// Hosts a monitor may connect to: addresses and networks (`10.0.0.0/8`, `::1`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct AllowList(Vec<(IpAddr, u8)>);

impl Default for AllowList {
    /// Loopback only: `127.0.0.0/8` and `::1`.
    fn default() -> Self {
        Self(vec![(IpAddr::from([127, 0, 0, 0]), 8), (IpAddr::from([0, 0, 0, 0, 0, 0, 0, 1]), 128)])
    }
}

impl AllowList {
    /// Reads `address[/prefix]` entries (`192.168.1.20`, `10.0.0.0/8`, `fd00::/8`).
    pub fn parse<'a>(entries: impl IntoIterator<Item = &'a str>) -> Result<Self, String> {
        let mut nets = Vec::new();
        for entry in entries {
            let (address, prefix) = entry.split_once('/').map_or((entry, None), |(address, prefix)| (address, Some(prefix)));
            let address: IpAddr = address
                .trim()
                .parse()
                .map_err(|_| format!("`{entry}` is not an IP address or network (e.g. 10.0.0.5, 10.0.0.0/8, ::1)"))?;
            let bits = if address.is_ipv4() { 32 } else { 128 };
            let prefix = match prefix {
                Some(prefix) => prefix
                    .trim()
                    .parse::<u8>()
                    .ok()
                    .filter(|&prefix| prefix <= bits)
                    .ok_or_else(|| format!("`{entry}`: the prefix must be 0 to {bits}"))?,
                None => bits,
            };
            nets.push((address, prefix));
        }
        Ok(Self(nets))
    }

    /// `true` if `address` is in one of the networks.
    pub fn allows(&self, address: IpAddr) -> bool {
        let address = match address {
            IpAddr::V6(v6) => v6.to_ipv4_mapped().map_or(address, IpAddr::V4),
            IpAddr::V4(_) => address,
        };
        self.0.iter().any(|&(net, prefix)| match (net, address) {
            (IpAddr::V4(net), IpAddr::V4(address)) => {
                mask(u128::from(u32::from(net)), prefix, 32) == mask(u128::from(u32::from(address)), prefix, 32)
            }
            (IpAddr::V6(net), IpAddr::V6(address)) => mask(u128::from(net), prefix, 128) == mask(u128::from(address), prefix, 128),
            _ => false,
        })
    }

    /// The entries, for messages.
    pub fn describe(&self) -> String {
        self.0.iter().map(|(address, prefix)| format!("{address}/{prefix}")).collect::<Vec<_>>().join(", ")
    }
}

fn mask(value: u128, prefix: u8, bits: u32) -> u128 {
    let shift = bits - u32::from(prefix);
    if shift >= 128 { 0 } else { value >> shift }
}

/// Bounds on monitoring.
#[derive(Clone, Debug)]
pub struct MonitorLimits {
    /// Where monitors may connect.
    pub allow: AllowList,
    /// Monitors attached at once.
    pub concurrent: usize,
    /// How often the process is asked for new transitions while little happens (down to every
    /// millisecond when much does: [`PollPacer`]).
    pub poll_interval: Duration,
    /// Transitions kept per monitor (older ones are dropped; the studio is told).
    pub kept_transitions: usize,
    /// Timeouts and the size limit of what the process sends.
    pub client: ClientOptions,
}

impl Default for MonitorLimits {
    /// Loopback, 8 monitors, a poll every 10 ms down to every 1 ms (BT.CPP keeps the last 1,000
    /// transitions between two polls: up to a million a second), 1,000,000 transitions kept.
    fn default() -> Self {
        Self {
            allow: AllowList::default(),
            concurrent: 8,
            poll_interval: Duration::from_millis(10),
            kept_transitions: 1_000_000,
            client: ClientOptions::default(),
        }
    }
}

/// Why a monitor cannot be started.
#[derive(Debug, thiserror::Error)]
pub enum AttachError {
    /// Not `host:port`, or the host does not resolve.
    #[error("{0}")]
    Address(String),
    /// The host is not on the allow-list.
    #[error("{address} is not on this server's allow-list ({allowed}); start `umbra serve --monitor-allow ADDRESS[/PREFIX]` to allow it")]
    NotAllowed {
        /// The refused address.
        address: SocketAddr,
        /// The allow-list.
        allowed: String,
    },
    /// Too many monitors are attached.
    #[error("{0} monitors are attached already; detach one first")]
    Busy(usize),
}

/// The attached monitors.
pub struct Monitors {
    limits: MonitorLimits,
    next_id: AtomicU64,
    attached: Mutex<BTreeMap<String, Arc<Monitor>>>,
}

/// What the studio asks a monitor to do to its process (answered once the process answered).
#[derive(Debug)]
pub enum Command {
    /// Insert or update a hook.
    SetHook(MonitorHook),
    /// Remove the hook of a node.
    RemoveHook(u16),
    /// Release a node waiting at its breakpoint.
    Unlock(UnlockRequest),
}

type Reply = tokio::sync::oneshot::Sender<Result<(), String>>;

/// One monitor: its state, filled by its task.
#[derive(Debug)]
pub struct Monitor {
    address: SocketAddr,
    stop: AtomicBool,
    /// Studios attached to it (the same process attached twice shares one monitor).
    users: std::sync::atomic::AtomicUsize,
    /// When a studio last asked for updates: a monitor nobody asks for stops after
    /// [`IDLE_TIMEOUT`] (a closed tab leaves no hooks behind).
    last_seen: Mutex<Instant>,
    commands: tokio::sync::mpsc::UnboundedSender<(Command, Reply)>,
    changed: tokio::sync::Notify,
    state: Mutex<State>,
}

#[derive(Debug, Default)]
struct State {
    lost: Option<String>,
    stopped: bool,
    attached: bool,
    tree_xml: Option<String>,
    started_usec: i64,
    /// Transitions before `transitions[0]` that were dropped.
    dropped: u64,
    transitions: std::collections::VecDeque<Transition>,
    statuses: Vec<(u16, PublishedStatus)>,
    blackboards: serde_json::Map<String, serde_json::Value>,
    full_buffers: u64,
    hooks: Vec<MonitorHook>,
    waiting_at: Option<u16>,
    /// The number of transitions there were when `statuses` was polled.
    statuses_at: u64,
    /// The nodes this monitor set breakpoints on (known before the process lists them, so a
    /// breakpoint reached at once is not missed).
    breakpoints: std::collections::BTreeSet<u16>,
}

impl State {
    /// Forgets the breakpoint on `uid`, releasing the node if it waits there.
    fn release(&mut self, uid: u16) {
        self.breakpoints.remove(&uid);
        if self.waiting_at == Some(uid) {
            self.waiting_at = None;
        }
    }
}

impl Monitors {
    /// No monitors yet.
    pub fn new(limits: MonitorLimits) -> Self {
        Self { limits, next_id: AtomicU64::new(1), attached: Mutex::new(BTreeMap::new()) }
    }

    /// Resolves `address`, checks it against the allow-list and starts a monitor; returns its id.
    pub async fn attach(&self, address: &str) -> Result<(String, Arc<Monitor>), AttachError> {
        let resolved: Vec<SocketAddr> = tokio::net::lookup_host(address)
            .await
            .map_err(|error| AttachError::Address(format!("`{address}` is not a reachable host:port ({error})")))?
            .collect();
        let Some(&first) = resolved.first() else { return Err(AttachError::Address(format!("`{address}` resolves to no address"))) };
        // Every address the name has must be allowed: a name is not a way around the list.
        if let Some(&refused) = resolved.iter().find(|resolved| !self.limits.allow.allows(resolved.ip())) {
            return Err(AttachError::NotAllowed { address: refused, allowed: self.limits.allow.describe() });
        }
        let mut monitors = self.attached.lock().unwrap_or_else(PoisonError::into_inner);
        monitors.retain(|_, monitor| !monitor.is_over());
        // One monitor per process, shared: BT.CPP's publisher has one transition buffer, which
        // every request for transitions empties (and one recording switch).
        if let Some((id, monitor)) = monitors.iter().find(|(_, monitor)| monitor.address == first) {
            monitor.users.fetch_add(1, Ordering::Relaxed);
            monitor.seen();
            return Ok((id.clone(), Arc::clone(monitor)));
        }
        if monitors.len() >= self.limits.concurrent {
            return Err(AttachError::Busy(monitors.len()));
        }
        let id = format!("m{}", self.next_id.fetch_add(1, Ordering::Relaxed));
        let (commands, received) = tokio::sync::mpsc::unbounded_channel();
        let monitor = Arc::new(Monitor {
            address: first,
            stop: AtomicBool::new(false),
            users: std::sync::atomic::AtomicUsize::new(1),
            last_seen: Mutex::new(Instant::now()),
            commands,
            changed: tokio::sync::Notify::new(),
            state: Mutex::new(State::default()),
        });
        monitors.insert(id.clone(), Arc::clone(&monitor));
        tokio::spawn(watch(Arc::clone(&monitor), self.limits.clone(), received));
        Ok((id, monitor))
    }

    /// The monitor `id`.
    pub fn get(&self, id: &str) -> Option<Arc<Monitor>> {
        self.attached.lock().unwrap_or_else(PoisonError::into_inner).get(id).cloned()
    }

    /// One user of the monitor `id` leaves; the last one stops and forgets it. `false` if there
    /// is none.
    pub fn detach(&self, id: &str) -> bool {
        let mut monitors = self.attached.lock().unwrap_or_else(PoisonError::into_inner);
        let Some(monitor) = monitors.get(id) else { return false };
        if monitor.users.fetch_sub(1, Ordering::Relaxed) <= 1 {
            monitor.stop.store(true, Ordering::Relaxed);
            monitors.remove(id);
        }
        true
    }
}

impl Monitor {
    fn is_over(&self) -> bool {
        let state = self.state.lock().unwrap_or_else(PoisonError::into_inner);
        state.lost.is_some() || state.stopped
    }

    /// What happened from transition `after` on, with the tree XML if `with_tree`; waits up to
    /// `wait` for something newer (a tree asked for is news once attached).
    pub async fn update(&self, after: u64, wait: Duration, with_tree: bool) -> MonitorUpdate {
        self.seen();
        let changed = self.changed.notified();
        let fresh = {
            let state = self.state.lock().unwrap_or_else(PoisonError::into_inner);
            let count = state.dropped + state.transitions.len() as u64;
            count > after || state.lost.is_some() || state.stopped || (with_tree && state.attached)
        };
        if !fresh {
            let _ = tokio::time::timeout(wait, changed).await;
        }
        let state = self.state.lock().unwrap_or_else(PoisonError::into_inner);
        let first = after.max(state.dropped);
        let skip = usize::try_from(first - state.dropped).unwrap_or(usize::MAX);
        let phase = if state.stopped {
            MonitorPhase::Stopped
        } else if state.lost.is_some() {
            MonitorPhase::Lost
        } else if state.attached {
            MonitorPhase::Attached
        } else {
            MonitorPhase::Attaching
        };
        MonitorUpdate {
            address: self.address.to_string(),
            phase,
            error: state.lost.clone(),
            tree_xml: if with_tree { state.tree_xml.clone() } else { None },
            started_usec: state.started_usec,
            first,
            transitions: state
                .transitions
                .iter()
                .skip(skip)
                .map(|transition| [transition.offset_usec, u64::from(transition.uid), u64::from(status_byte(transition.status))])
                .collect(),
            statuses: state.statuses.iter().map(|(uid, status)| [*uid, u16::from(status.byte())]).collect(),
            blackboards: state.blackboards.clone(),
            full_buffers: state.full_buffers,
            hooks: state.hooks.clone(),
            waiting_at: state.waiting_at,
            statuses_at: state.statuses_at,
        }
    }

    fn seen(&self) {
        *self.last_seen.lock().unwrap_or_else(PoisonError::into_inner) = Instant::now();
    }

    fn idle(&self) -> bool {
        self.last_seen.lock().unwrap_or_else(PoisonError::into_inner).elapsed() > IDLE_TIMEOUT
    }

    /// Has the process do `command`; its refusal (or the monitor's end) as the error.
    pub async fn command(&self, command: Command) -> Result<(), String> {
        let (reply, answer) = tokio::sync::oneshot::channel();
        self.commands.send((command, reply)).map_err(|_| "the monitor has ended".to_owned())?;
        answer.await.map_err(|_| "the monitor ended before the process answered".to_owned())?
    }

    fn edit(&self, change: impl FnOnce(&mut State)) {
        self.edit_if(|state| {
            change(state);
            true
        });
    }

    /// Changes the state and wakes the long polls only if `change` says it changed something.
    fn edit_if(&self, change: impl FnOnce(&mut State) -> bool) {
        let changed = change(&mut self.state.lock().unwrap_or_else(PoisonError::into_inner));
        if changed {
            self.changed.notify_waiters();
        }
    }
}

/// The monitor's task: attach, then poll until stopped or lost.
async fn watch(monitor: Arc<Monitor>, limits: MonitorLimits, commands: Commands) {
    let result = follow(&monitor, &limits, commands).await;
    monitor.edit(|state| match result {
        Ok(()) => state.stopped = true,
        Err(error) => state.lost = Some(error),
    });
}

type Commands = tokio::sync::mpsc::UnboundedReceiver<(Command, Reply)>;

async fn follow(monitor: &Arc<Monitor>, limits: &MonitorLimits, mut commands: Commands) -> Result<(), String> {
    let mut client = Groot2Client::connect(monitor.address, limits.client).await.map_err(|error| error.to_string())?;
    let xml = client.full_tree().await.map_err(|error| error.to_string())?;
    let tree = read_monitored_tree(&xml, &Limits::default())
        .map_err(|error| format!("the tree {} sent cannot be read: {error}", monitor.address))?;
    let mut instances: Vec<String> = tree.nodes.values().map(|node| node.tree_path.clone()).filter(|path| !path.is_empty()).collect();
    instances.sort();
    instances.dedup();
    // The main tree's blackboard is asked for by the main tree's ID.
    instances.insert(0, tree.document.main_tree_name().unwrap_or_default().to_owned());
    let instances: Vec<&str> = instances.iter().map(String::as_str).collect();
    let statuses = client.statuses().await.map_err(|error| error.to_string())?;
    let started_usec = client.start_recording().await.map_err(|error| error.to_string())?;
    monitor.edit(|state| {
        state.tree_xml = Some(xml);
        state.statuses = statuses;
        state.started_usec = started_usec;
        state.attached = true;
    });
    // Breakpoints reached are announced on the publisher's next port (PUB); without it (an
    // older publisher) breakpoints still work, the studio only does not learn where one waits.
    let breakpoints = tokio::spawn(breakpoints_reached(Arc::clone(monitor), limits.client));
    let _stop_listening = AbortOnDrop(breakpoints.abort_handle());
    let mut pacer = PollPacer::new(limits.poll_interval);
    let (mut statuses_due, mut blackboards_due) = (Instant::now(), Instant::now());
    while !monitor.stop.load(Ordering::Relaxed) {
        if monitor.idle() {
            break;
        }
        while let Ok((command, reply)) = commands.try_recv() {
            let done = run_command(&mut client, monitor, command).await;
            let _ = reply.send(done);
        }
        let transitions = client.transitions().await.map_err(|error| lost(&error))?;
        let full = transitions.len() >= TRANSITION_BUFFER;
        let wait = pacer.next(transitions.len());
        let now = Instant::now();
        // Every node's status ten times a second, and at once when transitions may be lost.
        let statuses = if now >= statuses_due || full {
            statuses_due = now + STATUS_INTERVAL;
            Some(client.statuses().await.map_err(|error| lost(&error))?)
        } else {
            None
        };
        let blackboards = if now >= blackboards_due {
            blackboards_due = now + BLACKBOARD_INTERVAL;
            Some(client.blackboards(&instances).await.map_err(|error| lost(&error))?)
        } else {
            None
        };
        if !(transitions.is_empty() && statuses.is_none() && blackboards.is_none()) {
            monitor.edit(|state| {
                state.full_buffers += u64::from(full);
                state.transitions.extend(transitions);
                while state.transitions.len() > limits.kept_transitions {
                    state.transitions.pop_front();
                    state.dropped += 1;
                }
                if let Some(statuses) = statuses {
                    state.statuses = statuses;
                    state.statuses_at = state.dropped + state.transitions.len() as u64;
                }
                if let Some(blackboards) = blackboards {
                    state.blackboards = blackboards;
                }
            });
        }
        tokio::time::sleep(wait).await;
    }
    // Leave no breakpoint behind, and stop the process recording for us.
    let _ = client.remove_all_hooks().await;
    let _ = client.stop_recording().await;
    Ok(())
}

/// Aborts a task when dropped (the breakpoint listener, when the monitor's task ends).
struct AbortOnDrop(tokio::task::AbortHandle);

impl Drop for AbortOnDrop {
    fn drop(&mut self) {
        self.0.abort();
    }
}

/// Carries out a studio's command, then reads the process's hooks back.
async fn run_command(client: &mut Groot2Client, monitor: &Monitor, command: Command) -> Result<(), String> {
    use umbra_groot2::protocol::{Hook, HookMode, HookPosition};
    let done = match command {
        Command::SetHook(hook) => {
            monitor.edit(|state| {
                if hook.breakpoint {
                    state.breakpoints.insert(hook.uid);
                } else {
                    // A breakpoint turned into a status injection releases the waiting node.
                    state.release(hook.uid);
                }
            });
            let mode = if hook.breakpoint { HookMode::Breakpoint } else { HookMode::Replace };
            let hook =
                Hook { uid: hook.uid, position: HookPosition::Pre, mode, once: hook.once, enabled: true, desired_status: hook.status };
            client.insert_hook(&hook).await
        }
        Command::RemoveHook(uid) => {
            let done = client.remove_hook(uid).await;
            if done.is_ok() {
                // Removing a breakpoint releases the node waiting at it.
                monitor.edit(|state| state.release(uid));
            }
            done
        }
        Command::Unlock(unlock) => {
            let done = client.unlock_breakpoint(unlock.uid, unlock.status, unlock.remove).await;
            if done.is_ok() {
                monitor.edit(|state| {
                    state.waiting_at = None;
                    if unlock.remove {
                        state.breakpoints.remove(&unlock.uid);
                    }
                });
            }
            done
        }
    };
    done.map_err(|error| error.to_string())?;
    let hooks = client.hooks().await.map_err(|error| error.to_string())?;
    monitor.edit(|state| {
        state.hooks = hooks
            .iter()
            .map(|hook| MonitorHook {
                uid: hook.uid,
                breakpoint: hook.mode == HookMode::Breakpoint,
                status: hook.desired_status,
                once: hook.once,
            })
            .collect();
    });
    Ok(())
}

/// Listens on the publisher's PUB port for reached breakpoints (a request header of type `N`
/// and the node's uid in decimal).
async fn breakpoints_reached(monitor: Arc<Monitor>, options: ClientOptions) {
    let Some(port) = monitor.address.port().checked_add(1) else { return };
    let address = SocketAddr::new(monitor.address.ip(), port);
    let connect = Connection::connect(address, SocketType::Sub, options.limits);
    let Ok(Ok(mut connection)) = tokio::time::timeout(options.connect_timeout, connect).await else { return };
    // Subscribe to everything (ZMTP 3.0: a message of 1 and the prefix).
    if connection.send(&[&[1]]).await.is_err() {
        return;
    }
    while let Ok(frames) = connection.receive().await {
        let reached = frames
            .first()
            .and_then(|header| RequestHeader::decode(header).ok())
            .is_some_and(|header| header.kind == RequestKind::BreakpointReached);
        let uid = frames.get(1).and_then(|uid| String::from_utf8_lossy(uid).trim().parse::<u16>().ok());
        // BT.CPP announces every hook that acts, status injections too: only a breakpoint waits.
        // Only a change wakes the long polls (an injection acting every tick announces itself
        // every tick).
        if let (true, Some(uid)) = (reached, uid) {
            monitor.edit_if(|state| {
                let waits = state.breakpoints.contains(&uid) && state.waiting_at != Some(uid);
                if waits {
                    state.waiting_at = Some(uid);
                }
                waits
            });
        }
    }
}

fn lost(error: &ClientError) -> String {
    match error {
        ClientError::Restarted { .. } => format!("{error}: attach again to watch the new tree"),
        _ => format!("{error}: the process is gone or does not answer"),
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;

    #[test]
    fn the_allow_list_holds_addresses_and_networks_and_nothing_else() {
        let loopback = AllowList::default();
        assert!(loopback.allows("127.0.0.1".parse().unwrap()) && loopback.allows("127.9.9.9".parse().unwrap()));
        assert!(loopback.allows("::1".parse().unwrap()) && loopback.allows("::ffff:127.0.0.1".parse().unwrap()));
        assert!(!loopback.allows("10.0.0.1".parse().unwrap()) && !loopback.allows("::2".parse().unwrap()));
        let plant = AllowList::parse(["10.20.0.0/16", "192.168.1.7", "fd00::/8"]).unwrap();
        assert!(plant.allows("10.20.255.1".parse().unwrap()) && !plant.allows("10.21.0.1".parse().unwrap()));
        assert!(plant.allows("192.168.1.7".parse().unwrap()) && !plant.allows("192.168.1.8".parse().unwrap()));
        assert!(plant.allows("fd12::1".parse().unwrap()) && !plant.allows("127.0.0.1".parse().unwrap()));
        assert!(AllowList::parse(["0.0.0.0/0"]).unwrap().allows("8.8.8.8".parse().unwrap()));
        assert!(AllowList::parse(["plant.local"]).unwrap_err().contains("is not an IP address"));
        assert!(AllowList::parse(["10.0.0.0/33"]).unwrap_err().contains("0 to 32"));
    }

    #[tokio::test]
    async fn hosts_off_the_list_are_refused_before_any_connection() {
        let monitors = Monitors::new(MonitorLimits::default());
        let refused = monitors.attach("10.1.2.3:1667").await.unwrap_err();
        assert!(matches!(refused, AttachError::NotAllowed { .. }), "{refused}");
        assert!(refused.to_string().contains("--monitor-allow"), "{refused}");
        assert!(matches!(monitors.attach("no port").await.unwrap_err(), AttachError::Address(_)));
    }

    #[tokio::test]
    async fn a_process_that_is_not_there_is_lost_with_a_reason() {
        let free = std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap();
        let monitors = Monitors::new(MonitorLimits::default());
        let (id, monitor) = monitors.attach(&free.to_string()).await.unwrap();
        let mut update = monitor.update(0, Duration::from_secs(5), true).await;
        for _ in 0..50 {
            if update.phase == MonitorPhase::Lost {
                break;
            }
            update = monitor.update(0, Duration::from_millis(100), true).await;
        }
        assert_eq!(update.phase, MonitorPhase::Lost);
        assert!(update.error.unwrap().contains(&free.to_string()));
        assert!(monitors.detach(&id) && !monitors.detach(&id));
    }

    #[tokio::test]
    async fn one_process_attached_twice_shares_one_monitor_until_both_leave() {
        // A listener that accepts and never answers: the monitor stays attaching.
        let silent = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
        let address = silent.local_addr().unwrap().to_string();
        let monitors = Monitors::new(MonitorLimits::default());
        let (first, _) = monitors.attach(&address).await.unwrap();
        let (second, monitor) = monitors.attach(&address).await.unwrap();
        assert_eq!(first, second, "BT.CPP has one transition buffer per process: one monitor reads it");
        assert!(monitors.detach(&first));
        assert!(monitors.get(&first).is_some() && !monitor.stop.load(Ordering::Relaxed), "the other studio still watches");
        assert!(monitors.detach(&first));
        assert!(monitors.get(&first).is_none() && monitor.stop.load(Ordering::Relaxed));
        drop(silent);
    }
}
