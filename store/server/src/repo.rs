//! The store's records in the index: organisations, members and tokens; artifacts, versions,
//! their search terms and the access log. Each write that must be atomic is one transaction.

use std::fmt::Write as _;

use sqlx::Row as _;
use umbra_store::Policy;
use umbra_store::api::AccessLogEntry;
use umbra_store::policy::{Role, Scope};

use crate::db::{Backend, Db, DbError, int, json, now_ms, opt_int, opt_text, text};

/// A token's holder, as authentication finds it.
#[derive(Clone, Debug)]
pub struct TokenRecord {
    /// The token's id.
    pub id: i64,
    /// The member's id.
    pub member_id: i64,
    /// The organisation.
    pub org: String,
    /// The member's name.
    pub member: String,
    /// The member's role.
    pub role: Role,
    /// The token's scope.
    pub scope: Scope,
    /// Expiry (ms).
    pub expires_ms: i64,
    /// When it was revoked (ms), if it was.
    pub revoked_ms: Option<i64>,
}

/// An artifact row.
#[derive(Clone, Debug)]
pub struct ArtifactRecord {
    /// Its id.
    pub id: i64,
    /// The producing organisation.
    pub org: String,
    /// Its name.
    pub name: String,
    /// Its kind.
    pub kind: String,
    /// Its policy.
    pub policy: Policy,
}

/// A version row.
#[derive(Clone, Debug)]
pub struct VersionRecord {
    /// Its id.
    pub id: i64,
    /// The version.
    pub version: String,
    /// The body's digest.
    pub digest: String,
    /// Yanked?
    pub yanked: bool,
    /// Published (ms).
    pub published_ms: i64,
    /// The manifest JSON.
    pub manifest: String,
}

/// A version to insert, with what the index derives from its manifest.
pub struct NewVersion<'a> {
    /// The producing organisation.
    pub org: &'a str,
    /// The artifact's name.
    pub name: &'a str,
    /// The policy to set (or to create the artifact with; default: private).
    pub policy: Option<&'a Policy>,
    /// The manifest (version, kind, digest, size and time are read from it).
    pub manifest: &'a umbra_store::Manifest,
    /// The manifest as stored (JSON).
    pub manifest_json: &'a str,
    /// The full-text words.
    pub search_text: &'a str,
    /// `(facet, value)` search terms.
    pub terms: &'a [(&'static str, String)],
}

/// One pull, for the access log.
#[derive(Clone, Debug)]
pub struct Pull {
    /// The artifact's id.
    pub artifact_id: i64,
    /// The pulled version.
    pub version: String,
    /// `org/member` or `anonymous`.
    pub consumer: String,
    /// The stated purpose.
    pub purpose: Option<String>,
    /// `full`, `interface` or `refused`.
    pub outcome: &'static str,
    /// When (ms since the Unix epoch).
    pub at_ms: i64,
}

/// What inserting a version did.
#[derive(Debug)]
pub enum Inserted {
    /// It is new.
    Created,
    /// The version exists with these bytes (the same or not: the caller compares digests).
    Exists(VersionRecord),
    /// The artifact exists with another kind.
    KindMismatch(String),
}

/// An artifact with its organisation's name (a `WHERE` clause follows).
const ARTIFACT_COLUMNS: &str = "SELECT a.id, o.name AS org, a.name, a.kind, a.policy FROM artifacts a JOIN orgs o ON o.id = a.org_id";

/// A version's columns (a `WHERE` clause follows).
const VERSION_COLUMNS: &str = "SELECT id, version, digest, yanked, published_ms, manifest FROM versions";

/// A token with its holder's organisation, name and role (a `WHERE` clause follows).
const TOKEN_WITH_HOLDER: &str = "SELECT t.id, t.member_id, o.name AS org, m.name AS member, m.role, t.scope, t.expires_ms, t.revoked_ms \
     FROM tokens t JOIN members m ON m.id = t.member_id JOIN orgs o ON o.id = m.org_id";

fn parse_role(value: &str) -> Result<Role, DbError> {
    Role::parse(value).ok_or_else(|| DbError::Corrupt { what: "role", message: value.to_owned() })
}

