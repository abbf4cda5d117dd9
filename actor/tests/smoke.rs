use trgail_actor::*;
#[test]
fn smoke() {
    for task in Task::ALL {
        let tm = TaskModel::load(task, None).unwrap();
        let mut env = ArmEnv::new(tm.clone(), 1).unwrap();
        let mut obs = [0f32; OBS_DIM];
        env.reset(&mut obs).unwrap();
        println!("{task}: nq {} nv {} nu {} obs {:?}", tm.model.nq(), tm.model.nv(), tm.model.nu(), obs);
        let mut score = 0.0; let mut ret = 0.0;
        for _ in 0..100 { let s = env.step(&[0.0; 7], &mut obs).unwrap(); score += s.task_reward; ret += s.dense_reward; }
        println!("  after 100 zero steps: score {score} ret {ret} obs {:?}", obs);
    }
}
