//! [`StudioApp::perform`]: carrying out [`Action`]s — the one place the studio's state
//! changes. The match names every action.

use umbra_engine::format::TreeFormat;
use umbra_engine::{NodeId, NodeKind, Tree, TreeDocument};

use super::{BottomTab, StudioApp};
use crate::actions::{Action, Direction, PaletteDrag};
use crate::editor::ops::Placement;
use crate::editor::{Command, CommandError, clipboard, ops};
use crate::examples;

impl StudioApp {
    /// Carries out an action; problems go to the log.
    pub fn perform(&mut self, action: Action, ctx: &egui::Context) {
        if let Err(error) = self.try_perform(action, ctx) {
            self.error(error.to_string());
        }
    }

    // One arm per action: the match is the table of what each action does.
    #[allow(clippy::too_many_lines)]
    fn try_perform(&mut self, action: Action, ctx: &egui::Context) -> Result<(), CommandError> {
        match action {
            // Files.
            Action::New => self.guard_unsaved(Action::New, |app| {
                app.editor.replace_document(TreeDocument::single("MainTree", Tree::new()), None, TreeFormat::Json, false);
                app.sources.import_warnings.clear();
                app.after_document_replaced();
                app.info("New document.");
            }),
            Action::Open => self.guard_unsaved(Action::Open, |app| app.open_file_dialog(ctx)),
            Action::OpenText { name, text } => self.open_text(&name, &text),
            Action::OpenBytes { name, bytes } => self.open_bytes(&name, &bytes),
            Action::OpenPath(path) => self.open_path(&path),
            Action::Save => self.save(false),
            Action::SaveAs => self.save(true),
            Action::SaveTo(path, format) => self.write_file(&path, format),
            Action::ExportXml => self.export_xml(),
            Action::ExportSct => self.export_sct(),
            Action::SaveSctTo(path) => self.save_sct_to(&path),
            Action::LoadExample(index) => self.load_example(index),
            Action::LoadGenerated(nodes) => self.load_generated(nodes),
            Action::LoadCellTree(name) => self.load_cell_tree(&name),
            // Edits.
            Action::Undo => match self.editor.undo()? {
                Some(label) => self.info(format!("Undid {label}.")),
                None => self.info("Nothing to undo."),
            },
            Action::Redo => match self.editor.redo()? {
                Some(label) => self.info(format!("Redid {label}.")),
                None => self.info("Nothing to redo."),
            },
            Action::Copy => {
                self.copy(ctx);
            }
            Action::Cut => {
                if self.copy(ctx) {
                    ops::delete_selection(&mut self.editor)?;
                }
            }
            Action::Paste(text) => {
                let count = ops::paste(&mut self.editor, &text)?;
                self.info(format!("Pasted {count} subtree(s)."));
            }
            Action::Duplicate => ops::duplicate_selection(&mut self.editor)?,
            Action::Delete => ops::delete_selection(&mut self.editor)?,
            Action::Shift(delta) => ops::shift_selected(&mut self.editor, delta)?,
            Action::MoveNode(id, placement) => ops::move_node(&mut self.editor, id, placement)?,
            Action::Insert(entry, placement) => self.insert(entry, placement)?,
            Action::Wrap(kind) => self.wrap(kind)?,
            Action::Unwrap => ops::unwrap_selected(&mut self.editor)?,
            Action::ExtractSubTree => {
                let name = ops::unique_tree_name(&self.editor, "SubTree");
                ops::extract_selection_as_subtree(&mut self.editor, &name)?;
                self.info(format!("Extracted the selection into the tree `{name}`; double-click the SubTree node to open it."));
            }
            Action::EditNode { node, data, field } => {
                if let Err(error) = ops::set_node(&mut self.editor, node, *data, field) {
                    self.error(format!("Cannot change the {field}: {error}"));
                }
            }
            Action::SealHistory => self.editor.seal_history(),
            Action::AddTree => {
                let name = ops::unique_tree_name(&self.editor, "NewTree");
                self.editor.execute("add tree", Command::AddTree { name, tree: Tree::new(), make_main: false })?;
            }
            Action::SetMainTree => {
                let name = self.editor.current_tree_name().to_owned();
                self.editor.execute("set main tree", Command::SetMainTree { name: Some(name) })?;
            }
            // Selection and navigation.
            Action::SelectAll => {
                let ids: Vec<_> = self.editor.current_tree().depth_first_from_root();
                self.editor.set_selection(ids);
            }
            Action::ClearSelection => self.editor.clear_selection(),
            Action::Select(id) => self.editor.select(id),
            Action::ToggleSelect(id) => self.editor.toggle_selected(id),
            Action::SetSelection(ids) => self.editor.set_selection(ids),
            Action::Navigate(direction) => self.navigate(direction),
            Action::OpenTree(name) => self.open_tree(&name),
            Action::OpenSubTreeOf(id) => {
                if let Some(NodeKind::SubTree { tree, .. }) = self.editor.current_tree().get(id).map(|node| node.kind.clone()) {
                    self.open_tree(&tree);
                }
            }
            Action::Back => {
                if let Some(previous) = self.view.tree_history.pop() {
                    self.editor.set_current_tree(&previous);
                }
            }
            Action::Focus(tree, id) => self.focus(&tree, id),
            // The view.
            Action::ToggleCollapse(id) => {
                if !self.editor.current_tree().children(id).is_empty() {
                    let collapsed = self.editor.is_collapsed(id);
                    self.editor.set_collapsed(id, !collapsed);
                }
            }
            Action::ExpandAll => {
                for id in self.editor.collapsed_in_current() {
                    self.editor.set_collapsed(id, false);
                }
                // The user asked for everything: a tree just opened is no longer collapsed to fit.
                self.canvas.keep_expanded();
            }
            Action::FitView => self.canvas.request_fit(),
            Action::ZoomIn => self.canvas.zoom_by(1.25, None),
            Action::ZoomOut => self.canvas.zoom_by(0.8, None),
            Action::ToggleTheme => self.view.dark_mode = !self.view.dark_mode,
            Action::ShowTab(tab) => self.view.bottom_tab = tab,
            Action::FocusSearch => self.view.focus_search = true,
            Action::SearchFocused => self.view.focus_search = false,
            Action::ShowShortcuts => self.view.show_shortcuts = !self.view.show_shortcuts,
            // The store and the server.
            Action::OpenPublishDialog => self.open_publish_dialog(),
            Action::OpenStoreDialog => self.panels.store.open = Some(crate::app::OpenForm::default()),
            Action::OpenLearnDialog => self.learn.open = true,
            Action::StartLearning => {
                if self.learn.open && !self.learn.files.is_empty() && !self.learn.running() {
                    self.learn.start(self.limits, ctx);
                    if let Some(error) = self.learn.error.clone() {
                        self.error(format!("Learning did not start: {error}"));
                    }
                }
            }
            Action::SignIn => self.panels.store.sign_in = Some((String::new(), String::new())),
            Action::SignOut => {
                if let Some(remote) = self.remote.as_mut() {
                    remote.sign_out();
                    self.panels.store.remembered = None;
                    self.info("Signed out of the store; the token is forgotten.");
                }
            }
            Action::RunInRerun => self.run_in_rerun(),
            Action::StopServedRun => self.stop_served_run(),
            // The run.
            Action::Step => self.step(),
            Action::TogglePlay => {
                if self.run.playing {
                    self.run.playing = false;
                } else {
                    self.view.bottom_tab = BottomTab::Run;
                    self.run.play();
                    ctx.request_repaint();
                }
            }
            Action::AdvanceRun(dt_secs) => self.advance_run(dt_secs),
            Action::ResetRun => {
                self.run.invalidate();
                self.info("Run reset to the initial knowledge base.");
            }
            Action::SetTickRate(hz) => {
                if hz.is_finite() {
                    self.run.tick_rate_hz = hz.clamp(0.5, 60.0);
                }
            }
            Action::ShowTransition(count) => {
                if let Some(monitor) = &mut self.monitor {
                    monitor.cursor = count.filter(|&count| count < monitor.len());
                }
            }
            Action::OpenAttachDialog => self.guard_unsaved(Action::OpenAttachDialog, |app| {
                app.panels.attach.dialog = Some((super::attach::DEFAULT_ADDRESS.to_owned(), false));
            }),
            Action::Attach(address) => self.attach(&address),
            Action::Detach => self.detach(),
            Action::SetHook(hook) => self.monitor_command(|remote, id| remote.monitor_hook(id, &hook)),
            Action::RemoveHook(uid) => self.monitor_command(|remote, id| remote.monitor_remove_hook(id, uid)),
            Action::Unlock(unlock) => self.monitor_command(|remote, id| remote.monitor_unlock(id, &unlock)),
            Action::CloseMonitor => {
                self.detach();
                if self.monitor.take().is_some() {
                    self.info("Closed the monitored run; the tree stays open.");
                }
            }
            Action::ShowTick(index) => {
                self.run.playing = false;
                let count = self.run.history().len();
                self.run.cursor = index.filter(|&index| index + 1 < count);
            }
            Action::PickCell { name, seed } => {
                if let Err(error) = self.run.set_cell(&name, seed) {
                    self.error(format!("Cannot pick the cell: {error}"));
                }
            }
            Action::SetDispatched(trees) => {
                let value = (!trees.is_empty()).then(|| umbra_engine::dispatch::dispatch_value(trees.iter().map(String::as_str)));
                let key = umbra_engine::dispatch::DISPATCH_KEY.to_owned();
                self.editor.execute("choose the dispatched trees", Command::SetMetadata { key, value })?;
            }
            Action::PickKnowledgeBase(index) => {
                if let Some(kb) = examples::KNOWLEDGE_BASES.get(index) {
                    let current = self.run.scenario().script_name.clone();
                    let script = examples::SCRIPTS.iter().find(|script| script.file_name == current).unwrap_or(&examples::SCRIPTS[0]);
                    self.run.set_scenario(examples::scenario(kb, script));
                }
            }
            Action::CompleteHumanAction(id) => self.complete_human_action(id),
        }
        Ok(())
    }

