//! Actors on another host: the learner and an actor run in two network
//! namespaces of this machine (`ip netns`), joined by a veth pair, so the
//! fragments and snapshots cross a real (virtual) link between two hosts
//! with their own addresses, not loopback. The namespaces are this test's
//! own and are removed afterwards. Needs root and iproute2 (CI has both;
//! setup installs iproute2).

mod common;

use std::process::{Command, Stdio};
use std::time::Duration;

/// Two namespaces with a veth link, removed on drop.
struct Hosts {
    learner: String,
    actor: String,
    /// The suffix of the namespaces' and the veth ends' names.
    id: u32,
}

fn ip(args: &[&str]) {
    let out = Command::new("ip").args(args).output().expect("run ip");
    assert!(out.status.success(), "ip {args:?}: {}", String::from_utf8_lossy(&out.stderr));
}

impl Hosts {
    fn new() -> Hosts {
        // Distinct per test of this process (they run side by side) and per process.
        static NEXT: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
        let id = (std::process::id() % 10_000) * 10 + NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let h = Hosts { learner: format!("trgl-{id}"), actor: format!("trga-{id}"), id };
        let (vl, va) = (format!("vl{id}"), format!("va{id}"));
        ip(&["netns", "add", &h.learner]);
        ip(&["netns", "add", &h.actor]);
        ip(&["link", "add", &vl, "type", "veth", "peer", "name", &va]);
        ip(&["link", "set", &vl, "netns", &h.learner]);
        ip(&["link", "set", &va, "netns", &h.actor]);
        for (ns, dev, addr) in [(&h.learner, &vl, "10.231.7.1/30"), (&h.actor, &va, "10.231.7.2/30")] {
            ip(&["-n", ns, "addr", "add", addr, "dev", dev]);
            ip(&["-n", ns, "link", "set", dev, "up"]);
            ip(&["-n", ns, "link", "set", "lo", "up"]);
        }
        h
    }

    fn exec(&self, ns: &str, args: &[&str]) -> Command {
        let mut c = Command::new("ip");
        c.args(["netns", "exec", ns, env!("CARGO_BIN_EXE_trgail")]).args(args);
        c
    }
}

impl Drop for Hosts {
    fn drop(&mut self) {
        for ns in [&self.learner, &self.actor] {
            let _ = Command::new("ip").args(["netns", "del", ns]).output();
        }
    }
}

