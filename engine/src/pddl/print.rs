//! Printing domains and problems as indented PDDL (`Display`), such that parsing the output
//! gives back an equal AST.

use std::fmt::{self, Write as _};

use super::ast::{Action, Domain, DurationConstraint, DurativeAction, Effect, InitElement, Problem, TypedName};
use crate::logic::{Formula, FormulaKind, TypedVariable};

/// Lines longer than this are broken at the top-level conjunction of a formula or effect.
const LINE_WIDTH: usize = 80;

impl fmt::Display for Domain {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "(define (domain {})", self.name)?;
        if !self.requirements.is_empty() {
            let flags: Vec<&str> = self.requirements.iter().map(|r| r.keyword()).collect();
            writeln!(f, "  (:requirements {})", flags.join(" "))?;
        }
        if !self.types.is_empty() {
            writeln!(f, "  (:types{})", typed_names_block(&self.types))?;
        }
        if !self.constants.is_empty() {
            writeln!(f, "  (:constants{})", typed_names_block(&self.constants))?;
        }
        if !self.predicates.is_empty() {
            f.write_str("  (:predicates")?;
            for predicate in &self.predicates {
                write!(f, "\n    ({}{})", predicate.name, variables_inline(&predicate.parameters))?;
            }
            f.write_str(")\n")?;
        }
        if !self.functions.is_empty() {
            f.write_str("  (:functions")?;
            for function in &self.functions {
                write!(f, "\n    ({}{})", function.name, variables_inline(&function.parameters))?;
                if let Some(result) = &function.result {
                    write!(f, " - {result}")?;
                }
            }
            f.write_str(")\n")?;
        }
        for action in &self.actions {
            write_action(f, action)?;
        }
        for action in &self.durative_actions {
            write_durative_action(f, action)?;
        }
        f.write_str(")\n")
    }
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "(define (problem {})", self.name)?;
        writeln!(f, "  (:domain {})", self.domain)?;
        if !self.requirements.is_empty() {
            let flags: Vec<&str> = self.requirements.iter().map(|r| r.keyword()).collect();
            writeln!(f, "  (:requirements {})", flags.join(" "))?;
        }
        if !self.objects.is_empty() {
            writeln!(f, "  (:objects{})", typed_names_block(&self.objects))?;
        }
        f.write_str("  (:init")?;
        for element in &self.init {
            write!(f, "\n    {element}")?;
        }
        f.write_str(")\n")?;
        if let Some(goal) = &self.goal {
            writeln!(f, "  (:goal {})", formula_block(goal, 2))?;
        }
        if let Some((optimization, expression)) = &self.metric {
            writeln!(f, "  (:metric {} {expression})", optimization.keyword())?;
        }
        f.write_str(")\n")
    }
}

impl fmt::Display for InitElement {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Atom(atom) => write!(f, "{atom}"),
            Self::Fluent { function, args, value, .. } => {
                write!(f, "(= ({function}")?;
                for arg in args {
                    write!(f, " {arg}")?;
                }
                write!(f, ") {value})")
            }
            Self::Timed { time, atom, positive: true, .. } => write!(f, "(at {time} {atom})"),
            Self::Timed { time, atom, positive: false, .. } => write!(f, "(at {time} (not {atom}))"),
        }
    }
}

impl fmt::Display for Effect {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::And(items) => {
                f.write_str("(and")?;
                for item in items {
                    write!(f, " {item}")?;
                }
                f.write_str(")")
            }
            Self::Add(atom) => write!(f, "{atom}"),
            Self::Delete(atom) => write!(f, "(not {atom})"),
            Self::Forall(variables, body) => write!(f, "(forall ({}) {body})", variables_text(variables)),
            Self::When(condition, body) => write!(f, "(when {condition} {body})"),
            Self::Numeric { op, function, args, value, .. } => {
                write!(f, "({} ({function}", op.keyword())?;
                for arg in args {
                    write!(f, " {arg}")?;
                }
                write!(f, ") {value})")
            }
        }
    }
}

impl fmt::Display for DurationConstraint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "({} ?duration {})", self.op.symbol(), self.value)
    }
}

