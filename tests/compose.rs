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
    files: Vec<PathBuf>,
    env: Vec<(String, String)>,
}

impl Project {
    fn command(&self, args: &[&str]) -> Command {
        let cmd = compose_cmd();
        let mut c = Command::new(&cmd[0]);
        c.args(&cmd[1..]).args(["-p", &self.name]);
        for f in &self.files {
            c.arg("-f").arg(f);
        }
        c.args(args);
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

    /// Every container of the project: its service, name, exit code and restart count.
    fn exits(&self) -> Vec<Exit> {
        let ids = String::from_utf8(self.run(&["ps", "-a", "-q"]).stdout).unwrap();
        let format = r#"{{index .Config.Labels "com.docker.compose.service"}} {{.Name}} {{.State.ExitCode}} {{.RestartCount}}"#;
        ids.split_whitespace()
            .map(|id| {
                let out = Command::new("docker").args(["inspect", "-f", format, id]).output().unwrap();
                let text = String::from_utf8(out.stdout).unwrap();
                let v: Vec<&str> = text.split_whitespace().collect();
                Exit {
                    service: v[0].to_string(),
                    name: v[1].trim_start_matches('/').to_string(),
                    code: v[2].parse().unwrap(),
                    restarts: v[3].parse().unwrap(),
                }
            })
            .collect()
    }
}

/// How one container of a project ended.
#[derive(Debug)]
struct Exit {
    service: String,
    name: String,
    code: i64,
    restarts: i64,
}

impl Drop for Project {
    fn drop(&mut self) {
        let _ = self.run(&["down", "--remove-orphans", "-t", "2"]);
    }
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Builds the images once per test binary, and serializes the compose runs (two at once on
/// two cores would only slow both).
fn build_images() -> std::sync::MutexGuard<'static, ()> {
    static BUILT: std::sync::Once = std::sync::Once::new();
    static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let guard = SERIAL.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    BUILT.call_once(build_images_now);
    guard
}

fn build_images_now() {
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

/// What a test does while `up` runs, given the project and the host folder of the run's files.
type During<'a> = Box<dyn FnOnce(&Project, &Path) + 'a>;

/// What a compose run of this test is: its files, its step budget, what the test does while
/// `up` runs and the one service that must restart (exactly once).
struct Scenario<'a> {
    files: &'a [&'a str],
    steps: u64,
    during: During<'a>,
    restarted: Option<&'a str>,
}

impl<'a> Scenario<'a> {
    /// A 50k-step run of `files` that nothing disturbs.
    fn plain(files: &'a [&'a str]) -> Scenario<'a> {
        Scenario { files, steps: 50_000, during: Box::new(|_, _| {}), restarted: None }
    }
}

/// Brings the scenario up as one project of this test and waits for `up` to return (at most
/// 5 minutes); asserts every service ran and exited 0, none restarted but the scenario's
/// `restarted` (once). Returns the host folder of the run's files, `up`'s seconds and every
/// container's log.
fn compose_up(tag: &str, scenario: Scenario, services: &[&str]) -> (PathBuf, f64, String) {
    let runs = common::temp_dir(tag);
    let port = trgail::transport::free_port().unwrap();
    let project = Project {
        name: format!("trgail-test-{tag}-{}", std::process::id()),
        files: scenario.files.iter().map(|f| root().join(f)).collect(),
        env: vec![
            ("TRGAIL_STEPS".into(), scenario.steps.to_string()),
            ("TRGAIL_RUNS".into(), runs.display().to_string()),
            ("TRGAIL_PORT".into(), port.to_string()),
        ],
    };
    let _ = project.run(&["down", "--remove-orphans"]);
    let t = Instant::now();
    let mut up = project.command(&["up", "--no-color"]).stdout(Stdio::null()).stderr(Stdio::null()).spawn().unwrap();
    (scenario.during)(&project, &runs.join("compose"));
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
    eprintln!("{tag}: compose up returned after {up_s:.1} s; containers: {exits:?}");
    for s in services {
        assert!(exits.iter().any(|e| e.service == *s), "no {s} container: {exits:?}");
    }
    assert_eq!(exits.iter().filter(|e| e.service == "actor").count(), 2, "{exits:?}");
    for e in &exits {
        let expected = i64::from(scenario.restarted == Some(e.service.as_str()));
        assert_eq!((e.code, e.restarts), (0, expected), "{} exited {} after {} restarts:\n{logs}", e.name, e.code, e.restarts);
    }
    (runs.join("compose"), up_s, logs)
}

