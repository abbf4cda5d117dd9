//! The MCAP recorder over real zenoh on loopback, with real files: a live
//! learner + actor run recorded and summarized, a SIGKILLed recorder whose
//! file reads back up to its last flush, SIGTERM finishing the file, and
//! unknown / corrupt messages in a log.

mod common;

use common::{context, placement, small_config, temp_dir, wait_for};
use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use trgail::record::{self, LogReader};
use trgail::run::spawn;
use trgail::transport::{free_port, Bus, ZenohArgs};
use trgail_proto::{decode, encode, EpisodeSummary, Header, RolloutFragment};

fn log_info_json(path: &Path) -> serde_json::Value {
    let out = Command::new(env!("CARGO_BIN_EXE_trgail"))
        .args(["log", "info", "--json"])
        .arg(path)
        .output()
        .unwrap();
    assert!(out.status.success(), "log info failed: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

fn channel<'a>(info: &'a serde_json::Value, topic: &str) -> Option<&'a serde_json::Value> {
    info["channels"].as_array().unwrap().iter().find(|c| c["topic"] == topic)
}

#[test]
fn records_a_live_learner_and_actor_run() {
    let dir = temp_dir("rec-live");
    let port = free_port().unwrap();
    let run = "reclive";
    let cfg = small_config(1024);
    let ctx = context(&cfg, &dir);
    let peer = || ZenohArgs::loopback(run, None, Some(port));
    let role = ctx.learner(&ZenohArgs::loopback(run, Some(port), None), None, false).unwrap();
    // The recorder joins first, so it sees every snapshot: it is subscribed once started.
    let out = dir.join("run.mcap");
    let rec_stop = Arc::new(AtomicBool::new(false));
    let recorder = spawn("recorder", ctx.recorder(&peer(), &out).unwrap(), rec_stop.clone()).unwrap();
    std::thread::sleep(Duration::from_millis(500));
    let learner = spawn("learner", role, Arc::new(AtomicBool::new(false))).unwrap();
    let actor_stop = Arc::new(AtomicBool::new(false));
    let actor = spawn("a0", ctx.actor(&peer(), placement("a0", 1)).unwrap(), actor_stop.clone()).unwrap();
    let summary = learner.join().unwrap();
    actor_stop.store(true, Ordering::Relaxed);
    actor.join().unwrap();
    std::thread::sleep(Duration::from_millis(300));
    rec_stop.store(true, Ordering::SeqCst);
    let stats = recorder.join().unwrap();
    assert!(stats["messages"].as_u64().unwrap() > 0, "{stats}");

    let info = record::info(&out).unwrap();
    let j = info.to_json();
    assert!(!info.truncated, "{j}");
    assert_eq!(info.errors, 0, "{j}");
    let count = |t: &str| info.channels.get(t).map(|c| c.count).unwrap_or(0);
    let rollout = format!("trgail/{run}/rollout/a0");
    assert!(count(&rollout) >= 1024 / (4 * 64), "{j}");
    assert_eq!(info.channels[&rollout].schema, "trgail.RolloutFragment");
    assert_eq!(info.channels[&rollout].encoding, "trgail/1");
    assert!(count(&format!("trgail/{run}/policy")) >= 2, "{j}");
    assert_eq!(info.channels[&format!("trgail/{run}/policy")].schema, "trgail.PolicySnapshot");
    let episodes = format!("trgail/{run}/episodes/a0");
    assert!(count(&episodes) >= 1, "{j}");
    assert_eq!(count(&format!("{episodes}/json")), count(&episodes), "{j}");
    assert_eq!(info.protocol_versions.iter().copied().collect::<Vec<_>>(), vec![1]);
    let final_version = summary["version"].as_u64().unwrap();
    assert!(info.policy_versions.contains(&final_version), "{j} vs {summary}");
    assert!(info.policy_versions.len() >= 2, "{j}");
    assert!(info.end_ns.unwrap() > info.start_ns.unwrap());

    // The JSON mirror: jsonschema schema, json messages matching the binary ones.
    let (msgs, end) = LogReader::open(&out).unwrap().read_all();
    assert!(!end.truncated && end.error.is_none(), "{end:?}");
    let bin: Vec<EpisodeSummary> =
        msgs.iter().filter(|m| m.topic == episodes).map(|m| decode::<EpisodeSummary>(&m.data).unwrap()).collect();
    let mirror: Vec<serde_json::Value> = msgs
        .iter()
        .filter(|m| m.topic == format!("{episodes}/json"))
        .map(|m| {
            assert_eq!((m.schema_encoding.as_str(), m.encoding.as_str()), ("jsonschema", "json"));
            serde_json::from_slice(&m.data).unwrap()
        })
        .collect();
    assert_eq!(bin.len(), mirror.len());
    for (b, m) in bin.iter().zip(&mirror) {
        assert_eq!(m["score"], b.score);
        assert_eq!(m["policy_version"], b.policy_version);
        assert_eq!(m["sender"], "a0");
    }
    // The CLI agrees.
    let cli = log_info_json(&out);
    assert_eq!(cli["truncated"], false);
    assert_eq!(channel(&cli, &rollout).unwrap()["count"], count(&rollout));
}

