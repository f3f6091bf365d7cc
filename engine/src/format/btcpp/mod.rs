//! BehaviorTree.CPP v4 XML: import into a [`TreeDocument`] and export from one.
//!
//! [`import_xml`] reads a `<root BTCPP_format="4">` file (and the files it `<include>`s,
//! through a caller-supplied [`IncludeLoader`]; this crate never touches the file system) into
//! Umbra's model; [`export_xml`] writes a document back.
//!
//! **Round trips keep the file's form.** An imported document carries how its file was written
//! ([`XmlForm`], in [`TreeDocument::xml_form`]): exporting it unmodified reproduces the file byte
//! for byte — node spelling, attribute order and quoting, entities, comments, a missing or v3
//! format version, `-1` thresholds, Groot2's attributes, the `<TreeNodesModel>` as it was — and
//! an edit changes only the lines it touches (see the `form` module). Converting a BT.CPP 3
//! file to 4 is the explicit [`upgrade`] (`umbra tree upgrade`). A document without a form
//! (built in Umbra, read from JSON, or upgraded) is written in Umbra's layout: both
//! directions are lossless for what the model holds — `import → export → import` gives an
//! equal document, a second export is byte-identical to the first, and an Umbra-built document
//! survives `export → import` (node ids are assigned in depth-first order on import, so a tree
//! whose ids are not in that order comes back with renumbered ids).
//!
//! # Mapping
//!
//! | BT.CPP element | Umbra [`NodeKind`] |
//! |---|---|
//! | `Sequence` / `ReactiveSequence` / `SequenceWithMemory` (v3 `SequenceStar`) | `Sequence` with mode `Memory` / `Reactive` / `MemoryAcrossFailure` |
//! | `Fallback` / `ReactiveFallback` | `Fallback` with mode `Memory` / `Reactive` |
//! | `Parallel success_count failure_count` | `Parallel { success_threshold }` (negative counts are relative to the number of children, `-1` = all) |
//! | `Inverter`, `ForceSuccess`, `ForceFailure` | the unit decorators |
//! | `Repeat num_cycles`, `RetryUntilSuccessful num_attempts` (v3 `RetryUntilSuccesful`) | `Repeat` / `RetryUntilSuccess`; `-1` = forever (`None`) |
//! | `Timeout msec` | `Timeout { ticks }`: milliseconds on the executor's clock, **one tick per millisecond** unless the caller gives the time |
//! | `SubTree ID="T" …` | `SubTree { tree: "T", ports }` (port remaps and `_autoremap` kept as ports) |
//! | v3 `<Action ID="X">`, `<Condition ID>`, `<Decorator ID>`, `<Control ID>` | `Action`, `NamedCondition`, `CustomDecorator`, `CustomControl` |
//! | Umbra's `DynamicSequence`, `HumanAction ID`, `SharedControl ID`, `ControlBarrier ID`, `Delta phase`, `FolCondition formula` | `DynamicSequence`, `HumanAction`, `SharedControl`, `Cbf`, `Delta`, `Condition` |
//! | any other tag `<X a="1">` | a [`LeafCall`](crate::tree::LeafCall) named `X` with ports `a`; its kind comes from the document's `<TreeNodesModel>`, else the BT.CPP 4.10 built-in table (`AlwaysSuccess`, `Script`, `Delay`, `IfThenElse`, …), else a tree of that name (`<MyTree/>` = `SubTree`), else the number of children (0 → action, 1 → decorator, more → control) |
//!
//! The `name` attribute is the node label. On call-like nodes an `args` attribute holds the
//! positional arguments joined with `;`; every other attribute is a port. Other attributes of
//! modelled controls and decorators (the script attributes `_onSuccess`, `_skipIf`, …, which
//! the executor reads from there) are kept in `Node::metadata` as `btcpp:<attribute>` and
//! written back. A modelled decorator
//! whose parameter is missing or not an integer (`<Timeout timeout_ms="1000">`) is imported as
//! a custom decorator of that name with a warning, so export reproduces it. A `Parallel`
//! `failure_count` other than N − m + 1 (the rule Umbra executes) is kept as metadata with a
//! warning; export writes `failure_count="N − m + 1"` otherwise, so BT.CPP runs what Umbra runs.
//!
//! What BT.CPP has no place for is written as reserved attributes: `_description` (node and
//! tree descriptions), `_umbra_model` (the action model as JSON), `_umbra_meta` (other metadata
//! as a JSON object), `_umbra_ports` / `_umbra_args` (ports or arguments that cannot be written
//! as attributes), and on `<root>` `_umbra_domain`, `_umbra_problem`, `_umbra_libraries`.
//! The exported `<TreeNodesModel>` declares every node type that is not a BT.CPP built-in;
//! declarations the exporter generated carry `_umbra_generated="true"` and are not stored in
//! [`TreeDocument::node_models`] on import.
//!
//! In Umbra's layout, a call-like node is written in the short form `<Name ports…/>` when that imports back as the
//! same kind (a declared, built-in or child-count classification that matches); otherwise, e.g.
//! for a name that is not an XML name, names a tree or a built-in of another category, in the
//! v3 form `<Action ID="Name">` (`Condition`, `Decorator`, `Control`). `SubTree` references are
//! always written as `<SubTree ID>`. Attributes come in a fixed order: `ID`, `name`, the rest
//! sorted by name, Umbra's own attributes last. Other details of the mapping:
//!
//! * `BTCPP_format` is kept in `metadata["btcpp:BTCPP_format"]` only when it is not `"4"`
//!   (export writes `4` otherwise), so files with and without it round-trip alike.
//! * `<include ros_pkg="…">` is recorded but not loaded (the loader has no package lookup), with a
//!   warning. A file included twice (not in a cycle) is loaded once.
//! * Port descriptions in `<TreeNodesModel>` are trimmed; the first declaration of an ID wins
//!   (the top-level file's before included ones).
//! * An empty `<BehaviorTree/>` is an empty tree (with a warning); decorators need exactly one
//!   child and leaves none, as in BT.CPP.
//!
//! # Leniency and limits
//!
//! BT.CPP parses with tinyxml2, which accepts a `&` that does not start a reference inside an
//! attribute value (`if="A>-B && color != BLUE"`). Umbra accepts it too: such an `&` is kept
//! verbatim and a warning is reported; an export keeps it as written, Umbra's layout escapes it (`&amp;&amp;`). Every other
//! malformation is a positioned error, including unknown entity references. `<!DOCTYPE>` is
//! refused outright (no entity expansion, no billion laughs); input is limited in size,
//! element nesting, include depth, node count and SubTree expansion by the [`Limits`] it is
//! given (the same checks [`export_xml`] makes before writing, so what Umbra writes it reads
//! back). Nothing recurses on input depth, and no input makes the importer panic.

