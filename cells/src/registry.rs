//! The list of cells, for callers that pick one by name (the `umbra sim` command).

use umbra_engine::exec::BehaviourCatalogue;
use umbra_engine::{Limits, NodeId, TreeDocument};

use crate::cell::{Cell, CellError, CellInfo, parse_config};
use crate::cells::{
    conveyor::ConveyorCell, drawer::DrawerCell, forging::ForgingCell, lamp::LampCell, nut_bolt::NutBoltCell, pouring::PouringCell,
    screwing::ScrewingCell,
};
use crate::hrc::{AnyDispatch, DispatchView, DispatchedRun, DispatchedSimulation, DispatchedTree};
use crate::runner::{Observer, Outcome, RunOptions, Simulation, SimulationReport, SimulationView};

/// A simulation of any cell, behind a trait object.
pub trait AnySimulation {
    /// Runs to the end, calling `observer` after every tick.
    fn run(&mut self, observer: &mut dyn Observer) -> Result<SimulationReport, CellError>;
    /// Read access for observers.
    fn view(&self) -> &dyn SimulationView;
    /// Advances one tick (see [`Simulation::step`]); returns the outcome once the run is over.
    fn step(&mut self) -> Option<Outcome>;
    /// The tree and node of every executor instance, indexed by `PlanIndex` (tick order), so a
    /// viewer such as the studio can colour its own nodes with [`SimulationView::node_status`].
    fn instance_nodes(&self) -> Vec<(String, NodeId)>;
    /// `true` while the root is PAUSED (waiting for a simulated human).
    fn is_paused(&self) -> bool;
}

impl<C: Cell> AnySimulation for Simulation<C> {
    fn run(&mut self, observer: &mut dyn Observer) -> Result<SimulationReport, CellError> {
        Simulation::run(self, observer)
    }

    fn view(&self) -> &dyn SimulationView {
        self
    }

    fn step(&mut self) -> Option<Outcome> {
        Simulation::step(self)
    }

    fn instance_nodes(&self) -> Vec<(String, NodeId)> {
        self.executor().instances().map(|instance| (instance.tree.to_owned(), instance.node)).collect()
    }

    fn is_paused(&self) -> bool {
        self.executor().is_paused()
    }
}

type BuildFn = fn(Option<&str>, Option<TreeDocument>, RunOptions) -> Result<Box<dyn AnySimulation>, CellError>;
type DispatchFn = fn(Option<&str>, u64, &[DispatchedTree], u64, &Limits) -> Result<Box<dyn AnyDispatch>, CellError>;

/// One cell of the list: its facts and how to build it.
#[derive(Clone, Copy)]
pub struct CellEntry {
    info: fn() -> CellInfo,
    behaviours: fn() -> BehaviourCatalogue,
    build: BuildFn,
    dispatch: DispatchFn,
    reference_tree: fn() -> Result<TreeDocument, CellError>,
    default_config: fn() -> String,
}

impl std::fmt::Debug for CellEntry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CellEntry").field("name", &self.info().name).finish()
    }
}

impl CellEntry {
    const fn of<C: Cell>() -> Self {
        Self {
            info: C::info,
            behaviours: C::behaviours,
            build: build::<C>,
            dispatch: dispatch::<C>,
            reference_tree: C::reference_tree,
            default_config: default_config::<C>,
        }
    }

    /// Name, title, thesis reference and default tick limit.
    pub fn info(&self) -> CellInfo {
        (self.info)()
    }

    /// The cell's behaviours as data, for checking trees against the cell without running it.
    pub fn behaviours(&self) -> BehaviourCatalogue {
        (self.behaviours)()
    }

    /// The robot's knowledge at the start of a run with `seed` (what a tree is checked against
    /// before it runs in the cell).
    pub fn initial_kb(&self, seed: u64) -> Result<umbra_engine::KnowledgeBase, CellError> {
        let simulation = self.build(None, None, RunOptions { seed, max_ticks: Some(0), ..RunOptions::default() })?;
        Ok(simulation.view().kb().clone())
    }

    /// Sets up a simulation. `config_json` is the cell's configuration as JSON (`None`: the
    /// defaults); `tree` the document to run (`None`: the reference tree).
    pub fn build(
        &self,
        config_json: Option<&str>,
        tree: Option<TreeDocument>,
        options: RunOptions,
    ) -> Result<Box<dyn AnySimulation>, CellError> {
        (self.build)(config_json, tree, options)
    }

    /// Sets up several trees on the cell's robot through the engine's dispatcher, to be stepped
    /// by the caller; `config_json` as for [`CellEntry::build`], `max_ticks` `None` for the
    /// cell's default limit.
    pub fn start_dispatch(
        &self,
        config_json: Option<&str>,
        seed: u64,
        trees: &[DispatchedTree],
        max_ticks: Option<u64>,
        limits: &Limits,
    ) -> Result<Box<dyn AnyDispatch>, CellError> {
        (self.dispatch)(config_json, seed, trees, max_ticks.unwrap_or(self.info().default_max_ticks), limits)
    }

