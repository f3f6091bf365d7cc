//! Data sovereignty (thesis §4.3.1–4.3.2, §7.1.7: who gets access, for which purposes, at which
//! granularity): each artifact's producer sets a [`Policy`]; [`decide`] is the one place that
//! applies it — every route, search hit, count, facet and log read asks it.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::names::{NameError, OrgName, check_segment};

/// A member's role in an organisation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// Reads the organisation's artifacts and access log.
    Reader,
    /// Also publishes, yanks and sets policies.
    Maintainer,
    /// Also adds members and revokes their tokens.
    Owner,
}

impl Role {
    /// The role's name.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Reader => "reader",
            Self::Maintainer => "maintainer",
            Self::Owner => "owner",
        }
    }

    /// Reads a role name.
    pub fn parse(text: &str) -> Option<Self> {
        [Self::Reader, Self::Maintainer, Self::Owner].into_iter().find(|role| role.as_str() == text)
    }
}

/// What a token may do (within its member's role).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum Scope {
    /// Read only.
    Read,
    /// Read, and write as far as the role allows.
    Publish,
}

impl Scope {
    /// The scope's name.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Read => "read",
            Self::Publish => "publish",
        }
    }

    /// Reads a scope name.
    pub fn parse(text: &str) -> Option<Self> {
        [Self::Read, Self::Publish].into_iter().find(|scope| scope.as_str() == text)
    }
}

/// Who is asking: nobody, or a member of an organisation through one of their tokens.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Principal {
    /// No token.
    Anonymous,
    /// A valid token's holder.
    Member {
        /// The organisation.
        org: OrgName,
        /// The member's name.
        member: String,
        /// The member's role.
        role: Role,
        /// The token's scope.
        scope: Scope,
    },
}

impl Principal {
    /// The caller's organisation, if any.
    pub fn org(&self) -> Option<&OrgName> {
        match self {
            Self::Anonymous => None,
            Self::Member { org, .. } => Some(org),
        }
    }

    /// `true` if the caller is a member of `org` with at least `role` and a token that may write
    /// (when `write`).
    pub fn may_act_for(&self, org: &OrgName, role: Role, write: bool) -> bool {
        match self {
            Self::Anonymous => false,
            Self::Member { org: own, role: has, scope, .. } => own == org && *has >= role && (!write || *scope == Scope::Publish),
        }
    }

    /// `org/member`, or `anonymous`.
    pub fn display_name(&self) -> String {
        match self {
            Self::Anonymous => "anonymous".to_owned(),
            Self::Member { org, member, .. } => format!("{org}/{member}"),
        }
    }
}

/// Who may see an artifact at all.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Visibility {
    /// Only the producing organisation.
    Private,
    /// The producing organisation and the named partner organisations.
    Partners {
        /// The partners.
        orgs: Vec<String>,
    },
    /// Everyone, anonymous callers included.
    Public,
}

/// How much of a version an audience gets.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum Granularity {
    /// The manifest and its action models only: a consumer can plan with and check against the
    /// behaviour without seeing how it is built.
    Interface,
    /// The body and the manifest.
    Full,
}

impl Granularity {
    /// The granularity's name.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Interface => "interface",
            Self::Full => "full",
        }
    }

    /// Reads a granularity name.
    pub fn parse(text: &str) -> Option<Self> {
        [Self::Interface, Self::Full].into_iter().find(|granularity| granularity.as_str() == text)
    }
}

/// The audience key of [`Policy::granularity`] that stands for every audience not named.
pub const EVERYONE_ELSE: &str = "*";

/// The longest purpose name, and the most purposes and partners a policy may list.
pub const MAX_POLICY_ENTRIES: usize = 64;

/// An artifact's sovereignty policy, set by its producer; applies to all its versions.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct Policy {
    /// Who may see it.
    pub visibility: Visibility,
    /// Granularity per audience: an organisation's name, or [`EVERYONE_ELSE`]. Audiences not
    /// listed get `full`. The producing organisation always gets `full`.
    pub granularity: BTreeMap<String, Granularity>,
    /// The purposes consumers may pull for (`research`, `production`, `education`, …); empty:
    /// any purpose. The producing organisation may pull for any purpose.
    pub purposes: Vec<String>,
}

impl Default for Policy {
    /// Private, full, any purpose: nothing is shared until the producer says so.
    fn default() -> Self {
        Self { visibility: Visibility::Private, granularity: BTreeMap::new(), purposes: Vec::new() }
    }
}

impl Policy {
    /// Checks the names in the policy (partner orgs, audiences, purposes).
    pub fn validate(&self) -> Result<(), NameError> {
        let too_many = |what: &str| NameError::Segment {
            what: "policy",
            text: what.to_owned(),
            reason: format!("more than {MAX_POLICY_ENTRIES} entries"),
        };
        if let Visibility::Partners { orgs } = &self.visibility {
            if orgs.len() > MAX_POLICY_ENTRIES {
                return Err(too_many("partners"));
            }
            for org in orgs {
                OrgName::new(org)?;
            }
        }
        if self.granularity.len() > MAX_POLICY_ENTRIES {
            return Err(too_many("granularity"));
        }
        for audience in self.granularity.keys().filter(|audience| *audience != EVERYONE_ELSE) {
            OrgName::new(audience)?;
        }
        if self.purposes.len() > MAX_POLICY_ENTRIES {
            return Err(too_many("purposes"));
        }
        for purpose in &self.purposes {
            check_segment("purpose", purpose)?;
        }
        Ok(())
    }

