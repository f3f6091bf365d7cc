//! `umbra store push`: publishes a file, and first the files a tree names — its PDDL domain
//! and problem and the subtree files its BT.CPP `<include>`s read — each pinned by the tree.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context as _, Result, bail};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use umbra_engine::Limits;
use umbra_store::api::{BlobReceipt, DependencyRequest, PublishRequest, PublishResponse, version_path};
use umbra_store::policy::EVERYONE_ELSE;
use umbra_store::{ArtifactKind, ArtifactName, DependencyRole, Granularity, Policy, VersionRef, Visibility};

use crate::store_client::Client;
use crate::store_cmd::say;

/// Arguments of `umbra store push`.
#[derive(Args)]
pub struct PushArgs {
    /// The file: a tree (.json/.xml), library (.json), PDDL domain or problem (.pddl), recording (.rrd), demonstrations (.csv), report (.json with --kind report).
    file: PathBuf,
    /// `org/name@VERSION`.
    #[arg(long = "as", value_name = "ORG/NAME@VERSION")]
    target: String,
    /// The kind (default: from the file).
    #[arg(long)]
    kind: Option<ArtifactKind>,
    /// `private`, `public` or `partners:ORG[,ORG…]` (default: private).
    #[arg(long, default_value = "private")]
    visibility: String,
    /// `ORG=full|interface`, or `*=…` for everyone else; repeatable.
    #[arg(long, value_name = "AUDIENCE=GRANULARITY")]
    granularity: Vec<String>,
    /// A purpose consumers may pull for; repeatable (default: any).
    #[arg(long)]
    purpose: Vec<String>,
    /// What it does.
    #[arg(long, default_value = "")]
    description: String,
    /// A search tag; repeatable.
    #[arg(long)]
    tag: Vec<String>,
    /// SPDX licence expression.
    #[arg(long)]
    licence: Option<String>,
    /// A version it was derived from (`org/name@VERSION`); repeatable.
    #[arg(long)]
    derived_from: Vec<String>,
    /// A demonstration set it was learned from (`org/name@VERSION`); repeatable.
    #[arg(long)]
    learned_from: Vec<String>,
    /// The store's URL (default: $UMBRA_STORE).
    #[arg(long)]
    store: Option<String>,
}

/// The policy of `--visibility`, `--granularity` and `--purpose`.
fn policy_of(args: &PushArgs) -> Result<Policy> {
    let visibility = match args.visibility.as_str() {
        "private" => Visibility::Private,
        "public" => Visibility::Public,
        other => match other.strip_prefix("partners:") {
            Some(orgs) => Visibility::Partners { orgs: orgs.split(',').map(str::to_owned).collect() },
            None => bail!("--visibility `{other}`: expected private, public or partners:ORG[,ORG…]"),
        },
    };
    let mut granularity = BTreeMap::new();
    for entry in &args.granularity {
        let Some((audience, level)) = entry.split_once('=') else { bail!("--granularity `{entry}`: expected AUDIENCE=full|interface") };
        let level = Granularity::parse(level).with_context(|| format!("--granularity `{entry}`: expected full or interface after `=`"))?;
        granularity.insert(if audience == EVERYONE_ELSE { EVERYONE_ELSE.to_owned() } else { audience.to_owned() }, level);
    }
    let policy = Policy { visibility, granularity, purposes: args.purpose.clone() };
    policy.validate()?;
    Ok(policy)
}

/// The kind of a file, from its extension and (for JSON and PDDL) its content.
fn kind_of(path: &Path, bytes: &[u8]) -> Result<ArtifactKind> {
    let extension = path.extension().and_then(|e| e.to_str()).unwrap_or_default().to_ascii_lowercase();
    let text = std::str::from_utf8(bytes).unwrap_or_default();
    Ok(match extension.as_str() {
        "xml" => ArtifactKind::Tree,
        "rrd" => ArtifactKind::Recording,
        "csv" => ArtifactKind::Demonstrations,
        "pddl" if text.to_ascii_lowercase().contains("(:domain") => ArtifactKind::Problem,
        "pddl" => ArtifactKind::Domain,
        "json" => {
            match serde_json::from_str::<serde_json::Value>(text).ok().as_ref().and_then(|v| v.get("format")).and_then(|f| f.as_str()) {
                Some("umbra-tree") => ArtifactKind::Tree,
                Some(umbra_library::library::FORMAT_NAME) => ArtifactKind::Library,
                _ => bail!("{}: cannot tell the kind of this JSON file; give --kind", path.display()),
            }
        }
        _ => bail!("{}: cannot tell the kind from the extension; give --kind", path.display()),
    })
}

