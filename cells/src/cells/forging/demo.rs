//! Demonstration files of the forging cell, in the trajectory CSV format of the node library
//! (`umbra_library::demo`, "umbra-demonstration 1"), so `umbra learn` reads what
//! `umbra sim forging --demos N --out DIR` writes:
//!
//! ```text
//! # format: umbra-demonstration 1
//! # source: umbra-cells forging seed=7 index=0
//! time_s,x_m,y_m,z_m,joint_rotate_rad,cmd_x_mps,cmd_y_mps,cmd_z_mps,billet_temp_c,label_x,label_y,label_z
//! 0.000,0.00012,-1.49990,0.80004,0.00000,0.00112,-0.00340,0.00051,1180.00,0,0,0
//! ```

use std::collections::BTreeMap;
use std::fmt::Write as _;

/// One 50 Hz sample of a forging execution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DemoSample {
    /// Time since the start.
    pub time_secs: f64,
    /// Measured end-effector position (with encoder noise), `[x, y, z]`.
    pub position_m: [f64; 3],
    /// The billet rotation joint.
    pub rotate_rad: f64,
    /// The operator's velocity command.
    pub command_m_per_s: [f64; 3],
    /// Billet temperature.
    pub billet_temp_c: f64,
    /// Ground truth per axis: the sign of the intended motion, 0 while only shaking.
    pub labels: [i8; 3],
}

/// A recorded forging execution.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Demonstration {
    /// File stem, `forging_{seed}_{index:03}`.
    pub name: String,
    /// `# key: value` lines (Table 5.1 parameters of this execution).
    pub metadata: BTreeMap<String, String>,
    /// The samples.
    pub samples: Vec<DemoSample>,
}

/// The header of the CSV (the node library's column names).
pub const HEADER: &str = "time_s,x_m,y_m,z_m,joint_rotate_rad,cmd_x_mps,cmd_y_mps,cmd_z_mps,billet_temp_c,label_x,label_y,label_z";

impl Demonstration {
    /// The CSV text (numbers formatted like the node library's writer).
    pub fn to_csv(&self) -> String {
        let mut text = String::from("# format: umbra-demonstration 1\n");
        for (key, value) in &self.metadata {
            if key != "format" {
                let _ = writeln!(text, "# {key}: {value}");
            }
        }
        text.push_str(HEADER);
        text.push('\n');
        for sample in &self.samples {
            let [x, y, z] = sample.position_m;
            let [cx, cy, cz] = sample.command_m_per_s;
            let [lx, ly, lz] = sample.labels;
            let _ = writeln!(
                text,
                "{:.3},{x:.5},{y:.5},{z:.5},{:.5},{cx:.5},{cy:.5},{cz:.5},{:.2},{lx},{ly},{lz}",
                sample.time_secs, sample.rotate_rad, sample.billet_temp_c
            );
        }
        text
    }

    /// Number of ground-truth moves per axis (runs of one non-zero label).
    pub fn ground_truth_moves(&self) -> [usize; 3] {
        let mut moves = [0; 3];
        for (axis, count) in moves.iter_mut().enumerate() {
            let mut previous = 0;
            for sample in &self.samples {
                let label = sample.labels[axis];
                if label != 0 && label != previous {
                    *count += 1;
                }
                previous = label;
            }
        }
        moves
    }
}
