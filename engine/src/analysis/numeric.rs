//! Comparisons of numeric quantities against constants, encoded exactly for the SAT solver.
//!
//! The thesis' SAT argument (ch. 2.3) covers the finite, closed-world part of the KB; numeric
//! fluents range over the reals. A comparison of one quantity `q` (a fluent, a `distance`, or
//! any expression over them) with a constant `c` is still decidable by SAT with the *order
//! encoding*: for each threshold `c` the quantity is compared with, two propositional
//! variables `q ≥ c` and `q > c`, and for all thresholds `c₁ < c₂ < …` of one quantity the
//! chain `q > cᵢ → q ≥ cᵢ` and `q ≥ cᵢ₊₁ → q > cᵢ` (added as invariants). Every assignment
//! consistent with the chain is the picture of a real value of `q` (pick `c` itself for
//! "`≥ c` but not `> c`", a point between two thresholds otherwise), so
//! `(> (fuel t) 5) ∧ (< (fuel t) 3)` is reported unsatisfiable while `(>= q 3) ∧ (<= q 3)` is
//! not.
//!
//! An undefined fluent makes every comparison over it false (the executor's NaN), so each
//! comparison also requires a `q is defined` variable: `(not (> q 3))` and `(not (<= q 3))`
//! together mean "undefined", which is satisfiable. Comparisons between two non-constant
//! expressions stay opaque variables (an over-approximation: "unsatisfiable" stays sound).

use std::cmp::Ordering;
use std::fmt;
use std::hash::{Hash, Hasher};

use crate::logic::{Comparison, Expression};

/// A comparison threshold: a real number that is not NaN, with `-0 = 0`, totally ordered so
/// it can key the atom table.
#[derive(Clone, Copy, Debug)]
pub struct Threshold(f64);

impl Threshold {
    /// `None` for NaN (a comparison with NaN is always false).
    pub fn new(value: f64) -> Option<Self> {
        if value.is_nan() {
            None
        } else {
            // `+ 0.0` turns -0 into +0, so the two compare and hash alike.
            Some(Self(value + 0.0))
        }
    }

    /// The number.
    pub fn value(self) -> f64 {
        self.0
    }
}

impl PartialEq for Threshold {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}

impl Eq for Threshold {}

impl PartialOrd for Threshold {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Threshold {
    fn cmp(&self, other: &Self) -> Ordering {
        self.0.total_cmp(&other.0)
    }
}

impl Hash for Threshold {
    fn hash<H: Hasher>(&self, state: &mut H) {
        self.0.to_bits().hash(state);
    }
}

impl fmt::Display for Threshold {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0)
    }
}

/// One point of a quantity's order chain: `q ≥ c` (`strict = false`) or `q > c`.
///
/// Points are ordered so that a larger point implies every smaller one: `≥ c₁ < > c₁ < ≥ c₂`
/// for `c₁ < c₂`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct BoundPoint {
    /// The constant.
    pub threshold: Threshold,
    /// `>` rather than `≥`.
    pub strict: bool,
}

impl BoundPoint {
    /// The operator, as PDDL writes it.
    pub fn symbol(self) -> &'static str {
        if self.strict { ">" } else { ">=" }
    }
}

/// How a comparison `q op c` reads in bound points: which must hold and which must not
/// (besides "q is defined").
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BoundLiterals {
    /// Points that must be true.
    pub holds: Vec<BoundPoint>,
    /// Points that must be false.
    pub fails: Vec<BoundPoint>,
}

/// `q op c` as bound literals (see the module documentation).
pub fn bound_literals(op: Comparison, threshold: Threshold) -> BoundLiterals {
    let at_least = BoundPoint { threshold, strict: false };
    let above = BoundPoint { threshold, strict: true };
    let (holds, fails) = match op {
        Comparison::Greater => (vec![above], vec![]),
        Comparison::GreaterOrEqual => (vec![at_least], vec![]),
        Comparison::Less => (vec![], vec![at_least]),
        Comparison::LessOrEqual => (vec![], vec![above]),
        Comparison::Equal => (vec![at_least], vec![above]),
    };
    BoundLiterals { holds, fails }
}

/// `c op e` rewritten as `e op' c`.
pub fn flipped(op: Comparison) -> Comparison {
    match op {
        Comparison::Less => Comparison::Greater,
        Comparison::LessOrEqual => Comparison::GreaterOrEqual,
        Comparison::Greater => Comparison::Less,
        Comparison::GreaterOrEqual => Comparison::LessOrEqual,
        Comparison::Equal => Comparison::Equal,
    }
}

/// The value of an expression without fluents (`3`, `(- 2)`, `(* 2 1.5)`), else `None`.
pub fn constant_value(expression: &Expression) -> Option<f64> {
    match expression {
        Expression::Number(value, _) => Some(*value),
        Expression::Negate(inner, _) => constant_value(inner).map(|value| -value),
        Expression::Binary(op, left, right, _) => Some(op.apply(constant_value(left)?, constant_value(right)?)),
        Expression::Fluent { .. } | Expression::Distance(..) => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(value: f64, strict: bool) -> BoundPoint {
        BoundPoint { threshold: Threshold::new(value).unwrap_or_else(|| unreachable!()), strict }
    }

    #[test]
    fn points_are_ordered_along_the_real_line() {
        assert!(point(1.0, false) < point(1.0, true));
        assert!(point(1.0, true) < point(2.0, false));
        assert!(point(-3.5, true) < point(-0.0, false));
        assert_eq!(point(-0.0, false), point(0.0, false));
        assert!(Threshold::new(f64::NAN).is_none());
    }

    #[test]
    fn comparisons_read_as_bound_literals() {
        let three = Threshold::new(3.0).unwrap_or_else(|| unreachable!());
        assert_eq!(bound_literals(Comparison::Less, three), BoundLiterals { holds: vec![], fails: vec![point(3.0, false)] });
        assert_eq!(
            bound_literals(Comparison::Equal, three),
            BoundLiterals { holds: vec![point(3.0, false)], fails: vec![point(3.0, true)] }
        );
        assert_eq!(flipped(Comparison::LessOrEqual), Comparison::GreaterOrEqual);
    }

    #[test]
    fn constants_fold() {
        let expression = crate::logic::parse_formula("(< (* 2 (- 1.5)) (fuel t))").unwrap_or_else(|e| panic!("{e}"));
        let crate::logic::FormulaKind::Compare(_, left, right) = &expression.kind else { panic!("{expression:?}") };
        assert_eq!(constant_value(left), Some(-3.0));
        assert_eq!(constant_value(right), None);
    }
}
