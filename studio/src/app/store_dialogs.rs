//! The store's dialogs — *Publish…*, *Open from store…*, *Sign in…* — and the served run's line
//! in the Run tab. They edit their forms and ask the [`crate::remote::Remote`]; the answers come
//! back through [`super::store_ui`].

use egui::{Context, RichText};
use umbra_cells::remote::RunState;
use umbra_store::ArtifactKind;
use umbra_store::api::SearchQuery;

use super::StudioApp;
use super::store_ui::Audience;
use crate::visuals;

impl StudioApp {
    /// The dialogs (drawn every frame while open).
    pub(super) fn store_dialogs_ui(&mut self, ctx: &Context) {
        self.publish_dialog_ui(ctx);
        self.open_dialog_ui(ctx);
        self.sign_in_dialog_ui(ctx);
    }

    fn publish_dialog_ui(&mut self, ctx: &Context) {
        let Some(mut form) = self.panels.store.publish.take() else { return };
        let org = self.remote.as_ref().and_then(|remote| remote.session()).map(|session| session.org.clone());
        let mut open = true;
        let mut publish = false;
        egui::Window::new("Publish to the World Wide Lab store").open(&mut open).collapsible(false).default_width(460.0).show(ctx, |ui| {
            let Some(org) = &org else {
                ui.label("Sign in first (🌐 Store › Sign in…).");
                return;
            };
            egui::Grid::new("publish_grid").num_columns(2).show(ui, |ui| {
                ui.label("Artifact");
                ui.horizontal(|ui| {
                    ui.label(format!("{org}/"));
                    let name = ui.add(egui::TextEdit::singleline(&mut form.name).desired_width(180.0).id_salt("publish_name"));
                    if !form.focused {
                        name.request_focus();
                        form.focused = true;
                    }
                    // Enter in the name field publishes.
                    publish |= name.lost_focus() && ui.input(|input| input.key_pressed(egui::Key::Enter));
                    ui.label("@");
                    ui.add(egui::TextEdit::singleline(&mut form.version).desired_width(70.0).id_salt("publish_version"));
                });
                ui.end_row();
                ui.label("Description");
                ui.text_edit_singleline(&mut form.description);
                ui.end_row();
                ui.label("Tags");
                ui.add(egui::TextEdit::singleline(&mut form.tags).hint_text("comma-separated"));
                ui.end_row();
                ui.label("Visible to");
                ui.horizontal(|ui| {
                    ui.radio_value(&mut form.audience, Audience::Private, "my organisation");
                    ui.radio_value(&mut form.audience, Audience::Partners, "partners");
                    ui.radio_value(&mut form.audience, Audience::Public, "everyone");
                });
                ui.end_row();
                if form.audience == Audience::Partners {
                    ui.label("Partner orgs");
                    ui.add(egui::TextEdit::singleline(&mut form.partners).hint_text("globex, initech"));
                    ui.end_row();
                }
                if form.audience != Audience::Private {
                    ui.label("Others get");
                    ui.horizontal(|ui| {
                        ui.radio_value(&mut form.interface_only, true, "the interface (models, not the tree)");
                        ui.radio_value(&mut form.interface_only, false, "everything");
                    });
                    ui.end_row();
                }
                ui.label("Purposes");
                ui.add(egui::TextEdit::singleline(&mut form.purposes).hint_text("any; or e.g. research, education"));
                ui.end_row();
            });
            if self.sources.domain.is_some() && self.editor.document().domain.is_some() {
                ui.weak(format!("The PDDL domain (and problem) go along as {org}/{}-domain (-problem), pinned by the tree.", form.name));
            }
            if let Some((detail, lines)) = &form.refused {
                ui.separator();
                ui.label(RichText::new(format!("⚠ {detail}")).color(visuals::ERROR_COLOR));
                for line in lines {
                    ui.label(RichText::new(line).small().color(visuals::ERROR_COLOR));
                }
            }
            ui.separator();
            let label = if form.sending { "Publishing…" } else { "Publish" };
            if ui.add_enabled(!form.sending, egui::Button::new(label)).clicked() {
                publish = true;
            }
        });
        if publish && let Some(org) = org {
            match self.publications(&org, &form).and_then(|items| Ok((items, Self::policy_of(&form)?))) {
                Ok((items, policy)) => {
                    form.sending = true;
                    form.refused = None;
                    if let Some(remote) = self.remote.as_mut() {
                        remote.publish(items, policy);
                    }
                }
                Err(error) => form.refused = Some((error, Vec::new())),
            }
        }
        if open {
            self.panels.store.publish = Some(form);
        }
    }

