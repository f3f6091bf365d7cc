//! Imported BehaviorTree.CPP trees open readable and fairly judged: every label drawn at 10 px
//! or more when the tree opens, and node types of another runtime reported as information, not
//! errors, until the tree is run.

#![allow(clippy::unwrap_used)]

mod common;

#[path = "../../tests/support/shared_testdata.rs"]
mod shared;

use std::fmt::Write as _;

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use umbra_engine::analysis::{Code, Severity};
use umbra_studio::StudioApp;
use umbra_studio::canvas::LEGIBLE_ZOOM;

/// A navigation tree in the style of a ROS 2 navigation stack (written for this test): 38
/// nodes, most of them node types that only that stack registers.
fn navigation_tree() -> String {
    let mut recoveries = String::new();
    let kinds = ["ClearLocalCostmap", "ClearGlobalCostmap", "Spin", "Wait", "BackUp", "DriveOnHeading"];
    for (index, recovery) in kinds.iter().cycle().take(16).enumerate() {
        let _ = write!(recoveries, "\n          <{recovery} name=\"recovery {index}\" server_timeout=\"10\"/>");
    }
    format!(
        r#"<root BTCPP_format="4" main_tree_to_execute="NavigateWithReplanning">
  <BehaviorTree ID="NavigateWithReplanning">
    <RecoveryNode number_of_retries="6" name="NavigateRecovery">
      <PipelineSequence name="NavigateWithReplanning">
        <ControllerSelector selected_controller="{{selected_controller}}" default_controller="FollowPath" topic_name="controller_selector"/>
        <PlannerSelector selected_planner="{{selected_planner}}" default_planner="GridBased" topic_name="planner_selector"/>
        <RateController hz="1.0">
          <RecoveryNode number_of_retries="1" name="ComputePathToPose">
            <Fallback name="path or clear">
              <ReactiveSequence name="check path">
                <Inverter><GlobalUpdatedGoal/></Inverter>
                <IsPathValid path="{{path}}"/>
              </ReactiveSequence>
              <ComputePathToPose goal="{{goal}}" path="{{path}}" planner_id="{{selected_planner}}"/>
            </Fallback>
            <ClearEntireCostmap name="ClearGlobalCostmap-Context" service_name="global_costmap/clear_entirely_global_costmap"/>
          </RecoveryNode>
        </RateController>
        <RecoveryNode number_of_retries="1" name="FollowPath">
          <FollowPath path="{{path}}" controller_id="{{selected_controller}}"/>
          <ClearEntireCostmap name="ClearLocalCostmap-Context" service_name="local_costmap/clear_entirely_local_costmap"/>
        </RecoveryNode>
      </PipelineSequence>
      <ReactiveFallback name="RecoveryFallback">
        <GoalUpdated/>
        <RoundRobin name="RecoveryActions">{recoveries}
          <Sequence name="clear both">
            <ClearEntireCostmap name="both local" service_name="local_costmap/clear_entirely_local_costmap"/>
            <ClearEntireCostmap name="both global" service_name="global_costmap/clear_entirely_global_costmap"/>
          </Sequence>
        </RoundRobin>
      </ReactiveFallback>
    </RecoveryNode>
  </BehaviorTree>
  <TreeNodesModel>
    <Condition ID="GoalUpdated"/>
    <Condition ID="GlobalUpdatedGoal"/>
    <Condition ID="IsPathValid"><input_port name="path"/></Condition>
    <Control ID="RecoveryNode"><input_port name="number_of_retries"/></Control>
    <Control ID="PipelineSequence"/>
    <Control ID="RoundRobin"/>
    <Decorator ID="RateController"><input_port name="hz"/></Decorator>
  </TreeNodesModel>
</root>
"#
    )
}

/// Opens `text` in a studio that runs against the conveyor cell, settles, and checks what the
/// user sees first: labels at 10 px or more and no error diagnostics.
fn open(name: &str, text: &str) -> Harness<'static, StudioApp> {
    let mut harness = common::harness(StudioApp::new());
    let ctx = harness.ctx.clone();
    harness.state_mut().perform(umbra_studio::actions::Action::PickCell { name: "conveyor".to_owned(), seed: 1 }, &ctx);
    harness.state_mut().open_text(name, text);
    common::settle(&mut harness);
    harness.remove_cursor();
    common::settle(&mut harness);
    let app = harness.state();
    assert!(app.run.cell().is_some(), "{name}: checked against a cell's behaviours");
    assert!(app.canvas.zoom() >= LEGIBLE_ZOOM - 1e-4, "{name}: opened at zoom {}", app.canvas.zoom());
    assert!(app.canvas.label_text_height() >= 10.0 - 1e-3, "{name}: labels {} px high", app.canvas.label_text_height());
    assert!(app.canvas.detailed_last_frame, "{name}: cards with text, not blocks");
    let errors: Vec<String> =
        app.diagnostics.all().iter().filter(|d| d.severity == Severity::Error).map(|d| format!("{:?}: {}", d.code, d.message)).collect();
    assert!(errors.is_empty(), "{name}: {errors:#?}");
    harness
}

