//! Autosave and recovery: the document, what it was called, whether it had unsaved changes, the
//! view settings and what the Run tab ticks against, stored every few seconds (in the browser's local storage on the web, in a
//! file of the user's data directory natively — both through eframe's storage) and restored on
//! the next start, so nothing is lost to a crash or a reload.

use serde::{Deserialize, Serialize};
use umbra_engine::TreeDocument;
use umbra_engine::format::json::{from_json, to_json};

use crate::run::Scenario;
use umbra_engine::format::TreeFormat;

/// The storage key of the autosave.
pub const AUTOSAVE_KEY: &str = "umbra_studio_autosave";

/// The storage key of the store sign-in (`org` and token on two lines; empty when signed out),
/// for a store that hands out no session: local storage on the web, the app's file natively.
pub const STORE_SIGN_IN_KEY: &str = "umbra_store_sign_in";

/// The current autosave format version.
pub const AUTOSAVE_VERSION: u32 = 1;

/// What an autosave holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Autosave {
    /// [`AUTOSAVE_VERSION`].
    pub version: u32,
    /// The document as canonical Umbra JSON.
    pub document: String,
    /// The file it came from.
    pub file_name: Option<String>,
    /// That file's format.
    pub file_format: TreeFormat,
    /// `true` if it had changes that were not saved to the file.
    pub dirty: bool,
    /// The tree that was on the canvas.
    pub current_tree: String,
    /// Dark theme?
    pub dark_mode: bool,
    /// The loaded PDDL domain (file name and text), so the web build keeps it across reloads.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub domain: Option<(String, String)>,
    /// The loaded PDDL problem (file name and text).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub problem: Option<(String, String)>,
    /// What the Run tab ticked against (absent in autosaves of earlier studios; ignored if
    /// unreadable, so a damaged setting never costs the document).
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "unless_unreadable")]
    pub run: Option<RunSettings>,
    /// The BehaviorTree.CPP XML the document was read from, so that the restored document is
    /// written back as that file was (absent for other documents and in earlier autosaves).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub xml_source: Option<String>,
}

/// The Run tab's settings: the scripted scenario, the simulated cell picked instead of it (with
/// its seed), and the tick rate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunSettings {
    /// The knowledge base and leaf script.
    pub scenario: Scenario,
    /// The simulated cell and its seed, if one was picked.
    pub cell: Option<(String, u64)>,
    /// Ticks per second when running.
    pub tick_rate_hz: f32,
}

/// `Some` value if it reads as a `T`, else `None` (for optional settings beside the document).
fn unless_unreadable<'de, D: serde::Deserializer<'de>, T: serde::de::DeserializeOwned>(deserializer: D) -> Result<Option<T>, D::Error> {
    let value = serde_json::Value::deserialize(deserializer)?;
    Ok(serde_json::from_value(value).ok())
}

/// Why an autosave could not be restored.
#[derive(Debug, thiserror::Error)]
pub enum RestoreError {
    /// The autosave is not valid JSON of the expected shape.
    #[error("the autosave is unreadable: {0}")]
    Format(#[from] serde_json::Error),
    /// Written by a newer studio.
    #[error("the autosave was written by a newer Umbra Studio (format {0})")]
    NewerVersion(u32),
    /// The saved document does not parse.
    #[error("the autosaved document is damaged: {0}")]
    Document(#[from] umbra_engine::format::json::JsonError),
}

impl Autosave {
    /// An autosave of `document`.
    pub fn new(
        document: &TreeDocument,
        file_name: Option<String>,
        file_format: TreeFormat,
        dirty: bool,
        current_tree: String,
        dark_mode: bool,
    ) -> Self {
        Self {
            version: AUTOSAVE_VERSION,
            document: to_json(document),
            file_name,
            file_format,
            dirty,
            current_tree,
            dark_mode,
            domain: None,
            problem: None,
            run: None,
            xml_source: None,
        }
    }

    /// The stored text.
    pub fn to_text(&self) -> String {
        serde_json::to_string(self).unwrap_or_default()
    }

    /// Reads a stored text and its document.
    pub fn from_text(text: &str) -> Result<(Self, TreeDocument), RestoreError> {
        let autosave: Self = serde_json::from_str(text)?;
        if autosave.version > AUTOSAVE_VERSION {
            return Err(RestoreError::NewerVersion(autosave.version));
        }
        let document = from_json(&autosave.document)?;
        Ok((autosave, document))
    }
}