mod export;
mod form;
mod import;
mod mapping;
mod reader;

use std::fmt;

use thiserror::Error;

pub use form::XmlForm;

use crate::limits::{LimitExceeded, Limits};
use crate::span::{LineCol, SourceError, SourceLocation};
use crate::tree::NodeId;
#[cfg(doc)]
use crate::tree::NodeKind;
use crate::tree::TreeDocument;
use std::collections::BTreeMap;

/// Reads the files named by `<include path="…">` for [`import_xml`].
pub trait IncludeLoader {
    /// Loads the file `path` (as written in `<include path>`) included from the file named
    /// `from`: the resolved name this loader returned for that file, or for includes of the
    /// top-level text the `file` argument of [`import_xml`] (`None` when that is `None`).
    /// Returns the resolved name, used in messages, for cycle detection and as `from` of nested
    /// includes, and the file text; or an error message.
    fn load(&mut self, path: &str, from: Option<&str>) -> Result<(String, String), String>;
}

/// An [`IncludeLoader`] that refuses every include.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoIncludes;

impl IncludeLoader for NoIncludes {
    fn load(&mut self, path: &str, _from: Option<&str>) -> Result<(String, String), String> {
        Err(format!("includes are not supported here (cannot read `{path}`)"))
    }
}

/// Something [`import_xml`] accepted but the user should know about.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ImportWarning {
    /// The file, when known.
    pub file: Option<String>,
    /// Where in that file.
    pub location: LineCol,
    /// What happened.
    pub message: String,
}

impl fmt::Display for ImportWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(file) = &self.file {
            write!(f, "{file}:")?;
        }
        write!(f, "{}: warning: {}", self.location, self.message)
    }
}

/// The result of [`import_xml`]: the document and the warnings.
#[derive(Clone, Debug, PartialEq)]
pub struct Imported {
    /// The imported document, included trees inserted with their `origin` set.
    pub document: TreeDocument,
    /// Warnings in file order (included files after the top-level one).
    pub warnings: Vec<ImportWarning>,
    /// Where each node's element starts (for diagnostics pointing into the file).
    pub locations: BTreeMap<(String, NodeId), SourceLocation>,
}

