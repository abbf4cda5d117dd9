//! Every role's crash survived, on one run of separate processes through a zenoh router on
//! loopback (router, learner, discriminator, expert stream, recorder, actors). Faults are
//! injected one after another while the run trains; each phase has its own pass criterion
//! and time bound, and prints its recovery time:
//! 1. an actor is SIGKILLed and a new one joins: the learner logs the leave and the join;
//! 2. the discriminator is SIGKILLed and restarted with `--resume auto`: the learner's
//!    `disc_version` rises above what it was;
//! 3. the router is SIGKILLed and restarted on its port: every client reconnects and the
//!    policy version rises again;
//! 4. the recorder is SIGKILLed: `log info` reads the cut file and says it is truncated; the
//!    restarted recorder writes `log-1.mcap` beside it instead of overwriting;
//! 5. the learner is SIGKILLed after publishing past its last checkpoint and restarted with
//!    `--resume auto`: versions continue above the last published one, the actors follow,
//!    and metrics.csv keeps every earlier row.
//!
//! At the end the learner finishes its budget and every role still running exits 0.

mod common;

use common::procs::Run;
use std::path::Path;
use std::time::{Duration, Instant};

fn log_info(path: &Path) -> serde_json::Value {
    let out = common::trgail(&["log", "info", "--json", path.to_str().unwrap()]);
    assert!(out.status.success(), "log info {}: {}", path.display(), String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn every_role_is_killed_once_and_the_run_finishes() {
    let dir = common::temp_dir("faults");
    let mut run = Run::new(&dir, "faults");
    run.router();
    run.learner(50_000_000);
    run.recorder();
    run.discriminator();
    run.role("expert", "expert-stream", &["--learner-timeout", "60"]);
    run.actor("a0");
    run.actor("a1");
    let bound = Duration::from_secs(60);
    run.wait(bound, "the first updates", |r| r.version() >= 5 && r.disc_version() > 0);

    // 1. An actor dies; another joins.
    run.kill("a1");
    run.actor("a2");
    let v = run.version();
    let s = run.wait(bound, "a2's join and a1's leave", |r| {
        let l = r.log("learner");
        l.contains("actor left") && l.contains("actor=a1") && l.contains("actor joined") && l.contains("actor=a2") && r.version() >= v + 3
    });
    eprintln!("actor killed, new one joined, 3 updates later: {s:.2} s");

    // 2. The discriminator dies and resumes from its checkpoint.
    run.wait(bound, "a discriminator checkpoint", |r| r.dir.join("disc/latest/meta.json").is_file());
    run.kill("discriminator");
    // metrics.csv lags what the discriminator published by an update or so: read the version
    // the learner holds once it has updated twice more with the discriminator gone, so a rise
    // above it can only come from the restarted one.
    let v = run.version();
    run.wait(bound, "two updates without the discriminator", |r| r.version() >= v + 2);
    let d = run.disc_version();
    run.discriminator();
    let s = run.wait(bound, "the restarted discriminator's resume and disc_version to rise", |r| {
        r.log("discriminator").contains("discriminator resumed from") && r.disc_version() > d
    });
    eprintln!("discriminator killed and resumed, disc_version above {d} again: {s:.2} s");

    // 3. The router dies and comes back on the same port.
    run.kill("router");
    std::thread::sleep(Duration::from_millis(500));
    run.router();
    let v = run.version();
    let s = run.wait(bound, "updates after the router's restart", |r| r.version() >= v + 3);
    eprintln!("router restarted, 3 updates later: {s:.2} s");

    // 4. The recorder dies: its file is cut, not lost; the new one writes beside it.
    std::thread::sleep(Duration::from_millis(700)); // a chunk flush (every 500 ms)
    run.kill("recorder");
    let cut = log_info(&dir.join("log.mcap"));
    assert_eq!(cut["truncated"], true, "{cut}");
    assert!(cut["messages"].as_u64().unwrap() > 0, "{cut}");
    run.recorder();
    run.wait(bound, "the second log", |r| r.dir.join("log-1.mcap").is_file());

    // 5. The learner dies after publishing past its last checkpoint, and resumes. It is
    //    frozen (SIGSTOP) until its last published version is past the checkpoint's.
    let ckpt_version = |r: &Run| -> u64 {
        let meta = std::fs::read_to_string(r.dir.join("checkpoints/latest/meta.json")).unwrap_or_default();
        serde_json::from_str::<serde_json::Value>(&meta).ok().and_then(|m| m["version"].as_u64()).unwrap_or(0)
    };
    let (published, ckpt) = loop {
        run.signal("learner", "-STOP");
        std::thread::sleep(Duration::from_millis(100));
        let (p, c) = (run.version(), ckpt_version(&run));
        if c > 0 && p > c {
            break (p, c);
        }
        run.signal("learner", "-CONT");
        std::thread::sleep(Duration::from_millis(150));
    };
    let (_, lines_before) = run.metrics();
    run.kill("learner");
    let t = Instant::now();
    // Resume with a budget a little past what was consumed, so the run ends soon.
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("checkpoints/latest/meta.json")).unwrap()).unwrap();
    run.learner(meta["env_steps"].as_u64().unwrap() + 40_000);
    let s = run.wait(bound, "an update above the last published version", |r| r.version() > published);
    eprintln!(
        "learner killed at version {published} (checkpoint {ckpt}), resumed: first update above it {s:.2} s after the restart ({:.2} s after the kill)",
        t.elapsed().as_secs_f64()
    );
    let (rows_after, lines_after) = run.metrics();
    assert_eq!(&lines_after[..lines_before.len()], &lines_before[..], "metrics.csv lost rows on resume");
    let resumed: Vec<u64> = rows_after[lines_before.len()..].iter().map(|r| r.0).collect();
    assert!(resumed.iter().all(|&v| v > published), "no version number is used twice: {resumed:?} after {published}");

    // The end: the learner finishes, every role still running exits 0.
    run.expect_success("learner", Duration::from_secs(120));
    for name in ["discriminator", "expert", "recorder", "a0", "a2"] {
        run.expect_success(name, Duration::from_secs(30));
    }
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert!(summary["version"].as_u64().unwrap() > published, "{summary}");
    assert!(summary["versions_skipped"].as_u64().unwrap() > 0, "the resumed learner renumbered: {summary}");
    let second = log_info(&dir.join("log-1.mcap"));
    assert_eq!(second["truncated"], false, "{second}");
    assert!(second["messages"].as_u64().unwrap() > 0, "{second}");
}

