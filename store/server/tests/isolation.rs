//! The tenant isolation matrix: every route of the OpenAPI document × callers {owner,
//! maintainer, reader, partner org, other org, anonymous, revoked token, expired token} ×
//! artifacts {private, partner, public, interface-only, purpose-restricted}. The expected status
//! comes from a table written here, independently of the server's policy code; a route missing
//! from the table fails the test. Bodies of refusals, search hits, facets and access logs are
//! checked for leaks of what the caller may not see.

#![allow(clippy::unwrap_used, missing_docs)]

mod support;

use serde_json::json;
use support::{Server, domain, engines};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Caller {
    Owner,
    Maintainer,
    Reader,
    Partner,
    Other,
    Anonymous,
    Revoked,
    Expired,
}

const CALLERS: [Caller; 8] = [
    Caller::Owner,
    Caller::Maintainer,
    Caller::Reader,
    Caller::Partner,
    Caller::Other,
    Caller::Anonymous,
    Caller::Revoked,
    Caller::Expired,
];

/// The artifacts, each a domain whose unique word appears only in its description.
const ARTIFACTS: [(&str, &str); 5] =
    [("private", "zebra"), ("partner", "yak"), ("public", "xerus"), ("iface", "wombat"), ("purpose", "vicuna")];

fn policy(artifact: &str) -> serde_json::Value {
    match artifact {
        "private" => json!({"visibility": {"type": "private"}, "granularity": {}, "purposes": []}),
        "partner" => json!({"visibility": {"type": "partners", "orgs": ["globex"]}, "granularity": {}, "purposes": []}),
        "public" => json!({"visibility": {"type": "public"}, "granularity": {}, "purposes": []}),
        "iface" => json!({"visibility": {"type": "partners", "orgs": ["globex"]}, "granularity": {"globex": "interface"}, "purposes": []}),
        _ => json!({"visibility": {"type": "public"}, "granularity": {}, "purposes": ["research"]}),
    }
}

fn producer(caller: Caller) -> bool {
    matches!(caller, Caller::Owner | Caller::Maintainer | Caller::Reader)
}

/// The model of visibility.
fn visible(caller: Caller, artifact: &str) -> bool {
    match caller {
        Caller::Owner | Caller::Maintainer | Caller::Reader => true,
        Caller::Partner => artifact != "private",
        Caller::Other | Caller::Anonymous => matches!(artifact, "public" | "purpose"),
        Caller::Revoked | Caller::Expired => false,
    }
}

/// What each route is, for the expected statuses.
#[derive(Clone, Copy, Debug)]
enum Rule {
    Info,
    Manifest,
    Pull,
    Log,
    Yank,
    Policy,
    Publish,
    UploadBlob,
    Search,
    AddMember,
    CreateToken,
    RevokeToken,
    WhoAmI,
    Open,
}

const TABLE: &[(&str, &str, Rule)] = &[
    ("GET", "/api/artifacts/{org}/{name}", Rule::Info),
    ("GET", "/api/artifacts/{org}/{name}/versions/{version}", Rule::Manifest),
    ("PUT", "/api/artifacts/{org}/{name}/versions/{version}", Rule::Publish),
    ("GET", "/api/artifacts/{org}/{name}/versions/{version}/pull", Rule::Pull),
    ("POST", "/api/artifacts/{org}/{name}/versions/{version}/yank", Rule::Yank),
    ("PUT", "/api/artifacts/{org}/{name}/policy", Rule::Policy),
    ("GET", "/api/artifacts/{org}/{name}/log", Rule::Log),
    ("POST", "/api/orgs/{org}/blobs", Rule::UploadBlob),
    ("GET", "/api/search", Rule::Search),
    ("POST", "/api/orgs/{org}/members", Rule::AddMember),
    ("POST", "/api/tokens", Rule::CreateToken),
    ("DELETE", "/api/tokens/{id}", Rule::RevokeToken),
    ("GET", "/api/whoami", Rule::WhoAmI),
    ("GET", "/api/health", Rule::Open),
    ("GET", "/api/openapi.json", Rule::Open),
];

