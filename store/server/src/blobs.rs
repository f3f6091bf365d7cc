//! Content-addressed blobs (`sha256/ab/cdef…`), in a directory or in an S3-compatible object
//! store. The same digest always names the same bytes, so concurrent writers — replicas — cannot
//! disagree, and a blob is written before any index row refers to it.
//!
//! - **Directory:** each blob is written to a unique temporary file, fsynced, renamed into place
//!   and the directory fsynced, so a blob the index refers to is always whole. Replicas may share
//!   the directory over a network file system.
//! - **Object store** (`s3://bucket[/prefix]`): an object becomes visible whole or not at all
//!   once its `PUT` is acknowledged; every replica reads the same bucket. Credentials, region and
//!   endpoint come from the standard `AWS_*` environment variables (`AWS_ENDPOINT` and
//!   `AWS_ALLOW_HTTP=true` for a local S3-compatible server).

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use object_store::path::Path as ObjectPath;
use object_store::{ObjectStore as _, ObjectStoreExt as _};
use umbra_store::{digest_of, is_digest};

/// Where blobs live, as given on the command line: a directory, or `s3://bucket[/prefix]`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum BlobLocation {
    /// A local (or network-mounted) directory.
    Directory(PathBuf),
    /// An S3-compatible bucket and key prefix, `s3://bucket[/prefix]`.
    S3(String),
}

impl BlobLocation {
    /// Reads `--blobs`: `s3://…` names a bucket, `file://PATH` or any other text a directory.
    #[must_use]
    pub fn parse(text: &str) -> Self {
        if text.starts_with("s3://") {
            Self::S3(text.to_owned())
        } else {
            Self::Directory(PathBuf::from(text.strip_prefix("file://").unwrap_or(text)))
        }
    }
}

impl std::fmt::Display for BlobLocation {
    fn fmt(&self, formatter: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Directory(path) => write!(formatter, "{}", path.display()),
            Self::S3(url) => formatter.write_str(url),
        }
    }
}

/// The blob store: cheap to clone, shared by every request.
#[derive(Clone, Debug)]
pub struct BlobStore {
    backend: Backend,
}

#[derive(Clone, Debug)]
enum Backend {
    Directory(PathBuf),
    Object { store: Arc<object_store::aws::AmazonS3>, prefix: ObjectPath },
}

impl BlobStore {
    /// Opens the blob store at `location`: creates a directory, or checks that the bucket answers.
    pub async fn open(location: &BlobLocation) -> std::io::Result<Self> {
        let backend = match location {
            BlobLocation::Directory(root) => {
                std::fs::create_dir_all(root.join("sha256"))?;
                std::fs::create_dir_all(root.join("tmp"))?;
                Backend::Directory(root.clone())
            }
            BlobLocation::S3(url) => {
                let store = object_store::aws::AmazonS3Builder::from_env().with_url(url).build().map_err(std::io::Error::other)?;
                let prefix = url.trim_start_matches("s3://").split_once('/').map_or("", |(_, prefix)| prefix);
                let prefix = ObjectPath::parse(prefix).map_err(std::io::Error::other)?;
                // Fails early (no such bucket, wrong endpoint or credentials) rather than at the
                // first upload: listing a missing bucket is an error, reading a missing key is not.
                store
                    .list_with_delimiter(Some(&prefix))
                    .await
                    .map_err(|error| std::io::Error::other(format!("the bucket does not answer a listing: {error}")))?;
                Backend::Object { store: Arc::new(store), prefix }
            }
        };
        Ok(Self { backend })
    }

    /// Stores `bytes` durably; returns their digest.
    pub async fn put(&self, bytes: bytes::Bytes) -> std::io::Result<String> {
        let digest = digest_of(&bytes);
        match &self.backend {
            Backend::Directory(root) => {
                let root = root.clone();
                let key = relative_key(&digest)?;
                tokio::task::spawn_blocking(move || put_file(&root, &key, &bytes)).await.map_err(std::io::Error::other)??;
            }
            Backend::Object { store, prefix } => {
                let path = object_path(prefix, &digest)?;
                store.put(&path, bytes.into()).await.map_err(std::io::Error::other)?;
            }
        }
        Ok(digest)
    }

