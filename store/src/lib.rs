//! The World Wide Lab store's data model (thesis §4.1.3–4.1.4, §4.3): what an organisation
//! publishes — trees, subtrees, node libraries, PDDL domains and problems, recordings,
//! demonstrations, reports — as immutable, content-addressed versions of `org/name` artifacts,
//! each with a manifest that exposes its action models (so another organisation finds it by what
//! it achieves and can plan with it without seeing its body), pinned dependencies and
//! provenance; and the producer's sovereignty policy over who sees what, at which granularity,
//! for which purposes.
//!
//! No I/O and no async runtime: the native server (`umbra_store_server`), the CLI and the
//! browser studio share these types; the crate builds for `wasm32-unknown-unknown`.

pub mod api;
pub mod manifest;
pub mod names;
pub mod policy;
pub mod query;
pub mod validate;

pub use manifest::{ArtifactKind, Dependency, DependencyRole, ExposedModel, Interface, Manifest, Provenance, digest_of, is_digest};
pub use names::{ArtifactName, ArtifactRequest, NameError, OrgName, VersionRef};
pub use policy::{Access, Granularity, Policy, Principal, PullDecision, Role, Scope, Visibility, decide, decide_pull};
pub use query::AtomPattern;
pub use validate::{CheckContext, PinnedIncludes, Validated, ValidationError, validate_body};
