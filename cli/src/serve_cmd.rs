//! `umbra serve`: the studio, the World Wide Lab store and simulation runs in the rerun web
//! viewer, from one process and one URL (`umbra_serve`).

use std::net::SocketAddr;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Result, bail};
use clap::Args;
use umbra_engine::Limits;
use umbra_serve::monitors::{AllowList, MonitorLimits};
use umbra_serve::{RunLimits, ServeOptions};
use umbra_store_server::{BlobLocation, Location};

/// Arguments of `umbra serve`.
#[derive(Args)]
pub struct ServeArgs {
    /// Where to listen; keep it on loopback unless a proxy with TLS is in front.
    #[arg(long, default_value = "127.0.0.1:8080")]
    addr: SocketAddr,
    /// The studio's web build (`trunk build --release` writes `dist/`).
    #[arg(long, default_value = "dist")]
    dist: PathBuf,
    /// Local state: the owner token, run recordings, and the embedded store (SQLite and blobs)
    /// unless --database is given.
    #[arg(long, default_value = "umbra-data")]
    data: PathBuf,
    /// The store's PostgreSQL URL instead of the embedded store (with --blobs).
    #[arg(long, requires = "blobs")]
    database: Option<String>,
    /// The store's shared blobs with --database: a directory, or `s3://bucket[/prefix]`.
    #[arg(long, requires = "database")]
    blobs: Option<String>,
    /// Open the studio in the default browser.
    #[arg(long)]
    open: bool,
    /// Do not seed a new store with the examples and the learned forging library.
    #[arg(long)]
    no_seed: bool,
    /// The most ticks one run may ask for.
    #[arg(long, default_value_t = RunLimits::default().max_ticks)]
    max_run_ticks: u64,
    /// Runs ticking at once.
    #[arg(long, default_value_t = RunLimits::default().concurrent)]
    max_runs: usize,
    /// Hosts whose BehaviorTree.CPP processes the studio may attach to (their Groot2
    /// publishers): an address or network per flag (`--monitor-allow 10.20.0.0/16`). Loopback
    /// only when not given.
    #[arg(long, value_name = "ADDRESS[/PREFIX]")]
    monitor_allow: Vec<String>,
}

/// Runs `umbra serve`.
pub fn run(args: &ServeArgs, limits: &Limits) -> Result<ExitCode> {
    if args.max_runs == 0 {
        bail!("--max-runs must be at least 1");
    }
    let allow = if args.monitor_allow.is_empty() {
        AllowList::default()
    } else {
        AllowList::parse(args.monitor_allow.iter().map(String::as_str)).map_err(|error| anyhow::anyhow!("--monitor-allow: {error}"))?
    };
    let started = std::time::Instant::now();
    let store = match (&args.database, &args.blobs) {
        (Some(url), Some(blobs)) => Some(Location::Database { url: url.clone(), blobs: BlobLocation::parse(blobs) }),
        _ => None,
    };
    let options = ServeOptions {
        addr: args.addr,
        dist: args.dist.clone(),
        data: args.data.clone(),
        store,
        runs: RunLimits { max_ticks: args.max_run_ticks, concurrent: args.max_runs, engine: *limits, ..RunLimits::default() },
        seed_examples: !args.no_seed,
        monitors: MonitorLimits { allow, ..MonitorLimits::default() },
    };
    let (open, seeding) = (args.open, !args.no_seed);
    tokio::runtime::Builder::new_multi_thread().enable_all().build()?.block_on(umbra_serve::serve(options, |ready| {
        #[allow(clippy::print_stderr, reason = "the server's one announcement")]
        {
            eprintln!("umbra serve: Umbra Studio at {} (ready in {} ms)", ready.url, started.elapsed().as_millis());
            eprintln!("umbra serve: local owner token {}", ready.token);
            if ready.created && seeding {
                eprintln!("umbra serve: a new store; seeding it with the examples and a library learned from the forging cell");
            }
        }
        if open {
            open_browser(&ready.url);
        }
    }))?;
    Ok(ExitCode::SUCCESS)
}

/// Opens `url` with the desktop's opener, if there is one (nothing happens otherwise).
fn open_browser(url: &str) {
    let opener = if cfg!(target_os = "macos") { "open" } else { "xdg-open" };
    let _ = std::process::Command::new(opener).arg(url).stdout(std::process::Stdio::null()).stderr(std::process::Stdio::null()).spawn();
}
