//! The studio's side of the server: the state of the store's dialogs and of the served run, and
//! what the answers do. *Publish…*, *Open from store…* and *Run in rerun* are asked for here;
//! their widgets are in `store_dialogs`. Answers arrive as [`Event`]s from the
//! [`crate::remote::Remote`]; errors are shown where they happened and in the log, and the
//! document is never touched by a failure.

use egui::Context;
use umbra_cells::remote::{RunInfo, RunRequest, RunState};
use umbra_engine::format::{TreeFormat, write_document};
use umbra_store::api::{ArtifactInfo, SearchResponse};
use umbra_store::{ArtifactKind, ArtifactName, DependencyRole, Granularity, Manifest, Policy, VersionRef, Visibility};

use super::StudioApp;
use crate::remote::{Connection, Event, Publication};

/// The dialogs' and the served run's state.
#[derive(Default)]
pub struct StoreUi {
    /// The publish dialog, when open.
    pub publish: Option<PublishForm>,
    /// The open-from-store dialog, when open.
    pub open: Option<OpenForm>,
    /// The sign-in dialog, when open: organisation and token.
    pub sign_in: Option<(String, String)>,
    /// The latest run on the server.
    pub run: Option<RunInfo>,
    /// Why the last run was refused, with the compile problems.
    pub run_refused: Option<(String, Vec<String>)>,
    /// When the run was last asked about (input time, seconds).
    last_run_poll_secs: f64,
    /// The store version the document was opened from (`org/name@version`).
    pub opened_from: Option<String>,
    /// A version to open once the server answers (a `?open=org/name@version` link).
    pending_open: Option<(String, String)>,
    /// The sign-in kept from the last start, used if the server hands out no session.
    pub remembered: Option<(String, String)>,
    /// Store versions the document builds on that are being pulled (`org/name@version`).
    pub(super) pulling: std::collections::BTreeSet<String>,
    /// Store versions the document builds on that cannot be used, with why.
    pub(super) unavailable: std::collections::BTreeMap<String, String>,
}

/// Who sees a publication.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Audience {
    /// The own organisation.
    Private,
    /// Named partner organisations.
    Partners,
    /// Everyone.
    Public,
}

/// The publish dialog.
#[derive(Clone, Debug)]
pub struct PublishForm {
    /// `org/name`'s name.
    pub name: String,
    /// Semantic version.
    pub version: String,
    /// What it does.
    pub description: String,
    /// Comma-separated tags.
    pub tags: String,
    /// Who sees it.
    pub audience: Audience,
    /// Comma-separated partner organisations.
    pub partners: String,
    /// Partners (and the public) get the interface only.
    pub interface_only: bool,
    /// Comma-separated allowed purposes (empty: any).
    pub purposes: String,
    /// The store's refusal: detail and diagnostics lines.
    pub refused: Option<(String, Vec<String>)>,
    /// A publication is under way.
    pub sending: bool,
    /// The name field got the keyboard focus (once, when the dialog opened).
    pub(super) focused: bool,
}

/// The open-from-store dialog.
#[derive(Clone, Debug, Default)]
pub struct OpenForm {
    /// Full-text words.
    pub text: String,
    /// An atom the behaviour achieves: `(fastened ?s)`.
    pub achieves: String,
    /// A node kind used (`human_action`, …).
    pub node_kind: String,
    /// A dependency (`org/name`).
    pub uses: String,
    /// The last results.
    pub results: Option<SearchResponse>,
    /// The picked artifact's versions.
    pub versions: Option<ArtifactInfo>,
    /// The picked version's manifest.
    pub manifest: Option<Manifest>,
    /// The purpose pulls are made for.
    pub purpose: String,
    /// The last error.
    pub error: Option<String>,
}

impl StudioApp {
    /// Handles the server's answers that arrived.
    pub(super) fn poll_remote(&mut self, ctx: &Context) {
        let Some(remote) = self.remote.as_mut() else { return };
        let events = remote.poll();
        for event in events {
            self.on_remote_event(event, ctx);
        }
        self.pull_store_libraries();
        // A run in progress is asked about twice a second.
        let now = ctx.input(|input| input.time);
        let store = &mut self.panels.store;
        if let (Some(run), Some(remote)) = (&store.run, self.remote.as_mut())
            && run.state == RunState::Running
        {
            if now - store.last_run_poll_secs >= 0.5 && !remote.busy() {
                store.last_run_poll_secs = now;
                remote.run_status(&run.id);
            }
            ctx.request_repaint_after_secs(0.5);
        }
    }

