//! `umbra tree run --publish`: the run served with BehaviorTree.CPP's Groot2 protocol
//! (`umbra_groot2::Publisher`) on a runtime of its own, updated after every tick.

use std::net::SocketAddr;

use anyhow::{Context as _, Result};
use umbra_engine::blackboard::Blackboard;
use umbra_engine::exec::Executor;
use umbra_engine::format::monitored::{InstanceRef, write_monitored_tree};
use umbra_engine::{Limits, TreeDocument};
use umbra_groot2::Publisher;
use umbra_groot2::zmtp::FrameLimits;

/// A published run: the publisher and the runtime its connections are served on.
pub struct Published {
    publisher: Publisher,
    // Dropped after the publisher, whose tasks run on it.
    _runtime: tokio::runtime::Runtime,
}

/// Publishes the run of `executor` (compiled from `document`) on `address`.
pub fn start<W: 'static>(document: &TreeDocument, executor: &Executor<W>, address: SocketAddr, limits: &Limits) -> Result<Published> {
    let instances: Vec<InstanceRef<'_>> =
        executor.instances().map(|instance| InstanceRef { tree: instance.tree, node: instance.node, parent: instance.parent }).collect();
    let xml = write_monitored_tree(document, &instances, limits).context("cannot write the tree for Groot2-protocol monitors")?;
    let runtime = tokio::runtime::Builder::new_multi_thread().worker_threads(1).enable_all().build()?;
    let publisher = runtime
        .block_on(Publisher::bind(address, xml, instances.len(), FrameLimits::default()))
        .with_context(|| format!("cannot publish on {address} and the port after it"))?;
    #[allow(clippy::print_stderr, reason = "where the run can be watched")]
    {
        eprintln!("umbra: publishing the run with the Groot2 protocol on {} (and the next port)", publisher.address());
    }
    Ok(Published { publisher, _runtime: runtime })
}

impl Published {
    /// Publishes every node's status and the main tree's blackboard after a tick.
    pub fn after_tick<W: 'static>(&self, executor: &Executor<W>, main_tree: &str) {
        self.publisher.update(executor.instances().map(|instance| instance.status));
        let entries: serde_json::Map<String, serde_json::Value> = executor
            .blackboard()
            .entries(Blackboard::ROOT)
            .map(|(key, value)| (key.to_owned(), value.map_or(serde_json::Value::Null, |value| value.to_string().into())))
            .collect();
        let mut blackboards = serde_json::Map::new();
        blackboards.insert(main_tree.to_owned(), serde_json::Value::Object(entries));
        self.publisher.set_blackboards(blackboards);
    }
}
