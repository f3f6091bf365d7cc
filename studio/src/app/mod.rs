//! [`StudioApp`]: the whole studio — toolbar (top), palette (left), canvas (centre), inspector
//! (right), diagnostics / run / log (bottom) — and [`StudioApp::perform`], which carries out
//! every [`Action`]. The panels only read the state and produce actions; every change goes
//! through `perform`.

mod attach;
mod files;
mod learning;
pub mod menus;
mod monitor_panel;
pub(crate) mod panels;
mod perform;
mod sct_files;
mod state;
mod store_dialogs;
mod store_libraries;
mod store_ui;

use std::collections::HashMap;
use std::rc::Rc;
use std::sync::Arc;

use egui::Ui;
use umbra_engine::analysis::CheckWorld;
use umbra_engine::format::TreeFormat;
use umbra_engine::{Limits, NodeId, TreeDocument};

use crate::actions::{Action, SHORTCUTS};
use crate::canvas::{Canvas, Overlay};
#[cfg(target_arch = "wasm32")]
use crate::diagnostics::SLICE_BUDGET_SECS;
use crate::diagnostics::{Diagnostics, Severity};
use crate::editor::Editor;
use crate::palette::{PaletteEntry, builtin_entries, document_entries};
use crate::persist::{AUTOSAVE_KEY, Autosave, RunSettings};
use crate::run::RunSession;
use crate::{examples, visuals};
pub use state::{BottomTab, LoadedDomain, LoadedLibrary, LoadedProblem, LogLine, Sources, StoreLibrary, View};
use state::{PaletteKey, Panels};
pub use store_ui::{Audience, OpenForm, PublishForm, StoreUi};

/// Trees with more nodes open collapsed below their third level.
pub const LARGE_TREE_NODES: usize = 1_500;

/// The studio application: usable as an `eframe::App` and, for tests and benches, through
/// [`StudioApp::show`] inside any `egui::Ui`.
pub struct StudioApp {
    /// The document with its undo history, selection and file.
    pub editor: Editor,
    /// What the document refers to: the loaded domain and library, the import warnings.
    pub sources: Sources,
    /// The run of the main tree.
    pub run: RunSession,
    /// The document check's result and schedule.
    pub diagnostics: Diagnostics,
    /// Theme, bottom tab, tree history.
    pub view: View,
    /// The canvas's view (pan, zoom) and layout.
    pub canvas: Canvas,
    panels: Panels,
    /// Messages shown in the log panel, oldest first.
    pub log: Vec<LogLine>,
    /// The resource budgets for what the studio opens, saves, runs and analyses.
    pub limits: Limits,
    /// The server (`umbra serve` or a store), if the studio has one.
    pub remote: Option<crate::remote::Remote>,
    /// *Learn from demonstrations…*: the files, the running job and its result.
    pub learn: crate::learn::LearnUi,
    /// The BehaviorTree.CPP run shown on the canvas instead of the studio's own run, if one is
    /// open (a `.btlog`).
    pub monitor: Option<crate::monitor::MonitorSession>,
}

impl Default for StudioApp {
    fn default() -> Self {
        Self::new()
    }
}

impl StudioApp {
    /// The studio with its embedded defaults: the Fig 2.5 pick-and-place tree and the conveyor
    /// scenario.
    pub fn new() -> Self {
        let mut editor = Editor::new(examples::default_document());
        editor.file_name = Some(examples::TREES[0].file_name.to_owned());
        Self::with_editor(editor)
    }

    /// The studio with an empty document.
    pub fn empty() -> Self {
        Self::with_editor(Editor::default())
    }

    /// The studio editing `document`.
    pub fn with_document(document: TreeDocument) -> Self {
        let mut app = Self::with_editor(Editor::new(document));
        app.after_document_replaced();
        app
    }

    fn with_editor(editor: Editor) -> Self {
        Self {
            editor,
            sources: Sources::default(),
            run: RunSession::new(examples::default_scenario()),
            diagnostics: Diagnostics::default(),
            view: View::default(),
            canvas: Canvas::default(),
            panels: Panels::default(),
            log: Vec::new(),
            limits: Limits::default(),
            remote: None,
            learn: crate::learn::LearnUi::default(),
            monitor: None,
        }
    }

