//! Markdown rendering of a [`LearnReport`].

use std::fmt::Write as _;

use super::discretization::THESIS_TABLE_5_2;
use super::{DomainReport, LearnReport, ModelSummary, RecoveryReport};
use crate::learn::EffectParams;
use crate::learn::effects::MIN_R2_SAMPLES;
use crate::library::LibraryFile;

/// A plot written next to the report: domain, kind (`label_timeline`, `similarity_matrix`,
/// `r2_bars`, `precondition_accuracy`) and file name.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PlotFile {
    /// The domain.
    pub domain: String,
    /// What it shows.
    pub kind: String,
    /// File name relative to the report.
    pub file: String,
}

fn opt(value: Option<f64>) -> String {
    value.map_or_else(|| "—".to_owned(), |v| format!("{v:.3}"))
}

fn plot(plots: &[PlotFile], domain: &str, kind: &str, caption: &str, out: &mut String) {
    if let Some(p) = plots.iter().find(|p| p.domain == domain && p.kind == kind) {
        let _ = writeln!(out, "\n![{caption}]({})\n\n*{caption}*\n", p.file);
    }
}

/// Renders the report; `plots` are linked where they belong.
pub fn render(report: &LearnReport, library: &LibraryFile, plots: &[PlotFile]) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "# Node library learning report\n");
    let _ = writeln!(
        out,
        "Learned by `{}` {} from {} demonstrations: {} library entries, {} action models.\n",
        library.provenance.tool,
        library.provenance.tool_version,
        library.provenance.sources.len(),
        library.entries.len(),
        library.actions.len()
    );
    // The effect parameters the library was learned with (the defaults if not recorded).
    let effects: EffectParams =
        library.provenance.parameters.get("effects").and_then(|value| serde_json::from_value(value.clone()).ok()).unwrap_or_default();
    for domain in &report.domains {
        render_domain(domain, plots, &effects, &mut out);
    }
    out
}

fn render_domain(domain: &DomainReport, plots: &[PlotFile], effects: &EffectParams, out: &mut String) {
    let _ = writeln!(out, "## Domain `{}` ({})\n", domain.name, domain.kind);
    let _ = writeln!(
        out,
        "{} demonstrations ({} held out for testing), {} model steps, {} actions of {} kinds.\n",
        domain.demonstrations, domain.test_demonstrations, domain.steps, domain.action_count, domain.actions
    );
    if let Some(d) = &domain.discretization {
        let _ = writeln!(out, "### Action discretisation (thesis Table 5.2)\n");
        let _ = writeln!(
            out,
            "{} labelled demonstrations, {} samples at 50 Hz, pooled. 𝒜 any match, ℰ exact match, 𝒫 partial match, ℒ Hamming loss (eq 5.2–5.5), SA segmentation accuracy (> 40 % overlap), FA frame accuracy (TSC's metrics; FA is the per-axis frame accuracy, numerically 𝒫).\n",
            d.demonstrations, d.samples
        );
        let _ = writeln!(out, "| Method | 𝒜 | ℰ | 𝒫 | ℒ | SA | FA |\n|---|---|---|---|---|---|---|");
        for row in &d.rows {
            let m = &row.metrics;
            let _ = writeln!(
                out,
                "| {} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} |",
                row.method, m.any_match, m.exact_match, m.partial_match, m.hamming_loss, m.segmentation_accuracy, m.frame_accuracy
            );
        }
        for (method, a, e, p, l) in THESIS_TABLE_5_2 {
            let _ = writeln!(out, "| {method} | {a:.3} | {e:.3} | {p:.3} | {l:.3} | — | — |");
        }
        let _ = writeln!(
            out,
            "\nThe thesis rows are on the real forging data; ours on the synthetic demonstrations. TSLSTM (an LSTM ensemble) is not reimplemented: its row is the thesis's.\n"
        );
        plot(
            plots,
            &domain.name,
            "label_timeline",
            "Hysteresis labelling of the first demonstration (Fig 5.5): θ̄ (blue), θ̂ (red), thresholds ±h/±l, labels (black: Alg 1, green: ground truth)",
            out,
        );
        let _ = writeln!(out, "#### Sensitivity to t̂, k, h, l (one at a time, others at their defaults; **default**)\n");
        let _ = writeln!(out, "| Parameter | Value | 𝒜 | ℰ | 𝒫 | ℒ | SA |\n|---|---|---|---|---|---|---|");
        for row in &d.sensitivity {
            let m = &row.metrics;
            let value = if row.parameter == "h" || row.parameter == "l" { format!("{:.5} m", row.value) } else { format!("{}", row.value) };
            let value = if row.is_default { format!("**{value}**") } else { value };
            let _ = writeln!(
                out,
                "| {} | {value} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} |",
                row.parameter, m.any_match, m.exact_match, m.partial_match, m.hamming_loss, m.segmentation_accuracy
            );
        }
        let _ = writeln!(out, "\n#### Per demonstration (hysteresis)\n\n| Demonstration | 𝒜 | ℰ | 𝒫 | ℒ | SA |\n|---|---|---|---|---|---|");
        for row in &d.per_demo {
            let m = &row.metrics;
            let _ = writeln!(
                out,
                "| {} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} |",
                row.method, m.any_match, m.exact_match, m.partial_match, m.hamming_loss, m.segmentation_accuracy
            );
        }
        out.push('\n');
    }
    if let Some(s) = &domain.similarity {
        let _ = writeln!(out, "### Action sequence alignment (Fig 5.13)\n");
        let _ = writeln!(
            out,
            "Scoring matrix H of `{}` ({} actions, rows) against `{}` ({} actions, columns); {} non-overlapping local alignments, best score {}.\n",
            s.a,
            s.lengths[0],
            s.b,
            s.lengths[1],
            s.alignments.len(),
            s.alignments.first().map_or(0, |a| a.0)
        );
        plot(
            plots,
            &domain.name,
            "similarity_matrix",
            "Similarity matrix H (brighter = higher score) with the best local alignments (red)",
            out,
        );
    }
    let _ = writeln!(
        out,
        "### Patterns and MSTs (§5.3.1)\n\n| Entry | Pattern | Tokens | Occurrences | Demonstrations | Pair support |\n|---|---|---|---|---|---|"
    );
    for p in &domain.patterns {
        let _ =
            writeln!(out, "| `{}` | {} | {} | {} | {} | {} |", p.name, p.title, p.items, p.occurrences, p.demonstrations, p.pair_support);
    }
    out.push('\n');
    render_models(domain, plots, effects, out);
    if let Some(recovery) = &domain.recovery {
        render_recovery(recovery, out);
    }
}