fn summary(run: &str, seq: u64) -> EpisodeSummary {
    EpisodeSummary {
        header: Header::new(run, "pub", seq),
        policy_version: seq / 10,
        env: 0,
        score: 0,
        ret: -(seq as f32),
        task_return: 0.0,
        length: 100,
        success: false,
    }
}

/// Starts `trgail record` as a child connected to a publisher on `port`,
/// publishes episode summaries for `seconds`; returns the child and the count published.
fn record_child_while_publishing(run: &str, out: &Path, seconds: f64) -> (std::process::Child, u64) {
    let port = free_port().unwrap();
    let bus = Bus::open(&ZenohArgs::loopback(run, Some(port), None), "pub").unwrap();
    let key = bus.keys().episodes("pub").unwrap();
    let child = Command::new(env!("CARGO_BIN_EXE_trgail"))
        .args(["record", "--run", run, "--connect", &format!("tcp/127.0.0.1:{port}"), "--out"])
        .arg(out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let publisher = bus.publisher(&key).unwrap();
    let start = Instant::now();
    let mut seq = 0;
    while start.elapsed().as_secs_f64() < seconds {
        bus.put(&publisher, &summary(run, seq)).unwrap();
        seq += 1;
        std::thread::sleep(Duration::from_millis(5));
    }
    drop(publisher);
    bus.close();
    (child, seq)
}

/// The recovered episode summaries must be a gap-free run of sequence numbers.
fn check_contiguous(run: &str, path: &Path) -> (usize, record::ScanEnd) {
    let (msgs, end) = LogReader::open(path).unwrap().read_all();
    let key = format!("trgail/{run}/episodes/pub");
    let seqs: Vec<u64> =
        msgs.iter().filter(|m| m.topic == key).map(|m| decode::<EpisodeSummary>(&m.data).unwrap().header.seq).collect();
    for w in seqs.windows(2) {
        assert_eq!(w[1], w[0] + 1, "gap in the recovered messages");
    }
    let mirrors = msgs.iter().filter(|m| m.topic == format!("{key}/json")).count();
    assert_eq!(mirrors, seqs.len());
    (seqs.len(), end)
}

fn python_mcap_count(path: &Path) -> Option<usize> {
    let ok = Command::new("python3").args(["-c", "import mcap"]).output().ok()?.status.success();
    if !ok {
        return None;
    }
    let script = "import sys\nfrom mcap.reader import NonSeekingReader\nn=0\nwith open(sys.argv[1],'rb') as f:\n  try:\n    for _ in NonSeekingReader(f).iter_messages(log_time_order=False): n+=1\n  except Exception: pass\nprint(n)";
    let out = Command::new("python3").args(["-c", script]).arg(path).output().ok()?;
    String::from_utf8_lossy(&out.stdout).trim().parse().ok()
}

#[test]
fn sigkilled_recording_reads_back_to_its_last_flush() {
    let dir = temp_dir("rec-kill");
    let out = dir.join("killed.mcap");
    let run = "reckill";
    let (mut child, published) = record_child_while_publishing(run, &out, 2.5);
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let (n, end) = check_contiguous(run, &out);
    assert!(end.truncated, "{end:?}");
    // Started ~0.5 s in at worst, flushed every 0.5 s: most of what was published is there.
    assert!(n > 0 && (n as u64) < published, "{n} of {published}");
    assert!(n as u64 >= published / 4, "only {n} of {published} recovered");
    let info = log_info_json(&out);
    assert_eq!(info["truncated"], true, "{info}");
    assert_eq!(info["errors"], 0, "{info}");
    assert_eq!(channel(&info, &format!("trgail/{run}/episodes/pub")).unwrap()["count"], n);
    // Standard MCAP tooling, when present, recovers the same messages.
    if let Some(py) = python_mcap_count(&out) {
        assert_eq!(py, 2 * n, "python mcap NonSeekingReader");
    }
}

#[test]
fn sigterm_finishes_the_file_with_its_summary() {
    let dir = temp_dir("rec-term");
    let out = dir.join("term.mcap");
    let run = "recterm";
    let (child, published) = record_child_while_publishing(run, &out, 2.0);
    std::thread::sleep(Duration::from_millis(300));
    let st = Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap();
    assert!(st.success());
    let mut child = child;
    let status = wait_for(Duration::from_secs(20), "the recorder to exit", || child.try_wait().unwrap());
    let mut stdout = String::new();
    let mut stderr = String::new();
    use std::io::Read;
    child.stdout.take().unwrap().read_to_string(&mut stdout).unwrap();
    child.stderr.take().unwrap().read_to_string(&mut stderr).unwrap();
    assert!(status.success(), "{stderr}");
    let output_stdout = stdout;
    let stats: serde_json::Value = serde_json::from_str(&output_stdout).unwrap();
    let (n, end) = check_contiguous(run, &out);
    assert!(!end.truncated && end.error.is_none(), "{end:?}");
    assert!(LogReader::open(&out).unwrap().complete());
    assert_eq!(stats["messages"], n as u64, "{stats}");
    assert!(n as u64 >= published / 2, "{n} of {published}");
    // The summary section is there: the mcap crate's indexed reader finds it.
    let bytes = std::fs::read(&out).unwrap();
    let s = mcap::Summary::read(&bytes).unwrap().expect("a summary section");
    assert_eq!(s.stats.unwrap().message_count, 2 * n as u64);
}

#[test]
fn unknown_channels_are_skipped_and_corrupt_messages_are_errors() {
    let dir = temp_dir("rec-bad");
    let path = dir.join("mixed.mcap");
    let mut rng = rand::rng();
    let dims = trgail_proto::FragmentDims { n_envs: 2, steps: 4, obs_dim: 23, act_dim: 7 };
    let frags: Vec<Vec<u8>> = (0..5)
        .map(|i| {
            let mut f = RolloutFragment::random(&mut rng, dims);
            f.header = Header::new("mixed", "a0", i);
            f.policy_version = 10 + i;
            encode(&f).unwrap()
        })
        .collect();
    {
        let file = std::fs::File::create(&path).unwrap();
        let mut w = mcap::Writer::new(std::io::BufWriter::new(file)).unwrap();
        let fs = w.add_schema("trgail.RolloutFragment", "trgail-fields", b"{}").unwrap();
        let rollout = w.add_channel(fs, "trgail/mixed/rollout/a0", "trgail/1", &BTreeMap::new()).unwrap();
        let os = w.add_schema("foo.Bar", "ros2msg", b"int32 x").unwrap();
        let unknown = w.add_channel(os, "trgail/mixed/foreign", "cdr", &BTreeMap::new()).unwrap();
        let mut seq = 0;
        let mut put = |w: &mut mcap::Writer<_>, ch: u16, data: &[u8]| {
            seq += 1;
            let h = mcap::records::MessageHeader { channel_id: ch, sequence: seq, log_time: seq as u64 * 1000, publish_time: 0 };
            w.write_to_known_channel(&h, data).unwrap();
        };
        put(&mut w, rollout, &frags[0]);
        put(&mut w, rollout, &frags[1]);
        put(&mut w, unknown, &[1, 2, 3, 4]);
        let mut corrupt = frags[2].clone();
        corrupt.truncate(corrupt.len() / 2);
        put(&mut w, rollout, &corrupt);
        let mut garbage = frags[3].clone();
        for b in &mut garbage[8..40] {
            *b = 0xff;
        }
        put(&mut w, rollout, &garbage);
        put(&mut w, rollout, &frags[4]);
        put(&mut w, unknown, &[5, 6]);
        w.finish().unwrap();
    }
    let info = record::info(&path).unwrap();
    let j = info.to_json();
    assert!(!info.truncated, "{j}");
    assert_eq!(info.messages, 7, "{j}");
    assert_eq!(info.errors, 2, "{j}");
    let r = &info.channels["trgail/mixed/rollout/a0"];
    assert_eq!((r.count, r.errors, r.unknown), (5, 2, false), "{j}");
    let u = &info.channels["trgail/mixed/foreign"];
    assert!(u.unknown && u.count == 2, "{j}");
    assert!(info.warnings.iter().any(|w| w.contains("skipping channel trgail/mixed/foreign")), "{j}");
    assert_eq!(info.warnings.iter().filter(|w| w.contains("bad message")).count(), 2, "{j}");
    // The good fragments read back and decode, including the one after the corrupt ones.
    assert_eq!(info.policy_versions.iter().copied().collect::<Vec<_>>(), vec![10, 11, 14], "{j}");
    let (msgs, _) = LogReader::open(&path).unwrap().read_all();
    let good: Vec<_> = msgs.iter().filter_map(|m| decode::<RolloutFragment>(&m.data).ok()).map(|f| f.header.seq).collect();
    assert_eq!(good, vec![0, 1, 4]);
    // The CLI prints the warnings and still succeeds.
    let out = Command::new(env!("CARGO_BIN_EXE_trgail")).args(["log", "info"]).arg(&path).output().unwrap();
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("warning: skipping channel trgail/mixed/foreign"), "{err}");
}