    fn on_remote_event(&mut self, event: Event, ctx: &Context) {
        if self.on_monitor_event(&event) {
            return;
        }
        match event {
            Event::Connection(connection) => self.on_connection(&connection),
            Event::Published(manifests) => {
                for manifest in &manifests {
                    self.info(format!("Published {}@{} ({}, {}).", manifest.artifact, manifest.version, manifest.kind, manifest.digest));
                }
                if let Some(last) = manifests.last() {
                    self.panels.store.opened_from = Some(format!("{}@{}", last.artifact, last.version));
                }
                self.panels.store.publish = None;
                self.relist_store_palette();
            }
            Event::PublishRefused { target, detail, diagnostics } => {
                let lines = diagnostic_lines(diagnostics.as_ref());
                self.error(format!("The store refused {target}: {detail}"));
                if let Some(form) = self.panels.store.publish.as_mut() {
                    form.sending = false;
                    form.refused = Some((format!("{target}: {detail}"), lines));
                }
            }
            Event::Found(results) => {
                if let Some(form) = self.panels.store.open.as_mut() {
                    form.results = Some(results);
                    form.error = None;
                }
            }
            Event::Versions(info) => {
                if let Some(form) = self.panels.store.open.as_mut() {
                    form.versions = Some(info);
                }
            }
            Event::Manifest(manifest) => {
                let pending = (manifest.artifact.clone(), manifest.version.clone());
                if self.panels.store.pending_open.as_ref() == Some(&pending) {
                    self.panels.store.pending_open = None;
                    self.pull_with_dependencies(&manifest, None);
                } else if let Some(form) = self.panels.store.open.as_mut() {
                    form.manifest = Some(manifest);
                }
            }
            Event::Pulled { manifest_artifact, version, role, text, granularity } => {
                self.on_pulled(format!("{manifest_artifact}@{version}"), role, &text, &granularity);
            }
            Event::Run(info) => {
                let first = self.panels.store.run.as_ref().is_none_or(|run| run.id != info.id);
                if first {
                    self.info(format!("Running in the {} cell on the server as {}; the viewer opens in a new tab.", info.cell, info.id));
                    ctx.open_url(egui::OpenUrl::new_tab(info.viewer_url.clone()));
                } else if info.state != RunState::Running
                    && self.panels.store.run.as_ref().is_some_and(|run| run.state == RunState::Running)
                {
                    self.info(format!("Run {} {:?} after {} ticks.", info.id, info.state, info.ticks));
                }
                self.panels.store.run = Some(info);
                self.panels.store.run_refused = None;
            }
            Event::RunRefused { detail, problems } => {
                self.error(format!("The server did not run the tree: {detail}"));
                for problem in &problems {
                    self.error(format!("  {problem}"));
                }
                self.panels.store.run_refused = Some((detail, problems));
            }
            Event::PaletteItem(manifest, granularity) => self.on_palette_item(&manifest, granularity),
            Event::DemonstrationsFound(found) => self.learn.store_hits = Some(found.hits),
            Event::DemonstrationPulled { pinned, text } => self.add_store_demonstration(&pinned, &text),
            Event::PaletteFailed(detail) => self.error(format!("Cannot list the store's libraries and subtrees for the palette: {detail}")),
            Event::PullFailed { reference, role: Some(DependencyRole::Subtree | DependencyRole::Library), detail } => {
                self.store_library_unavailable(reference, detail);
            }
            Event::PullFailed { reference, role: _, detail } => {
                let message = format!("cannot pull {reference}: {detail}");
                self.error(message.clone());
                if let Some(form) = self.panels.store.open.as_mut() {
                    form.error = Some(message);
                }
            }
            // Handled by `on_monitor_event`.
            Event::Attached { .. }
            | Event::AttachRefused(_)
            | Event::MonitorUpdate { .. }
            | Event::MonitorFailed { .. }
            | Event::MonitorCommandRefused(_) => {}
            Event::Failed(message) => {
                self.error(message.clone());
                if let Some(form) = self.panels.store.open.as_mut() {
                    form.error = Some(message);
                }
            }
        }
    }

