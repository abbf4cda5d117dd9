//! `VecEnv`: N environments stepped in lockstep across K threads.
//!
//! The envs are split into K contiguous chunks. The calling thread steps
//! chunk 0 itself; K−1 persistent workers own the other chunks and receive
//! them, with their actions, through a spin-then-park [`Mailbox`] each step
//! (the chunk box moves, nothing is allocated per step). Each env has its own `Data` and RNG over
//! one shared read-only model, so a trajectory depends only on the env's
//! seed and actions, never on the thread count.
//!
//! At episode end an env is reset at once; the step's `obs` row then holds the
//! new episode's first observation and `final_obs` the last one of the
//! finished episode (for bootstrapping at truncation).

use crate::env::ArmEnv;
use crate::mailbox::Mailbox;
use crate::tasks::{StartPool, TaskModel, ACT_DIM, OBS_DIM};
use crate::EnvError;
use std::sync::Arc;
use std::thread::JoinHandle;

/// The end of one episode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpisodeEnd {
    /// Index of the env in the batch.
    pub env: usize,
    /// Episode score: steps at which the task was achieved (0..=length).
    pub score: u32,
    /// Sum of dense rewards.
    pub ret: f64,
    /// Steps in the episode.
    pub length: u32,
}

/// Views of the batch after one step. Row `e` of each array belongs to env `e`.
#[derive(Debug)]
pub struct VecStep<'a> {
    /// obs: [n, 23]; for envs that finished, the first observation of the next episode.
    pub obs: &'a [f32],
    /// task_reward: [n], 0 or 1.
    pub task_reward: &'a [f32],
    /// dense_reward: [n].
    pub dense_reward: &'a [f32],
    /// terminated: [n].
    pub terminated: &'a [bool],
    /// truncated: [n].
    pub truncated: &'a [bool],
    /// final_obs: [n, 23]; meaningful only in rows where the episode ended.
    pub final_obs: &'a [f32],
    /// Episodes that ended on this step.
    pub episodes: &'a [EpisodeEnd],
}

/// Per-chunk buffers; also the combined buffers of the whole batch.
#[derive(Debug, Default)]
struct Buffers {
    obs: Vec<f32>,
    task_reward: Vec<f32>,
    dense_reward: Vec<f32>,
    terminated: Vec<bool>,
    truncated: Vec<bool>,
    final_obs: Vec<f32>,
    episodes: Vec<EpisodeEnd>,
}

impl Buffers {
    fn new(n: usize) -> Buffers {
        Buffers {
            obs: vec![0.0; n * OBS_DIM],
            task_reward: vec![0.0; n],
            dense_reward: vec![0.0; n],
            terminated: vec![false; n],
            truncated: vec![false; n],
            final_obs: vec![0.0; n * OBS_DIM],
            episodes: Vec::new(),
        }
    }

    /// Copies a chunk's rows into this batch buffer at env offset `first`.
    fn copy_from(&mut self, first: usize, c: &Buffers) {
        let k = c.task_reward.len();
        let (o, r) = (first * OBS_DIM..(first + k) * OBS_DIM, first..first + k);
        self.obs[o.clone()].copy_from_slice(&c.obs);
        self.final_obs[o].copy_from_slice(&c.final_obs);
        self.task_reward[r.clone()].copy_from_slice(&c.task_reward);
        self.dense_reward[r.clone()].copy_from_slice(&c.dense_reward);
        self.terminated[r.clone()].copy_from_slice(&c.terminated);
        self.truncated[r].copy_from_slice(&c.truncated);
        self.episodes.extend(c.episodes.iter().map(|e| EpisodeEnd { env: e.env + first, ..*e }));
    }
}

/// A contiguous slice of the batch, owned by one thread at a time.
#[derive(Debug)]
struct Chunk {
    first: usize,
    envs: Vec<ArmEnv>,
    /// Running (score, dense return) of each env's current episode.
    totals: Vec<(u32, f64)>,
    actions: Vec<f32>,
    out: Buffers,
    error: Option<EnvError>,
}

impl Chunk {
    fn reset(&mut self) {
        for (i, env) in self.envs.iter_mut().enumerate() {
            if let Err(e) = env.reset(&mut self.out.obs[i * OBS_DIM..(i + 1) * OBS_DIM]) {
                self.error = Some(e);
                return;
            }
            self.totals[i] = (0, 0.0);
        }
    }

