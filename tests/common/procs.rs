//! A run of separate `trgail` processes through a router on loopback, for the end-to-end
//! tests that kill, cut off or attack its roles.

use std::collections::BTreeMap;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// The run's processes, each logging to `<dir>/<name>.log`; killed when dropped.
pub struct Run {
    /// The run directory (logs, run.toml, the learner's files).
    pub dir: PathBuf,
    /// The run id.
    pub run: String,
    /// The router's endpoint, e.g. tcp/127.0.0.1:PORT.
    pub router: String,
    /// The processes still held, by name.
    pub procs: BTreeMap<String, Child>,
    /// The run config every role reads.
    pub config: PathBuf,
    /// Flags every process gets (e.g. --tls DIR).
    pub zenoh_extra: Vec<String>,
}

impl Run {
    /// A Pusher TRGAIL run `run` in `dir`, over plain TCP.
    pub fn new(dir: &Path, run: &str) -> Run {
        Run::with_scheme(dir, run, "tcp", Vec::new())
    }

    /// As [`Run::new`], with the router on `scheme` (tcp, or quic with --tls) and `zenoh_extra` passed to
    /// every process.
    pub fn with_scheme(dir: &Path, run: &str, scheme: &str, zenoh_extra: Vec<String>) -> Run {
        let config = dir.join("run.toml");
        std::fs::write(
            &config,
            "task = \"pusher\"\nalgo = \"trgail\"\ntrajectories = 1\nsteps_per_update = 1024\n\
             envs_per_actor = 4\nfragment_steps = 128\ncheckpoint_every = 2\neval_episodes = 2\n",
        )
        .unwrap();
        let port = trgail::transport::free_port().unwrap();
        Run {
            dir: dir.to_path_buf(),
            run: run.to_string(),
            router: format!("{scheme}/127.0.0.1:{port}"),
            procs: BTreeMap::new(),
            config,
            zenoh_extra,
        }
    }

    /// Starts `name` as `trgail <args>` (its log appended to, so a restart keeps the first
    /// incarnation's lines).
    pub fn start(&mut self, name: &str, args: &[&str]) {
        let log = File::options().create(true).append(true).open(self.dir.join(format!("{name}.log"))).unwrap();
        let child = Command::new(env!("CARGO_BIN_EXE_trgail"))
            .args(args)
            .args(&self.zenoh_extra)
            .env("RUST_LOG", "info,zenoh=warn")
            .stdout(Stdio::null())
            .stderr(log)
            .spawn()
            .unwrap();
        self.procs.insert(name.to_string(), child);
    }

    /// Starts a role of the run: `trgail <role> --config run.toml` as a client of the router,
    /// plus `extra`.
    pub fn role(&mut self, name: &str, role: &str, extra: &[&str]) {
        let (config, router, run) = (self.config.display().to_string(), self.router.clone(), self.run.clone());
        let mut args = vec![role, "--config", &config, "--zenoh-mode", "client", "--connect", &router, "--run", &run];
        args.extend_from_slice(extra);
        self.start(name, &args);
    }

    /// Starts the router, plus `extra` (e.g. --acl FILE).
    pub fn router_with(&mut self, extra: &[&str]) {
        let (listen, run) = (self.router.clone(), self.run.clone());
        let mut args = vec!["router", "--listen", &listen, "--run", &run];
        args.extend_from_slice(extra);
        self.start("router", &args);
    }

    /// Starts the router.
    pub fn router(&mut self) {
        self.router_with(&[]);
    }

    pub fn learner(&mut self, steps: u64) {
        let (d, s) = (self.dir.display().to_string(), steps.to_string());
        self.role("learner", "learner", &["--steps", &s, "--run-dir", &d, "--resume", "auto"]);
    }

    pub fn discriminator(&mut self) {
        let d = self.dir.display().to_string();
        self.role("discriminator", "discriminator", &["--run-dir", &d, "--resume", "auto", "--learner-timeout", "60"]);
    }

    pub fn actor(&mut self, id: &str) {
        self.role(id, "actor", &["--id", id, "--fragments-per-version", "1", "--learner-timeout", "60"]);
    }

    pub fn recorder(&mut self) {
        let (out, router, run) = (self.dir.join("log.mcap").display().to_string(), self.router.clone(), self.run.clone());
        let args = ["record", "--out", &out, "--learner-timeout", "60", "--zenoh-mode", "client", "--connect", &router, "--run", &run];
        self.start("recorder", &args);
    }

    pub fn kill(&mut self, name: &str) {
        let mut c = self.procs.remove(name).unwrap_or_else(|| panic!("no process {name}"));
        c.kill().unwrap(); // SIGKILL
        c.wait().unwrap();
    }

    /// Waits (at most `bound`) for process `name` to exit and asserts it exited 0.
    pub fn expect_success(&mut self, name: &str, bound: Duration) {
        let mut c = self.procs.remove(name).unwrap_or_else(|| panic!("no process {name}"));
        match wait_exit(&mut c, bound) {
            Some(true) => {}
            Some(false) => panic!("{name} failed:\n{}", self.log(name)),
            None => panic!("{name} still running after {bound:?}:\n{}", self.log(name)),
        }
    }

    /// Sends `signal` (e.g. "-TERM") to process `name`.
    pub fn signal(&self, name: &str, signal: &str) {
        let pid = self.procs[name].id().to_string();
        assert!(Command::new("kill").args([signal, &pid]).status().unwrap().success(), "kill {signal} {name}");
    }

    pub fn log(&self, name: &str) -> String {
        std::fs::read_to_string(self.dir.join(format!("{name}.log"))).unwrap_or_default()
    }

    /// metrics.csv rows as (version, disc_version), and the raw lines after the header.
    pub fn metrics(&self) -> (Vec<(u64, Option<u64>)>, Vec<String>) {
        metrics(&self.dir)
    }

    pub fn version(&self) -> u64 {
        self.metrics().0.iter().map(|r| r.0).max().unwrap_or(0)
    }

    pub fn disc_version(&self) -> u64 {
        self.metrics().0.iter().filter_map(|r| r.1).max().unwrap_or(0)
    }

    /// Waits (at most `bound`) for `ok`, failing with every log if it does not come.
    pub fn wait(&self, bound: Duration, what: &str, mut ok: impl FnMut(&Run) -> bool) -> f64 {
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


/// Peak resident memory (VmHWM) of process `pid` so far, in KiB; `None` once it is gone.
pub fn peak_rss_kib(pid: u32) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// Waits (at most `bound`) for `child` to exit and returns whether it exited 0.
pub fn wait_exit(child: &mut Child, bound: Duration) -> Option<bool> {
    let t = Instant::now();
    loop {
        if let Some(s) = child.try_wait().ok()? {
            return Some(s.success());
        }
        if t.elapsed() > bound {
            return None;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// The metrics.csv of the run in `dir`: its rows as (version, disc_version), and the raw
/// lines after the header (none while the file is missing).
pub fn metrics(dir: &Path) -> (Vec<(u64, Option<u64>)>, Vec<String>) {
    let text = std::fs::read_to_string(dir.join("metrics.csv")).unwrap_or_default();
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
