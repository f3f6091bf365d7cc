//! The inputs each target starts from and is replayed on: seeds taken from `assets/` and the
//! shared test data (read where they are, never copied into the repository), and the committed
//! corpus of each target (`fuzz/corpus/NAME/`: minimized fuzzer findings plus inputs made by
//! Umbra's own tools, and `fuzz/regressions/NAME/`: every crash found).

use std::path::{Path, PathBuf};

/// One input: where it came from (for messages) and its bytes.
pub type Input = (String, Vec<u8>);

/// The repository root.
fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Every file below `dir`, sorted (an absent directory has none).
fn files_below(dir: &Path) -> Vec<PathBuf> {
    let mut found = Vec::new();
    let mut pending = vec![dir.to_owned()];
    while let Some(directory) = pending.pop() {
        let Ok(entries) = std::fs::read_dir(&directory) else { continue };
        for entry in entries.flatten() {
            let path = entry.path();
            if path.is_dir() {
                pending.push(path);
            } else {
                found.push(path);
            }
        }
    }
    found.sort();
    found
}

fn read(paths: impl IntoIterator<Item = PathBuf>) -> Vec<Input> {
    paths.into_iter().filter_map(|path| Some((path.display().to_string(), std::fs::read(&path).ok()?))).collect()
}

fn with_extension(files: Vec<PathBuf>, extensions: &[&str]) -> Vec<PathBuf> {
    files.into_iter().filter(|path| path.extension().and_then(|e| e.to_str()).is_some_and(|e| extensions.contains(&e))).collect()
}

/// PDDL files whose text is `(define (KIND …` (`domain` or `problem`), whatever the spacing.
fn pddl_defining(files: Vec<PathBuf>, kind: &str) -> Vec<PathBuf> {
    let needle = format!("(define({kind}");
    files
        .into_iter()
        .filter(|path| {
            std::fs::read_to_string(path)
                .is_ok_and(|text| text.to_ascii_lowercase().split_whitespace().collect::<String>().contains(&needle))
        })
        .collect()
}

/// Formulas written in the shipped trees (the `formula` of every condition), as seeds of the
/// formula target.
fn formulas_in_assets() -> Vec<Input> {
    let mut formulas = Vec::new();
    for path in with_extension(files_below(&root().join("assets/trees")), &["json"]) {
        let Ok(text) = std::fs::read_to_string(&path) else { continue };
        let Ok(value) = serde_json::from_str::<serde_json::Value>(&text) else { continue };
        let mut pending = vec![&value];
        while let Some(value) = pending.pop() {
            match value {
                serde_json::Value::Object(map) => {
                    if let Some(serde_json::Value::String(formula)) = map.get("formula") {
                        formulas.push((format!("{} formula", path.display()), formula.clone().into_bytes()));
                    }
                    pending.extend(map.values());
                }
                serde_json::Value::Array(items) => pending.extend(items),
                _ => {}
            }
        }
    }
    formulas
}

/// The seeds of target `name` from `assets/` and `shared` (the shared test data directory, when
/// present).
pub fn seed_inputs(name: &str, shared: Option<&Path>) -> Vec<Input> {
    let assets = root().join("assets");
    let shared_files = |sub: &str| shared.map(|dir| files_below(&dir.join(sub))).unwrap_or_default();
    match name {
        "btcpp_xml" => {
            let mut files = with_extension(files_below(&assets.join("trees")), &["xml"]);
            files.extend(shared_files("btcpp").into_iter().filter(|path| path.to_string_lossy().contains(".xml")));
            read(files)
        }
        "tree_json" => read(with_extension(files_below(&assets.join("trees")), &["json"])),
        "fol_formula" => formulas_in_assets(),
        "pddl_domain" | "pddl_problem" => {
            let kind = if name == "pddl_domain" { "domain" } else { "problem" };
            let mut files = with_extension(files_below(&assets.join("domains")), &["pddl"]);
            files.extend(
                shared_files("pddl").into_iter().filter(|path| !path.extension().is_some_and(|e| e == "md" || e == "txt" || e == "plan")),
            );
            read(pddl_defining(files, kind))
        }
        "pddl_plan" => read(with_extension(shared_files("pddl"), &["plan"])),
        "kb_file" => read(with_extension(files_below(&assets.join("kb")), &["json"])),
        _ => Vec::new(),
    }
}

/// The committed corpus and regression inputs of target `name`.
pub fn corpus_inputs(name: &str) -> Vec<Input> {
    let fuzz = root().join("fuzz");
    read(files_below(&fuzz.join("corpus").join(name)).into_iter().chain(files_below(&fuzz.join("regressions").join(name))))
}