    fn on_connection(&mut self, connection: &Connection) {
        match connection {
            Connection::SignedIn(session) => {
                self.info(format!("Signed in to the World Wide Lab store as {}.", session.org));
                self.relist_store_palette();
                if let Some(address) = self.panels.attach.link.take() {
                    self.attach(&address);
                }
            }
            Connection::Offline(reason) => self.info(format!("No store here ({reason}); the studio works offline.")),
            Connection::SignedOut => {
                if let (Some((org, token)), Some(remote)) = (self.panels.store.remembered.clone(), self.remote.as_mut()) {
                    remote.sign_in(&org, &token);
                    self.info(format!("Signed in to the store as {org} (with the token kept from last time)."));
                    self.relist_store_palette();
                }
            }
            Connection::Unknown | Connection::Connecting => {}
        }
        if let (Some((artifact, version)), Some(remote)) = (&self.panels.store.pending_open, self.remote.as_mut())
            && !matches!(connection, Connection::Offline(_))
        {
            remote.manifest(artifact, version);
        }
    }

    fn on_pulled(&mut self, name: String, role: Option<DependencyRole>, text: &str, granularity: &str) {
        match role {
            Some(DependencyRole::Domain) => self.load_domain(&name, text),
            Some(DependencyRole::Problem) => self.load_problem(&name, text),
            Some(DependencyRole::Subtree | DependencyRole::Library) => self.on_store_library(name, text, granularity),
            None if granularity == "interface" => {
                self.error(format!(
                    "{name} is shared with you as its interface only: its models can be planned with, its tree is not shown."
                ));
            }
            None => {
                // Unsaved changes are never thrown away: the user is asked first.
                let file = format!("{name}.json");
                let action = crate::actions::Action::OpenText { name: file.clone(), text: text.to_owned() };
                self.guard_unsaved(action, |app| {
                    app.open_text(&file, text);
                    app.panels.store.opened_from = Some(name);
                });
                self.panels.store.open = None;
            }
        }
    }

    /// Opens `org/name@version` from the store once the server answers (a shared link).
    pub fn open_from_store_link(&mut self, reference: &str) {
        match reference.parse::<VersionRef>() {
            Ok(pinned) => self.panels.store.pending_open = Some((pinned.artifact.to_string(), pinned.version.to_string())),
            Err(error) => self.error(format!("?open={reference}: {error} (expected org/name@version)")),
        }
    }

    /// Pulls the domain and problem of `manifest` (so the tree is checked in them once it
    /// opens), then the tree, for `purpose`.
    pub(super) fn pull_with_dependencies(&mut self, manifest: &Manifest, purpose: Option<&str>) {
        let Some(remote) = self.remote.as_mut() else { return };
        for dependency in &manifest.dependencies {
            if matches!(dependency.role, DependencyRole::Domain | DependencyRole::Problem) {
                remote.pull(&dependency.artifact, &dependency.version, purpose, Some(dependency.role));
            }
        }
        remote.pull(&manifest.artifact, &manifest.version, purpose, None);
    }

    /// Opens the publish dialog, prefilled from the document.
    pub(super) fn open_publish_dialog(&mut self) {
        let name = self
            .editor
            .file_name
            .as_deref()
            .map(|file| file.rsplit(['/', '\\']).next().unwrap_or(file))
            .and_then(|file| file.split('.').next())
            .unwrap_or("tree")
            .to_ascii_lowercase()
            .replace(|c: char| !(c.is_ascii_alphanumeric() || c == '-' || c == '_'), "-");
        self.panels.store.publish = Some(PublishForm {
            name,
            version: "1.0.0".to_owned(),
            description: String::new(),
            tags: String::new(),
            audience: Audience::Private,
            partners: String::new(),
            interface_only: true,
            purposes: String::new(),
            refused: None,
            sending: false,
            focused: false,
        });
    }

    /// Starts the current document on the server in the picked cell.
    pub(super) fn run_in_rerun(&mut self) {
        let Some(cell) = self.run.cell().map(|cell| (cell.name().to_owned(), cell.seed())) else {
            self.error("Pick a simulated cell in the Run tab first: Run in rerun runs the tree in it on the server.");
            return;
        };
        // The server runs one self-contained document: the trees of the store versions the
        // document builds on go with it.
        let inlined = self.document_with_store_trees();
        let document = match write_document(inlined.as_ref().unwrap_or(self.editor.document()), TreeFormat::Json, &self.limits) {
            Ok(text) => text,
            Err(error) => {
                self.error(format!("Cannot send the tree: {error}"));
                return;
            }
        };
        let request = RunRequest {
            document,
            cell: cell.0,
            seed: cell.1,
            config: None,
            max_ticks: None,
            tree_version: self.panels.store.opened_from.clone(),
        };
        match self.remote.as_mut() {
            Some(remote) if remote.session().is_some() => remote.start_run(&request),
            _ => self.error("Run in rerun needs the studio served by `umbra serve` (signed in)."),
        }
    }