impl Db {
    /// Creates an organisation with its owner member and the owner's first token; `None` if the
    /// organisation exists.
    pub async fn create_org(&self, org: &str, owner: &str, token_hash: &str, expires_ms: i64) -> Result<Option<i64>, DbError> {
        let now = now_ms();
        let mut tx = self.pool().begin().await?;
        let inserted = sqlx::query("INSERT INTO orgs (name, created_ms) VALUES ($1, $2) ON CONFLICT (name) DO NOTHING RETURNING id")
            .bind(org)
            .bind(now)
            .fetch_optional(&mut *tx)
            .await?;
        let Some(row) = inserted else { return Ok(None) };
        let org_id = int(&row, "id")?;
        let member = sqlx::query("INSERT INTO members (org_id, name, role, created_ms) VALUES ($1, $2, $3, $4) RETURNING id")
            .bind(org_id)
            .bind(owner)
            .bind(Role::Owner.as_str())
            .bind(now)
            .fetch_one(&mut *tx)
            .await?;
        let token =
            insert_token(&mut tx, int(&member, "id")?, token_hash, Scope::Publish, "created with the organisation", expires_ms).await?;
        tx.commit().await?;
        Ok(Some(token))
    }

    /// Adds a member to `org` with a first token; `None` if the member exists.
    pub async fn add_member(&self, org: &str, member: &str, role: Role, token_hash: &str, expires_ms: i64) -> Result<Option<i64>, DbError> {
        let mut tx = self.pool().begin().await?;
        let inserted = sqlx::query(
            "INSERT INTO members (org_id, name, role, created_ms) SELECT id, $2, $3, $4 FROM orgs WHERE name = $1 ON CONFLICT (org_id, name) DO NOTHING RETURNING id",
        )
        .bind(org)
        .bind(member)
        .bind(role.as_str())
        .bind(now_ms())
        .fetch_optional(&mut *tx)
        .await?;
        let Some(row) = inserted else { return Ok(None) };
        let scope = if role >= Role::Maintainer { Scope::Publish } else { Scope::Read };
        let token = insert_token(&mut tx, int(&row, "id")?, token_hash, scope, "created with the membership", expires_ms).await?;
        tx.commit().await?;
        Ok(Some(token))
    }

    /// Adds a token for a member.
    pub async fn create_token(&self, member_id: i64, token_hash: &str, scope: Scope, label: &str, expires_ms: i64) -> Result<i64, DbError> {
        let mut tx = self.pool().begin().await?;
        let id = insert_token(&mut tx, member_id, token_hash, scope, label, expires_ms).await?;
        tx.commit().await?;
        Ok(id)
    }

    /// The token whose hash is `hash`, with its holder.
    pub async fn token_by_hash(&self, hash: &str) -> Result<Option<TokenRecord>, DbError> {
        let row = sqlx::query(&format!("{TOKEN_WITH_HOLDER} WHERE t.hash = $1")).bind(hash).fetch_optional(self.pool()).await?;
        row.map(|row| token_record(&row)).transpose()
    }

    /// The token `id` with its holder.
    pub async fn token_by_id(&self, id: i64) -> Result<Option<TokenRecord>, DbError> {
        let row = sqlx::query(&format!("{TOKEN_WITH_HOLDER} WHERE t.id = $1")).bind(id).fetch_optional(self.pool()).await?;
        row.map(|row| token_record(&row)).transpose()
    }

    /// Revokes a token (idempotent).
    pub async fn revoke_token(&self, id: i64) -> Result<(), DbError> {
        sqlx::query("UPDATE tokens SET revoked_ms = $2 WHERE id = $1 AND revoked_ms IS NULL")
            .bind(id)
            .bind(now_ms())
            .execute(self.pool())
            .await?;
        Ok(())
    }

    /// The artifact `org/name`.
    pub async fn artifact(&self, org: &str, name: &str) -> Result<Option<ArtifactRecord>, DbError> {
        let row = sqlx::query(&format!("{ARTIFACT_COLUMNS} WHERE o.name = $1 AND a.name = $2"))
            .bind(org)
            .bind(name)
            .fetch_optional(self.pool())
            .await?;
        row.as_ref().map(artifact_record).transpose()
    }

    /// The artifact's versions, oldest first.
    pub async fn versions(&self, artifact_id: i64) -> Result<Vec<VersionRecord>, DbError> {
        let rows =
            sqlx::query(&format!("{VERSION_COLUMNS} WHERE artifact_id = $1 ORDER BY id")).bind(artifact_id).fetch_all(self.pool()).await?;
        rows.iter().map(version_record).collect()
    }

