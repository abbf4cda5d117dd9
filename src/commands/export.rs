//! `trgail export FILE --format jsonl|npz --topics KEYEXPR --out PATH`: the
//! transitions of an MCAP log (a training log or a demonstrations file) as
//! arrays for numpy users, or as JSON lines.
//!
//! Sources: messages with schema `trgail.RolloutFragment` or
//! `trgail.ExpertBatch` on channels whose topic matches the zenoh key expression
//! ([`crate::record::topics`]). Other schemas are ignored; a message that
//! fails to decode (or whose obs/action width differs from the first
//! exported message's) is reported on stderr and skipped.
//!
//! Order: messages in file order; within a RolloutFragment **env-major**
//! (all steps of env 0 in time order, then env 1, ...); within an
//! ExpertBatch its rows in order.
//!
//! Fields of a transition (npz array name / JSON key):
//! - `obs` `[N, obs_dim] <f4`, `actions` `[N, act_dim] <f4` (as stored, unclipped)
//! - `next_obs` `[N, obs_dim] <f4`: for a fragment the step's successor
//!   observation before any auto-reset (`RolloutFragment::successor_obs`:
//!   the final observation at an episode end); for an ExpertBatch the next
//!   row of the same episode, and at an episode's last step that step's own
//!   `obs` repeated (demos carry no final observation)
//! - `rewards` `[N] <f4` (task reward), `dense_rewards` `[N] <f4`
//! - `terminated`, `truncated`, `dones` (= terminated || truncated) `[N] |b1`;
//!   an ExpertBatch's episodes end `truncated` (not terminated) at their last step
//! - `episode_start` `[N] |b1`: an ExpertBatch's episode starts; in a
//!   fragment, steps whose previous step (same env) ended an episode
//!   (`false` at t = 0: what came before the fragment is unknown)
//! - `logp` `[N] <f4`: the behaviour policy's log-probability; NaN for
//!   expert data (JSON `null`)
//! - `policy_version` `[N] <u8`: the fragment's; 0 for expert data
//! - `source` `[N] <u4`: the index of the exported message (0, 1, ... in
//!   file order, counting only messages that were exported)
//! - `env` `[N] <u4`: env index in the fragment; for expert data the
//!   episode's index within its batch
//! - `t` `[N] <u4`: step index in the fragment; for expert data the step
//!   within its episode
//!
//! JSON lines also carry `topic` (the channel) and `kind`
//! (`RolloutFragment` / `ExpertBatch`).
//!
//! Prints one JSON line to stdout: `{"out", "format", "transitions",
//! "messages", "skipped", "ignored", "obs_dim", "act_dim", "truncated"}`.

use anyhow::{bail, Context};
use std::io::{BufWriter, Write};
use std::path::Path;
use trgail_proto::{decode, ExpertBatch, Message, RolloutFragment};

use crate::cli::{ExportArgs, ExportFormat};
use crate::logfmt::schema_name;
use crate::record::topics::TopicFilter;
use crate::record::npz::NpzWriter;
use crate::record::LogReader;

/// The exported transitions, column by column.
#[derive(Debug, Default, Clone)]
pub struct Transitions {
    /// Observation width (0 until the first message).
    pub obs_dim: usize,
    /// Action width.
    pub act_dim: usize,
    /// [N, obs_dim].
    pub obs: Vec<f32>,
    /// [N, act_dim].
    pub actions: Vec<f32>,
    /// [N, obs_dim].
    pub next_obs: Vec<f32>,
    /// Task reward.
    pub rewards: Vec<f32>,
    /// Dense reward.
    pub dense_rewards: Vec<f32>,
    /// terminated || truncated.
    pub dones: Vec<bool>,
    /// Terminal state.
    pub terminated: Vec<bool>,
    /// Time limit.
    pub truncated: Vec<bool>,
    /// First step of an episode (see the module docs).
    pub episode_start: Vec<bool>,
    /// Behaviour log-probability (NaN for experts).
    pub logp: Vec<f32>,
    /// Policy version (0 for experts).
    pub policy_version: Vec<u64>,
    /// Index of the exported message.
    pub source: Vec<u32>,
    /// Env index (episode index for experts).
    pub env: Vec<u32>,
    /// Step index (step within the episode for experts).
    pub t: Vec<u32>,
    /// Per exported message: (topic, kind name).
    pub sources: Vec<(String, &'static str)>,
}

struct Row<'a> {
    obs: &'a [f32],
    action: &'a [f32],
    next_obs: &'a [f32],
    reward: f32,
    dense: f32,
    terminated: bool,
    truncated: bool,
    episode_start: bool,
    logp: f32,
    policy_version: u64,
    env: u32,
    t: u32,
}

impl Transitions {
    /// Number of transitions.
    pub fn len(&self) -> usize {
        self.rewards.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.rewards.is_empty()
    }

