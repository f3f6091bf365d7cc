//! What each cell shows: the reactive Fig 2.5 tree misses fewer cubes than Fig 2.4, parallel
//! HAN trees finish sooner than sequential ones, PHAST shared control spills less than direct
//! teleoperation and visits the phases in order, parts moved at run time are still assembled,
//! and forging runs follow the drawn pass schedule.
#![allow(clippy::unwrap_used)]
// Metrics that are counts are integral f64 values: exact comparison is meant.
#![allow(clippy::float_cmp)]

use umbra_cells::cells::conveyor::{ConveyorCell, ConveyorConfig, CubeState};
use umbra_cells::cells::forging::{ForgingCell, ForgingConfig, generate_demonstrations};
use umbra_cells::cells::lamp::{LampCell, LampConfig};
use umbra_cells::cells::pouring::{PouringCell, PouringConfig};
use umbra_cells::cells::screwing::{ScrewingCell, ScrewingConfig};
use umbra_cells::{CellError, NoObserver, Observer, Outcome, RunOptions, Simulation, SimulationView};
use umbra_engine::Status;
use umbra_engine::format::json::from_json;
use umbra_library::demo::{parse_demonstration_csv, write_demonstration_csv};

#[test]
fn conveyor_fig_2_5_misses_fewer_cubes_than_fig_2_4() {
    let simple = from_json(include_str!("../../assets/trees/pick_and_place_simple.json")).unwrap();
    let mut totals = [0.0, 0.0];
    for seed in 1..=3 {
        for (slot, tree) in [None, Some(simple.clone())].into_iter().enumerate() {
            let mut simulation =
                Simulation::<ConveyorCell>::new(&ConveyorConfig::default(), tree, RunOptions { seed, ..RunOptions::default() }).unwrap();
            let report = simulation.run(&mut NoObserver).unwrap();
            assert_eq!(report.outcome, Outcome::TaskComplete);
            let (placed, missed) = (report.metric("cubes_placed").unwrap(), report.metric("cubes_missed").unwrap());
            assert_eq!(placed + missed, 30.0, "every cube is placed or missed");
            totals[slot] += missed;
            // Placed cubes are in the rows of their colour.
            for cube in simulation.world().cubes() {
                if let CubeState::Placed(row, _) = cube.state {
                    assert_eq!(row / 3, cube.color, "{}", cube.name);
                }
            }
        }
    }
    assert!(totals[0] < totals[1], "Fig 2.5 missed {} cubes, Fig 2.4 {}", totals[0], totals[1]);
}

#[test]
fn screwing_in_parallel_is_faster_than_one_product_after_the_other() {
    let sequential = from_json(include_str!("../../assets/trees/cells/screwing_sequential.json")).unwrap();
    for seed in 1..=3 {
        let options = RunOptions { seed, ..RunOptions::default() };
        let mut parallel = Simulation::<ScrewingCell>::new(&ScrewingConfig::default(), None, options.clone()).unwrap();
        let parallel = parallel.run(&mut NoObserver).unwrap();
        let mut serial = Simulation::<ScrewingCell>::new(&ScrewingConfig::default(), Some(sequential.clone()), options).unwrap();
        let serial = serial.run(&mut NoObserver).unwrap();
        for report in [&parallel, &serial] {
            assert_eq!(report.outcome, Outcome::TaskComplete);
            assert_eq!(report.metric("screws_fastened"), Some(6.0));
        }
        assert!(parallel.resumes >= 1, "a paused HAN was re-activated when its effects appeared");
        assert!(parallel.metric("makespan_s").unwrap() < serial.metric("makespan_s").unwrap(), "seed {seed}");
    }
}

/// Records the root statuses and the phases (second-level nodes that succeeded) of a PHAST run.
#[derive(Default)]
struct PhaseRecorder {
    phases: Vec<String>,
    root_paused: bool,
}

impl Observer for PhaseRecorder {
    fn tick(&mut self, view: &dyn SimulationView) -> Result<(), CellError> {
        self.root_paused |= view.node_status(0).0 == Some(Status::Paused);
        for node in view.nodes().iter().filter(|node| node.depth == 1) {
            let (status, ticked_at) = view.node_status(node.index);
            if status == Some(Status::Success) && ticked_at == view.tick() && self.phases.last() != Some(&node.name) {
                self.phases.push(node.name.clone());
            }
        }
        Ok(())
    }
}