    /// One version of an artifact.
    pub async fn version(&self, artifact_id: i64, version: &str) -> Result<Option<VersionRecord>, DbError> {
        let row = sqlx::query(&format!("{VERSION_COLUMNS} WHERE artifact_id = $1 AND version = $2"))
            .bind(artifact_id)
            .bind(version)
            .fetch_optional(self.pool())
            .await?;
        row.as_ref().map(version_record).transpose()
    }

    /// Inserts a version (creating its artifact, or replacing the artifact's policy when given)
    /// in one transaction. A version that exists — found first, or inserted concurrently by
    /// another replica — is returned for the caller to compare.
    pub async fn insert_version(&self, new: &NewVersion<'_>) -> Result<Inserted, DbError> {
        match self.try_insert_version(new).await {
            Err(error) if error.is_unique_violation() => {}
            other => return other,
        }
        // Another publisher committed the same version first.
        let artifact =
            self.artifact(new.org, new.name).await?.ok_or(DbError::Corrupt { what: "artifact", message: "vanished".to_owned() })?;
        let existing = self
            .version(artifact.id, &new.manifest.version)
            .await?
            .ok_or(DbError::Corrupt { what: "version", message: "vanished".to_owned() })?;
        Ok(Inserted::Exists(existing))
    }

    async fn try_insert_version(&self, new: &NewVersion<'_>) -> Result<Inserted, DbError> {
        let manifest = new.manifest;
        let mut tx = self.pool().begin().await?;
        let default_policy = serde_json::to_string(&Policy::default()).unwrap_or_default();
        sqlx::query(
            "INSERT INTO artifacts (org_id, name, kind, policy, created_ms) SELECT id, $2, $3, $4, $5 FROM orgs WHERE name = $1 \
             ON CONFLICT (org_id, name) DO NOTHING",
        )
        .bind(new.org)
        .bind(new.name)
        .bind(manifest.kind.as_str())
        .bind(&default_policy)
        .bind(manifest.provenance.published_at_ms)
        .execute(&mut *tx)
        .await?;
        let artifact = sqlx::query(&format!("{ARTIFACT_COLUMNS} WHERE o.name = $1 AND a.name = $2"))
            .bind(new.org)
            .bind(new.name)
            .fetch_one(&mut *tx)
            .await?;
        let artifact_id = int(&artifact, "id")?;
        let kind = text(&artifact, "kind")?;
        if kind != manifest.kind.as_str() {
            return Ok(Inserted::KindMismatch(kind));
        }
        let existing = sqlx::query(&format!("{VERSION_COLUMNS} WHERE artifact_id = $1 AND version = $2"))
            .bind(artifact_id)
            .bind(&manifest.version)
            .fetch_optional(&mut *tx)
            .await?;
        if let Some(row) = existing {
            return Ok(Inserted::Exists(version_record(&row)?));
        }
        if let Some(policy) = new.policy {
            let policy = serde_json::to_string(policy).unwrap_or_default();
            sqlx::query("UPDATE artifacts SET policy = $2 WHERE id = $1").bind(artifact_id).bind(policy).execute(&mut *tx).await?;
        }
        let row = sqlx::query(
            "INSERT INTO versions (artifact_id, version, digest, size_bytes, manifest, yanked, published_ms, search_text) \
             VALUES ($1, $2, $3, $4, $5, 0, $6, $7) RETURNING id",
        )
        .bind(artifact_id)
        .bind(&manifest.version)
        .bind(&manifest.digest)
        .bind(i64::try_from(manifest.size_bytes).unwrap_or(i64::MAX))
        .bind(new.manifest_json)
        .bind(manifest.provenance.published_at_ms)
        .bind(new.search_text)
        .fetch_one(&mut *tx)
        .await?;
        let version_id = int(&row, "id")?;
        if self.backend() == Backend::Sqlite {
            sqlx::query("INSERT INTO version_fts (rowid, search_text) VALUES ($1, $2)")
                .bind(version_id)
                .bind(new.search_text)
                .execute(&mut *tx)
                .await?;
        }
        for (facet, value) in new.terms {
            sqlx::query("INSERT INTO version_terms (version_id, facet, value) VALUES ($1, $2, $3)")
                .bind(version_id)
                .bind(*facet)
                .bind(value)
                .execute(&mut *tx)
                .await?;
        }
        tx.commit().await?;
        Ok(Inserted::Created)
    }

