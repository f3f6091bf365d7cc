//! `umbra store …`: run a World Wide Lab store, and publish to, search and pull from one.
//! Thin over `umbra_store_server` (serve, admin) and the HTTP client (everything else).

use std::fmt::Write as _;
use std::io::Write as _;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context as _, Result, bail};
use clap::{Args, Subcommand, ValueEnum};
use umbra_engine::Limits;
use umbra_store::api::{AccessLog, ArtifactInfo, SearchQuery, SearchResponse, artifact_path, version_path};
use umbra_store::names::resolve;
use umbra_store::{ArtifactKind, ArtifactName, ArtifactRequest, Manifest, VersionRef};
use umbra_store_server::{BlobLocation, Location, ServerLimits, Store};

use crate::store_client::{Client, Refused};

/// `umbra store` subcommands.
#[derive(Subcommand)]
pub enum StoreCommand {
    /// Run a store: embedded (`--data DIR`: SQLite and blobs) or at scale (`--database URL --blobs DIR|s3://BUCKET`).
    Serve(ServeArgs),
    /// Administer a store directly (no server needed).
    #[command(subcommand)]
    Admin(AdminCommand),
    /// Save a token for later commands (read from standard input, or --token).
    Login {
        /// The token (default: read a line from standard input).
        #[arg(long)]
        token: Option<String>,
    },
    /// Forget the saved token.
    Logout,
    /// Publish a file as `org/name@VERSION` (the domain, problem and included subtree files a tree names are pushed alongside and pinned).
    Push(crate::store_push::PushArgs),
    /// Pull a version for a purpose (the body, or its interface when that is all you may see).
    Pull(PullArgs),
    /// Search by text, by what behaviours achieve, by use, provenance, kind.
    Search(SearchArgs),
    /// An artifact and its versions, or one version's manifest (`org/name@VERSION`).
    Info {
        /// `org/name` or `org/name@VERSION`.
        artifact: String,
        #[command(flatten)]
        common: Common,
    },
    /// The access log of one of your organisation's artifacts.
    Log {
        /// `org/name`.
        artifact: String,
        #[command(flatten)]
        common: Common,
    },
    /// Yank a version (pinned users still resolve it; search hides it), or --undo.
    Yank {
        /// `org/name@VERSION`.
        version: String,
        /// Restore the version.
        #[arg(long)]
        undo: bool,
        #[command(flatten)]
        common: Common,
    },
}

/// Options of every client command.
#[derive(Args, Clone)]
pub struct Common {
    /// The store's URL (default: $UMBRA_STORE).
    #[arg(long)]
    store: Option<String>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    format: Format,
}

/// Output formats of the read commands.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// Readable lines.
    Text,
    /// The API's JSON.
    Json,
}

/// Arguments of `umbra store serve`.
#[derive(Args)]
pub struct ServeArgs {
    #[command(flatten)]
    location: LocationArgs,
    /// The address to listen on.
    #[arg(long, default_value = "127.0.0.1:8080")]
    addr: SocketAddr,
    /// The largest request body, in bytes.
    #[arg(long, default_value_t = 64 * 1024 * 1024)]
    max_body_bytes: usize,
}

/// Where a store keeps its data.
#[derive(Args, Clone)]
pub struct LocationArgs {
    /// Embedded store: a data directory (created if missing).
    #[arg(long, conflicts_with_all = ["database", "blobs"], required_unless_present = "database")]
    data: Option<PathBuf>,
    /// PostgreSQL URL (`postgres://user@host:port/db`).
    #[arg(long, requires = "blobs")]
    database: Option<String>,
    /// The blobs every replica shares (with --database): a directory, or `s3://bucket[/prefix]`
    /// (credentials, region and endpoint from the `AWS_*` environment variables).
    #[arg(long)]
    blobs: Option<String>,
}

impl LocationArgs {
    fn location(&self) -> Result<Location> {
        match (&self.data, &self.database, &self.blobs) {
            (Some(data), None, None) => Ok(Location::DataDir(data.clone())),
            (None, Some(url), Some(blobs)) => Ok(Location::Database { url: url.clone(), blobs: BlobLocation::parse(blobs) }),
            _ => bail!("give either --data DIR, or --database URL with --blobs DIR|s3://BUCKET[/PREFIX]"),
        }
    }
}

