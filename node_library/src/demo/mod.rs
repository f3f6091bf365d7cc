//! Demonstration formats.
//!
//! ## Teleoperation demonstrations (trajectory CSV)
//!
//! One file per execution of the task, sampled at a fixed rate (50 Hz for forging):
//!
//! ```text
//! # format: umbra-demonstration 1
//! # source: umbra-cells forging seed=7 index=0
//! time_s,x_m,y_m,z_m,joint_travel_m,joint_rotate_rad,cmd_x_mps,cmd_y_mps,cmd_z_mps,billet_temp_c,label_x,label_y,label_z
//! 0.00,0.0000,0.0000,0.8000,0.0000,0.0000,0.0000,0.0000,0.0000,1180.0,0,0,0
//! ```
//!
//! - `time_s` (seconds, strictly increasing) and the end-effector position `x_m`, `y_m`, `z_m`
//!   (metres; x = depth, y = horizontal, z = vertical as in thesis §5.2) are required.
//! - `joint_*` columns are joint values (optional, any number).
//! - `cmd_x_mps`, `cmd_y_mps`, `cmd_z_mps`: the operator's velocity commands (optional, all
//!   three or none).
//! - `label_x`, `label_y`, `label_z`: ground-truth action labels −1/0/1 per axis (optional, all
//!   three or none); used to evaluate the discretisation (Table 5.2).
//! - Any other column is a numeric state feature (e.g. `billet_temp_c`); joints and features form
//!   the state vector the PDDL models are learned over.
//! - `# key: value` comment lines are metadata (kept as provenance).
//!
//! ## State–action traces (model-learning CSV)
//!
//! ⟨s_t, a_t⟩ pairs of thesis §5.3, one file per episode (one game of the macro domain):
//!
//! ```text
//! # format: umbra-state-action 1
//! # step_secs: 1
//! step,action,minerals,gas,probe,pylon,cybernetics_core
//! 0,,50,0,12,0,0
//! 1,train_probe,54,0,12,0,0
//! ```
//!
//! - `step`: integer time step, strictly increasing by 1.
//! - `action`: the action issued at that step (a name of letters, digits, `_`, `-`), or empty /
//!   `idle` for none.
//! - Every other column is a numeric state feature observed at that step (before the action).

mod csv;
mod trace;
mod trajectory;

use std::collections::BTreeMap;

use thiserror::Error;
use umbra_engine::Limits;

pub use trace::{StateActionTrace, parse_state_action_csv, write_state_action_csv};
pub use trajectory::{AxisLabels, Demonstration, parse_demonstration_csv, write_demonstration_csv};

/// A problem at a position of a demonstration file.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
#[error("{line}:{column}: expected {expected}, found {found:?}")]
pub struct FormatError {
    /// 1-based line.
    pub line: usize,
    /// 1-based column (characters).
    pub column: usize,
    /// What was expected there.
    pub expected: String,
    /// What was found.
    pub found: String,
}

impl FormatError {
    pub(crate) fn new(line: usize, column: usize, expected: impl Into<String>, found: impl Into<String>) -> Self {
        Self { line, column, expected: expected.into(), found: found.into() }
    }
}

/// Which of the two formats a file is in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DemoKind {
    /// A teleoperation trajectory ([`Demonstration`]).
    Trajectory,
    /// A state–action trace ([`StateActionTrace`]).
    StateAction,
}

/// A demonstration of either kind.
#[derive(Clone, Debug, PartialEq)]
pub enum AnyDemonstration {
    /// A teleoperation trajectory.
    Trajectory(Demonstration),
    /// A state–action trace.
    StateAction(StateActionTrace),
}

impl AnyDemonstration {
    /// The demonstration's name (usually the file name).
    pub fn name(&self) -> &str {
        match self {
            Self::Trajectory(demo) => &demo.name,
            Self::StateAction(trace) => &trace.name,
        }
    }

    /// The metadata from `# key: value` comments.
    pub fn metadata(&self) -> &BTreeMap<String, String> {
        match self {
            Self::Trajectory(demo) => &demo.metadata,
            Self::StateAction(trace) => &trace.metadata,
        }
    }
}

/// Detects the format from the header (`action` column → state–action, `x_m` → trajectory).
fn detect_kind(table: &csv::Table<'_>) -> Result<DemoKind, FormatError> {
    if table.header.contains(&"action") {
        Ok(DemoKind::StateAction)
    } else if table.header.contains(&"x_m") || table.header.contains(&"time_s") {
        Ok(DemoKind::Trajectory)
    } else {
        Err(FormatError::new(
            table.header_line,
            1,
            "a demonstration header: `time_s,x_m,y_m,z_m,…` (trajectory) or `step,action,…` (state–action trace)",
            table.header.join(","),
        ))
    }
}

/// Parses a demonstration of either kind (told apart by the header) within the CSV limits;
/// `name` identifies it in reports.
pub fn parse_any(name: &str, text: &str, limits: &Limits) -> Result<AnyDemonstration, FormatError> {
    let table = csv::parse(text, limits)?;
    match detect_kind(&table)? {
        DemoKind::Trajectory => trajectory::from_table(name, &table).map(AnyDemonstration::Trajectory),
        DemoKind::StateAction => trace::from_table(name, &table).map(AnyDemonstration::StateAction),
    }
}

/// `true` if `name` is a usable action or feature name (letters, digits, `_`, `-`, starting
/// with a letter), so it can appear in FOL and PDDL text.
pub fn is_valid_name(name: &str) -> bool {
    let mut chars = name.chars();
    chars.next().is_some_and(|c| c.is_ascii_alphabetic()) && chars.all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
}
