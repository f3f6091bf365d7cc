//! Shared Control Templates (Quere et al. 2020; thesis Def 6.4.1–6.4.2): an SCT is a labelled
//! transition system ⟨P, Λ, E⟩ — phases, each an ordered list of active constraints and input
//! mappings (here: SCAN function calls, [`super::scan`]), and edges ⟨p, λ, p′⟩ labelled with a
//! condition λ over the KB. Λ is the set of the edges' labels.
//!
//! **Semantics** (what the thesis leaves open, made precise so that an SCT and a PHAST tree can
//! be compared step by step, [`super::bisim`]): the SCT starts in the initial phase
//! [`INITIAL_PHASE`] `p0`, which has no incoming edges. At each step, of the edges out of the
//! current phase whose label holds, the one into the phase listed **last** wins (Alg 11 reverses
//! the tree, so the root's first child — the highest priority — is the last phase); the SCT
//! moves there and applies that phase's functions. When no edge is enabled it falls back to
//! `p0` and applies p0's functions (the tree's last root child, Alg 12 line 2). A phase stays
//! current only through an edge into itself.
//!
//! **File format** (`umbra-sct`, JSON; one reader [`Sct::from_json`], one writer
//! [`Sct::to_json`]):
//!
//! ```json
//! { "format": "umbra-sct", "format_version": 1, "name": "pour water",
//!   "phases": [ { "name": "p0", "functions": [ { "name": "identity" } ] },
//!               { "name": "t", "functions": [ { "name": "project_to", "args": ["cup"] } ] } ],
//!   "edges": [ { "from": "p0", "label": "(<= (distance bottle cup) 0.5)", "to": "t" } ] }
//! ```

use std::collections::BTreeSet;

use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::scan::{ScanFunction, ScanLibrary};
use crate::INITIAL_PHASE;
use crate::limits::{LimitExceeded, Limits};
use crate::logic::parse_formula;
use crate::tree::LeafCall;

/// The `format` of an SCT file.
pub const SCT_FORMAT: &str = "umbra-sct";
/// The version this build writes and the newest it reads.
pub const SCT_FORMAT_VERSION: u32 = 1;

/// An activity phase ⟨f_p, m_p⟩ (Def 6.4.2): its functions in the order they apply (eq 6.12).
/// Active constraints and input mappings are one list, as for SCANs (§6.4.3).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Phase {
    /// Its name (the label of its sequence in a PHAST tree).
    pub name: String,
    /// Its functions, as SCAN calls (`project_to(cup)`).
    #[serde(default)]
    pub functions: Vec<LeafCall>,
}

/// A labelled transition ⟨from, λ, to⟩.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Edge {
    /// The source phase.
    pub from: String,
    /// The condition λ, a formula of [`crate::logic`].
    pub label: String,
    /// The target phase.
    pub to: String,
}

/// A Shared Control Template. See the module documentation for its semantics.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Sct {
    /// A name for people (the PHAST tree's name).
    pub name: String,
    /// The phases, lowest priority first; [`INITIAL_PHASE`] among them.
    pub phases: Vec<Phase>,
    /// The transitions.
    pub edges: Vec<Edge>,
}