    /// Fixes the widths on the first message; refuses another width later.
    fn check_dims(&mut self, obs_dim: usize, act_dim: usize) -> anyhow::Result<()> {
        if self.sources.is_empty() {
            self.obs_dim = obs_dim;
            self.act_dim = act_dim;
        } else if (obs_dim, act_dim) != (self.obs_dim, self.act_dim) {
            bail!(
                "obs/action width {obs_dim}/{act_dim} differs from the first exported message's {}/{}",
                self.obs_dim,
                self.act_dim
            );
        }
        Ok(())
    }

    fn push(&mut self, r: Row<'_>) {
        let source = (self.sources.len() - 1) as u32;
        self.obs.extend_from_slice(r.obs);
        self.actions.extend_from_slice(r.action);
        self.next_obs.extend_from_slice(r.next_obs);
        self.rewards.push(r.reward);
        self.dense_rewards.push(r.dense);
        self.terminated.push(r.terminated);
        self.truncated.push(r.truncated);
        self.dones.push(r.terminated || r.truncated);
        self.episode_start.push(r.episode_start);
        self.logp.push(r.logp);
        self.policy_version.push(r.policy_version);
        self.source.push(source);
        self.env.push(r.env);
        self.t.push(r.t);
    }

    /// Appends a fragment's transitions, env-major; fails (appending nothing) when it is malformed.
    pub fn add_fragment(&mut self, topic: &str, f: &RolloutFragment) -> anyhow::Result<()> {
        f.validate().map_err(|e| anyhow::anyhow!("invalid RolloutFragment: {e}"))?;
        self.check_dims(f.obs_dim as usize, f.act_dim as usize)?;
        let (steps, n_envs) = (f.steps as usize, f.n_envs as usize);
        // Check every row first so that a malformed fragment adds nothing.
        for e in 0..n_envs {
            for t in 0..steps {
                if f.obs_at(t, e).is_none() || f.action_at(t, e).is_none() || f.successor_obs(t, e).is_none() {
                    bail!("malformed RolloutFragment: step ({t}, {e}) is out of its arrays");
                }
            }
        }
        self.sources.push((topic.to_string(), RolloutFragment::NAME));
        for e in 0..n_envs {
            for t in 0..steps {
                let i = t * n_envs + e;
                let (Some(obs), Some(action), Some(next_obs)) = (f.obs_at(t, e), f.action_at(t, e), f.successor_obs(t, e)) else {
                    unreachable!("checked above")
                };
                self.push(Row {
                    obs,
                    action,
                    next_obs,
                    reward: f.task_reward[i],
                    dense: f.dense_reward[i],
                    terminated: f.terminated[i],
                    truncated: f.truncated[i],
                    episode_start: t > 0 && f.is_done(i - n_envs),
                    logp: f.logp[i],
                    policy_version: f.policy_version,
                    env: e as u32,
                    t: t as u32,
                });
            }
        }
        Ok(())
    }

    /// Appends an expert batch's transitions; fails (appending nothing) when it is malformed.
    pub fn add_expert(&mut self, topic: &str, b: &ExpertBatch) -> anyhow::Result<()> {
        b.validate().map_err(|e| anyhow::anyhow!("invalid ExpertBatch: {e}"))?;
        self.check_dims(b.obs_dim as usize, b.act_dim as usize)?;
        self.sources.push((topic.to_string(), ExpertBatch::NAME));
        let steps = b.steps as usize;
        for (ep, &start) in b.episode_starts.iter().enumerate() {
            let start = start as usize;
            let end = b.episode_starts.get(ep + 1).map_or(steps, |&s| s as usize);
            for i in start..end {
                let last = i + 1 == end;
                let obs = b.obs_at(i).expect("validated");
                self.push(Row {
                    obs,
                    action: b.action_at(i).expect("validated"),
                    next_obs: if last { obs } else { b.obs_at(i + 1).expect("validated") },
                    reward: b.task_reward[i],
                    dense: b.dense_reward[i],
                    terminated: false,
                    truncated: last,
                    episode_start: i == start,
                    logp: f32::NAN,
                    policy_version: 0,
                    env: ep as u32,
                    t: (i - start) as u32,
                });
            }
        }
        Ok(())
    }

    /// Writes the `.npz` archive.
    pub fn write_npz(&self, path: &Path) -> anyhow::Result<()> {
        let n = self.len();
        let mut w = NpzWriter::create(path)?;
        w.add_f32("obs", &[n, self.obs_dim], &self.obs)?;
        w.add_f32("actions", &[n, self.act_dim], &self.actions)?;
        w.add_f32("next_obs", &[n, self.obs_dim], &self.next_obs)?;
        w.add_f32("rewards", &[n], &self.rewards)?;
        w.add_f32("dense_rewards", &[n], &self.dense_rewards)?;
        w.add_bool("dones", &self.dones)?;
        w.add_bool("terminated", &self.terminated)?;
        w.add_bool("truncated", &self.truncated)?;
        w.add_bool("episode_start", &self.episode_start)?;
        w.add_f32("logp", &[n], &self.logp)?;
        w.add_u64("policy_version", &self.policy_version)?;
        w.add_u32("source", &self.source)?;
        w.add_u32("env", &self.env)?;
        w.add_u32("t", &self.t)?;
        w.finish()?;
        Ok(())
    }