fn expected(rule: Rule, caller: Caller, artifact: &str) -> u16 {
    let invalid_token = matches!(caller, Caller::Revoked | Caller::Expired);
    let seen = visible(caller, artifact);
    match rule {
        Rule::Open => 200,
        _ if invalid_token => 401,
        Rule::Info | Rule::Manifest => {
            if seen {
                200
            } else {
                404
            }
        }
        // Pulled for `education`, which only the purpose-restricted artifact refuses.
        Rule::Pull => match (seen, artifact, producer(caller)) {
            (false, _, _) => 404,
            (true, "purpose", false) => 403,
            _ => 200,
        },
        Rule::Log => match (seen, producer(caller)) {
            (false, _) => 404,
            (true, true) => 200,
            (true, false) => 403,
        },
        Rule::Yank | Rule::Policy => match caller {
            Caller::Owner | Caller::Maintainer => 200,
            _ if !seen => 404,
            Caller::Anonymous => 401,
            _ => 403,
        },
        Rule::Publish | Rule::UploadBlob => match caller {
            Caller::Owner | Caller::Maintainer => 201,
            Caller::Reader => 403,
            Caller::Anonymous => 401,
            _ => 404,
        },
        Rule::AddMember => match caller {
            Caller::Owner => 201,
            Caller::Maintainer | Caller::Reader => 403,
            Caller::Anonymous => 401,
            _ => 404,
        },
        Rule::CreateToken => {
            if caller == Caller::Anonymous {
                401
            } else {
                201
            }
        }
        // Revoking another member's token: only the organisation's owner may.
        Rule::RevokeToken => match caller {
            Caller::Owner => 204,
            Caller::Anonymous => 401,
            _ => 404,
        },
        Rule::Search | Rule::WhoAmI => 200,
    }
}

