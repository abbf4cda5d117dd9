//! `trgail bench record`: the MCAP log writer's throughput on realistic
//! rollout fragments (8 envs × 256 steps, Pusher's dimensions), against a raw
//! sequential write of the same bytes in the same run; with `--read-mb N`, also the peak
//! memory (RSS) of `trgail log info` and `trgail rescore` on a log of at least N MB, against
//! the file's size: the reader streams, so it stays far below the file.

use crate::cli::BenchRecordArgs;
use crate::record::LogWriter;
use anyhow::Context;
use rand::{Rng, SeedableRng};
use std::io::Write;
use std::time::{Duration, Instant};
use trgail_proto::{encode, Header, RolloutFragment};

/// A plausible fragment: smooth observations with noise, like a real actor's.
fn fragment(rng: &mut impl Rng, seq: u64, n_envs: u32, steps: u32) -> anyhow::Result<Vec<u8>> {
    let (obs_dim, act_dim) = (23u32, 7u32);
    let n = (n_envs * steps) as usize;
    let mut obs = Vec::with_capacity(n * obs_dim as usize);
    for t in 0..steps {
        for e in 0..n_envs {
            for d in 0..obs_dim {
                let base = ((t as f32) * 0.01 + d as f32 + e as f32 * 0.1).sin();
                obs.push(base + rng.random_range(-0.01f32..0.01));
            }
        }
    }
    let mut truncated = vec![false; n];
    let mut final_obs_index = Vec::new();
    let mut final_obs = Vec::new();
    for e in 0..n_envs as usize {
        // One episode end (time limit) per env at step 99, as Pusher's 100-step episodes do.
        if steps > 100 {
            let i = 99 * n_envs as usize + e;
            truncated[i] = true;
            final_obs_index.push(i as u32);
        }
    }
    final_obs_index.sort_unstable();
    for _ in &final_obs_index {
        final_obs.extend((0..obs_dim).map(|_| rng.random_range(-1.0f32..1.0)));
    }
    let f = RolloutFragment {
        header: Header::new("bench", "actor-0", seq),
        policy_version: seq / 4,
        n_envs,
        steps,
        obs_dim,
        act_dim,
        obs,
        action: (0..n * act_dim as usize).map(|_| rng.random_range(-2.0f32..2.0)).collect(),
        logp: (0..n).map(|_| rng.random_range(-10.0f32..0.0)).collect(),
        task_reward: vec![0.0; n],
        dense_reward: (0..n).map(|_| rng.random_range(-1.0f32..0.0)).collect(),
        terminated: vec![false; n],
        truncated,
        final_obs_index,
        final_obs,
        next_obs: (0..(n_envs * obs_dim) as usize).map(|_| rng.random_range(-1.0f32..1.0)).collect(),
    };
    Ok(encode(&f)?)
}

/// Runs the benchmark and prints the result.
pub fn run(args: &BenchRecordArgs) -> anyhow::Result<()> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let msgs: Vec<Vec<u8>> = (0..16).map(|i| fragment(&mut rng, i, 8, 256)).collect::<anyhow::Result<_>>()?;
    let dir = std::env::temp_dir().join(format!("trgail-bench-record-{}", std::process::id()));
    std::fs::create_dir_all(&dir).with_context(|| format!("create {}", dir.display()))?;
    let log_path = dir.join("bench.mcap");
    let raw_path = dir.join("bench.raw");

    // The log writer, flushing a chunk every second like the recorder.
    let mut w = LogWriter::create(&log_path)?;
    let key = "trgail/bench/rollout/actor-0";
    let start = Instant::now();
    let mut last_flush = start;
    let mut count = 0u64;
    let mut bytes = 0u64;
    let budget = Duration::from_secs_f64(args.seconds);
    while start.elapsed() < budget {
        let m = &msgs[(count % msgs.len() as u64) as usize];
        w.write_sample(key, m, trgail_proto::now_ns())?;
        count += 1;
        bytes += m.len() as u64;
        if last_flush.elapsed() >= crate::run::recorder::FLUSH_EVERY {
            w.flush()?;
            last_flush = Instant::now();
        }
    }
    w.finish()?;
    let log_s = start.elapsed().as_secs_f64();
    let file_bytes = std::fs::metadata(&log_path)?.len();

    // Raw: the same bytes, sequential write_all.
    let start = Instant::now();
    {
        let mut f = std::fs::File::create(&raw_path)?;
        for i in 0..count {
            f.write_all(&msgs[(i % msgs.len() as u64) as usize])?;
        }
        f.flush()?;
    }
    let raw_s = start.elapsed().as_secs_f64();

    let mb = bytes as f64 / 1e6;
    let mb_per_s = mb / log_s;
    let raw_mb_per_s = mb / raw_s;
    let mut out = serde_json::json!({
        "messages": count,
        "message_bytes": msgs[0].len(),
        "seconds": log_s,
        "messages_per_s": count as f64 / log_s,
        "mb_per_s": mb_per_s,
        "file_mb": file_bytes as f64 / 1e6,
        "compression": (file_bytes as f64) / (bytes as f64).max(1.0),
        "raw_seconds": raw_s,
        "raw_mb_per_s": raw_mb_per_s,
        "ratio": mb_per_s / raw_mb_per_s,
    });
    let _ = std::fs::remove_file(&log_path);
    let _ = std::fs::remove_file(&raw_path);
    if let Some(read_mb) = args.read_mb {
        out["read"] = reader_memory(&dir.join("read.mcap"), read_mb, &msgs)?;
    }
    let _ = std::fs::remove_dir_all(&dir);
    if args.json {
        super::print_json(&out)
    } else {
        println!(
            "log writer: {:.0} msg/s, {:.1} MB/s ({:.2}x of file size); raw write: {:.1} MB/s; ratio {:.2}",
            out["messages_per_s"].as_f64().unwrap_or(0.0),
            mb_per_s,
            out["compression"].as_f64().unwrap_or(0.0),
            raw_mb_per_s,
            mb_per_s / raw_mb_per_s
        );
        Ok(())
    }
}

