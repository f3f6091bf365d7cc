//! The serialized form of a knowledge base, and facts written as text.
//!
//! ```json
//! {
//!   "types":   { "cube": "object", "location": "object" },
//!   "objects": { "red": "cube", "belt": "location" },
//!   "facts":   ["(free)", "(on-belt red)"],
//!   "fluents": { "(belt-speed)": 0.2 },
//!   "poses":   { "(pose tcp)": { "translation": [0.4, 0.0, 0.3], "rotation": [0, 0, 0, 1] } }
//! }
//! ```
//! `rotation` is a unit quaternion `[x, y, z, w]`. Maps are sorted by name, so files diff well.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use super::{KbError, KnowledgeBase};
use crate::limits::{Limit, LimitExceeded, Limits};
use crate::sexpr::{self, SExpr};
use crate::span::SourceError;

/// The JSON file form of a [`KnowledgeBase`] (see the module docs).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KnowledgeBaseFile {
    /// Type → parent type.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub types: BTreeMap<String, String>,
    /// Object → type.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub objects: BTreeMap<String, String>,
    /// True ground atoms, e.g. `(at p1 l1)`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub facts: Vec<String>,
    /// Numeric fluents, e.g. `"(battery r1)": 0.5`.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub fluents: BTreeMap<String, f64>,
    /// Poses, e.g. `"(pose cup)": {...}`.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub poses: BTreeMap<String, PoseValue>,
}

/// Why a knowledge-base file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum KbFileError {
    /// Not JSON of the file's shape (the message has line and column).
    #[error("not a valid knowledge-base file: {0}")]
    Syntax(#[from] serde_json::Error),
    /// A fact, type or fluent is wrong (the message names the entry).
    #[error("invalid knowledge base: {0}")]
    Invalid(#[from] KbError),
    /// Over a limit.
    #[error(transparent)]
    Limit(#[from] LimitExceeded),
}

/// A pose in a KB file: translation in metres and a unit quaternion `[x, y, z, w]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseValue {
    /// `[x, y, z]` in metres.
    pub translation: [f64; 3],
    /// `[x, y, z, w]`; normalised when loaded.
    #[serde(default = "identity_rotation")]
    pub rotation: [f64; 4],
}

fn identity_rotation() -> [f64; 4] {
    [0.0, 0.0, 0.0, 1.0]
}

impl PoseValue {
    /// The isometry (rotation normalised; a zero quaternion is the identity).
    pub fn to_isometry(self) -> Isometry3<f64> {
        let [x, y, z, w] = self.rotation;
        let quaternion = Quaternion::new(w, x, y, z);
        let rotation = if quaternion.norm() > 0.0 { UnitQuaternion::from_quaternion(quaternion) } else { UnitQuaternion::identity() };
        let [tx, ty, tz] = self.translation;
        Isometry3::from_parts(Translation3::new(tx, ty, tz), rotation)
    }

    /// The file form of an isometry.
    pub fn from_isometry(pose: &Isometry3<f64>) -> Self {
        let t = pose.translation.vector;
        let q = pose.rotation.quaternion();
        Self { translation: [t.x, t.y, t.z], rotation: [q.i, q.j, q.k, q.w] }
    }
}

impl KnowledgeBase {
    /// Builds a KB from its file form.
    pub fn from_file(file: &KnowledgeBaseFile) -> Result<Self, KbError> {
        let mut kb = KnowledgeBase::new();
        // Parents may be listed after their children (maps are sorted by name): each type is
        // declared after the chain of its undeclared ancestors, so this stays linear.
        for start in file.types.keys() {
            let mut chain: Vec<&String> = Vec::new();
            let mut on_chain: BTreeSet<&String> = BTreeSet::new();
            let mut current = start;
            while kb.type_symbol(current).is_err() {
                if !on_chain.insert(current) {
                    let parent = &file.types[current];
                    return Err(KbError::TypeCycle { child: current.clone(), parent: parent.clone() });
                }
                chain.push(current);
                match file.types.get(current) {
                    Some(parent) => current = parent,
                    None => return Err(KbError::UnknownType(current.clone())),
                }
            }
            for child in chain.into_iter().rev() {
                kb.add_type(child, Some(&file.types[child]))?;
            }
        }
        for (object, ty) in &file.objects {
            kb.add_object(object, Some(ty))?;
        }
        for (index, fact) in file.facts.iter().enumerate() {
            let parsed = parse_fact(fact).map_err(|error| error.in_file(format!("facts[{index}]")))?;
            apply_parsed_fact(&mut kb, &parsed)?;
        }
        for (term, value) in &file.fluents {
            let (function, args) = parse_ground_term(term).map_err(|error| error.in_file(format!("fluents {term:?}")))?;
            let args: Vec<&str> = args.iter().map(String::as_str).collect();
            kb.set_fluent(&function, &args, *value)?;
        }
        for (term, pose) in &file.poses {
            let (function, args) = parse_ground_term(term).map_err(|error| error.in_file(format!("poses {term:?}")))?;
            let args: Vec<&str> = args.iter().map(String::as_str).collect();
            kb.set_pose(&function, &args, pose.to_isometry());
        }
        Ok(kb)
    }

    /// Reads a knowledge-base JSON file (the module docs show the format): at most
    /// [`Limits::max_file_bytes`] of text and [`Limits::max_pddl_objects`] objects (the analysis
    /// grounds quantifiers over them).
    pub fn from_json(text: &str, limits: &Limits) -> Result<Self, KbFileError> {
        limits.check_bytes(|| "the knowledge base".to_owned(), text.len())?;
        let file: KnowledgeBaseFile = serde_json::from_str(text)?;
        limits.check(Limit::PddlObjects, || "the knowledge base".to_owned(), file.objects.len() as u64)?;
        Ok(Self::from_file(&file)?)
    }

    /// The file form of this KB (versions are not stored).
    pub fn to_file(&self) -> KnowledgeBaseFile {
        let types = self.types().filter_map(|(ty, parent)| parent.map(|parent| (ty.to_owned(), parent.to_owned()))).collect();
        let objects = self.objects().map(|(object, ty)| (object.to_owned(), ty.to_owned())).collect();
        let facts = self.true_atoms().iter().map(|(predicate, args)| render_term(predicate, args)).collect();
        let fluents = self.fluents().into_iter().map(|(function, args, value)| (render_term(&function, &args), value)).collect();
        let poses = self
            .poses()
            .into_iter()
            .map(|(function, args, pose)| (render_term(&function, &args), PoseValue::from_isometry(&pose)))
            .collect();
        KnowledgeBaseFile { types, objects, facts, fluents, poses }
    }
}

impl Serialize for KnowledgeBase {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        self.to_file().serialize(serializer)
    }
}