    fn step(&mut self) {
        self.out.episodes.clear();
        for (i, env) in self.envs.iter_mut().enumerate() {
            let obs = &mut self.out.obs[i * OBS_DIM..(i + 1) * OBS_DIM];
            let res = env.step(&self.actions[i * ACT_DIM..(i + 1) * ACT_DIM], obs);
            let step = match res {
                Ok(s) => s,
                Err(e) => {
                    self.error = Some(e);
                    return;
                }
            };
            self.out.task_reward[i] = step.task_reward;
            self.out.dense_reward[i] = step.dense_reward;
            self.out.terminated[i] = step.terminated;
            self.out.truncated[i] = step.truncated;
            let total = &mut self.totals[i];
            total.0 += step.task_reward as u32;
            total.1 += step.dense_reward as f64;
            if step.done() {
                self.out.final_obs[i * OBS_DIM..(i + 1) * OBS_DIM].copy_from_slice(obs);
                self.out.episodes.push(EpisodeEnd {
                    env: i,
                    score: total.0,
                    ret: total.1,
                    length: env.t(),
                });
                *total = (0, 0.0);
                if let Err(e) = env.reset(obs) {
                    self.error = Some(e);
                    return;
                }
            }
        }
    }
}

enum Job {
    Reset(Box<Chunk>),
    Step(Box<Chunk>),
}

struct Worker {
    jobs: Arc<Mailbox<Job>>,
    done: Arc<Mailbox<Box<Chunk>>>,
    handle: Option<JoinHandle<()>>,
}

/// A batch of environments of one task, stepped in lockstep.
pub struct VecEnv {
    n: usize,
    local: Box<Chunk>,
    /// Chunks owned by workers, parked here between steps (`None` while away).
    parked: Vec<Option<Box<Chunk>>>,
    workers: Vec<Worker>,
    batch: Buffers,
}

