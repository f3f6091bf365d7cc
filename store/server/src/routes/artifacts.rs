//! Blobs, publishing, manifests, pulls, yanks, policies and access logs.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use axum::Json;
use axum::body::Bytes;
use axum::extract::rejection::{BytesRejection, JsonRejection, QueryRejection};
use axum::extract::{Path, Query, State as StateOf};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use umbra_store::api::{
    AccessLog, ArtifactInfo, BlobReceipt, GRANULARITY_HEADER, INTERFACE_MEDIA_TYPE, InterfaceDocument, Problem, PublishRequest,
    PublishResponse, PullQuery, VersionSummary, YankRequest,
};
use umbra_store::names::{check_segment, parse_version};
use umbra_store::policy::{Role, visible_pull};
use umbra_store::{
    Access, ArtifactName, CheckContext, Granularity, Manifest, OrgName, Policy, Provenance, ValidationError, VersionRef, decide,
    validate_body,
};

use super::dependencies::{dependency_bodies, pin_dependencies};
use super::{Caller, State, org_name};
use crate::error::ApiError;
use crate::repo::{ArtifactRecord, Inserted, NewVersion, Pull, VersionRecord};

/// The most tags, dependencies and provenance entries of a version, and the longest description.
const MAX_LIST: usize = 64;
const MAX_DESCRIPTION_CHARS: usize = 4096;

/// Uploads a blob for `org` to publish; returns its digest. Idempotent.
#[utoipa::path(post, path = "/api/orgs/{org}/blobs", tag = "artifacts",
    params(("org" = String, Path, description = "The publishing organisation")),
    request_body(content = Vec<u8>, content_type = "application/octet-stream"),
    responses((status = 201, body = BlobReceipt), (status = 401, body = Problem), (status = 403, body = Problem), (status = 404, body = Problem), (status = 413, body = Problem)),
    security(("token" = [])))]
pub(super) async fn upload_blob(
    StateOf(store): StateOf<State>,
    caller: Caller,
    Path(org): Path<String>,
    body: Result<Bytes, BytesRejection>,
) -> Result<(StatusCode, Json<BlobReceipt>), ApiError> {
    let org = org_name(&org)?;
    require_publisher(&caller, &org)?;
    let body = body?;
    let size = body.len() as u64;
    let digest = store.blobs.put(body).await.map_err(|error| ApiError::internal(&error))?;
    Ok((StatusCode::CREATED, Json(BlobReceipt { digest, size_bytes: size })))
}

/// `401` for anonymous callers, `404` for other organisations, `403` for readers and read
/// tokens of `org`.
fn require_publisher(caller: &Caller, org: &OrgName) -> Result<(), ApiError> {
    match caller.principal.org() {
        None => Err(ApiError::unauthorized("publishing needs a token (`Authorization: Bearer umbra_…`)")),
        Some(own) if own != org => Err(ApiError::not_found(&format!("organisation `{org}`"))),
        Some(_) if caller.principal.may_act_for(org, Role::Maintainer, true) => Ok(()),
        Some(_) => Err(ApiError::forbidden("this needs a maintainer's or owner's token with the `publish` scope")),
    }
}

/// The bytes of a stored blob; `None` if it is not stored.
pub(super) async fn read_blob(store: &State, digest: &str) -> Result<Option<Vec<u8>>, ApiError> {
    store.blobs.get(digest).await.map_err(|error| ApiError::internal(&error))
}

/// Publishes a version of `org/name` from an uploaded blob: validated (trees by `umbra check`
/// against their pinned domain), its dependencies pinned, committed in one transaction. The same
/// bytes again answer `200`; other bytes `409`.
#[utoipa::path(put, path = "/api/artifacts/{org}/{name}/versions/{version}", tag = "artifacts",
    params(("org" = String, Path), ("name" = String, Path), ("version" = String, Path, description = "Semantic version")),
    request_body = PublishRequest,
    responses((status = 201, body = PublishResponse), (status = 200, body = PublishResponse, description = "Already published with the same bytes"),
        (status = 400, body = Problem), (status = 401, body = Problem), (status = 403, body = Problem), (status = 404, body = Problem),
        (status = 409, body = Problem), (status = 422, body = Problem, description = "Refused; for trees `diagnostics` holds the check report")),
    security(("token" = [])))]
