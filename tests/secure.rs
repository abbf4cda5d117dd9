//! Security of a run across machines, on loopback: mutual TLS with `trgail certs`, the
//! router's access control (deploy/secure/acl.json5), refused connections, and a flood of
//! garbage. Each test has its own router, certificates and time bounds.

mod common;

use common::procs::{peak_rss_kib, Run};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use trgail::transport::{Bus, LatestSlot, ZenohArgs};
use trgail_proto::{encode, PolicySnapshot};

/// The access-control policy the project ships.
fn acl() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("deploy/secure/acl.json5").display().to_string()
}

/// `trgail certs --out <dir>/<name>`.
fn certs(dir: &Path, name: &str) -> PathBuf {
    let out = dir.join(name);
    let o = common::trgail(&["certs", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "certs: {}", String::from_utf8_lossy(&o.stderr));
    out
}

/// A client session of `run` through its router, presenting `identity`'s certificate.
fn client(run: &Run, certs: &Path, identity: &str) -> Bus {
    let args = ZenohArgs {
        mode: Some("client".into()),
        connect: vec![run.router.clone()],
        tls: Some(certs.to_path_buf()),
        tls_identity: Some(identity.into()),
        run: run.run.clone(),
        ..ZenohArgs::default()
    };
    Bus::open_as(&args, identity, "intruder").unwrap()
}

/// The live policy snapshot, renumbered to `version`.
fn forged_policy(bus: &Bus, version: u64) -> Vec<u8> {
    let key = bus.keys().policy();
    let mut snap = common::wait_for(Duration::from_secs(10), "the live policy snapshot", || {
        bus.fetch_latest::<PolicySnapshot>(&key, Duration::from_secs(1)).and_then(Result::ok)
    });
    snap.version = version;
    encode(&snap).unwrap()
}

const FORGED_VERSION: u64 = 1_000_000;

/// Starts the router (with `router_extra`), a learner with a budget it never reaches (the
/// tests end it with SIGTERM), the discriminator, the expert stream, the recorder and actors
/// a0 and a1.
fn start_every_role(run: &mut Run, router_extra: &[&str]) {
    run.router_with(router_extra);
    run.learner(50_000_000);
    run.discriminator();
    run.role("expert", "expert-stream", &["--learner-timeout", "60"]);
    run.recorder();
    run.actor("a0");
    run.actor("a1");
}

/// A run over mutual TLS with the router's access control trains; a peer holding an actor's
/// certificate forges a policy snapshot (version 10^6), serves it to late joiners and says
/// the run is finished: no actor adopts it, no helper stops, training goes on, a late actor
/// joins with the real policy. The same snapshot sent with the learner's certificate is
/// adopted, so it is the access control that refused it. The run then finishes and every
/// role exits 0.
#[test]
fn a_run_over_mutual_tls_trains_and_only_the_learner_may_publish_a_policy() {
    let dir = common::temp_dir("secure-acl");
    let certs = certs(&dir, "certs");
    let tls = vec!["--tls".to_string(), certs.display().to_string()];
    let mut run = Run::with_scheme(&dir, "secure", "quic", tls);
    start_every_role(&mut run, &["--acl", &acl()]);
    let bound = Duration::from_secs(60);
    let s = run.wait(bound, "updates over mutual TLS", |r| r.version() >= 5 && r.disc_version() > 0);
    eprintln!("mutual TLS: 5 updates with the discriminator's reward after {s:.1} s");

    // An actor's certificate: a forged snapshot, a queryable serving it, a false "finished".
    let intruder = client(&run, &certs, "actor");
    let forged = forged_policy(&intruder, FORGED_VERSION);
    let key = intruder.keys().policy();
    let slot = LatestSlot::default();
    *slot.lock().unwrap() = Some(std::sync::Arc::new(forged.clone()));
    let _queryable = intruder.serve_latest(&key, slot).unwrap();
    let status = intruder.keys().status("learner").unwrap();
    let t = Instant::now();
    while t.elapsed() < Duration::from_secs(3) {
        intruder.put_raw(&key, forged.clone()).unwrap();
        intruder.put_raw(&status, br#"{"state":"finished","version":1,"env_steps":1}"#.to_vec()).unwrap();
        std::thread::sleep(Duration::from_millis(100));
    }
    run.actor("a2");
    let v = run.version();
    run.wait(bound, "a late actor's join and 5 more updates", |r| {
        r.version() >= v + 5 && r.log("learner").contains("actor=a2")
    });
    assert!(run.version() < FORGED_VERSION, "the forged version was adopted: {}", run.version());
    assert!(!run.log("learner").contains("above this learner's"), "{}", run.log("learner"));
    for name in ["discriminator", "expert", "recorder", "a0", "a1", "a2"] {
        let exited = run.procs.get_mut(name).unwrap().try_wait().unwrap();
        assert!(exited.is_none(), "{name} stopped on the forged status: {exited:?}\n{}", run.log(name));
    }
    intruder.close();

    // The learner's certificate may: the actors adopt it and the learner renumbers above it.
    let learner_cert = client(&run, &certs, "learner");
    let forged = forged_policy(&learner_cert, FORGED_VERSION);
    learner_cert.put_raw(&learner_cert.keys().policy(), forged).unwrap();
    run.wait(bound, "the learner's certificate to be obeyed", |r| r.version() > FORGED_VERSION);
    learner_cert.close();

    run.signal("learner", "-TERM");
    run.expect_success("learner", Duration::from_secs(60));
    for name in ["discriminator", "expert", "recorder", "a0", "a1", "a2"] {
        run.expect_success(name, Duration::from_secs(30));
    }
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let actors = summary["actors_seen"].as_array().unwrap();
    assert_eq!(actors.len(), 3, "{summary}");
}

/// `trgail record` as a client of `router` for a second, with a 3 s connect timeout.
fn recorder_args(dir: &Path, router: &str, extra: &[&str]) -> Vec<String> {
    let out = dir.join("probe.mcap").display().to_string();
    let mut v: Vec<String> = ["record", "--out", &out, "--zenoh-mode", "client", "--connect", router]
        .iter()
        .chain(&["--connect-timeout", "3", "--run", "refused", "--seconds", "1"])
        .map(|s| s.to_string())
        .collect();
    v.extend(extra.iter().map(|s| s.to_string()));
    v
}

/// Runs `trgail <args>`: (success, stderr, seconds).
fn probe(args: &[String]) -> (bool, String, f64) {
    let t = Instant::now();
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = common::trgail(&refs);
    (o.status.success(), String::from_utf8_lossy(&o.stderr).into_owned(), t.elapsed().as_secs_f64())
}

/// A client that may not join: its session does not open, with a clear error, within its
/// connect timeout (3 s) plus start-up; the bound is 20 s.
fn refused(args: &[String], what: &str) {
    let (ok, err, secs) = probe(args);
    assert!(!ok, "{what}: the client got in:\n{err}");
    assert!(secs < 20.0, "{what}: refused only after {secs:.1} s");
    assert!(err.contains("cannot open a zenoh session"), "{what}: unclear error:\n{err}");
    eprintln!("{what}: refused after {secs:.1} s: {}", err.lines().last().unwrap_or_default());
}

/// A TLS router (quic/) refuses a client with no certificate, one whose certificate another
/// CA signed, and plain TCP on its port; the CLI refuses a quic/ endpoint without
/// certificates, and a tls/ endpoint (zenoh's unsound TLS-over-TCP link) with them, naming
/// the fix; the same client with the run's certificates gets in.
#[test]
fn clients_without_the_runs_certificates_are_refused() {
    let dir = common::temp_dir("secure-refused");
    let ours = certs(&dir, "ours");
    let foreign = certs(&dir, "foreign");
    let mut run = Run::with_scheme(&dir, "refused", "quic", vec!["--tls".into(), ours.display().to_string()]);
    run.router();
    std::thread::sleep(Duration::from_millis(500));
    let router = run.router.clone();

    // The CA but no certificate of its own: the router's mutual TLS refuses it.
    let no_cert = dir.join("no-cert.json5");
    let ca = std::fs::canonicalize(ours.join("ca.pem")).unwrap();
    std::fs::write(&no_cert, format!(r#"{{ transport: {{ link: {{ tls: {{ root_ca_certificate: "{}" }} }} }} }}"#, ca.display())).unwrap();
    refused(&recorder_args(&dir, &router, &["--zenoh-config", no_cert.to_str().unwrap()]), "no client certificate");
    refused(&recorder_args(&dir, &router, &["--tls", foreign.to_str().unwrap()]), "a foreign CA");
    refused(&recorder_args(&dir, &router.replacen("quic/", "tcp/", 1), &[]), "plain tcp/ to a TLS router");
    let (ok, err, _) = probe(&recorder_args(&dir, &router, &[]));
    assert!(!ok && err.contains("pass --tls DIR"), "a quic/ endpoint without --tls:\n{err}");
    let tcp_tls = router.replacen("quic/", "tls/", 1);
    let (ok, err, _) = probe(&recorder_args(&dir, &tcp_tls, &["--tls", ours.to_str().unwrap()]));
    assert!(!ok && err.contains("zenoh#2557") && err.contains(&router), "a tls/ endpoint with --tls:\n{err}");
    let (ok, err, _) = probe(&recorder_args(&dir, &router, &["--tls", ours.to_str().unwrap()]));
    assert!(ok, "our own recorder was refused:\n{err}");
}

/// Garbage on every key of a live run for 20 s: random bytes, another protocol version, cut
/// snapshots, 8 MiB payloads, from a thousand sources. Training goes on, every role logs at
/// most 30 warnings meanwhile, no role's peak memory passes 256 MiB, and the run ends cleanly.
#[test]
fn a_flood_of_garbage_leaves_the_run_and_its_logs_intact() {
    let dir = common::temp_dir("secure-flood");
    let mut run = Run::new(&dir, "flood");
    start_every_role(&mut run, &[]);
    let bound = Duration::from_secs(60);
    run.wait(bound, "the first updates", |r| r.version() >= 3 && r.disc_version() > 0);
    let lines_before: BTreeMap<String, usize> = run.procs.keys().map(|n| (n.clone(), run.log(n).lines().count())).collect();

    let args = ZenohArgs { mode: Some("client".into()), connect: vec![run.router.clone()], run: "flood".into(), ..ZenohArgs::default() };
    let flood = Bus::open(&args, "flood").unwrap();
    let keys = flood.keys().clone();
    let snapshot = forged_policy(&flood, 7);
    let mut rng_state = 0x9E37_79B9_7F4A_7C15u64;
    let mut next = move || {
        rng_state ^= rng_state << 13;
        rng_state ^= rng_state >> 7;
        rng_state ^= rng_state << 17;
        rng_state
    };
    let big = vec![0xA5u8; 8 << 20];
    let v0 = run.version();
    let (t, mut sent, mut bytes) = (Instant::now(), 0u64, 0u64);
    let mut peak: BTreeMap<String, u64> = BTreeMap::new();
    while t.elapsed() < Duration::from_secs(20) {
        let source = format!("src-{}", next() % 1000);
        let key = match next() % 8 {
            0 => keys.rollout(&source).unwrap(),
            1 => keys.episodes(&source).unwrap(),
            2 => keys.policy(),
            3 => keys.disc(),
            4 => keys.expert(),
            5 => keys.metrics("learner").unwrap(),
            6 => keys.status("learner").unwrap(),
            _ => keys.rollout("evil").unwrap(),
        };
        let payload = match next() % 50 {
            _ if sent % 500 == 0 => big.clone(),
            0..=15 => snapshot[..(next() as usize % snapshot.len())].to_vec(),
            16..=25 => {
                let mut b = snapshot.clone();
                b[4] ^= 0x7F; // another protocol version
                b
            }
            _ => (0..(next() % 2048)).map(|_| next() as u8).collect(),
        };
        bytes += payload.len() as u64;
        flood.put_raw(&key, payload).unwrap();
        sent += 1;
        if sent.is_multiple_of(200) {
            for (name, c) in &run.procs {
                if let Some(kib) = peak_rss_kib(c.id()) {
                    peak.insert(name.clone(), kib);
                }
            }
        }
        std::thread::sleep(Duration::from_micros(500));
    }
    flood.close();
    eprintln!("flood: {sent} messages, {:.0} MiB in {:.1} s", bytes as f64 / 1048576.0, t.elapsed().as_secs_f64());
    let v1 = run.version();
    assert!(v1 > v0, "no update during the flood: {v0} → {v1}");
    run.wait(bound, "3 updates after the flood", |r| r.version() >= v1 + 3);
    for (name, c) in &run.procs {
        if let Some(kib) = peak_rss_kib(c.id()) {
            peak.insert(name.clone(), kib);
        }
    }
    run.signal("learner", "-TERM");
    run.expect_success("learner", Duration::from_secs(60));
    for name in ["discriminator", "expert", "recorder", "a0", "a1"] {
        run.expect_success(name, Duration::from_secs(30));
    }
    for (name, before) in &lines_before {
        let log = run.log(name);
        let about: Vec<&str> = log.lines().skip(*before).filter(|l| l.contains("WARN")).collect();
        eprintln!("{name}: {} warnings, peak RSS {} MiB", about.len(), peak.get(name).copied().unwrap_or(0) / 1024);
        assert!(about.len() <= 30, "{name} logged {} lines about the flood:\n{}", about.len(), about.join("\n"));
        let kib = peak.get(name).copied().unwrap_or(0);
        assert!(kib < 256 * 1024, "{name} peaked at {} MiB", kib / 1024);
    }
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let rejected: u64 = summary["rejected"].as_object().unwrap().values().filter_map(|v| v.as_u64()).sum();
    assert!(rejected > 100, "the learner counted the garbage: {summary}");
}
