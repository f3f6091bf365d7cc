//! Names in the store: organisations, artifacts (`org/name`), pinned versions
//! (`org/name@1.2.3`) and version requirements (`org/name@^1.2`).
//!
//! A name segment is 1–64 characters of lower-case ASCII letters, digits, `-`, `_` and `.`,
//! starting with a letter or digit, never `..`: names appear in URLs, file names and logs, so
//! path traversal (`../`), Unicode look-alikes (Cyrillic `а` for Latin `a`), case variants and
//! control characters are refused where a name is read, not where it is used.

use std::fmt;
use std::str::FromStr;

use semver::{Version, VersionReq};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// The longest name segment (an org or an artifact name), in bytes.
pub const MAX_SEGMENT_BYTES: usize = 64;

/// Why a name, reference or version could not be read.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
pub enum NameError {
    /// A segment breaks the naming rule.
    #[error(
        "`{text}` is not a valid {what} name: {reason} (expected 1–64 characters of a–z, 0–9, `-`, `_`, `.`, starting with a letter or digit)"
    )]
    Segment {
        /// What the segment names (`organisation`, `artifact`).
        what: &'static str,
        /// The text, with control characters escaped.
        text: String,
        /// What is wrong.
        reason: String,
    },
    /// Not `org/name`.
    #[error("`{0}` is not an artifact name: expected `org/name`")]
    NotArtifact(String),
    /// The version after `@` is not semantic versioning.
    #[error("`{text}` is not a version: {reason} (expected semantic versioning, e.g. `1.0.0`)")]
    Version {
        /// The text.
        text: String,
        /// The semver parser's message.
        reason: String,
    },
    /// The requirement after `@` is not a semver requirement.
    #[error("`{text}` is not a version requirement: {reason} (expected e.g. `1.0.0`, `^1.2`, `1.x`)")]
    Requirement {
        /// The text.
        text: String,
        /// The semver parser's message.
        reason: String,
    },
}

/// Checks one name segment; `what` names it in the error.
pub fn check_segment(what: &'static str, text: &str) -> Result<(), NameError> {
    let error = |reason: &str| NameError::Segment { what, text: text.escape_debug().to_string(), reason: reason.to_owned() };
    if text.is_empty() {
        return Err(error("it is empty"));
    }
    if text.len() > MAX_SEGMENT_BYTES {
        return Err(error("it is longer than 64 bytes"));
    }
    if let Some(bad) = text.chars().find(|c| !matches!(c, 'a'..='z' | '0'..='9' | '-' | '_' | '.')) {
        let reason = if bad.is_ascii_uppercase() {
            "upper-case letters are not allowed".to_owned()
        } else if bad.is_control() {
            format!("it contains the control character {bad:?}")
        } else {
            format!("it contains {bad:?} (U+{:04X})", u32::from(bad))
        };
        return Err(error(&reason));
    }
    if !text.starts_with(|c: char| c.is_ascii_alphanumeric()) {
        return Err(error("it must start with a letter or digit"));
    }
    if text.contains("..") {
        return Err(error("it contains `..`"));
    }
    Ok(())
}

/// An organisation's name.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct OrgName(String);

impl OrgName {
    /// Reads and checks an organisation name.
    pub fn new(text: &str) -> Result<Self, NameError> {
        check_segment("organisation", text)?;
        Ok(Self(text.to_owned()))
    }

    /// The name.
    pub fn as_str(&self) -> &str {
        &self.0
    }
}

impl TryFrom<String> for OrgName {
    type Error = NameError;
    fn try_from(text: String) -> Result<Self, NameError> {
        check_segment("organisation", &text)?;
        Ok(Self(text))
    }
}

impl From<OrgName> for String {
    fn from(name: OrgName) -> String {
        name.0
    }
}

impl fmt::Display for OrgName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

/// An artifact: `org/name`.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct ArtifactName {
    org: OrgName,
    name: String,
}

impl ArtifactName {
    /// An artifact of `org` named `name` (checked).
    pub fn new(org: &OrgName, name: &str) -> Result<Self, NameError> {
        check_segment("artifact", name)?;
        Ok(Self { org: org.clone(), name: name.to_owned() })
    }

    /// The producing organisation.
    pub fn org(&self) -> &OrgName {
        &self.org
    }

    /// The name within the organisation.
    pub fn name(&self) -> &str {
        &self.name
    }
}

impl FromStr for ArtifactName {
    type Err = NameError;
    fn from_str(text: &str) -> Result<Self, NameError> {
        let Some((org, name)) = text.split_once('/') else {
            return Err(NameError::NotArtifact(text.escape_debug().to_string()));
        };
        Self::new(&OrgName::new(org)?, name)
    }
}

impl TryFrom<String> for ArtifactName {
    type Error = NameError;
    fn try_from(text: String) -> Result<Self, NameError> {
        text.parse()
    }
}

impl From<ArtifactName> for String {
    fn from(name: ArtifactName) -> String {
        name.to_string()
    }
}

impl fmt::Display for ArtifactName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.org, self.name)
    }
}

/// Reads a semantic version (`1.0.0`, `2.1.0-rc.1`).
pub fn parse_version(text: &str) -> Result<Version, NameError> {
    Version::parse(text).map_err(|error| NameError::Version { text: text.escape_debug().to_string(), reason: error.to_string() })
}

