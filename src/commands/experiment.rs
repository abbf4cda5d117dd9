//! `trgail experiment paper`: the paper's experiment grid (task × demonstration
//! trajectories × algorithm × seed), run one embedded training at a time, and its
//! results table beside the paper's numbers.
//!
//! Layout of `--out`:
//!
//! | path | what |
//! |---|---|
//! | `runs/<name>/` | each run's directory, as `trgail train` writes it |
//! | `cells/<name>.json` | one [`CellRecord`] per finished run; a valid one is reused ("cached") |
//! | `paper-table.json` | every cell record found in `cells/`, sorted |
//! | `paper-table.md` | per task: scores (ours mean ± sd over seeds / paper) and steps to 90 % |
//!
//! `<name>` is `<task>-<algo>-<K>traj-seed<S>` (`+` written as `-`), and
//! `<task>-ppo-seed<S>` for ppo, which uses no demonstrations and so runs once per task
//! and seed; the table repeats its result in every trajectory column.

use crate::cli::PaperArgs;
use crate::config::{Algo, TrainConfig};
use anyhow::{bail, Context};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::collections::{BTreeMap, VecDeque};
use std::fmt::Write as _;
use std::io::{IsTerminal, Write as _};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Instant, SystemTime, UNIX_EPOCH};
use trgail_actor::Task;

/// Table order of the algorithms.
const ALGO_ORDER: [Algo; 5] = [Algo::Trgail, Algo::Gail, Algo::Ppo, Algo::Bc, Algo::BcPpo];

/// The trajectory counts of the paper's table, in column order.
const PAPER_TRAJECTORIES: [usize; 4] = [1, 5, 10, 15];

/// The paper's table: episode score (mean of 100 episodes of the best policy; the Expert
/// row, `None`, is the demonstrators' own score) at 1 / 5 / 10 / 15 trajectories.
/// Copied from /work/shared/TASKS.md §10 ("Paper figures for reference"). The paper has
/// no PPO row there.
const PAPER: [(Task, Option<Algo>, [f64; 4]); 15] = [
    (Task::Pusher, None, [72.0, 70.0, 69.7, 69.0]),
    (Task::Pusher, Some(Algo::Bc), [0.0, 1.4, 8.4, 34.0]),
    (Task::Pusher, Some(Algo::Gail), [61.0, 58.4, 55.3, 61.1]),
    (Task::Pusher, Some(Algo::BcPpo), [49.2, 74.6, 55.2, 69.3]),
    (Task::Pusher, Some(Algo::Trgail), [65.7, 72.2, 71.8, 72.4]),
    (Task::Striker, None, [43.0, 41.2, 46.2, 38.7]),
    (Task::Striker, Some(Algo::Bc), [0.0, 2.5, 7.6, 2.3]),
    (Task::Striker, Some(Algo::Gail), [15.0, 22.3, 40.1, 30.9]),
    (Task::Striker, Some(Algo::BcPpo), [31.2, 56.5, 56.1, 56.7]),
    (Task::Striker, Some(Algo::Trgail), [20.3, 72.6, 72.4, 67.8]),
    (Task::Thrower, None, [87.0, 87.0, 87.0, 87.0]),
    (Task::Thrower, Some(Algo::Bc), [0.1, 26.0, 45.2, 63.5]),
    (Task::Thrower, Some(Algo::Gail), [2.5, 57.2, 82.6, 86.1]),
    (Task::Thrower, Some(Algo::BcPpo), [67.4, 84.5, 84.9, 85.3]),
    (Task::Thrower, Some(Algo::Trgail), [76.0, 86.6, 86.0, 86.9]),
];

/// The paper's score of `algo` (`None`: the expert) on `task` with `trajectories`
/// demonstrations, where the paper reports one.
pub fn paper_score(task: &str, algo: Option<Algo>, trajectories: usize) -> Option<f64> {
    let col = PAPER_TRAJECTORIES.iter().position(|&k| k == trajectories)?;
    PAPER.iter().find(|(t, a, _)| t.name() == task && *a == algo).map(|(_, _, v)| v[col])
}

/// One training run of the grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RunSpec {
    /// Task.
    pub task: Task,
    /// Algorithm.
    pub algo: Algo,
    /// Demonstration trajectories (0 for an algorithm that uses none).
    pub trajectories: usize,
    /// Seed.
    pub seed: u64,
}

impl RunSpec {
    /// The run's file name stem: `<task>-<algo>-<K>traj-seed<S>`, or `<task>-<algo>-seed<S>`
    /// without demonstrations; `+` becomes `-`.
    pub fn name(&self) -> String {
        let algo = self.algo.name().replace('+', "-");
        if self.algo.uses_demos() {
            format!("{}-{algo}-{}traj-seed{}", self.task.name(), self.trajectories, self.seed)
        } else {
            format!("{}-{algo}-seed{}", self.task.name(), self.seed)
        }
    }

    /// Human-readable form for progress lines.
    pub fn label(&self) -> String {
        if self.algo.uses_demos() {
            format!("{} {} {} traj seed {}", self.task.name(), self.algo, self.trajectories, self.seed)
        } else {
            format!("{} {} (no demos) seed {}", self.task.name(), self.algo, self.seed)
        }
    }

    /// `base` with this run's task, algorithm, trajectories and seed.
    pub fn config(&self, base: &TrainConfig) -> TrainConfig {
        TrainConfig {
            task: self.task.name().to_string(),
            algo: self.algo,
            trajectories: self.trajectories,
            seed: self.seed,
            ..base.clone()
        }
    }

    /// Whether `record` holds this run's result.
    fn matches(&self, record: &CellRecord) -> bool {
        record.task == self.task.name()
            && record.algo == self.algo
            && record.trajectories == self.trajectories
            && record.seed == self.seed
    }
}

