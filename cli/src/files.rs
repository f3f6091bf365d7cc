//! Reading and writing tree documents and knowledge bases by file extension.

use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{Context as _, Result, bail};
use umbra_engine::analysis::{NodeLocations, NodeRef};
use umbra_engine::format::btcpp::{ImportOptions, ImportWarning, IncludeLoader, export_xml, import_xml};
use umbra_engine::format::json::{from_json, to_json};
use umbra_engine::kb::KnowledgeBaseFile;
use umbra_engine::{KnowledgeBase, TreeDocument};

/// The formats a tree document can be stored in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TreeFormat {
    /// Umbra's canonical JSON.
    Json,
    /// BehaviorTree.CPP v4 XML.
    Xml,
}

impl TreeFormat {
    /// The format of `path`, by extension.
    pub fn of(path: &Path) -> Result<Self> {
        match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
            Some("json") => Ok(Self::Json),
            Some("xml") => Ok(Self::Xml),
            _ => bail!("{}: unknown tree format; expected a `.json` (Umbra) or `.xml` (BehaviorTree.CPP) file", path.display()),
        }
    }
}

/// Reads included BT.CPP files relative to the including file.
struct FileIncludes {
    max_bytes: usize,
}

impl IncludeLoader for FileIncludes {
    fn load(&mut self, path: &str, from: Option<&str>) -> Result<(String, String), String> {
        let base = from.map(Path::new).and_then(Path::parent).unwrap_or_else(|| Path::new("."));
        let resolved: PathBuf = base.join(path);
        let text = read_limited(&resolved, self.max_bytes).map_err(|error| format!("{error:#}"))?;
        Ok((resolved.display().to_string(), text))
    }
}

fn read_limited(path: &Path, max_bytes: usize) -> Result<String> {
    let size = fs::metadata(path).with_context(|| format!("cannot read {}", path.display()))?.len();
    if size > max_bytes as u64 {
        bail!("{}: {size} bytes is more than the limit of {max_bytes} bytes", path.display());
    }
    let bytes = fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    String::from_utf8(bytes)
        .map_err(|error| anyhow::anyhow!("{}: not UTF-8 text (byte {})", path.display(), error.utf8_error().valid_up_to()))
}

/// A loaded document and the warnings its import produced.
pub struct Loaded {
    /// The document.
    pub document: TreeDocument,
    /// Import warnings (BT.CPP leniencies), with file:line:col.
    pub warnings: Vec<ImportWarning>,
    /// Where each node was written (XML imports; JSON positions are scanned on demand).
    pub locations: NodeLocations,
}

/// Reads a tree document; the format follows the extension.
pub fn load_tree(path: &Path) -> Result<Loaded> {
    let options = ImportOptions::default();
    let text = read_limited(path, options.max_bytes)?;
    let name = path.display().to_string();
    match TreeFormat::of(path)? {
        TreeFormat::Json => {
            let document = from_json(&text).with_context(|| format!("{name}: not a valid Umbra tree document"))?;
            Ok(Loaded { document, warnings: Vec::new(), locations: NodeLocations::new() })
        }
        TreeFormat::Xml => {
            let mut loader = FileIncludes { max_bytes: options.max_bytes };
            let imported = import_xml(&text, Some(&name), &mut loader, &options)?;
            let locations = imported.locations.into_iter().map(|((tree, node), location)| (NodeRef { tree, node }, location)).collect();
            Ok(Loaded { document: imported.document, warnings: imported.warnings, locations })
        }
    }
}

/// Writes a tree document atomically (temporary file, then rename); the format follows the
/// extension.
pub fn save_tree(document: &TreeDocument, path: &Path) -> Result<()> {
    let text = match TreeFormat::of(path)? {
        TreeFormat::Json => to_json(document),
        TreeFormat::Xml => export_xml(document),
    };
    write_atomically(path, &text)
}

/// Writes `text` to `path` via a temporary file in the same directory, so a crash never leaves
/// a half-written file.
pub fn write_atomically(path: &Path, text: &str) -> Result<()> {
    let file_name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let temporary = path.with_file_name(format!(".{file_name}.umbra-tmp"));
    fs::write(&temporary, text).with_context(|| format!("cannot write {}", temporary.display()))?;
    fs::rename(&temporary, path).with_context(|| format!("cannot move {} to {}", temporary.display(), path.display()))
}

/// Reads a knowledge-base JSON file.
pub fn load_kb(path: &Path) -> Result<KnowledgeBase> {
    let text = read_limited(path, ImportOptions::default().max_bytes)?;
    let file: KnowledgeBaseFile =
        serde_json::from_str(&text).with_context(|| format!("{}: not a valid knowledge-base file", path.display()))?;
    KnowledgeBase::from_file(&file).with_context(|| format!("{}: invalid knowledge base", path.display()))
}

/// Reads a text file (size-limited).
pub fn read_text(path: &Path) -> Result<String> {
    read_limited(path, ImportOptions::default().max_bytes)
}
