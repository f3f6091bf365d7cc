//! [`StudioApp::perform`]: carrying out [`Action`]s.

use umbra_engine::{NodeKind, Tree, TreeDocument};

use super::{BottomTab, StudioApp};
use crate::actions::{Action, Direction};
use umbra_engine::format::TreeFormat;

use crate::editor::{Command, CommandError, clipboard, ops};
use crate::examples;

impl StudioApp {
    /// Carries out an action; problems go to the log.
    pub fn perform(&mut self, action: Action, ctx: &egui::Context) {
        if let Err(error) = self.try_perform(action, ctx) {
            self.error(error.to_string());
        }
    }

    fn try_perform(&mut self, action: Action, ctx: &egui::Context) -> Result<(), CommandError> {
        match action {
            Action::New
            | Action::Open
            | Action::Save
            | Action::SaveAs
            | Action::ExportXml
            | Action::LoadExample(_)
            | Action::LoadGenerated(_)
            | Action::LoadCellTree(_) => {
                self.perform_file(&action, ctx);
                Ok(())
            }
            Action::Step | Action::TogglePlay | Action::ResetRun | Action::CompleteHumanAction(_) => {
                self.perform_run(&action, ctx);
                Ok(())
            }
            Action::Select(_)
            | Action::ToggleSelect(_)
            | Action::SetSelection(_)
            | Action::SelectAll
            | Action::ClearSelection
            | Action::Navigate(_)
            | Action::OpenTree(_)
            | Action::OpenSubTreeOf(_)
            | Action::Back
            | Action::ToggleCollapse(_)
            | Action::ExpandAll
            | Action::FitView
            | Action::ZoomIn
            | Action::ZoomOut
            | Action::Focus(..)
            | Action::ToggleTheme
            | Action::FocusSearch
            | Action::ShowShortcuts => {
                self.perform_view(action);
                Ok(())
            }
            _ => self.perform_edit(action, ctx),
        }
    }

    fn perform_file(&mut self, action: &Action, ctx: &egui::Context) {
        match *action {
            Action::New => self.guard_unsaved(Action::New, |app| {
                app.editor.replace_document(TreeDocument::single("MainTree", Tree::new()), None, TreeFormat::Json, false);
                app.import_warnings.clear();
                app.after_document_replaced();
                app.info("New document.");
            }),
            Action::Open => self.guard_unsaved(Action::Open, |app| app.open_file_dialog(ctx)),
            Action::Save => self.save(false),
            Action::SaveAs => self.save(true),
            Action::ExportXml => self.export_xml(),
            Action::LoadExample(index) => {
                if let Some(example) = examples::TREES.get(index) {
                    self.guard_unsaved(Action::LoadExample(index), |app| app.open_text(example.file_name, example.text));
                }
            }
            Action::LoadCellTree(ref name) => {
                let reference = umbra_cells::find_cell(name).and_then(umbra_cells::CellEntry::reference_tree);
                match reference {
                    Ok(document) => self.guard_unsaved(action.clone(), |app| {
                        app.editor.replace_document(document, Some(format!("{name}.json")), TreeFormat::Json, false);
                        app.import_warnings.clear();
                        app.after_document_replaced();
                        app.info(format!("Opened the reference tree of the `{name}` cell."));
                    }),
                    Err(error) => self.error(format!("Cannot open the reference tree: {error}")),
                }
            }
            Action::LoadGenerated(nodes) => self.guard_unsaved(Action::LoadGenerated(nodes), |app| {
                let document = examples::generated_document(nodes);
                let count = document.node_count();
                app.editor.replace_document(document, Some(format!("work_line_{count}.json")), TreeFormat::Json, true);
                app.import_warnings.clear();
                app.after_document_replaced();
                app.info(format!("Generated a work-line tree of {count} nodes."));
            }),
            _ => {}
        }
    }