    fn open_dialog_ui(&mut self, ctx: &Context) {
        let Some(mut form) = self.panels.store.open.take() else { return };
        let mut open = true;
        let mut search = false;
        let mut pick: Option<(String, String)> = None;
        let mut pull = false;
        egui::Window::new("Open from the World Wide Lab store").open(&mut open).collapsible(false).default_width(560.0).show(ctx, |ui| {
            egui::Grid::new("open_grid").num_columns(2).show(ui, |ui| {
                ui.label("Words");
                search |= ui.add(egui::TextEdit::singleline(&mut form.text).id_salt("store_words")).lost_focus();
                ui.end_row();
                ui.label("Achieves");
                ui.add(egui::TextEdit::singleline(&mut form.achieves).hint_text("(fastened ?s)"));
                ui.end_row();
                ui.label("Uses node kind");
                ui.add(egui::TextEdit::singleline(&mut form.node_kind).hint_text("human_action"));
                ui.end_row();
                ui.label("Depends on");
                ui.add(egui::TextEdit::singleline(&mut form.uses).hint_text("org/name"));
                ui.end_row();
            });
            search |= ui.button("🔍 Search").clicked();
            if let Some(error) = &form.error {
                ui.label(RichText::new(error).color(visuals::ERROR_COLOR));
            }
            if let Some(results) = &form.results {
                ui.label(format!("{} found", results.total));
                egui::ScrollArea::vertical().max_height(180.0).id_salt("store_results").show(ui, |ui| {
                    for hit in &results.hits {
                        let text = format!("{}@{} · {} · {}", hit.artifact, hit.version, hit.kind, hit.description);
                        if ui.selectable_label(false, text).clicked() {
                            pick = Some((hit.artifact.clone(), hit.version.clone()));
                        }
                    }
                });
            }
            if let Some(manifest) = &form.manifest {
                ui.separator();
                ui.label(RichText::new(format!("{}@{} ({})", manifest.artifact, manifest.version, manifest.kind)).strong());
                if let Some(versions) = &form.versions {
                    ui.horizontal_wrapped(|ui| {
                        ui.label("Versions:");
                        for version in &versions.versions {
                            let label = if version.yanked { format!("{} (yanked)", version.version) } else { version.version.clone() };
                            if ui.selectable_label(version.version == manifest.version, label).clicked() {
                                pick = Some((manifest.artifact.clone(), version.version.clone()));
                            }
                        }
                    });
                }
                if !manifest.description.is_empty() {
                    ui.label(&manifest.description);
                }
                for model in manifest.interface.models.iter().take(8) {
                    ui.label(RichText::new(format!("model {}", model.name)).small().monospace());
                }
                for dependency in &manifest.dependencies {
                    ui.label(
                        RichText::new(format!("needs {}@{} ({:?})", dependency.artifact, dependency.version, dependency.role)).small(),
                    );
                }
                let provenance = &manifest.provenance;
                ui.label(RichText::new(format!("published by {}", provenance.publisher)).small());
                for source in provenance.derived_from.iter().chain(&provenance.learned_from) {
                    ui.label(RichText::new(format!("from {source}")).small());
                }
                ui.horizontal(|ui| {
                    ui.label("Purpose");
                    ui.add(egui::TextEdit::singleline(&mut form.purpose).desired_width(120.0).hint_text("research"));
                    pull |= ui
                        .add_enabled(matches!(manifest.kind, ArtifactKind::Tree | ArtifactKind::Subtree), egui::Button::new("📂 Open"))
                        .clicked();
                });
            }
        });
        if let Some(remote) = self.remote.as_mut() {
            if search {
                let text = |value: &str| Some(value.trim().to_owned()).filter(|value| !value.is_empty());
                remote.search(&SearchQuery {
                    q: text(&form.text),
                    achieves: text(&form.achieves),
                    node_kind: text(&form.node_kind),
                    uses: text(&form.uses),
                    per_page: Some(50),
                    ..SearchQuery::default()
                });
            }
            if let Some((artifact, version)) = &pick {
                remote.manifest(artifact, version);
                remote.versions(artifact);
            }
        }
        if pull && let Some(manifest) = form.manifest.clone() {
            let purpose = Some(form.purpose.trim().to_owned()).filter(|purpose| !purpose.is_empty());
            self.pull_with_dependencies(&manifest, purpose.as_deref());
        }
        if open {
            self.panels.store.open = Some(form);
        }
    }

