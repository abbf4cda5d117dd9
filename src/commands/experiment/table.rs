//! `paper-table.md`: per task, the scores (mean ± sd over seeds, beside the paper's) and the
//! steps to 90 % of each run's score.

use super::cells::CellRecord;
use super::paper::paper_score;
use super::rows::{Row, Variant};
use serde_json::Value;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use trgail_actor::Task;

/// Rows, columns and tasks of the table: those of the grid, plus any other found
/// among the records, in table order.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// Task names.
    pub tasks: Vec<String>,
    /// Rows: algorithms and their variants.
    pub rows: Vec<Row>,
    /// Trajectory counts (columns).
    pub trajectories: Vec<usize>,
}

impl Layout {
    /// The grid's tasks, rows and trajectories united with the records'.
    pub fn new(tasks: &[Task], rows: &[Row], trajectories: &[usize], records: &[CellRecord]) -> Layout {
        let mut task_names: Vec<String> = tasks.iter().map(|t| t.name().to_string()).collect();
        task_names.extend(records.iter().map(|r| r.task.clone()));
        let task_rank = |t: &String| (Task::ALL.iter().position(|k| k.name() == t).unwrap_or(usize::MAX), t.clone());
        task_names.sort_by_key(task_rank);
        task_names.dedup();
        let mut rows: Vec<Row> = rows.iter().copied().chain(records.iter().map(CellRecord::row)).collect();
        rows.sort_by_key(Row::rank);
        rows.dedup();
        let mut trajectories: Vec<usize> = trajectories
            .iter()
            .copied()
            .chain(records.iter().filter(|r| r.algo.uses_demos()).map(|r| r.trajectories))
            .collect();
        trajectories.sort_unstable();
        trajectories.dedup();
        Layout { tasks: task_names, rows, trajectories }
    }
}

/// The settings line at the top of the table.
#[derive(Debug, Clone, PartialEq)]
pub struct TableHeader {
    /// Env steps per run of each task of the grid.
    pub steps: BTreeMap<String, u64>,
    /// Env steps per run of any other task (found among the records).
    pub default_steps: u64,
    /// Seeds of the grid (the table states these and any other seed among the records).
    pub seeds: Vec<u64>,
    /// Evaluation episodes per policy.
    pub eval_episodes: usize,
    /// When the table was written (text).
    pub generated: String,
    /// The machine (text).
    pub machine: String,
}

impl TableHeader {
    /// The budget of `task`'s runs.
    pub fn steps_for(&self, task: &str) -> u64 {
        self.steps.get(task).copied().unwrap_or(self.default_steps)
    }
}

/// Mean and sample standard deviation (`None` for one value); `None` when empty.
pub fn mean_sd(xs: &[f64]) -> Option<(f64, Option<f64>)> {
    if xs.is_empty() {
        return None;
    }
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let sd = (xs.len() > 1).then(|| (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt());
    Some((mean, sd))
}

/// The records of one table cell: `row` on `task`; for an algorithm without
/// demonstrations every trajectory count shares its records.
pub(super) fn cell<'a>(records: &'a [CellRecord], task: &str, row: Row, trajectories: usize) -> Vec<&'a CellRecord> {
    records
        .iter()
        .filter(|r| r.task == task && r.row() == row && (!row.algo.uses_demos() || r.trajectories == trajectories))
        .collect()
}

/// The paper's number for `row`: its algorithm's, except for a variant the paper did not
/// run (the adaptive schedule, its proposed future work).
fn paper_for(task: &str, row: Row, trajectories: usize) -> Option<f64> {
    match row.variant {
        Some(Variant::Adaptive) => None,
        Some(Variant::PaperWeighting) | None => paper_score(task, Some(row.algo), trajectories),
    }
}

pub(super) fn seeds_text(n: usize) -> String {
    if n == 1 {
        "1 seed".into()
    } else {
        format!("{n} seeds")
    }
}

pub(super) fn paper_text(v: Option<f64>) -> String {
    v.map_or("—".into(), |v| format!("{v:.1}"))
}

/// "ours mean ± sd (n seeds: each seed's score) / paper X" ("—" where either is missing).
pub(super) fn score_cell(records: &[&CellRecord], paper: Option<f64>) -> String {
    let scores: Vec<f64> = records.iter().map(|r| r.score).collect();
    let ours = match mean_sd(&scores) {
        None => "—".to_string(),
        Some((m, Some(sd))) => {
            let each: Vec<String> = scores.iter().map(|x| format!("{x:.1}")).collect();
            format!("{m:.1} ± {sd:.1} ({}: {})", seeds_text(scores.len()), each.join(", "))
        }
        Some((m, None)) => format!("{m:.1} ({})", seeds_text(1)),
    };
    format!("{ours} / paper {}", paper_text(paper))
}

pub(super) fn steps_text(s: f64) -> String {
    if s >= 1e6 {
        format!("{:.2}M", s / 1e6)
    } else if s >= 1e3 {
        format!("{:.0}k", s / 1e3)
    } else {
        format!("{s:.0}")
    }
}