/// Every run of the grid, in order: seeds outermost (so that a partial grid already
/// fills the whole table with one seed), then tasks, trajectories, algorithms.
/// Duplicates are dropped, and an algorithm without demonstrations (ppo) appears once
/// per task and seed, with `trajectories` 0.
pub fn grid(tasks: &[Task], trajectories: &[usize], algos: &[Algo], seeds: &[u64]) -> Vec<RunSpec> {
    let mut out = Vec::new();
    for &seed in seeds {
        for &task in tasks {
            for &k in trajectories {
                for &algo in algos {
                    let trajectories = if algo.uses_demos() { k } else { 0 };
                    let spec = RunSpec { task, algo, trajectories, seed };
                    if !out.contains(&spec) {
                        out.push(spec);
                    }
                }
            }
        }
    }
    out
}

/// The result of one finished run: `<out>/cells/<name>.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CellRecord {
    /// Task name.
    pub task: String,
    /// Algorithm.
    pub algo: Algo,
    /// Demonstration trajectories (0: the algorithm uses none).
    pub trajectories: usize,
    /// Seed.
    pub seed: u64,
    /// Mean episode score of the best policy over the evaluation episodes
    /// (summary.json's `best_eval.mean_score`).
    pub score: f64,
    /// The same for the final policy (`final_eval.mean_score`).
    pub final_score: f64,
    /// Env steps consumed.
    pub env_steps: u64,
    /// Wall-clock seconds of the training.
    pub wall_s: f64,
    /// Env steps at which the training curve (moving average over 3 rows) first
    /// reached 90 % of `score`; `None` if it never did or `score` is 0.
    pub steps_to_90: Option<u64>,
    /// Wall-clock seconds of that point.
    pub wall_s_to_90: Option<f64>,
    /// The run's directory.
    pub run_dir: PathBuf,
    /// The run's `TrainConfig`.
    pub config: Value,
}

impl CellRecord {
    /// The record of a finished run from its summary.json content and metrics.csv text
    /// (`Err` if unreadable: the 90 % point is then unknown, with a warning).
    pub fn from_run(
        spec: &RunSpec,
        cfg: &TrainConfig,
        run_dir: &Path,
        summary: &Value,
        metrics_csv: anyhow::Result<String>,
    ) -> anyhow::Result<CellRecord> {
        let score = summary_f64(summary, &["best_eval", "mean_score"])?;
        let crossing = metrics_csv.and_then(|text| crossing_90(&text, score)).unwrap_or_else(|e| {
            tracing::warn!("{}: cannot find the 90 % point in metrics.csv: {e:#}", spec.name());
            None
        });
        Ok(CellRecord {
            task: spec.task.name().to_string(),
            algo: spec.algo,
            trajectories: spec.trajectories,
            seed: spec.seed,
            score,
            final_score: summary_f64(summary, &["final_eval", "mean_score"])?,
            env_steps: summary
                .get("env_steps")
                .and_then(Value::as_u64)
                .context("summary.json has no whole number env_steps")?,
            wall_s: summary_f64(summary, &["wall_s"])?,
            steps_to_90: crossing.map(|c| c.0),
            wall_s_to_90: crossing.map(|c| c.1),
            run_dir: run_dir.to_path_buf(),
            config: serde_json::to_value(cfg)?,
        })
    }

    /// Sort key: table order of task and algorithm, then trajectories and seed.
    fn sort_key(&self) -> (usize, String, usize, usize, u64) {
        let task = Task::ALL.iter().position(|t| t.name() == self.task).unwrap_or(usize::MAX);
        (task, self.task.clone(), algo_rank(self.algo), self.trajectories, self.seed)
    }
}

fn algo_rank(algo: Algo) -> usize {
    ALGO_ORDER.iter().position(|&a| a == algo).unwrap_or(usize::MAX)
}

/// A finite number at `path` in summary.json's content.
fn summary_f64(summary: &Value, path: &[&str]) -> anyhow::Result<f64> {
    let v = path.iter().try_fold(summary, |v, key| v.get(key));
    match v.and_then(Value::as_f64) {
        Some(x) if x.is_finite() => Ok(x),
        _ => bail!("summary.json has no finite number {}", path.join(".")),
    }
}

/// Where a run's training curve first reaches 90 % of `score`: see [`first_crossing`].
/// `None` when `score` is not positive.
pub fn crossing_90(metrics_csv: &str, score: f64) -> anyhow::Result<Option<(u64, f64)>> {
    if !(score.is_finite() && score > 0.0) {
        return Ok(None);
    }
    first_crossing(metrics_csv, 0.9 * score)
}

/// Rows of the moving average of the training curve.
const CURVE_WINDOW: usize = 3;

/// The `(env_steps, wall_s)` of the first metrics.csv row at which the trailing mean of
/// `mean_score` over the last [`CURVE_WINDOW`] rows that have a score (fewer at the
/// start) is at least `threshold`. Rows whose `mean_score` is `NaN` or empty (no episode
/// finished since the previous update) are skipped. Errors name a missing column or a
/// malformed line.
pub fn first_crossing(metrics_csv: &str, threshold: f64) -> anyhow::Result<Option<(u64, f64)>> {
    let mut lines = metrics_csv.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = lines.next().context("metrics.csv is empty")?;
    let columns: Vec<&str> = header.split(',').map(str::trim).collect();
    let column = |name: &str| {
        columns.iter().position(|c| *c == name).with_context(|| format!("metrics.csv has no {name} column"))
    };
    let (i_steps, i_wall, i_score) = (column("env_steps")?, column("wall_s")?, column("mean_score")?);
    let mut window = VecDeque::with_capacity(CURVE_WINDOW);
    for (n, line) in lines {
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let field = |i: usize| {
            fields.get(i).copied().with_context(|| format!("metrics.csv line {}: {} fields", n + 1, fields.len()))
        };
        let score = field(i_score)?;
        let score = match score.parse::<f64>() {
            Ok(v) if v.is_finite() => v,
            Ok(_) => continue,
            Err(_) if score.is_empty() => continue,
            Err(_) => bail!("metrics.csv line {}: mean_score {score:?} is not a number", n + 1),
        };
        if window.len() == CURVE_WINDOW {
            window.pop_front();
        }
        window.push_back(score);
        let mean = window.iter().sum::<f64>() / window.len() as f64;
        if mean >= threshold {
            let steps = field(i_steps)?;
            let steps = steps
                .parse::<u64>()
                .with_context(|| format!("metrics.csv line {}: env_steps {steps:?} is not a whole number", n + 1))?;
            let wall = field(i_wall)?;
            let wall = wall
                .parse::<f64>()
                .with_context(|| format!("metrics.csv line {}: wall_s {wall:?} is not a number", n + 1))?;
            return Ok(Some((steps, wall)));
        }
    }
    Ok(None)
}