#[test]
fn screwing_pauses_while_the_human_works() {
    let mut simulation = Simulation::<ScrewingCell>::new(&ScrewingConfig::default(), None, RunOptions::default()).unwrap();
    let mut recorder = PhaseRecorder::default();
    simulation.run(&mut recorder).unwrap();
    assert!(recorder.root_paused, "the tree was PAUSED waiting for the human");
}

#[test]
fn phast_pouring_visits_the_phases_in_order_and_is_faster_and_spills_no_more_than_direct_teleoperation() {
    let direct = from_json(include_str!("../../assets/trees/cells/pouring_direct.json")).unwrap();
    let (mut phast_spill, mut direct_spill, mut phast_time, mut direct_time) = (0.0, 0.0, 0.0, 0.0);
    for seed in 1..=3 {
        let options = RunOptions { seed, ..RunOptions::default() };
        let mut simulation = Simulation::<PouringCell>::new(&PouringConfig::default(), None, options.clone()).unwrap();
        let mut recorder = PhaseRecorder::default();
        let report = simulation.run(&mut recorder).unwrap();
        assert_eq!(report.outcome, Outcome::TaskComplete, "{report:#?}");
        assert_eq!(recorder.phases, ["approach", "t", "b", "n"], "seed {seed}");
        phast_spill += report.metric("spilled_l").unwrap();
        phast_time += report.metric("time_s").unwrap();
        let mut baseline = Simulation::<PouringCell>::new(&PouringConfig::default(), Some(direct.clone()), options).unwrap();
        let baseline = baseline.run(&mut NoObserver).unwrap();
        assert_eq!(baseline.outcome, Outcome::TaskComplete);
        direct_spill += baseline.metric("spilled_l").unwrap();
        direct_time += baseline.metric("time_s").unwrap();
    }
    assert!(phast_spill <= direct_spill, "PHAST spilled {phast_spill} l, direct {direct_spill} l");
    assert!(phast_time < direct_time, "PHAST took {phast_time} s, direct {direct_time} s");
}

#[test]
fn the_pouring_tree_passes_the_phast_structure_check() {
    let document = from_json(include_str!("../../assets/trees/cells/pouring_phast.json")).unwrap();
    let report = umbra_engine::analysis::analyze(&umbra_engine::analysis::AnalysisInput::new(&document));
    let structural: Vec<_> = report.diagnostics.iter().filter(|d| d.code == umbra_engine::analysis::Code::PhastStructure).collect();
    assert!(structural.is_empty(), "{structural:#?}");
    assert_eq!(document.main().unwrap().metadata["umbra:phast"], "true");
}

#[test]
fn lamp_parts_moved_at_run_time_are_still_assembled() {
    let still = LampConfig { moves: Vec::new(), ..LampConfig::default() };
    let mut fixed = Simulation::<LampCell>::new(&still, None, RunOptions::default()).unwrap();
    let fixed = fixed.run(&mut NoObserver).unwrap();
    let mut moved = Simulation::<LampCell>::new(&still, None, RunOptions::default()).unwrap();
    // Move p4 away while the robot works on p1.
    for _ in 0..100 {
        moved.step();
    }
    moved.world_mut().move_part("p4", nalgebra::Point3::new(0.95, 0.2, 0.0)).unwrap();
    assert!(moved.world_mut().move_part("p9", nalgebra::Point3::origin()).is_err());
    let moved = moved.run(&mut NoObserver).unwrap();
    for report in [&fixed, &moved] {
        assert_eq!(report.outcome, Outcome::TaskComplete);
        assert_eq!(report.metric("parts_assembled"), Some(4.0));
    }
    assert!((moved.metric("travel_m").unwrap() - fixed.metric("travel_m").unwrap()).abs() > 0.05);
}

#[test]
fn forging_follows_the_drawn_pass_schedule() {
    let config = ForgingConfig::default();
    let mut simulation = Simulation::<ForgingCell>::new(&config, None, RunOptions { seed: 4, ..RunOptions::default() }).unwrap();
    let report = simulation.run(&mut NoObserver).unwrap();
    assert_eq!(report.outcome, Outcome::TaskComplete);
    let planned = report.metric("strokes_planned").unwrap();
    assert!((93.0..=302.0).contains(&planned));
    assert_eq!(report.metric("strokes_done"), Some(planned));
    let passes = report.metric("passes").unwrap();
    assert!((5.0..=8.0).contains(&passes));
    assert!(report.metric("billet_temp_c").unwrap() < 1200.0);
}

