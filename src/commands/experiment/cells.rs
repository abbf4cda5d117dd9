//! One run of the grid ([`RunSpec`]), its result ([`CellRecord`]), when a cell file may be
//! reused ([`cell_status`]), and where a run's training curve reached 90 % of its score.

use super::rows::{Row, Variant};
use crate::config::{Algo, TrainConfig};
use anyhow::{bail, Context};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use trgail_actor::Task;

/// One training run of the grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RunSpec {
    /// Task.
    pub task: Task,
    /// Algorithm.
    pub algo: Algo,
    /// The row's change of the algorithm's settings, if any.
    pub variant: Option<Variant>,
    /// Demonstration trajectories (0 for an algorithm that uses none).
    pub trajectories: usize,
    /// Seed.
    pub seed: u64,
}

impl RunSpec {
    /// The table row this run belongs to.
    pub fn row(&self) -> Row {
        Row { algo: self.algo, variant: self.variant }
    }

    /// The run's file name stem: `<task>-<row>-<K>traj-seed<S>`, or `<task>-<row>-seed<S>`
    /// without demonstrations, with the row as [`Row::file_stem`] writes it.
    pub fn name(&self) -> String {
        let algo = self.row().file_stem();
        if self.algo.uses_demos() {
            format!("{}-{algo}-{}traj-seed{}", self.task.name(), self.trajectories, self.seed)
        } else {
            format!("{}-{algo}-seed{}", self.task.name(), self.seed)
        }
    }

    /// Human-readable form for progress lines.
    pub fn label(&self) -> String {
        if self.algo.uses_demos() {
            format!("{} {} {} traj seed {}", self.task.name(), self.row(), self.trajectories, self.seed)
        } else {
            format!("{} {} (no demos) seed {}", self.task.name(), self.row(), self.seed)
        }
    }

    /// `base` with this run's task, algorithm (and its row's change), trajectories and seed.
    pub fn config(&self, base: &TrainConfig) -> TrainConfig {
        let mut cfg = TrainConfig {
            task: self.task.name().to_string(),
            trajectories: self.trajectories,
            seed: self.seed,
            ..base.clone()
        };
        self.row().apply(&mut cfg);
        cfg
    }

    /// Whether `record` holds this run's result.
    fn matches(&self, record: &CellRecord) -> bool {
        record.task == self.task.name()
            && record.algo == self.algo
            && record.variant == self.variant
            && record.trajectories == self.trajectories
            && record.seed == self.seed
    }
}