    /// The studio for eframe: restores the autosave (recovering unsaved work) if there is one.
    pub fn from_creation_context(cc: &eframe::CreationContext<'_>) -> Self {
        let text = cc.storage.and_then(|storage| storage.get_string(AUTOSAVE_KEY));
        let mut app = Self::new();
        if let Some(text) = text {
            app.restore_autosave(&text);
        }
        let sign_in = cc.storage.and_then(|storage| storage.get_string(crate::persist::STORE_SIGN_IN_KEY)).unwrap_or_default();
        if let Some((org, token)) = sign_in.split_once('\n')
            && !org.is_empty()
            && !token.is_empty()
        {
            app.remember_sign_in(org, token.trim());
        }
        app
    }

    /// The autosave text of the current state.
    pub fn autosave_text(&self) -> String {
        let mut autosave = Autosave::new(
            self.editor.document(),
            self.editor.file_name.clone(),
            self.editor.file_format,
            self.editor.is_dirty(),
            self.editor.current_tree_name().to_owned(),
            self.view.dark_mode,
        );
        autosave.domain = self.sources.domain.as_ref().map(|loaded| (loaded.file_name.clone(), loaded.text.clone()));
        autosave.problem = self.sources.problem.as_ref().map(|loaded| (loaded.file_name.clone(), loaded.text.clone()));
        autosave.xml_source = self.editor.xml_source.as_deref().map(str::to_owned);
        autosave.run = Some(RunSettings {
            scenario: self.run.scenario().clone(),
            cell: self.run.cell().map(|cell| (cell.name().to_owned(), cell.seed())),
            tick_rate_hz: self.run.tick_rate_hz,
        });
        autosave.to_text()
    }

    /// Restores an autosave; returns `false` (and logs why) if it is unreadable.
    pub fn restore_autosave(&mut self, text: &str) -> bool {
        match Autosave::from_text(text) {
            Ok((autosave, mut document)) => {
                // How the file was written comes back from the file itself, read again.
                let mut recovered = None;
                if let Some(source) = autosave.xml_source.as_deref() {
                    let name = autosave.file_name.as_deref().unwrap_or("the autosave");
                    match self.read_tree_file(source, name, TreeFormat::BtCppXml) {
                        Ok(read) => {
                            document.xml_form = read.document.xml_form;
                            recovered = Some(source.into());
                        }
                        Err(error) => {
                            self.info(format!("How {name} was written could not be recovered ({error}); saving writes Umbra's layout."));
                        }
                    }
                }
                self.editor.replace_document(document, autosave.file_name.clone(), autosave.file_format, autosave.dirty);
                self.editor.xml_source = recovered;
                self.editor.set_current_tree(&autosave.current_tree);
                self.view.dark_mode = autosave.dark_mode;
                if let Some((name, text)) = &autosave.domain {
                    self.load_domain(name, text);
                }
                if let Some((name, text)) = &autosave.problem {
                    self.load_problem(name, text);
                }
                if let Some(run) = &autosave.run {
                    self.restore_run_settings(run);
                }
                let name = autosave.file_name.unwrap_or_else(|| "the untitled document".to_owned());
                if autosave.dirty {
                    self.info(format!("Recovered unsaved changes to {name} from the autosave."));
                } else {
                    self.info(format!("Reopened {name}."));
                }
                self.after_document_replaced();
                true
            }
            Err(error) => {
                self.error(format!("Could not restore the last session: {error}"));
                false
            }
        }
    }

    /// Restores what the Run tab ticked against; a cell this build does not have is reported and
    /// the scenario kept.
    fn restore_run_settings(&mut self, run: &RunSettings) {
        self.run.set_scenario(run.scenario.clone());
        if run.tick_rate_hz.is_finite() {
            self.run.tick_rate_hz = run.tick_rate_hz.clamp(0.5, 60.0);
        }
        if let Some((name, seed)) = &run.cell
            && let Err(error) = self.run.set_cell(name, *seed)
        {
            self.error(format!("Cannot run against the autosaved cell `{name}` again: {error}"));
        }
    }

    /// Runs against the simulated cell `name` and, unless there are unsaved changes (which are
    /// never thrown away), opens the cell's reference tree. Used by the web build's `?cell=NAME`
    /// link.
    pub fn open_cell(&mut self, name: &str, ctx: &egui::Context) {
        self.perform(Action::PickCell { name: name.to_owned(), seed: 1 }, ctx);
        if self.run.cell().is_none_or(|cell| cell.name() != name) {
            return;
        }
        self.view.bottom_tab = BottomTab::Run;
        if self.editor.is_dirty() {
            self.info(format!("Running against the `{name}` cell; your unsaved tree stays open (📂 Reference tree opens the cell's)."));
        } else {
            self.perform(Action::LoadCellTree(name.to_owned()), ctx);
        }
    }

