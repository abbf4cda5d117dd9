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

use crate::run::embedded::train_embedded;
use crate::run::{RunContext, Timeouts};
use crate::cli::PaperArgs;
use crate::config::{Algo, TrainConfig};
use anyhow::{bail, Context};
use std::collections::BTreeMap;
use std::io::{IsTerminal, Write as _};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;
use trgail_actor::Task;

mod cells;
mod host;
mod paper;
mod rows;
mod table;

pub use rows::Row;

use cells::{cell_status, grid, CellRecord, CellStatus, RunSpec};
use table::{mean_sd, render_markdown, Layout, TableHeader};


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
    rows: Vec<Row>,
    trajectories: Vec<usize>,
    header: TableHeader,
    demo_scores: BTreeMap<(String, usize), f64>,
    /// Where the demonstrations come from (for tasks of earlier grids found in `cells/`).
    demos: Option<std::path::PathBuf>,
    /// Which shipped set, without a `demos` file.
    demo_set: crate::demos::DemoSet,
}

impl Plan {
    /// Rebuilds paper-table.json and paper-table.md from `out/cells`; returns the markdown.
    fn write_table(&self, out: &Path) -> anyhow::Result<(String, usize)> {
        let records = load_records(&out.join("cells"))?;
        let layout = Layout::new(&self.tasks, &self.rows, &self.trajectories, &records);
        // Cells of earlier grids may cover tasks and trajectory counts this one does not.
        let mut demo_scores = self.demo_scores.clone();
        let cfg = TrainConfig { demos: self.demos.clone(), demo_set: self.demo_set, ..TrainConfig::default() };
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
    let batches = crate::demos::load(cfg.demos.as_deref(), cfg.demo_set, task, trajectories)?;
    let scores: Vec<f64> = batches.iter().flat_map(|b| b.episode_scores.iter().map(|&s| f64::from(s))).collect();
    mean_sd(&scores).map(|m| m.0).context("the demonstrations hold no finished episode")
}

/// Creates `out/cells` and `out/runs` and checks that files can be written there.
fn prepare_out(out: &Path) -> anyhow::Result<()> {
    let what = || format!("cannot write to --out {}", out.display());
    for sub in ["cells", "runs"] {
        std::fs::create_dir_all(out.join(sub)).with_context(what)?;
    }
    // One probe per process: grid parts run side by side share an --out.
    let probe = out.join("cells").join(format!(".write-test-{}", std::process::id()));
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

/// A cell's status just before it would run: another process (a part run beside this one)
/// may have finished it since the plan was made, so a cell not cached then is looked at again.
fn recheck(planned: CellStatus, path: &Path, spec: &RunSpec, cfg: &TrainConfig) -> CellStatus {
    match planned {
        CellStatus::Cached(r) => CellStatus::Cached(r),
        _ => check_cell(path, spec, cfg),
    }
}

/// `trgail experiment paper`.
pub fn paper(args: &PaperArgs) -> anyhow::Result<()> {
    let base = base_config(args, None, None)?;
    let (plan, runs) = plan_grid(args, &base)?;
    prepare_out(&args.out)?;
    let statuses: Vec<CellStatus> = runs.iter().map(|(s, c)| check_cell(&cell_path(&args.out, s), s, c)).collect();
    if args.dry_run {
        return dry_run(&args.out, &plan, &runs, &statuses);
    }
    refuse_stale(&args.out, &runs, &statuses)?;

    let stop = Arc::new(AtomicBool::new(false));
    crate::commands::record::stop_on_signals(stop.clone())?;
    let progress = std::io::stderr().is_terminal();
    let total = runs.len();
    let mut failed = Vec::new();
    for (i, ((spec, cfg), status)) in runs.iter().zip(statuses).enumerate() {
        let line = format!("[{}/{total}] {} ...", i + 1, spec.label());
        let status = recheck(status, &cell_path(&args.out, spec), spec, cfg);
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
        let t0 = Instant::now();
        let result = run_cell(&args.out, spec, cfg, progress, &stop);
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

/// The settings a run of `task` and `algo` starts from (the grid's, with both `None`):
/// `--config` over the defaults of the task and algorithm ([`TrainConfig::layered`]), with
/// `--steps` (its entry for every task; [`plan_grid`] applies the per-task ones),
/// `--eval-episodes` and `--record` applied.
fn base_config(args: &PaperArgs, task: Option<Task>, algo: Option<Algo>) -> anyhow::Result<TrainConfig> {
    let mut base = TrainConfig::layered(args.config.as_deref(), task, algo, args.task_defaults)?;
    if let Some(s) = args.steps_all() {
        base.steps = s;
    }
    if let Some(e) = args.eval_episodes {
        base.eval_episodes = e;
    }
    base.record = args.record;
    Ok(base)
}

/// The grid's runs with their validated settings, and the table's plan (which checks that
/// the demonstrations every (task, K) needs are there, before anything trains).
fn plan_grid(args: &PaperArgs, base: &TrainConfig) -> anyhow::Result<(Plan, Vec<(RunSpec, TrainConfig)>)> {
    let tasks = unique(&args.tasks);
    let rows = unique(&args.algos);
    let trajectories = unique(&args.trajectories);
    let seeds = match &args.seed_list {
        Some(list) => unique(list),
        None => (0..args.seeds).collect(),
    };
    if tasks.is_empty() || rows.is_empty() || trajectories.is_empty() || seeds.is_empty() {
        bail!("--tasks, --algos, --trajectories and the seeds must each name at least one value");
    }
    if let Some(&k) = trajectories.iter().find(|&&k| k == 0) {
        bail!("trajectories must be at least 1 (got {k})");
    }
    let specs = grid(&tasks, &trajectories, &rows, &seeds);
    let steps: BTreeMap<String, u64> =
        tasks.iter().map(|&t| (t.name().to_string(), args.steps_for(t).unwrap_or(base.steps))).collect();
    let runs: Vec<(RunSpec, TrainConfig)> = specs
        .iter()
        .map(|s| {
            let base = base_config(args, Some(s.task), Some(s.algo))?;
            Ok((*s, TrainConfig { steps: steps[s.task.name()], ..s.config(&base) }))
        })
        .collect::<anyhow::Result<_>>()?;
    for (spec, cfg) in &runs {
        cfg.validate().with_context(|| format!("invalid settings for {}", spec.label()))?;
    }
    let mut demo_scores = BTreeMap::new();
    let needs_demos = rows.iter().any(|r| r.algo.uses_demos());
    for &task in &tasks {
        for &k in &trajectories {
            match demo_score(base, task, k) {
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
    let header = TableHeader {
        steps,
        default_steps: base.steps,
        seeds,
        eval_episodes: base.eval_episodes,
        generated: host::utc_now(),
        machine: host::machine(),
    };
    let plan = Plan { tasks, rows, trajectories, header, demo_scores, demos: base.demos.clone(), demo_set: base.demo_set };
    Ok((plan, runs))
}

/// `out/cells/<name>.json`.
fn cell_path(out: &Path, spec: &RunSpec) -> std::path::PathBuf {
    out.join("cells").join(format!("{}.json", spec.name()))
}

/// `--dry-run`: says what each run would do and rewrites the table from the cells there are.
fn dry_run(out: &Path, plan: &Plan, runs: &[(RunSpec, TrainConfig)], statuses: &[CellStatus]) -> anyhow::Result<()> {
    let total = runs.len();
    for (i, ((spec, _), status)) in runs.iter().zip(statuses).enumerate() {
        let what = match status {
            CellStatus::Missing => "to run".to_string(),
            CellStatus::Cached(r) => format!("cached (score {:.1})", r.score),
            CellStatus::Corrupt(why) => format!("to run again: its cell file {why}"),
            CellStatus::Stale(why) => format!("finished, but {why}; a real run refuses to start"),
        };
        println!("[{}/{total}] {}: {what}", i + 1, spec.label());
    }
    let todo = statuses.iter().filter(|s| !matches!(s, CellStatus::Cached(_))).count();
    let (_, n) = plan.write_table(out)?;
    eprintln!(
        "dry run: {todo} of {total} runs to do; wrote {} and paper-table.json from {n} cells",
        out.join("paper-table.md").display()
    );
    Ok(())
}

/// Fails, before anything trains, if finished runs made with other settings would be
/// overwritten.
fn refuse_stale(out: &Path, runs: &[(RunSpec, TrainConfig)], statuses: &[CellStatus]) -> anyhow::Result<()> {
    let stale: Vec<String> = runs
        .iter()
        .zip(statuses)
        .filter_map(|((spec, _), s)| match s {
            CellStatus::Stale(why) => Some(format!("{} ({why})", spec.name())),
            _ => None,
        })
        .collect();
    if let Some(first) = stale.first() {
        bail!(
            "{} holds {} finished runs made with other settings, e.g. {first}; use another --out, \
             or delete those cell files to run them again",
            out.join("cells").display(),
            stale.len(),
        );
    }
    Ok(())
}

/// Trains one run of the grid into `out/runs/<name>` and writes its cell file.
fn run_cell(out: &Path, spec: &RunSpec, cfg: &TrainConfig, progress: bool, stop: &Arc<AtomicBool>) -> anyhow::Result<CellRecord> {
    let run_dir = out.join("runs").join(spec.name());
    let ctx = RunContext::new(cfg.clone(), &run_dir, Timeouts::embedded())?;
    let summary = train_embedded(&ctx, None, progress, stop.clone())?;
    if stop.load(Ordering::SeqCst) {
        bail!("interrupted");
    }
    let csv = std::fs::read_to_string(run_dir.join("metrics.csv")).map_err(anyhow::Error::from);
    let record = CellRecord::from_run(spec, cfg, &run_dir, &summary, csv)?;
    write_atomic(&cell_path(out, spec), &serde_json::to_string_pretty(&record)?)?;
    Ok(record)
}

#[cfg(test)]
mod tests {
    use super::cells::*;
    use super::paper::*;
    use super::table::*;
    use super::*;
    use crate::config::Algo;
    use serde_json::Value;
    use std::path::PathBuf;

    fn record(task: &str, algo: Algo, k: usize, seed: u64, score: f64, to90: Option<(u64, f64)>) -> CellRecord {
        let spec = RunSpec { task: task.parse().unwrap(), algo, variant: None, trajectories: k, seed };
        CellRecord {
            task: task.into(),
            algo,
            variant: None,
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
            steps: BTreeMap::from([("pusher".to_string(), 1000)]),
            default_steps: 1000,
            seeds: vec![0, 1],
            eval_episodes: 100,
            generated: "2024-01-01 00:00 UTC".into(),
            machine: "x86_64, 2 CPUs".into(),
        }
    }

    #[test]
    fn experiment_grid_runs_ppo_once_per_task_and_seed() {
        let g = grid(&[Task::Pusher], &[1, 5], &[Algo::Trgail, Algo::Ppo, Algo::BcPpo].map(Row::plain), &[0, 1]);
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
        // A variant row runs under its own name with its change applied.
        let paper: Row = "trgail:paper-weighting".parse().unwrap();
        let g = grid(&[Task::Thrower], &[5], &[Row::plain(Algo::Trgail), paper], &[2]);
        assert_eq!(g[1].name(), "thrower-trgail-paper-weighting-5traj-seed2");
        assert_eq!(g[1].label(), "thrower trgail:paper-weighting 5 traj seed 2");
        let (plain, weighted) = (g[0].config(&TrainConfig::default()), g[1].config(&TrainConfig::default()));
        assert_eq!((plain.imitation.w_il, weighted.imitation.w_il), (TrainConfig::default().imitation.w_il, 1.0));
        assert_eq!(weighted.algo, Algo::Trgail);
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
        let spec = RunSpec { task: Task::Striker, algo: Algo::Gail, variant: None, trajectories: 5, seed: 1 };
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
    fn experiment_a_cell_finished_meanwhile_is_not_run_again() {
        let spec = RunSpec { task: Task::Pusher, algo: Algo::Trgail, variant: None, trajectories: 1, seed: 0 };
        let cfg = spec.config(&TrainConfig { steps: 1000, record: false, ..TrainConfig::default() });
        let path = std::env::temp_dir().join(format!("trgail-recheck-{}.json", std::process::id()));
        let _ = std::fs::remove_file(&path);
        assert_eq!(recheck(CellStatus::Missing, &path, &spec, &cfg), CellStatus::Missing);
        let rec = record("pusher", Algo::Trgail, 1, 0, 60.0, None);
        std::fs::write(&path, serde_json::to_string(&rec).unwrap()).unwrap();
        assert_eq!(recheck(CellStatus::Missing, &path, &spec, &cfg), CellStatus::Cached(Box::new(rec)));
        assert!(matches!(recheck(CellStatus::Corrupt("half".into()), &path, &spec, &cfg), CellStatus::Cached(_)));
        std::fs::remove_file(&path).unwrap();
    }

    #[test]
    fn experiment_cached_cells_are_skipped_only_when_valid_and_current() {
        let spec = RunSpec { task: Task::Pusher, algo: Algo::Trgail, variant: None, trajectories: 1, seed: 0 };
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
        // Only settings the algorithm reads count: new discriminator defaults leave a PPO run
        // cached but not a GAIL run, and the reason names the setting; gail never reads
        // w_task, and ppo reads only that of [imitation].
        let cell = |algo: Algo, k: usize| {
            let spec = RunSpec { algo, trajectories: k, ..spec };
            (spec, spec.config(&cfg), serde_json::to_string(&record("pusher", algo, k, 0, 1.0, None)).unwrap())
        };
        let with = |c: &TrainConfig, disc_lr: f64, w_task: f64, w_il: f64| TrainConfig {
            disc: trgail_discriminator::DiscSettings { lr: disc_lr, ..c.disc.clone() },
            imitation: trgail_learner::RewardSettings { w_task, w_il, ..c.imitation.clone() },
            ..c.clone()
        };
        let (lr, wt, wi) = (cfg.disc.lr, cfg.imitation.w_task, cfg.imitation.w_il);
        let (ppo, ppo_cfg, ppo_text) = cell(Algo::Ppo, 0);
        let (gail, gail_cfg, gail_text) = cell(Algo::Gail, 1);
        let status = |text: &str, spec: &RunSpec, cfg: TrainConfig| cell_status(Some(text), spec, &cfg);
        assert!(matches!(status(&ppo_text, &ppo, with(&ppo_cfg, 1e-3, wt, 0.5)), CellStatus::Cached(_)));
        assert!(matches!(status(&gail_text, &gail, with(&gail_cfg, lr, 7.0, wi)), CellStatus::Cached(_)));
        // bc runs its own bc.steps, whatever the env-step budget.
        let (bc, bc_cfg, bc_text) = cell(Algo::Bc, 1);
        assert!(matches!(status(&bc_text, &bc, TrainConfig { steps: 2000, ..bc_cfg }), CellStatus::Cached(_)));
        for (s, want) in [
            (status(&gail_text, &gail, with(&gail_cfg, 1e-3, wt, wi)), "disc.lr"),
            (status(&ppo_text, &ppo, with(&ppo_cfg, lr, 7.0, wi)), "imitation.w_task"),
            (status(&text, &spec, with(&cfg, lr, wt, 0.5)), "imitation.w_il"),
        ] {
            match s {
                CellStatus::Stale(why) => assert!(why.contains(want), "{why}"),
                s => panic!("{s:?}"),
            }
        }
        // A config written by a version with fewer fields still matches (defaults fill in).
        let mut v: Value = serde_json::from_str(&text).unwrap();
        v["config"].as_object_mut().unwrap().remove("disc");
        assert!(matches!(cell_status(Some(&v.to_string()), &spec, &cfg), CellStatus::Cached(_)));
        // ...except demo_set: a cell from before it existed used the mean-action demos, so it
        // is stale against the sampled ones and current for `demo_set = "mean"`; PPO reads no
        // demos at all.
        use crate::demos::DemoSet;
        let mut v: Value = serde_json::from_str(&text).unwrap();
        v["config"].as_object_mut().unwrap().remove("demo_set");
        let sampled = TrainConfig { demo_set: DemoSet::Sampled, ..cfg.clone() };
        match cell_status(Some(&v.to_string()), &spec, &sampled) {
            CellStatus::Stale(why) => assert!(why.contains("demo_set"), "{why}"),
            s => panic!("{s:?}"),
        }
        let mean = TrainConfig { demo_set: DemoSet::Mean, ..cfg.clone() };
        assert!(matches!(cell_status(Some(&v.to_string()), &spec, &mean), CellStatus::Cached(_)));
        let mut v: Value = serde_json::from_str(&ppo_text).unwrap();
        v["config"].as_object_mut().unwrap().remove("demo_set");
        let ppo_sampled = TrainConfig { demo_set: DemoSet::Sampled, ..ppo_cfg.clone() };
        assert!(matches!(cell_status(Some(&v.to_string()), &ppo, &ppo_sampled), CellStatus::Cached(_)));
    }

    #[test]
    fn experiment_table_shows_mean_sd_paper_and_missing_cells() {
        let records = vec![
            record("pusher", Algo::Trgail, 1, 0, 64.0, Some((300_000, 30.0))),
            record("pusher", Algo::Trgail, 1, 1, 66.0, Some((500_000, 50.0))),
            record("pusher", Algo::Ppo, 0, 0, 12.0, None),
            record("pusher", Algo::Bc, 5, 0, 3.3, Some((2_000, 1.0))),
        ];
        let layout = Layout::new(&[Task::Pusher], &[Algo::Trgail, Algo::Ppo, Algo::Bc].map(Row::plain), &[1, 5], &records);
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
        assert!(md.contains("| trgail | 65.0 ± 1.4 (2 seeds: 64.0, 66.0) / paper 65.7 | — / paper 72.2 |"), "{md}");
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
        let layout = Layout::new(&[Task::Pusher], &[Row::plain(Algo::Trgail)], &[1], &more);
        assert_eq!(layout.tasks, ["pusher", "thrower"]);
        assert_eq!(layout.rows, [Algo::Trgail, Algo::Gail, Algo::Ppo, Algo::Bc].map(Row::plain));
        assert_eq!(layout.trajectories, [1, 5, 10]);
        let md = render_markdown(&more, &layout, &header(), &BTreeMap::new());
        assert!(md.contains("**Note:** 1 of the 5 runs"), "{md}");
        assert!(
            md.contains("## Thrower")
                && md.contains("| gail | — / paper 2.5 | — / paper 57.2 | 80.0 (1 seed) / paper 82.6 |"),
            "{md}"
        );
        assert!(!md.contains("our demos"), "{md}");
        assert!(!md.contains("Budget per task") && !md.contains("Budget 1000 env steps per run."), "{md}");
        // Per-task budgets: stated at the top and in each task's section, and a record is
        // judged against its own task's budget.
        let mut per_task = header();
        per_task.steps.insert("thrower".into(), 3000);
        more[4].config["steps"] = 3000.into();
        let md = render_markdown(&more, &layout, &per_task, &BTreeMap::new());
        assert!(md.contains("Budget per task (env steps per run): pusher 1000, thrower 3000 · seeds 0, 1"), "{md}");
        assert!(md.contains("## Pusher\n\nBudget 1000 env steps per run.\n\n### Score"), "{md}");
        assert!(md.contains("## Thrower\n\nBudget 3000 env steps per run.\n\n### Score"), "{md}");
        assert!(!md.contains("Note:"), "{md}");
        // Seeds of cells beyond the grid's are stated too.
        more[4].seed = 2;
        let md = render_markdown(&more, &layout, &per_task, &BTreeMap::new());
        assert!(md.contains("thrower 3000 · seeds 0, 1, 2 ·"), "{md}");
        // Variant rows follow their algorithm: the paper's weighting beside the paper's TRGAIL,
        // the adaptive schedule without a paper value.
        let variant = |v: &str, score: f64| CellRecord {
            variant: v.parse::<Row>().unwrap().variant,
            ..record("pusher", Algo::Trgail, 1, 0, score, None)
        };
        let rows = [variant("trgail:adaptive", 70.0), variant("trgail:paper-weighting", 60.0), records[0].clone()];
        let layout = Layout::new(&[Task::Pusher], &[], &[1], &rows);
        let md = render_markdown(&rows, &layout, &header(), &BTreeMap::new());
        let at = |needle: &str| md.find(needle).unwrap_or_else(|| panic!("no {needle:?} in {md}"));
        let (plain, paper, adaptive) = (
            at("| trgail | 64.0 (1 seed) / paper 65.7 |"),
            at("| trgail (paper's weighting: w_il 1, ψ log D) | 60.0 (1 seed) / paper 65.7 |"),
            at("| trgail (adaptive w_il) | 70.0 (1 seed) / paper — |"),
        );
        assert!(plain < paper && paper < adaptive, "{md}");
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
    fn experiment_records_round_trip_and_sort() {
        let dir = std::env::temp_dir().join(format!("trgail-exp-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let a = record("thrower", Algo::Bc, 1, 0, 1.0, None);
        let b = record("pusher", Algo::BcPpo, 5, 1, 2.0, Some((10, 1.0)));
        let c = record("pusher", Algo::Trgail, 5, 0, 3.0, None);
        for r in [&a, &b, &c] {
            let spec =
                RunSpec { task: r.task.parse().unwrap(), algo: r.algo, variant: r.variant, trajectories: r.trajectories, seed: r.seed };
            write_atomic(&dir.join(format!("{}.json", spec.name())), &serde_json::to_string(r).unwrap()).unwrap();
        }
        std::fs::write(dir.join("broken.json"), "{").unwrap();
        let got = load_records(&dir).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        assert_eq!(got, vec![c, b, a]);
    }
}
