//! Streaming to rerun: an in-memory recording is decoded and its entities counted; a saved
//! `.rrd` file is written.
#![allow(clippy::unwrap_used)]

use umbra_cells::{RunOptions, find_cell};
use umbra_rerun::{RecordingSummary, RerunStreamer, Sink, open, open_memory};

fn record(cell: &str, ticks: u64) -> (RecordingSummary, usize, u64) {
    record_tree(cell, None, ticks)
}

fn record_tree(cell: &str, tree: Option<umbra_engine::TreeDocument>, ticks: u64) -> (RecordingSummary, usize, u64) {
    let entry = find_cell(cell).unwrap();
    let mut simulation = entry.build(None, tree, RunOptions { seed: 1, max_ticks: Some(ticks), ..RunOptions::default() }).unwrap();
    let nodes = simulation.view().nodes().len();
    let (stream, storage) = open_memory(cell, 1).unwrap();
    let mut streamer = RerunStreamer::new(stream);
    let report = simulation.run(&mut streamer).unwrap();
    drop(streamer);
    (RecordingSummary::from_messages(&storage.take()), nodes, report.ticks)
}

#[test]
fn a_conveyor_recording_has_the_scene_the_tree_and_the_plots() {
    let (summary, nodes, ticks) = record("conveyor", 300);
    assert_eq!(summary.undecodable, 0);
    assert!(summary.blueprint_messages > 0, "the blueprint was sent");
    // The end effector: one pose per tick and its trail.
    let tcp = &summary.entities["/world/robot/tcp"];
    assert!(summary.has_archetype("/world/robot/tcp", "Transform3D"));
    assert!(summary.has_archetype("/world/robot/tcp", "TransformAxes3D"));
    assert_eq!(tcp.rows, 2 * ticks as usize, "Transform3D and TransformAxes3D each tick");
    assert!(tcp.timelines.contains("tick") && tcp.timelines.contains("sim_time"));
    assert!(summary.has_archetype("/world/robot/trail", "LineStrips3D"));
    // Static scene and objects with colours.
    assert!(summary.has_archetype("/world/static/source_belt", "Boxes3D"));
    assert!(summary.entities["/world/static/source_belt"].timelines.is_empty(), "static");
    let cubes: Vec<_> = summary.under("/world/objects/cube_").collect();
    assert!(!cubes.is_empty());
    assert!(cubes.iter().all(|(path, _)| summary.has_archetype(path, "Boxes3D:colors")));
    // The tree: graph with edges, one status lane per node instance.
    assert!(summary.has_archetype("/tree/graph", "GraphNodes"));
    assert!(summary.has_archetype("/tree/graph", "GraphEdges"));
    let lanes: Vec<_> = summary.under("/tree/status/").collect();
    assert_eq!(lanes.len(), nodes);
    assert!(lanes.iter().all(|(path, _)| summary.has_archetype(path, "StateConfiguration")));
    assert!(lanes.iter().any(|(path, _)| summary.has_archetype(path, "StateChange")));
    assert!(summary.has_archetype("/tree/status/00_pick_and_place", "StateChange"));
    // Log, metrics (one row per tick), signals.
    assert!(summary.has_archetype("/log/events", "TextLog"));
    assert!(summary.entities["/log/events"].rows > 10);
    assert_eq!(summary.entities["/metrics/cubes_placed"].rows, ticks as usize);
    assert!(summary.has_archetype("/metrics/cubes_placed", "Scalars"));
    assert!(summary.has_archetype("/signals/tcp_speed_m_per_s", "Scalars"));
}

#[test]
fn a_lamp_recording_logs_the_dynamic_sequences_order_when_it_changes() {
    let tree = umbra_cells::cells::lamp_designs::dynamic().unwrap();
    let (summary, _, _) = record_tree("lamp", Some(tree), 2_000);
    assert!(summary.has_archetype("/log/dsn/00", "TextLog"));
    // Chosen on entry and after each of the first three parts (the last has nothing to order),
    // and once more when the fourth finishes and the order empties.
    let rows = summary.entities["/log/dsn/00"].rows;
    assert!((4..=5).contains(&rows), "{rows} order changes logged");
}

#[test]
fn a_screwing_recording_logs_what_the_tree_waits_for_from_the_human() {
    let (summary, _, _) = record("screwing", 600);
    assert!(summary.has_archetype("/log/humans", "TextLog"));
    assert!(summary.entities["/log/humans"].rows >= 2, "a wait and its end are logged");
}

#[test]
fn a_dispatched_recording_has_a_lane_per_tree_and_the_dispatchers_log() {
    let entry = find_cell("screwing").unwrap();
    let trees = umbra_cells::cells::screwing_designs::han_trees().unwrap();
    let (stream, storage) = open_memory("screwing", 1).unwrap();
    let mut streamer = umbra_rerun::dispatch::DispatchStreamer::new(stream);
    let run = entry.dispatch(None, 1, &trees, None, &umbra_engine::Limits::default(), &mut |view| streamer.observe(view)).unwrap();
    drop(streamer);
    assert!(run.done);
    let summary = RecordingSummary::from_messages(&storage.take());
    assert_eq!(summary.undecodable, 0);
    for lane in ["/dispatcher/trees/lamp", "/dispatcher/trees/gearbox"] {
        assert!(summary.has_archetype(lane, "StateConfiguration"), "{lane}");
        assert!(summary.entities[lane].rows >= 4, "{lane}: running, paused, ready again, finished");
    }
    assert!(summary.entities["/log/dispatcher"].rows >= 6, "pauses, resumes, waits and finishes are logged");
    assert!(summary.has_archetype("/world/robot/tcp", "Transform3D"), "the cell's scene");
}

#[test]
fn a_nut_bolt_recording_plots_each_cbf_with_its_boundary() {
    let (summary, _, ticks) = record("nut_bolt", 400);
    let h: Vec<_> = summary.under("/safety/").filter(|(path, _)| path.ends_with("/h")).collect();
    assert_eq!(
        h.len(),
        3,
        "separation, gripper torque and joint torque: {:?}",
        summary.under("/safety/").map(|(p, _)| p).collect::<Vec<_>>()
    );
    for (path, entity) in &h {
        assert!(entity.components.iter().any(|c| c.contains("Scalars")), "{path}");
        let boundary = path.replace("/h", "/boundary");
        assert!(summary.entities.contains_key(&boundary), "{boundary}");
    }
    // The separation CBF is ticked every tick (plus its static series style).
    let separation = h.iter().find(|(path, _)| path.contains("separation")).unwrap();
    assert_eq!(separation.1.rows, ticks as usize + 1);
    assert!(summary.has_archetype("/world/human/hand", "Points3D"));
}

#[test]
fn a_saved_recording_is_an_rrd_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("lamp.rrd");
    let entry = find_cell("lamp").unwrap();
    let mut simulation = entry.build(None, None, RunOptions { max_ticks: Some(50), ..RunOptions::default() }).unwrap();
    let mut streamer = RerunStreamer::new(open(&Sink::Save(path.clone()), "lamp", 1).unwrap());
    simulation.run(&mut streamer).unwrap();
    drop(streamer);
    let bytes = std::fs::read(&path).unwrap();
    assert!(bytes.len() > 1000);
    assert_eq!(&bytes[..4], b"RRF2", "rerun's file magic");
}
