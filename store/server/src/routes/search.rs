//! Discovery: full-text and structured search over the versions the caller may see. The index
//! narrows the candidates (full text, kind, `(facet, value)` terms); visibility
//! ([`umbra_store::decide`]), pattern unification and requirement matching then decide each
//! hit, so results, counts and facets only ever hold what the caller may see.

use axum::Json;
use axum::extract::rejection::QueryRejection;
use axum::extract::{Query, State as StateOf};
use umbra_store::api::{Facets, MAX_PAGE_SIZE, Problem, SearchHit, SearchQuery, SearchResponse};
use umbra_store::{Access, ArtifactKind, ArtifactName, ArtifactRequest, AtomPattern, Manifest, OrgName, decide};

use super::{Caller, State};
use crate::db::search_words;
use crate::error::ApiError;
use crate::repo::IndexQuery;

/// The `(facet, value)` terms a version is found by.
pub(super) fn terms_of(manifest: &Manifest) -> Vec<(&'static str, String)> {
    let mut terms: Vec<(&'static str, String)> = Vec::new();
    for model in &manifest.interface.models {
        terms.extend(model.add.iter().map(|atom| ("achieves", atom.predicate.to_lowercase())));
        terms.extend(model.pre.iter().map(|literal| ("requires", literal.atom.predicate.to_lowercase())));
        terms.extend(model.del.iter().map(|atom| ("deletes", atom.predicate.to_lowercase())));
    }
    terms.extend(manifest.interface.node_kinds.iter().map(|kind| ("node_kind", kind.clone())));
    terms.extend(manifest.interface.actions.iter().map(|action| ("action", action.to_lowercase())));
    terms.extend(manifest.dependencies.iter().map(|dependency| ("uses", dependency.artifact.clone())));
    for (facet, artifact_facet, references) in [
        ("derived_from", "derived_from_artifact", &manifest.provenance.derived_from),
        ("learned_from", "learned_from_artifact", &manifest.provenance.learned_from),
    ] {
        for reference in references {
            terms.push((facet, reference.clone()));
            terms.extend(reference.split_once('@').map(|(artifact, _)| (artifact_facet, artifact.to_owned())));
        }
    }
    terms.sort();
    terms.dedup();
    terms
}

/// The full-text words of a version: its name, kind, description, tags and model names.
pub(super) fn text_of(manifest: &Manifest) -> String {
    let models = manifest.interface.models.iter().map(|model| model.name.as_str());
    let parts = [manifest.artifact.as_str(), manifest.kind.as_str(), manifest.description.as_str()]
        .into_iter()
        .chain(manifest.tags.iter().map(String::as_str))
        .chain(models);
    search_words(&parts.collect::<Vec<_>>().join(" ")).join(" ")
}

/// Searches the versions (not yanked) the caller may see.
#[utoipa::path(get, path = "/api/search", tag = "discovery", params(SearchQuery),
    responses((status = 200, body = SearchResponse), (status = 400, body = Problem), (status = 401, body = Problem)),
    security((), ("token" = [])))]
