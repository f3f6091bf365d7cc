//! The first start's content: the example PDDL domains and problems, the example trees and
//! every cell's reference tree (the assets, compiled into the binary), and a node library
//! learned from six demonstrations of the forging cell (seeds 1–6, learned at start-up with the
//! default parameters) together with those demonstrations — all published as the local
//! organisation through the store's own routes (so every body passes the publish checks), in
//! version 1.0.0, public.

use anyhow::{Context as _, Result, bail};
use axum::http::StatusCode;
use umbra_cells::cells::forging::{ForgingConfig, generate_demonstrations};
use umbra_library::demo::{AnyDemonstration, write_demonstration_csv};
use umbra_library::pipeline::{LearnParams, learn_library};
use umbra_store::api::{DependencyRequest, PublishRequest};
use umbra_store::{ArtifactKind, DependencyRole, Policy, VersionRef, Visibility};

use crate::{LOCAL_ORG, Served};

/// The version everything is seeded as.
const VERSION: &str = "1.0.0";

/// How many forging demonstrations the seeded library is learned from.
const FORGING_DEMONSTRATIONS: usize = 6;

/// `(name, kind, body, description, dependencies as (name, role))`.
type Example = (&'static str, ArtifactKind, &'static str, &'static str, &'static [(&'static str, DependencyRole)]);

const LAMP: &[(&str, DependencyRole)] = &[("lamp", DependencyRole::Domain), ("lamp-problem", DependencyRole::Problem)];
const SCREWING: &[(&str, DependencyRole)] = &[("screwing", DependencyRole::Domain), ("screwing-problem", DependencyRole::Problem)];
const SCREWING_CELL: &[(&str, DependencyRole)] =
    &[("screwing", DependencyRole::Domain), ("screwing-cell-problem", DependencyRole::Problem)];

/// The examples, dependencies first.
const EXAMPLES: &[Example] = &[
    ("lamp", ArtifactKind::Domain, include_str!("../../assets/domains/lamp.pddl"), "Desk-lamp assembly (thesis §6.2.5)", &[]),
    ("lamp-problem", ArtifactKind::Problem, include_str!("../../assets/domains/lamp_problem.pddl"), "Parts P1–P4 at l1–l4", &[]),
    ("screwing", ArtifactKind::Domain, include_str!("../../assets/domains/screwing.pddl"), "Human–robot screwing (thesis §6.3.5)", &[]),
    (
        "screwing-problem",
        ArtifactKind::Problem,
        include_str!("../../assets/domains/screwing_problem.pddl"),
        "Four screws to place and fasten",
        &[],
    ),
    (
        "screwing-cell-problem",
        ArtifactKind::Problem,
        include_str!("../../assets/cells/screwing_problem.pddl"),
        "The screwing cell's two products",
        &[],
    ),
    ("lamp-assembly", ArtifactKind::Tree, include_str!("../../assets/trees/lamp_assembly.json"), "Assembles the desk lamp", LAMP),
    (
        "screwing-han",
        ArtifactKind::Tree,
        include_str!("../../assets/trees/screwing_han.json"),
        "Fastens the screws a human places (HAN, PAUSED)",
        SCREWING,
    ),
    (
        "pick-and-place-simple",
        ArtifactKind::Tree,
        include_str!("../../assets/trees/pick_and_place_simple.json"),
        "Thesis Fig 2.4: a simple pick and place",
        &[],
    ),
    (
        "pick-and-place-reactive",
        ArtifactKind::Tree,
        include_str!("../../assets/trees/pick_and_place_reactive.json"),
        "Thesis Fig 2.5: a reactive pick and place",
        &[],
    ),
    ("conveyor", ArtifactKind::Tree, include_str!("../../assets/trees/cells/conveyor.json"), "The conveyor cell's reference tree", &[]),
    (
        "nut-bolt-cbfbt",
        ArtifactKind::Tree,
        include_str!("../../assets/trees/cells/nut_bolt_cbfbt.json"),
        "Nut-and-bolt assembly with CBF safety nodes",
        &[],
    ),
    ("pouring-phast", ArtifactKind::Tree, include_str!("../../assets/trees/cells/pouring_phast.json"), "PHAST shared-control pouring", &[]),
    ("forging", ArtifactKind::Tree, include_str!("../../assets/trees/cells/forging.json"), "The forging cell's reference tree", &[]),
    ("lamp-cell", ArtifactKind::Tree, include_str!("../../assets/trees/cells/lamp.json"), "The lamp cell's reference tree", LAMP),
    (
        "screwing-parallel",
        ArtifactKind::Tree,
        include_str!("../../assets/trees/cells/screwing_parallel.json"),
        "Screwing with the human in parallel",
        SCREWING_CELL,
    ),
];

/// Publishes the examples, then learns and publishes the forging library. An example that
/// fails is reported and skipped; the error names every one that failed.
pub async fn seed(served: &Served) -> Result<()> {
    let mut failed = Vec::new();
    for (name, kind, body, description, dependencies) in EXAMPLES {
        let dependencies = dependencies
            .iter()
            .map(|(dependency, role)| DependencyRequest {
                reference: format!("{LOCAL_ORG}/{dependency}@={VERSION}"),
                role: *role,
                file: None,
            })
            .collect();
        if let Err(error) = publish(served, name, *kind, body.as_bytes().to_vec(), description, dependencies, Vec::new()).await {
            failed.push(format!("{error:#}"));
        }
    }
    if let Err(error) = seed_forging_library(served).await {
        failed.push(format!("{error:#}"));
    }
    if failed.is_empty() { Ok(()) } else { bail!("{}", failed.join("; ")) }
}

/// Learns the forging library and publishes it with the demonstrations it was learned from.
async fn seed_forging_library(served: &Served) -> Result<()> {
    let (demonstrations, library) = tokio::task::spawn_blocking(learn_forging_library).await.context("the learning thread failed")??;
    let mut learned_from = Vec::new();
    for (index, csv) in demonstrations.into_iter().enumerate() {
        let name = format!("forging-demo-{}", index + 1);
        let description = format!("Forging-cell teleoperation demonstration, seed {}", index + 1);
        publish(served, &name, ArtifactKind::Demonstrations, csv.into_bytes(), &description, Vec::new(), Vec::new()).await?;
        learned_from.push(format!("{LOCAL_ORG}/{name}@{VERSION}"));
    }
    let description = format!("Node library learned from {FORGING_DEMONSTRATIONS} forging-cell demonstrations (thesis ch. 5)");
    publish(served, "forging-library", ArtifactKind::Library, library.into_bytes(), &description, Vec::new(), learned_from).await
}

/// Six forging demonstrations (CSV) and the library learned from them (JSON).
fn learn_forging_library() -> Result<(Vec<String>, String)> {
    let mut demonstrations = Vec::new();
    generate_demonstrations(FORGING_DEMONSTRATIONS, 1, &ForgingConfig::default(), |_, demonstration| -> Result<()> {
        demonstrations.push(demonstration);
        Ok(())
    })?;
    let csv = demonstrations.iter().map(write_demonstration_csv).collect();
    let any: Vec<AnyDemonstration> = demonstrations.into_iter().map(AnyDemonstration::Trajectory).collect();
    let outcome = learn_library(&any, &LearnParams::default(), &mut |_| {})?;
    Ok((csv, outcome.library.to_json()))
}

async fn publish(
    served: &Served,
    name: &str,
    kind: ArtifactKind,
    body: Vec<u8>,
    description: &str,
    dependencies: Vec<DependencyRequest>,
    learned_from: Vec<String>,
) -> Result<()> {
    let request = PublishRequest {
        kind,
        digest: String::new(),
        description: description.to_owned(),
        tags: vec!["example".to_owned()],
        licence: Some("MIT OR Apache-2.0".to_owned()),
        dependencies,
        derived_from: Vec::new(),
        learned_from,
        produced_by: Some(format!("umbra {} serve (seed)", env!("CARGO_PKG_VERSION"))),
        parameters: std::collections::BTreeMap::new(),
        policy: Some(Policy { visibility: Visibility::Public, ..Policy::default() }),
    };
    let target: VersionRef = format!("{LOCAL_ORG}/{name}@{VERSION}").parse()?;
    let published = served.publish_to_store(&target, body, request).await?;
    let status = published.status();
    if status != StatusCode::CREATED && status != StatusCode::OK {
        let bytes = axum::body::to_bytes(published.into_body(), 1 << 20).await.unwrap_or_default();
        bail!("publishing {LOCAL_ORG}/{name}@{VERSION}: {status} {}", String::from_utf8_lossy(&bytes));
    }
    Ok(())
}
