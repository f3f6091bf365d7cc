//! Evaluating scripts against a blackboard scope, with BehaviorTree.CPP 4.8's semantics.

use thiserror::Error;

use super::script::{AssignOp, BinaryOp, CompareOp, Expr, ExprKind, Program, UnaryOp};
use super::value::parse_real;
use super::{Blackboard, ScopeId, Value};

/// Why a script failed while it ran (where BT.CPP throws from the tick): a missing entry, a
/// type that an operator or an entry does not take.
#[derive(Clone, Debug, PartialEq, Error)]
#[error("{}{message}", offset.map(|offset| format!("column {}: ", offset + 1)).unwrap_or_default())]
pub struct ScriptRuntimeError {
    /// Byte offset of the expression that failed, when known.
    pub offset: Option<usize>,
    /// What went wrong.
    pub message: String,
}

impl ScriptRuntimeError {
    pub(super) fn new(message: String) -> Self {
        Self { offset: None, message }
    }

    fn at(mut self, offset: usize) -> Self {
        self.offset.get_or_insert(offset);
        self
    }
}

type Result<T> = std::result::Result<T, ScriptRuntimeError>;

impl Program {
    /// Runs the script's statements in order against `scope` of `board` and returns the last
    /// one's value (`None` for an empty script). Entries written before an error stay written,
    /// as in BT.CPP.
    pub fn run(&self, board: &mut Blackboard, scope: ScopeId) -> Result<Option<Value>> {
        let mut last = None;
        for statement in &self.statements {
            last = Some(evaluate(statement, board, scope)?);
        }
        Ok(last)
    }

    /// Runs the script and casts its value to a truth value as BT.CPP does for conditions
    /// (`ScriptCondition`, `Precondition`, `_skipIf` …): 0/1 integers, any real, no strings.
    pub fn holds(&self, board: &mut Blackboard, scope: ScopeId) -> Result<bool> {
        match self.run(board, scope)? {
            Some(value) => value.to_bool(),
            None => Err(ScriptRuntimeError::new("an empty script is not a condition".to_owned())),
        }
    }
}

fn evaluate(expr: &Expr, board: &mut Blackboard, scope: ScopeId) -> Result<Value> {
    evaluate_kind(expr, board, scope).map_err(|error| error.at(expr.start))
}

fn evaluate_kind(expr: &Expr, board: &mut Blackboard, scope: ScopeId) -> Result<Value> {
    match &expr.kind {
        ExprKind::Int(value) => Ok(Value::Int(*value)),
        ExprKind::Real(value) => Ok(Value::Real(*value)),
        ExprKind::Str(text) => Ok(Value::Str(text.clone())),
        ExprKind::Name(name) => read(board, scope, name),
        ExprKind::Unary(op, operand) => {
            let value = evaluate(operand, board, scope)?;
            if !value.is_number() {
                return Err(ScriptRuntimeError::new(format!("`{}` does not apply to a string", unary_symbol(*op))));
            }
            let real = value.to_real()?;
            Ok(Value::Real(match op {
                UnaryOp::Negate => -real,
                // BT.CPP truncates the real to an integer here, without checking.
                UnaryOp::Complement => !(real as i64) as f64,
                UnaryOp::Not => f64::from(u8::from(real == 0.0)),
            }))
        }
        ExprKind::Binary(op, left, right) => {
            let left = evaluate(left, board, scope)?;
            let right = evaluate(right, board, scope)?;
            binary(*op, &left, &right)
        }
        ExprKind::Compare(ops, operands) => {
            let Some(first) = operands.first() else { return Ok(Value::Real(1.0)) };
            let mut left = evaluate(first, board, scope)?;
            for (op, operand) in ops.iter().zip(&operands[1..]) {
                let right = evaluate(operand, board, scope)?;
                if !compare(*op, &left, &right).map_err(|error| error.at(operand.start))? {
                    return Ok(Value::Real(0.0));
                }
                left = right;
            }
            Ok(Value::Real(1.0))
        }
        ExprKind::If(condition, then, otherwise) => {
            let taken = match evaluate(condition, board, scope)? {
                Value::Str(text) if !text.is_empty() => true,
                value => value.to_real()? != 0.0,
            };
            evaluate(if taken { then } else { otherwise }, board, scope)
        }
        ExprKind::Assign(op, target, value) => assign(*op, target, value, board, scope),
    }
}