    /// Stops the server's run.
    pub(super) fn stop_served_run(&mut self) {
        if let (Some(run), Some(remote)) = (&self.panels.store.run, self.remote.as_mut()) {
            remote.stop_run(&run.id);
        }
    }

    /// The publications of the current document: the PDDL domain and problem it names (when
    /// loaded) as `NAME-domain` and `NAME-problem`, then the tree pinning them.
    pub(super) fn publications(&self, org: &str, form: &PublishForm) -> Result<Vec<Publication>, String> {
        let version = umbra_store::names::parse_version(&form.version).map_err(|error| error.to_string())?;
        let target = |name: &str| -> Result<VersionRef, String> {
            let artifact = ArtifactName::new(&umbra_store::OrgName::new(org).map_err(|error| error.to_string())?, name)
                .map_err(|error| error.to_string())?;
            Ok(VersionRef { artifact, version: version.clone() })
        };
        let tags: Vec<String> = form.tags.split(',').map(str::trim).filter(|tag| !tag.is_empty()).map(str::to_owned).collect();
        let document = self.editor.document();
        let mut items = Vec::new();
        let mut depends_on = Vec::new();
        if let (Some(_), Some(domain)) = (&document.domain, &self.sources.domain) {
            depends_on.push((items.len(), DependencyRole::Domain));
            items.push(Publication {
                target: target(&format!("{}-domain", form.name))?,
                kind: ArtifactKind::Domain,
                body: domain.text.clone().into_bytes(),
                description: format!("The PDDL domain of {}", form.name),
                tags: tags.clone(),
                depends_on: Vec::new(),
                pins: Vec::new(),
                learned_from: Vec::new(),
                learned_from_store: Vec::new(),
            });
        }
        if let (Some(_), Some(problem)) = (&document.problem, &self.sources.problem) {
            depends_on.push((items.len(), DependencyRole::Problem));
            items.push(Publication {
                target: target(&format!("{}-problem", form.name))?,
                kind: ArtifactKind::Problem,
                body: problem.text.clone().into_bytes(),
                description: format!("The PDDL problem of {}", form.name),
                tags: tags.clone(),
                depends_on: Vec::new(),
                pins: Vec::new(),
                learned_from: Vec::new(),
                learned_from_store: Vec::new(),
            });
        }
        let body = write_document(document, TreeFormat::Json, &self.limits).map_err(|error| error.to_string())?.into_bytes();
        items.push(Publication {
            target: target(&form.name)?,
            kind: ArtifactKind::Tree,
            body,
            description: form.description.clone(),
            tags,
            depends_on,
            pins: self.store_pins()?,
            learned_from: Vec::new(),
            learned_from_store: Vec::new(),
        });
        Ok(items)
    }

    pub(super) fn policy_of(form: &PublishForm) -> Result<Policy, String> {
        let list =
            |text: &str| -> Vec<String> { text.split(',').map(str::trim).filter(|item| !item.is_empty()).map(str::to_owned).collect() };
        let partners = list(&form.partners);
        let visibility = match form.audience {
            Audience::Private => Visibility::Private,
            Audience::Public => Visibility::Public,
            Audience::Partners => Visibility::Partners { orgs: partners.clone() },
        };
        let level = if form.interface_only { Granularity::Interface } else { Granularity::Full };
        let mut granularity = std::collections::BTreeMap::new();
        match form.audience {
            Audience::Private => {}
            Audience::Partners => granularity.extend(partners.iter().map(|org| (org.clone(), level))),
            Audience::Public => {
                granularity.insert(umbra_store::policy::EVERYONE_ELSE.to_owned(), level);
            }
        }
        let policy = Policy { visibility, granularity, purposes: list(&form.purposes) };
        policy.validate().map_err(|error| error.to_string())?;
        Ok(policy)
    }
}

/// The check report's diagnostics as lines (`error: message`).
fn diagnostic_lines(diagnostics: Option<&serde_json::Value>) -> Vec<String> {
    let Some(list) = diagnostics.and_then(|report| report.get("diagnostics")).and_then(|list| list.as_array()) else { return Vec::new() };
    list.iter()
        .map(|diagnostic| {
            let severity = diagnostic["severity"].as_str().unwrap_or("error");
            let message = diagnostic["message"].as_str().unwrap_or_default();
            format!("{severity}: {message}")
        })
        .collect()
}