#[test]
fn log_info_refuses_missing_and_non_mcap_files_in_one_line() {
    let dir = temp_dir("rec-nonmcap");
    let bogus = dir.join("not.mcap");
    std::fs::write(&bogus, b"hello, not an mcap file").unwrap();
    for (p, want) in [(dir.join("missing.mcap"), "cannot read"), (bogus, "is not an MCAP file")] {
        let out = Command::new(env!("CARGO_BIN_EXE_trgail")).args(["log", "info"]).arg(&p).output().unwrap();
        assert!(!out.status.success());
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(want), "{err}");
    }
}

/// The reader streams: `log info` and `rescore` on a 200 MB log stay far below its size in
/// memory (measured as each child process's peak RSS by `trgail bench record --read-mb`;
/// a reader that loads the file would need more than 200 MB).
#[test]
fn reading_a_large_log_takes_memory_bounded_by_a_chunk() {
    let out = Command::new(env!("CARGO_BIN_EXE_trgail"))
        .args(["bench", "record", "--seconds", "0.2", "--read-mb", "200", "--json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let r = &v["read"];
    assert!(r["file_mb"].as_f64().unwrap() >= 200.0, "{r}");
    for key in ["log_info_peak_rss_mb", "rescore_peak_rss_mb"] {
        let rss = r[key].as_f64().unwrap();
        assert!(rss > 1.0 && rss < 120.0, "{key} {rss} MB on a {} MB log: {r}", r["file_mb"]);
    }
}