    /// Writes one JSON object per transition.
    pub fn write_jsonl(&self, path: &Path) -> anyhow::Result<()> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).with_context(|| format!("create {}", dir.display()))?;
        }
        let f = std::fs::File::create(path).with_context(|| format!("create {}", path.display()))?;
        let mut w = BufWriter::with_capacity(1 << 20, f);
        let (od, ad) = (self.obs_dim, self.act_dim);
        for i in 0..self.len() {
            let (topic, kind) = &self.sources[self.source[i] as usize];
            let logp = if self.logp[i].is_finite() { serde_json::json!(self.logp[i]) } else { serde_json::Value::Null };
            let line = serde_json::json!({
                "obs": &self.obs[i * od..(i + 1) * od],
                "action": &self.actions[i * ad..(i + 1) * ad],
                "next_obs": &self.next_obs[i * od..(i + 1) * od],
                "reward": self.rewards[i],
                "dense_reward": self.dense_rewards[i],
                "terminated": self.terminated[i],
                "truncated": self.truncated[i],
                "done": self.dones[i],
                "episode_start": self.episode_start[i],
                "logp": logp,
                "policy_version": self.policy_version[i],
                "source": self.source[i],
                "env": self.env[i],
                "t": self.t[i],
                "topic": topic,
                "kind": kind,
            });
            serde_json::to_writer(&mut w, &line)?;
            w.write_all(b"\n")?;
        }
        w.flush().with_context(|| format!("write {}", path.display()))?;
        Ok(())
    }
}

/// What an export read.
#[derive(Debug, Default, Clone)]
pub struct Collected {
    /// The transitions.
    pub transitions: Transitions,
    /// Messages that failed to decode or did not fit (skipped).
    pub skipped: u64,
    /// Messages of other schemas or topics.
    pub ignored: u64,
    /// The log has no proper end (or reading stopped early).
    pub truncated: bool,
}

/// Reads the transitions of `file` on topics matching `topics`.
pub fn collect(file: &Path, topics: &str) -> anyhow::Result<Collected> {
    let topics = TopicFilter::parse(topics)?;
    let reader = LogReader::open(file)?;
    let fragment_schema = schema_name(RolloutFragment::NAME);
    let expert_schema = schema_name(ExpertBatch::NAME);
    let mut c = Collected::default();
    let end = reader.scan(|m| {
        if !topics.matches(m.topic) {
            c.ignored += 1;
            return;
        }
        let r = if m.schema == fragment_schema {
            decode::<RolloutFragment>(m.data)
                .map_err(anyhow::Error::from)
                .and_then(|f| c.transitions.add_fragment(m.topic, &f))
        } else if m.schema == expert_schema {
            decode::<ExpertBatch>(m.data)
                .map_err(anyhow::Error::from)
                .and_then(|b| c.transitions.add_expert(m.topic, &b))
        } else {
            c.ignored += 1;
            return;
        };
        if let Err(e) = r {
            c.skipped += 1;
            tracing::warn!("skipping a message on {} at {}: {e:#}", m.topic, m.log_time);
        }
    });
    c.truncated = end.truncated;
    if let Some(e) = &end.error {
        tracing::warn!("{}: reading stopped early: {e}", file.display());
    } else if end.truncated {
        tracing::warn!("{}: the log has no proper end (truncated)", file.display());
    }
    Ok(c)
}

/// `trgail export`.
pub fn run(a: &ExportArgs) -> anyhow::Result<()> {
    let c = collect(&a.file, &a.topics)?;
    let tr = &c.transitions;
    if tr.is_empty() {
        bail!(
            "no RolloutFragment or ExpertBatch transitions on topics matching {:?} in {} ({} messages skipped, {} ignored)",
            a.topics,
            a.file.display(),
            c.skipped,
            c.ignored
        );
    }
    let format = match a.format {
        ExportFormat::Npz => {
            tr.write_npz(&a.out)?;
            "npz"
        }
        ExportFormat::Jsonl => {
            tr.write_jsonl(&a.out)?;
            "jsonl"
        }
    };
    println!(
        "{}",
        serde_json::json!({
            "out": a.out.display().to_string(),
            "format": format,
            "transitions": tr.len(),
            "messages": tr.sources.len(),
            "skipped": c.skipped,
            "ignored": c.ignored,
            "obs_dim": tr.obs_dim,
            "act_dim": tr.act_dim,
            "truncated": c.truncated,
        })
    );
    Ok(())
}