/// What `cells/<name>.json` holds for a run of the grid.
#[derive(Debug, Clone, PartialEq)]
pub enum CellStatus {
    /// No cell file: the run is to do.
    Missing,
    /// A finished run with the same settings: skipped.
    Cached(Box<CellRecord>),
    /// Unreadable, or not this run's result: run again (with a warning).
    Corrupt(String),
    /// A finished run with other settings (the reason names them): not reused, not
    /// overwritten without the user's say.
    Stale(String),
}

/// Judges the text of a run's cell file (`None`: no file) against the run and the
/// config it would run with. Whether traffic was recorded does not matter.
pub fn cell_status(text: Option<&str>, spec: &RunSpec, cfg: &TrainConfig) -> CellStatus {
    let Some(text) = text else { return CellStatus::Missing };
    let record: CellRecord = match serde_json::from_str(text) {
        Ok(r) => r,
        Err(e) => return CellStatus::Corrupt(format!("not a cell record: {e}")),
    };
    if !spec.matches(&record) {
        return CellStatus::Corrupt(format!(
            "holds {} {} {} traj seed {} instead",
            record.task, record.algo, record.trajectories, record.seed
        ));
    }
    if !record.score.is_finite() || !record.final_score.is_finite() {
        return CellStatus::Corrupt("its score is not a finite number".into());
    }
    let old: TrainConfig = match serde_json::from_value(record.config.clone()) {
        Ok(c) => c,
        Err(e) => return CellStatus::Stale(format!("made by a version whose config this one cannot read ({e})")),
    };
    let differing = config_differences(&TrainConfig { record: cfg.record, ..old }, cfg);
    if differing.is_empty() {
        CellStatus::Cached(Box::new(record))
    } else {
        CellStatus::Stale(format!("made with other settings: {}", differing.join(", ")))
    }
}

/// The top-level config keys whose values differ (numbers compared to a relative 1e-9).
fn config_differences(a: &TrainConfig, b: &TrainConfig) -> Vec<String> {
    let (Ok(Value::Object(a)), Ok(Value::Object(b))) = (serde_json::to_value(a), serde_json::to_value(b)) else {
        return vec!["(config not serializable)".into()];
    };
    let mut keys: Vec<&String> = a.keys().chain(b.keys()).collect();
    keys.sort();
    keys.dedup();
    keys.into_iter()
        .filter(|k| !json_close(a.get(*k).unwrap_or(&Value::Null), b.get(*k).unwrap_or(&Value::Null)))
        .cloned()
        .collect()
}

/// JSON equality with numbers equal to a relative 1e-9.
fn json_close(a: &Value, b: &Value) -> bool {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => match (x.as_f64(), y.as_f64()) {
            (Some(x), Some(y)) => (x - y).abs() <= 1e-9 * x.abs().max(y.abs()),
            _ => x == y,
        },
        (Value::Array(x), Value::Array(y)) => x.len() == y.len() && x.iter().zip(y).all(|(x, y)| json_close(x, y)),
        (Value::Object(x), Value::Object(y)) => {
            x.len() == y.len() && x.iter().all(|(k, v)| y.get(k).is_some_and(|w| json_close(v, w)))
        }
        _ => a == b,
    }
}

/// Rows, columns and tasks of the table: those of the grid, plus any other found
/// among the records, in table order.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// Task names.
    pub tasks: Vec<String>,
    /// Algorithms (rows).
    pub algos: Vec<Algo>,
    /// Trajectory counts (columns).
    pub trajectories: Vec<usize>,
}

impl Layout {
    /// The grid's tasks, algorithms and trajectories united with the records'.
    pub fn new(tasks: &[Task], algos: &[Algo], trajectories: &[usize], records: &[CellRecord]) -> Layout {
        let mut task_names: Vec<String> = tasks.iter().map(|t| t.name().to_string()).collect();
        task_names.extend(records.iter().map(|r| r.task.clone()));
        let task_rank = |t: &String| (Task::ALL.iter().position(|k| k.name() == t).unwrap_or(usize::MAX), t.clone());
        task_names.sort_by_key(task_rank);
        task_names.dedup();
        let mut algos: Vec<Algo> = algos.iter().copied().chain(records.iter().map(|r| r.algo)).collect();
        algos.sort_by_key(|&a| algo_rank(a));
        algos.dedup();
        let mut trajectories: Vec<usize> = trajectories
            .iter()
            .copied()
            .chain(records.iter().filter(|r| r.algo.uses_demos()).map(|r| r.trajectories))
            .collect();
        trajectories.sort_unstable();
        trajectories.dedup();
        Layout { tasks: task_names, algos, trajectories }
    }
}

/// The settings line at the top of the table.
#[derive(Debug, Clone, PartialEq)]
pub struct TableHeader {
    /// Env steps per run.
    pub steps: u64,
    /// Seeds of the grid.
    pub seeds: Vec<u64>,
    /// Evaluation episodes per policy.
    pub eval_episodes: usize,
    /// When the table was written (text).
    pub generated: String,
    /// The machine (text).
    pub machine: String,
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

/// The records of one table cell: `algo` on `task`; for an algorithm without
/// demonstrations every trajectory count shares its records.
fn cell<'a>(records: &'a [CellRecord], task: &str, algo: Algo, trajectories: usize) -> Vec<&'a CellRecord> {
    records
        .iter()
        .filter(|r| r.task == task && r.algo == algo && (!algo.uses_demos() || r.trajectories == trajectories))
        .collect()
}

fn seeds_text(n: usize) -> String {
    if n == 1 {
        "1 seed".into()
    } else {
        format!("{n} seeds")
    }
}