pub(super) async fn search(
    StateOf(store): StateOf<State>,
    caller: Caller,
    query: Result<Query<SearchQuery>, QueryRejection>,
) -> Result<Json<SearchResponse>, ApiError> {
    let Query(query) = query?;
    let bad = |error: &dyn std::fmt::Display| ApiError::bad_request(error.to_string());
    let pattern = |text: &Option<String>| text.as_deref().map(AtomPattern::parse).transpose().map_err(|error| bad(&error));
    let (achieves, requires, deletes) = (pattern(&query.achieves)?, pattern(&query.requires)?, pattern(&query.deletes)?);
    let uses = query.uses.as_deref().map(str::parse::<ArtifactRequest>).transpose().map_err(|error| bad(&error))?;
    let kind = query.kind.as_deref().map(str::parse::<ArtifactKind>).transpose().map_err(|error| bad(&error))?;
    let per_page = query.per_page.unwrap_or(20).clamp(1, MAX_PAGE_SIZE);
    let page = query.page.unwrap_or(1).max(1);
    let words = query.q.as_deref().map(search_words).unwrap_or_default();

    let mut terms: Vec<(&'static str, String)> = Vec::new();
    terms.extend(achieves.iter().map(|p| ("achieves", p.predicate.clone())));
    terms.extend(requires.iter().map(|p| ("requires", p.predicate.clone())));
    terms.extend(deletes.iter().map(|p| ("deletes", p.predicate.clone())));
    terms.extend(query.node_kind.iter().map(|kind| ("node_kind", kind.clone())));
    terms.extend(query.action.iter().map(|action| ("action", action.to_lowercase())));
    terms.extend(uses.iter().map(|uses| ("uses", uses.artifact.to_string())));
    for (facet, artifact_facet, reference) in
        [("derived_from", "derived_from_artifact", &query.derived_from), ("learned_from", "learned_from_artifact", &query.learned_from)]
    {
        if let Some(reference) = reference {
            if reference.contains('@') {
                let pinned: umbra_store::VersionRef = reference.parse().map_err(|error| bad(&error))?;
                terms.push((facet, pinned.to_string()));
            } else {
                let artifact: ArtifactName = reference.parse().map_err(|error| bad(&error))?;
                terms.push((artifact_facet, artifact.to_string()));
            }
        }
    }
    let kind_name = kind.map(ArtifactKind::as_str);
    let candidates = store.db.search(&IndexQuery { words: &words, kind: kind_name, terms: &terms }).await?;

    let uses_name = uses.as_ref().map(|uses| uses.artifact.to_string());
    let structured = achieves.is_some() || requires.is_some() || deletes.is_some();
    let mut visible = Vec::new();
    for candidate in candidates {
        let Ok(org) = OrgName::new(&candidate.org) else { continue };
        if let Access::Visible { granularity, .. } = decide(&candidate.policy, &org, &caller.principal) {
            visible.extend(candidate.version_ids.iter().map(|&id| (id, granularity)));
        }
    }
    let ids: Vec<i64> = visible.iter().map(|(id, _)| *id).collect();
    let manifests = store.manifests.get(&store.db, &ids).await?;
    let matches = |model: &&umbra_store::ExposedModel| {
        achieves.as_ref().is_none_or(|p| p.achieved_by(model))
            && requires.as_ref().is_none_or(|p| model.pre.iter().any(|literal| p.unifies_with(&literal.atom)))
            && deletes.as_ref().is_none_or(|p| model.del.iter().any(|atom| p.unifies_with(atom)))
    };
    // Every hit the caller may see (for the total and the facets); the page is built from them.
    let mut hits = Vec::new();
    for (id, granularity) in visible {
        let Some(manifest) = manifests.get(&id) else { continue };
        if let (Some(uses), Some(uses_name)) = (&uses, &uses_name)
            && !manifest.dependencies.iter().any(|d| {
                d.artifact == *uses_name
                    && uses.requirement.as_ref().is_none_or(|req| semver::Version::parse(&d.version).is_ok_and(|v| req.matches(&v)))
            })
        {
            continue;
        }
        if structured && !manifest.interface.models.iter().any(|model| matches(&model)) {
            continue;
        }
        hits.push((manifest, granularity));
    }
    let mut facets = Facets::default();
    for (manifest, ..) in &hits {
        *facets.kind.entry(manifest.kind.as_str().to_owned()).or_default() += 1;
        *facets.org.entry(manifest.artifact.split('/').next().unwrap_or_default().to_owned()).or_default() += 1;
    }
    let total = hits.len() as u64;
    let start = usize::try_from((u64::from(page) - 1) * u64::from(per_page)).unwrap_or(usize::MAX);
    let hits = hits
        .into_iter()
        .skip(start)
        .take(per_page as usize)
        .map(|(manifest, granularity)| SearchHit {
            artifact: manifest.artifact.clone(),
            version: manifest.version.clone(),
            kind: manifest.kind,
            description: manifest.description.clone(),
            tags: manifest.tags.clone(),
            granularity,
            models: manifest.interface.models.iter().filter(|model| matches(model)).map(|model| model.name.clone()).collect(),
        })
        .collect();
    Ok(Json(SearchResponse { total, page, per_page, facets, hits }))
}
