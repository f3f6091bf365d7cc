-- The store's schema on SQLite (version 1). Times are milliseconds since the Unix epoch.
CREATE TABLE orgs (
    id INTEGER PRIMARY KEY,
    name TEXT NOT NULL UNIQUE,
    created_ms INTEGER NOT NULL
);
CREATE TABLE members (
    id INTEGER PRIMARY KEY,
    org_id INTEGER NOT NULL REFERENCES orgs(id),
    name TEXT NOT NULL,
    role TEXT NOT NULL,
    created_ms INTEGER NOT NULL,
    UNIQUE (org_id, name)
);
CREATE TABLE tokens (
    id INTEGER PRIMARY KEY,
    member_id INTEGER NOT NULL REFERENCES members(id),
    hash TEXT NOT NULL UNIQUE,
    scope TEXT NOT NULL,
    label TEXT NOT NULL,
    created_ms INTEGER NOT NULL,
    expires_ms INTEGER NOT NULL,
    revoked_ms INTEGER
);
CREATE TABLE artifacts (
    id INTEGER PRIMARY KEY,
    org_id INTEGER NOT NULL REFERENCES orgs(id),
    name TEXT NOT NULL,
    kind TEXT NOT NULL,
    policy TEXT NOT NULL,
    created_ms INTEGER NOT NULL,
    UNIQUE (org_id, name)
);
CREATE TABLE versions (
    id INTEGER PRIMARY KEY,
    artifact_id INTEGER NOT NULL REFERENCES artifacts(id),
    version TEXT NOT NULL,
    digest TEXT NOT NULL,
    size_bytes INTEGER NOT NULL,
    manifest TEXT NOT NULL,
    yanked INTEGER NOT NULL DEFAULT 0,
    published_ms INTEGER NOT NULL,
    search_text TEXT NOT NULL,
    UNIQUE (artifact_id, version)
);
CREATE TABLE version_terms (
    version_id INTEGER NOT NULL REFERENCES versions(id),
    facet TEXT NOT NULL,
    value TEXT NOT NULL
);
CREATE INDEX version_terms_lookup ON version_terms (facet, value, version_id);
CREATE VIRTUAL TABLE version_fts USING fts5 (search_text, content = 'versions', content_rowid = 'id', tokenize = 'unicode61');
CREATE TABLE access_log (
    id INTEGER PRIMARY KEY,
    artifact_id INTEGER NOT NULL REFERENCES artifacts(id),
    version TEXT NOT NULL,
    consumer TEXT NOT NULL,
    purpose TEXT,
    outcome TEXT NOT NULL,
    at_ms INTEGER NOT NULL
);
CREATE INDEX access_log_by_artifact ON access_log (artifact_id, id);
