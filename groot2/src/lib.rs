//! The Groot2 monitoring protocol of BehaviorTree.CPP 4 (see [`protocol`]), so that Umbra can
//! watch a running BT.CPP robot and BT.CPP's tools can watch Umbra:
//!
//! * [`zmtp`] — ZeroMQ's wire protocol (ZMTP 3.0 over TCP, NULL mechanism) with limits checked
//!   before anything a peer announces is read;
//! * [`protocol`] — the Groot2 messages, encoded and decoded in one place;
//! * [`client`] — attaching to a process's `Groot2Publisher`: tree, statuses, transitions,
//!   blackboards, hooks (breakpoints and status injection);
//! * [`publisher`] — the reverse: an Umbra run served so that Groot2-protocol tools watch it.
//!
//! Native only (tokio).

pub mod client;
pub mod protocol;
pub mod publisher;
pub mod zmtp;

pub use client::{ClientError, ClientOptions, Groot2Client, PollPacer, TRANSITION_BUFFER};
pub use publisher::Publisher;

/// A free port whose successor is free too, for starting a Groot2 publisher (BT.CPP's binds
/// the port it is given and the next one) in tests and benchmarks. Another process may take
/// either before the publisher binds them.
/// Fails after 64 tries, or when loopback cannot be bound at all.
pub fn free_port_pair() -> std::io::Result<u16> {
    for _ in 0..64 {
        let port = std::net::TcpListener::bind("127.0.0.1:0")?.local_addr()?.port();
        if port < u16::MAX && std::net::TcpListener::bind(("127.0.0.1", port + 1)).is_ok() {
            return Ok(port);
        }
    }
    Err(std::io::Error::other("no two free consecutive ports on 127.0.0.1 after 64 tries"))
}
