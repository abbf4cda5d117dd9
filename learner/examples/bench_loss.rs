//! One minibatch step's forward, loss and backward, both ways, on the default networks
//! (23-dim observations, 7-dim actions, 64-64 tanh) and the default minibatch (4,096 samples
//! / 32 = 128 rows): through candle and autograd (`gaussian_log_prob` + `ppo_loss`, the
//! baseline) and the learner's path (`HostNets`: both networks, the Gaussian and the loss on
//! the host). Prints the time per step of each, the ratio, and the largest difference
//! between the two paths' parameter gradients.
//!
//! ```sh
//! cargo run --release -p trgail-learner --example bench_loss
//! ```

use candle_core::{Device, Tensor};
use candle_nn::VarMap;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::time::Instant;
use trgail_learner::{ppo_loss, HostNets, LossCoefs, LossInputs, PpoConfig, Targets};
use trgail_nets::gemm::Isa;
use trgail_nets::{gaussian_entropy, gaussian_log_prob, Adam, PolicyNet, ValueNet};

struct Minibatch {
    obs: Tensor,
    act: Vec<f32>,
    old_logp: Vec<f32>,
    adv: Vec<f32>,
    old_values: Vec<f32>,
    returns: Vec<f32>,
}

fn minibatch(rows: usize, rng: &mut StdRng) -> candle_core::Result<Minibatch> {
    let mut r = |n: usize, s: f32| -> Vec<f32> { (0..n).map(|_| rng.random_range(-s..s)).collect() };
    Ok(Minibatch {
        obs: Tensor::from_vec(r(rows * 23, 2.0), (rows, 23), &Device::Cpu)?,
        act: r(rows * 7, 1.5),
        old_logp: r(rows, 1.0).into_iter().map(|x| x - 7.0).collect(),
        adv: r(rows, 1.5),
        old_values: r(rows, 1.0),
        returns: r(rows, 1.5),
    })
}

type Grads = Vec<Vec<f32>>;

fn grads_of(vm: &VarMap, g: &candle_core::backprop::GradStore) -> candle_core::Result<Grads> {
    let data = vm.data().lock().expect("varmap lock");
    let mut names: Vec<&String> = data.keys().collect();
    names.sort();
    names.iter().map(|n| g.get(data[*n].as_tensor()).map_or(Ok(vec![]), |t| t.flatten_all()?.to_vec1::<f32>())).collect()
}

fn autograd(p: &PolicyNet, v: &ValueNet, mb: &Minibatch, c: &LossCoefs, vm: &VarMap) -> candle_core::Result<Grads> {
    let dev = &Device::Cpu;
    let act = Tensor::from_slice(&mb.act, (mb.adv.len(), 7), dev)?;
    let t = |x: &[f32]| Tensor::from_slice(x, x.len(), dev);
    let new_logp = gaussian_log_prob(&p.mean(&mb.obs)?, p.log_std(), &act)?;
    let new_values = v.forward(&mb.obs)?;
    let entropy = gaussian_entropy(p.log_std())?;
    let parts = ppo_loss(
        &LossInputs {
            new_logp: &new_logp,
            old_logp: &t(&mb.old_logp)?,
            advantages: &t(&mb.adv)?,
            new_values: &new_values,
            old_values: &t(&mb.old_values)?,
            returns: &t(&mb.returns)?,
            entropy: &entropy,
        },
        c,
    )?;
    grads_of(vm, &parts.total.backward()?)
}

/// The learner's path: the minibatch's rows loaded, loss and gradients by [`HostNets`].
fn direct(nets: &mut HostNets, adam: &Adam, mb: &Minibatch, obs: &[f32], c: &LossCoefs) -> Grads {
    let rows: Vec<u32> = (0..mb.adv.len() as u32).collect();
    nets.load_rows(obs, &rows);
    let t = Targets {
        actions: &mb.act,
        old_logp: &mb.old_logp,
        advantages: &mb.adv,
        old_values: &mb.old_values,
        returns: &mb.returns,
    };
    let parts = nets.loss(adam, &t, c);
    nets.loss_backward(adam, &t, &parts, c.ent_coef).to_vec()
}

/// Median seconds per call of `f` over 7 rounds of `n` calls.
fn time(n: usize, mut f: impl FnMut() -> candle_core::Result<Grads>) -> candle_core::Result<f64> {
    let mut per = Vec::new();
    for _ in 0..7 {
        let t = Instant::now();
        for _ in 0..n {
            std::hint::black_box(f()?);
        }
        per.push(t.elapsed().as_secs_f64() / n as f64);
    }
    per.sort_by(f64::total_cmp);
    Ok(per[3])
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let cfg = PpoConfig::default();
    let spec = cfg.net_spec(23, 7);
    let mut rng = StdRng::seed_from_u64(0);
    let mut vm = VarMap::new();
    let policy = PolicyNet::init(&mut vm, &spec, &mut rng)?;
    let value = ValueNet::init(&mut vm, &spec, &mut rng)?;
    let coefs = LossCoefs::from(&cfg);
    let rows = 4096 / cfg.num_minibatches;
    let mb = minibatch(rows, &mut rng)?;
    let vars = vm.data().lock().expect("varmap lock").iter().map(|(k, v)| (k.clone(), v.clone())).collect::<Vec<_>>();
    let adam = Adam::new(vars, cfg.adam_eps)?;
    let mut nets = HostNets::new(&spec, &adam)?;
    let obs = mb.obs.flatten_all()?.to_vec1::<f32>()?;
    let (a, d) = (autograd(&policy, &value, &mb, &coefs, &vm)?, direct(&mut nets, &adam, &mb, &obs, &coefs));
    let mut worst = 0.0f32;
    for (x, y) in a.iter().flatten().zip(d.iter().flatten()) {
        worst = worst.max((x - y).abs() / (1e-3 + x.abs().max(y.abs())));
    }
    let n = 300;
    let ta = time(n, || autograd(&policy, &value, &mb, &coefs, &vm))?;
    let td = time(n, || Ok(direct(&mut nets, &adam, &mb, &obs, &coefs)))?;
    println!(
        "minibatch of {rows} rows, forward + loss + backward: candle autograd {:.1} µs, host ({}) {:.1} µs: {:.2}x faster",
        ta * 1e6,
        Isa::detect().name(),
        td * 1e6,
        ta / td
    );
    println!("largest relative gradient difference: {worst:.2e}");
    Ok(())
}