/// Every run of the grid, in order: seeds outermost (so that a partial grid already
/// fills the whole table with one seed), then tasks, trajectories, rows.
/// Duplicates are dropped, and an algorithm without demonstrations (ppo) appears once
/// per task and seed, with `trajectories` 0.
pub fn grid(tasks: &[Task], trajectories: &[usize], rows: &[Row], seeds: &[u64]) -> Vec<RunSpec> {
    let mut out = Vec::new();
    for &seed in seeds {
        for &task in tasks {
            for &k in trajectories {
                for &Row { algo, variant } in rows {
                    let trajectories = if algo.uses_demos() { k } else { 0 };
                    let spec = RunSpec { task, algo, variant, trajectories, seed };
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
    /// The row's change of the algorithm's settings (absent: the algorithm as configured).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub variant: Option<Variant>,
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
            variant: spec.variant,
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

    /// The table row of this run.
    pub fn row(&self) -> Row {
        Row { algo: self.algo, variant: self.variant }
    }

    /// Sort key: table order of task and row, then trajectories and seed.
    pub(super) fn sort_key(&self) -> (usize, String, (usize, usize), usize, u64) {
        let task = Task::ALL.iter().position(|t| t.name() == self.task).unwrap_or(usize::MAX);
        (task, self.task.clone(), self.row().rank(), self.trajectories, self.seed)
    }
}

/// A finite number at `path` in summary.json's content.
pub(super) fn summary_f64(summary: &Value, path: &[&str]) -> anyhow::Result<f64> {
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
pub(super) const CURVE_WINDOW: usize = 3;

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
            record.task,
            record.row(),
            record.trajectories,
            record.seed
        ));
    }
    if !record.score.is_finite() || !record.final_score.is_finite() {
        return CellStatus::Corrupt("its score is not a finite number".into());
    }
    // Cells written before `demo_set` existed used the mean-action demonstrations.
    let mut old_config = record.config.clone();
    if let Some(obj) = old_config.as_object_mut() {
        obj.entry("demo_set").or_insert_with(|| Value::from(crate::demos::DemoSet::Mean.name()));
    }
    let old: TrainConfig = match serde_json::from_value(old_config) {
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

/// The settings whose values differ between two runs of the same algorithm (numbers compared
/// to a relative 1e-9), as dotted keys (`steps`, `imitation.w_il`). Only the settings the
/// algorithm reads count: see [`effective_settings`].
pub(super) fn config_differences(a: &TrainConfig, b: &TrainConfig) -> Vec<String> {
    let (Ok(Value::Object(a)), Ok(Value::Object(b))) = (effective_settings(a), effective_settings(b)) else {
        return vec!["(config not serializable)".into()];
    };
    let mut out = Vec::new();
    for (key, x, y) in paired(&a, &b) {
        match (x, y) {
            (Value::Object(x), Value::Object(y)) => out.extend(
                paired(x, y).filter(|(_, x, y)| !json_close(x, y)).map(|(k, _, _)| format!("{key}.{k}")),
            ),
            (x, y) if !json_close(x, y) => out.push(key.to_string()),
            _ => {}
        }
    }
    out
}

/// The union of two objects' keys, sorted, with each side's value (`null` where absent).
fn paired<'a>(
    a: &'a serde_json::Map<String, Value>,
    b: &'a serde_json::Map<String, Value>,
) -> impl Iterator<Item = (&'a str, &'a Value, &'a Value)> {
    let mut keys: Vec<&String> = a.keys().chain(b.keys()).collect();
    keys.sort();
    keys.dedup();
    keys.into_iter()
        .map(|k| (k.as_str(), a.get(k).unwrap_or(&Value::Null), b.get(k).unwrap_or(&Value::Null)))
}

/// `cfg` as JSON without the settings its algorithm never reads, so that changing, say, the
/// discriminator's defaults does not invalidate finished PPO or BC runs: the `[disc]` section
/// matters only to trgail, gail and trgail+bc, `[bc]` only to bc, bc+ppo and trgail+bc, the
/// demonstrations (`demos`, `demo_set`) only to the algorithms that use them, and of
/// `[imitation]` trgail and trgail+bc read everything, gail all but `w_task`, ppo and bc+ppo only `w_task`, bc nothing;
/// bc does not read `steps` either (its length is `bc.steps`).
pub(super) fn effective_settings(cfg: &TrainConfig) -> serde_json::Result<Value> {
    let mut v = serde_json::to_value(cfg)?;
    let Some(obj) = v.as_object_mut() else { return Ok(v) };
    // How the config was loaded, not a setting the run reads.
    obj.remove("task_defaults");
    if !cfg.algo.uses_discriminator() {
        obj.remove("disc");
    }
    if !cfg.algo.uses_bc() {
        obj.remove("bc");
    }
    if !cfg.algo.uses_demos() {
        obj.remove("demos");
        obj.remove("demo_set");
    }
    if !cfg.algo.uses_step_budget() {
        obj.remove("steps");
    }
    match (cfg.algo, obj.get_mut("imitation")) {
        (Algo::Trgail | Algo::TrgailBc, _) | (_, None) => {}
        (Algo::Gail, Some(Value::Object(im))) => {
            im.remove("w_task");
        }
        (Algo::Ppo | Algo::BcPpo, Some(Value::Object(im))) => im.retain(|k, _| k == "w_task"),
        (Algo::Bc, _) | (_, Some(_)) => {
            obj.remove("imitation");
        }
    }
    Ok(v)
}

/// JSON equality with numbers equal to a relative 1e-9.
pub(super) fn json_close(a: &Value, b: &Value) -> bool {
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
