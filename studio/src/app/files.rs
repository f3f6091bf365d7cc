//! Opening and saving: Umbra JSON and BehaviorTree.CPP XML, by file name natively (an in-app
//! file dialog) and by file picker and download on the web; dropped files; the "discard
//! unsaved changes?" question; the shortcut help window.

use std::cell::RefCell;
use std::rc::Rc;

use egui::{Context, RichText};
use umbra_engine::format::btcpp::IncludeLoader;
#[cfg(target_arch = "wasm32")]
use umbra_engine::format::btcpp::NoIncludes;
use umbra_engine::format::{TreeFormat, read_document, write_document};

use super::{BottomTab, StudioApp, default_file_name};
use crate::actions::{Action, SHORTCUTS};

/// Files read by the browser's file picker, waiting to be opened.
type Inbox = Rc<RefCell<Vec<(String, Vec<u8>)>>>;

/// Open dialogs and pending questions.
#[derive(Default)]
pub(super) struct Dialogs {
    confirm_discard: Option<Action>,
    discard_confirmed: bool,
    file_dialog: Option<FileDialog>,
    inbox: Inbox,
}

#[derive(Clone, Copy, PartialEq, Eq)]
#[cfg_attr(target_arch = "wasm32", allow(dead_code))] // the browser opens files with its own picker
enum DialogMode {
    Open,
    Save(TreeFormat),
    /// The current PHAST tree's SCT (Alg 11).
    SaveSct,
}

#[cfg_attr(target_arch = "wasm32", allow(dead_code))] // the directory listing is native only
struct FileDialog {
    mode: DialogMode,
    directory: String,
    file_name: String,
    entries: Vec<(String, bool)>,
    listed: Option<String>,
}

impl FileDialog {
    fn new(mode: DialogMode, file_name: String) -> Self {
        let directory = std::env::current_dir().map_or_else(|_| ".".to_owned(), |dir| dir.display().to_string());
        Self { mode, directory, file_name, entries: Vec::new(), listed: None }
    }

    #[cfg(not(target_arch = "wasm32"))]
    fn refresh(&mut self) {
        if self.listed.as_ref() == Some(&self.directory) {
            return;
        }
        self.listed = Some(self.directory.clone());
        self.entries.clear();
        if let Ok(read) = std::fs::read_dir(&self.directory) {
            for entry in read.flatten() {
                let name = entry.file_name().to_string_lossy().into_owned();
                let is_dir = entry.file_type().is_ok_and(|kind| kind.is_dir());
                let extension = std::path::Path::new(&name).extension().map(std::ffi::OsStr::to_ascii_lowercase);
                let tree_file = extension.is_some_and(|ext| ext == "json" || ext == "xml");
                if !name.starts_with('.') && (is_dir || tree_file) {
                    self.entries.push((name, is_dir));
                }
            }
        }
        self.entries.sort_by(|a, b| b.1.cmp(&a.1).then_with(|| a.0.cmp(&b.0)));
    }

    #[cfg(target_arch = "wasm32")]
    #[allow(clippy::unused_self)] // the browser has no directory listing
    fn refresh(&mut self) {}

    fn path(&self) -> String {
        if std::path::Path::new(&self.file_name).is_absolute() {
            return self.file_name.clone();
        }
        std::path::Path::new(&self.directory).join(&self.file_name).display().to_string()
    }
}

/// What a PDDL file defines.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum PddlFile {
    Domain,
    Problem,
}

/// What a text defines if it is PDDL: `(define (domain …` or `(define (problem …` after
/// comments.
fn pddl_file(text: &str) -> Option<PddlFile> {
    let code: String = text.lines().map(|line| line.split(';').next().unwrap_or("")).collect::<Vec<_>>().join(" ");
    let words: Vec<&str> =
        code.split(|c: char| c.is_whitespace() || c == '(' || c == ')').filter(|word| !word.is_empty()).take(2).collect();
    if !words.first().is_some_and(|word| word.eq_ignore_ascii_case("define")) {
        return None;
    }
    match words.get(1).map(|word| word.to_ascii_lowercase()).as_deref() {
        Some("domain") => Some(PddlFile::Domain),
        Some("problem") => Some(PddlFile::Problem),
        _ => None,
    }
}