fn paper_text(v: Option<f64>) -> String {
    v.map_or("—".into(), |v| format!("{v:.1}"))
}

/// "ours mean ± sd (n seeds) / paper X" ("—" where either is missing).
fn score_cell(records: &[&CellRecord], paper: Option<f64>) -> String {
    let scores: Vec<f64> = records.iter().map(|r| r.score).collect();
    let ours = match mean_sd(&scores) {
        None => "—".to_string(),
        Some((m, Some(sd))) => format!("{m:.1} ± {sd:.1} ({})", seeds_text(scores.len())),
        Some((m, None)) => format!("{m:.1} ({})", seeds_text(1)),
    };
    format!("{ours} / paper {}", paper_text(paper))
}

fn steps_text(s: f64) -> String {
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
fn speed_cell(records: &[&CellRecord]) -> String {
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

fn table_head(out: &mut String, first: &str, trajectories: &[usize]) {
    let _ = write!(out, "| {first} |");
    for k in trajectories {
        let _ = write!(out, " {k} traj |");
    }
    out.push_str("\n|---|");
    out.push_str(&"---|".repeat(trajectories.len()));
    out.push('\n');
}

fn row(out: &mut String, name: &str, cells: impl IntoIterator<Item = String>) {
    let _ = write!(out, "| {name} |");
    for c in cells {
        let _ = write!(out, " {c} |");
    }
    out.push('\n');
}

fn row_name(algo: Algo) -> String {
    if algo.uses_demos() {
        algo.name().to_string()
    } else {
        format!("{} ¹", algo.name())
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
    let seeds: Vec<String> = header.seeds.iter().map(u64::to_string).collect();
    let _ = writeln!(
        out,
        "Budget {} env steps per run · seeds {} · {} evaluation episodes per policy · generated {} on {}.\n",
        header.steps,
        seeds.join(", "),
        header.eval_episodes,
        header.generated,
        header.machine
    );
    let other = records
        .iter()
        .filter(|r| {
            r.config.get("steps").and_then(Value::as_u64) != Some(header.steps)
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
         mean ± sample standard deviation over seeds (no sd for one seed), then the paper's value. \
         \"—\": no result.\n",
    );
    if layout.algos.iter().any(|a| !a.uses_demos()) {
        out.push_str(
            "\n¹ uses no demonstrations: one run per task and seed, repeated in every column; \
             the paper has no such row.\n",
        );
    }
    for task in &layout.tasks {
        let ks = &layout.trajectories;
        let title = task.get(..1).map_or(String::new(), str::to_uppercase) + task.get(1..).unwrap_or("");
        let _ = writeln!(out, "\n## {title}\n\n### Score\n");
        table_head(&mut out, "algorithm", ks);
        row(&mut out, "Expert (paper)", ks.iter().map(|&k| paper_text(paper_score(task, None, k))));
        if ks.iter().any(|&k| demo_scores.contains_key(&(task.clone(), k))) {
            let demos =
                ks.iter().map(|&k| demo_scores.get(&(task.clone(), k)).map_or("—".into(), |v| format!("{v:.1}")));
            row(&mut out, "Expert (our demos)", demos);
        }
        for &algo in &layout.algos {
            let cells = ks.iter().map(|&k| score_cell(&cell(records, task, algo, k), paper_score(task, Some(algo), k)));
            row(&mut out, &row_name(algo), cells);
        }
        out.push_str(
            "\n### Env steps / wall seconds until the training curve first reached 90 % of the run's score\n\n\
             Mean over the seeds that reached it (training-episode score, trailing mean of 3 updates); \
             seeds with score 0 are left out.\n\n",
        );
        table_head(&mut out, "algorithm", ks);
        for &algo in &layout.algos {
            row(&mut out, &row_name(algo), ks.iter().map(|&k| speed_cell(&cell(records, task, algo, k))));
        }
    }
    out
}

/// Every valid cell record in `cells_dir`, sorted; unreadable files are skipped with a warning.
fn load_records(cells_dir: &Path) -> anyhow::Result<Vec<CellRecord>> {
    let mut records = Vec::new();
    let entries = std::fs::read_dir(cells_dir).with_context(|| format!("cannot list {}", cells_dir.display()))?;
    for entry in entries {
        let path = entry?.path();
        if path.extension().is_none_or(|e| e != "json") {
            continue;
        }
        let parsed = std::fs::read_to_string(&path)
            .map_err(anyhow::Error::from)
            .and_then(|t| serde_json::from_str::<CellRecord>(&t).map_err(anyhow::Error::from));
        match parsed {
            Ok(r) => records.push(r),
            Err(e) => tracing::warn!("skipping {}: {e:#}", path.display()),
        }
    }
    records.sort_by_key(CellRecord::sort_key);
    Ok(records)
}

/// Writes `path` through a temporary file and a rename, so a reader never sees half a file.
fn write_atomic(path: &Path, text: &str) -> anyhow::Result<()> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, text).with_context(|| format!("cannot write {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("cannot rename {} to {}", tmp.display(), path.display()))
}

/// The grid and everything the table needs besides the records.
struct Plan {
    tasks: Vec<Task>,
    algos: Vec<Algo>,
    trajectories: Vec<usize>,
    header: TableHeader,
    demo_scores: BTreeMap<(String, usize), f64>,
    /// Where the demonstrations come from (for tasks of earlier grids found in `cells/`).
    demos: Option<std::path::PathBuf>,
}

impl Plan {
    /// Rebuilds paper-table.json and paper-table.md from `out/cells`; returns the markdown.
    fn write_table(&self, out: &Path) -> anyhow::Result<(String, usize)> {
        let records = load_records(&out.join("cells"))?;
        let layout = Layout::new(&self.tasks, &self.algos, &self.trajectories, &records);
        // Cells of earlier grids may cover tasks and trajectory counts this one does not.
        let mut demo_scores = self.demo_scores.clone();
        let cfg = TrainConfig { demos: self.demos.clone(), ..TrainConfig::default() };
        for name in &layout.tasks {
            let Ok(task) = name.parse::<Task>() else { continue };
            for &k in &layout.trajectories {
                if let std::collections::btree_map::Entry::Vacant(e) = demo_scores.entry((name.clone(), k)) {
                    if let Ok(score) = demo_score(&cfg, task, k) {
                        e.insert(score);
                    }
                }
            }
        }
        let md = render_markdown(&records, &layout, &self.header, &demo_scores);
        write_atomic(&out.join("paper-table.json"), &serde_json::to_string_pretty(&records)?)?;
        write_atomic(&out.join("paper-table.md"), &md)?;
        Ok((md, records.len()))
    }
}

/// Keeps the first of each value.
fn unique<T: PartialEq + Copy>(xs: &[T]) -> Vec<T> {
    let mut out = Vec::new();
    for &x in xs {
        if !out.contains(&x) {
            out.push(x);
        }
    }
    out
}

/// Mean episode score of the first `trajectories` demonstrations of `task`.
fn demo_score(cfg: &TrainConfig, task: Task, trajectories: usize) -> anyhow::Result<f64> {
    let batches = crate::demos::load(cfg.demos.as_deref(), task, trajectories)?;
    let scores: Vec<f64> = batches.iter().flat_map(|b| b.episode_scores.iter().map(|&s| f64::from(s))).collect();
    mean_sd(&scores).map(|m| m.0).context("the demonstrations hold no finished episode")
}

/// Creates `out/cells` and `out/runs` and checks that files can be written there.
fn prepare_out(out: &Path) -> anyhow::Result<()> {
    let what = || format!("cannot write to --out {}", out.display());
    for sub in ["cells", "runs"] {
        std::fs::create_dir_all(out.join(sub)).with_context(what)?;
    }
    let probe = out.join("cells").join(".write-test");
    std::fs::write(&probe, b"").with_context(what)?;
    std::fs::remove_file(&probe).with_context(what)
}

/// Reads a run's cell file and judges it.
fn check_cell(path: &Path, spec: &RunSpec, cfg: &TrainConfig) -> CellStatus {
    match std::fs::read_to_string(path) {
        Ok(text) => cell_status(Some(&text), spec, cfg),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => CellStatus::Missing,
        Err(e) => CellStatus::Corrupt(format!("cannot read it: {e}")),
    }
}

/// `trgail experiment paper`.
pub fn paper(args: &PaperArgs) -> anyhow::Result<()> {
    let mut base = match &args.config {
        Some(p) => TrainConfig::from_file(p)?,
        None => TrainConfig::default(),
    };
    if let Some(s) = args.steps {
        base.steps = s;
    }
    if let Some(e) = args.eval_episodes {
        base.eval_episodes = e;
    }
    base.record = args.record;
    let tasks = unique(&args.tasks);
    let algos = unique(&args.algos);
    let trajectories = unique(&args.trajectories);
    let seeds = match &args.seed_list {
        Some(list) => unique(list),
        None => (0..args.seeds).collect(),
    };
    if tasks.is_empty() || algos.is_empty() || trajectories.is_empty() || seeds.is_empty() {
        bail!("--tasks, --algos, --trajectories and the seeds must each name at least one value");
    }
    if let Some(&k) = trajectories.iter().find(|&&k| k == 0) {
        bail!("trajectories must be at least 1 (got {k})");
    }
    let specs = grid(&tasks, &trajectories, &algos, &seeds);
    let runs: Vec<(RunSpec, TrainConfig)> = specs.iter().map(|s| (*s, s.config(&base))).collect();
    for (spec, cfg) in &runs {
        cfg.validate().with_context(|| format!("invalid settings for {}", spec.label()))?;
    }

    // The demonstrations each (task, K) needs: fail before training if they are missing.
    let mut demo_scores = BTreeMap::new();
    let needs_demos = algos.iter().any(|a| a.uses_demos());
    for &task in &tasks {
        for &k in &trajectories {
            match demo_score(&base, task, k) {
                Ok(s) => {
                    demo_scores.insert((task.name().to_string(), k), s);
                }
                Err(e) if needs_demos && !args.dry_run => {
                    return Err(e.context(format!("demonstrations for {} with {k} trajectories", task.name())));
                }
                Err(e) => tracing::warn!("no demonstration score for {} with {k} trajectories: {e:#}", task.name()),
            }
        }
    }

    prepare_out(&args.out)?;
    let plan = Plan {
        tasks,
        algos,
        trajectories,
        header: TableHeader {
            steps: base.steps,
            seeds,
            eval_episodes: base.eval_episodes,
            generated: utc_now(),
            machine: machine(),
        },
        demo_scores,
        demos: base.demos.clone(),
    };
    let cell_path = |spec: &RunSpec| args.out.join("cells").join(format!("{}.json", spec.name()));
    let statuses: Vec<CellStatus> = runs.iter().map(|(s, c)| check_cell(&cell_path(s), s, c)).collect();
    let total = runs.len();

    if args.dry_run {
        for (i, ((spec, _), status)) in runs.iter().zip(&statuses).enumerate() {
            let what = match status {
                CellStatus::Missing => "to run".to_string(),
                CellStatus::Cached(r) => format!("cached (score {:.1})", r.score),
                CellStatus::Corrupt(why) => format!("to run again: its cell file {why}"),
                CellStatus::Stale(why) => format!("finished, but {why}; a real run refuses to start"),
            };
            println!("[{}/{total}] {}: {what}", i + 1, spec.label());
        }
        let todo = statuses.iter().filter(|s| !matches!(s, CellStatus::Cached(_))).count();
        let (_, n) = plan.write_table(&args.out)?;
        eprintln!(
            "dry run: {todo} of {total} runs to do; wrote {} and paper-table.json from {n} cells",
            args.out.join("paper-table.md").display()
        );
        return Ok(());
    }

    let stale: Vec<String> = runs
        .iter()
        .zip(&statuses)
        .filter_map(|((spec, _), s)| match s {
            CellStatus::Stale(why) => Some(format!("{} ({why})", spec.name())),
            _ => None,
        })
        .collect();
    if !stale.is_empty() {
        bail!(
            "{} holds {} finished runs made with other settings, e.g. {}; use another --out, \
             or delete those cell files to run them again",
            args.out.join("cells").display(),
            stale.len(),
            stale[0]
        );
    }

    let stop = Arc::new(AtomicBool::new(false));
    crate::commands::record::stop_on_signals(stop.clone())?;
    let progress = std::io::stderr().is_terminal();
    let mut failed = Vec::new();
    for (i, ((spec, cfg), status)) in runs.iter().zip(statuses).enumerate() {
        let line = format!("[{}/{total}] {} ...", i + 1, spec.label());
        match status {
            CellStatus::Cached(r) => {
                eprintln!("{line} cached (score {:.1})", r.score);
                continue;
            }
            CellStatus::Corrupt(why) => tracing::warn!("{}: cell file {why}; running it again", spec.name()),
            CellStatus::Missing | CellStatus::Stale(_) => {}
        }
        // With a terminal the run's own progress bar follows on the next line.
        if progress {
            eprintln!("{line}");
        } else {
            eprint!("{line}");
            let _ = std::io::stderr().flush();
        }
        let run_dir = args.out.join("runs").join(spec.name());
        let t0 = Instant::now();
        let result =
            crate::commands::train::train_embedded(cfg, &run_dir, None, progress, stop.clone()).and_then(|summary| {
                if stop.load(Ordering::SeqCst) {
                    bail!("interrupted");
                }
                let csv = std::fs::read_to_string(run_dir.join("metrics.csv")).map_err(anyhow::Error::from);
                let record = CellRecord::from_run(spec, cfg, &run_dir, &summary, csv)?;
                write_atomic(&cell_path(spec), &serde_json::to_string_pretty(&record)?)?;
                Ok(record)
            });
        let secs = t0.elapsed().as_secs_f64();
        let prefix = if progress { line.as_str() } else { "" };
        match result {
            Ok(r) => {
                eprintln!("{prefix} score {:.1} ({secs:.0} s)", r.score);
                plan.write_table(&args.out)?;
            }
            Err(_) if stop.load(Ordering::SeqCst) => {
                eprintln!("{prefix} interrupted ({secs:.0} s)");
                break;
            }
            Err(e) => {
                eprintln!("{prefix} failed ({secs:.0} s): {e:#}");
                failed.push(spec.name());
            }
        }
    }

    let (md, n) = plan.write_table(&args.out)?;
    println!("{md}");
    eprintln!("wrote {} and paper-table.json ({n} cells)", args.out.join("paper-table.md").display());
    if stop.load(Ordering::SeqCst) {
        bail!("interrupted; the finished runs are kept: run the same command again to continue");
    }
    if !failed.is_empty() {
        bail!("{} of {total} runs failed: {}", failed.len(), failed.join(", "));
    }
    Ok(())
}

/// The current UTC time as `YYYY-MM-DD HH:MM UTC`.
fn utc_now() -> String {
    let secs = SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_secs());
    let (y, m, d) = civil_from_days((secs / 86_400) as i64);
    let rem = secs % 86_400;
    format!("{y:04}-{m:02}-{d:02} {:02}:{:02} UTC", rem / 3600, rem % 3600 / 60)
}

/// The proleptic Gregorian date of a day count since 1970-01-01 (H. Hinnant's algorithm).
fn civil_from_days(days: i64) -> (i64, u32, u32) {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    (yoe + era * 400 + i64::from(m <= 2), m, d)
}

/// Architecture (as `uname -m`), CPU count and, where /proc/cpuinfo tells it, the CPU model.
fn machine() -> String {
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    let model = std::fs::read_to_string("/proc/cpuinfo").ok().and_then(|t| {
        t.lines().find_map(|l| {
            l.strip_prefix("model name").and_then(|r| r.split_once(':')).map(|(_, v)| v.trim().to_string())
        })
    });
    let model = model.map_or(String::new(), |m| format!(" ({m})"));
    format!("{}, {cpus} CPUs{model}", std::env::consts::ARCH)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(task: &str, algo: Algo, k: usize, seed: u64, score: f64, to90: Option<(u64, f64)>) -> CellRecord {
        let spec = RunSpec { task: task.parse().unwrap(), algo, trajectories: k, seed };
        CellRecord {
            task: task.into(),
            algo,
            trajectories: k,
            seed,
            score,
            final_score: score - 1.0,
            env_steps: 1000,
            wall_s: 10.0,
            steps_to_90: to90.map(|c| c.0),
            wall_s_to_90: to90.map(|c| c.1),
            run_dir: PathBuf::from(format!("out/runs/{}", spec.name())),
            config: serde_json::to_value(spec.config(&TrainConfig { steps: 1000, ..TrainConfig::default() })).unwrap(),
        }
    }

    fn header() -> TableHeader {
        TableHeader {
            steps: 1000,
            seeds: vec![0, 1],
            eval_episodes: 100,
            generated: "2024-01-01 00:00 UTC".into(),
            machine: "x86_64, 2 CPUs".into(),
        }
    }

    #[test]
    fn experiment_grid_runs_ppo_once_per_task_and_seed() {
        let g = grid(&[Task::Pusher], &[1, 5], &[Algo::Trgail, Algo::Ppo, Algo::BcPpo], &[0, 1]);
        let names: Vec<String> = g.iter().map(RunSpec::name).collect();
        assert_eq!(
            names,
            [
                "pusher-trgail-1traj-seed0",
                "pusher-ppo-seed0",
                "pusher-bc-ppo-1traj-seed0",
                "pusher-trgail-5traj-seed0",
                "pusher-bc-ppo-5traj-seed0",
                "pusher-trgail-1traj-seed1",
                "pusher-ppo-seed1",
                "pusher-bc-ppo-1traj-seed1",
                "pusher-trgail-5traj-seed1",
                "pusher-bc-ppo-5traj-seed1",
            ]
        );
        assert_eq!(g[1].trajectories, 0);
        assert_eq!(g[1].label(), "pusher ppo (no demos) seed 0");
        assert_eq!(g[0].label(), "pusher trgail 1 traj seed 0");
        let cfg = g[3].config(&TrainConfig { steps: 77, ..TrainConfig::default() });
        assert_eq!(
            (cfg.task.as_str(), cfg.algo, cfg.trajectories, cfg.seed, cfg.steps),
            ("pusher", Algo::Trgail, 5, 0, 77)
        );
        assert_eq!(unique(&[3, 1, 3, 2, 1]), vec![3, 1, 2]);
    }

    #[test]
    fn experiment_crossing_uses_a_trailing_mean_over_rows_with_a_score() {
        let csv = "version,env_steps,wall_s,mean_score,x\n\
                   1,100,1.0,NaN,0\n\
                   2,200,2.0,10,0\n\
                   3,300,3.0,80,0\n\
                   4,400,4.0,NaN,0\n\
                   5,500,5.0,90,0\n\
                   6,600,6.0,95,0\n\
                   7,700,7.0,100,0\n";
        // Trailing means: 10, 45, (skip), 60, 88.33, 95.
        assert_eq!(first_crossing(csv, 60.0).unwrap(), Some((500, 5.0)));
        assert_eq!(first_crossing(csv, 88.0).unwrap(), Some((600, 6.0)));
        assert_eq!(first_crossing(csv, 10.0).unwrap(), Some((200, 2.0)));
        assert_eq!(crossing_90(csv, 100.0).unwrap(), Some((700, 7.0)));
        assert_eq!(first_crossing(csv, 96.0).unwrap(), None);
        // No crossing without a positive score.
        assert_eq!(crossing_90(csv, 0.0).unwrap(), None);
        // A single spike does not count once the window is full.
        let spiky = "env_steps,wall_s,mean_score\n1,1,0\n2,2,0\n3,3,0\n4,4,90\n5,5,0\n";
        assert_eq!(crossing_90(spiky, 90.0).unwrap(), None);
        // Empty scores are skipped like NaN; blank lines are ignored.
        let empty = "env_steps,wall_s,mean_score\n1,1,\n\n2,2,50\n";
        assert_eq!(first_crossing(empty, 50.0).unwrap(), Some((2, 2.0)));
    }

    #[test]
    fn experiment_crossing_reports_malformed_metrics() {
        let err = first_crossing("env_steps,mean_score\n1,2\n", 1.0).unwrap_err().to_string();
        assert!(err.contains("no wall_s column"), "{err}");
        let err = first_crossing("env_steps,wall_s,mean_score\n1,2,abc\n", 1.0).unwrap_err().to_string();
        assert!(err.contains("line 2") && err.contains("abc"), "{err}");
        let err = first_crossing("env_steps,wall_s,mean_score\n1,2\n", 1.0).unwrap_err().to_string();
        assert!(err.contains("2 fields"), "{err}");
        assert!(first_crossing("", 1.0).is_err());
    }

    #[test]
    fn experiment_cell_record_from_summary() {
        let spec = RunSpec { task: Task::Striker, algo: Algo::Gail, trajectories: 5, seed: 1 };
        let cfg = spec.config(&TrainConfig::default());
        let summary = serde_json::json!({
            "best_eval": {"mean_score": 40.0}, "final_eval": {"mean_score": 35.5},
            "env_steps": 4096, "wall_s": 12.5,
        });
        let csv = "env_steps,wall_s,mean_score\n2048,6.0,20\n4096,12.0,60\n".to_string();
        let r = CellRecord::from_run(&spec, &cfg, Path::new("o/runs/x"), &summary, Ok(csv)).unwrap();
        assert_eq!((r.score, r.final_score, r.env_steps, r.wall_s), (40.0, 35.5, 4096, 12.5));
        assert_eq!((r.steps_to_90, r.wall_s_to_90), (Some(4096), Some(12.0)));
        let no_csv = CellRecord::from_run(&spec, &cfg, Path::new("x"), &summary, Err(anyhow::anyhow!("gone"))).unwrap();
        assert_eq!(no_csv.steps_to_90, None);
        let bad = serde_json::json!({"final_eval": {"mean_score": 1.0}, "env_steps": 1, "wall_s": 1.0});
        let err = CellRecord::from_run(&spec, &cfg, Path::new("x"), &bad, Ok(String::new())).unwrap_err();
        assert!(err.to_string().contains("best_eval.mean_score"), "{err}");
    }

    #[test]
    fn experiment_cached_cells_are_skipped_only_when_valid_and_current() {
        let spec = RunSpec { task: Task::Pusher, algo: Algo::Trgail, trajectories: 1, seed: 0 };
        let cfg = spec.config(&TrainConfig { steps: 1000, record: false, ..TrainConfig::default() });
        let rec = record("pusher", Algo::Trgail, 1, 0, 60.0, None);
        let text = serde_json::to_string_pretty(&rec).unwrap();
        assert_eq!(cell_status(None, &spec, &cfg), CellStatus::Missing);
        assert_eq!(cell_status(Some(&text), &spec, &cfg), CellStatus::Cached(Box::new(rec.clone())));
        // Recording or not does not change the result.
        let recorded = TrainConfig { record: true, ..cfg.clone() };
        assert!(matches!(cell_status(Some(&text), &spec, &recorded), CellStatus::Cached(_)));
        // Half-written or foreign files are run again.
        assert!(matches!(cell_status(Some(&text[..text.len() / 2]), &spec, &cfg), CellStatus::Corrupt(_)));
        let other = RunSpec { seed: 1, ..spec };
        match cell_status(Some(&text), &other, &other.config(&cfg)) {
            CellStatus::Corrupt(why) => assert!(why.contains("seed 0"), "{why}"),
            s => panic!("{s:?}"),
        }
        // Another budget is not silently reused.
        let longer = TrainConfig { steps: 2000, ..cfg.clone() };
        match cell_status(Some(&text), &spec, &longer) {
            CellStatus::Stale(why) => assert!(why.contains("steps"), "{why}"),
            s => panic!("{s:?}"),
        }
        // A config written by a version with fewer fields still matches (defaults fill in).
        let mut v: Value = serde_json::from_str(&text).unwrap();
        v["config"].as_object_mut().unwrap().remove("disc");
        assert!(matches!(cell_status(Some(&v.to_string()), &spec, &cfg), CellStatus::Cached(_)));
    }

    #[test]
    fn experiment_table_shows_mean_sd_paper_and_missing_cells() {
        let records = vec![
            record("pusher", Algo::Trgail, 1, 0, 64.0, Some((300_000, 30.0))),
            record("pusher", Algo::Trgail, 1, 1, 66.0, Some((500_000, 50.0))),
            record("pusher", Algo::Ppo, 0, 0, 12.0, None),
            record("pusher", Algo::Bc, 5, 0, 3.3, Some((2_000, 1.0))),
        ];
        let layout = Layout::new(&[Task::Pusher], &[Algo::Trgail, Algo::Ppo, Algo::Bc], &[1, 5], &records);
        assert_eq!(layout.tasks, ["pusher"]);
        assert_eq!(layout.trajectories, [1, 5]);
        let demos = BTreeMap::from([(("pusher".to_string(), 1), 71.0)]);
        let md = render_markdown(&records, &layout, &header(), &demos);
        assert!(md.contains("Budget 1000 env steps per run · seeds 0, 1 · 100 evaluation episodes"), "{md}");
        assert!(md.contains("2024-01-01 00:00 UTC on x86_64, 2 CPUs"), "{md}");
        assert!(md.contains("## Pusher"), "{md}");
        assert!(md.contains("| algorithm | 1 traj | 5 traj |\n|---|---|---|\n"), "{md}");
        assert!(md.contains("| Expert (paper) | 72.0 | 70.0 |"), "{md}");
        assert!(md.contains("| Expert (our demos) | 71.0 | — |"), "{md}");
        // mean ± sample sd over two seeds, then the paper; a missing cell keeps the paper's value.
        assert!(md.contains("| trgail | 65.0 ± 1.4 (2 seeds) / paper 65.7 | — / paper 72.2 |"), "{md}");
        // ppo's single run fills every column; the paper has no ppo row.
        assert!(md.contains("| ppo ¹ | 12.0 (1 seed) / paper — | 12.0 (1 seed) / paper — |"), "{md}");
        assert!(md.contains("| bc | — / paper 0.0 | 3.3 (1 seed) / paper 1.4 |"), "{md}");
        assert!(md.contains("| trgail | 400k steps / 40 s (2/2 reached) | — |"), "{md}");
        assert!(md.contains("| ppo ¹ | never (0/1 reached) | never (0/1 reached) |"), "{md}");
        let zero = [record("pusher", Algo::Gail, 1, 0, 0.0, None)];
        assert_eq!(speed_cell(&zero.iter().collect::<Vec<_>>()), "score 0");
        assert!(md.contains("| bc | — | 2k steps / 1 s (1/1 reached) |"), "{md}");
        assert!(!md.contains("Note:"), "{md}");
        // A record of another budget is flagged; a task outside the grid gets its own table.
        let mut more = records.clone();
        more.push(record("thrower", Algo::Gail, 10, 0, 80.0, None));
        more[4].config["steps"] = 5.into();
        let layout = Layout::new(&[Task::Pusher], &[Algo::Trgail], &[1], &more);
        assert_eq!(layout.tasks, ["pusher", "thrower"]);
        assert_eq!(layout.algos, [Algo::Trgail, Algo::Gail, Algo::Ppo, Algo::Bc]);
        assert_eq!(layout.trajectories, [1, 5, 10]);
        let md = render_markdown(&more, &layout, &header(), &BTreeMap::new());
        assert!(md.contains("**Note:** 1 of the 5 runs"), "{md}");
        assert!(
            md.contains("## Thrower")
                && md.contains("| gail | — / paper 2.5 | — / paper 57.2 | 80.0 (1 seed) / paper 82.6 |"),
            "{md}"
        );
        assert!(!md.contains("our demos"), "{md}");
    }

    #[test]
    fn experiment_paper_numbers_and_stats() {
        assert_eq!(paper_score("striker", Some(Algo::Trgail), 5), Some(72.6));
        assert_eq!(paper_score("thrower", None, 15), Some(87.0));
        assert_eq!(paper_score("pusher", Some(Algo::Ppo), 1), None);
        assert_eq!(paper_score("pusher", Some(Algo::Bc), 2), None);
        assert_eq!(mean_sd(&[]), None);
        assert_eq!(mean_sd(&[2.0]), Some((2.0, None)));
        let (m, sd) = mean_sd(&[1.0, 2.0, 3.0]).unwrap();
        assert_eq!((m, sd), (2.0, Some(1.0)));
        assert_eq!(steps_text(1_234_567.0), "1.23M");
        assert_eq!(steps_text(999.0), "999");
    }

    #[test]
    fn experiment_dates_are_gregorian() {
        assert_eq!(civil_from_days(0), (1970, 1, 1));
        assert_eq!(civil_from_days(19_723), (2024, 1, 1));
        assert_eq!(civil_from_days(11_016), (2000, 2, 29));
        assert_eq!(civil_from_days(-1), (1969, 12, 31));
        assert!(utc_now().ends_with(" UTC"));
        assert!(machine().contains("CPUs"));
    }

    #[test]
    fn experiment_records_round_trip_and_sort() {
        let dir = std::env::temp_dir().join(format!("trgail-exp-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let a = record("thrower", Algo::Bc, 1, 0, 1.0, None);
        let b = record("pusher", Algo::BcPpo, 5, 1, 2.0, Some((10, 1.0)));
        let c = record("pusher", Algo::Trgail, 5, 0, 3.0, None);
        for r in [&a, &b, &c] {
            let spec =
                RunSpec { task: r.task.parse().unwrap(), algo: r.algo, trajectories: r.trajectories, seed: r.seed };
            write_atomic(&dir.join(format!("{}.json", spec.name())), &serde_json::to_string(r).unwrap()).unwrap();
        }
        std::fs::write(dir.join("broken.json"), "{").unwrap();
        let got = load_records(&dir).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        assert_eq!(got, vec![c, b, a]);
    }
}