    /// The bytes of `digest`, if stored. Stored bytes that no longer hash to their name are
    /// reported as corrupt rather than served.
    pub async fn get(&self, digest: &str) -> std::io::Result<Option<Vec<u8>>> {
        if !is_digest(digest) {
            return Ok(None);
        }
        let bytes = match &self.backend {
            Backend::Directory(root) => {
                let path = root.join(relative_key(digest)?);
                match tokio::task::spawn_blocking(move || std::fs::read(path)).await.map_err(std::io::Error::other)? {
                    Ok(bytes) => bytes,
                    Err(error) if error.kind() == std::io::ErrorKind::NotFound => return Ok(None),
                    Err(error) => return Err(error),
                }
            }
            Backend::Object { store, prefix } => match store.get(&object_path(prefix, digest)?).await {
                Ok(result) => result.bytes().await.map_err(std::io::Error::other)?.to_vec(),
                Err(object_store::Error::NotFound { .. }) => return Ok(None),
                Err(error) => return Err(std::io::Error::other(error)),
            },
        };
        if digest_of(&bytes) == digest {
            Ok(Some(bytes))
        } else {
            Err(std::io::Error::other(format!("blob {digest} is corrupt in storage")))
        }
    }

    /// `true` if `digest` is stored.
    pub async fn contains(&self, digest: &str) -> std::io::Result<bool> {
        if !is_digest(digest) {
            return Ok(false);
        }
        match &self.backend {
            Backend::Directory(root) => Ok(root.join(relative_key(digest)?).exists()),
            Backend::Object { store, prefix } => match store.head(&object_path(prefix, digest)?).await {
                Ok(_) => Ok(true),
                Err(object_store::Error::NotFound { .. }) => Ok(false),
                Err(error) => Err(std::io::Error::other(error)),
            },
        }
    }
}

/// `sha256/ab/abcdef…` for a well-formed digest.
fn relative_key(digest: &str) -> std::io::Result<String> {
    if !is_digest(digest) {
        return Err(std::io::Error::other(format!("`{digest}` is not a sha256 digest")));
    }
    let hex = &digest["sha256:".len()..];
    Ok(format!("sha256/{}/{hex}", &hex[..2]))
}

fn object_path(prefix: &ObjectPath, digest: &str) -> std::io::Result<ObjectPath> {
    let key = relative_key(digest)?;
    Ok(key.split('/').fold(prefix.clone(), ObjectPath::join))
}

/// Writes `bytes` at `root/key` through a fsynced temporary file and a rename.
fn put_file(root: &Path, key: &str, bytes: &[u8]) -> std::io::Result<()> {
    let path = root.join(key);
    if path.exists() {
        return Ok(());
    }
    let directory = path.parent().ok_or_else(|| std::io::Error::other("a blob path has no parent"))?;
    std::fs::create_dir_all(directory)?;
    let mut temporary = tempfile::NamedTempFile::new_in(root.join("tmp"))?;
    temporary.write_all(bytes)?;
    temporary.as_file().sync_all()?;
    temporary.persist(&path).map_err(|error| error.error)?;
    std::fs::File::open(directory)?.sync_all()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn blob_locations_read_as_bucket_or_directory() {
        assert_eq!(BlobLocation::parse("s3://umbra/blobs"), BlobLocation::S3("s3://umbra/blobs".into()));
        assert_eq!(BlobLocation::parse("file:///srv/blobs"), BlobLocation::Directory("/srv/blobs".into()));
        assert_eq!(BlobLocation::parse("shared/blobs"), BlobLocation::Directory("shared/blobs".into()));
    }

    #[test]
    fn a_digest_is_stored_under_its_first_two_hex_digits() {
        let digest = digest_of(b"x");
        let key = relative_key(&digest).unwrap();
        assert!(key.starts_with(&format!("sha256/{}/", &digest[7..9])), "{key}");
        assert!(relative_key("sha256:../../etc").is_err());
        let path = object_path(&ObjectPath::parse("team/blobs").unwrap(), &digest).unwrap();
        assert_eq!(path.as_ref(), format!("team/blobs/{key}"));
    }
}