/// How long a monitored run lasts, in seconds (to its last transition).
fn monitor_seconds(monitor: &crate::monitor::MonitorSession) -> f64 {
    #[allow(clippy::cast_precision_loss)] // a display of seconds
    let seconds = monitor.offset_usec_at(monitor.len()) as f64 / 1e6;
    seconds
}

fn is_file_path(name: &str) -> bool {
    !cfg!(target_arch = "wasm32") && std::path::Path::new(name).is_absolute()
}

impl StudioApp {
    /// Runs `proceed` unless the document has unsaved changes, in which case the user is asked
    /// first and `action` is performed again if they agree.
    pub(super) fn guard_unsaved(&mut self, action: Action, proceed: impl FnOnce(&mut Self)) {
        if self.editor.is_dirty() && !std::mem::take(&mut self.panels.dialogs.discard_confirmed) {
            self.panels.dialogs.confirm_discard = Some(action);
            return;
        }
        proceed(self);
    }

    pub(super) fn open_file_dialog(&mut self, ctx: &Context) {
        #[cfg(target_arch = "wasm32")]
        if let Err(error) = web::pick_file(&self.panels.dialogs.inbox, ctx) {
            self.error(format!("Cannot open the file picker: {error}"));
        }
        #[cfg(not(target_arch = "wasm32"))]
        {
            let _ = ctx;
            self.panels.dialogs.file_dialog = Some(FileDialog::new(DialogMode::Open, String::new()));
        }
    }

    /// Opens a file from its bytes: a BehaviorTree.CPP run log to replay, or text
    /// ([`Self::open_text`]).
    pub fn open_bytes(&mut self, name: &str, bytes: &[u8]) {
        if bytes.starts_with(umbra_engine::format::btlog::MAGIC) {
            return self.open_btlog(name, bytes);
        }
        match std::str::from_utf8(bytes) {
            Ok(text) => self.open_text(name, text),
            Err(error) => {
                let at = error.valid_up_to();
                self.error(format!("Could not open {name}: byte {at} is not UTF-8 text; expected a tree, PDDL, CSV or library file, or a BehaviorTree.CPP .btlog"));
                self.view.bottom_tab = BottomTab::Log;
            }
        }
    }

    /// Opens a BehaviorTree.CPP run log: its tree becomes the document (one tree per tree
    /// instance) and its transitions the Run tab's timeline.
    fn open_btlog(&mut self, name: &str, bytes: &[u8]) {
        match umbra_engine::format::btlog::read_btlog(bytes, &self.limits) {
            Ok(log) => {
                let monitor = crate::monitor::MonitorSession::from_log(name, &log);
                let document = monitor.document().clone();
                let summary = format!(
                    "Opened the BehaviorTree.CPP run log {name}: {} nodes in {} tree instances, {} transitions over {:.1} s.",
                    log.tree.nodes.len(),
                    document.trees.len(),
                    monitor.len(),
                    monitor_seconds(&monitor),
                );
                self.editor.replace_document(document, None, TreeFormat::BtCppXml, false);
                self.sources.import_warnings.clear();
                self.after_document_replaced();
                self.monitor = Some(monitor);
                self.view.bottom_tab = BottomTab::Run;
                self.info(summary);
                if log.trailing_bytes > 0 {
                    self.warning(format!(
                        "{name} ends in the middle of a transition ({} bytes left over): the run was cut short.",
                        log.trailing_bytes
                    ));
                }
            }
            Err(error) => {
                self.error(format!("Could not open {name}: {error}"));
                self.view.bottom_tab = BottomTab::Log;
            }
        }
    }

