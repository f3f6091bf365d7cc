//! Teleoperation demonstrations: end-effector trajectories with optional joints, commands,
//! state features and ground-truth labels (format in [`super`]).

use std::collections::BTreeMap;
use std::fmt::Write as _;

use umbra_engine::Limits;

use super::{FormatError, csv, is_valid_name};

/// Per-axis action labels: −1 (negative direction), 0 (idle), 1 (positive direction), for
/// x (depth), y (horizontal), z (vertical).
pub type AxisLabels = [i8; 3];

/// One teleoperation demonstration.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Demonstration {
    /// Name (file name or generator id).
    pub name: String,
    /// `# key: value` metadata.
    pub metadata: BTreeMap<String, String>,
    /// Sample times in seconds.
    pub time_secs: Vec<f64>,
    /// End-effector positions in metres, `[x, y, z]`.
    pub position_m: Vec<[f64; 3]>,
    /// Joint names (without the `joint_` prefix) and values per sample.
    pub joint_names: Vec<String>,
    /// `joints[t][j]`: value of joint `j` at sample `t`.
    pub joints: Vec<Vec<f64>>,
    /// Operator velocity commands in m/s, if recorded.
    pub commands_mps: Option<Vec<[f64; 3]>>,
    /// Other numeric state features (e.g. `billet_temp_c`).
    pub feature_names: Vec<String>,
    /// `features[t][f]`.
    pub features: Vec<Vec<f64>>,
    /// Ground-truth labels, if annotated.
    pub labels: Option<Vec<AxisLabels>>,
}

impl Demonstration {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.time_secs.len()
    }

    /// `true` if there are no samples.
    pub fn is_empty(&self) -> bool {
        self.time_secs.is_empty()
    }

    /// Mean sample period in seconds (0 for fewer than two samples).
    pub fn sample_period_secs(&self) -> f64 {
        match (self.time_secs.first(), self.time_secs.last()) {
            (Some(first), Some(last)) if self.len() > 1 => (last - first) / (self.len() - 1) as f64,
            _ => 0.0,
        }
    }

    /// Names of the state vector used for model learning: `x_m, y_m, z_m`, the joints
    /// (`joint_…`) and the features.
    pub fn state_names(&self) -> Vec<String> {
        let mut names = vec!["x_m".to_owned(), "y_m".to_owned(), "z_m".to_owned()];
        names.extend(self.joint_names.iter().map(|name| format!("joint_{name}")));
        names.extend(self.feature_names.iter().cloned());
        names
    }

    /// Number of ground-truth moves per axis (runs of one non-zero label; 0 without labels),
    /// for tests and reports.
    pub fn ground_truth_moves(&self) -> [usize; 3] {
        let mut moves = [0; 3];
        let Some(labels) = &self.labels else { return moves };
        for (axis, count) in moves.iter_mut().enumerate() {
            *count = usize::from(labels.first().is_some_and(|l| l[axis] != 0))
                + labels.windows(2).filter(|w| w[1][axis] != 0 && w[1][axis] != w[0][axis]).count();
        }
        moves
    }

    /// The state vector at sample `t` (same order as [`Demonstration::state_names`]).
    pub fn state(&self, t: usize) -> Vec<f64> {
        let mut state = self.position_m[t].to_vec();
        state.extend_from_slice(&self.joints[t]);
        state.extend_from_slice(&self.features[t]);
        state
    }
}

const REQUIRED: [&str; 4] = ["time_s", "x_m", "y_m", "z_m"];
const LABELS: [&str; 3] = ["label_x", "label_y", "label_z"];
const COMMANDS: [&str; 3] = ["cmd_x_mps", "cmd_y_mps", "cmd_z_mps"];

/// Parses a trajectory CSV (see the [module docs](super)) within the CSV limits.
pub fn parse_demonstration_csv(name: &str, text: &str, limits: &Limits) -> Result<Demonstration, FormatError> {
    from_table(name, &csv::parse(text, limits)?)
}