/// Reads a version requirement: an exact version pins it (`1.0.0` means `=1.0.0`), anything
/// else is a semver requirement (`^1.2`, `1.x`, `>=1, <2`).
pub fn parse_requirement(text: &str) -> Result<VersionReq, NameError> {
    if let Ok(version) = Version::parse(text) {
        return Ok(VersionReq {
            comparators: vec![semver::Comparator {
                op: semver::Op::Exact,
                major: version.major,
                minor: Some(version.minor),
                patch: Some(version.patch),
                pre: version.pre,
            }],
        });
    }
    VersionReq::parse(text).map_err(|error| NameError::Requirement { text: text.escape_debug().to_string(), reason: error.to_string() })
}

/// A pinned version of an artifact: `org/name@1.2.3`.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct VersionRef {
    /// The artifact.
    pub artifact: ArtifactName,
    /// The version.
    pub version: Version,
}

impl FromStr for VersionRef {
    type Err = NameError;
    fn from_str(text: &str) -> Result<Self, NameError> {
        let Some((artifact, version)) = text.split_once('@') else {
            return Err(NameError::Version { text: text.escape_debug().to_string(), reason: "no `@VERSION`".to_owned() });
        };
        Ok(Self { artifact: artifact.parse()?, version: parse_version(version)? })
    }
}

impl fmt::Display for VersionRef {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}@{}", self.artifact, self.version)
    }
}

/// An artifact with an optional requirement: `org/name` (the newest version not yanked),
/// `org/name@1.2.3` (that version, yanked or not) or `org/name@^1.2`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ArtifactRequest {
    /// The artifact.
    pub artifact: ArtifactName,
    /// The requirement, if any.
    pub requirement: Option<VersionReq>,
}

impl FromStr for ArtifactRequest {
    type Err = NameError;
    fn from_str(text: &str) -> Result<Self, NameError> {
        match text.split_once('@') {
            Some((artifact, requirement)) => Ok(Self { artifact: artifact.parse()?, requirement: Some(parse_requirement(requirement)?) }),
            None => Ok(Self { artifact: text.parse()?, requirement: None }),
        }
    }
}

/// Picks the version a requirement resolves to among `listed` (each item names its version and
/// whether it is yanked; items whose version is not semver are skipped): an exact pin
/// (`=1.2.3`) resolves to that version even when yanked (pinned users keep working); otherwise
/// the highest version that matches and is not yanked — with no requirement, the highest
/// release that is not a pre-release. `None` if nothing matches.
pub fn resolve<'a, T>(listed: &'a [T], requirement: Option<&VersionReq>, version_of: impl Fn(&'a T) -> (&'a str, bool)) -> Option<&'a T> {
    let parsed = listed.iter().filter_map(|item| {
        let (text, yanked) = version_of(item);
        Version::parse(text).ok().map(|version| (item, version, yanked))
    });
    if let Some(pin) = requirement.and_then(exact_pin) {
        return parsed.into_iter().find(|(_, version, _)| *version == pin).map(|(item, ..)| item);
    }
    parsed
        .filter(|(_, _, yanked)| !yanked)
        .filter(|(_, version, _)| requirement.map_or(version.pre.is_empty(), |req| req.matches(version)))
        .max_by(|a, b| a.1.cmp(&b.1))
        .map(|(item, ..)| item)
}

/// The version of a requirement that is a single exact comparator with all parts given.
fn exact_pin(requirement: &VersionReq) -> Option<Version> {
    match requirement.comparators.as_slice() {
        [comparator] if comparator.op == semver::Op::Exact => Some(Version {
            major: comparator.major,
            minor: comparator.minor?,
            patch: comparator.patch?,
            pre: comparator.pre.clone(),
            build: semver::BuildMetadata::EMPTY,
        }),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn names_refuse_traversal_look_alikes_case_and_control_characters() {
        for bad in ["", "..", "a..b", "../etc", ".hidden", "-x", "Acme", "аcme", "ac\u{0}me", "a b", "a/b", &"x".repeat(65)] {
            assert!(OrgName::new(bad).is_err(), "{bad:?} was accepted");
        }
        for good in ["acme", "a", "acme-robotics", "lab_2.0", &"x".repeat(64)] {
            assert!(OrgName::new(good).is_ok(), "{good:?} was refused");
        }
        let error = OrgName::new("аcme").unwrap_err().to_string();
        assert!(error.contains("U+0430"), "{error}");
        assert_eq!("acme/pick".parse::<ArtifactName>().unwrap().to_string(), "acme/pick");
        assert!("acme".parse::<ArtifactName>().is_err());
        assert!("acme/pick/x".parse::<ArtifactName>().is_err());
    }

    #[test]
    fn resolution_prefers_the_highest_unyanked_match_and_honours_exact_pins() {
        let listed = [("1.0.0", false), ("1.2.0", true), ("1.1.0", false), ("2.0.0-rc.1", false)];
        let pick = |req: Option<&str>| {
            resolve(&listed, req.map(|r| parse_requirement(r).unwrap()).as_ref(), |&(version, yanked)| (version, yanked))
                .map(|(version, _)| (*version).to_owned())
        };
        assert_eq!(pick(None).as_deref(), Some("1.1.0"));
        assert_eq!(pick(Some("^1")).as_deref(), Some("1.1.0"));
        assert_eq!(pick(Some("1.2.0")).as_deref(), Some("1.2.0"), "a pinned yanked version still resolves");
        assert_eq!(pick(Some("^3")), None);
        assert_eq!(pick(Some("2.0.0-rc.1")).as_deref(), Some("2.0.0-rc.1"));
    }
}