fn mean(values: impl Iterator<Item = f64>) -> Option<f64> {
    let values: Vec<f64> = values.collect();
    (!values.is_empty()).then(|| values.iter().sum::<f64>() / values.len() as f64)
}

fn render_models(domain: &DomainReport, plots: &[PlotFile], effects: &EffectParams, out: &mut String) {
    let _ = writeln!(out, "### PDDL models (§5.3.2)\n");
    let tree = mean(domain.action_models.iter().filter_map(|m| m.tree_accuracy));
    let logistic = mean(domain.action_models.iter().filter_map(|m| m.logistic_accuracy));
    let r2 = mean(domain.action_models.iter().filter_map(|m| m.r2_mean));
    let _ = writeln!(
        out,
        "Mean test balanced accuracy over actions (eq 5.13, against the observed choices): decision trees {}, weighted logistic regression {} (thesis, MSC data: 0.61 and 0.52). Mean effect R² (eq 5.16, over attributes and t = 1..t_max): {} (thesis: ≈ 0.7 for most actions). Idle pattern R²: {} (thesis: 0.94).\n",
        opt(tree),
        opt(logistic),
        opt(r2),
        opt(domain.idle.as_ref().and_then(|m| m.r2_mean))
    );
    let by_step = |m: &ModelSummary| m.r2_by_step.iter().map(|(t, r)| format!("t={t}: {r:.2}")).collect::<Vec<_>>().join(", ");
    if let Some(idle) = &domain.idle {
        let _ = writeln!(out, "Idle pattern R² per step (mean over its attributes): {}.\n", by_step(idle));
    }
    let mut frequent: Vec<&ModelSummary> = domain.action_models.iter().filter(|m| !m.r2_by_step.is_empty()).collect();
    frequent.sort_by_key(|m| std::cmp::Reverse(m.effect_samples));
    for m in frequent.iter().take(3) {
        let _ = writeln!(out, "`{}` ({} samples) R² per step: {}.\n", m.name, m.effect_samples, by_step(m));
    }
    let _ = writeln!(
        out,
        "A step's model is the mean change (no state dependence) where it has fewer than {} training samples per regression weight, or where {}-fold cross-validation on the training demonstrations finds that no ridge penalty lets the start state predict the change better than its mean; a step is scored only on at least {MIN_R2_SAMPLES} test samples whose observed change varies by at least the attribute's resolution. Later steps mix in the effects of the actions the player takes meanwhile, which the start state cannot predict.\n",
        effects.samples_per_weight, effects.cross_validation_folds
    );
    let disagreements: usize = domain.action_models.iter().chain(&domain.pattern_models).map(|m| m.fol_disagreements).sum();
    let _ = writeln!(
        out,
        "FOL preconditions evaluated by the engine on the test states disagree with their decision trees on {disagreements} states.\n"
    );
    plot(
        plots,
        &domain.name,
        "precondition_accuracy",
        "Balanced accuracy of decision trees vs logistic regression per action (Fig 5.17)",
        out,
    );
    plot(
        plots,
        &domain.name,
        "r2_bars",
        "Mean (blue) and median (orange) R² of the effect regressions per action over t = 1..t_max (Fig 5.19)",
        out,
    );
    let _ = writeln!(out, "| Action | Pos / neg | Tree Ā | LogReg Ā | R² mean | R² median | Precondition |\n|---|---|---|---|---|---|---|");
    let row = |m: &ModelSummary, out: &mut String| {
        let _ = writeln!(
            out,
            "| `{}` | {} / {} | {} | {} | {} | {} | `{}` |",
            m.name,
            m.samples[0],
            m.samples[1],
            opt(m.tree_accuracy),
            opt(m.logistic_accuracy),
            opt(m.r2_mean),
            opt(m.r2_median),
            m.precondition
        );
    };
    for m in domain.action_models.iter().chain(&domain.pattern_models).chain(domain.idle.iter()) {
        row(m, out);
    }
    out.push('\n');
}