pub(super) fn from_table(name: &str, table: &csv::Table<'_>) -> Result<Demonstration, FormatError> {
    let find = |column: &str| table.header.iter().position(|name| *name == column);
    let mut required = [0; 4];
    for (slot, column) in required.iter_mut().zip(REQUIRED) {
        *slot = find(column).ok_or_else(|| {
            FormatError::new(table.header_line, 1, format!("a `{column}` column (required: time_s,x_m,y_m,z_m)"), table.header.join(","))
        })?;
    }
    let group = |columns: [&str; 3]| -> Result<Option<[usize; 3]>, FormatError> {
        let found: Vec<Option<usize>> = columns.iter().map(|column| find(column)).collect();
        match found.iter().filter(|f| f.is_some()).count() {
            0 => Ok(None),
            3 => Ok(Some([found[0].unwrap_or(0), found[1].unwrap_or(0), found[2].unwrap_or(0)])),
            _ => Err(FormatError::new(table.header_line, 1, format!("all of {} or none", columns.join(", ")), table.header.join(","))),
        }
    };
    let labels = group(LABELS)?;
    let commands = group(COMMANDS)?;
    let mut joint_columns = Vec::new();
    let mut feature_columns = Vec::new();
    for (index, column) in table.header.iter().enumerate() {
        if REQUIRED.contains(column) || LABELS.contains(column) || COMMANDS.contains(column) {
            continue;
        }
        if !is_valid_name(column) {
            return Err(FormatError::new(table.header_line, 1, "column names of letters, digits, `_` or `-`", *column));
        }
        if let Some(joint) = column.strip_prefix("joint_") {
            joint_columns.push((index, joint.to_owned()));
        } else {
            feature_columns.push((index, (*column).to_owned()));
        }
    }
    let mut demo = Demonstration {
        name: name.to_owned(),
        metadata: table.metadata.clone(),
        joint_names: joint_columns.iter().map(|(_, name)| name.clone()).collect(),
        feature_names: feature_columns.iter().map(|(_, name)| name.clone()).collect(),
        commands_mps: commands.map(|_| Vec::with_capacity(table.rows.len())),
        labels: labels.map(|_| Vec::with_capacity(table.rows.len())),
        ..Demonstration::default()
    };
    for row in &table.rows {
        let time = row.number(required[0], "time_s")?;
        if let Some(&previous) = demo.time_secs.last()
            && time <= previous
        {
            return Err(FormatError::new(
                row.line,
                row.cells[required[0]].0,
                format!("a time greater than {previous}"),
                row.cells[required[0]].1,
            ));
        }
        demo.time_secs.push(time);
        demo.position_m.push([row.number(required[1], "x_m")?, row.number(required[2], "y_m")?, row.number(required[3], "z_m")?]);
        demo.joints.push(joint_columns.iter().map(|(index, name)| row.number(*index, name)).collect::<Result<_, _>>()?);
        demo.features.push(feature_columns.iter().map(|(index, name)| row.number(*index, name)).collect::<Result<_, _>>()?);
        if let (Some(columns), Some(commands)) = (commands, demo.commands_mps.as_mut()) {
            commands.push([
                row.number(columns[0], COMMANDS[0])?,
                row.number(columns[1], COMMANDS[1])?,
                row.number(columns[2], COMMANDS[2])?,
            ]);
        }
        if let (Some(columns), Some(labels)) = (labels, demo.labels.as_mut()) {
            let mut axis_labels = [0i8; 3];
            for (axis, &index) in columns.iter().enumerate() {
                let (column, text) = row.cells[index];
                axis_labels[axis] = match text {
                    "-1" => -1,
                    "0" => 0,
                    "1" | "+1" => 1,
                    _ => return Err(FormatError::new(row.line, column, format!("a label -1, 0 or 1 in `{}`", LABELS[axis]), text)),
                };
            }
            labels.push(axis_labels);
        }
    }
    if demo.time_secs.len() < 2 {
        return Err(FormatError::new(table.header_line + 1, 1, "at least two samples", format!("{} samples", demo.time_secs.len())));
    }
    Ok(demo)
}