/// `umbra store admin` subcommands.
#[derive(Subcommand)]
pub enum AdminCommand {
    /// Create an organisation; prints its owner's token (shown once).
    CreateOrg {
        /// The organisation's name.
        org: String,
        /// The owner member's name.
        #[arg(long, default_value = "owner")]
        owner: String,
        #[command(flatten)]
        location: LocationArgs,
    },
}

/// Arguments of `umbra store pull`.
#[derive(Args)]
pub struct PullArgs {
    /// `org/name`, `org/name@VERSION` or `org/name@REQ` (`^1`, `1.x`).
    artifact: String,
    /// Why you pull it (the producer's policy may require one).
    #[arg(long)]
    purpose: Option<String>,
    /// Write it here (default: standard output).
    #[arg(long)]
    out: Option<PathBuf>,
    /// The store's URL (default: $UMBRA_STORE).
    #[arg(long)]
    store: Option<String>,
}

/// Arguments of `umbra store search`.
#[derive(Args)]
pub struct SearchArgs {
    /// Words that must occur in the name, description or tags.
    text: Option<String>,
    /// An atom an exposed model adds: `(fastened ?s)`, `(fastened ?s - screw)`.
    #[arg(long)]
    achieves: Option<String>,
    /// An atom an exposed model requires.
    #[arg(long)]
    requires: Option<String>,
    /// An atom an exposed model deletes.
    #[arg(long)]
    deletes: Option<String>,
    /// A dependency: `org/name` or `org/name@REQ`.
    #[arg(long)]
    uses: Option<String>,
    /// Derived from `org/name@VERSION` (or any version of `org/name`).
    #[arg(long)]
    derived_from: Option<String>,
    /// Learned from `org/name@VERSION` (or any version of `org/name`).
    #[arg(long)]
    learned_from: Option<String>,
    /// The artifact kind.
    #[arg(long)]
    kind: Option<ArtifactKind>,
    /// A node kind its trees use (`human_action`, `parallel`, …).
    #[arg(long)]
    node_kind: Option<String>,
    /// An action its trees call.
    #[arg(long)]
    action: Option<String>,
    /// The page (1-based).
    #[arg(long, default_value_t = 1)]
    page: u32,
    /// Results per page (at most 100).
    #[arg(long, default_value_t = 20)]
    per_page: u32,
    #[command(flatten)]
    common: Common,
}

/// Runs `umbra store …`.
pub fn run(command: StoreCommand, limits: &Limits) -> Result<ExitCode> {
    match command {
        StoreCommand::Serve(args) => serve(&args, limits),
        StoreCommand::Admin(AdminCommand::CreateOrg { org, owner, location }) => {
            let location = location.location()?;
            let token = runtime()?.block_on(async {
                let store = Store::open(&location, ServerLimits::default()).await?;
                store.create_org(&org, &owner).await
            })?;
            println_out(&token)
        }
        StoreCommand::Login { token } => login(token),
        StoreCommand::Logout => {
            let path = token_file()?;
            match std::fs::remove_file(&path) {
                Ok(()) => Ok(ExitCode::SUCCESS),
                Err(error) if error.kind() == std::io::ErrorKind::NotFound => Ok(ExitCode::SUCCESS),
                Err(error) => Err(error).with_context(|| format!("cannot remove {}", path.display())),
            }
        }
        StoreCommand::Push(args) => crate::store_push::push(&args, limits),
        StoreCommand::Pull(args) => pull(&args),
        StoreCommand::Search(args) => search(&args),
        StoreCommand::Info { artifact, common } => info(&artifact, &common),
        StoreCommand::Log { artifact, common } => {
            let name: ArtifactName = artifact.parse()?;
            let log: AccessLog = Client::new(common.store.as_deref())?.get(&format!("{}/log", artifact_path(&name)))?.json()?;
            output(&common, &log, || {
                let mut text = String::new();
                for e in &log.entries {
                    let purpose = e.purpose.as_deref().unwrap_or("-");
                    let _ = writeln!(text, "{}  {}@{}  {}  purpose={purpose}  {}", e.at_ms, log.artifact, e.version, e.consumer, e.outcome);
                }
                text
            })
        }
        StoreCommand::Yank { version, undo, common } => {
            let pinned: VersionRef = version.parse()?;
            let path = format!("{}/yank", version_path(&pinned.artifact, &pinned.version.to_string()));
            let manifest: Manifest =
                Client::new(common.store.as_deref())?.send_json("POST", &path, &umbra_store::api::YankRequest { yanked: !undo })?.json()?;
            output(&common, &manifest, || {
                format!("{}@{} {}\n", manifest.artifact, manifest.version, if manifest.yanked { "yanked" } else { "restored" })
            })
        }
    }
}