    /// Opens a document from its text (`name` decides nothing: XML is recognised by content).
    pub fn open_text(&mut self, name: &str, text: &str) {
        if let Err(error) = self.limits.check_bytes(|| name.to_owned(), text.len()) {
            self.error(format!("Could not open {name}: {error}"));
            self.view.bottom_tab = BottomTab::Log;
            return;
        }
        match pddl_file(text) {
            Some(PddlFile::Domain) => return self.load_domain(name, text),
            Some(PddlFile::Problem) => return self.load_problem(name, text),
            None => {}
        }
        if std::path::Path::new(name).extension().is_some_and(|extension| extension.eq_ignore_ascii_case("csv")) {
            return self.add_demonstration(name, text);
        }
        if super::sct_files::is_sct(text) {
            return self.open_sct(name, text);
        }
        if !text.trim_start().starts_with('<') && text.contains(umbra_library::library::FORMAT_NAME) {
            let is_library = serde_json::from_str::<serde_json::Value>(text)
                .is_ok_and(|value| value.get("format").and_then(serde_json::Value::as_str) == Some(umbra_library::library::FORMAT_NAME));
            if is_library {
                self.load_library(name, text);
                return;
            }
        }
        let format = TreeFormat::sniff(text);
        match self.read_tree_file(text, name, format) {
            Ok(read) => {
                let (document, warnings) = (read.document, read.warnings);
                let summary = format!("Opened {name} ({} trees, {} nodes).", document.trees.len(), document.node_count());
                let references = [(document.domain.clone(), PddlFile::Domain), (document.problem.clone(), PddlFile::Problem)];
                let from_xml = document.xml_form.is_some();
                self.editor.replace_document(document, Some(name.to_owned()), format, false);
                if from_xml {
                    self.editor.xml_source = Some(text.into());
                }
                for (reference, kind) in references {
                    if let Some(reference) = reference {
                        self.load_referenced(name, &reference, kind);
                    }
                }
                let warned = !warnings.is_empty();
                self.sources.import_warnings = warnings;
                self.after_document_replaced();
                self.info(summary);
                if warned {
                    self.view.bottom_tab = BottomTab::Diagnostics;
                }
            }
            Err(error) => {
                self.error(format!("Could not open {name}: {error}"));
                self.view.bottom_tab = BottomTab::Log;
            }
        }
    }

    /// Reads the tree document `text` (the file `name`), its includes relative to it (native;
    /// on the web a file has no includes to read).
    pub(super) fn read_tree_file(
        &self,
        text: &str,
        name: &str,
        format: TreeFormat,
    ) -> Result<umbra_engine::format::ReadDocument, umbra_engine::format::ReadError> {
        #[cfg(not(target_arch = "wasm32"))]
        let mut files = umbra_files::FileIncludes::new(self.limits);
        #[cfg(not(target_arch = "wasm32"))]
        let loader: &mut dyn IncludeLoader = &mut files;
        #[cfg(target_arch = "wasm32")]
        let loader: &mut dyn IncludeLoader = &mut NoIncludes;
        read_document(text, Some(name), format, loader, &self.limits)
    }

    /// Loads the PDDL domain or problem a document names, relative to the document (native; on
    /// the web the user opens that file too). A `problem` that is not PDDL (a knowledge base)
    /// is left to the Run tab.
    fn load_referenced(&mut self, document: &str, reference: &str, kind: PddlFile) {
        let what = if kind == PddlFile::Domain { "PDDL domain" } else { "PDDL problem" };
        #[cfg(target_arch = "wasm32")]
        let _ = document;
        #[cfg(not(target_arch = "wasm32"))]
        if is_file_path(document) {
            let path = std::path::Path::new(document).parent().unwrap_or_else(|| std::path::Path::new(".")).join(reference);
            match umbra_files::read_text(&path, &self.limits) {
                Ok(text) if pddl_file(&text) == Some(kind) => match kind {
                    PddlFile::Domain => self.load_domain(&path.display().to_string(), &text),
                    PddlFile::Problem => self.load_problem(&path.display().to_string(), &text),
                },
                Ok(_) => {}
                Err(error) => self.error(format!("The document names the {what} {reference}, which could not be read ({error}).")),
            }
            return;
        }
        let loaded = match kind {
            PddlFile::Domain => self.sources.domain.as_ref().map(|loaded| loaded.file_name.as_str()),
            PddlFile::Problem => self.sources.problem.as_ref().map(|loaded| loaded.file_name.as_str()),
        };
        // A domain pulled from the store (`org/name@version`) is the one the tree pins.
        if loaded.is_none_or(|loaded| !loaded.contains('@') && !loaded.ends_with(reference.rsplit('/').next().unwrap_or(reference))) {
            self.info(format!("The document names the {what} {reference}: open that file too (File › Open)."));
        }
    }

