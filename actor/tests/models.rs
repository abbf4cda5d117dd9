//! Loading models: embedded, from files, and every kind of bad model file.

use std::path::Path;
use trgail_actor::mujoco::{MjError, Model};
use trgail_actor::{EnvError, Task, TaskModel};

fn write_temp(name: &str, text: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("trgail-models-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn embedded_models_load_from_file_too() {
    for task in Task::ALL {
        let p = write_temp(&format!("{task}.xml"), task.embedded_xml());
        let tm = TaskModel::load(task, Some(&p)).unwrap();
        assert_eq!(tm.model.source(), p.display().to_string());
    }
}

#[test]
fn missing_file_is_an_io_error_naming_the_path() {
    let err = TaskModel::load(Task::Pusher, Some(Path::new("/nonexistent/arm.xml"))).unwrap_err();
    assert!(matches!(err, EnvError::MuJoCo(MjError::Io { .. })), "{err:?}");
    assert!(err.to_string().contains("/nonexistent/arm.xml"), "{err}");
}

#[test]
fn invalid_xml_carries_mujocos_message_and_the_path() {
    let p = write_temp("broken.xml", "<mujoco><worldbody><body name='a'><geom type='sphere'/></body>");
    let err = TaskModel::load(Task::Pusher, Some(&p)).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, EnvError::MuJoCo(MjError::Load { .. })), "{err:?}");
    assert!(msg.contains("broken.xml"), "{msg}");
    assert!(msg.len() > "cannot load MuJoCo model broken.xml: ".len() + 5, "{msg}");
    assert!(!msg.contains('\n'), "one line: {msg}");
    // MuJoCo's compile errors come back too (not only XML syntax).
    let bad_size = Model::from_xml_str("neg.xml", "<mujoco><worldbody><geom type='box' size='-1 1 1'/></worldbody></mujoco>");
    assert!(bad_size.is_err());
    // And the process is still fine: the next model loads.
    assert!(TaskModel::load(Task::Thrower, None).is_ok());
}

#[test]
fn missing_named_elements_are_reported_by_name() {
    let cases = [
        (Task::Pusher, "name=\"tips_arm\"", "name=\"tip_arm\"", "tips_arm"),
        (Task::Pusher, "name=\"obj_slidex\"", "name=\"obj_x\"", "obj_slidex"),
        // Renamed everywhere (joint and actuator target), so MuJoCo compiles it.
        (Task::Striker, "\"r_elbow_flex_joint\"", "\"elbow\"", "r_elbow_flex_joint"),
        (Task::Thrower, "<body name=\"ball\"", "<body name=\"sphere\"", "ball"),
    ];
    for (task, from, to, missing) in cases {
        let xml = task.embedded_xml().replace(from, to);
        assert_ne!(xml, task.embedded_xml(), "pattern {from} not in the {task} model");
        let p = write_temp(&format!("{task}-{missing}.xml"), &xml);
        let err = match TaskModel::load(task, Some(&p)) {
            Err(e) => e,
            Ok(_) => panic!("{task} without {missing} loaded"),
        };
        let msg = err.to_string();
        assert!(msg.contains(&format!("\"{missing}\"")) && msg.contains(task.name()), "{msg}");
    }
}

#[test]
fn a_model_of_another_task_is_refused() {
    // The Pusher model has no ball body with a free joint: not a Thrower model.
    let p = write_temp("pusher-as-thrower.xml", Task::Pusher.embedded_xml());
    assert!(TaskModel::load(Task::Thrower, Some(&p)).is_err());
}

/// Gymnasium's own pusher.xml (from the gymnasium wheel on PyPI, fetched by
/// `bash deploy/setup.sh test` into target/third-party/) loads as a Pusher
/// model. `TRGAIL_GYM_PUSHER_XML` points elsewhere; in CI the file must exist.
#[test]
fn gymnasium_pusher_xml_loads_as_pusher() {
    let path = std::env::var_os("TRGAIL_GYM_PUSHER_XML").map(std::path::PathBuf::from).unwrap_or_else(|| {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/third-party/gymnasium/pusher.xml")
    });
    if !path.exists() {
        assert!(std::env::var_os("CI").is_none(), "CI must provide {}", path.display());
        eprintln!("{} missing: run `bash deploy/setup.sh test` to check Gymnasium's pusher.xml", path.display());
        return;
    }
    let tm = TaskModel::load(Task::Pusher, Some(&path)).unwrap();
    assert_eq!((tm.model.nq(), tm.model.nu()), (11, 7));
    let mut env = trgail_actor::ArmEnv::new(tm, 0).unwrap();
    let mut obs = [0.0; trgail_actor::OBS_DIM];
    env.reset(&mut obs).unwrap();
    for _ in 0..100 {
        env.step(&[0.1; 7], &mut obs).unwrap();
    }
    assert!(obs.iter().all(|x| x.is_finite()));
}
