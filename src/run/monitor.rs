//! The run monitor: episode summaries and the discriminator's reports in, one
//! `metrics.csv` row and one learning-curve point per update out, a progress bar, and the
//! best snapshot seen (by the mean score of the episodes since the last update).

use super::metrics_csv::MetricsCsv;
use super::plot::CurvePoint;
use crate::transport::{Bus, Incoming};
use indicatif::{ProgressBar, ProgressStyle};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;
use std::sync::mpsc::Receiver;
use std::sync::{Arc, Mutex};
use trgail_learner::UpdateReport;
use trgail_proto::{DiscMetrics, EpisodeSummary, DISC_METRICS_ROLE};
use zenoh::pubsub::Subscriber;

/// The discriminator's latest report, as its subscriber callback leaves it.
type LatestDisc = Arc<Mutex<Option<DiscMetrics>>>;

/// The best snapshot of a run.
#[derive(Debug, Clone)]
pub struct Best {
    /// Mean training score of the episodes that ran just before it was published.
    pub score: f64,
    /// Their mean dense return (tie-break while scores are equal).
    pub ret: f64,
    /// Policy version.
    pub version: u64,
    /// The encoded `PolicySnapshot`.
    pub snapshot: Arc<Vec<u8>>,
}

/// Watches a run from the learner's side.
pub struct Monitor {
    episodes_rx: Receiver<Incoming<EpisodeSummary>>,
    _sub: Subscriber<()>,
    disc: LatestDisc,
    _disc_sub: Subscriber<()>,
    csv: BufWriter<File>,
    bar: Option<ProgressBar>,
    /// One point per update that had finished episodes.
    pub points: Vec<CurvePoint>,
    /// Best snapshot so far.
    pub best: Option<Best>,
    /// Episodes seen in total.
    pub episodes: u64,
}

impl Monitor {
    /// Subscribes to the run's episode summaries and discriminator reports and creates
    /// `run_dir/metrics.csv` (with `resumed`, appends to it and starts the curve from its rows).
    pub fn new(bus: &Bus, run_dir: &Path, total_steps: u64, progress: bool, resumed: bool) -> anyhow::Result<Monitor> {
        let (sub, episodes_rx) = bus.subscribe::<EpisodeSummary>(&bus.keys().episodes_all())?;
        let disc = LatestDisc::default();
        let latest = disc.clone();
        let disc_sub = bus.subscribe_raw(&bus.keys().metrics(DISC_METRICS_ROLE)?, move |key, bytes, _| {
            match serde_json::from_slice::<DiscMetrics>(&bytes) {
                Ok(m) => *latest.lock().unwrap_or_else(|e| e.into_inner()) = Some(m),
                Err(e) => tracing::debug!("discriminator report on {key} not understood: {e}"),
            }
        })?;
        let MetricsCsv { writer: csv, earlier } = MetricsCsv::open(&run_dir.join("metrics.csv"), resumed)?;
        let bar = progress.then(|| {
            let bar = ProgressBar::new(total_steps);
            bar.set_style(
                ProgressStyle::with_template("{bar:30} {pos:>9}/{len} steps  {per_sec:>12}  eta {eta:>4}  {msg}")
                    .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            bar
        });
        Ok(Monitor {
            episodes_rx,
            _sub: sub,
            disc,
            _disc_sub: disc_sub,
            csv,
            bar,
            points: earlier,
            best: None,
            episodes: 0,
        })
    }

    /// Records one update: drains the episodes that arrived since the last one.
    pub fn on_report(&mut self, r: &UpdateReport, snapshot: &Arc<Vec<u8>>) {
        let (mut n, mut score, mut ret) = (0u64, 0.0, 0.0);
        while let Ok(item) = self.episodes_rx.try_recv() {
            if let Incoming::Message(e) = item {
                n += 1;
                score += e.score as f64;
                ret += e.ret as f64;
            }
        }
        self.episodes += n;
        let (mean_score, mean_ret) = if n > 0 { (score / n as f64, ret / n as f64) } else { (f64::NAN, f64::NAN) };
        let disc = self.disc.lock().unwrap_or_else(|e| e.into_inner()).clone();
        let d = |f: fn(&DiscMetrics) -> f64| disc.as_ref().map_or(f64::NAN, f);
        let rw = &r.reward;
        if n > 0 {
            self.points.push(CurvePoint {
                env_steps: r.env_steps,
                score: mean_score,
                ret: mean_ret,
                d_agent: d(|m| m.d_agent),
                d_expert: d(|m| m.d_expert),
                d_batch: rw.d_mean,
            });
            let better = self
                .best
                .as_ref()
                .is_none_or(|b| (mean_score, mean_ret) > (b.score, b.ret));
            if better {
                self.best = Some(Best {
                    score: mean_score,
                    ret: mean_ret,
                    version: r.version,
                    snapshot: snapshot.clone(),
                });
            }
        }
        let m = serde_json::to_value(&r.ppo).unwrap_or_default();
        let f = |k: &str| m.get(k).and_then(|v| v.as_f64()).unwrap_or(f64::NAN);
        let rejected: u64 = r.rejected.values().sum();
        let (bc_nll, bc_mse) = r.bc.as_ref().map_or((f64::NAN, f64::NAN), |b| (b.nll, b.mse));
        let disc_version = rw.disc_version.map(|v| v.to_string()).unwrap_or_default();
        let _ = writeln!(
            self.csv,
            "{},{},{:.3},{:.1},{},{:.3},{:.4},{:.6},{:.6},{:.5},{:.6},{:.5},{:.4},{:.3e},{:.4},{},{:.3},{},{},{},{:.5},{:.5},{:.4},{:.4},{:.3},{},{:.5},{:.5},{:.4},{:.5},{:.4},{:.4},{:.4},{:.4},{:.3e},{},{:.4}",
            r.version,
            r.env_steps,
            r.wall_s,
            r.env_steps_per_s,
            n,
            mean_score,
            mean_ret,
            f("policy_loss"),
            f("value_loss"),
            f("entropy"),
            f("approx_kl"),
            f("clipfrac"),
            f("explained_variance"),
            f("learning_rate"),
            f("update_seconds"),
            r.lag.min,
            r.lag.mean,
            r.lag.max,
            r.stale_dropped,
            rejected,
            rw.task,
            rw.il,
            rw.w_il,
            rw.d_mean,
            rw.success_rate,
            disc_version,
            bc_nll,
            bc_mse,
            rw.clip_frac,
            d(|m| m.loss),
            d(|m| m.acc_agent),
            d(|m| m.acc_expert),
            d(|m| m.d_agent),
            d(|m| m.d_expert),
            d(|m| m.lr),
            disc.as_ref().map(|m| m.success_rows.to_string()).unwrap_or_default(),
            d(|m| m.success_coverage)
        );
        let _ = self.csv.flush();
        let recent = self.points.last().map(|p| p.score).unwrap_or(f64::NAN);
        let msg = format!("v{}  score {recent:.1}  {:.0} steps/s", r.version, r.env_steps_per_s);
        match &self.bar {
            Some(bar) => {
                bar.set_position(r.env_steps);
                bar.set_message(msg);
            }
            None => tracing::info!("{} env steps  {msg}", r.env_steps),
        }
    }

    /// Ends the progress bar.
    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish();
        }
    }
}