    pub(super) fn open_dropped_file(&mut self, file: &egui::DroppedFileHandle, actions: &mut Vec<Action>) {
        let name = file.path().display().to_string();
        #[cfg(not(target_arch = "wasm32"))]
        match file.bytes() {
            Ok(bytes) => actions.push(Action::OpenBytes { name, bytes: bytes.clone() }),
            Err(error) => self.error(format!("Could not read {name}: {error}")),
        }
        #[cfg(target_arch = "wasm32")]
        {
            // The bytes arrive later, through the inbox (read by `dialogs_ui`).
            let _ = actions;
            let file = std::sync::Arc::clone(file);
            let inbox = Rc::clone(&self.panels.dialogs.inbox);
            wasm_bindgen_futures::spawn_local(async move {
                if let Ok(bytes) = file.bytes_async().await {
                    inbox.borrow_mut().push((name, bytes));
                }
            });
        }
    }

    pub(super) fn save(&mut self, save_as: bool) {
        let format = self.editor.file_format;
        if cfg!(target_arch = "wasm32") {
            let name = default_file_name(&self.editor, format);
            self.write_file(&name, format);
            return;
        }
        if let Some(path) = self.editor.file_name.clone().filter(|name| !save_as && is_file_path(name)) {
            self.write_file(&path, format);
        } else {
            let dialog = FileDialog::new(DialogMode::Save(format), default_file_name(&self.editor, format));
            self.panels.dialogs.file_dialog = Some(dialog);
        }
    }

    pub(super) fn export_xml(&mut self) {
        let format = TreeFormat::BtCppXml;
        if cfg!(target_arch = "wasm32") {
            let name = default_file_name(&self.editor, format);
            self.write_file(&name, format);
        } else {
            self.panels.dialogs.file_dialog = Some(FileDialog::new(DialogMode::Save(format), default_file_name(&self.editor, format)));
        }
    }

    /// Asks where to save the current PHAST tree's SCT (native).
    pub(super) fn ask_sct_path(&mut self, file_name: String) {
        self.panels.dialogs.file_dialog = Some(FileDialog::new(DialogMode::SaveSct, file_name));
    }

    /// Writes the document to `path` (native) or downloads it as `path` (web).
    pub(super) fn write_file(&mut self, path: &str, format: TreeFormat) {
        let text = write_document(self.editor.document(), format, &self.limits).map_err(|error| error.to_string());
        #[cfg(not(target_arch = "wasm32"))]
        let result = text
            .and_then(|text| umbra_files::write_atomically(std::path::Path::new(path), text.as_bytes()).map_err(|error| error.to_string()));
        #[cfg(target_arch = "wasm32")]
        let result = text.and_then(|text| web::download(path, &text));
        match result {
            Ok(()) => {
                // An export to XML saves the document only if XML is its format.
                if format == self.editor.file_format
                    || self.editor.file_name.is_none()
                    || !is_file_path(self.editor.file_name.as_deref().unwrap_or(""))
                {
                    self.editor.mark_saved(Some(path.to_owned()), format);
                }
                self.info(format!("Saved {path}."));
            }
            Err(error) => {
                self.error(format!("Could not save {path}: {error}"));
                self.view.bottom_tab = BottomTab::Log;
            }
        }
    }

