//! Plans in VAL's format and their sequential validation.
//!
//! ```text
//! ; a comment
//! 0.00100: (load hoist0 crate1 truck1 depot0)   ; optional `time:` prefix
//! (drive truck0 distributor0 distributor1) [10] ; optional `[duration]`
//! ```
//! One step per line; blank lines and `;` comments are ignored. Either every step has a
//! timestamp or none has; timed steps are executed in time order (stable for equal times, as
//! VAL orders happenings), untimed steps in file order.

mod validate;

use crate::span::{SourceError, Span};

pub use validate::{PlanReport, StepFailure, StepFailureReason, validate_plan, validate_plan_in};

/// A parsed plan.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Plan {
    /// The steps, in execution order.
    pub steps: Vec<PlanStep>,
}

/// One step `t: (action args…) [d]`.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanStep {
    /// The timestamp, if written.
    pub time: Option<f64>,
    /// The action name (lower-cased).
    pub action: String,
    /// The arguments (lower-cased).
    pub args: Vec<String>,
    /// The duration `[d]`, if written.
    pub duration: Option<f64>,
    /// 1-based line in the plan file.
    pub line: usize,
    /// The `(action …)` text's span.
    pub span: Span,
}

impl PlanStep {
    /// `(action args…)`.
    pub fn call_text(&self) -> String {
        if self.args.is_empty() { format!("({})", self.action) } else { format!("({} {})", self.action, self.args.join(" ")) }
    }
}

/// Parses a plan in VAL's format (see the module docs).
pub fn parse_plan(text: &str) -> Result<Plan, SourceError> {
    let mut steps = Vec::new();
    let mut offset = 0;
    for (index, raw_line) in text.split_inclusive('\n').enumerate() {
        let line_start = offset;
        offset += raw_line.len();
        let content = raw_line.split(';').next().unwrap_or("");
        let content = content.trim_end_matches(['\r', '\n']);
        if content.trim().is_empty() {
            continue;
        }
        steps.push(parse_step(text, content, line_start, index + 1)?);
    }
    let timed = steps.iter().filter(|s| s.time.is_some()).count();
    if timed != 0 && timed != steps.len() {
        let odd = steps.iter().find(|s| s.time.is_none() == (timed * 2 > steps.len())).map(|s| s.span).unwrap_or_default();
        return Err(SourceError::new(text, odd, "timestamps on every step or on none"));
    }
    if timed != 0 {
        steps.sort_by(|a, b| a.time.unwrap_or(0.0).total_cmp(&b.time.unwrap_or(0.0)));
    }
    Ok(Plan { steps })
}

fn parse_step(text: &str, content: &str, line_start: usize, line: usize) -> Result<PlanStep, SourceError> {
    let error =
        |start: usize, end: usize, expected: &str| SourceError::new(text, Span::new(line_start + start, line_start + end), expected);
    let leading = content.len() - content.trim_start().len();
    let Some(open) = content.find('(') else {
        return Err(error(leading, content.len(), "a plan step `(action args…)`, optionally `time: (action args…) [duration]`"));
    };
    let prefix = content[..open].trim();
    let time = if prefix.is_empty() {
        None
    } else {
        let number = prefix.strip_suffix(':').map(str::trim).filter(|n| !n.is_empty());
        match number.and_then(|n| n.parse::<f64>().ok()).filter(|t| t.is_finite() && *t >= 0.0) {
            Some(time) => Some(time),
            None => return Err(error(leading, open, "a timestamp like `0.001:` before `(`")),
        }
    };
    let Some(close_rel) = content[open..].find(')') else {
        return Err(error(open, open + 1, "`)` to close this `(` on the same line"));
    };
    let close = open + close_rel;
    let inner = &content[open + 1..close];
    if let Some(nested) = inner.find('(') {
        return Err(error(open + 1 + nested, open + 2 + nested, "an action name or object (plan steps are flat)"));
    }
    let mut words = Vec::new();
    let mut cursor = open + 1;
    for word in inner.split_whitespace() {
        let start = cursor + content[cursor..].find(word).unwrap_or(0);
        cursor = start + word.len();
        words.push((word, start));
    }
    let Some(((name, name_start), args)) = words.split_first() else {
        return Err(error(open, close + 1, "an action name inside `( )`"));
    };
    if name.starts_with('?') || name.starts_with(':') {
        return Err(error(*name_start, name_start + name.len(), "an action name"));
    }
    if let Some((arg, start)) = args.iter().find(|(arg, _)| arg.starts_with('?')) {
        return Err(error(*start, start + arg.len(), "an object name (plan steps are ground)"));
    }
    let rest = content[close + 1..].trim();
    let duration = if rest.is_empty() {
        None
    } else {
        let rest_start = close + 1 + (content[close + 1..].len() - content[close + 1..].trim_start().len());
        let value = rest.strip_prefix('[').and_then(|r| r.strip_suffix(']')).and_then(|d| d.trim().parse::<f64>().ok());
        match value.filter(|d| d.is_finite() && *d >= 0.0) {
            Some(duration) => Some(duration),
            None => {
                return Err(error(
                    rest_start,
                    content.trim_end().len(),
                    "an optional duration like `[10]` after the step, then end of line",
                ));
            }
        }
    };
    Ok(PlanStep {
        time,
        action: name.to_lowercase(),
        args: args.iter().map(|(arg, _)| arg.to_lowercase()).collect(),
        duration,
        line,
        span: Span::new(line_start + open, line_start + close + 1),
    })
}
