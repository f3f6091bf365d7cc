//! `umbra tree …`: convert, show and run tree documents.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context as _, Result, bail};
use clap::{Subcommand, ValueEnum};
use umbra_engine::exec::script::Script;
use umbra_engine::exec::{BehaviorRegistry, Executor};
use umbra_engine::format::TreeFormat;
use umbra_engine::{KnowledgeBase, Limits, NodeId, Tree, TreeDocument};

use crate::files::{load_kb, read_text, read_tree, write_tree};

/// `umbra tree` subcommands.
#[derive(Subcommand)]
pub enum TreeCommand {
    /// Convert between Umbra JSON and BehaviorTree.CPP XML (by file extension).
    Convert {
        /// Input document (`.json` or `.xml`).
        input: PathBuf,
        /// Output document (`.json` or `.xml`).
        output: PathBuf,
    },
    /// Rewrite a BehaviorTree.CPP XML file (3 or 4) as BehaviorTree.CPP 4 in Umbra's layout.
    /// `convert` and the studio keep a file's own form (format version, spelling, comments);
    /// this is the explicit conversion. Prints what it changes.
    Upgrade {
        /// The BT.CPP XML file.
        input: PathBuf,
        /// Where to write the upgraded file (`.xml`); without it, the XML goes to stdout.
        #[arg(short, long)]
        output: Option<PathBuf>,
    },
    /// Print a BehaviorTree.CPP run log (`.btlog`, written by its FileLogger2): the logged
    /// tree's nodes and every status transition with its time.
    Log {
        /// The `.btlog` file.
        file: PathBuf,
        /// Output format: one line per transition, or one JSON object per transition.
        #[arg(long, value_enum, default_value_t = RunFormat::Text)]
        format: RunFormat,
    },
    /// Print the trees of a document as indented text.
    Show {
        /// The document (`.json` or `.xml`).
        file: PathBuf,
    },
    /// Tick a tree against a knowledge base with scripted leaf outcomes.
    Run {
        /// The document (`.json` or `.xml`).
        file: PathBuf,
        /// Knowledge-base JSON file with the initial state (default: empty).
        #[arg(long)]
        kb: Option<PathBuf>,
        /// Script JSON file with leaf outcomes and KB events (default: every action succeeds
        /// when its model's preconditions hold).
        #[arg(long)]
        script: Option<PathBuf>,
        /// Number of ticks.
        #[arg(long, default_value_t = 10)]
        ticks: u64,
        /// Milliseconds each tick lasts on the clock that `Sleep`, `Delay` and `Timeout` measure.
        #[arg(long, default_value_t = 1)]
        tick_msec: u64,
        /// The tree to run (default: the document's main tree).
        #[arg(long)]
        tree: Option<String>,
        /// Output format.
        #[arg(long, value_enum, default_value_t = RunFormat::Text)]
        format: RunFormat,
        /// Print the knowledge base after the last tick.
        #[arg(long)]
        show_kb: bool,
        /// Publish the run with BehaviorTree.CPP's Groot2 protocol on this address (and the port
        /// after it), as `Groot2Publisher` does, so Groot2 or `umbra serve` can watch it; the
        /// run then ticks in real time, --tick-msec apart.
        #[arg(long, value_name = "HOST:PORT")]
        publish: Option<std::net::SocketAddr>,
        /// With --publish: keep serving this long after the last tick.
        #[arg(long, default_value_t = 5, requires = "publish")]
        linger_secs: u64,
    },
}

/// How `umbra tree run` prints ticks.
#[derive(Clone, Copy, ValueEnum)]
pub enum RunFormat {
    /// One line per tick: the root status and every node ticked.
    Text,
    /// One JSON object per tick (JSON lines).
    Json,
}

