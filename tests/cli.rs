//! End-to-end tests of the `trgail` binary: env info, env rollout, bench env, SIGPIPE
//! handling, and every bad input giving one clear line and a non-zero exit.

mod common;

use common::trgail;

use serde_json::Value;


fn json_of(args: &[&str]) -> Value {
    let out = trgail(args);
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{args:?}: not JSON: {e}"))
}

/// A failing run: non-zero exit, a first stderr line starting with `error:`
/// that contains `needle`, and no panic or backtrace.
fn assert_clean_error(args: &[&str], needle: &str) {
    let out = trgail(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{args:?} succeeded");
    assert!(!err.contains("panicked") && !err.contains("backtrace"), "{args:?}: {err}");
    let first = err.lines().next().unwrap_or("");
    assert!(first.starts_with("error:") && first.contains(needle), "{args:?}: {err}");
}

fn temp_file(name: &str, text: &str) -> String {
    let dir = std::env::temp_dir().join(format!("trgail-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

#[test]
fn env_info_json_for_every_task() {
    for task in ["pusher", "striker", "thrower"] {
        let v = json_of(&["env", "info", "--task", task, "--json"]);
        assert_eq!(v["task"], task);
        assert_eq!(v["obs_dim"], 23);
        assert_eq!(v["act_dim"], 7);
        assert_eq!(v["episode_steps"], 100);
        assert_eq!(v["frame_skip"], 5);
        assert_eq!(v["timestep"], 0.01);
        assert_eq!(v["arm"].as_array().unwrap().len(), 7);
    }
    let text = trgail(&["env", "info", "--task", "thrower"]);
    assert!(String::from_utf8_lossy(&text.stdout).contains("r_wrist_roll_joint"));
}

#[test]
fn env_rollout_is_seeded() {
    let args = ["env", "rollout", "--task", "pusher", "--policy", "random", "--episodes", "3", "--seed", "5", "--json"];
    let a = json_of(&args);
    let eps = a["episodes"].as_array().unwrap();
    assert_eq!(eps.len(), 3);
    for e in eps {
        assert!(e["score"].as_u64().unwrap() <= 100);
        assert!(e["return"].as_f64().unwrap() < 0.0);
    }
    let mean = eps.iter().map(|e| e["score"].as_f64().unwrap()).sum::<f64>() / 3.0;
    assert_eq!(a["mean_score"].as_f64().unwrap(), mean);
    // Same seed, more threads: identical episodes.
    let mut other = args.to_vec();
    other.extend(["--threads", "2"]);
    assert_eq!(json_of(&other), a);
    let mut seed6 = args.to_vec();
    seed6[9] = "6";
    assert_ne!(json_of(&seed6)["episodes"], a["episodes"]);
    // The zero policy works on every task.
    for task in ["striker", "thrower"] {
        let v = json_of(&["env", "rollout", "--task", task, "--policy", "zero", "--episodes", "1", "--json"]);
        assert_eq!(v["episodes"].as_array().unwrap().len(), 1);
    }
}

#[test]
fn bench_env_reports_ratio_against_raw_loop() {
    let v = json_of(&["bench", "env", "--task", "pusher", "--envs", "2", "--threads", "2", "--seconds", "0.2", "--json"]);
    let env = v["env_steps_per_s"].as_f64().unwrap();
    let raw = v["raw_mj_steps_per_s"].as_f64().unwrap();
    assert_eq!(v["frame_skip"], 5);
    assert!(env > 0.0 && raw > 0.0);
    let ratio = v["ratio"].as_f64().unwrap();
    assert!((ratio - env * 5.0 / raw).abs() < 1e-9 * ratio.max(1.0));
    assert!(v["thread_scaling"].as_f64().unwrap() > 0.0);
}

/// `bench train` on a small shape: the ratio is the two rates', and `per_env_step` accounts
/// for every role against the pure loop, with the model built from those figures.
#[test]
fn bench_train_accounts_every_role_per_env_step() {
    let v = json_of(&["bench", "train", "--task", "pusher", "--seconds", "3", "--windows", "3", "--envs", "4", "--fragment-steps", "64", "--json"]);
    let (e2e, pure) = (v["env_steps_per_s"].as_f64().unwrap(), v["pure_env_steps_per_s"].as_f64().unwrap());
    assert!(e2e > 0.0 && pure > 0.0, "{v}");
    assert!((v["ratio"].as_f64().unwrap() - e2e / pure).abs() < 1e-9);
    // Three rounds (pure, end to end | end to end, pure | pure, end to end): each window's
    // rate, and its stolen share of the machine.
    let w = &v["windows"];
    for side in ["pure_env_steps_per_s", "env_steps_per_s"] {
        let rates = w[side].as_array().unwrap();
        assert!(rates.len() == 3 && rates.iter().all(|r| r.as_f64().unwrap() > 0.0), "{side}: {w}");
    }
    let steal = w["steal_share"].as_array().unwrap();
    assert_eq!(steal.len(), 6, "{v}");
    assert!(steal.iter().all(|s| s.is_null() || s.as_f64().is_some_and(|x| (0.0..=1.0).contains(&x))), "{steal:?}");
    let p = &v["per_env_step"];
    let us = |role: &str| p[role]["cpu_us"].as_f64().unwrap_or_else(|| panic!("no {role}.cpu_us: {p}"));
    let (pure_us, actors, learner, rest) = (us("pure"), us("actors"), us("learner"), p["rest_cpu_us"].as_f64().unwrap());
    assert!(pure_us > 0.0 && actors > 0.0 && learner > 0.0 && rest.is_finite(), "{p}");
    let model = p["ratio_model"].as_f64().unwrap();
    assert!((model - pure_us / (actors + learner + rest)).abs() < 1e-9 * model, "{p}");
    let roofline = p["learner_at_roofline_us"].as_f64().unwrap();
    assert!(roofline > 0.0 && roofline < learner, "the learner is never faster than its bare products: {p}");
    assert!(p["ratio_if_learner_at_roofline"].as_f64().unwrap() > model, "{p}");
    // The same products beside the pure loop's threads: a rate of their own thread's CPU
    // seconds, and the ratio the learner would give at it.
    let loaded = p["learner_at_roofline_beside_envs_us"].as_f64().unwrap();
    assert!(loaded > 0.0 && loaded.is_finite(), "{p}");
    let at_loaded = p["ratio_if_learner_at_roofline_beside_envs"].as_f64().unwrap();
    assert!((at_loaded - pure_us / (actors + loaded + rest)).abs() < 1e-9 * at_loaded, "{p}");
    // The floor: the products plus the bare loop of the element-wise work, alone and beside
    // the envs; above the products alone, and the ratio the learner would give there.
    for (floor, products, ratio) in [
        ("learner_at_floor_us", roofline, "ratio_if_learner_at_floor"),
        ("learner_at_floor_beside_envs_us", loaded, "ratio_if_learner_at_floor_beside_envs"),
    ] {
        let f = p[floor].as_f64().unwrap();
        assert!(f > products && f.is_finite(), "{floor}: {p}");
        let at = p[ratio].as_f64().unwrap();
        assert!((at - pure_us / (actors + f + rest)).abs() < 1e-9 * at, "{ratio}: {p}");
    }
    // The pure-env threads beside the learner's bare loops against the same threads alone just
    // before (the sharing factor), and the machine's ratio: both parts at what those bare
    // loops cost sharing the cores.
    let (before, beside) = (us("pure_before_learner_loops"), us("pure_beside_learner_loops"));
    assert!(before > 0.0 && beside > 0.0 && beside.is_finite(), "{p}");
    let sharing = p["env_step_sharing_factor"].as_f64().unwrap();
    assert!((sharing - beside / before).abs() < 1e-9 * sharing, "{p}");
    let floor_loaded = p["learner_at_floor_beside_envs_us"].as_f64().unwrap();
    let machine = p["ratio_machine"].as_f64().unwrap();
    assert!((machine - pure_us / (pure_us * sharing + floor_loaded + rest)).abs() < 1e-9 * machine, "{p}");
    // The learner's CPU by phase of its updates and outside them: nearly all of its CPU.
    let phases = p["learner_cpu_us_by_phase"].as_object().unwrap();
    for k in ["prep", "shuffle", "forward", "backward", "optimizer", "outside_updates"] {
        assert!(phases[k].as_f64().is_some_and(|x| x >= 0.0), "{k}: {p}");
    }
    let by_phase: f64 = phases.values().map(|x| x.as_f64().unwrap()).sum();
    assert!(by_phase <= learner * (1.0 + 1e-9) && by_phase > 0.8 * learner, "phases {by_phase} µs of the learner's {learner}: {p}");
    let r = &v["roofline"];
    assert!(r["update_fraction_of_gemm"].as_f64().is_some_and(|x| x > 0.0 && x.is_finite()), "{r}");
    for k in ["host_gemm_gflops_beside_envs", "update_fraction_of_gemm_beside_envs"] {
        assert!(r[k].as_f64().is_some_and(|x| x > 0.0 && x.is_finite()), "{k}: {r}");
    }
    assert!(r["update_gflops"].as_f64().unwrap() >= r["update_gflops_wall"].as_f64().unwrap() * 0.99, "CPU seconds never exceed wall seconds: {r}");
    // Hardware counters where the machine has them: then both sides count work.
    for role in ["pure", "actors", "learner"] {
        let c = &p[role];
        assert!(c["instructions"].is_null() || c["instructions"].as_f64().unwrap() > 0.0, "{c}");
        assert!(c["system_us"].as_f64().unwrap() >= 0.0 && c["involuntary_switches_per_1k"].as_f64().unwrap() >= 0.0, "{c}");
    }
    if let (Some(a), Some(b)) = (p["actors"]["instructions"].as_f64(), p["pure"]["instructions"].as_f64()) {
        // The same envs and inference: within a factor of 2 of each other per step.
        assert!(a / b > 0.5 && a / b < 2.0, "actors {a} against pure {b} instructions per step");
    }
}

#[test]
fn bad_inputs_give_one_clear_line() {
    assert_clean_error(&["env", "info", "--task", "walker"], "unknown task");
    assert_clean_error(&["env", "rollout", "--task", "pusher", "--episodes", "many"], "many");
    assert_clean_error(&["env", "rollout", "--task", "pusher", "--episodes", "0"], "0");
    assert_clean_error(&["env", "rollout", "--task", "pusher", "--seed", "-3"], "-3");
    assert_clean_error(&["bench", "env", "--task", "pusher", "--seconds", "nan"], "nan");
    assert_clean_error(&["bench", "env", "--task", "pusher", "--threads", "0"], "0");
    assert_clean_error(&["bench", "train", "--windows", "1"], "2..=64");
    assert_clean_error(&["env", "info", "--task", "pusher", "--model", "/no/such/file.xml"], "/no/such/file.xml");
    let broken = temp_file("broken.xml", "<mujoco><worldbody><geom type='sphere' size='x'/>");
    assert_clean_error(&["env", "info", "--task", "pusher", "--model", &broken], "broken.xml");
    let no_hand = temp_file(
        "nohand.xml",
        &trgail_actor::Task::Pusher.embedded_xml().replace("\"tips_arm\"", "\"fingertips\""),
    );
    assert_clean_error(&["env", "rollout", "--task", "pusher", "--model", &no_hand], "tips_arm");
    let not_xml = temp_file("weights.xml", "\u{0}\u{1}binary junk");
    assert_clean_error(&["env", "info", "--task", "striker", "--model", &not_xml], "weights.xml");
}

#[test]
fn train_config_file_reruns_and_bad_configs_are_refused() {
    let dir = std::env::temp_dir().join(format!("trgail-cli-cfg-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let a = dir.join("a");
    // Correlated action noise on: the flag reaches the run config and the actors act with it.
    let args = ["train", "--task", "striker", "--steps", "512", "--actors", "1", "--envs-per-actor", "2", "--noise-correlation", "0.9"];
    let out = trgail(&[&args[..], &["--fragment-steps", "64", "--eval-episodes", "1", "--no-progress", "--run-dir", a.to_str().unwrap()]].concat());
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let cfg_a = a.join("config.toml");
    let text = std::fs::read_to_string(&cfg_a).unwrap();
    assert!(text.contains("task = \"striker\"") && text.contains("[ppo]") && text.contains("noise_correlation = 0.9"), "{text}");
    // Re-run from the file; a flag overrides one value, the rest is kept.
    let b = dir.join("b");
    let out = trgail(&["train", "--config", cfg_a.to_str().unwrap(), "--seed", "3", "--no-progress", "--run-dir", b.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text_b = std::fs::read_to_string(b.join("config.toml")).unwrap();
    assert_eq!(text_b.replace("seed = 3", "seed = 0"), text);
    for f in ["summary.json", "metrics.csv", "curve.svg", "checkpoints/final.safetensors"] {
        assert!(b.join(f).exists(), "{f}");
    }
    let summary: Value = serde_json::from_slice(&std::fs::read(b.join("summary.json")).unwrap()).unwrap();
    for k in ["best_score", "final_score", "env_steps", "wall_s", "env_steps_per_s"] {
        assert!(summary[k].is_number(), "{k}: {summary}");
    }
    // The best policy is chosen between the training-best and the final one on episodes of
    // its own (other seeds than the reported evaluation's), and its reported score is its
    // reporting evaluation's.
    let sel = &summary["selection"];
    let names: Vec<&str> = sel["candidates"].as_array().unwrap().iter().map(|c| c["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["training_best", "final"], "{sel}");
    assert_eq!(sel["seed"], 2_000_003, "{sel}");
    let winner = &sel["candidates"][sel["chosen"].as_u64().unwrap() as usize];
    assert_eq!(winner["version"], summary["best_version"], "{sel}");
    assert_eq!(summary["best_score"], summary["best_eval"]["mean_score"], "{summary}");
    assert_eq!(winner["report_score"], summary["best_score"], "{sel}");
    assert_eq!(sel["candidates"][1]["report_score"], summary["final_score"], "{sel}");
    let bad = temp_file("bad.toml", "task = \"pusher\"\nlearning_rat = 3\n");
    assert_clean_error(&["train", "--config", &bad], "learning_rat");
    assert_clean_error(&["train", "--config", "/no/such/config.toml"], "/no/such/config.toml");
    let bad_task = temp_file("badtask.toml", "task = \"walker\"\n");
    assert_clean_error(&["train", "--config", &bad_task, "--no-progress"], "unknown task");
    assert_clean_error(&["train", "--steps", "0", "--no-progress"], "steps");
    assert_clean_error(&["train", "--demo-starts", "1.5", "--no-progress"], "demo_starts must be a fraction in 0..=1, got 1.5");
    assert_clean_error(&["train", "--algo", "ppo", "--demo-starts", "0.5", "--no-progress"], "demo_starts needs demonstrations: ppo uses none");
    assert_clean_error(&["train", "--noise-correlation", "1", "--no-progress"], "noise_correlation must be in [0, 1)");
    assert_clean_error(&["train", "--algo", "gail", "--disc-success-share", "0.5", "--no-progress"], "disc.success_share needs a task reward");
    assert_clean_error(&["train", "--disc-success-share", "1", "--no-progress"], "success_share 1 (0 <= x < 1)");
    assert_clean_error(&["train", "--disc-success-cells", "33", "--no-progress"], "success_cells 33 (0..=32)");
    let bad_goal = temp_file("badgoal.toml", "[disc]\nsuccess_share = 0.1\nsuccess_cells = 3\nsuccess_goal = [20, 23]\n");
    assert_clean_error(&["train", "--config", &bad_goal, "--no-progress"], "success_goal [20, 23]: the goal's columns must be below obs_dim 23");
    assert_clean_error(&["train", "--disc-ignore-obs", "20,21,30", "--no-progress"], "ignore_obs [20, 21, 30]: column 30 is not below obs_dim 23");
}

/// Every `[config KEY; default: VALUE]` in a role's `--help`.
fn help_defaults(role: &str) -> Vec<(String, String)> {
    let args: Vec<&str> = role.split(' ').chain(["--help"]).collect();
    let out = trgail(&args);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    let mut found = Vec::new();
    let mut rest = text.as_str();
    while let Some(i) = rest.find("[config ") {
        rest = &rest[i + "[config ".len()..];
        // The bracket that closes "[config": a default may be an array ("[64, 64]").
        let mut depth = 1;
        let end = rest
            .char_indices()
            .find(|&(_, c)| {
                depth += match c {
                    '[' => 1,
                    ']' => -1,
                    _ => 0,
                };
                depth == 0
            })
            .map(|(i, _)| i)
            .expect("a closed bracket");
        let (key, default) = rest[..end].split_once("; default: ").expect("key; default: value");
        found.push((key.to_string(), default.to_string()));
        rest = &rest[end..];
    }
    found
}

/// The value at a dotted key of a TOML table.
fn toml_at<'a>(table: &'a toml::Value, key: &str) -> Option<&'a toml::Value> {
    key.split('.').try_fold(table, |v, k| v.get(k))
}

/// The config.toml a `trgail train` with `args` writes (the run stopped once it has).
fn written_config(args: &[&str]) -> toml::Value {
    let dir = std::env::temp_dir().join(format!("trgail-cli-defaults-{}-{}", std::process::id(), args.join("-")));
    let _ = std::fs::remove_dir_all(&dir);
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_trgail"))
        .args(["train", "--no-progress", "--run-dir"])
        .arg(&dir)
        .args(args)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let path = dir.join("config.toml");
    let written = common::wait_for(std::time::Duration::from_secs(60), "config.toml", || {
        std::fs::read_to_string(&path).ok().filter(|t| t.contains("[ppo]"))
    });
    let _ = child.kill();
    let _ = child.wait();
    let _ = std::fs::remove_dir_all(&dir);
    toml::from_str(&written).unwrap()
}

/// Checks that `shown` (a help's default, "unset, …" for none) is `key`'s value in `written`.
fn assert_shown(written: &toml::Value, key: &str, shown: &str, what: &str) {
    match toml_at(written, key) {
        None => assert!(shown.starts_with("unset"), "{what}: {key} defaults to {shown}, the run has it unset"),
        Some(toml::Value::String(s)) => assert_eq!(shown, s, "{what}: {key}"),
        Some(v) => {
            let parsed: toml::Value = toml::from_str(&format!("x = {shown}")).unwrap_or_else(|e| panic!("{key}: {shown}: {e}"));
            assert_eq!(&parsed["x"], v, "{what}: {key}");
        }
    }
}

#[test]
fn help_defaults_are_what_a_run_uses() {
    // A default `trgail train` and a Thrower one (whose task defaults the help notes).
    let (written, thrower) = (written_config(&[]), written_config(&["--task", "thrower"]));
    let (mut checked, mut notes_checked) = (0, 0);
    for role in ["train", "learner", "discriminator", "actor", "expert-stream", "bench train"] {
        for (key, shown) in help_defaults(role) {
            checked += 1;
            // "VALUE; thrower: VALUE (ALGOS)": the global default, then each task's own.
            let mut parts = shown.split("; ");
            let global = parts.next().unwrap();
            assert_shown(&written, &key, global, &format!("{role} --help"));
            for note in parts {
                let (task, rest) = note.split_once(": ").unwrap_or_else(|| panic!("{key}: note {note:?}"));
                let (value, algos) = rest.rsplit_once(" (").unwrap_or_else(|| panic!("{key}: note {note:?}"));
                assert_eq!(task, "thrower", "{key}: a note for a task this test does not run");
                assert!(algos.contains("trgail"), "{key}: {note} (the test's run is trgail)");
                assert_shown(&thrower, &key, value, &format!("{role} --help, thrower"));
                notes_checked += 1;
            }
        }
    }
    // train alone shows every run-config flag.
    assert!(checked >= 30 + 10, "only {checked} defaults found");
    assert!(notes_checked >= 3, "only {notes_checked} task defaults found");
    assert!(help_defaults("train").iter().any(|(k, v)| k == "disc.publish_every" && v == "2"));
}

/// SIGPIPE's disposition in a running process, from /proc: whether it is ignored.
fn sigpipe_ignored(pid: u32) -> Option<bool> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let mask = status.lines().find_map(|l| l.strip_prefix("SigIgn:"))?;
    let mask = u64::from_str_radix(mask.trim(), 16).ok()?;
    Some(mask & (1 << (libc::SIGPIPE - 1)) != 0)
}

/// A role holding sockets keeps SIGPIPE ignored, so a peer closing mid-write is an EPIPE the
/// transport handles, not death (CI once saw the secure compose router killed, exit 141); a
/// printing command whose reader goes away ends quietly by SIGPIPE instead of panicking.
#[test]
fn sigpipe_is_ignored_by_network_roles_and_ends_printing_commands_quietly() {
    use std::os::unix::process::ExitStatusExt;
    use std::process::{Command, Stdio};
    let port = trgail::transport::free_port().unwrap();
    let mut router = Command::new(env!("CARGO_BIN_EXE_trgail"))
        .args(["router", "--listen", &format!("tcp/127.0.0.1:{port}"), "--run", "sigpipe"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // The child starts with SIGPIPE at its default (std resets it on spawn); main ignores it.
    let pid = router.id();
    let ignored = std::time::Instant::now();
    while sigpipe_ignored(pid) != Some(true) && ignored.elapsed() < std::time::Duration::from_secs(20) {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let seen = sigpipe_ignored(pid);
    let _ = router.kill();
    let _ = router.wait();
    assert_eq!(seen, Some(true), "the router does not ignore SIGPIPE");

    let mut info = Command::new(env!("CARGO_BIN_EXE_trgail"))
        .args(["env", "info", "--task", "thrower", "--json"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(info.stdout.take());
    let out = info.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "env info on a closed pipe: {err}");
    assert_eq!(out.status.signal(), Some(libc::SIGPIPE), "{:?}: {err}", out.status);
}