pub(super) async fn publish(
    StateOf(store): StateOf<State>,
    caller: Caller,
    Path((org, name, version)): Path<(String, String, String)>,
    request: Result<Json<PublishRequest>, JsonRejection>,
) -> Result<(StatusCode, Json<PublishResponse>), ApiError> {
    let org = org_name(&org)?;
    require_publisher(&caller, &org)?;
    let artifact = ArtifactName::new(&org, &name).map_err(|error| ApiError::bad_request(error.to_string()))?;
    let version = parse_version(&version).map_err(|error| ApiError::bad_request(error.to_string()))?.to_string();
    let Json(request) = request?;
    check_request(&request)?;
    let Some(body) = read_blob(&store, &request.digest).await? else {
        return Err(ApiError::unprocessable(format!("no blob {} was uploaded (POST it to /api/orgs/{org}/blobs first)", request.digest)));
    };
    if let Some(existing) = existing_version(&store, &artifact, &version).await? {
        return same_or_conflict(&existing, &request.digest, &artifact, &version);
    }
    let dependencies = pin_dependencies(&store, &caller, &request).await?;
    for reference in request.derived_from.iter().chain(&request.learned_from) {
        visible_version(&store, &caller, reference).await?;
    }
    let bodies = dependency_bodies(&store, &caller, &dependencies).await?;
    let kind = request.kind;
    let limits = store.limits.engine;
    let (size_bytes, media_type) = (body.len(), kind.media_type(&body).to_owned());
    // The slot is held by the check itself, and the check is abandoned (it stops at its next
    // step) when this request is dropped — when it times out or the client goes away.
    let permit = Arc::clone(&store.validations).acquire_owned().await.map_err(|error| ApiError::internal(&error))?;
    let abandoned = AbandonOnDrop(Arc::new(AtomicBool::new(false)));
    let (flag, counting) = (Arc::clone(&abandoned.0), Arc::clone(&store));
    let validated = tokio::task::spawn_blocking(move || {
        let _permit = permit;
        let context = CheckContext {
            domain: bodies.domain.as_deref(),
            problem: bodies.problem.as_deref(),
            includes: bodies.includes,
            libraries: bodies.libraries.iter().map(String::as_str).collect(),
            abandoned: Some(&flag),
        };
        let validated = validate_body(kind, &body, &context, &limits);
        if matches!(validated, Err(ValidationError::Abandoned)) {
            counting.abandoned_checks.fetch_add(1, Ordering::Relaxed);
        }
        validated
    })
    .await
    .map_err(|error| ApiError::internal(&error))?;
    drop(abandoned);
    let validated = validated.map_err(validation_error)?;
    let manifest = Manifest {
        artifact: artifact.to_string(),
        version: version.clone(),
        kind,
        format_version: validated.format_version,
        description: request.description.clone(),
        tags: request.tags.clone(),
        licence: request.licence.clone(),
        digest: request.digest.clone(),
        size_bytes: size_bytes as u64,
        media_type,
        interface: validated.interface,
        dependencies,
        provenance: Provenance {
            derived_from: request.derived_from.clone(),
            learned_from: request.learned_from.clone(),
            produced_by: request.produced_by.clone(),
            parameters: request.parameters.clone(),
            publisher: caller.principal.display_name(),
            published_at_ms: crate::db::now_ms(),
        },
        yanked: false,
    };
    let manifest_json = serde_json::to_string(&manifest).map_err(|error| ApiError::internal(&error))?;
    let terms = super::search::terms_of(&manifest);
    let search_text = super::search::text_of(&manifest);
    let inserted = store
        .db
        .insert_version(&NewVersion {
            org: org.as_str(),
            name: artifact.name(),
            policy: request.policy.as_ref(),
            manifest: &manifest,
            manifest_json: &manifest_json,
            search_text: &search_text,
            terms: &terms,
        })
        .await?;
    match inserted {
        Inserted::Created => Ok((StatusCode::CREATED, Json(PublishResponse { created: true, manifest }))),
        Inserted::Exists(existing) => same_or_conflict(&existing, &request.digest, &artifact, &version),
        Inserted::KindMismatch(existing) => {
            Err(ApiError::conflict(format!("{artifact} is a {existing} artifact; it cannot get a {kind} version")))
        }
    }
}

