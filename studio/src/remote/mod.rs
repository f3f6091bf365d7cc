//! The server the studio talks to — `umbra serve` (the store, runs in rerun) or a store alone:
//! the session, publishing (a tree with the domain and problem it names, each pinned), search,
//! manifests, pulls, and runs streamed to rerun's web viewer. Requests go through [`Http`]; their
//! answers come back as [`Event`]s from [`Remote::poll`], which the studio turns into state.

pub mod http;

use std::collections::HashMap;
use std::sync::{Arc, Mutex, PoisonError};

use umbra_cells::remote::{RunInfo, RunRequest};
use umbra_store::api::{ArtifactInfo, BlobReceipt, DependencyRequest, PublishRequest, PublishResponse, SearchQuery, SearchResponse};
use umbra_store::{ArtifactKind, DependencyRole, Granularity, Manifest, Policy, VersionRef};

pub use http::{FakeHttp, Http, HttpReply, HttpRequest, Inbox};

/// Who the studio is signed in as.
#[derive(Clone, Debug, PartialEq, Eq, serde::Deserialize)]
pub struct Session {
    /// The organisation.
    pub org: String,
    /// The bearer token.
    pub token: String,
    /// The cells the server runs (empty for a store without runs).
    #[serde(default)]
    pub cells: Vec<String>,
    /// `true` when the user signed in with a token (kept for the next start); `false` for the
    /// session the serving origin hands out.
    #[serde(skip)]
    pub typed_in: bool,
}

/// Whether the server answers.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Connection {
    /// Not asked yet.
    Unknown,
    /// Asking for the session.
    Connecting,
    /// Signed in.
    SignedIn(Session),
    /// The server answers, but hands out no session (a remote store): sign in with a token.
    SignedOut,
    /// No server (the studio works offline; nothing is lost).
    Offline(String),
}

/// One file of a publication: published as `artifact` after the ones before it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Publication {
    /// `org/name@version`.
    pub target: VersionRef,
    /// What it is.
    pub kind: ArtifactKind,
    /// The body.
    pub body: Vec<u8>,
    /// What it does.
    pub description: String,
    /// Search tags.
    pub tags: Vec<String>,
    /// Earlier files of the same publication it depends on (indices), with their roles.
    pub depends_on: Vec<(usize, DependencyRole)>,
    /// Versions already in the store it builds on, with their roles.
    pub pins: Vec<(VersionRef, DependencyRole)>,
    /// Earlier files of the same publication it was learned from (indices): its provenance.
    pub learned_from: Vec<usize>,
    /// Versions already in the store it was learned from.
    pub learned_from_store: Vec<VersionRef>,
}

/// What an answer meant.
#[derive(Clone, Debug, PartialEq)]
pub enum Event {
    /// The session changed.
    Connection(Connection),
    /// A publication went through: the manifests, in order.
    Published(Vec<Manifest>),
    /// A publication was refused.
    PublishRefused {
        /// The version that was refused (`org/name@version`).
        target: String,
        /// Why.
        detail: String,
        /// For trees, the check's report.
        diagnostics: Option<serde_json::Value>,
    },
    /// Search results.
    Found(SearchResponse),
    /// An artifact's versions.
    Versions(ArtifactInfo),
    /// A version's manifest (as the caller may see it).
    Manifest(Manifest),
    /// A pulled body.
    Pulled {
        /// `org/name`.
        manifest_artifact: String,
        /// The version.
        version: String,
        /// What it is to the document being opened; `None` for the document itself.
        role: Option<DependencyRole>,
        /// The body.
        text: String,
        /// `full`, or `interface` when only the interface was shared.
        granularity: String,
    },
    /// A run started or changed.
    Run(RunInfo),
    /// A run was refused.
    RunRefused {
        /// Why.
        detail: String,
        /// The compile problems, one per node.
        problems: Vec<String>,
    },
    /// A store version the palette lists (a library, subtree or tree), with what the user may
    /// pull of it.
    PaletteItem(Manifest, Granularity),
    /// Listing the palette's store section failed.
    PaletteFailed(String),
    /// The demonstration sets of the store the user may see.
    DemonstrationsFound(SearchResponse),
    /// A demonstration's CSV arrived from the store.
    DemonstrationPulled {
        /// The version it is (`org/name@version`).
        pinned: VersionRef,
        /// The CSV text.
        text: String,
    },
    /// A pull failed.
    PullFailed {
        /// `org/name@version`.
        reference: String,
        /// What it was pulled as (`None`: the document being opened).
        role: Option<DependencyRole>,
        /// Why.
        detail: String,
    },
    /// The server attached a monitor to a BT.CPP process.
    Attached {
        /// The monitor's id.
        id: String,
        /// The process's address as the server resolved it.
        address: String,
    },
    /// The server refused to attach (not allowed, bad address, too many).
    AttachRefused(String),
    /// News from a monitor.
    MonitorUpdate {
        /// The monitor's id.
        id: String,
        /// What happened.
        update: Box<umbra_engine::format::monitored::MonitorUpdate>,
    },
    /// The process refused a hook or an unlock (the reason).
    MonitorCommandRefused(String),
    /// Asking a monitor for news failed.
    MonitorFailed {
        /// The monitor's id.
        id: String,
        /// Why.
        detail: String,
    },
    /// A request failed (the message says which and why).
    Failed(String),
}

