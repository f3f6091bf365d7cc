//! State–action traces ⟨s_t, a_t⟩ (thesis §5.3), the input of PDDL model learning
//! (format in [`super`]).

use std::collections::BTreeMap;
use std::fmt::Write as _;

use umbra_engine::Limits;

use super::{FormatError, csv, is_valid_name};

/// One episode of state–action pairs at a fixed time step.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StateActionTrace {
    /// Name (file name or generator id).
    pub name: String,
    /// `# key: value` metadata.
    pub metadata: BTreeMap<String, String>,
    /// Seconds per step (metadata `step_secs`, default 1).
    pub step_secs: f64,
    /// State feature names.
    pub feature_names: Vec<String>,
    /// `states[t][f]`: feature `f` observed at step `t`, before `actions[t]`.
    pub states: Vec<Vec<f64>>,
    /// The action issued at step `t` (`None`: idle).
    pub actions: Vec<Option<String>>,
}

impl StateActionTrace {
    /// Number of steps.
    pub fn len(&self) -> usize {
        self.states.len()
    }

    /// `true` if there are no steps.
    pub fn is_empty(&self) -> bool {
        self.states.is_empty()
    }
}

/// Parses a state–action CSV (see the [module docs](super)).
pub fn parse_state_action_csv(name: &str, text: &str, limits: &Limits) -> Result<StateActionTrace, FormatError> {
    from_table(name, &csv::parse(text, limits)?)
}

pub(super) fn from_table(name: &str, table: &csv::Table<'_>) -> Result<StateActionTrace, FormatError> {
    let find = |column: &str| {
        table.header.iter().position(|name| *name == column).ok_or_else(|| {
            FormatError::new(table.header_line, 1, format!("a `{column}` column (required: step,action)"), table.header.join(","))
        })
    };
    let step_column = find("step")?;
    let action_column = find("action")?;
    let mut features = Vec::new();
    for (index, column) in table.header.iter().enumerate() {
        if index == step_column || index == action_column {
            continue;
        }
        if !is_valid_name(column) {
            return Err(FormatError::new(
                table.header_line,
                1,
                "feature names of letters, digits, `_` or `-` starting with a letter",
                *column,
            ));
        }
        features.push((index, (*column).to_owned()));
    }
    let step_secs = match table.metadata.get("step_secs") {
        None => 1.0,
        Some(text) => match text.parse::<f64>() {
            Ok(value) if value > 0.0 && value.is_finite() => value,
            _ => return Err(FormatError::new(1, 1, "`# step_secs: <positive number>`", text.clone())),
        },
    };
    let mut trace = StateActionTrace {
        name: name.to_owned(),
        metadata: table.metadata.clone(),
        step_secs,
        feature_names: features.iter().map(|(_, name)| name.clone()).collect(),
        ..StateActionTrace::default()
    };
    let mut previous_step: Option<i64> = None;
    for row in &table.rows {
        let (column, text) = row.cells[step_column];
        let step: i64 = text.parse().map_err(|_| FormatError::new(row.line, column, "an integer step", text))?;
        if let Some(previous) = previous_step
            && previous.checked_add(1) != Some(step)
        {
            let expected = previous.checked_add(1).map_or_else(|| format!("no step after {previous}"), |next| format!("step {next}"));
            return Err(FormatError::new(row.line, column, expected, text));
        }
        previous_step = Some(step);
        let (column, action) = row.cells[action_column];
        let action = match action {
            "" | "idle" => None,
            name if is_valid_name(name) => Some(name.to_owned()),
            other => return Err(FormatError::new(row.line, column, "an action name (letters, digits, `_`, `-`) or an empty cell", other)),
        };
        trace.actions.push(action);
        trace.states.push(features.iter().map(|(index, name)| row.number(*index, name)).collect::<Result<_, _>>()?);
    }
    if trace.is_empty() {
        return Err(FormatError::new(table.header_line + 1, 1, "at least one step", "no rows"));
    }
    Ok(trace)
}

/// Writes a trace in the state–action CSV format (round-trips through
/// [`parse_state_action_csv`]).
pub fn write_state_action_csv(trace: &StateActionTrace) -> String {
    let mut text = String::from("# format: umbra-state-action 1\n");
    let _ = writeln!(text, "# step_secs: {}", trace.step_secs);
    for (key, value) in &trace.metadata {
        if key != "format" && key != "step_secs" {
            let _ = writeln!(text, "# {key}: {value}");
        }
    }
    text.push_str("step,action");
    for name in &trace.feature_names {
        text.push(',');
        text.push_str(name);
    }
    text.push('\n');
    for (step, (state, action)) in trace.states.iter().zip(&trace.actions).enumerate() {
        let _ = write!(text, "{step},{}", action.as_deref().unwrap_or(""));
        for value in state {
            let _ = write!(text, ",{value}");
        }
        text.push('\n');
    }
    text
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn parses_and_round_trips() {
        let text = "# step_secs: 0.5\nstep,action,minerals,gas\n0,,50,0\n1,train_probe,54.5,0\n2,idle,4,1\n";
        let trace = parse_state_action_csv("g", text, &Limits::default()).unwrap();
        assert!((trace.step_secs - 0.5).abs() < 1e-12);
        assert_eq!(trace.actions, [None, Some("train_probe".to_owned()), None]);
        assert_eq!(trace.states[1], [54.5, 0.0]);
        let mut again = parse_state_action_csv("g", &write_state_action_csv(&trace), &Limits::default()).unwrap();
        assert_eq!(again.metadata.remove("format").as_deref(), Some("umbra-state-action 1"));
        assert_eq!(again, trace);
    }

    #[test]
    fn errors_point_at_the_cell() {
        let error = parse_state_action_csv("g", "step,action,m\n0,,1\n2,,1\n", &Limits::default()).unwrap_err();
        assert_eq!((error.line, error.column, error.expected.as_str()), (3, 1, "step 1"));
        let error = parse_state_action_csv("g", "step,action,m\n0,a b,1\n", &Limits::default()).unwrap_err();
        assert_eq!((error.line, error.column), (2, 3));
        let error = parse_state_action_csv("g", "step,m\n", &Limits::default()).unwrap_err();
        assert_eq!((error.line, error.column), (1, 1));
        assert!(error.expected.contains("`action` column"));
        // The step counter is checked, not overflowed.
        let last = format!("step,action,m\n{},,1\n{},,1\n", i64::MAX, i64::MIN);
        let error = parse_state_action_csv("g", &last, &Limits::default()).unwrap_err();
        assert_eq!(error.expected, format!("no step after {}", i64::MAX));
    }
}