    fn load_example(&mut self, index: usize) {
        if let Some(example) = examples::TREES.get(index) {
            self.guard_unsaved(Action::LoadExample(index), |app| app.open_text(example.file_name, example.text));
        }
    }

    fn load_generated(&mut self, nodes: usize) {
        if nodes > self.limits.max_nodes {
            self.error(format!("Cannot generate a tree of {nodes} nodes: the limit is {} (max_nodes)", self.limits.max_nodes));
            return;
        }
        self.guard_unsaved(Action::LoadGenerated(nodes), |app| {
            let document = examples::generated_document(nodes);
            let count = document.node_count();
            app.editor.replace_document(document, Some(format!("work_line_{count}.json")), TreeFormat::Json, true);
            app.sources.import_warnings.clear();
            app.after_document_replaced();
            app.info(format!("Generated a work-line tree of {count} nodes."));
        });
    }

    fn load_cell_tree(&mut self, name: &str) {
        match umbra_cells::find_cell(name).and_then(umbra_cells::CellEntry::reference_tree) {
            Ok(document) => self.guard_unsaved(Action::LoadCellTree(name.to_owned()), |app| {
                app.editor.replace_document(document, Some(format!("{name}.json")), TreeFormat::Json, false);
                app.sources.import_warnings.clear();
                app.after_document_replaced();
                app.info(format!("Opened the reference tree of the `{name}` cell."));
            }),
            Err(error) => self.error(format!("Cannot open the reference tree: {error}")),
        }
    }