/// Seed of env `i` of a batch seeded with `seed` (SplitMix64 of the pair).
pub fn env_seed(seed: u64, i: usize) -> u64 {
    let mut z = seed ^ (i as u64).wrapping_add(1).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl VecEnv {
    /// `n_envs` environments of `tm` on `n_threads` threads (the caller's
    /// thread included), env `i` seeded with [`env_seed`]`(seed, i)`.
    pub fn new(tm: Arc<TaskModel>, n_envs: usize, n_threads: usize, seed: u64) -> Result<VecEnv, EnvError> {
        VecEnv::with_starts(tm, n_envs, n_threads, seed, None)
    }

    /// [`VecEnv::new`], with every environment starting a fraction of its episodes from
    /// `starts` ([`ArmEnv::set_starts`]).
    pub fn with_starts(
        tm: Arc<TaskModel>,
        n_envs: usize,
        n_threads: usize,
        seed: u64,
        starts: Option<Arc<StartPool>>,
    ) -> Result<VecEnv, EnvError> {
        if n_envs == 0 || n_envs > 65_536 {
            return Err(EnvError::BadConfig(format!("env count must be 1..=65536, got {n_envs}")));
        }
        if n_threads == 0 || n_threads > 256 {
            return Err(EnvError::BadConfig(format!("thread count must be 1..=256, got {n_threads}")));
        }
        let k = n_threads.min(n_envs);
        let mut chunks = Vec::with_capacity(k);
        for c in 0..k {
            let (first, end) = (c * n_envs / k, (c + 1) * n_envs / k);
            let envs = (first..end)
                .map(|i| {
                    let mut env = ArmEnv::new(tm.clone(), env_seed(seed, i))?;
                    env.set_starts(starts.clone());
                    Ok(env)
                })
                .collect::<Result<Vec<_>, EnvError>>()?;
            let m = envs.len();
            chunks.push(Box::new(Chunk {
                first,
                envs,
                totals: vec![(0, 0.0); m],
                actions: vec![0.0; m * ACT_DIM],
                out: Buffers::new(m),
                error: None,
            }));
        }
        let local = chunks.remove(0);
        let mut workers = Vec::new();
        let mut parked = Vec::new();
        for (w, chunk) in chunks.into_iter().enumerate() {
            let jobs = Arc::new(Mailbox::default());
            let done = Arc::new(Mailbox::default());
            let (job_rx, done_tx) = (jobs.clone(), done.clone());
            let handle = std::thread::Builder::new()
                .name(format!("env-worker-{}", w + 1))
                .spawn(move || worker_loop(&job_rx, &done_tx))
                .map_err(|e| EnvError::BadConfig(format!("cannot start a worker thread: {e}")))?;
            workers.push(Worker {
                jobs,
                done,
                handle: Some(handle),
            });
            parked.push(Some(chunk));
        }
        Ok(VecEnv {
            n: n_envs,
            local,
            parked,
            workers,
            batch: Buffers::new(n_envs),
        })
    }

    /// Number of environments.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Always false: a batch has at least one env.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Number of threads stepping the batch.
    pub fn threads(&self) -> usize {
        1 + self.workers.len()
    }

    /// Resets every env; returns obs: [n, 23].
    pub fn reset(&mut self) -> Result<&[f32], EnvError> {
        self.run(Job::Reset, Chunk::reset)?;
        Ok(&self.batch.obs)
    }

    /// Steps every env with its row of `actions` ([n, 7], clipped per env to
    /// the control range). On error no env is left half-stepped by a thread
    /// that is still running: all chunks are back before this returns.
    pub fn step(&mut self, actions: &[f32]) -> Result<VecStep<'_>, EnvError> {
        if actions.len() != self.n * ACT_DIM {
            return Err(EnvError::BadAction(format!(
                "expected {} values ({} envs x {ACT_DIM}), got {}",
                self.n * ACT_DIM,
                self.n,
                actions.len()
            )));
        }
        let load = |c: &mut Chunk| {
            let m = c.envs.len();
            c.actions.copy_from_slice(&actions[c.first * ACT_DIM..(c.first + m) * ACT_DIM]);
        };
        load(&mut self.local);
        for slot in self.parked.iter_mut().flatten() {
            load(slot);
        }
        self.run(Job::Step, Chunk::step)?;
        let b = &self.batch;
        Ok(VecStep {
            obs: &b.obs,
            task_reward: &b.task_reward,
            dense_reward: &b.dense_reward,
            terminated: &b.terminated,
            truncated: &b.truncated,
            final_obs: &b.final_obs,
            episodes: &b.episodes,
        })
    }

    /// The envs of the batch, in order (for inspection and tests).
    pub fn envs(&self) -> impl Iterator<Item = &ArmEnv> {
        self.local
            .envs
            .iter()
            .chain(self.parked.iter().flatten().flat_map(|c| c.envs.iter()))
    }

    /// Sends every worker its chunk, runs chunk 0 here, gathers the results.
    fn run(&mut self, job: fn(Box<Chunk>) -> Job, local: fn(&mut Chunk)) -> Result<(), EnvError> {
        let mut lost = None;
        for (w, worker) in self.workers.iter().enumerate() {
            match self.parked[w].take() {
                Some(chunk) if worker.handle.as_ref().is_some_and(|h| !h.is_finished()) => {
                    worker.jobs.put(job(chunk));
                }
                other => {
                    self.parked[w] = other;
                    lost.get_or_insert(w + 1);
                }
            }
        }
        local(&mut self.local);
        self.batch.episodes.clear();
        let mut error = self.local.error.take();
        self.batch.copy_from(0, &self.local.out);
        for (w, worker) in self.workers.iter().enumerate() {
            if self.parked[w].is_some() {
                continue; // never sent
            }
            match worker.done.take() {
                Some(mut chunk) => {
                    if let Some(e) = chunk.error.take() {
                        error.get_or_insert(e);
                    }
                    self.batch.copy_from(chunk.first, &chunk.out);
                    self.parked[w] = Some(chunk);
                }
                None => {
                    lost.get_or_insert(w + 1);
                }
            }
        }
        if let Some(w) = lost {
            return Err(EnvError::WorkerLost(w));
        }
        error.map_or(Ok(()), Err)
    }
}

/// Closes the done mailbox when the worker exits, even by panic, so the
/// caller never waits on a dead worker.
struct CloseOnDrop<'a>(&'a Mailbox<Box<Chunk>>);

impl Drop for CloseOnDrop<'_> {
    fn drop(&mut self) {
        self.0.close();
    }
}

fn worker_loop(jobs: &Mailbox<Job>, done: &Mailbox<Box<Chunk>>) {
    let _close = CloseOnDrop(done);
    while let Some(job) = jobs.take() {
        let chunk = match job {
            Job::Reset(mut c) => {
                c.reset();
                c
            }
            Job::Step(mut c) => {
                c.step();
                c
            }
        };
        done.put(chunk);
    }
}

impl Drop for VecEnv {
    fn drop(&mut self) {
        for w in &mut self.workers {
            // Closing the job mailbox ends the worker loop.
            w.jobs.close();
            if let Some(h) = w.handle.take() {
                let _ = h.join();
            }
        }
    }
}

impl std::fmt::Debug for VecEnv {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VecEnv")
            .field("envs", &self.n)
            .field("threads", &self.threads())
            .finish()
    }
}
