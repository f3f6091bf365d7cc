//! Activation rules compiled from a Human Action Node's PDDL effects (thesis eq 6.8) and the
//! matchers that watch the knowledge base for them.
//!
//! A rule `(⋀_{a ∈ add_h} a) ∧ ¬(⋁_{d ∈ del_h} d) ⇒ activate(t)` is a conjunction of ground
//! literals: each add effect true, each delete effect false. Rules are *armed* when their HAN
//! pauses its tree and fire once, when all their literals hold.
//!
//! [`RuleMatcher`] is incremental, in the spirit of Rete's alpha memories: an index from each
//! atom to the literals that mention it, a count of unmet literals per rule, and the KB's change
//! log ([`KnowledgeBase::atom_changes_since`]) as input — an update costs O(changed atoms ×
//! literals on them), independent of how many rules are armed. [`NaiveMatcher`] re-evaluates
//! every armed rule on every update; it is the reference the tests and the benchmark compare
//! with.

use rustc_hash::FxHashMap;

use crate::kb::{KnowledgeBase, Symbol};
use crate::model::ActionModel;

/// Index of a rule in its matcher.
pub type RuleId = u32;

/// A ground literal of a rule, with its KB key.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RuleLiteral {
    /// `[predicate, args…]`.
    pub key: Box<[Symbol]>,
    /// `true` for an add effect (must hold), `false` for a delete effect (must not).
    pub positive: bool,
    /// The literal as text, e.g. `(in-place s1)` or `(not (holding p1))`.
    pub text: String,
}

/// Eq 6.8's literals for a HAN's model: its add effects positive, its delete effects negative.
pub fn rule_literals(model: &ActionModel, kb: &mut KnowledgeBase) -> Vec<RuleLiteral> {
    let literal = |atom: &crate::model::ModelAtom, positive: bool, kb: &mut KnowledgeBase| {
        let key: Box<[Symbol]> = std::iter::once(kb.intern(&atom.predicate)).chain(atom.args.iter().map(|arg| kb.intern(arg))).collect();
        let text = if positive { atom.to_string() } else { format!("(not {atom})") };
        RuleLiteral { key, positive, text }
    };
    let mut literals: Vec<RuleLiteral> = model.add.iter().map(|atom| literal(atom, true, kb)).collect();
    // An atom both added and deleted ends up added (STRIPS applies deletes first).
    literals.extend(model.del.iter().filter(|atom| !model.add.contains(*atom)).map(|atom| literal(atom, false, kb)));
    literals
}

#[derive(Clone, Debug)]
struct MatchedRule {
    literals: Vec<RuleLiteral>,
    met: Vec<bool>,
    unmet: usize,
    armed: bool,
    queued: bool,
}

/// The incremental matcher. See the module documentation.
#[derive(Clone, Debug, Default)]
pub struct RuleMatcher {
    rules: Vec<MatchedRule>,
    /// Atom → the (rule, literal) pairs that mention it.
    index: FxHashMap<Box<[Symbol]>, Vec<(RuleId, u32)>>,
    /// The KB version the matcher has seen.
    seen_version: u64,
    candidates: Vec<RuleId>,
    fired: Vec<RuleId>,
}

impl RuleMatcher {
    /// An empty matcher.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a (disarmed) rule.
    pub fn add_rule(&mut self, literals: Vec<RuleLiteral>) -> RuleId {
        let id = self.rules.len() as RuleId;
        for (position, literal) in literals.iter().enumerate() {
            self.index.entry(literal.key.clone()).or_default().push((id, position as u32));
        }
        let count = literals.len();
        self.rules.push(MatchedRule { literals, met: vec![false; count], unmet: count, armed: false, queued: false });
        id
    }

    /// Arms `rule`, reading its literals from `kb` once; if they already hold it fires at the
    /// next [`RuleMatcher::update`].
    pub fn arm(&mut self, rule: RuleId, kb: &KnowledgeBase) {
        let Some(matched) = self.rules.get_mut(rule as usize) else { return };
        matched.armed = true;
        matched.unmet = 0;
        for (met, literal) in matched.met.iter_mut().zip(&matched.literals) {
            *met = kb.holds_ids(&literal.key) == literal.positive;
            matched.unmet += usize::from(!*met);
        }
        if matched.unmet == 0 && !matched.queued {
            matched.queued = true;
            self.candidates.push(rule);
        }
    }

