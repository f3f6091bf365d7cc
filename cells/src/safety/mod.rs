//! A library of control barrier functions for CBF condition nodes (thesis §4.3.2, Fig 4.8):
//! each has a name, documented parameters with units and defaults, and documentation of its
//! semantics and limits, so the studio palette and the store can show them and designers can
//! plug them into any tree whose world provides the topics they read.
//!
//! A CBF node `NodeKind::Cbf(call)` succeeds iff h(x) ≥ 0. Parameters are the call's ports
//! (`threshold_sigma="5"`), or positional arguments in the documented order. A topic or frame
//! the world does not have gives h = NaN, so the node FAILS: missing data is treated as unsafe.

mod anomaly;
mod signal;

use std::collections::BTreeMap;

use nalgebra::Point3;
use umbra_engine::exec::{BarrierFunction, BehaviorRegistry, ConditionContext};
use umbra_engine::tree::{LeafCall, NodeCategory, NodeModelDeclaration, PortDeclaration};

pub use anomaly::{ZScoreDetector, ZScoreParams};
pub use signal::SignalStream;

/// What a world offers to barrier functions: sensor topics and tracked frames.
pub trait SafetyWorld {
    /// The stream published on `topic`.
    fn signal(&self, topic: &str) -> Option<&SignalStream>;
    /// How many samples a topic gets per tick (sensor rate × tick period).
    fn samples_per_tick(&self, topic: &str) -> u64;
    /// The position of a tracked frame (`tcp`, `hand`), in metres.
    fn frame_position(&self, frame: &str) -> Option<Point3<f64>>;
    /// The speed of a tracked frame, in m/s.
    fn frame_speed_m_per_s(&self, frame: &str) -> Option<f64>;
}

/// A parameter's default: a number or a name.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ParameterDefault {
    /// A number (in the parameter's unit).
    Number(f64),
    /// A topic or frame name.
    Name(&'static str),
}

/// A documented parameter of a barrier function.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParameterSpec {
    /// Port name.
    pub name: &'static str,
    /// Unit (`m`, `m/s`, `s`, `σ`, `samples`, `Nm`, or `topic`/`frame` for names).
    pub unit: &'static str,
    /// Default value.
    pub default: ParameterDefault,
    /// What it means.
    pub description: &'static str,
}

/// A documented barrier function of the library.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BarrierSpec {
    /// The name used in `Cbf` nodes.
    pub name: &'static str,
    /// One line for palettes.
    pub summary: &'static str,
    /// The definition of h(x).
    pub h: &'static str,
    /// Semantics, assumptions and limitations.
    pub documentation: &'static str,
    /// Parameters in positional order.
    pub parameters: &'static [ParameterSpec],
}

const SEPARATION_PARAMETERS: &[ParameterSpec] = &[
    ParameterSpec { name: "robot", unit: "frame", default: ParameterDefault::Name("tcp"), description: "the robot frame to keep away" },
    ParameterSpec { name: "human", unit: "frame", default: ParameterDefault::Name("hand"), description: "the tracked human body part" },
    ParameterSpec {
        name: "min_distance_m",
        unit: "m",
        default: ParameterDefault::Number(0.1),
        description: "C + Z_d + Z_r: intrusion distance and position uncertainties",
    },
    ParameterSpec {
        name: "human_speed_m_per_s",
        unit: "m/s",
        default: ParameterDefault::Number(1.6),
        description: "K_h, the assumed human approach speed (ISO 13855 walking speed)",
    },
    ParameterSpec {
        name: "reaction_time_s",
        unit: "s",
        default: ParameterDefault::Number(0.1),
        description: "T_r, sensing and reaction time",
    },
    ParameterSpec { name: "stopping_time_s", unit: "s", default: ParameterDefault::Number(0.3), description: "T_s, robot stopping time" },
];