    /// Replaces an artifact's policy.
    pub async fn set_policy(&self, artifact_id: i64, policy: &Policy) -> Result<(), DbError> {
        let policy = serde_json::to_string(policy).unwrap_or_default();
        sqlx::query("UPDATE artifacts SET policy = $2 WHERE id = $1").bind(artifact_id).bind(policy).execute(self.pool()).await?;
        Ok(())
    }

    /// Yanks or un-yanks a version.
    pub async fn set_yanked(&self, version_id: i64, yanked: bool) -> Result<(), DbError> {
        sqlx::query("UPDATE versions SET yanked = $2 WHERE id = $1").bind(version_id).bind(i64::from(yanked)).execute(self.pool()).await?;
        Ok(())
    }

    /// Writes pulls to the access log in one transaction.
    pub async fn log_accesses(&self, pulls: &[Pull]) -> Result<(), DbError> {
        let mut tx = self.pool().begin().await?;
        for pull in pulls {
            sqlx::query("INSERT INTO access_log (artifact_id, version, consumer, purpose, outcome, at_ms) VALUES ($1, $2, $3, $4, $5, $6)")
                .bind(pull.artifact_id)
                .bind(&pull.version)
                .bind(&pull.consumer)
                .bind(pull.purpose.as_deref())
                .bind(pull.outcome)
                .bind(pull.at_ms)
                .execute(&mut *tx)
                .await?;
        }
        tx.commit().await?;
        Ok(())
    }

    /// The newest `limit` entries of an artifact's access log.
    pub async fn access_log(&self, artifact_id: i64, limit: i64) -> Result<Vec<AccessLogEntry>, DbError> {
        let rows = sqlx::query(
            "SELECT version, consumer, purpose, outcome, at_ms FROM access_log WHERE artifact_id = $1 ORDER BY id DESC LIMIT $2",
        )
        .bind(artifact_id)
        .bind(limit)
        .fetch_all(self.pool())
        .await?;
        rows.iter()
            .map(|row| {
                Ok(AccessLogEntry {
                    version: text(row, "version")?,
                    consumer: text(row, "consumer")?,
                    purpose: opt_text(row, "purpose")?,
                    outcome: text(row, "outcome")?,
                    at_ms: int(row, "at_ms")?,
                })
            })
            .collect()
    }
}

async fn insert_token(
    tx: &mut sqlx::Transaction<'_, sqlx::Any>,
    member_id: i64,
    hash: &str,
    scope: Scope,
    label: &str,
    expires_ms: i64,
) -> Result<i64, DbError> {
    let row = sqlx::query(
        "INSERT INTO tokens (member_id, hash, scope, label, created_ms, expires_ms) VALUES ($1, $2, $3, $4, $5, $6) RETURNING id",
    )
    .bind(member_id)
    .bind(hash)
    .bind(scope.as_str())
    .bind(label)
    .bind(now_ms())
    .bind(expires_ms)
    .fetch_one(&mut **tx)
    .await?;
    int(&row, "id")
}

fn token_record(row: &sqlx::any::AnyRow) -> Result<TokenRecord, DbError> {
    let scope = text(row, "scope")?;
    Ok(TokenRecord {
        id: int(row, "id")?,
        member_id: int(row, "member_id")?,
        org: text(row, "org")?,
        member: text(row, "member")?,
        role: parse_role(&text(row, "role")?)?,
        scope: Scope::parse(&scope).ok_or(DbError::Corrupt { what: "scope", message: scope })?,
        expires_ms: int(row, "expires_ms")?,
        revoked_ms: opt_int(row, "revoked_ms")?,
    })
}

fn artifact_record(row: &sqlx::any::AnyRow) -> Result<ArtifactRecord, DbError> {
    Ok(ArtifactRecord {
        id: int(row, "id")?,
        org: text(row, "org")?,
        name: text(row, "name")?,
        kind: text(row, "kind")?,
        policy: json(row, "policy", "policy")?,
    })
}

fn version_record(row: &sqlx::any::AnyRow) -> Result<VersionRecord, DbError> {
    Ok(VersionRecord {
        id: int(row, "id")?,
        version: text(row, "version")?,
        digest: text(row, "digest")?,
        yanked: int(row, "yanked")? != 0,
        published_ms: int(row, "published_ms")?,
        manifest: text(row, "manifest")?,
    })
}

