//! The tag table: how one BT.CPP element (tag, attributes, number of child elements) becomes a
//! [`NodeKind`]. Shared by the importer and by the exporter, which asks it whether a node written
//! in the short `<Tag …/>` form would be read back as the same kind.

use std::collections::BTreeMap;

use rustc_hash::{FxHashMap, FxHashSet};

use crate::span::Span;
use crate::tree::{FallbackMode, LeafCall, NodeCategory, NodeClass, NodeKind, SequenceMode};

/// Attribute holding the node label.
pub(super) const NAME: &str = "name";
/// Attribute holding `Node::description` / `Tree::description`.
pub(super) const DESCRIPTION: &str = "_description";
/// Attribute holding `Node::model` as JSON.
pub(super) const MODEL: &str = "_umbra_model";
/// Attribute holding non-attribute metadata as a JSON object.
pub(super) const META: &str = "_umbra_meta";
/// Attribute holding ports that cannot be written as attributes, as a JSON object.
pub(super) const PORTS: &str = "_umbra_ports";
/// Attribute holding positional args that `;` cannot join losslessly, as a JSON array.
pub(super) const ARGS_JSON: &str = "_umbra_args";
/// Attribute holding positional args joined with `;`.
pub(super) const ARGS: &str = "args";
/// Marker attribute of `<TreeNodesModel>` entries written by the exporter.
pub(super) const GENERATED: &str = "_umbra_generated";
/// Metadata key prefix of preserved BT.CPP attributes.
pub(super) const BTCPP: &str = "btcpp:";

/// One attribute of an element, unescaped, with the span of its value (for messages).
#[derive(Clone, Debug)]
pub(super) struct Attr<'s> {
    pub key: &'s str,
    pub value: String,
    pub span: Span,
}

/// What the importer knows when it classifies a tag that has no fixed meaning.
pub(super) struct Context<'c> {
    /// Categories declared in `<TreeNodesModel>` (stored and generated ones).
    pub categories: &'c FxHashMap<String, NodeCategory>,
    /// Names of all trees of the document, included ones too.
    pub trees: &'c FxHashSet<String>,
}

/// The kind built for an element, the metadata its extra attributes became, and warnings.
#[derive(Debug)]
pub(super) struct Built {
    pub kind: NodeKind,
    pub metadata: BTreeMap<String, String>,
    pub warnings: Vec<(Option<Span>, String)>,
}

/// Why an element cannot be imported: at `span` (the element itself when `None`), what was
/// expected.
#[derive(Debug)]
pub(super) struct Problem {
    pub span: Option<Span>,
    pub expected: String,
}

impl Problem {
    fn at_element(expected: impl Into<String>) -> Self {
        Self { span: None, expected: expected.into() }
    }
}

/// Elements of the file structure, never node types.
pub(super) fn is_structural_tag(tag: &str) -> bool {
    matches!(tag, "root" | "BehaviorTree" | "TreeNodesModel" | "include")
}

/// Tags whose meaning is fixed by this module (BT.CPP controls and decorators Umbra models,
/// the v3 `<Action ID>` forms, `SubTree`, and Umbra's own tags).
pub(super) fn is_special_tag(tag: &str) -> bool {
    matches!(
        tag,
        "Sequence"
            | "ReactiveSequence"
            | "SequenceWithMemory"
            | "SequenceStar"
            | "Fallback"
            | "ReactiveFallback"
            | "Parallel"
            | "Inverter"
            | "ForceSuccess"
            | "ForceFailure"
            | "Repeat"
            | "RetryUntilSuccessful"
            | "RetryUntilSuccesful"
            | "Timeout"
            | "SubTree"
            | "Action"
            | "Condition"
            | "Decorator"
            | "Control"
            | "DynamicSequence"
            | "HumanAction"
            | "SharedControl"
            | "ControlBarrier"
            | "Delta"
            | "FolCondition"
    )
}

/// Built-in node types of BehaviorTree.CPP 4.10 that Umbra keeps as opaque calls, by category.
pub(super) fn builtin_category(tag: &str) -> Option<NodeCategory> {
    Some(match tag {
        "AlwaysSuccess" | "AlwaysFailure" | "Script" | "SetBlackboard" | "UnsetBlackboard" | "Sleep" => NodeCategory::Action,
        "ScriptCondition" | "WasEntryUpdated" => NodeCategory::Condition,
        "Delay"
        | "RunOnce"
        | "KeepRunningUntilFailure"
        | "Precondition"
        | "LoopInt"
        | "LoopDouble"
        | "LoopString"
        | "LoopBool"
        | "SkipUnlessUpdated"
        | "WaitValueUpdate" => NodeCategory::Decorator,
        "IfThenElse" | "WhileDoElse" | "Switch2" | "Switch3" | "Switch4" | "Switch5" | "Switch6" | "ParallelAll" | "ManualSelector"
        | "AsyncSequence" | "AsyncFallback" => NodeCategory::Control,
        _ => return None,
    })
}