    /// Runs several trees on the cell's robot through the engine's dispatcher to the end,
    /// calling `observe` after every tick ([`crate::hrc::run_dispatched_observed`]).
    pub fn dispatch(
        &self,
        config_json: Option<&str>,
        seed: u64,
        trees: &[DispatchedTree],
        max_ticks: Option<u64>,
        limits: &Limits,
        observe: &mut dyn FnMut(&dyn DispatchView) -> Result<(), CellError>,
    ) -> Result<DispatchedRun, CellError> {
        let mut simulation = self.start_dispatch(config_json, seed, trees, max_ticks, limits)?;
        crate::hrc::run_to_end(simulation.as_mut(), observe)
    }

    /// The cell's reference tree.
    pub fn reference_tree(&self) -> Result<TreeDocument, CellError> {
        (self.reference_tree)()
    }

    /// The default configuration, as pretty JSON.
    pub fn default_config_json(&self) -> String {
        (self.default_config)()
    }
}

fn build<C: Cell>(config_json: Option<&str>, tree: Option<TreeDocument>, options: RunOptions) -> Result<Box<dyn AnySimulation>, CellError> {
    let config = config_of::<C>(config_json)?;
    Ok(Box::new(Simulation::<C>::new(&config, tree, options)?))
}

fn dispatch<C: Cell>(
    config_json: Option<&str>,
    seed: u64,
    trees: &[DispatchedTree],
    max_ticks: u64,
    limits: &Limits,
) -> Result<Box<dyn AnyDispatch>, CellError> {
    let config = config_of::<C>(config_json)?;
    Ok(Box::new(DispatchedSimulation::<C>::new(&config, seed, trees, max_ticks, limits)?))
}

/// The cell's configuration from JSON (`None`: the defaults).
fn config_of<C: Cell>(config_json: Option<&str>) -> Result<C::Config, CellError> {
    config_json.map_or_else(|| Ok(C::Config::default()), parse_config::<C>)
}

fn default_config<C: Cell>() -> String {
    serde_json::to_string_pretty(&C::Config::default()).unwrap_or_default()
}

const ENTRIES: [CellEntry; 7] = [
    CellEntry::of::<ConveyorCell>(),
    CellEntry::of::<NutBoltCell>(),
    CellEntry::of::<LampCell>(),
    CellEntry::of::<ScrewingCell>(),
    CellEntry::of::<PouringCell>(),
    CellEntry::of::<ForgingCell>(),
    CellEntry::of::<DrawerCell>(),
];

/// All cells, in the order of the crate documentation.
pub fn cell_entries() -> &'static [CellEntry] {
    &ENTRIES
}

/// The cell named `name`.
pub fn find_cell(name: &str) -> Result<&'static CellEntry, CellError> {
    ENTRIES.iter().find(|entry| entry.info().name == name).ok_or_else(|| CellError::UnknownCell {
        name: name.to_owned(),
        known: ENTRIES.iter().map(|entry| entry.info().name.to_owned()).collect(),
    })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use umbra_engine::analysis::{AnalysisInput, Code, analyze};

    use super::*;

    /// A cell's catalogue names exactly the behaviours its registry registers, and its
    /// reference tree fits the catalogue.
    fn catalogue_describes_registry<C: Cell>() {
        let name = C::info().name;
        let catalogue = C::behaviours();
        let (registered_only, described_only) = catalogue.differences(&C::registry());
        assert!(registered_only.is_empty(), "{name}: registered but not in the catalogue: {registered_only:?}");
        assert!(described_only.is_empty(), "{name}: in the catalogue but not registered: {described_only:?}");
        let document = C::reference_tree().unwrap();
        let mut input = AnalysisInput::new(&document);
        input.behaviours = Some(&catalogue);
        let report = analyze(&input);
        let behaviour_codes = [Code::UnknownBehaviour, Code::BehaviourArity, Code::HumanActionModel];
        let misfits: Vec<&str> =
            report.diagnostics.iter().filter(|d| behaviour_codes.contains(&d.code)).map(|d| d.message.as_str()).collect();
        assert!(misfits.is_empty(), "{name}: {misfits:?}");
    }

    #[test]
    fn every_catalogue_describes_its_cells_registry() {
        catalogue_describes_registry::<ConveyorCell>();
        catalogue_describes_registry::<NutBoltCell>();
        catalogue_describes_registry::<LampCell>();
        catalogue_describes_registry::<ScrewingCell>();
        catalogue_describes_registry::<PouringCell>();
        catalogue_describes_registry::<ForgingCell>();
        catalogue_describes_registry::<DrawerCell>();
    }
}
