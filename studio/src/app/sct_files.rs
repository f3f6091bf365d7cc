//! Shared Control Templates in the studio (thesis §6.4.5): an opened `umbra-sct` file becomes a
//! PHAST tree (Alg 12) that keeps the SCT in its metadata, so the diagnostics warn as soon as an
//! edit makes the tree stop implementing it; and the current PHAST tree's SCT (Alg 11) is saved
//! as a file.

use umbra_engine::format::TreeFormat;
use umbra_engine::phast::scan::ScanLibrary;
use umbra_engine::phast::sct::{SCT_FORMAT, Sct};
use umbra_engine::phast::translate::{sct_to_tree, tree_to_sct};
use umbra_engine::phast::{PHAST_METADATA_KEY, SCT_METADATA_KEY};

use super::{BottomTab, StudioApp};

/// `true` if `text` is an SCT file (its `format`), so opening it translates it.
pub(super) fn is_sct(text: &str) -> bool {
    text.contains(SCT_FORMAT)
        && serde_json::from_str::<serde_json::Value>(text)
            .is_ok_and(|value| value.get("format").and_then(serde_json::Value::as_str) == Some(SCT_FORMAT))
}

impl StudioApp {
    /// Opens the SCT file `name` as a new PHAST tree (Alg 12) keeping the SCT in `umbra:sct`.
    pub(super) fn open_sct(&mut self, name: &str, text: &str) {
        let sct = Sct::from_json(text, &self.limits).and_then(|sct| sct.check_functions(&ScanLibrary::new()).map(|()| sct));
        let sct = match sct {
            Ok(sct) => sct,
            Err(error) => {
                self.error(format!("Could not open {name}: {error}"));
                self.view.bottom_tab = BottomTab::Log;
                return;
            }
        };
        let mut document = sct_to_tree(&sct);
        let tree_name = document.main_tree_name().unwrap_or_default().to_owned();
        if let Some(tree) = document.trees.get_mut(&tree_name) {
            tree.metadata.insert(SCT_METADATA_KEY.to_owned(), sct.to_json());
        }
        let summary = format!(
            "Opened the SCT {name} as the PHAST tree `{tree_name}` (Alg 12): {} phases, {} edges. The diagnostics warn if an edit makes the tree stop implementing it.",
            sct.phases.len(),
            sct.edges.len()
        );
        let stem = name.rsplit(['/', '\\']).next().unwrap_or(name).trim_end_matches(".json").trim_end_matches(".sct");
        self.guard_unsaved(crate::actions::Action::Open, |app| {
            app.editor.replace_document(document, Some(format!("{stem}_tree.json")), TreeFormat::Json, true);
            app.sources.import_warnings.clear();
            app.after_document_replaced();
            app.info(summary);
        });
    }

    /// The current tree's SCT as file text (Alg 11), or why there is none.
    fn current_sct_text(&self) -> Result<(String, String), String> {
        let name = self.editor.current_tree_name().to_owned();
        let tree = self.editor.current_tree();
        if !umbra_engine::phast::is_phast(tree) {
            return Err(format!("tree `{name}` is not marked as a PHAST tree (`{PHAST_METADATA_KEY}`)"));
        }
        let sct = tree_to_sct(self.editor.document(), &name).map_err(|error| error.to_string())?;
        Ok((format!("{name}.sct.json"), sct.to_json()))
    }

    /// Saves the current PHAST tree's SCT: asks where (native) or downloads it (web).
    pub(super) fn export_sct(&mut self) {
        match self.current_sct_text() {
            Ok((file_name, _)) if !cfg!(target_arch = "wasm32") => self.ask_sct_path(file_name),
            Ok((file_name, text)) => self.write_sct(&file_name, &text),
            Err(error) => self.error(format!("Cannot save the tree's SCT: {error}")),
        }
    }

    /// Writes the current PHAST tree's SCT to `path` (native) or downloads it (web).
    pub(super) fn save_sct_to(&mut self, path: &str) {
        match self.current_sct_text() {
            Ok((_, text)) => self.write_sct(path, &text),
            Err(error) => self.error(format!("Cannot save the tree's SCT: {error}")),
        }
    }

    fn write_sct(&mut self, path: &str, text: &str) {
        #[cfg(not(target_arch = "wasm32"))]
        let result = umbra_files::write_atomically(std::path::Path::new(path), text.as_bytes()).map_err(|error| error.to_string());
        #[cfg(target_arch = "wasm32")]
        let result = super::files::download(path, text);
        match result {
            Ok(()) => self.info(format!("Saved the tree's SCT (Alg 11) as {path}.")),
            Err(error) => {
                self.error(format!("Could not save {path}: {error}"));
                self.view.bottom_tab = BottomTab::Log;
            }
        }
    }
}