/// Why an SCT is not valid or could not be read.
#[derive(Debug, Error)]
pub enum SctError {
    /// Not JSON of the SCT schema; the message has line and column.
    #[error(transparent)]
    Syntax(#[from] serde_json::Error),
    /// The `format` is not `umbra-sct`.
    #[error("expected `\"format\": \"{SCT_FORMAT}\"`, found {0:?}")]
    NotAnSct(String),
    /// Written by a newer Umbra.
    #[error("format_version {0} is newer than this Umbra understands ({SCT_FORMAT_VERSION}); upgrade Umbra")]
    NewerVersion(u32),
    /// The text is over a limit.
    #[error(transparent)]
    Limit(#[from] LimitExceeded),
    /// The content is inconsistent (explained).
    #[error("{0}")]
    Invalid(String),
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SctFile {
    format: String,
    format_version: u32,
    #[serde(default)]
    name: String,
    phases: Vec<Phase>,
    #[serde(default)]
    edges: Vec<Edge>,
}

impl Sct {
    /// Reads an SCT file (at most [`Limits::max_file_bytes`]) and validates it.
    pub fn from_json(text: &str, limits: &Limits) -> Result<Self, SctError> {
        limits.check_bytes(|| "the SCT file".to_owned(), text.len())?;
        let file: SctFile = serde_json::from_str(text)?;
        if file.format != SCT_FORMAT {
            return Err(SctError::NotAnSct(file.format));
        }
        if file.format_version > SCT_FORMAT_VERSION {
            return Err(SctError::NewerVersion(file.format_version));
        }
        let sct = Self { name: file.name, phases: file.phases, edges: file.edges };
        sct.validate()?;
        Ok(sct)
    }

    /// The SCT as pretty JSON, ending in a newline.
    pub fn to_json(&self) -> String {
        let file = SctFile {
            format: SCT_FORMAT.to_owned(),
            format_version: SCT_FORMAT_VERSION,
            name: self.name.clone(),
            phases: self.phases.clone(),
            edges: self.edges.clone(),
        };
        // Plain data: serialising to a String cannot fail.
        let mut text = serde_json::to_string_pretty(&file).unwrap_or_default();
        text.push('\n');
        text
    }

    /// Checks what the semantics needs: distinct, non-empty phase names; [`INITIAL_PHASE`]
    /// present and without incoming edges, every other phase with one; something to do (a
    /// phase besides p₀, or a function in it); edges between known phases; labels that parse;
    /// no edge given twice.
    pub fn validate(&self) -> Result<(), SctError> {
        let mut names = BTreeSet::new();
        for phase in &self.phases {
            if phase.name.trim().is_empty() {
                return Err(SctError::Invalid("a phase needs a name".to_owned()));
            }
            if !names.insert(phase.name.as_str()) {
                return Err(SctError::Invalid(format!("phase `{}` is defined twice", phase.name)));
            }
            if let Some(call) = phase.functions.iter().find(|call| call.name.trim().is_empty()) {
                return Err(SctError::Invalid(format!("phase `{}` has a function without a name ({call:?})", phase.name)));
            }
        }
        if !names.contains(INITIAL_PHASE) {
            return Err(SctError::Invalid(format!("the initial phase `{INITIAL_PHASE}` is missing")));
        }
        let mut seen = BTreeSet::new();
        for (index, edge) in self.edges.iter().enumerate() {
            let at = || format!("edge {} ({} → {})", index + 1, edge.from, edge.to);
            for end in [&edge.from, &edge.to] {
                if !names.contains(end.as_str()) {
                    return Err(SctError::Invalid(format!("{}: `{end}` is not a phase", at())));
                }
            }
            if edge.to == INITIAL_PHASE {
                return Err(SctError::Invalid(format!(
                    "{}: no edge may enter the initial phase `{INITIAL_PHASE}` (the SCT falls back to it when no edge is enabled)",
                    at()
                )));
            }
            parse_formula(&edge.label).map_err(|error| SctError::Invalid(format!("{}: label {:?}: {error}", at(), edge.label)))?;
            if !seen.insert((edge.from.as_str(), edge.label.as_str(), edge.to.as_str())) {
                return Err(SctError::Invalid(format!("{}: the same edge is given twice", at())));
            }
        }
        if let Some(phase) =
            self.phases.iter().find(|phase| phase.name != INITIAL_PHASE && !self.edges.iter().any(|edge| edge.to == phase.name))
        {
            return Err(SctError::Invalid(format!("phase `{}` has no incoming edge, so the SCT can never be in it", phase.name)));
        }
        if self.phases.len() == 1 && self.phases[0].functions.is_empty() {
            return Err(SctError::Invalid(format!("the SCT has only the initial phase `{INITIAL_PHASE}`, and it applies no function")));
        }
        Ok(())
    }

    /// Checks that every phase's functions are functions `library` knows, with arguments they
    /// take (what running the SCT's tree would refuse).
    pub fn check_functions(&self, library: &ScanLibrary) -> Result<(), SctError> {
        for phase in &self.phases {
            for call in &phase.functions {
                ScanFunction::from_call(call, library)
                    .map_err(|message| SctError::Invalid(format!("phase `{}`, function `{call}`: {message}", phase.name)))?;
            }
        }
        Ok(())
    }

    /// Λ: the distinct labels, in edge order.
    pub fn labels(&self) -> Vec<&str> {
        let mut labels: Vec<&str> = Vec::new();
        for edge in &self.edges {
            if !labels.contains(&edge.label.as_str()) {
                labels.push(&edge.label);
            }
        }
        labels
    }

    /// The phase called `name`.
    pub fn phase(&self, name: &str) -> Option<&Phase> {
        self.phases.iter().find(|phase| phase.name == name)
    }

    /// The phase the SCT moves to from `from` when exactly the labels for which `holds` is true
    /// hold (see the module documentation): the last-listed target of an enabled edge, else
    /// [`INITIAL_PHASE`].
    pub fn next_phase(&self, from: &str, holds: &mut dyn FnMut(&str) -> bool) -> &str {
        let mut best: Option<usize> = None;
        for edge in self.edges.iter().filter(|edge| edge.from == from) {
            let Some(position) = self.phases.iter().position(|phase| phase.name == edge.to) else { continue };
            if best.is_some_and(|best| best >= position) {
                continue;
            }
            if holds(&edge.label) {
                best = Some(position);
            }
        }
        best.map_or(INITIAL_PHASE, |position| self.phases[position].name.as_str())
    }
}