fn runtime() -> Result<tokio::runtime::Runtime> {
    tokio::runtime::Builder::new_multi_thread().enable_all().build().context("cannot start the async runtime")
}

fn serve(args: &ServeArgs, limits: &Limits) -> Result<ExitCode> {
    let started = std::time::Instant::now();
    let location = args.location.location()?;
    // The store's own bounds on what it checks, tightened further by the command's limit flags.
    let defaults = ServerLimits::default();
    let engine = Limits {
        max_nodes: limits.max_nodes.min(defaults.engine.max_nodes),
        max_tree_depth: limits.max_tree_depth.min(defaults.engine.max_tree_depth),
        ..*limits
    };
    let server_limits = ServerLimits { max_body_bytes: args.max_body_bytes, engine, ..defaults };
    runtime()?.block_on(async {
        let store = Store::open(&location, server_limits).await?;
        umbra_store_server::serve(store, args.addr, |addr| {
            #[allow(clippy::print_stderr)]
            {
                eprintln!("umbra store: listening on http://{addr} (ready in {} ms)", started.elapsed().as_millis());
            }
        })
        .await
    })?;
    Ok(ExitCode::SUCCESS)
}

fn println_out(text: &str) -> Result<ExitCode> {
    let mut stdout = std::io::stdout().lock();
    writeln!(stdout, "{text}")?;
    Ok(ExitCode::SUCCESS)
}

fn output<T: serde::Serialize>(common: &Common, value: &T, text: impl FnOnce() -> String) -> Result<ExitCode> {
    let rendered = match common.format {
        Format::Json => serde_json::to_string_pretty(value)? + "\n",
        Format::Text => text(),
    };
    std::io::stdout().lock().write_all(rendered.as_bytes())?;
    Ok(ExitCode::SUCCESS)
}

/// Where `umbra store login` keeps the token: `$XDG_CONFIG_HOME/umbra/token` or
/// `~/.config/umbra/token` (mode 0600).
fn token_file() -> Result<PathBuf> {
    let base = match std::env::var_os("XDG_CONFIG_HOME") {
        Some(dir) if !dir.is_empty() => PathBuf::from(dir),
        _ => PathBuf::from(std::env::var_os("HOME").context("neither XDG_CONFIG_HOME nor HOME is set")?).join(".config"),
    };
    Ok(base.join("umbra").join("token"))
}

/// The token saved by `umbra store login`, if any.
pub fn saved_token() -> Result<Option<String>> {
    let path = token_file()?;
    match std::fs::read_to_string(&path) {
        Ok(text) => Ok(Some(text.trim().to_owned()).filter(|token| !token.is_empty())),
        Err(error) if error.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(error) => Err(error).with_context(|| format!("cannot read {}", path.display())),
    }
}

fn login(token: Option<String>) -> Result<ExitCode> {
    let token = if let Some(token) = token {
        token
    } else {
        let mut line = String::new();
        std::io::stdin().read_line(&mut line)?;
        line.trim().to_owned()
    };
    if !token.starts_with("umbra_") {
        bail!("that is not a store token (expected `umbra_…`)");
    }
    let path = token_file()?;
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).with_context(|| format!("cannot create {}", parent.display()))?;
    }
    umbra_files::write_atomically(&path, format!("{token}\n").as_bytes())?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt as _;
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o600))?;
    }
    Ok(ExitCode::SUCCESS)
}

/// Says what happened, on standard error (standard output carries the answers).
pub(crate) fn say(text: &str) {
    #[allow(clippy::print_stderr)]
    {
        eprintln!("{text}");
    }
}

/// Resolves `org/name[@REQ]` to an exact version through the artifact's listing.
fn resolve_version(client: &Client, request: &ArtifactRequest) -> Result<String> {
    let info: ArtifactInfo = client.get(&artifact_path(&request.artifact))?.json()?;
    match resolve(&info.versions, request.requirement.as_ref(), |v| (v.version.as_str(), v.yanked)) {
        Some(chosen) => Ok(chosen.version.clone()),
        None => Err(Refused(format!(
            "no version of {} matches {}",
            request.artifact,
            request.requirement.as_ref().map_or("(any)".to_owned(), ToString::to_string)
        ))
        .into()),
    }
}

