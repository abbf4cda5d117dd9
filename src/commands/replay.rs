//! `trgail replay`: put a recorded run back onto zenoh.

use crate::cli::ReplayArgs;
use crate::record::topics::TopicFilter;
use crate::record::LogReader;
use crate::transport::Bus;
use std::collections::BTreeSet;
use std::time::{Duration, Instant};

/// Publishes the log's messages with their recorded timing scaled by `--speed`.
pub fn run(args: &ReplayArgs) -> anyhow::Result<()> {
    anyhow::ensure!(args.speed.is_finite() && args.speed >= 0.0, "--speed must be 0 (as fast as possible) or positive");
    if let Some(r) = &args.as_run {
        trgail_proto::Keys::new(r).map_err(|e| anyhow::anyhow!("invalid --as-run {r:?}: {e}"))?;
    }
    let topics = TopicFilter::parse(&args.topics)?;
    let reader = LogReader::open(&args.file)?;
    let bus = Bus::open(&args.zenoh, "replay")?;
    // Give subscribers that connect to us a moment to declare their routes.
    std::thread::sleep(Duration::from_millis(500));
    // Streamed in file order (memory: one chunk); the first selected message sets t = 0.
    let (mut published, mut skipped) = (0u64, 0u64);
    let mut t0: Option<u64> = None;
    let mut failed: Option<anyhow::Error> = None;
    let mut runs_checked = BTreeSet::new();
    let start = Instant::now();
    let end = reader.scan(|m| {
        // JSON mirrors were written by the recorder, never published: leave them out.
        let mirror = m.schema_encoding == "jsonschema" && m.topic.ends_with("/json");
        if failed.is_some() || mirror || !topics.matches(m.topic) {
            skipped += 1;
            return;
        }
        let target = retarget(m.topic, args.as_run.as_deref());
        if !args.force {
            if let Some(e) = run_of(&target).filter(|r| runs_checked.insert(r.to_string())).and_then(|r| live_learner(&bus, r)) {
                failed = Some(e);
                return;
            }
        }
        let t0 = *t0.get_or_insert(m.log_time);
        if args.speed > 0.0 {
            let due = Duration::from_secs_f64(m.log_time.saturating_sub(t0) as f64 / 1e9 / args.speed);
            if let Some(wait) = due.checked_sub(start.elapsed()) {
                std::thread::sleep(wait);
            }
        }
        match bus.put_raw(&target, m.data.to_vec()) {
            Ok(()) => published += 1,
            Err(e) => failed = Some(e),
        }
    });
    let secs = start.elapsed().as_secs_f64();
    bus.close();
    if let Some(e) = failed {
        return Err(e);
    }
    if end.truncated {
        eprintln!("warning: {} is truncated; replayed what it holds", args.file.display());
    }
    anyhow::ensure!(published > 0, "no message of {} matches --topics {:?}", args.file.display(), args.topics);
    println!("{}", serde_json::json!({ "published": published, "skipped": skipped, "seconds": secs }));
    Ok(())
}

/// The run id of a topic `trgail/<run>/...`.
fn run_of(topic: &str) -> Option<&str> {
    topic.split('/').nth(1).filter(|r| trgail_proto::validate_segment("run", r).is_ok())
}

/// An error naming the live learner of `run`, if one answers within a second.
fn live_learner(bus: &Bus, run: &str) -> Option<anyhow::Error> {
    let key = trgail_proto::Keys::new(run).ok()?.alive_role("learner").ok()?;
    let alive = bus.alive_now(&key, Duration::from_secs(1));
    let first = alive.first()?;
    Some(anyhow::anyhow!(
        "run {run} has a live learner ({first}): its actors would adopt the log's policy snapshots. \
         Replay under another run id (--as-run NEW_ID), or pass --force to publish anyway"
    ))
}

/// `trgail/<old>/rest` → `trgail/<new>/rest`.
fn retarget(topic: &str, run: Option<&str>) -> String {
    let Some(run) = run else { return topic.to_string() };
    let mut parts = topic.splitn(3, '/');
    match (parts.next(), parts.next(), parts.next()) {
        (Some(root), Some(_), Some(rest)) => format!("{root}/{run}/{rest}"),
        _ => topic.to_string(),
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn retarget_swaps_the_run() {
        assert_eq!(super::retarget("trgail/a/rollout/x", Some("b")), "trgail/b/rollout/x");
        assert_eq!(super::retarget("trgail/a/policy", None), "trgail/a/policy");
        assert_eq!(super::run_of("trgail/a/policy"), Some("a"));
        assert_eq!(super::run_of("trgail/**"), None);
    }
}