    fn granularity_for(&self, org: Option<&OrgName>) -> Granularity {
        org.and_then(|org| self.granularity.get(org.as_str()))
            .or_else(|| self.granularity.get(EVERYONE_ELSE))
            .copied()
            .unwrap_or(Granularity::Full)
    }
}

/// What a caller may do with an artifact.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Access {
    /// The caller may not know it exists (every answer is `404`).
    Hidden,
    /// The caller sees its manifests and may pull at this granularity.
    Visible {
        /// How much a pull returns.
        granularity: Granularity,
        /// `true` for members of the producing organisation.
        producer: bool,
    },
}

/// The decision on a pull for a purpose.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PullDecision {
    /// `404`: the caller may not know the artifact exists.
    Hidden,
    /// `403`: the caller sees the artifact, but the purpose is not allowed.
    PurposeRefused,
    /// Served at this granularity.
    Allowed(Granularity),
}

/// The caller's access to an artifact of `producer` under `policy`.
pub fn decide(policy: &Policy, producer: &OrgName, principal: &Principal) -> Access {
    let org = principal.org();
    if org == Some(producer) {
        return Access::Visible { granularity: Granularity::Full, producer: true };
    }
    let visible = match &policy.visibility {
        Visibility::Private => false,
        Visibility::Partners { orgs } => org.is_some_and(|org| orgs.iter().any(|partner| partner == org.as_str())),
        Visibility::Public => true,
    };
    if visible { Access::Visible { granularity: policy.granularity_for(org), producer: false } } else { Access::Hidden }
}

/// The decision on a pull for `purpose` (`None`: the caller stated none).
pub fn decide_pull(policy: &Policy, producer: &OrgName, principal: &Principal, purpose: Option<&str>) -> PullDecision {
    match decide(policy, producer, principal) {
        Access::Hidden => PullDecision::Hidden,
        Access::Visible { granularity, producer } => {
            visible_pull(policy, granularity, producer, purpose).map_or(PullDecision::PurposeRefused, PullDecision::Allowed)
        }
    }
}

/// The granularity of a pull for `purpose` by a caller [`decide`] found the artifact visible to
/// (at `granularity`; `producer` for members of the producing organisation, who may pull for
/// any purpose), or `None` if the purpose is not allowed.
pub fn visible_pull(policy: &Policy, granularity: Granularity, producer: bool, purpose: Option<&str>) -> Option<Granularity> {
    let allowed = producer || policy.purposes.is_empty() || purpose.is_some_and(|purpose| policy.purposes.iter().any(|p| p == purpose));
    allowed.then_some(granularity)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn member(org: &str) -> Principal {
        Principal::Member { org: OrgName::new(org).unwrap(), member: "m".to_owned(), role: Role::Reader, scope: Scope::Read }
    }

    #[test]
    fn partners_get_their_granularity_and_others_nothing() {
        let acme = OrgName::new("acme").unwrap();
        let policy = Policy {
            visibility: Visibility::Partners { orgs: vec!["globex".to_owned()] },
            granularity: BTreeMap::from([("globex".to_owned(), Granularity::Interface)]),
            purposes: vec!["research".to_owned()],
        };
        assert_eq!(decide(&policy, &acme, &member("acme")), Access::Visible { granularity: Granularity::Full, producer: true });
        assert_eq!(decide(&policy, &acme, &member("globex")), Access::Visible { granularity: Granularity::Interface, producer: false });
        assert_eq!(decide(&policy, &acme, &member("initech")), Access::Hidden);
        assert_eq!(decide(&policy, &acme, &Principal::Anonymous), Access::Hidden);
        assert_eq!(decide_pull(&policy, &acme, &member("globex"), Some("research")), PullDecision::Allowed(Granularity::Interface));
        assert_eq!(decide_pull(&policy, &acme, &member("globex"), Some("production")), PullDecision::PurposeRefused);
        assert_eq!(decide_pull(&policy, &acme, &member("globex"), None), PullDecision::PurposeRefused);
        assert_eq!(decide_pull(&policy, &acme, &member("initech"), Some("research")), PullDecision::Hidden);
        assert_eq!(decide_pull(&policy, &acme, &member("acme"), Some("production")), PullDecision::Allowed(Granularity::Full));
    }

    #[test]
    fn public_artifacts_default_to_full_unless_everyone_else_is_limited() {
        let acme = OrgName::new("acme").unwrap();
        let mut policy = Policy { visibility: Visibility::Public, ..Policy::default() };
        assert_eq!(decide_pull(&policy, &acme, &Principal::Anonymous, None), PullDecision::Allowed(Granularity::Full));
        policy.granularity.insert(EVERYONE_ELSE.to_owned(), Granularity::Interface);
        assert_eq!(decide_pull(&policy, &acme, &Principal::Anonymous, None), PullDecision::Allowed(Granularity::Interface));
        policy.granularity.insert("globex".to_owned(), Granularity::Full);
        assert_eq!(decide_pull(&policy, &acme, &member("globex"), None), PullDecision::Allowed(Granularity::Full));
        assert!(Policy { purposes: vec!["Research!".to_owned()], ..Policy::default() }.validate().is_err());
    }
}