#[test]
#[allow(clippy::too_many_lines)] // One matrix: the setup, the loop over the table and the leak checks read best together.
fn every_route_answers_every_caller_as_the_table_says_and_leaks_nothing() {
    let documented = umbra_store_server::routes_of(&umbra_store_server::openapi());
    for (method, path) in &documented {
        assert!(TABLE.iter().any(|(m, p, _)| m == method && p == path), "route {method} {path} is missing from the isolation table");
    }
    assert_eq!(documented.len(), TABLE.len(), "the table lists a route the document does not");

    for engine in engines() {
        let server = Server::start(engine);
        let owner = server.create_org("acme");
        let partner = server.create_org("globex");
        let other = server.create_org("initech");
        let member = |name: &str, role: &str| {
            let answer = server.call(
                "POST",
                "/api/orgs/acme/members",
                Some(&owner),
                Some(("application/json", json!({"member": name, "role": role}).to_string().as_bytes())),
            );
            assert_eq!(answer.status, 201, "{}", answer.text());
            answer.json()
        };
        let maintainer = member("mia", "maintainer")["token"].as_str().unwrap().to_owned();
        let reader = member("rob", "reader")["token"].as_str().unwrap().to_owned();
        let revoked = member("rex", "maintainer");
        let revoked_token = revoked["token"].as_str().unwrap().to_owned();
        assert_eq!(server.call("DELETE", &format!("/api/tokens/{}", revoked["id"]), Some(&owner), None).status, 204);
        let (expired_token, expired_hash) = umbra_store_server::new_token().unwrap();
        server.runtime.block_on(async {
            let holder = server.store.db().token_by_hash(&umbra_store_server::hash_token(&reader)).await.unwrap().unwrap();
            server.store.db().create_token(holder.member_id, &expired_hash, umbra_store::Scope::Read, "expired", 1).await.unwrap();
        });
        let token = |caller: Caller| -> Option<String> {
            match caller {
                Caller::Owner => Some(owner.clone()),
                Caller::Maintainer => Some(maintainer.clone()),
                Caller::Reader => Some(reader.clone()),
                Caller::Partner => Some(partner.clone()),
                Caller::Other => Some(other.clone()),
                Caller::Anonymous => None,
                Caller::Revoked => Some(revoked_token.clone()),
                Caller::Expired => Some(expired_token.clone()),
            }
        };
        for (name, word) in ARTIFACTS {
            let answer = server.publish(
                &owner,
                &format!("acme/{name}"),
                "1.0.0",
                "domain",
                &domain(word),
                json!({"description": format!("the {word} behaviour"), "policy": policy(name)}),
            );
            assert_eq!(answer.status, 201, "{}", answer.text());
        }
        // Pull everything once as a partner, so logs have entries to leak.
        for (name, _) in ARTIFACTS {
            server.call("GET", &format!("/api/artifacts/acme/{name}/versions/1.0.0/pull?purpose=research"), Some(&partner), None);
        }

        let mut version = 0;
        let mut victims = 0;
        for &(method, path, rule) in TABLE {
            for caller in CALLERS {
                for (name, word) in ARTIFACTS {
                    version += 1;
                    let token = token(caller);
                    let token = token.as_deref();
                    let concrete = path.replace("{org}", "acme").replace("{name}", name).replace("{version}", "1.0.0");
                    let answer = match rule {
                        Rule::Pull => server.call(method, &format!("{concrete}?purpose=education"), token, None),
                        Rule::Search => server.call(method, &format!("{concrete}?q={word}"), token, None),
                        Rule::Publish => {
                            let digest = umbra_store::digest_of(&domain(word));
                            server.blobs_put(&domain(word));
                            let concrete =
                                path.replace("{org}", "acme").replace("{name}", name).replace("{version}", &format!("9.0.{version}"));
                            server.call(
                                method,
                                &concrete,
                                token,
                                Some(("application/json", json!({"kind": "domain", "digest": digest}).to_string().as_bytes())),
                            )
                        }
                        Rule::UploadBlob => server.call(method, &concrete, token, Some(("application/octet-stream", b"bytes"))),
                        Rule::Yank => server.call(method, &concrete, token, Some(("application/json", br#"{"yanked": false}"#))),
                        Rule::Policy => {
                            server.call(method, &concrete, token, Some(("application/json", policy(name).to_string().as_bytes())))
                        }
                        Rule::AddMember => server.call(
                            method,
                            &concrete,
                            token,
                            Some(("application/json", json!({"member": format!("m{version}"), "role": "reader"}).to_string().as_bytes())),
                        ),
                        Rule::CreateToken => server.call(method, &concrete, token, Some(("application/json", br#"{"scope": "read"}"#))),
                        Rule::RevokeToken => {
                            victims += 1;
                            let victim = member(&format!("v{victims}"), "reader");
                            server.call(method, &path.replace("{id}", &victim["id"].to_string()), token, None)
                        }
                        _ => server.call(method, &concrete, token, None),
                    };
                    let want = expected(rule, caller, name);
                    assert_eq!(answer.status, want, "{engine:?} {method} {path} as {caller:?} on {name}: {}", answer.text());
                    if !visible(caller, name) {
                        assert!(!answer.text().contains(word), "{engine:?} {method} {path} as {caller:?} leaks {name}: {}", answer.text());
                    }
                    if matches!(rule, Rule::Search) && answer.status == 200 {
                        let body = answer.json();
                        let hits = body["total"].as_u64().unwrap();
                        let artifacts: std::collections::BTreeSet<&str> =
                            body["hits"].as_array().unwrap().iter().map(|hit| hit["artifact"].as_str().unwrap()).collect();
                        let expected: std::collections::BTreeSet<String> =
                            visible(caller, name).then(|| format!("acme/{name}")).into_iter().collect();
                        assert_eq!(
                            artifacts,
                            expected.iter().map(String::as_str).collect(),
                            "{engine:?} search as {caller:?} for {name}: {body}"
                        );
                        let facet_total: u64 = body["facets"]["kind"].as_object().unwrap().values().map(|v| v.as_u64().unwrap()).sum();
                        assert_eq!(facet_total, hits, "facets count only visible hits");
                    }
                    if matches!(rule, Rule::Log) && answer.status == 200 {
                        assert!(producer(caller));
                    }
                }
            }
        }
        // A search for everything returns only the visible artifacts, for every caller.
        for caller in CALLERS {
            let answer = server.call("GET", "/api/search?q=behaviour&per_page=100", token(caller).as_deref(), None);
            if matches!(caller, Caller::Revoked | Caller::Expired) {
                assert_eq!(answer.status, 401);
                continue;
            }
            let found: Vec<String> =
                answer.json()["hits"].as_array().unwrap().iter().map(|hit| hit["artifact"].as_str().unwrap().to_owned()).collect();
            for (name, _) in ARTIFACTS {
                let listed = found.iter().any(|artifact| artifact == &format!("acme/{name}"));
                assert_eq!(listed, visible(caller, name), "{engine:?} {caller:?} {name}: {found:?}");
            }
        }
    }
}