fn check_request(request: &PublishRequest) -> Result<(), ApiError> {
    let bad = |detail: String| Err(ApiError::bad_request(detail));
    if !umbra_store::is_digest(&request.digest) {
        return bad(format!("`{}` is not a digest (expected `sha256:` and 64 lower-case hex digits)", request.digest.escape_debug()));
    }
    if request.description.chars().count() > MAX_DESCRIPTION_CHARS
        || request.description.chars().any(|c| c.is_control() && c != '\n' && c != '\t')
    {
        return bad(format!("the description must be at most {MAX_DESCRIPTION_CHARS} characters without control characters"));
    }
    if [request.tags.len(), request.dependencies.len(), request.derived_from.len(), request.learned_from.len()]
        .iter()
        .any(|&n| n > MAX_LIST)
    {
        return bad(format!("at most {MAX_LIST} tags, dependencies and provenance entries each"));
    }
    for tag in &request.tags {
        check_segment("tag", tag).map_err(|error| ApiError::bad_request(error.to_string()))?;
    }
    if request.parameters.len() > MAX_LIST
        || request.parameters.iter().any(|(name, value)| {
            check_segment("parameter", name).is_err() || value.len() > MAX_DESCRIPTION_CHARS || value.chars().any(char::is_control)
        })
    {
        return bad(format!(
            "at most {MAX_LIST} parameters, each a name like a tag and a value of at most {MAX_DESCRIPTION_CHARS} bytes without control characters"
        ));
    }
    for text in request.licence.iter().chain(&request.produced_by) {
        if text.len() > 256 || text.chars().any(char::is_control) {
            return bad("the licence and produced_by must be at most 256 bytes without control characters".to_owned());
        }
    }
    if let Some(policy) = &request.policy {
        policy.validate().map_err(|error| ApiError::bad_request(error.to_string()))?;
    }
    Ok(())
}

/// Sets its flag when dropped: the check it was handed to stops.
struct AbandonOnDrop(Arc<AtomicBool>);

impl Drop for AbandonOnDrop {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Relaxed);
    }
}

fn validation_error(error: ValidationError) -> ApiError {
    if matches!(error, ValidationError::Abandoned) {
        return ApiError::new(StatusCode::REQUEST_TIMEOUT, "timeout", error.to_string());
    }
    let mut api = ApiError::unprocessable(error.to_string());
    if let ValidationError::Check { report, .. } = error {
        api.slug = "check-failed";
        api.diagnostics = Some(report);
    }
    api
}

fn same_or_conflict(
    existing: &VersionRecord,
    digest: &str,
    artifact: &ArtifactName,
    version: &str,
) -> Result<(StatusCode, Json<PublishResponse>), ApiError> {
    if existing.digest != digest {
        return Err(ApiError::conflict(format!(
            "{artifact}@{version} is published with other bytes ({}); versions are immutable: publish a new version",
            existing.digest
        )));
    }
    Ok((StatusCode::OK, Json(PublishResponse { created: false, manifest: manifest_of(existing)? })))
}

async fn existing_version(store: &State, artifact: &ArtifactName, version: &str) -> Result<Option<VersionRecord>, ApiError> {
    let Some(record) = store.db.artifact(artifact.org().as_str(), artifact.name()).await? else { return Ok(None) };
    Ok(store.db.version(record.id, version).await?)
}

/// What a caller who may see an artifact gets.
#[derive(Clone, Copy)]
pub(super) struct Seen {
    /// The granularity of their pulls.
    pub(super) granularity: Granularity,
    /// `true` for members of the producing organisation.
    producer: bool,
}