/// Waits (at most `bound`) until the run in `dir` has logged `rows` updates to metrics.csv.
fn wait_for_updates(dir: &Path, rows: usize, bound: Duration) {
    let t = Instant::now();
    let updates = || common::procs::metrics(dir).1.len();
    while updates() < rows {
        assert!(t.elapsed() < bound, "{} updates in {bound:?}", updates());
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// SIGKILLs the main process of `service`'s container from the host, as a crash would (a
/// `docker kill` counts as a manual stop, which no restart policy undoes).
fn crash(project: &Project, service: &str) {
    let ids = String::from_utf8(project.run(&["ps", "-q", service]).stdout).unwrap();
    let id = ids.split_whitespace().next().unwrap_or_else(|| panic!("no {service} container"));
    let out = Command::new("docker").args(["inspect", "-f", "{{.State.Pid}}", id]).output().unwrap();
    let pid = String::from_utf8(out.stdout).unwrap().trim().to_string();
    assert!(Command::new("kill").args(["-KILL", &pid]).status().unwrap().success(), "kill {service} (pid {pid})");
}

const SERVICES: [&str; 6] = ["router", "learner", "discriminator", "expert-stream", "recorder", "actor"];

/// The run's summary.json, after checking it trained its budget with both actors.
fn trained(dir: &Path) -> serde_json::Value {
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert!(summary["env_steps"].as_u64().unwrap() >= 50_000, "{summary}");
    assert_eq!(summary["actors_seen"].as_array().unwrap().len(), 2, "{summary}");
    summary
}

#[test]
fn compose_up_trains_and_every_service_exits_0() {
    let _serial = build_images();
    let (dir, _, _) = compose_up("compose", Scenario::plain(&["deploy/docker-compose.yml"]), &SERVICES);
    let summary = trained(&dir);
    let actors: Vec<String> = summary["actors_seen"].as_array().unwrap().iter().map(|a| a.as_str().unwrap().to_string()).collect();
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

/// The secure variant: certificates made by the `certs` service, every link mutual TLS, the
/// router enforcing deploy/secure/acl.json5; the run trains and every service exits 0.
#[test]
fn secure_compose_up_trains_over_mutual_tls() {
    let _serial = build_images();
    let files = ["deploy/docker-compose.yml", "deploy/secure/docker-compose.yml"];
    let mut services = SERVICES.to_vec();
    services.push("certs");
    let (dir, up_s, logs) = compose_up("compose-secure", Scenario::plain(&files), &services);
    assert!(logs.contains("mutual TLS with /certs, access control /etc/trgail/acl.json5"), "{logs}");
    trained(&dir);
    let certs = dir.parent().unwrap().join("certs");
    for f in ["ca.pem", "router.pem", "learner.key", "actor.pem"] {
        assert!(certs.join(f).is_file(), "{f} missing in {}", certs.display());
    }
    eprintln!("secure compose: trained 50k steps over mutual TLS in {up_s:.1} s");
}

/// The router crashes (SIGKILL) after the first updates: docker restarts it (`restart:
/// on-failure`), every role reconnects, the run trains its whole budget with both actors and
/// ends, and every service exits 0; only the router restarted, once.
#[test]
fn compose_up_survives_a_router_crash() {
    let _serial = build_images();
    let during = |project: &Project, dir: &Path| {
        wait_for_updates(dir, 3, Duration::from_secs(120));
        crash(project, "router");
        eprintln!("router killed after 3 updates");
    };
    let files = ["deploy/docker-compose.yml"];
    let scenario = Scenario { files: &files, steps: 120_000, during: Box::new(during), restarted: Some("router") };
    let (dir, up_s, logs) = compose_up("compose-router-crash", scenario, &SERVICES);
    let summary = trained(&dir);
    assert!(summary["env_steps"].as_u64().unwrap() >= 120_000, "{summary}");
    assert_eq!(logs.matches("trgail router up on").count(), 2, "the router did not come back:\n{logs}");
    eprintln!("router crash survived: 120k steps, compose up returned after {up_s:.1} s");
}
