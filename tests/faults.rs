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

use std::collections::BTreeMap;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const RUN: &str = "faults";

/// The run's processes, each logging to `<dir>/<name>.log`; killed when dropped.
struct Run {
    dir: PathBuf,
    router: String,
    procs: BTreeMap<String, Child>,
    config: PathBuf,
}

impl Run {
    fn new(dir: &Path) -> Run {
        let config = dir.join("run.toml");
        std::fs::write(
            &config,
            "task = \"pusher\"\nalgo = \"trgail\"\ntrajectories = 1\nsteps_per_update = 1024\n\
             envs_per_actor = 4\nfragment_steps = 128\ncheckpoint_every = 2\neval_episodes = 2\n",
        )
        .unwrap();
        let port = trgail::transport::free_port().unwrap();
        Run { dir: dir.to_path_buf(), router: format!("tcp/127.0.0.1:{port}"), procs: BTreeMap::new(), config }
    }

    /// Starts `name` as `trgail <args>` (its log appended to, so a restart keeps the first
    /// incarnation's lines).
    fn start(&mut self, name: &str, args: &[&str]) {
        let log = File::options().create(true).append(true).open(self.dir.join(format!("{name}.log"))).unwrap();
        let child = Command::new(env!("CARGO_BIN_EXE_trgail"))
            .args(args)
            .env("RUST_LOG", "info,zenoh=warn")
            .stdout(Stdio::null())
            .stderr(log)
            .spawn()
            .unwrap();
        self.procs.insert(name.to_string(), child);
    }

    /// Starts a role of the run: `trgail <role> --config run.toml` as a client of the router,
    /// plus `extra`.
    fn role(&mut self, name: &str, role: &str, extra: &[&str]) {
        let (config, router) = (self.config.display().to_string(), self.router.clone());
        let mut args = vec![role, "--config", &config, "--zenoh-mode", "client", "--connect", &router, "--run", RUN];
        args.extend_from_slice(extra);
        self.start(name, &args);
    }

    fn router(&mut self) {
        let listen = self.router.clone();
        self.start("router", &["router", "--listen", &listen, "--run", RUN]);
    }

    fn learner(&mut self, steps: u64) {
        let (d, s) = (self.dir.display().to_string(), steps.to_string());
        self.role("learner", "learner", &["--steps", &s, "--run-dir", &d, "--resume", "auto"]);
    }

    fn discriminator(&mut self) {
        let d = self.dir.display().to_string();
        self.role("discriminator", "discriminator", &["--run-dir", &d, "--resume", "auto", "--learner-timeout", "60"]);
    }

    fn actor(&mut self, id: &str) {
        self.role(id, "actor", &["--id", id, "--fragments-per-version", "1", "--learner-timeout", "60"]);
    }

    fn recorder(&mut self) {
        let (out, router) = (self.dir.join("log.mcap").display().to_string(), self.router.clone());
        let args = ["record", "--out", &out, "--learner-timeout", "60", "--zenoh-mode", "client", "--connect", &router, "--run", RUN];
        self.start("recorder", &args);
    }

    fn kill(&mut self, name: &str) {
        let mut c = self.procs.remove(name).unwrap_or_else(|| panic!("no process {name}"));
        c.kill().unwrap(); // SIGKILL
        c.wait().unwrap();
    }

    fn log(&self, name: &str) -> String {
        std::fs::read_to_string(self.dir.join(format!("{name}.log"))).unwrap_or_default()
    }

    /// metrics.csv rows as (version, disc_version), and the raw lines after the header.
    fn metrics(&self) -> (Vec<(u64, Option<u64>)>, Vec<String>) {
        let text = std::fs::read_to_string(self.dir.join("metrics.csv")).unwrap_or_default();
        let mut lines = text.lines();
        let Some(header) = lines.next() else { return (Vec::new(), Vec::new()) };
        let disc_col = header.split(',').position(|c| c == "disc_version").unwrap();
        let rows: Vec<String> = lines.map(str::to_string).collect();
        let parsed = rows
            .iter()
            .filter_map(|l| {
                let v: Vec<&str> = l.split(',').collect();
                Some((v.first()?.parse().ok()?, v.get(disc_col).and_then(|d| d.parse().ok())))
            })
            .collect();
        (parsed, rows)
    }