#[test]
fn an_actor_on_another_host_trains_with_the_learner() {
    let hosts = Hosts::new();
    let dir = common::temp_dir("netns");
    let mut learner = hosts
        .exec(&hosts.learner, &["learner", "--listen", "tcp/10.231.7.1:7447", "--run", "multihost", "--task", "thrower", "--algo", "ppo"])
        .args(["--steps", "2048", "--steps-per-update", "512", "--eval-episodes", "2", "--idle-timeout", "30", "--run-dir"])
        .arg(&dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let actor = hosts
        .exec(&hosts.actor, &["actor", "--connect", "tcp/10.231.7.1:7447", "--run", "multihost", "--task", "thrower"])
        .args(["--id", "remote-0", "--envs", "4", "--fragment-steps", "32", "--learner-timeout", "2"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let status = common::wait_for(Duration::from_secs(120), "the learner", || learner.try_wait().unwrap());
    let a = actor.wait_with_output().unwrap();
    assert!(status.success(), "learner failed");
    assert!(a.status.success(), "actor: {}", String::from_utf8_lossy(&a.stderr));
    let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert!(s["version"].as_u64().unwrap() >= 4 && s["env_steps"].as_u64().unwrap() >= 2048, "{s}");
    let stats: serde_json::Value = serde_json::from_slice(&a.stdout).unwrap();
    assert!(stats["fragments"].as_u64().unwrap() >= 16, "{stats}");
}

/// A learner's host (router, learner, one local actor) and an actor's host joined by a veth
/// link: the remote actor joins late and its fragments are used; its link goes down for 15 s
/// (no process is stopped): the learner reports it gone, then, once the link is back, joined
/// again; with the local actor gone the learner goes on with the remote's fragments alone.
#[test]
fn an_actor_cut_off_for_15_s_is_reported_gone_and_rejoins_by_itself() {
    let hosts = Hosts::new();
    let dir = common::temp_dir("netns-cut");
    let log = |name: &str| std::fs::File::create(dir.join(format!("{name}.log"))).unwrap();
    let read = |name: &str| std::fs::read_to_string(dir.join(format!("{name}.log"))).unwrap_or_default();
    let spawn = |ns: &str, name: &str, args: &[&str]| {
        hosts.exec(ns, args).env("RUST_LOG", "info,zenoh=warn").stdout(log(&format!("{name}.out"))).stderr(log(name)).spawn().unwrap()
    };
    let client = ["--zenoh-mode", "client", "--connect", "tcp/10.231.7.1:7447", "--run", "cut", "--task", "pusher"];
    let mut router = spawn(&hosts.learner, "router", &["router", "--listen", "tcp/10.231.7.1:7447", "--run", "cut"]);
    let d = dir.display().to_string();
    let mut learner_args = vec!["learner", "--algo", "ppo", "--steps", "100000000", "--steps-per-update", "512"];
    learner_args.extend_from_slice(&["--eval-episodes", "2", "--idle-timeout", "60", "--run-dir", &d]);
    learner_args.extend_from_slice(&client);
    let mut learner = spawn(&hosts.learner, "learner", &learner_args);
    let actor_args = |id: &'static str| {
        let mut a = vec!["actor", "--id", id, "--envs-per-actor", "4", "--fragment-steps", "128", "--fragments-per-version", "1"];
        a.extend_from_slice(&["--learner-timeout", "60"]);
        a.extend_from_slice(&client);
        a
    };
    let mut local = spawn(&hosts.learner, "local", &actor_args("local"));
    let version = || {
        let text = std::fs::read_to_string(dir.join("metrics.csv")).unwrap_or_default();
        text.lines().skip(1).filter_map(|l| l.split(',').next()?.parse::<u64>().ok()).max().unwrap_or(0)
    };
    let bound = Duration::from_secs(60);
    common::wait_for(bound, "updates with the local actor", || (version() >= 3).then_some(()));

    // The remote actor joins late.
    let mut remote = spawn(&hosts.actor, "remote", &actor_args("remote"));
    common::wait_for(bound, "the remote actor's join", || read("learner").contains("actor joined actor=remote").then_some(()));

    // Its link goes down for 15 s.
    let dev = format!("va{}", hosts.id);
    ip(&["-n", &hosts.actor, "link", "set", &dev, "down"]);
    let t = std::time::Instant::now();
    let gone = common::wait_for(Duration::from_secs(25), "the learner to report the remote actor gone", || {
        read("learner").contains("actor left (liveliness lost); training goes on with the others actor=remote").then(|| t.elapsed())
    });
    std::thread::sleep(Duration::from_secs(15).saturating_sub(t.elapsed()));
    assert!(remote.try_wait().unwrap().is_none(), "the remote actor exited while cut off:\n{}", read("remote"));
    ip(&["-n", &hosts.actor, "link", "set", &dev, "up"]);
    let t = std::time::Instant::now();
    common::wait_for(Duration::from_secs(30), "the remote actor to rejoin", || {
        (read("learner").matches("actor joined actor=remote").count() >= 2).then_some(())
    });
    let back = t.elapsed();

    // Without the local actor, only the remote's fragments can move the learner on.
    local.kill().unwrap();
    local.wait().unwrap();
    std::thread::sleep(Duration::from_millis(500));
    let v = version();
    common::wait_for(bound, "updates from the rejoined remote actor alone", || (version() >= v + 3).then_some(()));
    eprintln!("cut: reported gone after {:.1} s; after the link came back, rejoined in {:.1} s", gone.as_secs_f64(), back.as_secs_f64());

    // SIGTERM ends the run cleanly: the learner evaluates, writes its summary, and the
    // remote actor exits 0 when it sees the run finished.
    assert!(Command::new("kill").args(["-TERM", &learner.id().to_string()]).status().unwrap().success());
    let status = common::wait_for(bound, "the learner to finish", || learner.try_wait().unwrap());
    assert!(status.success(), "learner:\n{}", read("learner"));
    let status = common::wait_for(Duration::from_secs(20), "the remote actor to exit", || remote.try_wait().unwrap());
    assert!(status.success(), "remote:\n{}", read("remote"));
    let _ = router.kill();
    let _ = router.wait();
    let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["actors_seen"], serde_json::json!(["local", "remote"]), "{s}");
    assert!(s["fragments_by_actor"]["remote"].as_u64().unwrap() >= 3, "{s}");
}
