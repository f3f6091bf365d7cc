//! The metadata index: one code path over SQLite (embedded: WAL, foreign keys,
//! `synchronous=FULL`) and PostgreSQL (shared by stateless replicas), through sqlx's `Any`
//! driver. The SQL is portable (`$n` parameters, `RETURNING`, `ON CONFLICT`) except the schema
//! and full-text search, which [`Backend`] picks.

use std::sync::Once;

use sqlx::any::{AnyPoolOptions, AnyRow};
use sqlx::{AnyPool, Executor as _, Row as _};
use thiserror::Error;

/// Which database engine holds the index.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Backend {
    /// SQLite in the data directory.
    Sqlite,
    /// PostgreSQL.
    Postgres,
}

/// A database failure (connection, SQL, a corrupt row).
#[derive(Debug, Error)]
pub enum DbError {
    /// The URL names no supported database.
    #[error("unsupported database URL `{0}` (expected `sqlite://PATH` or `postgres://…`)")]
    Url(String),
    /// sqlx's error.
    #[error(transparent)]
    Sql(#[from] sqlx::Error),
    /// A stored row does not read back.
    #[error("a stored {what} does not read back: {message}")]
    Corrupt {
        /// What was read.
        what: &'static str,
        /// Why it failed.
        message: String,
    },
}

impl DbError {
    /// `true` for a unique-constraint violation (a concurrent insert of the same key).
    pub fn is_unique_violation(&self) -> bool {
        matches!(self, Self::Sql(sqlx::Error::Database(error)) if error.is_unique_violation())
    }
}

/// Versioned migrations, applied in order at start; each backend has its own schema text.
const MIGRATIONS: &[(i64, &str, &str)] =
    &[(1, include_str!("../migrations/0001_sqlite.sql"), include_str!("../migrations/0001_postgres.sql"))];

/// The index database.
#[derive(Clone)]
pub struct Db {
    pool: AnyPool,
    backend: Backend,
}

static DRIVERS: Once = Once::new();

impl Db {
    /// Connects to `url` (`sqlite://PATH?mode=rwc` or `postgres://…`) and applies pending
    /// migrations.
    pub async fn connect(url: &str, max_connections: u32) -> Result<Self, DbError> {
        DRIVERS.call_once(sqlx::any::install_default_drivers);
        let backend = if url.starts_with("sqlite:") {
            Backend::Sqlite
        } else if url.starts_with("postgres://") || url.starts_with("postgresql://") {
            Backend::Postgres
        } else {
            return Err(DbError::Url(url.to_owned()));
        };
        let pool = AnyPoolOptions::new()
            .max_connections(max_connections)
            .after_connect(|connection, _| {
                Box::pin(async move {
                    if connection.backend_name() == "SQLite" {
                        for pragma in
                            ["PRAGMA journal_mode=WAL", "PRAGMA synchronous=FULL", "PRAGMA foreign_keys=ON", "PRAGMA busy_timeout=10000"]
                        {
                            connection.execute(pragma).await?;
                        }
                    }
                    Ok(())
                })
            })
            .connect(url)
            .await?;
        let db = Self { pool, backend };
        db.migrate().await?;
        Ok(db)
    }

    /// The engine behind the index.
    pub fn backend(&self) -> Backend {
        self.backend
    }

    /// The connection pool, for the store's queries.
    pub fn pool(&self) -> &AnyPool {
        &self.pool
    }

    async fn migrate(&self) -> Result<(), DbError> {
        let mut tx = self.pool.begin().await?;
        if self.backend == Backend::Postgres {
            // Replicas starting together apply each migration once.
            tx.execute("SELECT pg_advisory_xact_lock(7206150)").await?;
        }
        tx.execute("CREATE TABLE IF NOT EXISTS schema_migrations (version BIGINT PRIMARY KEY, applied_ms BIGINT NOT NULL)").await?;
        let applied: Vec<i64> = sqlx::query("SELECT version FROM schema_migrations")
            .fetch_all(&mut *tx)
            .await?
            .iter()
            .map(|row| row.get::<i64, _>(0))
            .collect();
        for (version, sqlite, postgres) in MIGRATIONS {
            if applied.contains(version) {
                continue;
            }
            let sql = if self.backend == Backend::Sqlite { sqlite } else { postgres };
            sqlx::raw_sql(sql).execute(&mut *tx).await?;
            sqlx::query("INSERT INTO schema_migrations (version, applied_ms) VALUES ($1, $2)")
                .bind(version)
                .bind(now_ms())
                .execute(&mut *tx)
                .await?;
        }
        tx.commit().await?;
        Ok(())
    }
}

/// Milliseconds since the Unix epoch.
pub fn now_ms() -> i64 {
    let since = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap_or_default();
    i64::try_from(since.as_millis()).unwrap_or(i64::MAX)
}

/// Reads a text column.
pub fn text(row: &AnyRow, column: &str) -> Result<String, DbError> {
    row.try_get::<String, _>(column).map_err(DbError::from)
}

/// Reads an integer column.
pub fn int(row: &AnyRow, column: &str) -> Result<i64, DbError> {
    row.try_get::<i64, _>(column).map_err(DbError::from)
}

/// Reads a nullable integer column.
pub fn opt_int(row: &AnyRow, column: &str) -> Result<Option<i64>, DbError> {
    row.try_get::<Option<i64>, _>(column).map_err(DbError::from)
}

/// Reads a nullable text column.
pub fn opt_text(row: &AnyRow, column: &str) -> Result<Option<String>, DbError> {
    row.try_get::<Option<String>, _>(column).map_err(DbError::from)
}

/// Reads a JSON text column into `T`.
pub fn json<T: serde::de::DeserializeOwned>(row: &AnyRow, column: &str, what: &'static str) -> Result<T, DbError> {
    serde_json::from_str(&text(row, column)?).map_err(|error| DbError::Corrupt { what, message: error.to_string() })
}

/// The words of a search text or query: lower-case runs of letters and digits. Both engines
/// index and query exactly these words (their tokenizers then agree), and no user text reaches
/// the FTS5 or `tsquery` syntax.
pub fn search_words(text: &str) -> Vec<String> {
    text.split(|c: char| !c.is_alphanumeric()).filter(|word| !word.is_empty()).map(str::to_lowercase).take(32).collect()
}

impl Backend {
    /// A condition that `v.id` matches all `words` (bound at parameter `$n`).
    pub fn full_text_condition(self, n: usize) -> String {
        match self {
            Self::Sqlite => format!("v.id IN (SELECT rowid FROM version_fts WHERE version_fts MATCH ${n})"),
            Self::Postgres => format!("v.search_tsv @@ to_tsquery('simple', ${n})"),
        }
    }

    /// An aggregate of a group's version ids as comma-separated text.
    pub fn id_list(self) -> &'static str {
        match self {
            Self::Sqlite => "group_concat(v.id)",
            Self::Postgres => "string_agg(v.id::text, ',')",
        }
    }

    /// The parameter of [`Self::full_text_condition`] for `words` (non-empty).
    pub fn full_text_query(self, words: &[String]) -> String {
        match self {
            Self::Sqlite => words.iter().map(|word| format!("\"{word}\"")).collect::<Vec<_>>().join(" "),
            Self::Postgres => words.join(" & "),
        }
    }
}
