//! First-order-logic conditions over the knowledge base (thesis ch. 2.3).
//!
//! The language is that of PDDL goal descriptions: `and`, `or`, `not`, `imply`,
//! `forall`/`exists` over typed variables, `=`, atoms, and numeric comparisons over fluents and
//! the built-in `(distance a b)` on poses. Evaluation is closed-world; quantifiers range over the
//! KB's finite set of objects of the variable's type (including subtypes).
//!
//! ```
//! use umbra_engine::{KnowledgeBase, logic::{CompiledFormula, parse_formula}};
//! let mut kb = KnowledgeBase::new();
//! kb.add_type("cube", None).unwrap();
//! kb.add_object("red", Some("cube")).unwrap();
//! kb.assert_atom("on-belt", &["red"]);
//! let source = "(exists (?c - cube) (on-belt ?c))";
//! let formula = parse_formula(source).unwrap();
//! let mut compiled = CompiledFormula::compile(&formula, source, &mut kb).unwrap();
//! assert!(compiled.evaluate(&kb));
//! ```

mod eval;
mod formula;
mod parse;

pub use eval::CompiledFormula;
pub use formula::{Arithmetic, Atom, Comparison, Expression, Formula, FormulaKind, POSE_FUNCTION, Term, TypedVariable};
pub use parse::{atom_from_sexpr, expression_from_sexpr, formula_from_sexpr, parse_formula, typed_variables};