fn write_action(f: &mut fmt::Formatter<'_>, action: &Action) -> fmt::Result {
    writeln!(f, "  (:action {}", action.name)?;
    write!(f, "    :parameters ({})", variables_text(&action.parameters))?;
    if let Some(precondition) = &action.precondition {
        write!(f, "\n    :precondition {}", formula_block(precondition, 4))?;
    }
    if let Some(effect) = &action.effect {
        write!(f, "\n    :effect {}", effect_block(effect, 4))?;
    }
    f.write_str(")\n")
}

fn write_durative_action(f: &mut fmt::Formatter<'_>, action: &DurativeAction) -> fmt::Result {
    writeln!(f, "  (:durative-action {}", action.name)?;
    writeln!(f, "    :parameters ({})", variables_text(&action.parameters))?;
    match action.duration.as_slice() {
        [single] => writeln!(f, "    :duration {single}")?,
        constraints => {
            f.write_str("    :duration (and")?;
            for constraint in constraints {
                write!(f, " {constraint}")?;
            }
            f.write_str(")\n")?;
        }
    }
    f.write_str("    :condition (and")?;
    for (time, condition) in &action.condition {
        write!(f, "\n      ({} {condition})", time.keyword())?;
    }
    f.write_str(")\n    :effect (and")?;
    for (time, effect) in &action.effect {
        write!(f, "\n      ({} {effect})", time.keyword())?;
    }
    f.write_str("))\n")
}

/// A formula on one line, or — when too long and a conjunction — one conjunct per line.
fn formula_block(formula: &Formula, indent: usize) -> String {
    let line = formula.to_string();
    match &formula.kind {
        FormulaKind::And(items) if line.len() + indent > LINE_WIDTH && !items.is_empty() => {
            let mut out = String::from("(and");
            for item in items {
                let _ = write!(out, "\n{:width$}{}", "", formula_block(item, indent + 2), width = indent + 2);
            }
            out.push(')');
            out
        }
        _ => line,
    }
}

/// An effect on one line, or — when too long and a conjunction — one effect per line.
fn effect_block(effect: &Effect, indent: usize) -> String {
    let line = effect.to_string();
    match effect {
        Effect::And(items) if line.len() + indent > LINE_WIDTH && !items.is_empty() => {
            let mut out = String::from("(and");
            for item in items {
                let _ = write!(out, "\n{:width$}{}", "", effect_block(item, indent + 2), width = indent + 2);
            }
            out.push(')');
            out
        }
        _ => line,
    }
}

/// ` ?a ?b - t ?c - u` (leading space), or empty.
fn variables_inline(variables: &[TypedVariable]) -> String {
    let text = variables_text(variables);
    if text.is_empty() { text } else { format!(" {text}") }
}

/// `?a ?b - t ?c` — runs of equally typed variables share one `- type`.
fn variables_text(variables: &[TypedVariable]) -> String {
    let entries: Vec<(&str, &[String])> = variables.iter().map(|v| (v.name.as_str(), v.types.as_slice())).collect();
    typed_groups(&entries).join(" ")
}

/// Typed names, one group per line when there are several groups.
fn typed_names_block(names: &[TypedName]) -> String {
    let entries: Vec<(&str, &[String])> = names.iter().map(|n| (n.name.as_str(), n.types.as_slice())).collect();
    let groups = typed_groups(&entries);
    if groups.len() == 1 {
        return format!(" {}", groups[0]);
    }
    groups.iter().fold(String::new(), |mut out, group| {
        let _ = write!(out, "\n    {group}");
        out
    })
}

/// Groups `(name, types)` runs: `a b - t`, `c - (either t u)`, `d` (an untyped run is written
/// with `- object` unless it is the last).
fn typed_groups(entries: &[(&str, &[String])]) -> Vec<String> {
    let mut groups = Vec::new();
    let mut start = 0;
    while start < entries.len() {
        let types = entries[start].1;
        let mut end = start + 1;
        while end < entries.len() && entries[end].1 == types {
            end += 1;
        }
        let names: Vec<&str> = entries[start..end].iter().map(|(name, _)| *name).collect();
        let names = names.join(" ");
        groups.push(match types {
            [] if end == entries.len() => names,
            [] => format!("{names} - object"),
            [single] => format!("{names} - {single}"),
            many => format!("{names} - (either {})", many.join(" ")),
        });
        start = end;
    }
    groups
}