/// The `<TreeNodesModel>` category that makes an unknown tag import as this call-based kind.
pub(super) fn call_category(kind: &NodeKind) -> Option<NodeCategory> {
    match kind {
        NodeKind::Action(_) => Some(NodeCategory::Action),
        NodeKind::NamedCondition(_) => Some(NodeCategory::Condition),
        NodeKind::CustomDecorator(_) => Some(NodeCategory::Decorator),
        NodeKind::CustomControl(_) => Some(NodeCategory::Control),
        _ => None,
    }
}

/// `true` for an XML name usable as tag or attribute name (a conservative subset of the XML
/// `Name` production: no leading `:`, `-`, `.` or digit).
pub(super) fn is_xml_name(name: &str) -> bool {
    let bytes = name.as_bytes();
    if let Some(first) = bytes.first()
        && name.is_ascii()
    {
        return (first.is_ascii_alphabetic() || *first == b'_')
            && bytes.iter().all(|b| b.is_ascii_alphanumeric() || matches!(b, b'_' | b'-' | b'.' | b':'));
    }
    let mut chars = name.chars();
    let Some(first) = chars.next() else { return false };
    (first.is_alphabetic() || first == '_') && chars.all(|c| c.is_alphanumeric() || matches!(c, '_' | '-' | '.' | ':'))
}

/// `true` for attribute names the importer consumes on every element (label, Umbra fields).
pub(super) fn is_generic_reserved(key: &str) -> bool {
    key == NAME || key == DESCRIPTION || key.starts_with("_umbra_")
}

/// Parameter attributes consumed by the special tag `tag` (not available for metadata).
pub(super) fn params_of(tag: &str) -> &'static [&'static str] {
    match tag {
        "Parallel" => &["success_count", "failure_count"],
        "Repeat" => &["num_cycles"],
        "RetryUntilSuccessful" | "RetryUntilSuccesful" => &["num_attempts"],
        "Timeout" => &["msec"],
        "Delta" => &["phase"],
        "FolCondition" => &["formula"],
        "SubTree" | "Action" | "Condition" | "Decorator" | "Control" | "HumanAction" | "SharedControl" | "ControlBarrier" => &["ID"],
        _ => &[],
    }
}

fn find<'a, 's>(attrs: &'a [Attr<'s>], key: &str) -> Option<&'a Attr<'s>> {
    attrs.iter().find(|attr| attr.key == key)
}

fn remove<'s>(attrs: &mut Vec<Attr<'s>>, key: &str) -> Option<Attr<'s>> {
    let index = attrs.iter().position(|attr| attr.key == key)?;
    Some(attrs.remove(index))
}

fn to_metadata(attrs: Vec<Attr<'_>>) -> BTreeMap<String, String> {
    attrs.into_iter().map(|attr| (format!("{BTCPP}{}", attr.key), attr.value)).collect()
}

/// Named ports from attributes, plus those of an `_umbra_ports` JSON object.
fn ports_of(mut attrs: Vec<Attr<'_>>) -> Result<BTreeMap<String, String>, Problem> {
    let extra = remove(&mut attrs, PORTS);
    let mut ports: BTreeMap<String, String> = attrs.into_iter().map(|attr| (attr.key.to_owned(), attr.value)).collect();
    if let Some(extra) = extra {
        let map: BTreeMap<String, String> = serde_json::from_str(&extra.value)
            .map_err(|error| Problem { span: Some(extra.span), expected: format!("`{PORTS}` to be a JSON object of strings ({error})") })?;
        ports.extend(map);
    }
    Ok(ports)
}

/// A leaf call named `name`: `args` (`;`-separated) or `_umbra_args` (JSON) → positional args,
/// every other attribute → a port.
fn leaf_call(name: &str, mut attrs: Vec<Attr<'_>>) -> Result<LeafCall, Problem> {
    let mut args: Vec<String> = match remove(&mut attrs, ARGS) {
        Some(attr) if attr.value.is_empty() => Vec::new(),
        Some(attr) => attr.value.split(';').map(str::to_owned).collect(),
        None => Vec::new(),
    };
    if let Some(attr) = remove(&mut attrs, ARGS_JSON) {
        args = serde_json::from_str(&attr.value).map_err(|error| Problem {
            span: Some(attr.span),
            expected: format!("`{ARGS_JSON}` to be a JSON array of strings ({error})"),
        })?;
    }
    Ok(LeafCall { name: name.to_owned(), args, ports: ports_of(attrs)? })
}