/// What a request in flight was for.
#[derive(Clone, Debug)]
enum Purpose {
    Session,
    Upload { step: usize },
    Publish { step: usize },
    Search,
    Versions,
    Manifest,
    Pull { artifact: String, version: String, role: Option<DependencyRole> },
    StartRun,
    RunStatus,
    PaletteSearch,
    PaletteManifest { granularity: Granularity },
    DemonstrationSearch,
    DemonstrationPull { pinned: VersionRef },
    Attach,
    MonitorUpdate { id: String },
    Detach,
    MonitorCommand,
}

/// A publication in progress.
struct PublishJob {
    items: Vec<Publication>,
    policy: Policy,
    manifests: Vec<Manifest>,
}

/// The client.
pub struct Remote {
    http: Box<dyn Http>,
    inbox: Inbox,
    wake: Arc<dyn Fn() + Send + Sync>,
    next_tag: u64,
    pending: HashMap<u64, Purpose>,
    job: Option<PublishJob>,
    /// Events made without a request (a request that could not be written).
    local: Vec<Event>,
    /// Whether the server answers, and who the studio is signed in as.
    pub connection: Connection,
}

impl Remote {
    /// A client over `http`; `wake` asks the UI for a frame when an answer arrives.
    pub fn new(http: Box<dyn Http>, wake: impl Fn() + Send + Sync + 'static) -> Self {
        Self {
            http,
            inbox: Arc::new(Mutex::new(Vec::new())),
            wake: Arc::new(wake),
            next_tag: 0,
            pending: HashMap::new(),
            job: None,
            local: Vec::new(),
            connection: Connection::Unknown,
        }
    }

    /// The session, if signed in.
    pub fn session(&self) -> Option<&Session> {
        match &self.connection {
            Connection::SignedIn(session) => Some(session),
            _ => None,
        }
    }

    /// `true` while requests are in flight.
    pub fn busy(&self) -> bool {
        !self.pending.is_empty()
    }