    fn sign_in_dialog_ui(&mut self, ctx: &Context) {
        let Some((mut org, mut token)) = self.panels.store.sign_in.take() else { return };
        let mut open = true;
        let mut sign_in = false;
        egui::Window::new("Sign in to the store").open(&mut open).collapsible(false).show(ctx, |ui| {
            ui.horizontal(|ui| {
                ui.label("Organisation");
                ui.text_edit_singleline(&mut org);
            });
            ui.horizontal(|ui| {
                ui.label("Token");
                ui.add(egui::TextEdit::singleline(&mut token).password(true).hint_text("umbra_…"));
            });
            sign_in = ui.button("Sign in").clicked();
        });
        if sign_in && let Some(remote) = self.remote.as_mut() {
            remote.sign_in(org.trim(), token.trim());
            self.info(format!("Signed in as {}.", org.trim()));
            return;
        }
        if open {
            self.panels.store.sign_in = Some((org, token));
        }
    }
}

/// The server's run, in the Run tab: state, ticks, the viewer, stop and download.
pub(super) fn served_run_ui(ui: &mut egui::Ui, app: &StudioApp, actions: &mut Vec<crate::actions::Action>) {
    use crate::actions::Action;
    let served = app.remote.as_ref().and_then(|remote| remote.session()).is_some_and(|session| !session.cells.is_empty());
    if !served {
        return;
    }
    ui.horizontal_wrapped(|ui| {
        let can_run = app.run.cell().is_some();
        if ui
            .add_enabled(can_run, egui::Button::new("🎥 Run in rerun"))
            .on_hover_text("Runs the tree in the picked cell on the server and opens rerun's web viewer in a new tab")
            .on_disabled_hover_text("Pick a simulated cell first")
            .clicked()
        {
            actions.push(Action::RunInRerun);
        }
        let store = &app.panels.store;
        if let Some(run) = &store.run {
            ui.label(format!("{} · {:?} · tick {}/{}", run.id, run.state, run.ticks, run.max_ticks));
            if ui.link("viewer").clicked() {
                ui.ctx().open_url(egui::OpenUrl::new_tab(run.viewer_url.clone()));
            }
            if run.state == RunState::Running {
                if ui.button("⏹ Stop").clicked() {
                    actions.push(Action::StopServedRun);
                }
            } else if ui.link("download .rrd").clicked() {
                ui.ctx().open_url(egui::OpenUrl::new_tab(run.recording_url.clone()));
            }
            if let Some(message) = &run.message {
                ui.weak(message);
            }
        }
        if let Some((detail, problems)) = &store.run_refused {
            ui.label(RichText::new(format!("⚠ {detail}")).color(visuals::ERROR_COLOR));
            for problem in problems.iter().take(5) {
                ui.label(RichText::new(problem).small().color(visuals::ERROR_COLOR));
            }
        }
    });
}
