//! Model learning (thesis §5.3.2): precondition classifiers over the state vector and
//! per-time-step effect regressions.
//!
//! - [`cart`]: CART decision trees (Gini, class-balanced sample weights), converted into
//!   readable FOL conditions such as `(and (>= (minerals) 150) (>= (gas) 150))`.
//! - [`logistic`]: weighted logistic regression for positive–unlabelled data (Lee & Liu 2003).
//! - [`effects`]: per-time-step linear regression of state changes (eq 5.10–5.12) and the
//!   lingering-effect "idle" pattern.
//!
//! Implemented here rather than with linfa or smartcore: linfa-trees enables ndarray's `rayon`
//! feature (threads, which the wasm build forbids) and linfa-logistic has no per-sample
//! weights; smartcore's fitted decision tree keeps its nodes private (no FOL conversion) and its
//! logistic regression has no sample weights either. Linear algebra is nalgebra's.

pub mod cart;
pub mod effects;
pub mod features;
pub mod logistic;

pub use cart::{DecisionTree, TreeParams};
pub use effects::{EffectModel, EffectParams, StepRegression};
pub use features::FeatureInfo;
pub use logistic::{LogisticParams, LogisticRegression};