    /// Talks to the server behind `http` from now on: asks for the session it hands to a studio
    /// on this machine (signed in at once when served by `umbra serve`).
    pub fn connect(&mut self, http: Box<dyn crate::remote::Http>, ctx: &egui::Context) {
        let ctx = ctx.clone();
        let mut remote = crate::remote::Remote::new(http, move || ctx.request_repaint());
        remote.connect();
        self.remote = Some(remote);
    }

    /// Signs in with `org` and `token` whenever the server hands out no session (a sign-in kept
    /// from the last start).
    pub fn remember_sign_in(&mut self, org: &str, token: &str) {
        self.panels.store.remembered = Some((org.to_owned(), token.to_owned()));
    }

    /// Loads a learned node-library file (`umbra-library` JSON) into the palette.
    pub fn load_library(&mut self, name: &str, text: &str) {
        match umbra_library::library::LibraryFile::from_json(text, &self.limits) {
            Ok(library) => {
                let entries = crate::palette::library_entries(&library);
                self.info(format!(
                    "Loaded the node library {name}: {} behaviours and {} actions in the palette.",
                    library.entries.len(),
                    library.actions.len()
                ));
                self.sources.library = Some(LoadedLibrary { file_name: name.to_owned(), entries });
                self.sources.revision += 1;
            }
            Err(error) => self.error(format!("Could not load the node library {name}: {error}")),
        }
    }

    /// Loads a PDDL domain: the palette offers its actions and predicates, and the static
    /// analysis binds action leaves to it (unknown actions, arity, types, predicates).
    pub fn load_domain(&mut self, name: &str, text: &str) {
        match umbra_engine::pddl::parse_domain(text) {
            Ok(domain) => {
                self.info(format!(
                    "Loaded the PDDL domain `{}` from {name}: {} actions, {} predicates.",
                    domain.name,
                    domain.actions.len() + domain.durative_actions.len(),
                    domain.predicates.len()
                ));
                self.sources.domain = Some(LoadedDomain { file_name: name.to_owned(), text: text.to_owned(), domain: Arc::new(domain) });
                self.sources.revision += 1;
            }
            Err(error) => {
                self.error(format!("Could not load the PDDL domain {name}: {}", error.in_file(name)));
                self.view.bottom_tab = BottomTab::Log;
            }
        }
    }

    /// Loads a PDDL problem: with the domain, the initial state the document is checked in
    /// (grounded now, so a problem that does not fit the domain is reported at once).
    pub fn load_problem(&mut self, name: &str, text: &str) {
        let problem = match umbra_engine::pddl::parse_problem(text) {
            Ok(problem) => problem,
            Err(error) => {
                self.error(format!("Could not load the PDDL problem {name}: {}", error.in_file(name)));
                self.view.bottom_tab = BottomTab::Log;
                return;
            }
        };
        if let Some(loaded) = &self.sources.domain
            && let Err(error) = umbra_engine::pddl::GroundTask::with_limits(&loaded.domain, &problem, &self.limits)
        {
            self.error(format!("The PDDL problem {name} does not fit the domain: {error}"));
            self.view.bottom_tab = BottomTab::Log;
            return;
        }
        self.info(format!("Loaded the PDDL problem `{}` from {name}: {} objects.", problem.name, problem.objects.len()));
        self.sources.problem = Some(LoadedProblem { file_name: name.to_owned(), text: text.to_owned(), problem });
        self.sources.revision += 1;
    }

    /// The loaded PDDL domain's file name.
    pub fn domain_name(&self) -> Option<&str> {
        self.sources.domain.as_ref().map(|loaded| loaded.file_name.as_str())
    }

    /// Adds an info line to the log.
    pub fn info(&mut self, text: impl Into<String>) {
        self.log.push(LogLine { severity: Severity::Info, text: text.into() });
    }

    /// Adds a warning line to the log.
    pub fn warning(&mut self, text: impl Into<String>) {
        self.log.push(LogLine { severity: Severity::Warning, text: text.into() });
    }

    /// Adds an error line to the log.
    pub fn error(&mut self, text: impl Into<String>) {
        self.log.push(LogLine { severity: Severity::Error, text: text.into() });
    }

