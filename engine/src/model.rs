//! STRIPS-style action models (pre / add / del), as designers give them to nodes and as
//! model inference (thesis §6.2.3) produces them for subtrees.

use std::collections::BTreeSet;
use std::fmt;

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::logic::atom_from_sexpr;
use crate::sexpr;
use crate::span::SourceError;

/// A predicate applied to object names or `?variables`: `(at ?o l1)`. Names are lower-cased.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ModelAtom {
    /// Predicate name.
    pub predicate: String,
    /// Arguments: object names or `?variables`.
    pub args: Vec<String>,
}

impl ModelAtom {
    /// An atom from a predicate and arguments (lower-cased).
    pub fn new(predicate: &str, args: &[&str]) -> Self {
        Self { predicate: predicate.to_lowercase(), args: args.iter().map(|a| a.to_lowercase()).collect() }
    }

    /// Parses `(predicate args…)`.
    pub fn parse(text: &str) -> Result<Self, SourceError> {
        let expr = sexpr::read_one(text)?;
        let atom = atom_from_sexpr(text, &expr)?;
        Ok(Self { predicate: atom.predicate, args: atom.args.into_iter().map(|t| t.name).collect() })
    }

    /// `true` if no argument is a `?variable`.
    pub fn is_ground(&self) -> bool {
        !self.args.iter().any(|a| a.starts_with('?'))
    }
}

impl fmt::Display for ModelAtom {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "({}", self.predicate)?;
        for arg in &self.args {
            write!(f, " {arg}")?;
        }
        f.write_str(")")
    }
}

/// An atom or its negation, as in a precondition.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Literal {
    /// `false` for `(not atom)`.
    pub positive: bool,
    /// The atom.
    pub atom: ModelAtom,
}

impl Literal {
    /// The positive literal of `atom`.
    pub fn pos(atom: ModelAtom) -> Self {
        Self { positive: true, atom }
    }

    /// The negative literal of `atom`.
    pub fn neg(atom: ModelAtom) -> Self {
        Self { positive: false, atom }
    }

    /// The complementary literal.
    #[must_use]
    pub fn negated(&self) -> Self {
        Self { positive: !self.positive, atom: self.atom.clone() }
    }

    /// Parses `(p a)` or `(not (p a))`.
    pub fn parse(text: &str) -> Result<Self, SourceError> {
        let expr = sexpr::read_one(text)?;
        if expr.head().as_deref() == Some("not") {
            let items = expr.as_list().unwrap_or(&[]);
            let [_, inner] = items else {
                return Err(SourceError::new(text, expr.span(), "`(not (predicate args…))`"));
            };
            let atom = atom_from_sexpr(text, inner)?;
            return Ok(Self::neg(ModelAtom { predicate: atom.predicate, args: atom.args.into_iter().map(|t| t.name).collect() }));
        }
        let atom = atom_from_sexpr(text, &expr)?;
        Ok(Self::pos(ModelAtom { predicate: atom.predicate, args: atom.args.into_iter().map(|t| t.name).collect() }))
    }
}

impl fmt::Display for Literal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.positive { write!(f, "{}", self.atom) } else { write!(f, "(not {})", self.atom) }
    }
}

/// A STRIPS action model: preconditions (literals), add and delete effects (atoms).
///
/// In files each literal or atom is a string: `{"pre": ["(free)", "(at ?o ?l)"], "add":
/// ["(holding ?o)"], "del": ["(at ?o ?l)", "(free)"]}` (thesis Table 6.1, `pick`).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ActionModel {
    /// Preconditions: all must hold.
    pub pre: BTreeSet<Literal>,
    /// Atoms made true.
    pub add: BTreeSet<ModelAtom>,
    /// Atoms made false.
    pub del: BTreeSet<ModelAtom>,
}

impl ActionModel {
    /// What a Human Action Node waits for (thesis eq 6.8) as a formula: `(and add… (not del…))`;
    /// `None` if the model has no effects.
    pub fn expectation_formula(&self) -> Option<String> {
        if self.add.is_empty() && self.del.is_empty() {
            return None;
        }
        let mut parts: Vec<String> = self.add.iter().map(ToString::to_string).collect();
        parts.extend(self.del.iter().map(|atom| format!("(not {atom})")));
        Some(format!("(and {})", parts.join(" ")))
    }

    /// Parses a model from literal and atom texts.
    pub fn parse(pre: &[&str], add: &[&str], del: &[&str]) -> Result<Self, SourceError> {
        Ok(Self {
            pre: pre.iter().map(|text| Literal::parse(text)).collect::<Result<_, _>>()?,
            add: add.iter().map(|text| ModelAtom::parse(text)).collect::<Result<_, _>>()?,
            del: del.iter().map(|text| ModelAtom::parse(text)).collect::<Result<_, _>>()?,
        })
    }

    /// `true` if the model has no preconditions and no effects.
    pub fn is_empty(&self) -> bool {
        self.pre.is_empty() && self.add.is_empty() && self.del.is_empty()
    }
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ActionModelFile {
    #[serde(default)]
    pre: Vec<String>,
    #[serde(default)]
    add: Vec<String>,
    #[serde(default)]
    del: Vec<String>,
}

impl Serialize for ActionModel {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        ActionModelFile {
            pre: self.pre.iter().map(ToString::to_string).collect(),
            add: self.add.iter().map(ToString::to_string).collect(),
            del: self.del.iter().map(ToString::to_string).collect(),
        }
        .serialize(serializer)
    }
}

impl<'de> Deserialize<'de> for ActionModel {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        let file = ActionModelFile::deserialize(deserializer)?;
        let mut model = ActionModel::default();
        for (index, text) in file.pre.iter().enumerate() {
            model.pre.insert(Literal::parse(text).map_err(|e| D::Error::custom(format!("model pre[{index}] {text:?}: {e}")))?);
        }
        for (index, text) in file.add.iter().enumerate() {
            model.add.insert(ModelAtom::parse(text).map_err(|e| D::Error::custom(format!("model add[{index}] {text:?}: {e}")))?);
        }
        for (index, text) in file.del.iter().enumerate() {
            model.del.insert(ModelAtom::parse(text).map_err(|e| D::Error::custom(format!("model del[{index}] {text:?}: {e}")))?);
        }
        Ok(model)
    }
}

#[cfg(test)]
mod expectation_tests {
    use super::ActionModel;

    #[test]
    fn expectations_require_adds_and_forbid_deletes() {
        let model = ActionModel::parse(&[], &["(in-place s1)"], &["(free)"]).unwrap_or_default();
        assert_eq!(model.expectation_formula().as_deref(), Some("(and (in-place s1) (not (free)))"));
        assert_eq!(ActionModel::default().expectation_formula(), None);
    }
}