/// The artifact if the caller may see it, else `404`.
pub(super) async fn visible_artifact(store: &State, caller: &Caller, artifact: &ArtifactName) -> Result<(ArtifactRecord, Seen), ApiError> {
    let not_found = || ApiError::not_found(&format!("artifact `{artifact}`"));
    let record = store.db.artifact(artifact.org().as_str(), artifact.name()).await?.ok_or_else(not_found)?;
    match decide(&record.policy, artifact.org(), &caller.principal) {
        Access::Hidden => Err(not_found()),
        Access::Visible { granularity, producer } => Ok((record, Seen { granularity, producer })),
    }
}

/// Checks that a provenance reference names a version the caller may see (else `422`).
async fn visible_version(store: &State, caller: &Caller, reference: &str) -> Result<(), ApiError> {
    let pinned: VersionRef =
        reference.parse().map_err(|error: umbra_store::NameError| ApiError::bad_request(format!("provenance: {error}")))?;
    let (org, name) = (pinned.artifact.org().as_str(), pinned.artifact.name());
    match visible_version_record(store, caller, org, name, &pinned.version.to_string()).await {
        Ok(_) => Ok(()),
        Err(_) => Err(ApiError::unprocessable(format!("provenance `{reference}` does not exist or is not visible to you"))),
    }
}

fn artifact_from_path(org: &str, name: &str) -> Result<ArtifactName, ApiError> {
    ArtifactName::new(&org_name(org)?, name).map_err(|error| ApiError::bad_request(error.to_string()))
}

async fn visible_version_record(
    store: &State,
    caller: &Caller,
    org: &str,
    name: &str,
    version: &str,
) -> Result<(ArtifactName, ArtifactRecord, Seen, VersionRecord), ApiError> {
    let artifact = artifact_from_path(org, name)?;
    let version = parse_version(version).map_err(|error| ApiError::bad_request(error.to_string()))?.to_string();
    let (record, seen) = visible_artifact(store, caller, &artifact).await?;
    let found =
        store.db.version(record.id, &version).await?.ok_or_else(|| ApiError::not_found(&format!("version `{artifact}@{version}`")))?;
    Ok((artifact, record, seen, found))
}

fn manifest_of(record: &VersionRecord) -> Result<Manifest, ApiError> {
    let mut manifest: Manifest = serde_json::from_str(&record.manifest).map_err(|error| ApiError::internal(&error))?;
    manifest.yanked = record.yanked;
    Ok(manifest)
}

fn etag(digest: &str, suffix: &str) -> HeaderValue {
    HeaderValue::from_str(&format!("\"{digest}{suffix}\"")).unwrap_or(HeaderValue::from_static("\"\""))
}

fn not_modified(headers: &HeaderMap, tag: &HeaderValue) -> bool {
    headers.get(header::IF_NONE_MATCH).is_some_and(|value| {
        value.as_bytes().split(|&b| b == b',').any(|candidate| candidate.trim_ascii() == tag.as_bytes() || candidate.trim_ascii() == b"*")
    })
}

/// A version's manifest (not a pull: not logged, no purpose needed).
#[utoipa::path(get, path = "/api/artifacts/{org}/{name}/versions/{version}", tag = "artifacts",
    params(("org" = String, Path), ("name" = String, Path), ("version" = String, Path)),
    responses((status = 200, body = Manifest), (status = 304), (status = 400, body = Problem), (status = 401, body = Problem), (status = 404, body = Problem)),
    security((), ("token" = [])))]
pub(super) async fn manifest(
    StateOf(store): StateOf<State>,
    caller: Caller,
    headers: HeaderMap,
    Path((org, name, version)): Path<(String, String, String)>,
) -> Result<Response, ApiError> {
    let (_, _, seen, found) = visible_version_record(&store, &caller, &org, &name, &version).await?;
    let mut manifest = manifest_of(&found)?;
    let hidden = if seen.producer { 0 } else { hide_invisible_references(&store, &caller, &mut manifest).await? };
    // The yank flag is the one mutable part of a manifest, and what is hidden depends on the
    // caller: both are in the tag.
    let tag = etag(&found.digest, &format!("-manifest{}-{hidden}", if found.yanked { "-yanked" } else { "" }));
    if not_modified(&headers, &tag) {
        return Ok((StatusCode::NOT_MODIFIED, [(header::ETAG, tag)]).into_response());
    }
    Ok(([(header::ETAG, tag)], Json(manifest)).into_response())
}