    fn insert(&mut self, entry: PaletteDrag, placement: Option<Placement>) -> Result<(), CommandError> {
        let placement = match placement {
            Some(placement) => placement,
            None => ops::default_placement(&self.editor)?,
        };
        ops::insert_with_trees(&mut self.editor, entry.tree, entry.extra_trees, entry.library, placement, &format!("add {}", entry.title))
    }

    fn wrap(&mut self, kind: NodeKind) -> Result<(), CommandError> {
        let count = self.editor.selected_top_paths().len() as u32;
        let kind = match kind {
            NodeKind::Parallel { .. } => NodeKind::Parallel { success_threshold: count.max(1) },
            other => other,
        };
        ops::wrap_selection(&mut self.editor, kind)
    }

    fn step(&mut self) {
        self.run.playing = false;
        self.view.bottom_tab = BottomTab::Run;
        self.run.cursor = None;
        let inlined = self.document_with_store_trees();
        match self.run.step(inlined.as_ref().unwrap_or(self.editor.document())) {
            Ok(status) => {
                let tick = self.run.history().last().map_or(0, |record| record.tick);
                self.info(format!("Tick {tick}: the tree returned {status}."));
            }
            Err(error) => {
                self.error(format!("Cannot run: {error}"));
                self.view.bottom_tab = BottomTab::Diagnostics;
            }
        }
    }

