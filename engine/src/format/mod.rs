//! Tree file formats: Umbra's canonical JSON ([`json`]) and BehaviorTree.CPP v4 XML ([`btcpp`]).
//!
//! [`read_document`] and [`write_document`] are the one way the front ends (the `umbra`
//! command, the studio, the store) read and write tree files: they pick the format's reader or
//! writer and apply the same [`Limits`] in both directions, so a file Umbra writes is a file
//! Umbra reads.

pub mod btcpp;
pub mod btlog;
pub mod json;
pub mod monitored;

use std::collections::BTreeMap;
use std::fmt;

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::limits::{LimitExceeded, Limits};
use crate::span::SourceLocation;
use crate::tree::{NodeId, TreeDocument};
use btcpp::{ImportWarning, IncludeLoader, XmlError};
use json::JsonError;

/// The formats a tree document is stored in.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum TreeFormat {
    /// Umbra's canonical JSON ([`json`]).
    #[default]
    Json,
    /// BehaviorTree.CPP v4 XML ([`btcpp`]).
    BtCppXml,
}

impl TreeFormat {
    /// The format a file name's extension names (`.json`, `.xml`, any case).
    pub fn from_extension(name: &str) -> Option<Self> {
        let (_, extension) = name.rsplit_once('.')?;
        match extension.to_ascii_lowercase().as_str() {
            "json" => Some(Self::Json),
            "xml" => Some(Self::BtCppXml),
            _ => None,
        }
    }

    /// The format of a text by its first character (`<` is XML), for files without a telling
    /// name (browser uploads, pasted text).
    pub fn sniff(text: &str) -> Self {
        if text.trim_start().starts_with('<') { Self::BtCppXml } else { Self::Json }
    }

    /// The usual extension, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            Self::Json => "json",
            Self::BtCppXml => "xml",
        }
    }

    /// A name for messages: `Umbra JSON`, `BehaviorTree.CPP XML`.
    pub fn title(self) -> &'static str {
        match self {
            Self::Json => "Umbra JSON",
            Self::BtCppXml => "BehaviorTree.CPP XML",
        }
    }
}

impl fmt::Display for TreeFormat {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.title())
    }
}

/// A document read from a file, with what the reader noticed.
#[derive(Clone, Debug, PartialEq)]
pub struct ReadDocument {
    /// The document (included BT.CPP trees inserted with their `origin` set).
    pub document: TreeDocument,
    /// BT.CPP import warnings, in file order (none for JSON).
    pub warnings: Vec<ImportWarning>,
    /// Where each node was written, for diagnostics that point into the file.
    pub locations: BTreeMap<(String, NodeId), SourceLocation>,
}

/// Why a tree file could not be read.
#[derive(Debug, Error)]
pub enum ReadError {
    /// The JSON reader's error, prefixed with the file.
    #[error("{}{source}", prefix(.file.as_deref()))]
    Json {
        /// The file, when known.
        file: Option<String>,
        /// What is wrong.
        #[source]
        source: JsonError,
    },
    /// The BT.CPP importer's error (it names the file itself).
    #[error(transparent)]
    Xml(#[from] XmlError),
}

fn prefix(file: Option<&str>) -> String {
    file.map(|file| format!("{file}: ")).unwrap_or_default()
}

/// Reads a tree document in `format`. `file` names it in messages and locations (and is the
/// `from` of its BT.CPP includes, read through `loader`).
pub fn read_document(
    text: &str,
    file: Option<&str>,
    format: TreeFormat,
    loader: &mut dyn IncludeLoader,
    limits: &Limits,
) -> Result<ReadDocument, ReadError> {
    match format {
        TreeFormat::Json => {
            let document =
                json::from_json_with_limits(text, limits).map_err(|source| ReadError::Json { file: file.map(str::to_owned), source })?;
            let locations = json::node_locations(text)
                .into_iter()
                .map(|(key, at)| (key, SourceLocation { file: file.map(str::to_owned), at }))
                .collect();
            Ok(ReadDocument { document, warnings: Vec::new(), locations })
        }
        TreeFormat::BtCppXml => {
            let imported = btcpp::import_xml(text, file, loader, limits)?;
            Ok(ReadDocument { document: imported.document, warnings: imported.warnings, locations: imported.locations })
        }
    }
}

/// Writes `document` in `format`, refusing what [`read_document`] would refuse with the same
/// `limits` (too many nodes, too deep, too many SubTree instances, too many bytes).
pub fn write_document(document: &TreeDocument, format: TreeFormat, limits: &Limits) -> Result<String, LimitExceeded> {
    match format {
        TreeFormat::Json => {
            limits.check_document(document, &[])?;
            let text = json::to_json(document);
            limits.check_output(|| "the Umbra JSON".to_owned(), &text)?;
            Ok(text)
        }
        TreeFormat::BtCppXml => btcpp::export_xml(document, limits),
    }
}