const fn anomaly_parameters(topic: &'static str) -> [ParameterSpec; 5] {
    [
        ParameterSpec { name: "topic", unit: "topic", default: ParameterDefault::Name(topic), description: "the torque stream to watch" },
        ParameterSpec {
            name: "threshold_sigma",
            unit: "σ",
            default: ParameterDefault::Number(6.0),
            description: "z-score above which a sample is anomalous",
        },
        ParameterSpec {
            name: "warmup_samples",
            unit: "samples",
            default: ParameterDefault::Number(40.0),
            description: "clean samples needed before judging",
        },
        ParameterSpec {
            name: "window_samples",
            unit: "samples",
            default: ParameterDefault::Number(5.0),
            description: "newest samples the score is the maximum over",
        },
        ParameterSpec {
            name: "min_std_nm",
            unit: "Nm",
            default: ParameterDefault::Number(0.01),
            description: "lower bound of the standard deviation (sensor resolution)",
        },
    ]
}

const GRIPPER_PARAMETERS: &[ParameterSpec] = &anomaly_parameters("gripper_torque");
const JOINT_PARAMETERS: &[ParameterSpec] = &anomaly_parameters("joint_torque_residual");

const ANOMALY_DOCS: &str = "Online z-score detector (Welford mean/variance) over the stream. The model of normal is learned only \
from samples below the threshold, so an anomaly never becomes the new normal. When the node was not ticked on the previous tick, it \
skips the backlog (reads only the current tick's samples) but keeps what it learned. During warm-up h = threshold: faults in the first \
warmup_samples are not detected. Detects level shifts and spikes, not slow drifts.";

/// The barrier functions of the standard library.
pub const STANDARD_BARRIERS: &[BarrierSpec] = &[
    BarrierSpec {
        name: "separation_distance",
        summary: "keep a protective separation distance to a human (speed and separation monitoring)",
        h: "h = d(robot, human) − S_p,  S_p = K_h·(T_r + T_s) + v_r·T_r + v_r·T_s/2 + C",
        documentation: "Speed and separation monitoring after ISO/TS 15066 §5.5.4: the protective distance S_p grows with the robot's \
speed v_r (reaction distance v_r·T_r plus a braking distance v_r·T_s/2 for a constant deceleration) and with the human approach \
speed K_h. Fails (h < 0) when the human is closer than S_p; pair it with a stop/hold action (Fig 4.12a). Point-to-point distance \
between two tracked frames: the robot's links other than that frame are not considered.",
        parameters: SEPARATION_PARAMETERS,
    },
    BarrierSpec {
        name: "gripper_torque_anomaly",
        summary: "the gripped object is still held: no anomaly in the gripper torque (Fig 4.11)",
        h: "h = threshold_sigma − max z-score of the newest window_samples gripper torque samples",
        documentation: ANOMALY_DOCS,
        parameters: GRIPPER_PARAMETERS,
    },
    BarrierSpec {
        name: "joint_torque_anomaly",
        summary: "no collision: no anomaly in the arm's external joint torque estimate (Fig 4.11)",
        h: "h = threshold_sigma − max z-score of the newest window_samples external joint torque samples",
        documentation: ANOMALY_DOCS,
        parameters: JOINT_PARAMETERS,
    },
];

/// The library of barrier functions: what palettes show and what cells register.
#[derive(Clone, Copy, Debug)]
pub struct BarrierLibrary {
    specs: &'static [BarrierSpec],
}

impl Default for BarrierLibrary {
    fn default() -> Self {
        Self::standard()
    }
}

impl BarrierLibrary {
    /// The standard library ([`STANDARD_BARRIERS`]).
    pub fn standard() -> Self {
        Self { specs: STANDARD_BARRIERS }
    }