/// Mean steps and seconds to 90 % over the seeds that got there, and how many of the
/// seeds with a positive score did (90 % of 0 is no target).
pub(super) fn speed_cell(records: &[&CellRecord]) -> String {
    if records.is_empty() {
        return "—".into();
    }
    let scored: Vec<&&CellRecord> = records.iter().filter(|r| r.score > 0.0).collect();
    if scored.is_empty() {
        return "score 0".into();
    }
    let reached: Vec<(f64, f64)> =
        scored.iter().filter_map(|r| Some((r.steps_to_90? as f64, r.wall_s_to_90?))).collect();
    let of = format!("({}/{} reached)", reached.len(), scored.len());
    if reached.is_empty() {
        return format!("never {of}");
    }
    let n = reached.len() as f64;
    let steps = reached.iter().map(|p| p.0).sum::<f64>() / n;
    let wall = reached.iter().map(|p| p.1).sum::<f64>() / n;
    format!("{} steps / {wall:.0} s {of}", steps_text(steps))
}

pub(super) fn table_head(out: &mut String, first: &str, trajectories: &[usize]) {
    let _ = write!(out, "| {first} |");
    for k in trajectories {
        let _ = write!(out, " {k} traj |");
    }
    out.push_str("\n|---|");
    out.push_str(&"---|".repeat(trajectories.len()));
    out.push('\n');
}

pub(super) fn row(out: &mut String, name: &str, cells: impl IntoIterator<Item = String>) {
    let _ = write!(out, "| {name} |");
    for c in cells {
        let _ = write!(out, " {c} |");
    }
    out.push('\n');
}

pub(super) fn row_name(r: Row) -> String {
    if r.algo.uses_demos() {
        r.label()
    } else {
        format!("{} ¹", r.label())
    }
}

/// The Markdown table of `records`: per task, scores (ours mean ± sd over seeds / the
/// paper's) with the paper's expert and our demonstrations' mean score, then the mean
/// env steps and wall seconds to 90 % of each run's score. `demo_scores` maps (task,
/// trajectories) to the demonstrations' mean episode score.
pub fn render_markdown(
    records: &[CellRecord],
    layout: &Layout,
    header: &TableHeader,
    demo_scores: &BTreeMap<(String, usize), f64>,
) -> String {
    let mut out = String::from("# TRGAIL and baselines: results against the paper\n\n");
    // The grid's seeds and those of cells from earlier grids found beside them.
    let mut seeds: Vec<u64> = header.seeds.iter().copied().chain(records.iter().map(|r| r.seed)).collect();
    seeds.sort_unstable();
    seeds.dedup();
    let seeds: Vec<String> = seeds.iter().map(u64::to_string).collect();
    let budgets: Vec<(&String, u64)> = layout.tasks.iter().map(|t| (t, header.steps_for(t))).collect();
    let one_budget = budgets.windows(2).all(|w| w[0].1 == w[1].1);
    let budget = match budgets.first() {
        Some((_, n)) if one_budget => format!("Budget {n} env steps per run"),
        _ => {
            let each: Vec<String> = budgets.iter().map(|(t, n)| format!("{t} {n}")).collect();
            format!("Budget per task (env steps per run): {}", each.join(", "))
        }
    };
    let _ = writeln!(
        out,
        "{budget} · seeds {} · {} evaluation episodes per policy · generated {} on {}.\n",
        seeds.join(", "),
        header.eval_episodes,
        header.generated,
        header.machine
    );
    let other = records
        .iter()
        .filter(|r| {
            (r.algo.uses_step_budget() && r.config.get("steps").and_then(Value::as_u64) != Some(header.steps_for(&r.task)))
                || r.config.get("eval_episodes").and_then(Value::as_u64) != Some(header.eval_episodes as u64)
        })
        .count();
    if other > 0 {
        let _ = writeln!(
            out,
            "**Note:** {other} of the {} runs used another budget or number of evaluation episodes \
             (see paper-table.json).\n",
            records.len()
        );
    }
    out.push_str(
        "Score: the best policy's mean episode score (0–100) over the evaluation episodes, \
         mean ± sample standard deviation over seeds (no sd for one seed) and each seed's score, \
         then the paper's value. \
         \"—\": no result.\n",
    );
    if layout.rows.iter().any(|r| !r.algo.uses_demos()) {
        out.push_str(
            "\n¹ uses no demonstrations: one run per task and seed, repeated in every column; \
             the paper has no such row.\n",
        );
    }
    for task in &layout.tasks {
        let ks = &layout.trajectories;
        let title = task.get(..1).map_or(String::new(), str::to_uppercase) + task.get(1..).unwrap_or("");
        let _ = writeln!(out, "\n## {title}\n");
        if !one_budget {
            let _ = writeln!(out, "Budget {} env steps per run.\n", header.steps_for(task));
        }
        out.push_str("### Score\n\n");
        table_head(&mut out, "algorithm", ks);
        row(&mut out, "Expert (paper)", ks.iter().map(|&k| paper_text(paper_score(task, None, k))));
        if ks.iter().any(|&k| demo_scores.contains_key(&(task.clone(), k))) {
            let demos =
                ks.iter().map(|&k| demo_scores.get(&(task.clone(), k)).map_or("—".into(), |v| format!("{v:.1}")));
            row(&mut out, "Expert (our demos)", demos);
        }
        for &r in &layout.rows {
            let cells = ks.iter().map(|&k| score_cell(&cell(records, task, r, k), paper_for(task, r, k)));
            row(&mut out, &row_name(r), cells);
        }
        out.push_str(
            "\n### Env steps / wall seconds until the training curve first reached 90 % of the run's score\n\n\
             Mean over the seeds that reached it (training-episode score, trailing mean of 3 updates); \
             seeds with score 0 are left out.\n\n",
        );
        table_head(&mut out, "algorithm", ks);
        for &r in &layout.rows {
            row(&mut out, &row_name(r), ks.iter().map(|&k| speed_cell(&cell(records, task, r, k))));
        }
    }
    out
}