fn pull(args: &PullArgs) -> Result<ExitCode> {
    let request: ArtifactRequest = args.artifact.parse()?;
    let client = Client::new(args.store.as_deref())?;
    let version = resolve_version(&client, &request)?;
    let mut path = format!("{}/pull", version_path(&request.artifact, &version));
    if let Some(purpose) = &args.purpose {
        umbra_store::names::check_segment("purpose", purpose)?;
        let _ = write!(path, "?purpose={purpose}");
    }
    let answer = client.get(&path)?.ok()?;
    let granularity = answer.granularity.clone().unwrap_or_else(|| "full".to_owned());
    match &args.out {
        Some(out) => umbra_files::write_atomically(out, &answer.body)?,
        None => std::io::stdout().lock().write_all(&answer.body)?,
    }
    let what = if granularity == "interface" { "its interface only (the producer shares no more with you)" } else { "the full body" };
    say(&format!("pulled {}@{version}: {what}, {} bytes ({})", request.artifact, answer.body.len(), answer.content_type));
    Ok(ExitCode::SUCCESS)
}

fn search(args: &SearchArgs) -> Result<ExitCode> {
    let query = SearchQuery {
        q: args.text.clone(),
        achieves: args.achieves.clone(),
        requires: args.requires.clone(),
        deletes: args.deletes.clone(),
        uses: args.uses.clone(),
        derived_from: args.derived_from.clone(),
        learned_from: args.learned_from.clone(),
        kind: args.kind.map(|kind| kind.as_str().to_owned()),
        node_kind: args.node_kind.clone(),
        action: args.action.clone(),
        page: Some(args.page),
        per_page: Some(args.per_page),
    };
    let path = format!("/api/search?{}", query.to_query_string());
    let response: SearchResponse = Client::new(args.common.store.as_deref())?.get(&path)?.json()?;
    output(&args.common, &response, || {
        let mut text = format!("{} result(s)\n", response.total);
        for hit in &response.hits {
            let _ = writeln!(
                text,
                "{}@{}  {}  [{}]  {}  models: {}",
                hit.artifact,
                hit.version,
                hit.kind,
                hit.granularity.as_str(),
                hit.description,
                hit.models.join(", ")
            );
        }
        text
    })
}

/// A query string from a serializable struct (fields that are `None` are left out).
fn info(artifact: &str, common: &Common) -> Result<ExitCode> {
    let client = Client::new(common.store.as_deref())?;
    if artifact.contains('@') {
        let pinned: VersionRef = artifact.parse()?;
        let manifest: Manifest = client.get(&version_path(&pinned.artifact, &pinned.version.to_string()))?.json()?;
        return output(common, &manifest, || {
            let mut text = format!(
                "{}@{}  {}  {} bytes  {}{}\n",
                manifest.artifact,
                manifest.version,
                manifest.kind,
                manifest.size_bytes,
                manifest.digest,
                if manifest.yanked { "  (yanked)" } else { "" }
            );
            let _ = writeln!(
                text,
                "published by {} with {}",
                manifest.provenance.publisher,
                manifest.provenance.produced_by.as_deref().unwrap_or("?")
            );
            for model in &manifest.interface.models {
                let add: Vec<String> = model.add.iter().map(ToString::to_string).collect();
                let _ = writeln!(text, "  model {}: add {}", model.name, add.join(" "));
            }
            for dependency in &manifest.dependencies {
                let _ = writeln!(
                    text,
                    "  depends on {}@{} ({:?}, {})",
                    dependency.artifact, dependency.version, dependency.role, dependency.digest
                );
            }
            text
        });
    }
    let name: ArtifactName = artifact.parse()?;
    let info: ArtifactInfo = client.get(&artifact_path(&name))?.json()?;
    output(common, &info, || {
        let mut text = format!("{}  {}  (you get: {})\n", info.artifact, info.kind, info.granularity.as_str());
        for version in &info.versions {
            let _ = writeln!(text, "  {}  {}{}", version.version, version.digest, if version.yanked { "  (yanked)" } else { "" });
        }
        text
    })
}