    /// The documented functions.
    pub fn specs(&self) -> &'static [BarrierSpec] {
        self.specs
    }

    /// The function named `name`.
    pub fn get(&self, name: &str) -> Option<&'static BarrierSpec> {
        self.specs.iter().find(|spec| spec.name == name)
    }

    /// Adds the library's barrier functions to a behaviour catalogue (every parameter has a
    /// default, so each takes zero to all of its parameters).
    #[must_use]
    pub fn catalogue(&self, mut catalogue: umbra_engine::exec::BehaviourCatalogue) -> umbra_engine::exec::BehaviourCatalogue {
        for spec in self.specs {
            let parameters: Vec<&str> = spec.parameters.iter().map(|parameter| parameter.name).collect();
            catalogue = catalogue.with_optional(umbra_engine::exec::BehaviourKind::Barrier, spec.name, &parameters, 0, spec.summary);
        }
        catalogue
    }

    /// BehaviorTree.CPP-style node declarations (ports with defaults and documentation), for
    /// palettes and `<TreeNodesModel>` export.
    pub fn node_models(&self) -> BTreeMap<String, NodeModelDeclaration> {
        self.specs
            .iter()
            .map(|spec| {
                let ports = spec
                    .parameters
                    .iter()
                    .map(|parameter| PortDeclaration {
                        direction: "input_port".to_owned(),
                        attributes: BTreeMap::from([
                            ("name".to_owned(), parameter.name.to_owned()),
                            ("default".to_owned(), default_text(parameter.default)),
                            ("unit".to_owned(), parameter.unit.to_owned()),
                        ]),
                        description: parameter.description.to_owned(),
                    })
                    .collect();
                let attributes = BTreeMap::from([("umbra:kind".to_owned(), "cbf".to_owned()), ("h".to_owned(), spec.h.to_owned())]);
                (spec.name.to_owned(), NodeModelDeclaration { category: NodeCategory::Condition, attributes, ports })
            })
            .collect()
    }

    /// Registers every function of the library for worlds of type `W`.
    pub fn register<W: SafetyWorld + 'static>(&self, registry: &mut BehaviorRegistry<W>) {
        for spec in self.specs {
            let spec: &'static BarrierSpec = spec;
            registry.register_barrier(spec.name, move |call| build::<W>(spec, call));
        }
    }
}

fn default_text(default: ParameterDefault) -> String {
    match default {
        ParameterDefault::Number(value) => value.to_string(),
        ParameterDefault::Name(name) => name.to_owned(),
    }
}

/// Parameter values of one node: defaults overridden by positional arguments and ports.
#[derive(Debug)]
struct Parameters {
    values: BTreeMap<&'static str, String>,
}

impl Parameters {
    fn from_call(spec: &BarrierSpec, call: &LeafCall) -> Result<Self, String> {
        if call.args.len() > spec.parameters.len() {
            return Err(format!("takes at most {} arguments, got {}", spec.parameters.len(), call.args.len()));
        }
        let mut values: BTreeMap<&'static str, String> =
            spec.parameters.iter().map(|parameter| (parameter.name, default_text(parameter.default))).collect();
        for (parameter, arg) in spec.parameters.iter().zip(&call.args) {
            values.insert(parameter.name, arg.clone());
        }
        for (port, value) in &call.ports {
            let Some(parameter) = spec.parameters.iter().find(|parameter| parameter.name == port) else {
                let known: Vec<&str> = spec.parameters.iter().map(|parameter| parameter.name).collect();
                return Err(format!("unknown parameter `{port}`; expected one of {}", known.join(", ")));
            };
            values.insert(parameter.name, value.clone());
        }
        for parameter in spec.parameters {
            if let ParameterDefault::Number(_) = parameter.default {
                let text = &values[parameter.name];
                match text.trim().parse::<f64>() {
                    Ok(value) if value.is_finite() && value >= 0.0 => {}
                    _ => {
                        return Err(format!(
                            "parameter `{}` must be a non-negative number in {}, got {text:?}",
                            parameter.name, parameter.unit
                        ));
                    }
                }
            }
        }
        Ok(Self { values })
    }

    fn number(&self, name: &str) -> f64 {
        self.values.get(name).and_then(|text| text.trim().parse().ok()).unwrap_or(0.0)
    }

    fn name(&self, name: &str) -> String {
        self.values.get(name).cloned().unwrap_or_default()
    }
}

fn build<W: SafetyWorld + 'static>(spec: &'static BarrierSpec, call: &LeafCall) -> Result<Box<dyn BarrierFunction<W>>, String> {
    let parameters = Parameters::from_call(spec, call)?;
    match spec.name {
        "separation_distance" => Ok(Box::new(SeparationDistance {
            robot: parameters.name("robot"),
            human: parameters.name("human"),
            min_distance_m: parameters.number("min_distance_m"),
            human_speed_m_per_s: parameters.number("human_speed_m_per_s"),
            reaction_time_s: parameters.number("reaction_time_s"),
            stopping_time_s: parameters.number("stopping_time_s"),
        })),
        _ => Ok(Box::new(TorqueAnomaly {
            topic: parameters.name("topic"),
            detector: ZScoreDetector::new(ZScoreParams {
                threshold_sigma: parameters.number("threshold_sigma"),
                warmup_samples: crate::geometry::count_u64(parameters.number("warmup_samples")),
                window_samples: crate::geometry::count(parameters.number("window_samples").max(1.0)),
                min_std: parameters.number("min_std_nm").max(1e-9),
            }),
        })),
    }
}