    /// Disarms `rule` (it will not fire).
    pub fn disarm(&mut self, rule: RuleId) {
        if let Some(matched) = self.rules.get_mut(rule as usize) {
            matched.armed = false;
        }
    }

    /// Whether `rule` is armed.
    pub fn is_armed(&self, rule: RuleId) -> bool {
        self.rules.get(rule as usize).is_some_and(|matched| matched.armed)
    }

    /// The literals of armed `rule` that do not hold (what its tree waits for).
    pub fn unmet(&self, rule: RuleId) -> impl Iterator<Item = &RuleLiteral> {
        self.rules
            .get(rule as usize)
            .into_iter()
            .flat_map(|matched| matched.literals.iter().zip(&matched.met).filter(|(_, met)| !**met).map(|(literal, _)| literal))
    }

    /// Reads the KB's changes since the last update and returns the armed rules whose literals
    /// all hold now, in the order they became candidates; they are disarmed (a rule fires once
    /// per arming).
    pub fn update(&mut self, kb: &KnowledgeBase) -> &[RuleId] {
        match kb.atom_changes_since(self.seen_version) {
            Ok(changes) => {
                for (key, now_true) in changes {
                    let Some(watchers) = self.index.get(key) else { continue };
                    for &(rule, position) in watchers {
                        let matched = &mut self.rules[rule as usize];
                        if !matched.armed {
                            continue;
                        }
                        let met = now_true == matched.literals[position as usize].positive;
                        let was = std::mem::replace(&mut matched.met[position as usize], met);
                        if was && !met {
                            matched.unmet += 1;
                        } else if !was && met {
                            matched.unmet -= 1;
                            if matched.unmet == 0 && !matched.queued {
                                matched.queued = true;
                                self.candidates.push(rule);
                            }
                        }
                    }
                }
            }
            // More changes than the log keeps: read every armed rule again.
            Err(_) => {
                for rule in 0..self.rules.len() as RuleId {
                    if self.rules[rule as usize].armed {
                        self.arm(rule, kb);
                    }
                }
            }
        }
        self.seen_version = kb.version();
        self.fired.clear();
        for rule in self.candidates.drain(..) {
            let matched = &mut self.rules[rule as usize];
            matched.queued = false;
            if matched.armed && matched.unmet == 0 {
                matched.armed = false;
                self.fired.push(rule);
            }
        }
        &self.fired
    }
}

/// The reference matcher: every armed rule is evaluated in full on every update.
#[derive(Clone, Debug, Default)]
pub struct NaiveMatcher {
    rules: Vec<(Vec<RuleLiteral>, bool)>,
    fired: Vec<RuleId>,
}

impl NaiveMatcher {
    /// An empty matcher.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a (disarmed) rule.
    pub fn add_rule(&mut self, literals: Vec<RuleLiteral>) -> RuleId {
        self.rules.push((literals, false));
        (self.rules.len() - 1) as RuleId
    }

    /// Arms `rule`.
    pub fn arm(&mut self, rule: RuleId) {
        if let Some(entry) = self.rules.get_mut(rule as usize) {
            entry.1 = true;
        }
    }

    /// Disarms `rule`.
    pub fn disarm(&mut self, rule: RuleId) {
        if let Some(entry) = self.rules.get_mut(rule as usize) {
            entry.1 = false;
        }
    }

    /// The armed rules whose literals all hold in `kb`, in rule order; they are disarmed.
    pub fn update(&mut self, kb: &KnowledgeBase) -> &[RuleId] {
        self.fired.clear();
        for (rule, (literals, armed)) in self.rules.iter_mut().enumerate() {
            if *armed && literals.iter().all(|literal| kb.holds_ids(&literal.key) == literal.positive) {
                *armed = false;
                self.fired.push(rule as RuleId);
            }
        }
        &self.fired
    }
}