/// A name: an enum value (as a real, as BT.CPP gives it), else the entry's value.
fn read(board: &Blackboard, scope: ScopeId, name: &str) -> Result<Value> {
    if let Some(value) = board.enum_value(name) {
        return Ok(Value::Real(value as f64));
    }
    let Some((place, key)) = board.resolve(scope, name) else {
        return Err(ScriptRuntimeError::new(format!("no blackboard entry `{name}` (nor an enum of that name)")));
    };
    board.value_in(place, key).cloned().ok_or_else(|| ScriptRuntimeError::new(format!("the blackboard entry `{name}` has no value yet")))
}

fn binary(op: BinaryOp, left: &Value, right: &Value) -> Result<Value> {
    let refuse = || {
        Err(ScriptRuntimeError::new(format!("`{}` does not take a {} and a {}", binary_symbol(op), left.type_name(), right.type_name())))
    };
    let numbers = left.is_number() && right.is_number();
    match op {
        BinaryOp::Concat => Ok(Value::Str(format!("{left}{right}"))),
        BinaryOp::Plus | BinaryOp::Minus | BinaryOp::Times | BinaryOp::Divide if numbers => {
            let (l, r) = (left.to_real()?, right.to_real()?);
            Ok(Value::Real(match op {
                BinaryOp::Plus => l + r,
                BinaryOp::Minus => l - r,
                BinaryOp::Times => l * r,
                _ => l / r,
            }))
        }
        BinaryOp::Plus => match (left, right) {
            (Value::Str(l), Value::Str(r)) => Ok(Value::Str(format!("{l}{r}"))),
            _ => refuse(),
        },
        BinaryOp::BitAnd | BinaryOp::BitOr | BinaryOp::BitXor if numbers => {
            let integers = left.to_int().and_then(|l| Ok((l, right.to_int()?)));
            let (l, r) = integers.map_err(|_| ScriptRuntimeError::new(format!("`{}` needs integer operands", binary_symbol(op))))?;
            let bits = match op {
                BinaryOp::BitAnd => l & r,
                BinaryOp::BitOr => l | r,
                _ => l ^ r,
            };
            Ok(Value::Real(bits as f64))
        }
        BinaryOp::And | BinaryOp::Or if numbers => {
            let truths = left.to_bool().and_then(|l| Ok((l, right.to_bool()?)));
            let (l, r) = truths.map_err(|error| {
                ScriptRuntimeError::new(format!("`{}` needs truth values (0 or 1, or a real): {}", binary_symbol(op), error.message))
            })?;
            Ok(Value::Real(f64::from(u8::from(if op == BinaryOp::And { l && r } else { l || r }))))
        }
        _ => refuse(),
    }
}

fn compare(op: CompareOp, left: &Value, right: &Value) -> Result<bool> {
    let ordering = match (left, right) {
        (Value::Str(l), Value::Str(r)) => {
            return Ok(match op {
                CompareOp::Equal => l == r,
                CompareOp::NotEqual => l != r,
                CompareOp::Less => l < r,
                CompareOp::Greater => l > r,
                CompareOp::LessEqual => l <= r,
                CompareOp::GreaterEqual => l >= r,
            });
        }
        // A string compared with a number is read as a number (BT.CPP 4.8).
        _ => (number_for_comparison(left)?, number_for_comparison(right)?),
    };
    let (l, r) = ordering;
    Ok(match op {
        CompareOp::Equal => Value::same_reals(l, r),
        CompareOp::NotEqual => !Value::same_reals(l, r),
        CompareOp::Less => l < r,
        CompareOp::Greater => l > r,
        CompareOp::LessEqual => l <= r,
        CompareOp::GreaterEqual => l >= r,
    })
}

fn number_for_comparison(value: &Value) -> Result<f64> {
    match value {
        Value::Str(text) => {
            parse_real(text).ok_or_else(|| ScriptRuntimeError::new(format!("the string '{text}' is compared with a number but is not one")))
        }
        number => number.to_real(),
    }
}

