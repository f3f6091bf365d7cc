//! # Umbra cells
//!
//! Deterministic simulations of the thesis's robot work cells, for running behavior trees
//! against something that moves before trusting them on a robot:
//!
//! | cell | thesis | what it simulates |
//! |---|---|---|
//! | `conveyor` | §2.3.1, Fig 2.3–2.5 | cubes on a belt, a delta robot placing them in a 9×9 grid |
//! | `nut_bolt` | §4.3.2, Fig 4.9–4.12 | nut-and-bolt assembly with CBF safety nodes and injected faults |
//! | `lamp` | §6.2.5, Fig 6.2, Table 6.1 | desk-lamp parts P1–P4 picked from l1–l4 (movable at run time) |
//! | `screwing` | §6.3.5, Fig 6.8, Table 6.2 | a human placing screws, the robot fastening them (HAN, PAUSED) |
//! | `pouring` | §6.4.7, Fig 6.13 | PHAST shared-control teleoperation of pouring from a bottle |
//! | `forging` | §5.2.1, Fig 5.2, Table 5.1 | open-die forging teleoperation; writes demonstration CSVs |
//! | `drawer` | §6.4.1 | PHAST shared-control teleoperation of opening a drawer |
//!
//! The teleoperation cells (pouring, drawer) are driven by a simulated operator
//! ([`operator::Hand`]: reaction delay, overshoot, drift, tremor, noise).
//!
//! A cell ([`Cell`]) is a world (ground truth: geometry with nalgebra, simulated time in fixed
//! steps, seeded random streams) plus its behaviours; the engine's [`KnowledgeBase`] is the
//! robot's belief, updated by the cell's perception. [`Simulation`] ticks a tree against it and
//! produces a [`SimulationReport`] with a digest of the tick trace: the same seed gives the same
//! digest. [`hrc::run_dispatched`] runs several trees on one robot through the engine's
//! dispatcher (thesis §6.3). Safety nodes come from the [`safety::BarrierLibrary`]. The `umbra_rerun` crate
//! streams a run to the rerun viewer through an [`Observer`].
//!
//! [`KnowledgeBase`]: umbra_engine::KnowledgeBase

mod cell;
pub mod cells;
pub mod geometry;
pub mod hrc;
pub mod operator;
pub mod random;
mod registry;
pub mod remote;
mod runner;
pub mod safety;
pub mod scene;

pub use cell::{Cell, CellError, CellEvent, CellInfo, EventLevel, Metric, SimClock, Tally, parse_config};
pub use hrc::AnyDispatch;
pub use registry::{AnySimulation, CellEntry, cell_entries, find_cell};
pub use runner::{DsnOrder, HumanWait, NoObserver, NodeView, Observer, Outcome, RunOptions, Simulation, SimulationReport, SimulationView};
