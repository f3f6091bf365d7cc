//! Property test: random sequences of publishes, yanks, policy changes, pulls and searches by
//! random principals, against an in-memory model of the store's rules written here; every
//! answer of the server (status, granularity, search hits) must equal the model's.

#![allow(clippy::unwrap_used, missing_docs)]

mod support;

use std::collections::BTreeMap;

use proptest::prelude::*;
use serde_json::json;
use support::{Engine, Server, domain, engines};

const ARTIFACTS: [&str; 3] = ["a0", "a1", "a2"];
const VERSIONS: [&str; 2] = ["1.0.0", "1.0.1"];

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Who {
    Producer,
    Partner,
    Other,
    Anonymous,
}

/// The policies the sequences use: (JSON, visible to partner, visible to everyone, partner's
/// granularity is interface, purposes restricted to research).
#[derive(Clone, Copy, Debug)]
enum PolicyChoice {
    Private,
    PartnerFull,
    PartnerInterface,
    PublicResearchOnly,
    Public,
}

impl PolicyChoice {
    fn json(self) -> serde_json::Value {
        match self {
            Self::Private => json!({"visibility": {"type": "private"}, "granularity": {}, "purposes": []}),
            Self::PartnerFull => json!({"visibility": {"type": "partners", "orgs": ["globex"]}, "granularity": {}, "purposes": []}),
            Self::PartnerInterface => {
                json!({"visibility": {"type": "partners", "orgs": ["globex"]}, "granularity": {"globex": "interface"}, "purposes": []})
            }
            Self::PublicResearchOnly => json!({"visibility": {"type": "public"}, "granularity": {}, "purposes": ["research"]}),
            Self::Public => json!({"visibility": {"type": "public"}, "granularity": {}, "purposes": []}),
        }
    }

    /// The model: the granularity `who` pulls at, if they may see the artifact.
    fn sees(self, who: Who) -> Option<&'static str> {
        match (self, who) {
            (_, Who::Producer) | (Self::PartnerFull, Who::Partner) | (Self::PublicResearchOnly | Self::Public, _) => Some("full"),
            (Self::PartnerInterface, Who::Partner) => Some("interface"),
            _ => None,
        }
    }

    fn allows(self, who: Who, purpose: Option<&str>) -> bool {
        who == Who::Producer || !matches!(self, Self::PublicResearchOnly) || purpose == Some("research")
    }
}