fn assign(op: AssignOp, target: &Expr, value: &Expr, board: &mut Blackboard, scope: ScopeId) -> Result<Value> {
    let ExprKind::Name(key) = &target.kind else {
        return Err(ScriptRuntimeError::new("the left side of an assignment must be a blackboard key".to_owned()));
    };
    // The entry is looked up (or created by `:=`) before the right side runs, as in BT.CPP, and
    // found again, in the same place, to store the value (the right side may create entries,
    // so the place is not kept across it; the lookups borrow the key).
    if board.resolve(scope, key).is_none() {
        if op != AssignOp::Create {
            return Err(ScriptRuntimeError::new(format!(
                "the blackboard entry `{key}` does not exist yet; `:=` creates an entry, `=` changes one"
            )));
        }
        board.create(scope, key);
    }
    let value = evaluate(value, board, scope)?;
    let Some((place, name)) = board.resolve(scope, key) else {
        return Err(ScriptRuntimeError::new(format!("the blackboard entry `{key}` was removed while it was assigned")));
    };
    let name = name.to_owned();
    let current = board.value_in(place, &name).cloned();
    let stored = match (op, current) {
        (AssignOp::Create | AssignOp::Existing, None) => value,
        (AssignOp::Create | AssignOp::Existing, Some(current)) => converted(key, &current, value, true)?,
        (_, None) => return Err(ScriptRuntimeError::new(format!("the blackboard entry `{key}` has no value to change yet"))),
        (_, Some(current)) => {
            let combined = if value.is_number() {
                if !current.is_number() {
                    return Err(ScriptRuntimeError::new(format!("`{key}` holds a string: `{}` needs a number", assign_symbol(op))));
                }
                let (l, r) = (current.to_real()?, value.to_real()?);
                Value::Real(match op {
                    AssignOp::Plus => l + r,
                    AssignOp::Minus => l - r,
                    AssignOp::Times => l * r,
                    _ => l / r,
                })
            } else if op == AssignOp::Plus {
                Value::Str(format!("{current}{value}"))
            } else {
                return Err(ScriptRuntimeError::new(format!("`{}` does not take a string", assign_symbol(op))));
            };
            converted(key, &current, combined, false)?
        }
    };
    board.store_at(place, &name, stored.clone());
    Ok(stored)
}

/// `value` as the type of the entry's current value (BT.CPP's `copyInto`): integers take
/// integral reals, reals take integers, strings only strings. A string assigned with `=` or
/// `:=` to a number entry is read as a real, which replaces the entry's value (BT.CPP's string
/// converter of a script-made entry); a compound assignment has no such conversion.
pub(super) fn converted(key: &str, current: &Value, value: Value, read_strings: bool) -> Result<Value> {
    let refuse = |value: &Value| {
        Err(ScriptRuntimeError::new(format!(
            "the entry `{key}` holds a {}; a {} ({value}) cannot be stored in it",
            current.type_name(),
            value.type_name()
        )))
    };
    match (current, value) {
        (Value::Str(_), value @ Value::Str(_)) | (Value::Int(_), value @ Value::Int(_)) | (Value::Real(_), value @ Value::Real(_)) => {
            Ok(value)
        }
        (Value::Int(_), Value::Real(real)) => match Value::Real(real).to_int() {
            Ok(integer) => Ok(Value::Int(integer)),
            Err(_) => refuse(&Value::Real(real)),
        },
        (Value::Real(_), Value::Int(integer)) => Ok(Value::Real(integer as f64)),
        (Value::Int(_) | Value::Real(_), Value::Str(text)) if read_strings => match parse_real(&text) {
            Some(real) => Ok(Value::Real(real)),
            None => refuse(&Value::Str(text)),
        },
        (_, value) => refuse(&value),
    }
}

fn unary_symbol(op: UnaryOp) -> &'static str {
    match op {
        UnaryOp::Negate => "-",
        UnaryOp::Complement => "~",
        UnaryOp::Not => "!",
    }
}

fn binary_symbol(op: BinaryOp) -> &'static str {
    match op {
        BinaryOp::Plus => "+",
        BinaryOp::Minus => "-",
        BinaryOp::Times => "*",
        BinaryOp::Divide => "/",
        BinaryOp::BitAnd => "&",
        BinaryOp::BitOr => "|",
        BinaryOp::BitXor => "^",
        BinaryOp::And => "&&",
        BinaryOp::Or => "||",
        BinaryOp::Concat => "..",
    }
}

fn assign_symbol(op: AssignOp) -> &'static str {
    match op {
        AssignOp::Create => ":=",
        AssignOp::Existing => "=",
        AssignOp::Plus => "+=",
        AssignOp::Minus => "-=",
        AssignOp::Times => "*=",
        AssignOp::Divide => "/=",
    }
}