    fn send(&mut self, method: &'static str, path: String, body: Option<(&'static str, Vec<u8>)>, purpose: Purpose) {
        let tag = self.next_tag;
        self.next_tag += 1;
        self.pending.insert(tag, purpose);
        let token = self.session().map(|session| session.token.clone());
        let wake = Arc::clone(&self.wake);
        self.http.send(tag, HttpRequest { method, path, token, body }, Arc::clone(&self.inbox), Box::new(move || wake()));
    }

    /// Asks the server for the session it hands to a studio on this machine.
    pub fn connect(&mut self) {
        self.connection = Connection::Connecting;
        self.send("GET", "/api/session".to_owned(), None, Purpose::Session);
    }

    /// Signs in with a token (a remote store, where no session is handed out).
    pub fn sign_in(&mut self, org: &str, token: &str) {
        self.connection = Connection::SignedIn(Session { org: org.to_owned(), token: token.to_owned(), cells: Vec::new(), typed_in: true });
    }

    /// Forgets the token.
    pub fn sign_out(&mut self) {
        self.connection = Connection::SignedOut;
    }

    /// Publishes `items` in order under `policy`, each pinning the earlier ones it depends on.
    pub fn publish(&mut self, items: Vec<Publication>, policy: Policy) {
        if items.is_empty() {
            return;
        }
        self.job = Some(PublishJob { items, policy, manifests: Vec::new() });
        self.upload(0);
    }

    fn upload(&mut self, step: usize) {
        let Some(item) = self.job.as_ref().and_then(|job| job.items.get(step)) else { return };
        let path = format!("/api/orgs/{}/blobs", item.target.artifact.org());
        let body = item.body.clone();
        self.send("POST", path, Some(("application/octet-stream", body)), Purpose::Upload { step });
    }

    /// Searches the store.
    pub fn search(&mut self, query: &SearchQuery) {
        self.send("GET", format!("/api/search?{}", query.to_query_string()), None, Purpose::Search);
    }

    /// Lists the versions of `artifact` (`org/name`).
    pub fn versions(&mut self, artifact: &str) {
        self.send("GET", format!("/api/artifacts/{artifact}"), None, Purpose::Versions);
    }

    /// Fetches the manifest of `artifact@version`.
    pub fn manifest(&mut self, artifact: &str, version: &str) {
        self.send("GET", format!("/api/artifacts/{artifact}/versions/{version}"), None, Purpose::Manifest);
    }

    /// Pulls `artifact@version` for `purpose` (`role`: what it is to the document being opened;
    /// `None` for the document).
    pub fn pull(&mut self, artifact: &str, version: &str, purpose: Option<&str>, role: Option<DependencyRole>) {
        let query = purpose.map(|purpose| format!("?purpose={}", umbra_store::api::percent_encode(purpose))).unwrap_or_default();
        let path = format!("/api/artifacts/{artifact}/versions/{version}/pull{query}");
        self.send("GET", path, None, Purpose::Pull { artifact: artifact.to_owned(), version: version.to_owned(), role });
    }

    /// Lists what the palette's store section offers: the libraries, subtrees and trees the user
    /// may see (the newest version of each), each with its manifest.
    pub fn list_palette(&mut self) {
        for kind in [ArtifactKind::Library, ArtifactKind::Subtree, ArtifactKind::Tree] {
            let query =
                SearchQuery { kind: Some(kind.to_string()), per_page: Some(umbra_store::api::MAX_PAGE_SIZE), ..SearchQuery::default() };
            self.send("GET", format!("/api/search?{}", query.to_query_string()), None, Purpose::PaletteSearch);
        }
    }

    /// Lists the store's demonstration sets the user may see (newest version of each).
    pub fn search_demonstrations(&mut self) {
        let query = SearchQuery {
            kind: Some(ArtifactKind::Demonstrations.to_string()),
            per_page: Some(umbra_store::api::MAX_PAGE_SIZE),
            ..SearchQuery::default()
        };
        self.send("GET", format!("/api/search?{}", query.to_query_string()), None, Purpose::DemonstrationSearch);
    }

    /// Pulls a demonstration's CSV to learn from (for the purpose `learning`).
    pub fn pull_demonstration(&mut self, pinned: &VersionRef) {
        let path = format!("/api/artifacts/{}/versions/{}/pull?purpose=learning", pinned.artifact, pinned.version);
        self.send("GET", path, None, Purpose::DemonstrationPull { pinned: pinned.clone() });
    }

    /// Starts a run on the server.
    pub fn start_run(&mut self, request: &RunRequest) {
        match serde_json::to_vec(request) {
            Ok(body) => self.send("POST", "/api/runs".to_owned(), Some(("application/json", body)), Purpose::StartRun),
            Err(error) => self.local.push(Event::Failed(format!("cannot write the run request: {error}"))),
        }
    }

    /// Asks how run `id` is doing.
    pub fn run_status(&mut self, id: &str) {
        self.send("GET", format!("/api/runs/{id}"), None, Purpose::RunStatus);
    }

    /// Stops run `id`.
    pub fn stop_run(&mut self, id: &str) {
        self.send("DELETE", format!("/api/runs/{id}"), None, Purpose::RunStatus);
    }

    /// Asks the server to attach to the BT.CPP process at `address` (`host:port` of its Groot2
    /// publisher).
    pub fn attach(&mut self, address: &str) {
        let body = serde_json::json!({ "address": address }).to_string().into_bytes();
        self.send("POST", "/api/monitors".to_owned(), Some(("application/json", body)), Purpose::Attach);
    }

    /// Asks monitor `id` for what happened from transition `after` on, with the tree if
    /// `with_tree` (the server waits up to a second for news).
    pub fn monitor_updates(&mut self, id: &str, after: u64, with_tree: bool) {
        self.send(
            "GET",
            format!("/api/monitors/{id}/updates?after={after}&wait_msec=1000&tree={with_tree}"),
            None,
            Purpose::MonitorUpdate { id: id.to_owned() },
        );
    }

    /// Sets a breakpoint or a status injection on a node of monitor `id`'s process.
    pub fn monitor_hook(&mut self, id: &str, hook: &umbra_engine::format::monitored::MonitorHook) {
        match serde_json::to_vec(hook) {
            Ok(body) => self.send("POST", format!("/api/monitors/{id}/hooks"), Some(("application/json", body)), Purpose::MonitorCommand),
            Err(error) => self.local.push(Event::Failed(format!("cannot write the hook: {error}"))),
        }
    }

    /// Removes the hook of node `uid` of monitor `id`'s process.
    pub fn monitor_remove_hook(&mut self, id: &str, uid: u16) {
        self.send("DELETE", format!("/api/monitors/{id}/hooks/{uid}"), None, Purpose::MonitorCommand);
    }

    /// Releases the node waiting at its breakpoint in monitor `id`'s process.
    pub fn monitor_unlock(&mut self, id: &str, unlock: &umbra_engine::format::monitored::UnlockRequest) {
        match serde_json::to_vec(unlock) {
            Ok(body) => self.send("POST", format!("/api/monitors/{id}/unlock"), Some(("application/json", body)), Purpose::MonitorCommand),
            Err(error) => self.local.push(Event::Failed(format!("cannot write the release: {error}"))),
        }
    }

    /// Detaches monitor `id`.
    pub fn detach(&mut self, id: &str) {
        self.send("DELETE", format!("/api/monitors/{id}"), None, Purpose::Detach);
    }

    /// The answers that arrived since the last call, as events.
    pub fn poll(&mut self) -> Vec<Event> {
        let arrived: Vec<(u64, HttpReply)> = std::mem::take(&mut *self.inbox.lock().unwrap_or_else(PoisonError::into_inner));
        let mut events = std::mem::take(&mut self.local);
        for (tag, reply) in arrived {
            let Some(purpose) = self.pending.remove(&tag) else { continue };
            if let Some(event) = self.answer(purpose, &reply) {
                events.push(event);
            }
        }
        events
    }

    fn answer(&mut self, purpose: Purpose, reply: &HttpReply) -> Option<Event> {
        match purpose {
            Purpose::Session => {
                self.connection = match (reply.status(), reply.json::<Session>()) {
                    (_, Ok(session)) => Connection::SignedIn(session),
                    // A server that is not a store (a static file server answers 200 with HTML).
                    (Some(200), Err(_)) => Connection::Offline("this server is not a World Wide Lab store".to_owned()),
                    (Some(_), Err(_)) => Connection::SignedOut,
                    (None, Err(reason)) => Connection::Offline(reason),
                };
                Some(Event::Connection(self.connection.clone()))
            }
            Purpose::Upload { step } => match reply.json::<BlobReceipt>() {
                Ok(receipt) => {
                    self.publish_step(step, receipt.digest);
                    None
                }
                Err(detail) => self.refuse_publication(step, detail, None),
            },
            Purpose::Publish { step } => {
                if let Ok(response) = reply.json::<PublishResponse>() {
                    let job = self.job.as_mut()?;
                    job.manifests.push(response.manifest);
                    if step + 1 < job.items.len() {
                        self.upload(step + 1);
                        None
                    } else {
                        self.job.take().map(|job| Event::Published(job.manifests))
                    }
                } else {
                    let (detail, diagnostics) = reply.problem();
                    self.refuse_publication(step, detail, diagnostics)
                }
            }
            Purpose::Search => Some(reply.json().map_or_else(Event::Failed, Event::Found)),
            Purpose::Versions => Some(reply.json().map_or_else(Event::Failed, Event::Versions)),
            Purpose::Manifest => Some(reply.json().map_or_else(Event::Failed, Event::Manifest)),
            Purpose::Pull { artifact, version, role } => Some(match reply {
                HttpReply::Answer { status: 200, body } => match String::from_utf8(body.clone()) {
                    Ok(text) => {
                        let granularity = if serde_json::from_str::<serde_json::Value>(&text)
                            .is_ok_and(|value| value.get("format").and_then(|f| f.as_str()) == Some("umbra-interface"))
                        {
                            "interface"
                        } else {
                            "full"
                        };
                        Event::Pulled { manifest_artifact: artifact, version, role, text, granularity: granularity.to_owned() }
                    }
                    Err(_) => Event::Failed(format!("{artifact}@{version} is not text")),
                },
                _ => Event::PullFailed { reference: format!("{artifact}@{version}"), role, detail: reply.problem().0 },
            }),
            Purpose::StartRun => Some(if let Ok(info) = reply.json::<RunInfo>() {
                Event::Run(info)
            } else {
                let (detail, diagnostics) = reply.problem();
                let problems = diagnostics
                    .and_then(|value| value.get("problems").cloned())
                    .and_then(|value| serde_json::from_value(value).ok())
                    .unwrap_or_default();
                Event::RunRefused { detail, problems }
            }),
            Purpose::RunStatus => Some(reply.json().map_or_else(Event::Failed, Event::Run)),
            Purpose::PaletteSearch => match reply.json::<SearchResponse>() {
                Ok(found) => {
                    for hit in found.hits {
                        let path = format!("/api/artifacts/{}/versions/{}", hit.artifact, hit.version);
                        self.send("GET", path, None, Purpose::PaletteManifest { granularity: hit.granularity });
                    }
                    None
                }
                Err(detail) => Some(Event::PaletteFailed(detail)),
            },
            Purpose::DemonstrationSearch => Some(reply.json().map_or_else(Event::Failed, Event::DemonstrationsFound)),
            Purpose::DemonstrationPull { pinned } => Some(match reply {
                HttpReply::Answer { status: 200, body } => match String::from_utf8(body.clone()) {
                    Ok(text) if !text.trim_start().starts_with('{') => Event::DemonstrationPulled { pinned, text },
                    Ok(_) => {
                        Event::Failed(format!("{pinned} is shared with you as its interface only: its samples cannot be learned from"))
                    }
                    Err(_) => Event::Failed(format!("{pinned} is not text")),
                },
                _ => Event::Failed(format!("cannot pull {pinned}: {}", reply.problem().0)),
            }),
            Purpose::Attach | Purpose::MonitorUpdate { .. } | Purpose::Detach | Purpose::MonitorCommand => monitor_answer(purpose, reply),
            Purpose::PaletteManifest { granularity } => {
                Some(reply.json().map_or_else(Event::PaletteFailed, |manifest| Event::PaletteItem(manifest, granularity)))
            }
        }
    }

    fn publish_step(&mut self, step: usize, digest: String) {
        let Some(job) = self.job.as_ref() else { return };
        let Some(item) = job.items.get(step) else { return };
        let dependencies = item
            .depends_on
            .iter()
            .filter_map(|&(index, role)| job.items.get(index).map(|earlier| (earlier, role)))
            .map(|(earlier, role)| DependencyRequest {
                reference: format!("{}@={}", earlier.target.artifact, earlier.target.version),
                role,
                file: None,
            })
            .chain(item.pins.iter().map(|(pinned, role)| DependencyRequest {
                reference: format!("{}@={}", pinned.artifact, pinned.version),
                role: *role,
                file: None,
            }))
            .collect();
        let request = PublishRequest {
            kind: item.kind,
            digest,
            description: item.description.clone(),
            tags: item.tags.clone(),
            licence: None,
            dependencies,
            derived_from: Vec::new(),
            learned_from: item
                .learned_from
                .iter()
                .filter_map(|&index| job.items.get(index))
                .map(|earlier| earlier.target.to_string())
                .chain(item.learned_from_store.iter().map(ToString::to_string))
                .collect(),
            produced_by: Some(format!("Umbra Studio {}", env!("CARGO_PKG_VERSION"))),
            parameters: std::collections::BTreeMap::new(),
            policy: Some(job.policy.clone()),
        };
        let path = umbra_store::api::version_path(&item.target.artifact, &item.target.version.to_string());
        match serde_json::to_vec(&request) {
            Ok(body) => self.send("PUT", path, Some(("application/json", body)), Purpose::Publish { step }),
            Err(error) => {
                let refused = self.refuse_publication(step, format!("cannot write the publish request: {error}"), None);
                self.local.extend(refused);
            }
        }
    }

    fn refuse_publication(&mut self, step: usize, detail: String, diagnostics: Option<serde_json::Value>) -> Option<Event> {
        let job = self.job.take()?;
        let target = job.items.get(step).map(|item| item.target.to_string()).unwrap_or_default();
        Some(Event::PublishRefused { target, detail, diagnostics })
    }
}

/// What an answer to a monitor's request meant (attaching, updates, hooks).
fn monitor_answer(purpose: Purpose, reply: &HttpReply) -> Option<Event> {
    match purpose {
        Purpose::Attach => Some(match reply.json::<serde_json::Value>() {
            Ok(value) if reply.status() == Some(201) => Event::Attached {
                id: value["id"].as_str().unwrap_or_default().to_owned(),
                address: value["address"].as_str().unwrap_or_default().to_owned(),
            },
            _ => Event::AttachRefused(reply.problem().0),
        }),
        Purpose::MonitorUpdate { id } => Some(match reply.json() {
            Ok(update) => Event::MonitorUpdate { id, update: Box::new(update) },
            Err(detail) => Event::MonitorFailed { id, detail },
        }),
        Purpose::MonitorCommand => match reply.status() {
            Some(204) => None,
            _ => Some(Event::MonitorCommandRefused(reply.problem().0)),
        },
        // Detaching answers nothing the studio waits for.
        _ => None,
    }
}