fn render_recovery(recovery: &RecoveryReport, out: &mut String) {
    let s = &recovery.summary;
    let _ = writeln!(out, "### Recovery of the true models (synthetic macro domain)\n");
    let _ = writeln!(
        out,
        "Scored actions (≥ {} training occurrences): {}. Mean balanced accuracy of the learned preconditions against the *true* feasibility on the test states: {:.3}. True lower bounds recovered: {} of {} ({} actions completely); of the {} bounds the training data can teach at all (states that violate only that bound exist), {} recovered. Mean absolute error of the learned immediate cost: {:.1} minerals, {:.1} gas. Delayed effects detected for {} actions, {} within ±1 step of the true build time. Idle (lingering income) R²: {}.\n",
        super::recovery::MIN_OCCURRENCES,
        s.actions_scored,
        s.mean_feasibility_accuracy,
        s.bounds_recovered,
        s.bounds,
        s.actions_fully_recovered,
        s.bounds_learnable,
        s.learnable_bounds_recovered,
        s.cost_mae[0],
        s.cost_mae[1],
        s.delays_detected,
        s.delays_within_one_step,
        opt(recovery.idle_r2)
    );
    let _ = writeln!(
        out,
        "| Action | Occ. | Feasibility Ā | Bounds recovered | Cost (true → learned) | Delay (true → learned) |\n|---|---|---|---|---|---|"
    );
    let mut actions: Vec<_> = recovery.actions.iter().collect();
    actions.sort_by(|a, b| b.occurrences.cmp(&a.occurrences).then(a.name.cmp(&b.name)));
    for a in actions {
        let bounds: Vec<String> = a
            .bounds
            .iter()
            .map(|b| {
                format!(
                    "{}{} ≥ {}{}",
                    if b.recovered { "✓ " } else { "✗ " },
                    b.feature,
                    b.true_value,
                    b.learned_value.map_or_else(|| " (none)".to_owned(), |v| format!(" (learned {v})"))
                )
            })
            .collect();
        let cost = |(t, l): (f64, Option<f64>)| format!("{t:.0} → {}", l.map_or_else(|| "—".to_owned(), |v| format!("{v:.0}")));
        let _ = writeln!(
            out,
            "| `{}` | {} | {} | {} | {} / {} | {} → {} |",
            a.name,
            a.occurrences,
            opt(a.feasibility_accuracy),
            bounds.join("; "),
            cost(a.cost[0]),
            cost(a.cost[1]),
            a.delay.0,
            a.delay.1.map_or_else(|| "—".to_owned(), |d| d.to_string())
        );
    }
    if let Some(c) = &recovery.caveat {
        let _ = writeln!(out, "\n#### The Cybernetics Core caveat (Fig 5.16)\n");
        let _ = writeln!(out, "True precondition of `{}`: `{}`.\n", c.action, c.true_precondition);
        let _ = writeln!(
            out,
            "- **Given games**: `{}` — the training data hold {} states with minerals ≥ 150 and gas ≥ 150 but no cybernetics core, so nothing tells the tree the core matters. Balanced accuracy against true feasibility: {:.3} (TPR {:.3}, TNR {:.3}).",
            c.default_precondition, c.default_negatives, c.default_feasibility_accuracy, c.default_rates[0], c.default_rates[1]
        );
        let _ = writeln!(
            out,
            "- **Plus {} late-core games** (seed {}; players who bank resources before building the core): `{}` — {} such negative states. Balanced accuracy against true feasibility: {:.3} (TPR {:.3}, TNR {:.3}).",
            c.extra_games,
            c.extra_seed,
            c.fixed_precondition,
            c.fixed_negatives,
            c.fixed_feasibility_accuracy,
            c.fixed_rates[0],
            c.fixed_rates[1]
        );
        let _ = writeln!(out, "\nBoth evaluated on the same {} test states (held-out games of both kinds).\n", c.evaluation_states);
    }
}