/// Leaves out of a manifest the dependencies and provenance entries naming artifacts the caller
/// may not see (their names, versions and digests would tell that they exist); the number left
/// out.
async fn hide_invisible_references(store: &State, caller: &Caller, manifest: &mut Manifest) -> Result<usize, ApiError> {
    let mut visible = std::collections::BTreeMap::new();
    let references = manifest.dependencies.iter().map(|dependency| dependency.artifact.clone()).chain(
        manifest
            .provenance
            .derived_from
            .iter()
            .chain(&manifest.provenance.learned_from)
            .map(|reference| reference.split('@').next().unwrap_or_default().to_owned()),
    );
    for reference in references.collect::<Vec<_>>() {
        if visible.contains_key(&reference) {
            continue;
        }
        let seen = match reference.parse::<ArtifactName>() {
            Ok(artifact) => visible_artifact(store, caller, &artifact).await.is_ok(),
            Err(_) => false,
        };
        visible.insert(reference, seen);
    }
    let before = manifest.dependencies.len() + manifest.provenance.derived_from.len() + manifest.provenance.learned_from.len();
    let shown = |reference: &str| visible.get(reference.split('@').next().unwrap_or_default()).copied().unwrap_or(false);
    manifest.dependencies.retain(|dependency| shown(&dependency.artifact));
    manifest.provenance.derived_from.retain(|reference| shown(reference));
    manifest.provenance.learned_from.retain(|reference| shown(reference));
    Ok(before - manifest.dependencies.len() - manifest.provenance.derived_from.len() - manifest.provenance.learned_from.len())
}

/// An artifact and its versions (the policy only for its producer).
#[utoipa::path(get, path = "/api/artifacts/{org}/{name}", tag = "artifacts",
    params(("org" = String, Path), ("name" = String, Path)),
    responses((status = 200, body = ArtifactInfo), (status = 400, body = Problem), (status = 401, body = Problem), (status = 404, body = Problem)),
    security((), ("token" = [])))]
pub(super) async fn info(
    StateOf(store): StateOf<State>,
    caller: Caller,
    Path((org, name)): Path<(String, String)>,
) -> Result<Json<ArtifactInfo>, ApiError> {
    let artifact = artifact_from_path(&org, &name)?;
    let (record, Seen { granularity, producer }) = visible_artifact(&store, &caller, &artifact).await?;
    let versions = store.db.versions(record.id).await?;
    Ok(Json(ArtifactInfo {
        artifact: artifact.to_string(),
        kind: record.kind.parse().map_err(|error: String| ApiError::internal(&error))?,
        granularity,
        policy: producer.then(|| record.policy.clone()),
        versions: versions
            .iter()
            .map(|v| VersionSummary {
                version: v.version.clone(),
                digest: v.digest.clone(),
                yanked: v.yanked,
                published_at_ms: v.published_ms,
            })
            .collect(),
    }))
}

/// Pulls a version for a stated purpose: the body (granularity `full`, ETag = digest) or its
/// interface document (`interface`); the pull is written to the producer's access log. A purpose
/// the policy does not allow is `403` (the caller may see the artifact) and logged as refused.
#[utoipa::path(get, path = "/api/artifacts/{org}/{name}/versions/{version}/pull", tag = "artifacts",
    params(("org" = String, Path), ("name" = String, Path), ("version" = String, Path), PullQuery),
    responses((status = 200, description = "The body (its media type), or an interface document (application/vnd.umbra.interface+json)", body = InterfaceDocument),
        (status = 304), (status = 400, body = Problem), (status = 401, body = Problem), (status = 403, body = Problem), (status = 404, body = Problem), (status = 406, body = Problem)),
    security((), ("token" = [])))]