/// Why [`import_xml`] failed.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
pub enum XmlError {
    /// A positioned problem in a file: malformed XML, a DOCTYPE, a bad attribute value, a node
    /// with the wrong number of children, a `<SubTree>` without `ID`, a duplicate tree, …
    #[error(transparent)]
    Source(#[from] SourceError),
    /// A file is larger than [`Limits::max_file_bytes`] (nothing of it was parsed), or the
    /// document has more nodes, deeper trees or more SubTree instances than the limits allow.
    #[error(transparent)]
    Limit(#[from] LimitExceeded),
    /// An `<include>` could not be loaded (or includes nest too deeply).
    #[error("{}{location}: cannot include `{path}`: {message}", prefix(.file.as_deref()))]
    Include {
        /// The including file, when known.
        file: Option<String>,
        /// Where the `<include>` is.
        location: LineCol,
        /// The path as written.
        path: String,
        /// What went wrong (from the [`IncludeLoader`] or the depth limit).
        message: String,
    },
    /// An `<include>` leads back to a file that is being included.
    #[error("{}{location}: include cycle: {}", prefix(.file.as_deref()), .cycle.join(" → "))]
    IncludeCycle {
        /// The including file, when known.
        file: Option<String>,
        /// Where the `<include>` is.
        location: LineCol,
        /// The path as written.
        path: String,
        /// The resolved file names of the cycle, first and last equal.
        cycle: Vec<String>,
    },
}

fn prefix(file: Option<&str>) -> String {
    file.map(|file| format!("{file}:")).unwrap_or_default()
}

/// Imports a BT.CPP v4 XML text, named `file` in messages and warnings and passed to the loader
/// as `from` of its includes.
///
/// Includes are read through `loader`; pass [`NoIncludes`] to refuse them. Each file is
/// checked against [`Limits::max_file_bytes`] before it is parsed, elements may nest
/// [`Limits::max_tree_depth`] + 2 deep (`<root>`, `<BehaviorTree>`, the tree), and the document
/// passes [`Limits::check_document`].
pub fn import_xml(text: &str, file: Option<&str>, loader: &mut dyn IncludeLoader, limits: &Limits) -> Result<Imported, XmlError> {
    let imported = import::import(text, file, loader, limits)?;
    limits.check_document(&imported.document, &[]).map_err(|error| in_file(error, file))?;
    Ok(imported)
}

/// Exports a document as BT.CPP v4 XML (2-space indentation, deterministic attribute order),
/// refusing a document or a text that [`import_xml`] would refuse with the same `limits`.
///
/// Trees with an `origin` are not written; their `<include>` is.
pub fn export_xml(document: &TreeDocument, limits: &Limits) -> Result<String, LimitExceeded> {
    limits.check_document(document, &[])?;
    let text = export::export(document);
    limits.check_output(|| "the BehaviorTree.CPP XML".to_owned(), &text)?;
    Ok(text)
}

/// Whether `id` names a built-in node type of BehaviorTree.CPP 4 (`Script`, `Sleep`, `Delay`,
/// `Switch2`, …), whether or not Umbra's executor runs it ([`crate::exec::executes_builtin`]).
pub fn is_builtin_node_type(id: &str) -> bool {
    mapping::builtin_category(id).is_some()
}

/// `document` as BehaviorTree.CPP 4 in Umbra's layout, and what that changes in the file it was
/// imported from (see [`XmlForm::upgrade_notes`]; nothing for a document not read from XML).
/// This is the only way a BT.CPP 3 file becomes a BT.CPP 4 file: [`export_xml`] keeps the
/// file's form, format version included.
#[must_use]
pub fn upgrade(document: &TreeDocument) -> (TreeDocument, Vec<String>) {
    let mut upgraded = document.clone();
    let notes = upgraded.xml_form.take().map(|form| form.upgrade_notes()).unwrap_or_default();
    upgraded.metadata.remove("btcpp:BTCPP_format");
    (upgraded, notes)
}

/// Names the file in a limit error about "the document".
fn in_file(mut error: LimitExceeded, file: Option<&str>) -> LimitExceeded {
    if let Some(file) = file {
        error.what = format!("{file}: {}", error.what);
    }
    error
}
