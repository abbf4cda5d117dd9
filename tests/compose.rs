//! `docker compose up` for real: `deploy/images.sh` builds the images with no registry
//! (debootstrap base, host-built binary), then deploy/docker-compose.yml runs a short run
//! with every role in its own container (router, learner, discriminator, expert stream,
//! recorder, two actors) on a private network of this test's own compose project. Needs a
//! Docker Engine with compose (`docker compose` or `docker-compose`); CI's machines have one.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// The compose command this machine has: `docker compose` (v2) if it answers, else the
/// Python `docker-compose` (v1).
fn compose_cmd() -> Vec<String> {
    let v2 = Command::new("docker").args(["compose", "version"]).output().is_ok_and(|o| o.status.success());
    if v2 {
        vec!["docker".into(), "compose".into()]
    } else {
        vec!["docker-compose".into()]
    }
}

/// One compose project of this test, taken down (containers, network) when dropped.
struct Project {
    name: String,
    file: PathBuf,
    env: Vec<(String, String)>,
}

impl Project {
    fn command(&self, args: &[&str]) -> Command {
        let cmd = compose_cmd();
        let mut c = Command::new(&cmd[0]);
        c.args(&cmd[1..]).args(["-p", &self.name, "-f"]).arg(&self.file).args(args);
        for (k, v) in &self.env {
            c.env(k, v);
        }
        c
    }

    fn run(&self, args: &[&str]) -> Output {
        self.command(args).output().expect("run compose")
    }

    fn logs(&self) -> String {
        String::from_utf8_lossy(&self.run(&["logs", "--no-color"]).stdout).into_owned()
    }

    /// `(service container name, exit code, restart count)` of every container.
    fn exits(&self) -> Vec<(String, i64, i64)> {
        let ids = String::from_utf8(self.run(&["ps", "-a", "-q"]).stdout).unwrap();
        ids.split_whitespace()
            .map(|id| {
                let out = Command::new("docker")
                    .args(["inspect", "-f", "{{.Name}} {{.State.ExitCode}} {{.RestartCount}}", id])
                    .output()
                    .unwrap();
                let text = String::from_utf8(out.stdout).unwrap();
                let v: Vec<&str> = text.split_whitespace().collect();
                (v[0].trim_start_matches('/').to_string(), v[1].parse().unwrap(), v[2].parse().unwrap())
            })
            .collect()
    }
}

impl Drop for Project {
    fn drop(&mut self) {
        let _ = self.run(&["down", "--remove-orphans", "-t", "2"]);
    }
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn build_images() {
    let t = Instant::now();
    let out = Command::new("bash")
        .arg(root().join("deploy/images.sh"))
        .env("TRGAIL_BIN", env!("CARGO_BIN_EXE_trgail"))
        .output()
        .expect("run deploy/images.sh");
    let err = String::from_utf8_lossy(&out.stderr);
    eprintln!("{err}");
    assert!(out.status.success(), "deploy/images.sh failed:\n{err}");
    eprintln!("images ready in {:.1} s", t.elapsed().as_secs_f64());
}

fn log_info(log: &Path) -> serde_json::Value {
    let out = common::trgail(&["log", "info", "--json", log.to_str().unwrap()]);
    assert!(out.status.success(), "log info: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn compose_up_trains_and_every_service_exits_0() {
    build_images();
    let runs = common::temp_dir("compose");
    let port = trgail::transport::free_port().unwrap();
    let project = Project {
        name: format!("trgail-test-{}", std::process::id()),
        file: root().join("deploy/docker-compose.yml"),
        env: vec![
            ("TRGAIL_STEPS".into(), "50000".into()),
            ("TRGAIL_RUNS".into(), runs.display().to_string()),
            ("TRGAIL_PORT".into(), port.to_string()),
        ],
    };
    let _ = project.run(&["down", "--remove-orphans"]);
    let t = Instant::now();
    let mut up = project.command(&["up", "--no-color"]).stdout(Stdio::null()).stderr(Stdio::null()).spawn().unwrap();
    let deadline = Duration::from_secs(300);
    let status = loop {
        if let Some(s) = up.try_wait().unwrap() {
            break s;
        }
        if t.elapsed() > deadline {
            let _ = up.kill();
            panic!("compose up still running after {deadline:?}:\n{}", project.logs());
        }
        std::thread::sleep(Duration::from_millis(200));
    };
    let up_s = t.elapsed().as_secs_f64();
    let logs = project.logs();
    assert!(status.success(), "compose up failed:\n{logs}");
    let exits = project.exits();
    eprintln!("compose up returned after {up_s:.1} s; containers: {exits:?}");
    let services = ["router", "learner", "discriminator", "expert-stream", "recorder", "actor"];
    for s in services {
        assert!(exits.iter().any(|(n, _, _)| n.contains(&format!("_{s}_")) || n.contains(&format!("-{s}-"))), "no {s} container: {exits:?}");
    }
    assert_eq!(exits.iter().filter(|(n, _, _)| n.contains("actor")).count(), 2, "{exits:?}");
    for (name, code, restarts) in &exits {
        assert_eq!((*code, *restarts), (0, 0), "{name} exited {code} after {restarts} restarts:\n{logs}");
    }

    let dir = runs.join("compose");
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert!(summary["env_steps"].as_u64().unwrap() >= 50_000, "{summary}");
    let actors: Vec<String> = summary["actors_seen"].as_array().unwrap().iter().map(|a| a.as_str().unwrap().to_string()).collect();
    assert_eq!(actors.len(), 2, "{summary}");
    for f in ["metrics.csv", "curve.svg", "config.toml", "checkpoints/best.safetensors", "disc/latest/meta.json"] {
        assert!(dir.join(f).exists(), "{f} missing in {}", dir.display());
    }

    // The recorder's log holds every actor's fragments and re-scores.
    let log = dir.join("log.mcap");
    let info = log_info(&log);
    let topics: Vec<&str> = info["channels"].as_array().unwrap().iter().filter_map(|c| c["topic"].as_str()).collect();
    for a in &actors {
        let key = format!("trgail/compose/rollout/{a}");
        let ch = info["channels"].as_array().unwrap().iter().find(|c| c["topic"] == key.as_str());
        assert!(ch.is_some_and(|c| c["count"].as_u64().unwrap_or(0) > 0), "no fragments of {a} in the log: {topics:?}");
    }
    assert!(topics.iter().any(|t| t.ends_with("/policy")) && topics.iter().any(|t| t.ends_with("/disc")), "{topics:?}");
    let out = common::trgail(&["rescore", log.to_str().unwrap(), "--episodes", "2", "--every", "1000", "--json"]);
    assert!(out.status.success(), "rescore: {}", String::from_utf8_lossy(&out.stderr));
    let rows: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(rows.as_array().unwrap().len() >= 2, "{rows}");
}
