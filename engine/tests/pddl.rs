//! PDDL: parsing, printing, grounding and plan validation, on the shared IPC/VAL files (skipped
//! with a loud message when `../shared/testdata` is absent) and on hand-made inputs.

#![allow(clippy::unwrap_used, clippy::print_stderr, clippy::missing_panics_doc)]

#[path = "pddl/errors.rs"]
mod errors;
#[path = "pddl/ground.rs"]
mod ground;
#[path = "pddl/plans.rs"]
mod plans;
#[path = "pddl/props.rs"]
mod props;

use std::path::{Path, PathBuf};

use umbra_engine::pddl::{self, Domain, Problem};

#[path = "../../tests/support/shared_testdata.rs"]
mod shared;

const ASSETS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/domains");

/// The shared PDDL directory, or `None` (after a loud message) when it is absent.
pub fn shared_dir() -> Option<PathBuf> {
    shared::shared_testdata("pddl")
}

/// The text of a file.
pub fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The text of `assets/domains/<name>`.
pub fn asset(name: &str) -> String {
    read(&Path::new(ASSETS).join(name))
}

/// Parses a domain or panics with the error.
pub fn domain(text: &str) -> Domain {
    pddl::parse_domain(text).unwrap_or_else(|e| panic!("{e}\n{text}"))
}

/// Parses a problem or panics with the error.
pub fn problem(text: &str) -> Problem {
    pddl::parse_problem(text).unwrap_or_else(|e| panic!("{e}\n{text}"))
}

/// A shared IPC domain and its first instance, by directory under `potassco+pddl-instances`.
pub fn ipc(dir: &Path, year_domain: &str) -> (Domain, Problem) {
    let base = dir.join("potassco+pddl-instances").join(year_domain);
    (domain(&read(&base.join("domain.pddl"))), problem(&read(&base.join("instances/instance-1.pddl"))))
}

/// Every `.pddl` file (and Depots' `pfile1`) under the shared directory, sorted.
fn shared_files(dir: &Path) -> Vec<PathBuf> {
    let mut files = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(current) = stack.pop() {
        for entry in std::fs::read_dir(&current).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "pddl") || path.file_name().is_some_and(|n| n == "pfile1") {
                files.push(path);
            }
        }
    }
    files.sort();
    files
}

#[test]
fn every_shared_file_parses_and_round_trips() {
    let Some(dir) = shared_dir() else { return };
    let mut domains = 0;
    let mut problems = 0;
    for path in shared_files(&dir) {
        let text = read(&path);
        let name = path.display().to_string();
        if name.contains("domainsWithEventsAndProcesses") {
            continue; // PDDL+; see `coffee_is_rejected_as_pddl_plus`
        }
        if text.to_ascii_lowercase().contains("(problem") {
            let parsed = pddl::parse_problem(&text).unwrap_or_else(|e| panic!("{}", e.in_file(&name)));
            let printed = parsed.to_string();
            let again = pddl::parse_problem(&printed).unwrap_or_else(|e| panic!("{name} printed:\n{printed}\n{e}"));
            assert_eq!(again, parsed, "{name} printed:\n{printed}");
            assert_eq!(again.to_string(), printed, "printing is stable");
            problems += 1;
        } else {
            let parsed = pddl::parse_domain(&text).unwrap_or_else(|e| panic!("{}", e.in_file(&name)));
            let printed = parsed.to_string();
            let again = pddl::parse_domain(&printed).unwrap_or_else(|e| panic!("{name} printed:\n{printed}\n{e}"));
            assert_eq!(again, parsed, "{name} printed:\n{printed}");
            assert_eq!(again.to_string(), printed, "printing is stable");
            domains += 1;
        }
    }
    assert_eq!((domains, problems), (14, 14), "13 IPC domains + Depots, each with one instance");
}