impl<'de> Deserialize<'de> for KnowledgeBase {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let file = KnowledgeBaseFile::deserialize(deserializer)?;
        KnowledgeBase::from_file(&file).map_err(serde::de::Error::custom)
    }
}

/// A fact parsed from text.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Fact {
    Atom { predicate: String, args: Vec<String>, value: bool },
    Fluent { function: String, args: Vec<String>, value: f64 },
}

/// Parses `(p a b)`, `(not (p a b))` or `(= (f a) 1.5)`.
pub(crate) fn parse_fact(text: &str) -> Result<Fact, SourceError> {
    let expr = sexpr::read_one(text)?;
    match expr.head().as_deref() {
        Some("not") => {
            let items = expr.as_list().unwrap_or(&[]);
            let [_, inner] = items else {
                return Err(SourceError::new(text, expr.span(), "`(not (predicate args…))` with one atom"));
            };
            let (predicate, args) = ground_term(text, inner)?;
            Ok(Fact::Atom { predicate, args, value: false })
        }
        Some("=") => {
            let items = expr.as_list().unwrap_or(&[]);
            let [_, term, value] = items else {
                return Err(SourceError::new(text, expr.span(), "`(= (function args…) number)`"));
            };
            let (function, args) = ground_term(text, term)?;
            let value = value
                .as_atom()
                .and_then(|v| v.parse::<f64>().ok())
                .filter(|v| v.is_finite())
                .ok_or_else(|| SourceError::new(text, value.span(), "a finite number"))?;
            Ok(Fact::Fluent { function, args, value })
        }
        _ => {
            let (predicate, args) = ground_term(text, &expr)?;
            Ok(Fact::Atom { predicate, args, value: true })
        }
    }
}

pub(crate) fn apply_parsed_fact(kb: &mut KnowledgeBase, fact: &Fact) -> Result<(), KbError> {
    match fact {
        Fact::Atom { predicate, args, value } => {
            let args: Vec<&str> = args.iter().map(String::as_str).collect();
            kb.set_atom(predicate, &args, *value);
            Ok(())
        }
        Fact::Fluent { function, args, value } => {
            let args: Vec<&str> = args.iter().map(String::as_str).collect();
            kb.set_fluent(function, &args, *value)
        }
    }
}

fn parse_ground_term(text: &str) -> Result<(String, Vec<String>), SourceError> {
    let expr = sexpr::read_one(text)?;
    ground_term(text, &expr)
}

fn ground_term(text: &str, expr: &SExpr) -> Result<(String, Vec<String>), SourceError> {
    let expected = "a ground atom `(name object…)`";
    let items = expr.as_list().ok_or_else(|| SourceError::new(text, expr.span(), expected))?;
    let Some((head, args)) = items.split_first() else {
        return Err(SourceError::new(text, expr.span(), expected));
    };
    let head = head.as_atom().ok_or_else(|| SourceError::new(text, head.span(), "a predicate or function name"))?;
    let args = args
        .iter()
        .map(|arg| match arg.as_atom() {
            Some(name) if !name.starts_with('?') => Ok(name.to_lowercase()),
            _ => Err(SourceError::new(text, arg.span(), "an object name (facts are ground: no variables or nesting)")),
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok((head.to_lowercase(), args))
}

/// `(head a b)`.
pub(crate) fn render_term(head: &str, args: &[String]) -> String {
    if args.is_empty() { format!("({head})") } else { format!("({head} {})", args.join(" ")) }
}

pub(crate) fn describe(kb: &KnowledgeBase) -> String {
    let mut out = String::new();
    for (object, ty) in kb.objects() {
        let _ = writeln!(out, "{object} - {ty}");
    }
    for (predicate, args) in kb.true_atoms() {
        let _ = writeln!(out, "{}", render_term(&predicate, &args));
    }
    for (function, args, value) in kb.fluents() {
        let _ = writeln!(out, "(= {} {value})", render_term(&function, &args));
    }
    for (function, args, pose) in kb.poses() {
        let t = pose.translation.vector;
        let (roll, pitch, yaw) = pose.rotation.euler_angles();
        let _ =
            writeln!(out, "{} = xyz [{:.3} {:.3} {:.3}] rpy [{roll:.3} {pitch:.3} {yaw:.3}]", render_term(&function, &args), t.x, t.y, t.z);
    }
    out
}