    fn after_document_replaced(&mut self) {
        // A large tree opens as an overview: its top three levels.
        if self.editor.current_tree().len() > LARGE_TREE_NODES {
            self.editor.collapse_at_depth(2);
            self.info("This tree is large: it opens collapsed (View › Expand all shows everything).");
        }
        self.run.invalidate();
        // A process watched live is left on the server too (its hooks removed).
        self.release_live();
        self.monitor = None;
        self.diagnostics.invalidate();
        self.view.tree_history.clear();
        self.canvas.request_open_fit();
        self.panels.palette_cache = None;
    }

    /// A tree just opened that does not fit the canvas legibly opens collapsed one level
    /// higher, frame by frame, until it fits or shows only the root's children.
    fn open_legibly(&mut self) {
        let Some(depth) = self.canvas.take_too_deep_to_fit() else { return };
        self.editor.collapse_at_depth(depth as usize - 1);
        self.canvas.request_open_fit();
        let message = "This tree is too wide to show whole with legible labels: it opens collapsed (View › Expand all shows everything).";
        if self.log.last().is_none_or(|line| line.text != message) {
            self.info(message);
        }
    }

    /// The tree-shaped title: file name and dirty marker, as in the window title.
    pub fn title(&self) -> String {
        let name = self.editor.file_name.clone().unwrap_or_else(|| "untitled".to_owned());
        format!("{}{name} — Umbra Studio", if self.editor.is_dirty() { "● " } else { "" })
    }

    /// What the diagnostics depend on besides the document: the run world and the sources.
    fn world_key(&self) -> u64 {
        use std::hash::{Hash as _, Hasher as _};
        // The store versions the document pins resolve its SubTrees: part of its world.
        let mut libraries = rustc_hash::FxHasher::default();
        self.editor.document().libraries.hash(&mut libraries);
        self.run.world_revision().wrapping_mul(1_000_003).wrapping_add(self.sources.revision) ^ libraries.finish()
    }

    /// The world the document is checked in — the one `umbra check` builds from the same
    /// files: the loaded domain with the loaded problem (or else the run's knowledge base) as
    /// the initial state, and the picked cell's behaviours.
    fn check_world(&self) -> CheckWorld {
        let behaviours = self.run.cell().map(|cell| cell.entry().behaviours());
        let with_behaviours = |world: CheckWorld| match &behaviours {
            Some(behaviours) => world.with_behaviours(behaviours.clone()),
            None => world,
        };
        let libraries = self.pinned_libraries();
        let with_behaviours = |world: CheckWorld| with_behaviours(world).with_libraries(libraries.clone());
        let world = with_behaviours(CheckWorld::new(self.limits));
        match (&self.sources.domain, &self.sources.problem) {
            (Some(domain), Some(problem)) => {
                let grounded = CheckWorld::new(self.limits).with_problem(Arc::clone(&domain.domain), &problem.problem);
                // A problem that does not fit was reported when it was loaded.
                grounded.map_or_else(|_| world.with_domain(Arc::clone(&domain.domain), Some(self.run.initial_kb())), with_behaviours)
            }
            (Some(domain), None) => world.with_domain(Arc::clone(&domain.domain), Some(self.run.initial_kb())),
            (None, _) => world.with_kb(self.run.initial_kb()),
        }
    }

    /// Recomputes diagnostics now if the document or its world changed since they were computed.
    pub fn refresh_diagnostics(&mut self) {
        let (revision, world_key) = (self.editor.document_revision(), self.world_key());
        if self.diagnostics.is_current(revision, world_key) {
            return;
        }
        let mut diagnostics = std::mem::take(&mut self.diagnostics);
        diagnostics.check(self.editor.document(), &self.sources.import_warnings, revision, world_key, || self.check_world());
        self.diagnostics = diagnostics;
    }

