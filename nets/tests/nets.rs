//! The networks as an actor sees them: snapshots load into an `InferencePolicy` that agrees
//! with the candle `PolicyNet` the learner trains, and any malformed snapshot is a typed error.

use candle_core::{DType, Device, Tensor};
use candle_nn::VarMap;
use proptest::prelude::*;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use trgail_nets::{
    gaussian_log_prob, random_policy_snapshot, random_policy_weights, tensors_to_bytes,
    varmap_to_bytes, InferencePolicy, NetError, PolicyNet,
};
use trgail_proto::{decode, encode, NetSpec, ObsNormState, PolicySnapshot};

fn obs_batch(rng: &mut StdRng, n: usize, dim: usize) -> Vec<f32> {
    (0..n * dim).map(|_| rng.random_range(-6.0..6.0)).collect()
}

/// Mean and log-prob of `actions` by the candle network, on the policy's own normalization.
fn reference(p: &InferencePolicy, obs: &[f32], actions: &[f32], n: usize) -> (Vec<f32>, Vec<f32>) {
    let spec = p.spec();
    let norm = p.normalizer().normalized(obs);
    let x = Tensor::from_vec(norm, (n, spec.obs_dim as usize), &Device::Cpu).unwrap();
    let a = Tensor::from_slice(actions, (n, spec.act_dim as usize), &Device::Cpu).unwrap();
    let mean = p.net().mean(&x).unwrap();
    let lp = gaussian_log_prob(&mean, p.net().log_std(), &a).unwrap();
    (
        mean.flatten_all().unwrap().to_vec1().unwrap(),
        lp.to_vec1().unwrap(),
    )
}

fn assert_close(a: &[f32], b: &[f32], tol: f32, what: &str) {
    assert_eq!(a.len(), b.len(), "{what}");
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(
            (x - y).abs() <= tol * (1.0 + y.abs()),
            "{what}[{i}]: {x} vs {y}"
        );
    }
}

#[test]
fn fast_path_agrees_with_the_candle_network() {
    let mut rng = StdRng::seed_from_u64(11);
    for _ in 0..20 {
        let snap = random_policy_snapshot(&mut rng);
        let p = InferencePolicy::from_snapshot(&snap).unwrap();
        assert_eq!(p.version(), snap.version);
        let (od, ad) = (snap.spec.obs_dim as usize, snap.spec.act_dim as usize);
        let n = rng.random_range(1..=9);
        let obs = obs_batch(&mut rng, n, od);
        let (mut actions, mut logp) = (vec![0.0; n * ad], vec![0.0; n]);

        p.act(&obs, true, &mut rng, &mut actions, &mut logp)
            .unwrap();
        let (mean, ref_lp) = reference(&p, &obs, &actions, n);
        assert_close(&actions, &mean, 1e-5, "deterministic action = mean");
        assert_close(&logp, &ref_lp, 1e-5, "logp at the mean");

        p.act(&obs, false, &mut rng, &mut actions, &mut logp)
            .unwrap();
        let (_, ref_lp) = reference(&p, &obs, &actions, n);
        assert_close(&logp, &ref_lp, 1e-4, "logp of a sample");
    }
}

#[test]
fn samples_have_the_policy_mean_and_std() {
    let spec = NetSpec::new(3, 2);
    let mut rng = StdRng::seed_from_u64(2);
    let mut vm = VarMap::new();
    PolicyNet::init(&mut vm, &spec, &mut rng).unwrap();
    // log_std = (ln 0.5, ln 2).
    let log_std = Tensor::new(&[0.5f32.ln(), 2f32.ln()], &Device::Cpu).unwrap();
    vm.set_one("policy.log_std", &log_std).unwrap();
    let weights = varmap_to_bytes(&vm).unwrap();
    let p = InferencePolicy::from_parts(0, &spec, &weights, &ObsNormState::new(3, 10.0)).unwrap();
    let n = 20_000;
    let obs: Vec<f32> = [0.3f32, -0.2, 0.9].repeat(n);
    let (mut a, mut lp) = (vec![0.0; 2 * n], vec![0.0; n]);
    p.act(&obs[..3], true, &mut rng, &mut a[..2], &mut lp[..1])
        .unwrap();
    let mean = [a[0], a[1]];
    p.act(&obs, false, &mut rng, &mut a, &mut lp).unwrap();
    for (j, want_std) in [(0, 0.5f64), (1, 2.0)] {
        let xs: Vec<f64> = a.iter().skip(j).step_by(2).map(|&v| f64::from(v)).collect();
        let m = xs.iter().sum::<f64>() / n as f64;
        let sd = (xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / n as f64).sqrt();
        // Standard error of the mean is sd/√n ≈ 0.014 · sd; 5 standard errors is a safe bound.
        assert!(
            (m - f64::from(mean[j])).abs() < 5.0 * want_std / (n as f64).sqrt(),
            "{m}"
        );
        assert!((sd / want_std - 1.0).abs() < 0.03, "{sd}");
    }
}

#[test]
fn snapshots_survive_the_wire_and_act_identically() {
    let mut rng = StdRng::seed_from_u64(5);
    let snap = random_policy_snapshot(&mut rng);
    let back: PolicySnapshot = decode(&encode(&snap).unwrap()).unwrap();
    let (a, b) = (
        InferencePolicy::from_snapshot(&snap).unwrap(),
        InferencePolicy::from_snapshot(&back).unwrap(),
    );
    let od = snap.spec.obs_dim as usize;
    let ad = snap.spec.act_dim as usize;
    let obs = obs_batch(&mut rng, 4, od);
    let mut out = [vec![0.0; 4 * ad], vec![0.0; 4 * ad]];
    let mut lp = [vec![0.0; 4], vec![0.0; 4]];
    for (i, p) in [&a, &b].into_iter().enumerate() {
        let mut r = StdRng::seed_from_u64(9);
        p.act(&obs, false, &mut r, &mut out[i], &mut lp[i]).unwrap();
    }
    assert_eq!(out[0], out[1]);
    assert_eq!(lp[0], lp[1]);
}