#[test]
fn every_shared_problem_fits_its_domain() {
    let Some(dir) = shared_dir() else { return };
    for path in shared_files(&dir) {
        if !path.ends_with("instances/instance-1.pddl") {
            continue;
        }
        let domain_path = path.parent().unwrap().parent().unwrap().join("domain.pddl");
        let domain = domain(&read(&domain_path));
        let text = read(&path);
        let problem = problem(&text);
        pddl::check_problem(&domain, &problem).unwrap_or_else(|e| panic!("{}", e.at(&text).in_file(path.display().to_string())));
    }
}

#[test]
fn coffee_is_rejected_as_pddl_plus() {
    let Some(dir) = shared_dir() else { return };
    let path = dir.join("KCL-Planning+VAL/samples/domainsWithEventsAndProcesses/Coffee/coffeemaking.pddl");
    let error = pddl::parse_domain(&read(&path)).unwrap_err();
    let message = error.to_string();
    assert!(message.contains(pddl::PDDL_PLUS_UNSUPPORTED), "{message}");
    assert!(message.contains("unsupported: PDDL+ processes/events"), "{message}");
    // `:time` on line 2 (the first PDDL+ construct).
    assert_eq!((error.location.line, error.found.as_str()), (2, ":time"), "{message}");
    // Without the requirement, the `(:process …)` section itself is rejected.
    let text = read(&path).replace(" :time\n", "\n");
    let error = pddl::parse_domain(&text).unwrap_err();
    assert!(error.to_string().contains("unsupported: PDDL+ processes/events (`:process`)"), "{error}");
    assert_eq!(error.location.line, 43, "{error}");
}

#[test]
fn example_domains_parse_ground_and_print() {
    let lamp = domain(&asset("lamp.pddl"));
    let lamp_problem = problem(&asset("lamp_problem.pddl"));
    assert_eq!(pddl::parse_domain(&lamp.to_string()).unwrap(), lamp);
    assert_eq!(pddl::parse_problem(&lamp_problem.to_string()).unwrap(), lamp_problem);
    let task = pddl::GroundTask::new(&lamp, &lamp_problem).unwrap();
    // pick and place: every part (4) can reach every location (5).
    assert_eq!(task.actions.len(), 40);
    let screwing = domain(&asset("screwing.pddl"));
    let screwing_problem = problem(&asset("screwing_problem.pddl"));
    assert_eq!(pddl::parse_domain(&screwing.to_string()).unwrap(), screwing);
    let task = pddl::GroundTask::new(&screwing, &screwing_problem).unwrap();
    // fasten: the three screws (the bulb is no screw: static pruning); place-screws: 4³; remove-lamp: 1.
    assert_eq!(task.actions.iter().filter(|a| a.name == "fasten").count(), 3);
    assert_eq!(task.actions.len(), 3 + 64 + 1);
    assert!(task.static_predicates.contains("screw"));
}

#[test]
fn lamp_models_are_thesis_table_6_1() {
    use umbra_engine::ActionModel;
    let lamp = domain(&asset("lamp.pddl"));
    let pick = ActionModel::parse(&["(free)", "(at ?o ?l)"], &["(holding ?o)"], &["(at ?o ?l)", "(free)"]).unwrap();
    let place = ActionModel::parse(&["(holding ?o)"], &["(free)", "(at ?o ?l)"], &["(holding ?o)"]).unwrap();
    assert_eq!(pddl::schema_model(&lamp, "pick").unwrap(), pick);
    assert_eq!(pddl::schema_model(&lamp, "place").unwrap(), place);
    let screwing = domain(&asset("screwing.pddl"));
    let remove = ActionModel::parse(&[], &[], &["(in-place s1)", "(in-place s2)", "(in-place s3)"]).unwrap();
    assert_eq!(pddl::schema_model(&screwing, "remove-lamp").unwrap(), remove);
    let fasten = ActionModel::parse(&["(screw ?s)", "(in-place ?s)"], &["(fastened ?s)"], &[]).unwrap();
    assert_eq!(pddl::schema_model(&screwing, "fasten").unwrap(), fasten);
}