pub(super) async fn pull(
    StateOf(store): StateOf<State>,
    caller: Caller,
    headers: HeaderMap,
    Path((org, name, version)): Path<(String, String, String)>,
    query: Result<Query<PullQuery>, QueryRejection>,
) -> Result<Response, ApiError> {
    let Query(query) = query?;
    if let Some(purpose) = &query.purpose {
        check_segment("purpose", purpose).map_err(|error| ApiError::bad_request(error.to_string()))?;
    }
    let (artifact, record, seen, found) = visible_version_record(&store, &caller, &org, &name, &version).await?;
    let purpose = query.purpose.as_deref();
    let Some(granularity) = visible_pull(&record.policy, seen.granularity, seen.producer, purpose) else {
        log_pull(&store, &record, &found, &caller, purpose, "refused").await?;
        let allowed = record.policy.purposes.join(", ");
        return Err(ApiError::forbidden(format!("{artifact} may be pulled only for: {allowed} (give `purpose`)")));
    };
    let manifest = manifest_of(&found)?;
    let (media_type, suffix) = match granularity {
        Granularity::Full => (manifest.media_type.clone(), ""),
        Granularity::Interface => (INTERFACE_MEDIA_TYPE.to_owned(), "-interface"),
    };
    if !accepts(&headers, &media_type) {
        return Err(ApiError::new(
            StatusCode::NOT_ACCEPTABLE,
            "not-acceptable",
            format!("this pull is served as `{media_type}`, which the Accept header excludes"),
        ));
    }
    log_pull(&store, &record, &found, &caller, purpose, granularity.as_str()).await?;
    let tag = etag(&found.digest, suffix);
    let granularity_header = HeaderValue::from_static(granularity.as_str());
    if not_modified(&headers, &tag) {
        return Ok((StatusCode::NOT_MODIFIED, [(header::ETAG, tag)]).into_response());
    }
    let body = match granularity {
        Granularity::Full => read_blob(&store, &found.digest).await?.ok_or_else(|| ApiError::internal(&"a published blob is missing"))?,
        Granularity::Interface => serde_json::to_vec_pretty(&InterfaceDocument {
            format: "umbra-interface".to_owned(),
            version: format!("{artifact}@{}", found.version),
            kind: manifest.kind,
            digest: found.digest.clone(),
            interface: manifest.interface,
        })
        .map_err(|error| ApiError::internal(&error))?,
    };
    let content_type = HeaderValue::from_str(&media_type).map_err(|error| ApiError::internal(&error))?;
    let mut response = body.into_response();
    let response_headers = response.headers_mut();
    response_headers.insert(header::CONTENT_TYPE, content_type);
    response_headers.insert(header::ETAG, tag);
    response_headers.insert(header::CACHE_CONTROL, HeaderValue::from_static("private, max-age=31536000, immutable"));
    response_headers.insert(GRANULARITY_HEADER, granularity_header);
    Ok(response)
}

/// Writes a pull to the producer's access log (committed before the pull is answered).
async fn log_pull(
    store: &State,
    artifact: &ArtifactRecord,
    version: &VersionRecord,
    caller: &Caller,
    purpose: Option<&str>,
    outcome: &'static str,
) -> Result<(), ApiError> {
    let pull = Pull {
        artifact_id: artifact.id,
        version: version.version.clone(),
        consumer: caller.principal.display_name(),
        purpose: purpose.map(str::to_owned),
        outcome,
        at_ms: crate::db::now_ms(),
    };
    Ok(store.access_log.write(pull).await?)
}

/// `true` unless an Accept header lists types and none matches `media_type`.
fn accepts(headers: &HeaderMap, media_type: &str) -> bool {
    let Some(accept) = headers.get(header::ACCEPT).and_then(|value| value.to_str().ok()) else { return true };
    let (family, _) = media_type.split_once('/').unwrap_or((media_type, ""));
    accept
        .split(',')
        .map(|entry| entry.split(';').next().unwrap_or("").trim())
        .any(|range| range == "*/*" || range == media_type || range.strip_suffix("/*").is_some_and(|prefix| prefix == family))
}