    pub(super) fn dialogs_ui(&mut self, ctx: &Context, actions: &mut Vec<Action>) {
        let arrived: Vec<(String, Vec<u8>)> = self.panels.dialogs.inbox.borrow_mut().drain(..).collect();
        actions.extend(arrived.into_iter().map(|(name, bytes)| Action::OpenBytes { name, bytes }));
        if let Some(action) = self.panels.dialogs.confirm_discard.clone() {
            let mut close = false;
            egui::Modal::new(egui::Id::unique("confirm_discard")).show(ctx, |ui| {
                ui.heading("Discard unsaved changes?");
                ui.label(format!("{} has changes that are not saved.", self.editor.file_name.as_deref().unwrap_or("The document")));
                ui.add_space(8.0);
                ui.horizontal(|ui| {
                    if ui.button("Discard changes").clicked() {
                        self.panels.dialogs.discard_confirmed = true;
                        actions.push(action.clone());
                        close = true;
                    }
                    if ui.button("Cancel").clicked() {
                        close = true;
                    }
                });
            });
            if close {
                self.panels.dialogs.confirm_discard = None;
            }
        }
        self.file_dialog_ui(ctx, actions);
        if self.view.show_shortcuts {
            let mut open = true;
            egui::Window::new("Keyboard shortcuts").open(&mut open).collapsible(false).resizable(false).show(ctx, |ui| {
                egui::Grid::new("shortcut_grid").striped(true).show(ui, |ui| {
                    for shortcut in SHORTCUTS {
                        ui.label(RichText::new(ctx.format_shortcut(&shortcut.keys)).monospace());
                        ui.label(shortcut.description);
                        ui.end_row();
                    }
                    ui.label(RichText::new("Ctrl+C / X / V").monospace());
                    ui.label("Copy, cut, paste nodes (as Umbra JSON text; BT.CPP XML pastes too)");
                    ui.end_row();
                    ui.label(RichText::new("Middle/right drag, scroll").monospace());
                    ui.label("Pan the canvas; Ctrl+scroll or pinch zooms");
                    ui.end_row();
                });
            });
            if !open {
                actions.push(Action::ShowShortcuts);
            }
        }
    }

    fn file_dialog_ui(&mut self, ctx: &Context, actions: &mut Vec<Action>) {
        let Some(dialog) = self.panels.dialogs.file_dialog.as_mut() else { return };
        dialog.refresh();
        let title = match dialog.mode {
            DialogMode::Open => "Open a tree file",
            DialogMode::Save(TreeFormat::Json) => "Save as Umbra JSON",
            DialogMode::Save(TreeFormat::BtCppXml) => "Export BehaviorTree.CPP XML",
            DialogMode::SaveSct => "Save the tree's shared control template (SCT)",
        };
        let mut open = true;
        let mut chosen = None;
        egui::Window::new(title).open(&mut open).collapsible(false).default_width(460.0).show(ctx, |ui| {
            ui.horizontal(|ui| {
                let label = ui.label("Folder");
                ui.add(egui::TextEdit::singleline(&mut dialog.directory).desired_width(f32::INFINITY)).labelled_by(label.id);
            });
            egui::ScrollArea::vertical().max_height(260.0).show(ui, |ui| {
                if ui.selectable_label(false, "📁 ..").clicked()
                    && let Some(parent) = std::path::Path::new(&dialog.directory).parent()
                {
                    dialog.directory = parent.display().to_string();
                }
                let entries = dialog.entries.clone();
                for (name, is_dir) in entries {
                    let icon = if is_dir { "📁" } else { "📄" };
                    let response = ui.selectable_label(dialog.file_name == name, format!("{icon} {name}"));
                    if response.clicked() {
                        if is_dir {
                            dialog.directory = std::path::Path::new(&dialog.directory).join(&name).display().to_string();
                        } else {
                            dialog.file_name.clone_from(&name);
                        }
                    }
                    if response.double_clicked() && !is_dir {
                        chosen = Some(dialog.path());
                    }
                }
            });
            ui.horizontal(|ui| {
                let label = ui.label("File name");
                let response = ui.add(egui::TextEdit::singleline(&mut dialog.file_name).desired_width(280.0)).labelled_by(label.id);
                let confirm = if matches!(dialog.mode, DialogMode::Open) { "Open" } else { "Save" };
                if (ui.button(confirm).clicked() || (response.lost_focus() && ui.input(|input| input.key_pressed(egui::Key::Enter))))
                    && !dialog.file_name.is_empty()
                {
                    chosen = Some(dialog.path());
                }
            });
        });
        let mode = dialog.mode;
        if let Some(path) = chosen {
            self.panels.dialogs.file_dialog = None;
            actions.push(match mode {
                DialogMode::Open => Action::OpenPath(path),
                DialogMode::Save(format) => Action::SaveTo(path, format),
                DialogMode::SaveSct => Action::SaveSctTo(path),
            });
        } else if !open {
            self.panels.dialogs.file_dialog = None;
        }
    }