/// A BT.CPP count where `-1` means "forever".
#[derive(Clone, Copy)]
enum Count {
    Forever,
    Times(u32),
}

impl Count {
    /// `-1` or `0 ≤ n ≤ u32::MAX`; `None` when invalid.
    fn parse(text: &str) -> Option<Self> {
        match text.trim() {
            "-1" => Some(Self::Forever),
            other => other.parse::<u32>().ok().map(Self::Times),
        }
    }

    fn times(self) -> Option<u32> {
        match self {
            Self::Forever => None,
            Self::Times(n) => Some(n),
        }
    }
}

/// BT.CPP's negative thresholds count from the number of children: -1 = N, -2 = N − 1, …
fn resolve_threshold(value: i64, children: i64) -> i64 {
    if value < 0 { (children + value + 1).max(0) } else { value }
}

/// The kind for `<tag attrs…>` with `children` child elements. `attrs` excludes `name` and the
/// `_description` / `_umbra_model` / `_umbra_meta` attributes, which apply to every element.
pub(super) fn build_kind(tag: &str, mut attrs: Vec<Attr<'_>>, children: usize, context: &Context<'_>) -> Result<Built, Problem> {
    let mut warnings = Vec::new();
    let unit = |kind: NodeKind| -> Option<NodeKind> { Some(kind) };
    let fixed = match tag {
        "Sequence" => unit(NodeKind::Sequence { mode: SequenceMode::Memory }),
        "ReactiveSequence" => unit(NodeKind::Sequence { mode: SequenceMode::Reactive }),
        "SequenceWithMemory" | "SequenceStar" => unit(NodeKind::Sequence { mode: SequenceMode::MemoryAcrossFailure }),
        "Fallback" => unit(NodeKind::Fallback { mode: FallbackMode::Memory }),
        "ReactiveFallback" => unit(NodeKind::Fallback { mode: FallbackMode::Reactive }),
        "DynamicSequence" => unit(NodeKind::DynamicSequence),
        "Inverter" => unit(NodeKind::Inverter),
        "ForceSuccess" => unit(NodeKind::ForceSuccess),
        "ForceFailure" => unit(NodeKind::ForceFailure),
        "Parallel" => Some(parallel(&mut attrs, children, &mut warnings)?),
        "Repeat" | "RetryUntilSuccessful" | "RetryUntilSuccesful" | "Timeout" => {
            let param = if tag == "Repeat" {
                "num_cycles"
            } else if tag == "Timeout" {
                "msec"
            } else {
                "num_attempts"
            };
            let parsed = find(&attrs, param).and_then(|attr| Count::parse(&attr.value));
            let kind = match parsed {
                Some(count) if tag == "Repeat" => Some(NodeKind::Repeat { times: count.times() }),
                Some(Count::Times(ticks)) if tag == "Timeout" => Some(NodeKind::Timeout { ticks }),
                Some(count) if tag != "Timeout" => Some(NodeKind::RetryUntilSuccess { attempts: count.times() }),
                _ => None,
            };
            if kind.is_some() {
                remove(&mut attrs, param);
            } else {
                let found = find(&attrs, param).map_or_else(|| "it is missing".to_owned(), |a| format!("found `{}`", a.value));
                warnings.push((
                    None,
                    format!(
                        "`{tag}` needs an integer `{param}` ({found}); imported as a custom decorator `{tag}` with its attributes as ports"
                    ),
                ));
                let call = leaf_call(tag, attrs)?;
                return finish(tag, NodeKind::CustomDecorator(call), BTreeMap::new(), warnings, children);
            }
            kind
        }
        "Delta" => remove(&mut attrs, "phase").map(|phase| NodeKind::Delta { phase: phase.value }),
        "FolCondition" => remove(&mut attrs, "formula").map(|formula| NodeKind::Condition { formula: formula.value }),
        "SubTree" => {
            let id =
                remove(&mut attrs, "ID").ok_or_else(|| Problem::at_element("attribute `ID` naming the referenced tree in `<SubTree>`"))?;
            let kind = NodeKind::SubTree { tree: id.value, ports: ports_of(attrs)? };
            return finish(tag, kind, BTreeMap::new(), warnings, children);
        }
        "Action" | "Condition" | "Decorator" | "Control" | "HumanAction" | "SharedControl" | "ControlBarrier" => {
            match remove(&mut attrs, "ID") {
                Some(id) => {
                    let call = leaf_call(&id.value, attrs)?;
                    let kind = match tag {
                        "Action" => NodeKind::Action(call),
                        "Condition" => NodeKind::NamedCondition(call),
                        "Decorator" => NodeKind::CustomDecorator(call),
                        "Control" => NodeKind::CustomControl(call),
                        "HumanAction" => NodeKind::HumanAction(call),
                        "SharedControl" => NodeKind::SharedControl(call),
                        _ => NodeKind::Cbf(call),
                    };
                    return finish(tag, kind, BTreeMap::new(), warnings, children);
                }
                None if matches!(tag, "Action" | "Condition" | "Decorator" | "Control") => {
                    return Err(Problem::at_element(format!("attribute `ID` naming the node type in `<{tag}>`")));
                }
                None => None,
            }
        }
        _ => return generic(tag, attrs, children, context, warnings),
    };
    if let Some(kind) = fixed {
        return finish(tag, kind, to_metadata(attrs), warnings, children);
    }
    let param = params_of(tag).first().copied().unwrap_or("ID");
    warnings.push((None, format!("`<{tag}>` without attribute `{param}` is imported as an ordinary node type `{tag}`")));
    generic(tag, attrs, children, context, warnings)
}

