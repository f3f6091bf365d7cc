//! Structured discovery: "which behaviours achieve `(fastened ?s - screw)`" — an atom pattern
//! unified with the atoms of exposed models (thesis §6.2.3 models as the index of what a
//! behaviour does).

use std::collections::BTreeMap;

use thiserror::Error;
use umbra_engine::sexpr::{SExpr, read_all};

use crate::manifest::{ExposedModel, ModelAtomRecord};

/// The most terms a pattern may have.
pub const MAX_PATTERN_TERMS: usize = 16;

/// Why a pattern could not be read.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
#[error("`{text}` is not an atom pattern: {reason} (expected e.g. `(fastened ?s)` or `(fastened ?s - screw)` or `(at robot ?place)`)")]
pub struct PatternError {
    /// The text, escaped.
    pub text: String,
    /// What is wrong.
    pub reason: String,
}

/// One term of a pattern.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum PatternTerm {
    /// A constant: matches that object, or any variable of the model.
    Constant(String),
    /// `?x`, optionally typed: matches any object of that type (or any variable); the same
    /// variable must match the same term everywhere.
    Variable {
        /// The name, with `?`.
        name: String,
        /// The required type, if given.
        ty: Option<String>,
    },
}

/// An atom pattern: a predicate and its terms.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct AtomPattern {
    /// The predicate (lower case).
    pub predicate: String,
    /// Its terms.
    pub terms: Vec<PatternTerm>,
}

impl AtomPattern {
    /// Reads `(pred term…)` where a term is `name`, `?var` or `?var - type` (PDDL typed-list
    /// syntax).
    pub fn parse(text: &str) -> Result<Self, PatternError> {
        let error = |reason: &str| PatternError { text: text.escape_debug().to_string(), reason: reason.to_owned() };
        if text.len() > 1024 {
            return Err(error("longer than 1024 bytes"));
        }
        let parsed = read_all(text).map_err(|e| error(&e.to_string()))?;
        let [SExpr::List { items, .. }] = parsed.as_slice() else { return Err(error("expected one parenthesised atom")) };
        let mut words = Vec::with_capacity(items.len());
        for item in items {
            let SExpr::Atom { text, .. } = item else { return Err(error("nested lists are not atom terms")) };
            words.push(text.to_ascii_lowercase());
        }
        let Some((predicate, rest)) = words.split_first() else { return Err(error("it is empty")) };
        if predicate.starts_with('?') || predicate == "-" {
            return Err(error("the first word must be a predicate"));
        }
        let mut terms = Vec::new();
        let mut index = 0;
        while index < rest.len() {
            let word = &rest[index];
            if word == "-" {
                return Err(error("`-` must follow a variable and precede its type"));
            }
            if word.starts_with('?') {
                if word.len() == 1 {
                    return Err(error("`?` without a variable name"));
                }
                let ty = if rest.get(index + 1).is_some_and(|next| next == "-") {
                    let ty =
                        rest.get(index + 2).filter(|ty| !ty.starts_with('?') && *ty != "-").ok_or_else(|| error("`-` without a type"))?;
                    index += 2;
                    Some(ty.clone())
                } else {
                    None
                };
                terms.push(PatternTerm::Variable { name: word.clone(), ty });
            } else {
                terms.push(PatternTerm::Constant(word.clone()));
            }
            index += 1;
        }
        if terms.len() > MAX_PATTERN_TERMS {
            return Err(error("more than 16 terms"));
        }
        Ok(Self { predicate: predicate.clone(), terms })
    }

    /// `true` if the pattern unifies with `atom`: same predicate and arity; a constant matches
    /// the same object (case-insensitively) or a model variable; a pattern variable matches any
    /// term whose types include its type (untyped model variables match any type), bound
    /// consistently across the atom.
    pub fn unifies_with(&self, atom: &ModelAtomRecord) -> bool {
        if !atom.predicate.eq_ignore_ascii_case(&self.predicate) || atom.args.len() != self.terms.len() {
            return false;
        }
        let mut bindings: BTreeMap<&str, String> = BTreeMap::new();
        self.terms.iter().zip(&atom.args).all(|(term, arg)| {
            let arg_is_variable = arg.name.starts_with('?');
            match term {
                PatternTerm::Constant(constant) => arg_is_variable || arg.name.eq_ignore_ascii_case(constant),
                PatternTerm::Variable { name, ty } => {
                    let typed = ty
                        .as_ref()
                        .is_none_or(|ty| arg.types.iter().any(|t| t.eq_ignore_ascii_case(ty)) || (arg_is_variable && arg.types.is_empty()));
                    let bound = bindings.entry(name).or_insert_with(|| arg.name.to_ascii_lowercase());
                    typed && *bound == arg.name.to_ascii_lowercase()
                }
            }
        })
    }

    /// `true` if one of the model's add effects unifies with the pattern.
    pub fn achieved_by(&self, model: &ExposedModel) -> bool {
        model.add.iter().any(|atom| self.unifies_with(atom))
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::manifest::TypedTerm;

    fn atom(predicate: &str, args: &[(&str, &[&str])]) -> ModelAtomRecord {
        ModelAtomRecord {
            predicate: predicate.to_owned(),
            args: args
                .iter()
                .map(|(name, types)| TypedTerm { name: (*name).to_owned(), types: types.iter().map(|t| (*t).to_owned()).collect() })
                .collect(),
        }
    }

    #[test]
    fn patterns_unify_over_typed_parameters() {
        let fastened_s1 = atom("fastened", &[("s1", &["screw", "object"])]);
        let fastened_var = atom("fastened", &[("?s", &["screw", "object"])]);
        for (pattern, atom, expected) in [
            ("(fastened ?s)", &fastened_s1, true),
            ("(FASTENED ?s - screw)", &fastened_s1, true),
            ("(fastened ?s - bolt)", &fastened_s1, false),
            ("(fastened s1)", &fastened_s1, true),
            ("(fastened s2)", &fastened_s1, false),
            ("(fastened s2)", &fastened_var, true),
            ("(fastened ?x - screw)", &fastened_var, true),
            ("(fastened ?x ?y)", &fastened_s1, false),
            ("(placed ?s)", &fastened_s1, false),
        ] {
            assert_eq!(AtomPattern::parse(pattern).unwrap().unifies_with(atom), expected, "{pattern} vs {atom}");
        }
        let at = atom("at", &[("r1", &[]), ("r2", &[])]);
        assert!(!AtomPattern::parse("(at ?x ?x)").unwrap().unifies_with(&at), "a repeated variable binds once");
        assert!(AtomPattern::parse("(at ?x ?y)").unwrap().unifies_with(&at));
    }

    #[test]
    fn malformed_patterns_are_refused_with_the_expected_form() {
        for bad in ["", "fastened ?s", "(?s)", "(fastened (a b))", "(fastened ?s -)", "(fastened - screw)", "(a)(b)", "(fastened ?)"] {
            let error = AtomPattern::parse(bad).unwrap_err();
            assert!(error.to_string().contains("expected e.g."), "{bad}: {error}");
        }
    }
}
