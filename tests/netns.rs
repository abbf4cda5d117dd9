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
}

fn ip(args: &[&str]) {
    let out = Command::new("ip").args(args).output().expect("run ip");
    assert!(out.status.success(), "ip {args:?}: {}", String::from_utf8_lossy(&out.stderr));
}

impl Hosts {
    fn new() -> Hosts {
        let id = std::process::id() % 100_000;
        let h = Hosts { learner: format!("trgl-{id}"), actor: format!("trga-{id}") };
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
