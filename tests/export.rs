//! End-to-end tests of `trgail export`: the shipped pusher demos and a
//! recorded RolloutFragment log to npz (read back with python3's stdlib,
//! and numpy when installed) and jsonl, and bad inputs.

mod common;

use common::trgail;
use std::process::Command;

use serde_json::Value;
use std::path::{Path, PathBuf};
use trgail_proto::{encode, FragmentDims, RolloutFragment};


fn export(args: &[&str]) -> Value {
    let out = trgail(args);
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    let s = String::from_utf8_lossy(&out.stdout);
    assert_eq!(s.lines().count(), 1, "one summary line: {s}");
    serde_json::from_str(s.trim()).unwrap_or_else(|e| panic!("{args:?}: not JSON: {e}: {s}"))
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("trgail-export-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn demos() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("data/demos/pusher.mcap")
}

/// Reads an .npz with python3's standard library only (zipfile, the npy
/// header, struct) and returns `{name: {"descr", "shape", "data"}}`.
const READ_NPZ: &str = r#"
import ast, json, struct, sys, zipfile, math
out = {}
with zipfile.ZipFile(sys.argv[1]) as z:
    assert z.testzip() is None
    for info in z.infolist():
        b = z.read(info.filename)
        assert b[:6] == b'\x93NUMPY' and b[6:8] == b'\x01\x00', info.filename
        hl = struct.unpack('<H', b[8:10])[0]
        assert (10 + hl) % 64 == 0 and b[10 + hl - 1:10 + hl] == b'\n'
        h = ast.literal_eval(b[10:10 + hl].decode('latin1'))
        assert h['fortran_order'] is False
        shape = tuple(h['shape'])
        n = 1
        for d in shape:
            n *= d
        body = b[10 + hl:]
        entry = {'descr': h['descr'], 'shape': list(shape)}
        if h['descr'] == '<f4':
            # Bit patterns (JSON floats would not round-trip exactly), and the sum.
            entry['data'] = list(struct.unpack('<%dI' % n, body))
            entry['sum'] = math.fsum(x for x in struct.unpack('<%df' % n, body) if not math.isnan(x))
        else:
            code = {'|b1': '?', '<u8': 'Q', '<u4': 'I'}[h['descr']]
            entry['data'] = list(struct.unpack('<%d%s' % (n, code), body))
        out[info.filename[:-4]] = entry
print(json.dumps(out))
"#;

fn read_npz(path: &Path) -> Value {
    let out = Command::new("python3")
        .arg("-c")
        .arg(READ_NPZ)
        .arg(path)
        .output()
        .expect("run python3");
    assert!(out.status.success(), "python3: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("python3 printed JSON")
}

/// np.load the archive (a ZIP64 archive of stored members) and run `checks` on it. Wherever
/// python3 exists numpy must too (`deploy/setup.sh test` installs it); set
/// TRGAIL_SKIP_NUMPY=1 to skip this check on a machine without it.
fn check_with_numpy(path: &Path, checks: &str) {
    let has_python = Command::new("python3").arg("--version").output().is_ok_and(|o| o.status.success());
    if !has_python || std::env::var_os("TRGAIL_SKIP_NUMPY").is_some() {
        eprintln!("no python3 (or TRGAIL_SKIP_NUMPY): skipping the np.load check");
        return;
    }
    let script = format!("import sys, numpy as np\nz = np.load(sys.argv[1])\n{checks}\nprint('ok')\n");
    let out = Command::new("python3").arg("-c").arg(script).arg(path).output().unwrap();
    assert!(out.status.success(), "numpy: {}", String::from_utf8_lossy(&out.stderr));
}

fn floats(v: &Value) -> Vec<f32> {
    assert_eq!(v["descr"], "<f4");
    v["data"].as_array().unwrap().iter().map(|x| f32::from_bits(x.as_u64().unwrap() as u32)).collect()
}

fn shape(v: &Value) -> Vec<u64> {
    v["shape"].as_array().unwrap().iter().map(|x| x.as_u64().unwrap()).collect()
}

#[test]
fn exports_the_pusher_demos_to_npz_and_jsonl() {
    let dir = temp_dir("demos");
    let batches = trgail::demos::read(&demos()).unwrap();
    let n: usize = batches.iter().map(|b| b.steps as usize).sum();
    let episodes: usize = batches.iter().map(|b| b.episodes()).sum();
    let score: f64 = batches.iter().flat_map(|b| b.episode_scores.iter()).map(|&s| s as f64).sum();
    assert_eq!((n, episodes), (1500, 15));

    let npz = dir.join("pusher.npz");
    let s = export(&["export", demos().to_str().unwrap(), "--format", "npz", "--out", npz.to_str().unwrap()]);
    assert_eq!(s["transitions"], 1500);
    assert_eq!(s["messages"], batches.len());
    assert_eq!(s["skipped"], 0);
    assert_eq!(s["format"], "npz");

    let z = read_npz(&npz);
    assert_eq!(shape(&z["obs"]), [1500, 23]);
    assert_eq!(shape(&z["actions"]), [1500, 7]);
    assert_eq!(shape(&z["next_obs"]), [1500, 23]);
    assert_eq!(z["obs"]["descr"], "<f4");
    assert_eq!(z["dones"]["descr"], "|b1");
    assert_eq!(z["policy_version"]["descr"], "<u8");
    let dones = z["dones"]["data"].as_array().unwrap().iter().filter(|d| d.as_bool().unwrap()).count();
    assert_eq!(dones, 15);
    let starts = z["episode_start"]["data"].as_array().unwrap().iter().filter(|d| d.as_bool().unwrap()).count();
    assert_eq!(starts, 15);
    let rewards = z["rewards"]["sum"].as_f64().unwrap();
    assert!((rewards - score).abs() < 1e-3, "rewards sum {rewards} != episode scores {score}");
    assert!(floats(&z["logp"]).iter().all(|x| x.is_nan()));

    // Row for row the demos, in order; next_obs repeats the last obs at an episode's end.
    let obs = floats(&z["obs"]);
    let next = floats(&z["next_obs"]);
    let act = floats(&z["actions"]);
    let mut row = 0;
    for b in &batches {
        for i in 0..b.steps as usize {
            assert_eq!(obs[row * 23..(row + 1) * 23].to_vec(), b.obs_at(i).unwrap());
            assert_eq!(act[row * 7..(row + 1) * 7].to_vec(), b.action_at(i).unwrap());
            let last = b.episode_starts.iter().any(|&s| s as usize == i + 1) || i + 1 == b.steps as usize;
            let want = if last { b.obs_at(i) } else { b.obs_at(i + 1) }.unwrap();
            assert_eq!(next[row * 23..(row + 1) * 23].to_vec(), want);
            row += 1;
        }
    }
    check_with_numpy(
        &npz,
        &format!(
            "assert z['obs'].shape == (1500, 23) and z['obs'].dtype == np.float32\n\
             assert z['actions'].shape == (1500, 7)\n\
             assert z['dones'].dtype == np.bool_ and int(z['dones'].sum()) == 15\n\
             assert abs(float(z['rewards'].astype(np.float64).sum()) - {score}) < 1e-3\n\
             assert z['policy_version'].dtype == np.uint64"
        ),
    );

    let jl = dir.join("pusher.jsonl");
    let s = export(&["export", demos().to_str().unwrap(), "--format", "jsonl", "--topics", "trgail/*/expert", "--out", jl.to_str().unwrap()]);
    assert_eq!(s["transitions"], 1500);
    let text = std::fs::read_to_string(&jl).unwrap();
    let lines: Vec<Value> = text.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(lines.len(), 1500);
    assert_eq!(lines[0]["obs"].as_array().unwrap().len(), 23);
    assert_eq!(lines[0]["action"].as_array().unwrap().len(), 7);
    assert_eq!(lines.iter().filter(|l| l["done"] == true).count(), 15);
    assert!(lines.iter().all(|l| l["logp"].is_null() && l["kind"] == "ExpertBatch"));
    let r: f64 = lines.iter().map(|l| l["reward"].as_f64().unwrap()).sum();
    assert!((r - score).abs() < 1e-3);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn exports_rollout_fragments_env_major_with_successor_obs() {
    let dir = temp_dir("fragments");
    let log = dir.join("run.mcap");
    let dims = FragmentDims { n_envs: 2, steps: 5, obs_dim: 23, act_dim: 7 };
    let mut rng = rand::rng();
    let frags: Vec<RolloutFragment> = (0..2).map(|_| RolloutFragment::random(&mut rng, dims)).collect();
    let mut w = trgail::record::LogWriter::create(&log).unwrap();
    for (i, f) in frags.iter().enumerate() {
        w.write_sample(&format!("trgail/r1/rollout/actor-{i}"), &encode(f).unwrap(), 1000 + i as u64).unwrap();
    }
    // Another channel type and a JSON channel, both ignored.
    w.write_sample("trgail/r1/metrics", br#"{"loss": 1.0}"#, 2000).unwrap();
    w.finish().unwrap();

    let npz = dir.join("run.npz");
    let s = export(&["export", log.to_str().unwrap(), "--format", "npz", "--topics", "trgail/*/rollout/**", "--out", npz.to_str().unwrap()]);
    assert_eq!(s["transitions"], 20);
    assert_eq!(s["messages"], 2);
    assert_eq!(s["skipped"], 0);
    let z = read_npz(&npz);
    assert_eq!(shape(&z["obs"]), [20, 23]);
    assert_eq!(shape(&z["actions"]), [20, 7]);
    let (obs, next, act) = (floats(&z["obs"]), floats(&z["next_obs"]), floats(&z["actions"]));
    let (rew, dense, logp) = (floats(&z["rewards"]), floats(&z["dense_rewards"]), floats(&z["logp"]));
    let bools = |k: &str| -> Vec<bool> { z[k]["data"].as_array().unwrap().iter().map(|x| x.as_bool().unwrap()).collect() };
    let ints = |k: &str| -> Vec<u64> { z[k]["data"].as_array().unwrap().iter().map(|x| x.as_u64().unwrap()).collect() };
    let (dones, term, trunc) = (bools("dones"), bools("terminated"), bools("truncated"));
    let (pv, src, env, ts) = (ints("policy_version"), ints("source"), ints("env"), ints("t"));
    let mut row = 0;
    for (k, f) in frags.iter().enumerate() {
        for e in 0..2 {
            for t in 0..5 {
                let i = t * 2 + e;
                assert_eq!(obs[row * 23..(row + 1) * 23], f.obs_at(t, e).unwrap()[..]);
                assert_eq!(act[row * 7..(row + 1) * 7], f.action_at(t, e).unwrap()[..]);
                assert_eq!(next[row * 23..(row + 1) * 23], f.successor_obs(t, e).unwrap()[..], "next_obs of ({t}, {e})");
                assert_eq!(rew[row], f.task_reward[i]);
                assert_eq!(dense[row], f.dense_reward[i]);
                assert_eq!(logp[row], f.logp[i]);
                assert_eq!((term[row], trunc[row]), (f.terminated[i], f.truncated[i]));
                assert_eq!(dones[row], f.terminated[i] || f.truncated[i]);
                assert_eq!((pv[row], src[row], env[row], ts[row]), (f.policy_version, k as u64, e as u64, t as u64));
                row += 1;
            }
        }
    }
    check_with_numpy(&npz, "assert z['obs'].shape == (20, 23) and z['next_obs'].shape == (20, 23)");

    let jl = dir.join("run.jsonl");
    let s = export(&["export", log.to_str().unwrap(), "--format", "jsonl", "--out", jl.to_str().unwrap()]);
    assert_eq!(s["transitions"], 20);
    let lines: Vec<Value> = std::fs::read_to_string(&jl).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(lines.len(), 20);
    assert_eq!(lines[0]["kind"], "RolloutFragment");
    assert_eq!(lines[0]["policy_version"], frags[0].policy_version);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_inputs_fail_with_one_clear_line() {
    let dir = temp_dir("bad");
    let out_path = dir.join("x.npz");
    let out = out_path.to_str().unwrap();
    let check = |args: &[&str], needle: &str| {
        let o = trgail(args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?} succeeded");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        let first = err.lines().next().unwrap_or("");
        assert!(first.starts_with("error:") && first.contains(needle), "{args:?}: {err}");
    };
    check(&["export", dir.join("missing.mcap").to_str().unwrap(), "--format", "npz", "--out", out], "cannot read");
    let not_mcap = dir.join("not.mcap");
    std::fs::write(&not_mcap, b"hello").unwrap();
    check(&["export", not_mcap.to_str().unwrap(), "--format", "npz", "--out", out], "not an MCAP file");
    check(
        &["export", demos().to_str().unwrap(), "--format", "jsonl", "--topics", "nothing/**", "--out", out],
        "no RolloutFragment or ExpertBatch transitions",
    );
    check(
        &["export", demos().to_str().unwrap(), "--format", "npz", "--topics", "trgail/*/exp*", "--out", out],
        "not a zenoh key expression",
    );
    assert!(!out_path.exists(), "no output on failure");
    let _ = std::fs::remove_dir_all(&dir);
}