#[derive(Clone, Debug)]
enum Op {
    Publish { artifact: usize, version: usize, bytes: usize, policy: Option<PolicyChoice> },
    Yank { artifact: usize, version: usize, yanked: bool },
    SetPolicy { artifact: usize, policy: PolicyChoice },
    Pull { who: Who, artifact: usize, version: usize, purpose: Option<&'static str> },
    Search { who: Who, artifact: usize },
}

fn policy_choice() -> impl Strategy<Value = PolicyChoice> {
    prop_oneof![
        Just(PolicyChoice::Private),
        Just(PolicyChoice::PartnerFull),
        Just(PolicyChoice::PartnerInterface),
        Just(PolicyChoice::PublicResearchOnly),
        Just(PolicyChoice::Public),
    ]
}

fn who() -> impl Strategy<Value = Who> {
    prop_oneof![Just(Who::Producer), Just(Who::Partner), Just(Who::Other), Just(Who::Anonymous)]
}

fn op() -> impl Strategy<Value = Op> {
    let index = |n: usize| 0..n;
    prop_oneof![
        3 => (index(3), index(2), index(2), proptest::option::of(policy_choice()))
            .prop_map(|(artifact, version, bytes, policy)| Op::Publish { artifact, version, bytes, policy }),
        1 => (index(3), index(2), any::<bool>()).prop_map(|(artifact, version, yanked)| Op::Yank { artifact, version, yanked }),
        1 => (index(3), policy_choice()).prop_map(|(artifact, policy)| Op::SetPolicy { artifact, policy }),
        3 => (who(), index(3), index(2), prop_oneof![Just(None), Just(Some("research")), Just(Some("production"))])
            .prop_map(|(who, artifact, version, purpose)| Op::Pull { who, artifact, version, purpose }),
        2 => (who(), index(3)).prop_map(|(who, artifact)| Op::Search { who, artifact }),
    ]
}

/// The model's state of one artifact.
struct Artifact {
    policy: PolicyChoice,
    /// version → (bytes variant, yanked)
    versions: BTreeMap<usize, (usize, bool)>,
}

fn body(artifact: usize, bytes: usize) -> Vec<u8> {
    domain(&format!("{}{}", ARTIFACTS[artifact], ["x", "y"][bytes]))
}

fn run(engine: Engine, ops: &[Op]) {
    let server = Server::start(engine);
    let producer = server.create_org("acme");
    let partner = server.create_org("globex");
    let other = server.create_org("initech");
    let token = |who: Who| match who {
        Who::Producer => Some(producer.as_str()),
        Who::Partner => Some(partner.as_str()),
        Who::Other => Some(other.as_str()),
        Who::Anonymous => None,
    };
    let mut model: BTreeMap<usize, Artifact> = BTreeMap::new();
    for (step, op) in ops.iter().enumerate() {
        let context = format!("{engine:?} step {step}: {op:?}");
        match *op {
            Op::Publish { artifact, version, bytes, policy } => {
                let extra = json!({"description": format!("word{artifact}"), "policy": policy.map(PolicyChoice::json)});
                let answer = server.publish(
                    &producer,
                    &format!("acme/{}", ARTIFACTS[artifact]),
                    VERSIONS[version],
                    "domain",
                    &body(artifact, bytes),
                    extra,
                );
                let entry = model.entry(artifact).or_insert(Artifact { policy: PolicyChoice::Private, versions: BTreeMap::new() });
                let expected = match entry.versions.get(&version) {
                    Some((stored, _)) if *stored == bytes => 200,
                    Some(_) => 409,
                    None => {
                        entry.versions.insert(version, (bytes, false));
                        if let Some(policy) = policy {
                            entry.policy = policy;
                        }
                        201
                    }
                };
                assert_eq!(answer.status, expected, "{context}: {}", answer.text());
            }
            Op::Yank { artifact, version, yanked } => {
                let path = format!("/api/artifacts/acme/{}/versions/{}/yank", ARTIFACTS[artifact], VERSIONS[version]);
                let answer = server.call(
                    "POST",
                    &path,
                    Some(&producer),
                    Some(("application/json", json!({"yanked": yanked}).to_string().as_bytes())),
                );
                let state = model.get_mut(&artifact).and_then(|a| a.versions.get_mut(&version));
                let expected = if let Some(state) = state {
                    state.1 = yanked;
                    200
                } else {
                    404
                };
                assert_eq!(answer.status, expected, "{context}: {}", answer.text());
            }
            Op::SetPolicy { artifact, policy } => {
                let path = format!("/api/artifacts/acme/{}/policy", ARTIFACTS[artifact]);
                let answer = server.call("PUT", &path, Some(&producer), Some(("application/json", policy.json().to_string().as_bytes())));
                let expected = if let Some(state) = model.get_mut(&artifact) {
                    state.policy = policy;
                    200
                } else {
                    404
                };
                assert_eq!(answer.status, expected, "{context}: {}", answer.text());
            }
            Op::Pull { who, artifact, version, purpose } => {
                let query = purpose.map(|p| format!("?purpose={p}")).unwrap_or_default();
                let path = format!("/api/artifacts/acme/{}/versions/{}/pull{query}", ARTIFACTS[artifact], VERSIONS[version]);
                let answer = server.call("GET", &path, token(who), None);
                let expected = match model.get(&artifact) {
                    None => (404, None),
                    Some(state) => match (state.policy.sees(who), state.versions.get(&version)) {
                        (None, _) | (_, None) => (404, None),
                        (Some(_), Some(_)) if !state.policy.allows(who, purpose) => (403, None),
                        (Some(granularity), Some(_)) => (200, Some(granularity)),
                    },
                };
                let got_granularity = (answer.status == 200)
                    .then(|| if answer.content_type.starts_with("application/vnd.umbra.interface+json") { "interface" } else { "full" });
                assert_eq!((answer.status, got_granularity), expected, "{context}: {}", answer.text());
                if expected.1 == Some("full") {
                    let bytes = model[&artifact].versions[&version].0;
                    assert_eq!(answer.body, body(artifact, bytes), "{context}: the pinned bytes");
                }
            }
            Op::Search { who, artifact } => {
                let answer = server.call("GET", &format!("/api/search?q=word{artifact}&per_page=100"), token(who), None);
                assert_eq!(answer.status, 200, "{context}");
                let expected = model.get(&artifact).map_or(0, |state| {
                    if state.policy.sees(who).is_some() { state.versions.values().filter(|(_, yanked)| !yanked).count() } else { 0 }
                });
                assert_eq!(answer.json()["total"], expected, "{context}: {}", answer.text());
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn the_server_answers_as_the_model_of_its_rules(ops in proptest::collection::vec(op(), 1..40)) {
        for engine in engines() {
            run(engine, &ops);
        }
    }
}