/// Runs `umbra store push`.
pub fn push(args: &PushArgs, limits: &Limits) -> Result<ExitCode> {
    let target: VersionRef = args.target.parse().context("--as")?;
    let policy = policy_of(args)?;
    let bytes = read_file(&args.file, limits)?;
    let kind = match args.kind {
        Some(kind) => kind,
        None => kind_of(&args.file, &bytes)?,
    };
    let client = Client::new(args.store.as_deref())?;
    let alongside = Alongside { args, limits, client: &client, target: &target, policy: &policy };
    let dependencies = if matches!(kind, ArtifactKind::Tree | ArtifactKind::Subtree) {
        alongside.push_what_it_names(&args.file, &mut BTreeMap::new(), 0)?
    } else {
        Vec::new()
    };
    let request = publish_request(args, kind, &policy, dependencies);
    let response = publish(&client, &target, &bytes, request)?;
    say(&format!(
        "{} {target} ({kind}, {} bytes, {})",
        if response.created { "pushed" } else { "already published with the same bytes:" },
        response.manifest.size_bytes,
        response.manifest.digest
    ));
    Ok(ExitCode::SUCCESS)
}

/// How deep `<include>`s may nest when pushed alongside (the engine's include limit bounds
/// reading; this bounds the recursion here).
const MAX_INCLUDE_DEPTH: usize = 32;

/// What the files a tree names are pushed with: the tree's version, policy and store.
struct Alongside<'a> {
    args: &'a PushArgs,
    limits: &'a Limits,
    client: &'a Client,
    target: &'a VersionRef,
    policy: &'a Policy,
}

impl Alongside<'_> {
    /// Pushes the domain, problem and included subtree files the tree document at `file` names
    /// (an included file's own includes first), each as `ORG/<file stem>@VERSION` with the
    /// tree's policy, and says so; the dependency requests that pin them. `pushed` holds the
    /// files pushed so far, so a file included twice is pushed once.
    fn push_what_it_names(&self, file: &Path, pushed: &mut BTreeMap<PathBuf, VersionRef>, depth: usize) -> Result<Vec<DependencyRequest>> {
        if depth > MAX_INCLUDE_DEPTH {
            bail!("{}: includes nest deeper than {MAX_INCLUDE_DEPTH} files", file.display());
        }
        let document = crate::files::read_tree(file, self.limits)?.document;
        let base = file.parent().unwrap_or_else(|| Path::new("."));
        let mut dependencies = Vec::new();
        for (role, named, kind) in [
            (DependencyRole::Domain, &document.domain, ArtifactKind::Domain),
            (DependencyRole::Problem, &document.problem, ArtifactKind::Problem),
        ] {
            let Some(named) = named else { continue };
            let pinned = self.push_file(&base.join(named), kind, named, file, Vec::new(), pushed)?;
            dependencies.push(DependencyRequest { reference: format!("{}@={}", pinned.artifact, pinned.version), role, file: None });
        }
        for include in &document.includes {
            if let Some(package) = &include.ros_pkg {
                bail!(
                    "{}: `<include ros_pkg=\"{package}\">` names a ROS package, which cannot be pushed alongside; push `{}` yourself and refer to it",
                    file.display(),
                    include.path
                );
            }
            let path = base.join(&include.path);
            let own = match pushed.get(&path) {
                Some(_) => Vec::new(),
                None => self.push_what_it_names(&path, pushed, depth + 1)?,
            };
            let pinned = self.push_file(&path, ArtifactKind::Subtree, &include.path, file, own, pushed)?;
            dependencies.push(DependencyRequest {
                reference: format!("{}@={}", pinned.artifact, pinned.version),
                role: DependencyRole::Subtree,
                file: Some(include.path.clone()),
            });
        }
        Ok(dependencies)
    }

    /// Pushes one file named by `by` (as `named`) unless pushed already; its pinned version.
    fn push_file(
        &self,
        path: &Path,
        kind: ArtifactKind,
        named: &str,
        by: &Path,
        dependencies: Vec<DependencyRequest>,
        pushed: &mut BTreeMap<PathBuf, VersionRef>,
    ) -> Result<VersionRef> {
        if let Some(pinned) = pushed.get(path) {
            return Ok(pinned.clone());
        }
        let bytes = read_file(path, self.limits)
            .with_context(|| format!("{} names {kind} `{named}`, which cannot be pushed alongside", by.display()))?;
        let pinned = VersionRef { artifact: dependency_name(path, &self.target.artifact, kind)?, version: self.target.version.clone() };
        let request = publish_request(self.args, kind, self.policy, dependencies);
        let response = publish(self.client, &pinned, &bytes, request).with_context(|| format!("pushing {} as {pinned}", path.display()))?;
        say(&format!(
            "{} {pinned} ({kind} `{named}` of {}) as {}",
            if response.created { "pushed" } else { "already published:" },
            by.display(),
            response.manifest.digest
        ));
        pushed.insert(path.to_owned(), pinned.clone());
        Ok(pinned)
    }
}