/// `separation_distance`: see [`STANDARD_BARRIERS`].
struct SeparationDistance {
    robot: String,
    human: String,
    min_distance_m: f64,
    human_speed_m_per_s: f64,
    reaction_time_s: f64,
    stopping_time_s: f64,
}

impl SeparationDistance {
    /// The protective separation distance S_p for robot speed `v_r`.
    fn protective_distance(&self, v_r: f64) -> f64 {
        self.human_speed_m_per_s * (self.reaction_time_s + self.stopping_time_s)
            + v_r * self.reaction_time_s
            + v_r * self.stopping_time_s / 2.0
            + self.min_distance_m
    }
}

impl<W: SafetyWorld> BarrierFunction<W> for SeparationDistance {
    fn value(&mut self, ctx: &ConditionContext<'_, W>) -> f64 {
        let (Some(robot), Some(human)) = (ctx.world.frame_position(&self.robot), ctx.world.frame_position(&self.human)) else {
            return f64::NAN;
        };
        let speed = ctx.world.frame_speed_m_per_s(&self.robot).unwrap_or(0.0);
        (robot - human).norm() - self.protective_distance(speed)
    }
}

/// `gripper_torque_anomaly` / `joint_torque_anomaly`: see [`STANDARD_BARRIERS`].
struct TorqueAnomaly {
    topic: String,
    detector: ZScoreDetector,
}

impl<W: SafetyWorld> BarrierFunction<W> for TorqueAnomaly {
    fn value(&mut self, ctx: &ConditionContext<'_, W>) -> f64 {
        let Some(stream) = ctx.world.signal(&self.topic) else { return f64::NAN };
        self.detector.evaluate(stream, ctx.tick, ctx.world.samples_per_tick(&self.topic))
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn every_barrier_is_documented_with_units_and_defaults() {
        let library = BarrierLibrary::standard();
        assert_eq!(library.specs().len(), 3);
        for spec in library.specs() {
            assert!(!spec.documentation.is_empty() && spec.h.starts_with("h = "), "{}", spec.name);
            assert!(spec.parameters.iter().all(|p| !p.unit.is_empty() && !p.description.is_empty()));
        }
        let models = library.node_models();
        let ports = &models["separation_distance"].ports;
        assert_eq!(ports[2].attributes["name"], "min_distance_m");
        assert_eq!(ports[2].attributes["default"], "0.1");
        assert_eq!(ports[2].attributes["unit"], "m");
    }

    #[test]
    fn parameters_come_from_defaults_arguments_and_ports() {
        let spec = BarrierLibrary::standard().get("separation_distance").unwrap();
        let call = LeafCall::new("separation_distance", &["tcp", "wrist"]).with_port("human_speed_m_per_s", "0.5");
        let parameters = Parameters::from_call(spec, &call).unwrap();
        assert_eq!(parameters.name("human"), "wrist");
        assert!((parameters.number("human_speed_m_per_s") - 0.5).abs() < 1e-12);
        assert!((parameters.number("stopping_time_s") - 0.3).abs() < 1e-12);
        let bad = LeafCall::new("separation_distance", &[]).with_port("speed", "1");
        assert!(Parameters::from_call(spec, &bad).unwrap_err().contains("unknown parameter `speed`"));
        let bad = LeafCall::new("separation_distance", &[]).with_port("reaction_time_s", "fast");
        assert!(Parameters::from_call(spec, &bad).unwrap_err().contains("non-negative number in s"));
    }

    #[test]
    fn protective_distance_grows_with_robot_speed() {
        let separation = SeparationDistance {
            robot: "tcp".into(),
            human: "hand".into(),
            min_distance_m: 0.1,
            human_speed_m_per_s: 1.6,
            reaction_time_s: 0.1,
            stopping_time_s: 0.3,
        };
        assert!((separation.protective_distance(0.0) - 0.74).abs() < 1e-12);
        // v_r = 1 m/s adds 0.1 m reaction distance and 0.15 m braking distance.
        assert!((separation.protective_distance(1.0) - 0.99).abs() < 1e-12);
    }
}