/// Yanks (or restores) a version: still resolvable by exact pins, hidden from search.
#[utoipa::path(post, path = "/api/artifacts/{org}/{name}/versions/{version}/yank", tag = "artifacts",
    params(("org" = String, Path), ("name" = String, Path), ("version" = String, Path)), request_body = YankRequest,
    responses((status = 200, body = Manifest), (status = 400, body = Problem), (status = 401, body = Problem), (status = 403, body = Problem), (status = 404, body = Problem)),
    security(("token" = [])))]
pub(super) async fn yank(
    StateOf(store): StateOf<State>,
    caller: Caller,
    Path((org, name, version)): Path<(String, String, String)>,
    request: Result<Json<YankRequest>, JsonRejection>,
) -> Result<Json<Manifest>, ApiError> {
    let (artifact, _, _, mut found) = visible_version_record(&store, &caller, &org, &name, &version).await?;
    require_producer_write(&caller, &artifact)?;
    let Json(request) = request?;
    store.db.set_yanked(found.id, request.yanked).await?;
    found.yanked = request.yanked;
    Ok(Json(manifest_of(&found)?))
}

/// For a caller who may see the artifact: `Ok` for its maintainers and owners with a publish
/// token, `403` for other members of any organisation, `401` for anonymous callers.
fn require_producer_write(caller: &Caller, artifact: &ArtifactName) -> Result<(), ApiError> {
    if caller.principal.may_act_for(artifact.org(), Role::Maintainer, true) {
        Ok(())
    } else if caller.principal.org().is_some() {
        Err(ApiError::forbidden(format!("only maintainers of `{}` with a publish token may do this", artifact.org())))
    } else {
        Err(ApiError::unauthorized("this needs a token (`Authorization: Bearer umbra_…`)"))
    }
}

/// Replaces an artifact's sovereignty policy.
#[utoipa::path(put, path = "/api/artifacts/{org}/{name}/policy", tag = "artifacts",
    params(("org" = String, Path), ("name" = String, Path)), request_body = Policy,
    responses((status = 200, body = Policy), (status = 400, body = Problem), (status = 401, body = Problem), (status = 403, body = Problem), (status = 404, body = Problem)),
    security(("token" = [])))]
pub(super) async fn set_policy(
    StateOf(store): StateOf<State>,
    caller: Caller,
    Path((org, name)): Path<(String, String)>,
    request: Result<Json<Policy>, JsonRejection>,
) -> Result<Json<Policy>, ApiError> {
    let artifact = artifact_from_path(&org, &name)?;
    let (record, _) = visible_artifact(&store, &caller, &artifact).await?;
    require_producer_write(&caller, &artifact)?;
    let Json(policy) = request?;
    policy.validate().map_err(|error| ApiError::bad_request(error.to_string()))?;
    store.db.set_policy(record.id, &policy).await?;
    Ok(Json(policy))
}

/// The artifact's access log (newest first, at most 1,000 entries): for its producer's members
/// only.
#[utoipa::path(get, path = "/api/artifacts/{org}/{name}/log", tag = "artifacts",
    params(("org" = String, Path), ("name" = String, Path)),
    responses((status = 200, body = AccessLog), (status = 400, body = Problem), (status = 401, body = Problem), (status = 403, body = Problem), (status = 404, body = Problem)),
    security(("token" = [])))]
pub(super) async fn access_log(
    StateOf(store): StateOf<State>,
    caller: Caller,
    Path((org, name)): Path<(String, String)>,
) -> Result<Json<AccessLog>, ApiError> {
    let artifact = artifact_from_path(&org, &name)?;
    let (record, seen) = visible_artifact(&store, &caller, &artifact).await?;
    if !seen.producer {
        return Err(ApiError::forbidden(format!("only members of `{}` may read its access log", artifact.org())));
    }
    Ok(Json(AccessLog { artifact: artifact.to_string(), entries: store.db.access_log(record.id, 1000).await? }))
}