    /// Hands the check to the diagnostics worker thread if there is one (natively); in the
    /// browser runs it in slices of [`SLICE_BUDGET_SECS`] per frame; else checks now.
    fn check_diagnostics_off_the_frame(&mut self, ctx: &egui::Context) {
        let (revision, world_key) = (self.editor.document_revision(), self.world_key());
        let mut diagnostics = std::mem::take(&mut self.diagnostics);
        let handed_over =
            diagnostics
                .check_in_background(self.editor.document(), &self.sources.import_warnings, revision, world_key, || self.check_world());
        #[cfg(target_arch = "wasm32")]
        if !handed_over {
            let running = diagnostics.check_in_slices(
                &self.editor.shared_document(),
                &self.sources.import_warnings,
                revision,
                world_key,
                || self.check_world(),
                web_clock_secs,
                SLICE_BUDGET_SECS,
            );
            if running {
                ctx.request_repaint();
            } else if let Some(stats) = diagnostics.last_sliced.take() {
                web_sys::console::info_1(&stats.summary().into());
            }
            self.diagnostics = diagnostics;
            return;
        }
        let _ = ctx;
        self.diagnostics = diagnostics;
        if !handed_over {
            self.refresh_diagnostics();
        }
    }

    fn marks(&self) -> HashMap<NodeId, Severity> {
        self.diagnostics.marks(self.editor.current_tree_name())
    }

    fn palette_entries(&mut self) -> Rc<Vec<PaletteEntry>> {
        let key: PaletteKey =
            (self.editor.document_revision(), self.editor.current_tree_name().to_owned(), self.run.world_revision(), self.sources.revision);
        if let Some((cached, entries)) = &self.panels.palette_cache
            && *cached == key
        {
            return Rc::clone(entries);
        }
        let mut entries = builtin_entries();
        entries.extend(document_entries(self.editor.document(), &self.run.initial_kb(), self.editor.current_tree_name()));
        if let Some(loaded) = &self.sources.domain {
            let known: std::collections::HashSet<String> = entries.iter().map(|entry| entry.title.clone()).collect();
            let mut from_domain = crate::palette::domain_entries(&loaded.domain);
            from_domain.retain(|entry| !known.contains(&entry.title));
            entries.extend(from_domain);
        }
        if let Some(library) = &self.sources.library {
            entries.extend(library.entries.iter().cloned());
        }
        entries.extend(crate::store_palette::store_entries(self.sources.store_items.values()));
        entries.sort_by_key(|entry| entry.category);
        let entries = Rc::new(entries);
        self.panels.palette_cache = Some((key, Rc::clone(&entries)));
        entries
    }

    /// Shows the whole studio inside `ui` (the eframe root, or a test harness).
    pub fn show(&mut self, ui: &mut Ui) {
        let ctx = ui.ctx().clone();
        if !self.panels.fonts_installed {
            crate::fonts::install(&ctx);
            self.panels.fonts_installed = true;
        }
        if self.panels.theme_applied != Some(self.view.dark_mode) {
            ctx.set_visuals(visuals::theme_visuals(self.view.dark_mode));
            self.panels.theme_applied = Some(self.view.dark_mode);
        }
        let mut actions = Vec::new();
        self.diagnostics.receive();
        self.poll_remote(&ctx);
        self.collect_input(&ctx, &mut actions);
        let now = ctx.input(|input| input.time);
        if self.run.playing {
            actions.push(Action::AdvanceRun(ctx.input(|input| input.stable_dt).min(0.25)));
        }
        let revision = self.editor.revision();

        egui::Panel::top("umbra_toolbar").show(ui, |ui| menus::toolbar(ui, self, &mut actions));
        egui::Panel::bottom("umbra_status_bar").show(ui, |ui| panels::status_bar(ui, self));
        egui::Panel::bottom("umbra_bottom_panel").resizable(true).default_size(190.0).min_size(90.0).show(ui, |ui| {
            panels::bottom_panel(ui, self, &mut actions);
        });
        let entries = self.palette_entries();
        egui::Panel::left("umbra_palette").resizable(true).default_size(230.0).min_size(160.0).show(ui, |ui| {
            if self.view.focus_search {
                ui.memory_mut(|memory| memory.request_focus(egui::Id::unique(crate::palette::SEARCH_ID)));
                actions.push(Action::SearchFocused);
            }
            self.panels.palette.show(ui, &entries, &mut actions);
        });
        egui::Panel::right("umbra_inspector").resizable(true).default_size(300.0).min_size(220.0).show(ui, |ui| {
            self.panels.inspector.show(ui, &self.editor, &self.run, &mut actions);
        });
        egui::CentralPanel::default_margins().frame(egui::Frame::NONE).show(ui, |ui| {
            menus::tree_tabs(ui, self, &mut actions);
            let statuses = match &self.monitor {
                Some(monitor) => monitor.shown_statuses(self.editor.current_tree_name()),
                None => self.run.shown_statuses(self.editor.current_tree_name()),
            };
            let marks = self.marks();
            let dsn_positions =
                if self.monitor.is_some() { HashMap::new() } else { self.run.dsn_positions(self.editor.current_tree_name()) };
            let overlay = Overlay { statuses: &statuses, marks: &marks, dsn_positions: &dsn_positions, dark: self.view.dark_mode };
            actions.extend(self.canvas.show(ui, &self.editor, &overlay));
        });
        self.open_legibly();
        self.dialogs_ui(&ctx, &mut actions);
        self.attach_dialog_ui(&ctx, &mut actions);
        self.store_dialogs_ui(&ctx);
        self.learn_ui(&ctx);
        for action in actions {
            self.perform(action, &ctx);
        }
        if self.editor.revision() != revision
            && let Some(id) = self.editor.primary()
        {
            self.canvas.request_reveal(id);
        }
        // Only document edits reset the run; collapsing or switching trees keeps its history.
        if self.diagnostics.note_revision(self.editor.document_revision(), now) {
            self.run.invalidate();
        }
        if self.run.playing {
            ctx.request_repaint_after_secs(self.run.seconds_to_next_tick());
        }
        // Diagnostics after each edit, debounced while the user keeps typing; a check running
        // in slices goes on meanwhile.
        if self.diagnostics.is_slicing() {
            self.check_diagnostics_off_the_frame(&ctx);
        } else if !self.diagnostics.is_current(self.editor.document_revision(), self.world_key()) {
            let wait = self.diagnostics.wait_secs(self.editor.document_revision(), now);
            if wait <= 0.0 {
                self.check_diagnostics_off_the_frame(&ctx);
            } else {
                ctx.request_repaint_after_secs(wait as f32);
            }
        }
        ctx.send_viewport_cmd(egui::ViewportCommand::Title(self.title()));
    }