    fn advance_run(&mut self, dt_secs: f32) {
        if !self.run.playing {
            return;
        }
        let inlined = self.document_with_store_trees();
        match self.run.advance(inlined.as_ref().unwrap_or(self.editor.document()), dt_secs) {
            Ok(statuses) => {
                if let Some(status) = statuses.last().filter(|status| status.is_finished()) {
                    self.info(format!("The tree returned {status} at tick {}.", self.run.history().last().map_or(0, |r| r.tick)));
                }
            }
            Err(error) => {
                self.run.playing = false;
                self.error(format!("Cannot run: {error}"));
                self.view.bottom_tab = BottomTab::Log;
            }
        }
    }

    fn complete_human_action(&mut self, id: NodeId) {
        if self.run.cell().is_some() {
            self.info("The cell simulates the human: keep ticking until the human's effects appear.");
            return;
        }
        let model = self.editor.current_tree().get(id).and_then(|node| node.model.clone());
        match model {
            Some(model) => {
                self.run.complete_human_action(&model);
                self.info("The human task is done: its effects are in the KB; tick to continue.");
            }
            None => self.error("This human action has no model, so its effects are unknown."),
        }
    }

    fn focus(&mut self, tree: &str, id: NodeId) {
        if !tree.is_empty() && tree != self.editor.current_tree_name() {
            self.open_tree(tree);
        }
        self.reveal(id);
        self.editor.select(id);
        self.canvas.request_center(id);
    }

    fn copy(&mut self, ctx: &egui::Context) -> bool {
        let tree = self.editor.current_tree();
        let ids: Vec<_> = self.editor.selected_top_paths().iter().filter_map(|path| path.resolve(tree)).collect();
        if ids.is_empty() {
            self.info("Select nodes to copy.");
            return false;
        }
        let text = clipboard::to_text(tree, &ids);
        ctx.copy_text(text);
        self.info(format!("Copied {} subtree(s) as Umbra JSON.", ids.len()));
        true
    }

    fn open_tree(&mut self, name: &str) {
        if !self.editor.document().trees.contains_key(name) {
            self.error(format!("The document has no tree named `{name}`."));
            return;
        }
        let current = self.editor.current_tree_name().to_owned();
        if self.editor.set_current_tree(name) {
            self.view.tree_history.push(current);
        }
    }

    /// Expands collapsed ancestors so `id` is visible.
    fn reveal(&mut self, id: NodeId) {
        let path = self.editor.current_tree().path_to(id);
        for ancestor in path.iter().take(path.len().saturating_sub(1)) {
            if self.editor.is_collapsed(*ancestor) {
                self.editor.set_collapsed(*ancestor, false);
            }
        }
    }

    fn navigate(&mut self, direction: Direction) {
        let tree = self.editor.current_tree();
        let Some(id) = self.editor.primary() else {
            if let Some(root) = tree.root() {
                self.editor.select(root);
            }
            return;
        };
        let target = match direction {
            Direction::Up => tree.parent(id),
            Direction::Down => (!self.editor.is_collapsed(id)).then(|| tree.children(id).first().copied()).flatten(),
            Direction::Left | Direction::Right => tree.parent(id).and_then(|parent| {
                let siblings = tree.children(parent);
                let index = tree.index_in_parent(id)?;
                let next = if direction == Direction::Left { index.checked_sub(1)? } else { index + 1 };
                siblings.get(next).copied()
            }),
        };
        if let Some(target) = target {
            self.editor.select(target);
            self.canvas.request_center(target);
        }
    }
}