/// Writes a log of at least `mb` MB (the fragments `msgs`, and a policy snapshot every 100 of
/// them), then runs `trgail log info` and `trgail rescore` on it as child processes and
/// reports their peak RSS against the file size.
fn reader_memory(path: &std::path::Path, mb: u64, msgs: &[Vec<u8>]) -> anyhow::Result<serde_json::Value> {
    let spec = trgail_proto::NetSpec::new(trgail_actor::OBS_DIM as u32, trgail_actor::ACT_DIM as u32);
    let ppo = trgail_learner::Ppo::new(trgail_learner::PpoConfig::default(), spec)?;
    let mut w = LogWriter::create(path)?;
    w.write_run_metadata(&crate::config::TrainConfig { algo: crate::config::Algo::Ppo, ..Default::default() })?;
    let target = mb * 1_000_000;
    let (mut i, mut t) = (0u64, trgail_proto::now_ns());
    loop {
        if i % 100 == 0 {
            let snap = ppo.snapshot(Header::new("bench", "learner", i / 100))?;
            let snap = trgail_proto::PolicySnapshot { version: i / 100, env_steps: i * 2048, ..snap };
            w.write_sample("trgail/bench/policy", &encode(&snap)?, t)?;
        }
        w.write_sample("trgail/bench/rollout/actor-0", &msgs[(i % msgs.len() as u64) as usize], t)?;
        i += 1;
        t += 1_000_000;
        if i % 64 == 0 {
            w.flush()?;
            if std::fs::metadata(path)?.len() >= target {
                break;
            }
        }
    }
    w.finish()?;
    let file_mb = std::fs::metadata(path)?.len() as f64 / 1e6;
    let exe = std::env::current_exe().context("find the trgail binary")?;
    let p = path.to_string_lossy().to_string();
    let info = peak_rss_mb(&exe, &["log", "info", "--json", &p])?;
    let rescore = peak_rss_mb(&exe, &["rescore", &p, "--every", "10", "--json"])?;
    let _ = std::fs::remove_file(path);
    Ok(serde_json::json!({
        "file_mb": file_mb,
        "messages": i,
        "log_info_peak_rss_mb": info,
        "rescore_peak_rss_mb": rescore,
        "log_info_rss_vs_file": info / file_mb,
        "rescore_rss_vs_file": rescore / file_mb,
    }))
}

/// Runs `exe args` to its end (its output discarded) and returns its peak resident set in MB.
fn peak_rss_mb(exe: &std::path::Path, args: &[&str]) -> anyhow::Result<f64> {
    let child = std::process::Command::new(exe)
        .args(args)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .with_context(|| format!("run trgail {}", args.join(" ")))?;
    let mut status = 0;
    // SAFETY: an all-zero rusage is a valid value of this plain C struct.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: waits for our own child; `status` and `usage` are valid for writes.
    let pid = unsafe { libc::wait4(child.id() as libc::pid_t, &mut status, 0, &mut usage) };
    anyhow::ensure!(pid > 0, "wait for trgail {}: {}", args.join(" "), std::io::Error::last_os_error());
    anyhow::ensure!(libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0, "trgail {} failed", args.join(" "));
    // ru_maxrss is in KiB on Linux.
    Ok(usage.ru_maxrss as f64 * 1024.0 / 1e6)
}