/// Runs a `tree` subcommand.
pub fn run(command: TreeCommand, limits: &Limits) -> Result<ExitCode> {
    let mut out = std::io::stdout().lock();
    match command {
        TreeCommand::Convert { input, output } => {
            if input == output {
                bail!("input and output are the same file ({}); refusing to overwrite it", input.display());
            }
            let loaded = read_tree(&input, limits)?;
            report_warnings(&loaded.warnings);
            write_tree(&loaded.document, &output, limits)?;
            writeln!(out, "wrote {} ({} trees, {} nodes)", output.display(), loaded.document.trees.len(), loaded.document.node_count())?;
        }
        TreeCommand::Upgrade { input, output } => {
            for path in std::iter::once(&input).chain(&output) {
                if !matches!(umbra_files::tree_format(path)?, TreeFormat::BtCppXml) {
                    bail!("{}: `umbra tree upgrade` reads and writes BehaviorTree.CPP XML (`.xml`)", path.display());
                }
            }
            if output.as_ref().is_some_and(|output| *output == input) {
                bail!("input and output are the same file ({}); write the upgrade elsewhere and compare", input.display());
            }
            let loaded = read_tree(&input, limits)?;
            report_warnings(&loaded.warnings);
            let (upgraded, notes) = umbra_engine::format::btcpp::upgrade(&loaded.document);
            #[allow(clippy::print_stderr)]
            for note in &notes {
                eprintln!("{}: {note}", input.display());
            }
            match output {
                Some(output) => {
                    write_tree(&upgraded, &output, limits)?;
                    writeln!(out, "wrote {} ({} kinds of change)", output.display(), notes.len())?;
                }
                None => out.write_all(umbra_engine::format::btcpp::export_xml(&upgraded, limits)?.as_bytes())?,
            }
        }
        TreeCommand::Log { file, format } => {
            let bytes = umbra_files::read_bytes(&file, limits)?;
            let log = umbra_engine::format::btlog::read_btlog(&bytes, limits).with_context(|| format!("{}", file.display()))?;
            write_btlog(&mut out, &log, format)?;
        }
        TreeCommand::Show { file } => {
            let loaded = read_tree(&file, limits)?;
            report_warnings(&loaded.warnings);
            out.write_all(render_document(&loaded.document).as_bytes())?;
        }
        TreeCommand::Run { file, kb, script, ticks, tick_msec, tree, format, show_kb, publish, linger_secs } => {
            let loaded = read_tree(&file, limits)?;
            report_warnings(&loaded.warnings);
            let mut kb = match kb {
                Some(path) => load_kb(&path, limits)?,
                None => KnowledgeBase::new(),
            };
            let script = match script {
                Some(path) => Script::from_json(&read_text(&path, limits)?).with_context(|| format!("{}", path.display()))?,
                None => Script::default(),
            };
            let document = &loaded.document;
            let name = tree
                .or_else(|| document.main_tree_name().map(str::to_owned))
                .context("the document names no main tree; pass --tree NAME")?;
            let mut registry = BehaviorRegistry::new();
            script.install(&mut registry);
            let mut executor = Executor::for_tree(document, &name, &[], &registry, &mut kb, limits)?;
            executor.set_tick_period_msec(tick_msec);
            if matches!(format, RunFormat::Json) {
                executor.record_trace();
            }
            let published = match publish {
                Some(address) => Some(crate::publish::start(document, &executor, address, limits)?),
                None => None,
            };
            for tick in 1..=ticks {
                script.apply_events(tick, &mut kb).with_context(|| format!("script event at tick {tick}"))?;
                let status = executor.tick_kb(&mut kb);
                if let Some(published) = &published {
                    published.after_tick(&executor, &name);
                }
                let line = match format {
                    RunFormat::Text => tick_line_text(document, &mut executor, tick, status),
                    RunFormat::Json => tick_line_json(&mut executor, tick, status),
                };
                writeln!(out, "{line}")?;
                if published.is_some() {
                    out.flush()?;
                    std::thread::sleep(std::time::Duration::from_millis(tick_msec));
                }
            }
            if published.is_some() {
                std::thread::sleep(std::time::Duration::from_secs(linger_secs));
            }
            if show_kb {
                writeln!(out, "--- knowledge base after tick {ticks} ---")?;
                out.write_all(kb.describe().as_bytes())?;
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn report_warnings(warnings: &[umbra_engine::format::btcpp::ImportWarning]) {
    for warning in warnings {
        #[allow(clippy::print_stderr)]
        {
            eprintln!("{warning}");
        }
    }
}

/// The indented rendering of every tree (main tree first).
pub fn render_document(document: &TreeDocument) -> String {
    let mut text = String::new();
    if let Some(domain) = &document.domain {
        let _ = writeln!(text, "domain: {domain}");
    }
    if let Some(problem) = &document.problem {
        let _ = writeln!(text, "problem: {problem}");
    }
    let main = document.main_tree_name();
    let mut names: Vec<&String> = document.trees.keys().collect();
    names.sort_by_key(|name| Some(name.as_str()) != main);
    for name in names {
        let tree = &document.trees[name];
        let mut heading = name.clone();
        if Some(name.as_str()) == main {
            heading.push_str(" (main)");
        }
        if let Some(origin) = &tree.origin {
            let _ = write!(heading, " (from {origin})");
        }
        let _ = writeln!(text, "{heading}");
        if let Some(root) = tree.root() {
            render_node(tree, root, &mut text);
        } else {
            let _ = writeln!(text, "  (empty)");
        }
    }
    text
}

/// One line per node, depth first, with box-drawing branches (an explicit stack: trees are as
/// deep as the depth limit allows).
fn render_node(tree: &Tree, root: NodeId, text: &mut String) {
    // (node, the prefix of its line, is it the last child)
    let mut stack: Vec<(NodeId, String, bool)> = vec![(root, String::new(), true)];
    while let Some((id, prefix, last)) = stack.pop() {
        let Some(node) = tree.get(id) else { continue };
        let branch = if last { "└─ " } else { "├─ " };
        let mut line = node.kind.summary();
        if let Some(label) = node.label.as_ref().filter(|label| **label != line) {
            line = format!("{label}: {line}");
        }
        let _ = writeln!(text, "{prefix}{branch}{line}  {id}");
        let child_prefix = format!("{prefix}{}", if last { "   " } else { "│  " });
        let children = node.children();
        for (index, &child) in children.iter().enumerate().rev() {
            stack.push((child, child_prefix.clone(), index + 1 == children.len()));
        }
    }
}

fn tick_line_text(document: &TreeDocument, executor: &mut Executor<()>, tick: u64, status: umbra_engine::Status) -> String {
    let name_of = |instance: &umbra_engine::exec::NodeInstance<'_>| {
        document.tree(instance.tree).and_then(|tree| tree.get(instance.node)).map(umbra_engine::Node::display_name).unwrap_or_default()
    };
    let mut line = format!("tick {tick:>4}  {:<8}", status.to_string());
    for instance in executor.instances().filter(|instance| instance.ticked_at == tick) {
        let letter = instance.status.map_or('-', umbra_engine::Status::letter);
        let _ = write!(line, "  {}{}:{letter}", name_of(&instance), instance.node);
    }
    for error in executor.take_script_errors() {
        if let Some(instance) = executor.instance(error.instance) {
            let _ = write!(
                line,
                "\n           script error in `{}` of {}{}: {}",
                error.script,
                name_of(&instance),
                instance.node,
                error.message
            );
        }
    }
    line
}

/// One tick as JSON: `nodes`, each node the tick reached with its last status, `events`,
/// every return and halt in order (a node ticked twice in one tick, by a Repeat or a wake-up,
/// is there twice; `"status": null` is a halt), `blackboard`, the root blackboard's entries as
/// BT.CPP prints them (`null`: an entry without a value), and `script_errors`, the scripts that
/// failed in the tick (their nodes failed).
fn tick_line_json(executor: &mut Executor<()>, tick: u64, status: umbra_engine::Status) -> String {
    let nodes: Vec<serde_json::Value> = executor
        .instances()
        .filter(|instance| instance.ticked_at == tick)
        .map(|instance| serde_json::json!({ "tree": instance.tree, "id": instance.node, "status": instance.status }))
        .collect();
    let trace = executor.take_trace();
    let events: Vec<serde_json::Value> = trace
        .iter()
        .filter_map(|event| executor.instance(event.instance).map(|instance| (instance, event.status)))
        .map(|(instance, status)| serde_json::json!({ "tree": instance.tree, "id": instance.node, "status": status }))
        .collect();
    let blackboard: serde_json::Map<String, serde_json::Value> = executor
        .blackboard()
        .entries(umbra_engine::blackboard::Blackboard::ROOT)
        .map(|(key, value)| (key.to_owned(), value.map_or(serde_json::Value::Null, |value| value.to_string().into())))
        .collect();
    let script_errors: Vec<serde_json::Value> = executor
        .take_script_errors()
        .into_iter()
        .filter_map(|error| executor.instance(error.instance).map(|instance| (instance, error)))
        .map(|(instance, error)| serde_json::json!({ "tree": instance.tree, "id": instance.node, "script": error.script, "message": error.message }))
        .collect();
    let clock_msec = executor.clock_msec();
    serde_json::json!({ "tick": tick, "clock_msec": clock_msec, "status": status, "nodes": nodes, "events": events, "blackboard": blackboard, "script_errors": script_errors })
        .to_string()
}

/// A `.btlog`'s transitions, one per line (text: time, uid, node, its tree instance and new
/// status; JSON: the same fields).
fn write_btlog(out: &mut impl std::io::Write, log: &umbra_engine::format::btlog::BtLog, format: RunFormat) -> Result<()> {
    if matches!(format, RunFormat::Text) {
        writeln!(
            out,
            "{} nodes, {} transitions, started at {} µs since the epoch",
            log.tree.nodes.len(),
            log.transitions.len(),
            log.start_usec
        )?;
    }
    for transition in &log.transitions {
        let node = log.tree.nodes.get(&transition.uid);
        let status = transition.status.map_or_else(|| "IDLE".to_owned(), |status| status.to_string());
        match format {
            RunFormat::Text => {
                let (kind, name, tree) =
                    node.map_or(("?", "", ""), |node| (node.kind.as_str(), node.name.as_deref().unwrap_or(""), node.tree_path.as_str()));
                let tree = if tree.is_empty() { "main tree".to_owned() } else { format!("in {tree}") };
                let named = if name.is_empty() || name == kind { String::new() } else { format!(" \"{name}\"") };
                #[allow(clippy::cast_precision_loss)]
                let millis = transition.offset_usec as f64 / 1000.0;
                writeln!(out, "{millis:>10.3} ms  #{:<4} {kind}{named} ({tree}) → {status}", transition.uid)?;
            }
            RunFormat::Json => {
                let line = serde_json::json!({
                    "offset_usec": transition.offset_usec,
                    "uid": transition.uid,
                    "node": node.map(|node| &node.kind),
                    "name": node.and_then(|node| node.name.as_ref()),
                    "tree": node.map(|node| &node.tree_path),
                    "status": status,
                });
                writeln!(out, "{line}")?;
            }
        }
    }
    if log.trailing_bytes > 0 {
        #[allow(clippy::print_stderr)]
        {
            eprintln!("the log ends {} bytes into a transition (cut short while it was written)", log.trailing_bytes);
        }
    }
    Ok(())
}
