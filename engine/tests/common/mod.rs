//! Test support: a probe registry whose leaves play per-tick statuses and log ticks and halts.

#![allow(dead_code, clippy::unwrap_used)]

use std::cell::RefCell;
use std::collections::{BTreeMap, VecDeque};
use std::rc::Rc;

use umbra_engine::exec::{ActionBehavior, BehaviorRegistry, Executor, LeafContext};
use umbra_engine::tree::build::NodeSpec;
use umbra_engine::{KnowledgeBase, Status, TreeDocument};

/// What the probe leaves did.
#[derive(Default)]
pub struct ProbeLog {
    /// Statuses still to play per leaf name (the last one repeats).
    pub scripts: BTreeMap<String, VecDeque<Status>>,
    /// `name` per tick of a leaf, in order.
    pub ticks: Vec<String>,
    /// `name` per halt, in order.
    pub halts: Vec<String>,
}

/// A registry of probe actions plus the shared log.
pub struct Probe {
    pub log: Rc<RefCell<ProbeLog>>,
    pub registry: BehaviorRegistry<()>,
}

struct ProbeAction {
    name: String,
    log: Rc<RefCell<ProbeLog>>,
}

impl ActionBehavior<()> for ProbeAction {
    fn tick(&mut self, _ctx: &mut LeafContext<'_, ()>) -> Status {
        let mut log = self.log.borrow_mut();
        log.ticks.push(self.name.clone());
        let script = log.scripts.entry(self.name.clone()).or_default();
        if script.len() > 1 { script.pop_front().unwrap() } else { script.front().copied().unwrap_or(Status::Success) }
    }

    fn halt(&mut self, _ctx: &mut LeafContext<'_, ()>) {
        self.log.borrow_mut().halts.push(self.name.clone());
    }
}

impl Probe {
    /// Leaves named in `scripts` play the given letters (e.g. `("a", "RRS")`).
    pub fn new(scripts: &[(&str, &str)]) -> Self {
        let log = Rc::new(RefCell::new(ProbeLog::default()));
        for (name, letters) in scripts {
            let statuses = letters.chars().map(|c| Status::from_code(&c.to_string()).unwrap()).collect();
            log.borrow_mut().scripts.insert((*name).to_owned(), statuses);
        }
        let mut registry = BehaviorRegistry::new();
        let shared = log.clone();
        registry.set_default_action(move |call| Ok(Box::new(ProbeAction { name: call.name.clone(), log: shared.clone() })));
        Self { log, registry }
    }

    /// Sets what leaf `name` plays from now on.
    pub fn script(&self, name: &str, letters: &str) {
        let statuses = letters.chars().map(|c| Status::from_code(&c.to_string()).unwrap()).collect();
        self.log.borrow_mut().scripts.insert(name.to_owned(), statuses);
    }

    /// Leaf ticks since the last call, joined by spaces.
    pub fn take_ticks(&self) -> String {
        std::mem::take(&mut self.log.borrow_mut().ticks).join(" ")
    }

    /// Halts since the last call, joined by spaces.
    pub fn take_halts(&self) -> String {
        std::mem::take(&mut self.log.borrow_mut().halts).join(" ")
    }

    /// Compiles `spec` as the single tree of a document.
    pub fn executor(&self, spec: NodeSpec, kb: &mut KnowledgeBase) -> Executor<()> {
        let document = TreeDocument::single("Main", spec.build());
        Executor::new(&document, &self.registry, kb).unwrap()
    }
}

/// Ticks `n` times and returns the root statuses as letters.
pub fn run(executor: &mut Executor<()>, kb: &mut KnowledgeBase, n: usize) -> String {
    (0..n).map(|_| executor.tick_kb(kb).letter()).collect()
}