/// The name a file a tree names is pushed under: `ORG/<file stem>`, or `ORG/<file stem>-<kind>`
/// when the stem is the tree's own name.
fn dependency_name(path: &Path, tree: &ArtifactName, kind: ArtifactKind) -> Result<ArtifactName> {
    let stem = path.file_stem().and_then(|s| s.to_str()).with_context(|| format!("{}: no file name", path.display()))?.to_ascii_lowercase();
    let name = if stem == tree.name() { format!("{stem}-{kind}") } else { stem };
    ArtifactName::new(tree.org(), &name).with_context(|| format!("{} cannot be named in the store", path.display()))
}

fn publish_request(args: &PushArgs, kind: ArtifactKind, policy: &Policy, dependencies: Vec<DependencyRequest>) -> PublishRequest {
    PublishRequest {
        kind,
        digest: String::new(),
        description: args.description.clone(),
        tags: args.tag.clone(),
        licence: args.licence.clone(),
        dependencies,
        derived_from: args.derived_from.clone(),
        learned_from: args.learned_from.clone(),
        produced_by: Some(format!("umbra {}", env!("CARGO_PKG_VERSION"))),
        parameters: BTreeMap::new(),
        policy: Some(policy.clone()),
    }
}

/// Uploads the body (with a progress bar when it is big) and publishes the version.
fn publish(client: &Client, target: &VersionRef, bytes: &[u8], mut request: PublishRequest) -> Result<PublishResponse> {
    let bar = if bytes.len() >= 1 << 20 { ProgressBar::new(bytes.len() as u64) } else { ProgressBar::hidden() };
    bar.set_style(
        ProgressStyle::with_template("{msg} {bar:30} {bytes}/{total_bytes} {bytes_per_sec}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_message(format!("uploading {target}"));
    let mut reader = bar.wrap_read(bytes);
    let receipt: BlobReceipt =
        client.send("POST", &format!("/api/orgs/{}/blobs", target.artifact.org()), "application/octet-stream", &mut reader)?.json()?;
    bar.finish_and_clear();
    request.digest = receipt.digest;
    client.send_json("PUT", &version_path(&target.artifact, &target.version.to_string()), &request)?.json()
}

/// Reads a file to push: within the file limit, or 64 MiB (the store's default body limit) for
/// recordings and other big bodies when that is larger.
fn read_file(path: &Path, limits: &Limits) -> Result<Vec<u8>> {
    let limits = Limits { max_file_bytes: limits.max_file_bytes.max(64 << 20), ..*limits };
    Ok(umbra_files::read_bytes(path, &limits)?)
}