#[test]
fn malformed_snapshots_are_typed_errors() {
    let mut rng = StdRng::seed_from_u64(8);
    let spec = NetSpec::new(4, 2);
    let good = PolicySnapshot {
        header: trgail_proto::Header::new("r", "learner", 0),
        version: 1,
        spec: spec.clone(),
        weights: random_policy_weights(&spec, &mut rng),
        obs_norm: ObsNormState::new(4, 10.0),
        env_steps: 0,
    };
    InferencePolicy::from_snapshot(&good).unwrap();

    // Another architecture than the weights: first layer's input width differs.
    let mut s = good.clone();
    s.spec.obs_dim = 5;
    s.obs_norm = ObsNormState::new(5, 10.0);
    assert!(matches!(
        InferencePolicy::from_snapshot(&s),
        Err(NetError::Shape { name, got, expected }) if name == "policy.l0.weight" && got == [64, 4] && expected == [64, 5]
    ));
    // One hidden layer more in the spec than in the weights: a missing tensor.
    let mut s = good.clone();
    s.spec.hidden.push(64);
    assert!(matches!(
        InferencePolicy::from_snapshot(&s),
        Err(NetError::MissingTensor { name }) if name == "policy.l2.weight"
    ));
    // One fewer: the weights hold a tensor the spec does not know.
    let mut s = good.clone();
    s.spec.hidden = vec![64];
    assert!(matches!(
        InferencePolicy::from_snapshot(&s),
        Err(NetError::Shape { .. } | NetError::UnexpectedTensor { .. })
    ));
    // An extra tensor.
    let mut tensors: Vec<(String, Tensor)> = trgail_nets::parse_f32_tensors(&good.weights)
        .unwrap()
        .into_iter()
        .map(|(k, t)| (k, Tensor::from_vec(t.data, t.shape, &Device::Cpu).unwrap()))
        .collect();
    tensors.push((
        "policy.extra".into(),
        Tensor::zeros(3, DType::F32, &Device::Cpu).unwrap(),
    ));
    let mut s = good.clone();
    s.weights = tensors_to_bytes(&tensors).unwrap();
    assert!(matches!(
        InferencePolicy::from_snapshot(&s),
        Err(NetError::UnexpectedTensor { name }) if name == "policy.extra"
    ));
    // A NaN weight.
    tensors.pop();
    tensors[0].1 = (tensors[0].1.clone() * f64::NAN).unwrap();
    s.weights = tensors_to_bytes(&tensors).unwrap();
    assert!(matches!(
        InferencePolicy::from_snapshot(&s),
        Err(NetError::NonFinite { .. })
    ));
    // Not safetensors at all.
    let mut s = good.clone();
    s.weights = b"not safetensors".to_vec();
    assert!(matches!(
        InferencePolicy::from_snapshot(&s),
        Err(NetError::Safetensors(_))
    ));
    // A normalizer of the wrong width, an invalid spec.
    let mut s = good.clone();
    s.obs_norm = ObsNormState::new(3, 10.0);
    assert!(matches!(
        InferencePolicy::from_snapshot(&s),
        Err(NetError::ObsNorm(_))
    ));
    let mut s = good.clone();
    s.spec.act_dim = 0;
    assert!(matches!(
        InferencePolicy::from_snapshot(&s),
        Err(NetError::Spec(_))
    ));

    // Buffers of the wrong length.
    let p = InferencePolicy::from_snapshot(&good).unwrap();
    let (mut a, mut lp) = (vec![0.0; 4], vec![0.0; 2]);
    assert!(matches!(
        p.act(&[0.0; 7], false, &mut rng, &mut a, &mut lp),
        Err(NetError::Length {
            what: "obs",
            got: 7,
            expected: 8
        })
    ));
    assert!(matches!(
        p.act(&[0.0; 8], false, &mut rng, &mut a[..3], &mut lp),
        Err(NetError::Length {
            what: "actions",
            ..
        })
    ));
    p.act(&[], false, &mut rng, &mut [], &mut []).unwrap();
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn corrupted_weights_never_panic(
        seed in any::<u64>(),
        edits in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..6),
        cut in any::<prop::sample::Index>(),
        truncate in any::<bool>(),
    ) {
        let mut snap = random_policy_snapshot(&mut StdRng::seed_from_u64(seed));
        for (at, value) in edits {
            let i = at.index(snap.weights.len());
            snap.weights[i] = value;
        }
        if truncate {
            let len = cut.index(snap.weights.len());
            snap.weights.truncate(len);
        }
        if let Ok(p) = InferencePolicy::from_snapshot(&snap) {
            // Whatever loaded is well-formed: it acts on a batch without error.
            let (od, ad) = (snap.spec.obs_dim as usize, snap.spec.act_dim as usize);
            let (mut a, mut lp) = (vec![0.0; 2 * ad], vec![0.0; 2]);
            prop_assert!(p.act(&vec![0.5; 2 * od], false, &mut StdRng::seed_from_u64(0), &mut a, &mut lp).is_ok());
        }
    }
}

#[test]
fn errors_and_policies_cross_threads() {
    fn send_sync<T: Send + Sync + 'static>() {}
    send_sync::<NetError>();
    send_sync::<InferencePolicy>();
    send_sync::<PolicyNet>();
}