/// A search candidate: an artifact with what visibility needs and its matching versions
/// (their manifests are fetched for the visible ones only, [`Db::manifests`]).
#[derive(Debug)]
pub struct Candidate {
    /// The producing organisation.
    pub org: String,
    /// The artifact's policy.
    pub policy: Policy,
    /// The matching versions' ids, in publication order.
    pub version_ids: Vec<i64>,
}

/// The index side of a search: full-text words, kind and `(facet, value)` terms that must all
/// hold; yanked versions are left out.
pub struct IndexQuery<'a> {
    /// Full-text words (all must occur).
    pub words: &'a [String],
    /// The artifact kind.
    pub kind: Option<&'a str>,
    /// Terms.
    pub terms: &'a [(&'static str, String)],
}

impl Db {
    /// The versions matching `query`, one row per artifact (a thousand matching versions are a
    /// few rows, not a thousand), in a stable order (organisation, artifact, publication).
    pub async fn search(&self, query: &IndexQuery<'_>) -> Result<Vec<Candidate>, DbError> {
        let mut sql = format!(
            "SELECT o.name AS org, a.policy AS policy, {} AS ids \
             FROM versions v JOIN artifacts a ON a.id = v.artifact_id JOIN orgs o ON o.id = a.org_id WHERE v.yanked = 0",
            self.backend().id_list()
        );
        let mut parameter = 0;
        let mut next = || {
            parameter += 1;
            parameter
        };
        if !query.words.is_empty() {
            sql.push_str(" AND ");
            sql.push_str(&self.backend().full_text_condition(next()));
        }
        if query.kind.is_some() {
            let _ = write!(sql, " AND a.kind = ${}", next());
        }
        for _ in query.terms {
            let (facet, value) = (next(), next());
            // Driven by the terms' index: the versions holding the term, then looked up by id.
            let _ = write!(sql, " AND v.id IN (SELECT t.version_id FROM version_terms t WHERE t.facet = ${facet} AND t.value = ${value})");
        }
        sql.push_str(" GROUP BY a.id, o.name, a.name, a.policy ORDER BY o.name, a.name");
        let mut statement = sqlx::query(&sql);
        if !query.words.is_empty() {
            statement = statement.bind(self.backend().full_text_query(query.words));
        }
        if let Some(kind) = query.kind {
            statement = statement.bind(kind);
        }
        for (facet, value) in query.terms {
            statement = statement.bind(*facet).bind(value.as_str());
        }
        let rows = statement.fetch_all(self.pool()).await?;
        rows.iter()
            .map(|row| {
                let ids = text(row, "ids")?;
                let mut version_ids = ids
                    .split(',')
                    .map(|id| {
                        id.trim().parse::<i64>().map_err(|error| DbError::Corrupt { what: "version id list", message: error.to_string() })
                    })
                    .collect::<Result<Vec<_>, _>>()?;
                version_ids.sort_unstable();
                Ok(Candidate { org: text(row, "org")?, policy: json(row, "policy", "policy")?, version_ids })
            })
            .collect()
    }

    /// The manifests (JSON) of the versions `ids`, as `(id, manifest)` in any order.
    pub async fn manifests(&self, ids: &[i64]) -> Result<Vec<(i64, String)>, DbError> {
        let mut found = Vec::with_capacity(ids.len());
        // At most 500 parameters a statement (SQLite allows 32,766, PostgreSQL 65,535).
        for chunk in ids.chunks(500) {
            let placeholders: Vec<String> = (1..=chunk.len()).map(|n| format!("${n}")).collect();
            let sql = format!("SELECT id, manifest FROM versions WHERE id IN ({})", placeholders.join(", "));
            let mut statement = sqlx::query(&sql);
            for id in chunk {
                statement = statement.bind(*id);
            }
            for row in statement.fetch_all(self.pool()).await? {
                found.push((int(&row, "id")?, text(&row, "manifest")?));
            }
        }
        Ok(found)
    }

    /// The number of published versions.
    pub async fn count_versions(&self) -> Result<i64, DbError> {
        let row = sqlx::query("SELECT COUNT(*) AS n FROM versions").fetch_one(self.pool()).await?;
        Ok(row.try_get::<i64, _>("n")?)
    }

    /// Answers once the index does (for health checks).
    pub async fn ping(&self) -> Result<(), DbError> {
        sqlx::query("SELECT 1").execute(self.pool()).await?;
        Ok(())
    }
}