    #[cfg(not(target_arch = "wasm32"))]
    pub(super) fn open_path(&mut self, path: &str) {
        let absolute = std::fs::canonicalize(path).map_or_else(|_| path.to_owned(), |path| path.display().to_string());
        match umbra_files::read_bytes(std::path::Path::new(&absolute), &self.limits) {
            Ok(bytes) => self.open_bytes(&absolute, &bytes),
            Err(error) => self.error(format!("Could not open {error}")),
        }
    }

    #[cfg(target_arch = "wasm32")]
    pub(super) fn open_path(&mut self, path: &str) {
        self.error(format!("Cannot read {path} in the browser; use the file picker."));
    }
}

/// Downloads `text` as the file `name` (the browser's way to save).
#[cfg(target_arch = "wasm32")]
pub(super) use web::download;

#[cfg(target_arch = "wasm32")]
mod web {
    //! The browser's file picker and downloads.
    use wasm_bindgen::{JsCast as _, JsValue};

    use super::Inbox;

    #[allow(clippy::needless_pass_by_value)] // `map_err(js_error)` hands the value over
    fn js_error(value: JsValue) -> String {
        value.as_string().unwrap_or_else(|| format!("{value:?}"))
    }

    fn document() -> Result<web_sys::Document, String> {
        web_sys::window().and_then(|window| window.document()).ok_or_else(|| "no browser document".to_owned())
    }

    /// Opens the browser's file picker; the text of each chosen file arrives in `inbox`.
    pub fn pick_file(inbox: &Inbox, ctx: &egui::Context) -> Result<(), String> {
        let (inbox, ctx) = (std::rc::Rc::clone(inbox), ctx.clone());
        let input: web_sys::HtmlInputElement =
            document()?.create_element("input").map_err(js_error)?.dyn_into().map_err(|_| "not an input element".to_owned())?;
        input.set_type("file");
        input.set_accept(".json,.xml,.pddl,.csv,.btlog");
        input.set_multiple(true);
        let picked = input.clone();
        let on_change = wasm_bindgen::closure::Closure::once_into_js(move || {
            let Some(files) = picked.files() else { return };
            // Several files (demonstrations for learning) arrive one by one.
            for index in 0..files.length() {
                let Some(file) = files.get(index) else { continue };
                let (name, promise, inbox, ctx) = (file.name(), file.array_buffer(), std::rc::Rc::clone(&inbox), ctx.clone());
                wasm_bindgen_futures::spawn_local(async move {
                    if let Ok(buffer) = wasm_bindgen_futures::JsFuture::from(promise).await {
                        inbox.borrow_mut().push((name, js_sys::Uint8Array::new(&buffer).to_vec()));
                        ctx.request_repaint();
                    }
                });
            }
        });
        input.set_onchange(Some(on_change.unchecked_ref()));
        input.click();
        Ok(())
    }

    /// Downloads `text` as a file called `name`.
    pub fn download(name: &str, text: &str) -> Result<(), String> {
        let parts = js_sys::Array::new();
        parts.push(&JsValue::from_str(text));
        let options = web_sys::BlobPropertyBag::new();
        let xml = std::path::Path::new(name).extension().is_some_and(|extension| extension.eq_ignore_ascii_case("xml"));
        options.set_type(if xml { "application/xml" } else { "application/json" });
        let blob = web_sys::Blob::new_with_str_sequence_and_options(&parts, &options).map_err(js_error)?;
        let url = web_sys::Url::create_object_url_with_blob(&blob).map_err(js_error)?;
        let anchor: web_sys::HtmlAnchorElement =
            document()?.create_element("a").map_err(js_error)?.dyn_into().map_err(|_| "not an anchor".to_owned())?;
        anchor.set_href(&url);
        anchor.set_download(name);
        anchor.click();
        web_sys::Url::revoke_object_url(&url).map_err(js_error)
    }
}