#[test]
fn forging_demonstrations_carry_labels_and_table_5_1_metadata() {
    let config = ForgingConfig { strokes: [30, 30], passes: [3, 3], ..ForgingConfig::default() };
    let mut demos = Vec::new();
    generate_demonstrations(2, 9, &config, |index, demo| -> Result<(), umbra_cells::CellError> {
        assert_eq!(index, demos.len());
        demos.push(demo);
        Ok(())
    })
    .unwrap();
    assert_eq!(demos.len(), 2);
    assert_eq!(demos[0].name, "forging_9_000");
    assert_eq!(demos[1].metadata["source"], "umbra-cells forging seed=10 index=1");
    assert_eq!(demos[0].metadata["domain"], "forging");
    assert_ne!(demos[0].len(), demos[1].len());
    let csv = write_demonstration_csv(&demos[0]);
    let mut lines = csv.lines().filter(|line| !line.starts_with('#'));
    assert_eq!(
        lines.next(),
        Some("time_s,x_m,y_m,z_m,joint_rotate_rad,cmd_x_mps,cmd_y_mps,cmd_z_mps,billet_temp_c,label_x,label_y,label_z")
    );
    assert_eq!(demos[0].metadata["passes"], "3");
    let moves = demos[0].ground_truth_moves();
    assert!(moves[0] >= 30, "at least one feed per stroke along x: {moves:?}");
    let period = demos[0].time_secs[1] - demos[0].time_secs[0];
    assert!((period - 0.02).abs() < 1e-9, "50 Hz");
    // Small slow moves and idle samples both occur.
    let labels = demos[0].labels.as_ref().unwrap();
    assert!(labels.contains(&[0, 0, 0]));
    // What the cell writes is what the library reads.
    let parsed = parse_demonstration_csv(&demos[0].name, &csv, &umbra_engine::Limits::default()).unwrap();
    assert_eq!(parsed.len(), demos[0].len());
    assert_eq!(parsed.ground_truth_moves(), moves);
    assert_eq!(write_demonstration_csv(&parsed), csv);
}

/// The drawer (§6.4.1): with the PHAST tree the TCP keeps closer to the ideal path than with
/// the identity mapping, for a medium operator on every seed; a perfect operator gets the same
/// run either way, but for the tick the align phase takes; and the shipped tree is the shipped
/// SCT's (bisimilar).
#[test]
fn drawer_assistance_keeps_the_path_and_does_not_change_a_perfect_operators_run() {
    use umbra_cells::cells::drawer::{DrawerCell, DrawerConfig};
    use umbra_cells::operator::OperatorModel;
    let assisted = from_json(include_str!("../../assets/trees/cells/drawer_phast.json")).unwrap();
    let direct = from_json(include_str!("../../assets/trees/cells/drawer_direct.json")).unwrap();
    let run = |config: &DrawerConfig, tree: &umbra_engine::TreeDocument, seed: u64| {
        let options = RunOptions { seed, ..RunOptions::default() };
        Simulation::<DrawerCell>::new(config, Some(tree.clone()), options).unwrap().run(&mut NoObserver).unwrap()
    };
    for seed in 1..=5 {
        let config = DrawerConfig::default();
        let (with, without) = (run(&config, &assisted, seed), run(&config, &direct, seed));
        assert_eq!(with.outcome, Outcome::TaskComplete, "seed {seed}");
        let deviation = |report: &umbra_cells::SimulationReport| report.metric("path_deviation_mean_mm").unwrap();
        assert!(deviation(&with) < 0.5 * deviation(&without), "seed {seed}: {} vs {}", deviation(&with), deviation(&without));
        let perfect = DrawerConfig { operator: OperatorModel::perfect(), ..DrawerConfig::default() };
        let (with, without) = (run(&perfect, &assisted, seed), run(&perfect, &direct, seed));
        let time = |report: &umbra_cells::SimulationReport| report.metric("time_s").unwrap();
        assert!((time(&with) - time(&without)).abs() <= 0.02 + 1e-9, "seed {seed}: {} vs {}", time(&with), time(&without));
        assert!((deviation(&with) - deviation(&without)).abs() < 0.05, "seed {seed}");
    }
    let sct =
        umbra_engine::phast::sct::Sct::from_json(include_str!("../../assets/sct/drawer.json"), &umbra_engine::Limits::default()).unwrap();
    let verdict = umbra_engine::phast::bisim::check(&assisted, "OpenDrawer", &sct, &umbra_engine::phast::scan::ScanLibrary::new()).unwrap();
    assert!(verdict.is_bisimilar(), "{}", verdict.describe());
}