/// Writes a demonstration in the trajectory CSV format (round-trips through
/// [`parse_demonstration_csv`]).
pub fn write_demonstration_csv(demo: &Demonstration) -> String {
    let mut text = String::from("# format: umbra-demonstration 1\n");
    for (key, value) in &demo.metadata {
        if key != "format" {
            let _ = writeln!(text, "# {key}: {value}");
        }
    }
    let mut header: Vec<String> = REQUIRED.iter().map(|s| (*s).to_owned()).collect();
    header.extend(demo.joint_names.iter().map(|name| format!("joint_{name}")));
    if demo.commands_mps.is_some() {
        header.extend(COMMANDS.iter().map(|s| (*s).to_owned()));
    }
    header.extend(demo.feature_names.iter().cloned());
    if demo.labels.is_some() {
        header.extend(LABELS.iter().map(|s| (*s).to_owned()));
    }
    text.push_str(&header.join(","));
    text.push('\n');
    for t in 0..demo.len() {
        let [x, y, z] = demo.position_m[t];
        let _ = write!(text, "{:.3},{x:.5},{y:.5},{z:.5}", demo.time_secs[t]);
        for value in &demo.joints[t] {
            let _ = write!(text, ",{value:.5}");
        }
        if let Some(commands) = &demo.commands_mps {
            let [cx, cy, cz] = commands[t];
            let _ = write!(text, ",{cx:.5},{cy:.5},{cz:.5}");
        }
        for value in &demo.features[t] {
            let _ = write!(text, ",{value:.2}");
        }
        if let Some(labels) = &demo.labels {
            let [lx, ly, lz] = labels[t];
            let _ = write!(text, ",{lx},{ly},{lz}");
        }
        text.push('\n');
    }
    text
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    const SAMPLE: &str = "# source: hand\ntime_s,x_m,y_m,z_m,joint_rot,temp_c,label_x,label_y,label_z\n0,0,0,0,0.1,1000,0,0,0\n0.02,0.001,0,0,0.1,999,1,0,0\n";

    #[test]
    fn parses_all_column_groups() {
        let demo = parse_demonstration_csv("d", SAMPLE, &Limits::default()).unwrap();
        assert_eq!(demo.len(), 2);
        assert_eq!(demo.joint_names, ["rot"]);
        assert_eq!(demo.feature_names, ["temp_c"]);
        assert_eq!(demo.labels.as_ref().unwrap()[1], [1, 0, 0]);
        assert_eq!(demo.state_names(), ["x_m", "y_m", "z_m", "joint_rot", "temp_c"]);
        assert_eq!(demo.state(1), [0.001, 0.0, 0.0, 0.1, 999.0]);
        assert_eq!(demo.metadata["source"], "hand");
    }

    #[test]
    fn round_trips_through_the_writer() {
        let demo = parse_demonstration_csv("d", SAMPLE, &Limits::default()).unwrap();
        let again = parse_demonstration_csv("d", &write_demonstration_csv(&demo), &Limits::default()).unwrap();
        assert_eq!(again.labels, demo.labels);
        assert_eq!(again.position_m, demo.position_m);
        assert_eq!(again.features, demo.features);
    }

    #[test]
    fn errors_name_line_column_and_expectation() {
        let error = parse_demonstration_csv("d", "time_s,x_m,y_m\n", &Limits::default()).unwrap_err();
        assert!(error.expected.contains("`z_m` column"), "{error}");
        let error =
            parse_demonstration_csv("d", "time_s,x_m,y_m,z_m,label_x,label_y,label_z\n0,0,0,0,0,0,0\n1,0,0,0,2,0,0\n", &Limits::default())
                .unwrap_err();
        assert_eq!((error.line, error.column), (3, 9));
        assert!(error.expected.contains("label -1, 0 or 1"));
        let error = parse_demonstration_csv("d", "time_s,x_m,y_m,z_m\n1,0,0,0\n1,0,0,0\n", &Limits::default()).unwrap_err();
        assert_eq!(error.line, 3);
        let error = parse_demonstration_csv("d", "time_s,x_m,y_m,z_m,label_x\n", &Limits::default()).unwrap_err();
        assert!(error.expected.contains("all of label_x"));
    }
}