    fn version(&self) -> u64 {
        self.metrics().0.iter().map(|r| r.0).max().unwrap_or(0)
    }

    fn disc_version(&self) -> u64 {
        self.metrics().0.iter().filter_map(|r| r.1).max().unwrap_or(0)
    }

    /// Waits (at most `bound`) for `ok`, failing with every log if it does not come.
    fn wait(&self, bound: Duration, what: &str, mut ok: impl FnMut(&Run) -> bool) -> f64 {
        let t = Instant::now();
        while !ok(self) {
            if t.elapsed() > bound {
                let logs: String = self.procs.keys().chain(["learner".to_string()].iter()).map(|n| format!("--- {n}\n{}\n", self.log(n))).collect();
                panic!("timed out after {bound:?} waiting for {what}\n{logs}");
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        t.elapsed().as_secs_f64()
    }
}

impl Drop for Run {
    fn drop(&mut self) {
        for c in self.procs.values_mut() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

fn log_info(path: &Path) -> serde_json::Value {
    let out = common::trgail(&["log", "info", "--json", path.to_str().unwrap()]);
    assert!(out.status.success(), "log info {}: {}", path.display(), String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn every_role_is_killed_once_and_the_run_finishes() {
    let dir = common::temp_dir("faults");
    let mut run = Run::new(&dir);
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
    let d = run.disc_version();
    run.kill("discriminator");
    run.discriminator();
    let s = run.wait(bound, "disc_version to rise after the restart", |r| r.disc_version() > d);
    assert!(run.log("discriminator").contains("discriminator resumed from"), "{}", run.log("discriminator"));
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
    let pid = run.procs["learner"].id().to_string();
    let signal = |sig: &str| assert!(Command::new("kill").args([sig, &pid]).status().unwrap().success());
    let (published, ckpt) = loop {
        signal("-STOP");
        std::thread::sleep(Duration::from_millis(100));
        let (p, c) = (run.version(), ckpt_version(&run));
        if c > 0 && p > c {
            break (p, c);
        }
        signal("-CONT");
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
    let mut learner = run.procs.remove("learner").unwrap();
    let t = Instant::now();
    let status = loop {
        if let Some(s) = learner.try_wait().unwrap() {
            break s;
        }
        assert!(t.elapsed() < Duration::from_secs(120), "the learner did not finish:\n{}", run.log("learner"));
        std::thread::sleep(Duration::from_millis(100));
    };
    assert!(status.success(), "learner failed:\n{}", run.log("learner"));
    for name in ["discriminator", "expert", "recorder", "a0", "a2"] {
        let mut c = run.procs.remove(name).unwrap();
        let t = Instant::now();
        let status = loop {
            if let Some(s) = c.try_wait().unwrap() {
                break s;
            }
            assert!(t.elapsed() < Duration::from_secs(30), "{name} still running after the learner finished:\n{}", run.log(name));
            std::thread::sleep(Duration::from_millis(50));
        };
        assert!(status.success(), "{name} exited {status}:\n{}", run.log(name));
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
    let mut run = Run::new(&dir);
    run.router();
    let d = dir.display().to_string();
    run.role("learner", "learner", &["--algo", "ppo", "--steps", "50000000", "--run-dir", &d]);
    run.role("expert", "expert-stream", &["--learner-timeout", "2"]);
    run.role("a0", "actor", &["--id", "a0", "--learner-timeout", "2"]);
    run.wait(Duration::from_secs(60), "a first update", |r| r.version() >= 1);
    run.kill("learner");
    let t = Instant::now();
    for name in ["a0", "expert"] {
        let mut c = run.procs.remove(name).unwrap();
        let status = loop {
            if let Some(s) = c.try_wait().unwrap() {
                break s;
            }
            assert!(t.elapsed() < Duration::from_secs(30), "{name} still running 30 s after the learner died");
            std::thread::sleep(Duration::from_millis(50));
        };
        assert!(!status.success(), "{name} exited 0 although the learner never finished:\n{}", run.log(name));
        assert!(run.log(name).contains("without finishing the run"), "{}", run.log(name));
    }
    eprintln!("helpers exited with failure {:.1} s after the learner was killed", t.elapsed().as_secs_f64());
}