/// A learner that vanishes without finishing (killed, not restarted): the helpers stop with
/// a failure exit after their learner timeout, so a restart policy (`on-failure`) brings them
/// back to wait for the next learner; a learner that finishes makes them exit 0 (above).
#[test]
fn helpers_exit_with_failure_when_the_learner_vanishes() {
    let dir = common::temp_dir("faults-vanish");
    let mut run = Run::new(&dir, "faults");
    run.router();
    let d = dir.display().to_string();
    run.role("learner", "learner", &["--algo", "ppo", "--steps", "50000000", "--run-dir", &d]);
    run.role("expert", "expert-stream", &["--learner-timeout", "2"]);
    run.role("a0", "actor", &["--id", "a0", "--learner-timeout", "2"]);
    // A helper counts the learner's leaving only once it has seen it alive (one that starts
    // first waits for a learner): kill it only once both have.
    run.wait(Duration::from_secs(60), "a first update, and both helpers seeing the learner", |r| {
        r.version() >= 1 && ["a0", "expert"].iter().all(|n| r.log(n).contains(trgail::run::LEARNER_SEEN))
    });
    run.kill("learner");
    let t = Instant::now();
    for name in ["a0", "expert"] {
        let mut c = run.procs.remove(name).unwrap();
        let status = loop {
            if let Some(s) = c.try_wait().unwrap() {
                break s;
            }
            assert!(t.elapsed() < Duration::from_secs(30), "{name} still running 30 s after the learner died:\n{}", run.log(name));
            std::thread::sleep(Duration::from_millis(50));
        };
        assert!(!status.success(), "{name} exited 0 although the learner never finished:\n{}", run.log(name));
        assert!(run.log(name).contains("without finishing the run"), "{}", run.log(name));
    }
    eprintln!("helpers exited with failure {:.1} s after the learner was killed", t.elapsed().as_secs_f64());
}