    fn collect_input(&mut self, ctx: &egui::Context, actions: &mut Vec<Action>) {
        let typing = ctx.text_edit_focused();
        let events = ctx.input(|input| input.events.clone());
        for event in events {
            match event {
                egui::Event::Copy if !typing => actions.push(Action::Copy),
                egui::Event::Cut if !typing => actions.push(Action::Cut),
                egui::Event::Paste(text) if !typing => actions.push(Action::Paste(text)),
                _ => {}
            }
        }
        let dropped = ctx.input(|input| input.raw.dropped_files.clone());
        for file in dropped {
            self.open_dropped_file(&file, actions);
        }
        if typing {
            return;
        }
        let selected = self.editor.primary();
        for shortcut in SHORTCUTS {
            if ctx.input_mut(|input| input.consume_shortcut(&shortcut.keys))
                && let Some(action) = (shortcut.action)(selected)
            {
                actions.push(action);
            }
        }
    }
}

impl eframe::App for StudioApp {
    fn ui(&mut self, ui: &mut Ui, _frame: &mut eframe::Frame) {
        self.show(ui);
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        storage.set_string(AUTOSAVE_KEY, self.autosave_text());
        // A token the user typed in is kept; the session a serving origin hands out is not.
        let typed_in = self.remote.as_ref().and_then(|remote| remote.session()).filter(|session| session.typed_in);
        let kept = typed_in
            .map(|session| format!("{}\n{}", session.org, session.token))
            .or_else(|| self.panels.store.remembered.as_ref().map(|(org, token)| format!("{org}\n{token}")));
        storage.set_string(crate::persist::STORE_SIGN_IN_KEY, kept.unwrap_or_default());
    }

    fn auto_save_interval(&self) -> std::time::Duration {
        std::time::Duration::from_secs(5)
    }
}

/// The default file name for saving the document in `format`.
pub fn default_file_name(editor: &Editor, format: TreeFormat) -> String {
    let stem = editor
        .file_name
        .as_deref()
        .map(|name| name.rsplit(['/', '\\']).next().unwrap_or(name))
        .and_then(|name| name.rsplit_once('.').map(|(stem, _)| stem.to_owned()))
        .unwrap_or_else(|| editor.document().main_tree_name().unwrap_or("tree").to_owned());
    format!("{stem}.{}", format.extension())
}

/// Seconds on the browser's monotonic clock (the wall clock where there is none).
#[cfg(target_arch = "wasm32")]
fn web_clock_secs() -> f64 {
    web_sys::window().and_then(|window| window.performance()).map_or_else(js_sys::Date::now, |performance| performance.now()) / 1000.0
}