    fn perform_run(&mut self, action: &Action, ctx: &egui::Context) {
        match *action {
            Action::Step => {
                self.run.playing = false;
                self.bottom_tab = BottomTab::Run;
                self.run.cursor = None;
                match self.run.step(self.editor.document()) {
                    Ok(status) => {
                        let tick = self.run.history().last().map_or(0, |record| record.tick);
                        self.info(format!("Tick {tick}: the tree returned {status}."));
                    }
                    Err(error) => {
                        self.error(format!("Cannot run: {error}"));
                        self.bottom_tab = BottomTab::Diagnostics;
                    }
                }
            }
            Action::TogglePlay => {
                if self.run.playing {
                    self.run.playing = false;
                } else {
                    self.bottom_tab = BottomTab::Run;
                    self.run.play();
                    ctx.request_repaint();
                }
            }
            Action::ResetRun => {
                self.run.invalidate();
                self.info("Run reset to the initial knowledge base.");
            }
            Action::CompleteHumanAction(_) if self.run.cell().is_some() => {
                self.info("The cell simulates the human: keep ticking until the human's effects appear.");
            }
            Action::CompleteHumanAction(id) => {
                let model = self.editor.current_tree().get(id).and_then(|node| node.model.clone());
                match model {
                    Some(model) => {
                        self.run.complete_human_action(&model);
                        self.info("The human task is done: its effects are in the KB; tick to continue.");
                    }
                    None => self.error("This human action has no model, so its effects are unknown."),
                }
            }
            _ => {}
        }
    }

    fn perform_view(&mut self, action: Action) {
        match action {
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
                if let Some(previous) = self.tree_history.pop() {
                    self.editor.set_current_tree(&previous);
                }
            }
            Action::ToggleCollapse(id) => {
                let tree = self.editor.current_tree();
                if !tree.children(id).is_empty() {
                    let collapsed = self.editor.is_collapsed(id);
                    self.editor.set_collapsed(id, !collapsed);
                }
            }
            Action::ExpandAll => {
                for id in self.editor.collapsed_in_current() {
                    self.editor.set_collapsed(id, false);
                }
            }
            Action::FitView => self.canvas.request_fit(),
            Action::ZoomIn => self.canvas.zoom_by(1.25, None),
            Action::ZoomOut => self.canvas.zoom_by(0.8, None),
            Action::Focus(tree, id) => {
                if !tree.is_empty() && tree != self.editor.current_tree_name() {
                    self.open_tree(&tree);
                }
                self.reveal(id);
                self.editor.select(id);
                self.canvas.request_center(id);
            }
            Action::ToggleTheme => self.dark_mode = !self.dark_mode,
            Action::FocusSearch => self.focus_search = true,
            Action::ShowShortcuts => self.show_shortcuts = !self.show_shortcuts,

            _ => {}
        }
    }

    fn perform_edit(&mut self, action: Action, ctx: &egui::Context) -> Result<(), CommandError> {
        match action {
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
            Action::Cut if self.copy(ctx) => ops::delete_selection(&mut self.editor)?,
            Action::Paste(text) => {
                let count = ops::paste(&mut self.editor, &text)?;
                self.info(format!("Pasted {count} subtree(s)."));
            }
            Action::Duplicate => ops::duplicate_selection(&mut self.editor)?,
            Action::Delete => ops::delete_selection(&mut self.editor)?,
            Action::Shift(delta) => ops::shift_selected(&mut self.editor, delta)?,
            Action::MoveNode(id, placement) => ops::move_node(&mut self.editor, id, placement)?,
            Action::Insert(entry, placement) => {
                let placement = match placement {
                    Some(placement) => placement,
                    None => ops::default_placement(&self.editor)?,
                };
                ops::insert_with_trees(&mut self.editor, entry.tree, entry.extra_trees, placement, &format!("add {}", entry.title))?;
            }
            Action::Wrap(kind) => {
                let count = self.editor.selected_top_paths().len() as u32;
                let kind = match kind {
                    NodeKind::Parallel { .. } => NodeKind::Parallel { success_threshold: count.max(1) },
                    other => other,
                };
                ops::wrap_selection(&mut self.editor, kind)?;
            }
            Action::Unwrap => ops::unwrap_selected(&mut self.editor)?,
            Action::ExtractSubTree => {
                let name = ops::unique_tree_name(&self.editor, "SubTree");
                ops::extract_selection_as_subtree(&mut self.editor, &name)?;
                self.info(format!("Extracted the selection into the tree `{name}`; double-click the SubTree node to open it."));
            }
            Action::AddTree => {
                let name = ops::unique_tree_name(&self.editor, "NewTree");
                self.editor.execute("add tree", Command::AddTree { name, tree: Tree::new(), make_main: false })?;
            }
            Action::SetMainTree => {
                let name = self.editor.current_tree_name().to_owned();
                self.editor.execute("set main tree", Command::SetMainTree { name: Some(name) })?;
            }
            _ => {}
        }
        Ok(())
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
            self.tree_history.push(current);
        }
    }

    /// Expands collapsed ancestors so `id` is visible.
    fn reveal(&mut self, id: umbra_engine::NodeId) {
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