#[test]
fn a_wide_navigation_tree_opens_legible_with_other_runtimes_nodes_as_information() {
    let text = navigation_tree();
    let mut harness = open("navigate.xml", &text);
    let app = harness.state();
    assert_eq!(app.editor.current_tree().len(), 38);
    let infos: Vec<Code> = app.diagnostics.all().iter().filter(|d| d.severity == Severity::Info).map(|d| d.code).collect();
    // Undeclared actions of the navigation stack are information; declared node types are not
    // reported, custom controls are (Umbra cannot analyse them).
    assert!(infos.contains(&Code::UnknownBehaviour) && infos.contains(&Code::OpaqueNode), "{infos:?}");
    assert!(
        !app.diagnostics.all().iter().any(|d| d.message.contains("`IsPathValid`") && d.code == Code::UnknownBehaviour),
        "a declared condition is not reported"
    );
    common::snapshot(&mut harness, "import_navigation_tree");
}

/// Opens a file of the shared BehaviorTree.CPP examples and takes its snapshot.
fn shared_example_opens_legible(file: &str, snapshot: &str) {
    let Some(dir) = shared::shared_testdata("btcpp") else { return };
    let text = std::fs::read_to_string(dir.join("BehaviorTree+BehaviorTree.CPP/examples").join(file)).unwrap();
    let mut harness = open(file, &text);
    common::snapshot(&mut harness, snapshot);
}

/// The largest file of the shared BT.CPP data (Groot's how-to, 16 elements).
#[test]
fn the_groot_how_to_opens_legible() {
    shared_example_opens_legible("t11_groot_howto.cpp.xml", "import_t11_groot_howto");
}

/// The second largest (the cross-door example with its subtree, 14 elements).
#[test]
fn the_cross_door_example_opens_legible() {
    shared_example_opens_legible("t05_crossdoor.cpp.xml", "import_t05_crossdoor");
}

/// A node of a type the file's `<TreeNodesModel>` declares: the inspector lists the declared
/// ports (direction, name, value or default), and the analysis checks the node against them.
#[test]
fn declared_ports_are_shown_in_the_inspector_and_checked() {
    let text = r#"<root BTCPP_format="4" main_tree_to_execute="Navigate">
  <BehaviorTree ID="Navigate">
    <Sequence>
      <ComputePathToPose name="plan" goall="{goal}" path="out"/>
      <FollowPath path="{path}" controller_id="FollowPath"/>
    </Sequence>
  </BehaviorTree>
  <TreeNodesModel>
    <Action ID="ComputePathToPose">
      <input_port name="goal" type="geometry_msgs::msg::PoseStamped">Destination to plan to</input_port>
      <input_port name="planner_id" default="GridBased">Mapped name to the planner plugin type to use</input_port>
      <output_port name="path" type="nav_msgs::msg::Path">Path created by ComputePathToPose node</output_port>
    </Action>
    <Action ID="FollowPath">
      <input_port name="path">Path to follow</input_port>
      <input_port name="controller_id" default="FollowPath"/>
    </Action>
  </TreeNodesModel>
</root>
"#;
    let mut harness = open("navigate_ports.xml", text);
    let app = harness.state();
    let declared: Vec<&str> = app.diagnostics.all().iter().filter(|d| d.code == Code::DeclaredPorts).map(|d| d.message.as_str()).collect();
    assert_eq!(declared.len(), 3, "{declared:#?}");
    assert!(declared.iter().all(|message| message.contains("`ComputePathToPose`")), "FollowPath is as declared: {declared:#?}");
    assert!(app.diagnostics.all().iter().filter(|d| d.code == Code::DeclaredPorts).all(|d| d.severity == Severity::Warning));
    let tree = app.editor.current_tree();
    let plan = tree.iter().find(|(_, node)| node.label.as_deref() == Some("plan")).map(|(id, _)| id).unwrap();
    let ctx = harness.ctx.clone();
    harness.state_mut().perform(umbra_studio::actions::Action::Select(plan), &ctx);
    common::settle(&mut harness);
    assert!(harness.query_by_label("→ goal").is_some(), "the declared input port is listed");
    assert!(harness.query_by_label("← path").is_some(), "the declared output port is listed");
    assert!(harness.query_by_label_contains("Other ports (1)").is_some(), "the undeclared `goall` is among the others");
    common::snapshot(&mut harness, "import_declared_ports");
}