fn parallel(attrs: &mut Vec<Attr<'_>>, children: usize, warnings: &mut Vec<(Option<Span>, String)>) -> Result<NodeKind, Problem> {
    let n = i64::try_from(children).unwrap_or(i64::MAX);
    let m = match remove(attrs, "success_count") {
        None => n,
        Some(attr) => {
            let value: i64 = attr
                .value
                .trim()
                .parse()
                .map_err(|_| Problem { span: Some(attr.span), expected: "an integer `success_count` (-1 = all children)".to_owned() })?;
            resolve_threshold(value, n)
        }
    };
    let success_threshold =
        u32::try_from(m).map_err(|_| Problem { span: None, expected: format!("a `success_count` of at most {}", u32::MAX) })?;
    if let Some(attr) = find(attrs, "failure_count") {
        let umbra = n - m + 1;
        // Equal as written or after BT.CPP's resolution of negative counts (the exporter writes
        // N − m + 1 verbatim, which is negative only for trees with m > N + 1).
        let given = attr.value.trim().parse::<i64>().ok();
        if given.is_some_and(|value| value == umbra || resolve_threshold(value, n) == umbra) {
            remove(attrs, "failure_count");
        } else {
            warnings.push((
                Some(attr.span),
                format!(
                    "`Parallel` failure_count=\"{}\" differs from N − m + 1 = {umbra}, the failure rule Umbra executes; kept as metadata `{BTCPP}failure_count` for export",
                    attr.value
                ),
            ));
        }
    }
    Ok(NodeKind::Parallel { success_threshold })
}

/// A tag without fixed meaning: declared category, built-in table, tree name, child count.
fn generic(
    tag: &str,
    attrs: Vec<Attr<'_>>,
    children: usize,
    context: &Context<'_>,
    warnings: Vec<(Option<Span>, String)>,
) -> Result<Built, Problem> {
    if is_structural_tag(tag) {
        return Err(Problem::at_element(format!("a node element (`<{tag}>` is not allowed inside a tree)")));
    }
    let category = context
        .categories
        .get(tag)
        .copied()
        .or_else(|| builtin_category(tag))
        .or_else(|| context.trees.contains(tag).then_some(NodeCategory::SubTree))
        .unwrap_or(match children {
            0 => NodeCategory::Action,
            1 => NodeCategory::Decorator,
            _ => NodeCategory::Control,
        });
    let kind = match category {
        NodeCategory::Action => NodeKind::Action(leaf_call(tag, attrs)?),
        NodeCategory::Condition => NodeKind::NamedCondition(leaf_call(tag, attrs)?),
        NodeCategory::Decorator => NodeKind::CustomDecorator(leaf_call(tag, attrs)?),
        NodeCategory::Control => NodeKind::CustomControl(leaf_call(tag, attrs)?),
        NodeCategory::SubTree => NodeKind::SubTree { tree: tag.to_owned(), ports: ports_of(attrs)? },
    };
    finish(tag, kind, BTreeMap::new(), warnings, children)
}

/// Checks the number of children against the kind's class.
fn finish(
    tag: &str,
    kind: NodeKind,
    metadata: BTreeMap<String, String>,
    warnings: Vec<(Option<Span>, String)>,
    children: usize,
) -> Result<Built, Problem> {
    match kind.class() {
        NodeClass::Leaf if children > 0 => {
            let what = match &kind {
                NodeKind::SubTree { .. } => "a subtree reference",
                NodeKind::NamedCondition(_) | NodeKind::Condition { .. } | NodeKind::Cbf(_) => "a condition",
                _ => "an action",
            };
            Err(Problem::at_element(format!("no child elements inside `<{tag}>`, which is {what} (it has {children})")))
        }
        NodeClass::Decorator if children != 1 => {
            Err(Problem::at_element(format!("exactly one child element inside decorator `<{tag}>` (it has {children})")))
        }
        _ => Ok(Built { kind, metadata, warnings }),
    }
}
