//! Parsed manifests by version id, for search, which reads hundreds per query. A committed
//! version's manifest never changes (its yank flag is a column of the index, not read from
//! here), so an entry never goes stale, on any replica; the cache starts over when it is full.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use umbra_store::Manifest;

use crate::db::{Db, DbError};

/// The cache.
pub struct ManifestCache {
    capacity: usize,
    entries: Mutex<HashMap<i64, Arc<Manifest>>>,
}

impl ManifestCache {
    /// A cache of at most `capacity` manifests.
    pub fn new(capacity: usize) -> Self {
        Self { capacity, entries: Mutex::new(HashMap::new()) }
    }

    /// The manifests of `ids`, reading those not cached from the index in one query.
    pub async fn get(&self, db: &Db, ids: &[i64]) -> Result<HashMap<i64, Arc<Manifest>>, DbError> {
        let mut found = HashMap::with_capacity(ids.len());
        let mut missing = Vec::new();
        {
            let entries = self.entries.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
            for id in ids {
                match entries.get(id) {
                    Some(manifest) => {
                        found.insert(*id, Arc::clone(manifest));
                    }
                    None => missing.push(*id),
                }
            }
        }
        if missing.is_empty() {
            return Ok(found);
        }
        let mut read = Vec::with_capacity(missing.len());
        for (id, text) in db.manifests(&missing).await? {
            let manifest: Manifest =
                serde_json::from_str(&text).map_err(|error| DbError::Corrupt { what: "manifest", message: error.to_string() })?;
            read.push((id, Arc::new(manifest)));
        }
        let mut entries = self.entries.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        if entries.len() + read.len() > self.capacity {
            entries.clear();
        }
        for (id, manifest) in read {
            entries.insert(id, Arc::clone(&manifest));
            found.insert(id, manifest);
        }
        Ok(found)
    }
}
