//! Tokens: 256 random bits shown once, stored as their SHA-256 (a token is found by its hash,
//! so no comparison of secrets takes secret-dependent time), scoped, expiring, revocable; and a
//! per-address limit on failed attempts against token guessing.

use std::collections::HashMap;
use std::fmt::Write as _;
use std::net::IpAddr;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use sha2::{Digest as _, Sha256};

/// The prefix of every token.
pub const TOKEN_PREFIX: &str = "umbra_";
/// The longest token lifetime (and the default): one year.
pub const MAX_TOKEN_LIFETIME_SECS: u64 = 365 * 24 * 3600;

/// A new random token (`umbra_` + 43 base64url characters) and its hash.
pub fn new_token() -> std::io::Result<(String, String)> {
    let mut bytes = [0_u8; 32];
    getrandom::fill(&mut bytes).map_err(|error| std::io::Error::other(format!("no OS randomness: {error}")))?;
    let token = format!("{TOKEN_PREFIX}{}", base64url(&bytes));
    let hash = hash_token(&token);
    Ok((token, hash))
}

/// The stored form of a token.
pub fn hash_token(token: &str) -> String {
    let digest = Sha256::digest(token.as_bytes());
    digest.iter().fold(String::with_capacity(64), |mut hex, byte| {
        let _ = write!(hex, "{byte:02x}");
        hex
    })
}

/// `true` if `token` has the shape of a token (so malformed ones fail without a lookup).
pub fn is_well_formed(token: &str) -> bool {
    token
        .strip_prefix(TOKEN_PREFIX)
        .is_some_and(|rest| rest.len() == 43 && rest.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_'))
}

fn base64url(bytes: &[u8]) -> String {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_";
    let mut text = String::new();
    for chunk in bytes.chunks(3) {
        let word = chunk.iter().enumerate().fold(0_u32, |word, (i, &b)| word | (u32::from(b) << (16 - 8 * i)));
        for i in 0..=chunk.len() {
            text.push(char::from(ALPHABET[((word >> (18 - 6 * i)) & 63) as usize]));
        }
    }
    text
}

/// Failed token attempts per client address: after `max_failures` within `window`, requests
/// that present a token from that address are refused (`429`) until the window passes.
pub struct FailureLimiter {
    max_failures: u32,
    window: Duration,
    failures: Mutex<HashMap<IpAddr, (Instant, u32)>>,
}

impl FailureLimiter {
    /// A limiter of `max_failures` per `window`.
    pub fn new(max_failures: u32, window: Duration) -> Self {
        Self { max_failures, window, failures: Mutex::new(HashMap::new()) }
    }

    /// `true` if `address` is blocked now.
    pub fn is_blocked(&self, address: IpAddr) -> bool {
        let Ok(failures) = self.failures.lock() else { return false };
        failures.get(&address).is_some_and(|(since, count)| since.elapsed() < self.window && *count >= self.max_failures)
    }

    /// Records a failed attempt from `address`.
    pub fn record_failure(&self, address: IpAddr) {
        let Ok(mut failures) = self.failures.lock() else { return };
        if failures.len() > 100_000 {
            let window = self.window;
            failures.retain(|_, (since, _)| since.elapsed() < window);
        }
        let entry = failures.entry(address).or_insert((Instant::now(), 0));
        if entry.0.elapsed() >= self.window {
            *entry = (Instant::now(), 0);
        }
        entry.1 += 1;
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn tokens_are_random_well_formed_and_hashed() {
        let (a, hash_a) = new_token().unwrap();
        let (b, _) = new_token().unwrap();
        assert_ne!(a, b);
        assert!(is_well_formed(&a), "{a}");
        assert_eq!(hash_token(&a), hash_a);
        assert_eq!(hash_a.len(), 64);
        assert!(!is_well_formed("umbra_short"));
        assert_eq!(base64url(b"\xff\xff\xff"), "____");
    }

    #[test]
    fn repeated_failures_block_an_address_for_the_window() {
        let limiter = FailureLimiter::new(3, Duration::from_mins(1));
        let address: IpAddr = "127.0.0.1".parse().unwrap();
        for _ in 0..3 {
            assert!(!limiter.is_blocked(address));
            limiter.record_failure(address);
        }
        assert!(limiter.is_blocked(address));
        assert!(!limiter.is_blocked("127.0.0.2".parse().unwrap()));
    }
}
