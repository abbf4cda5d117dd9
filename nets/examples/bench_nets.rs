//! Micro-benchmarks behind the choices in `nets`: the tanh implementation (forward and
//! backward through candle) and the actor's `InferencePolicy::act` latency against the candle
//! forward pass.
//!
//! ```sh
//! RAYON_NUM_THREADS=1 cargo run --release -p trgail-nets --example bench_nets
//! ```

use std::hint::black_box;
use std::time::Instant;

use candle_core::{DType, Device, Tensor, Var};
use candle_nn::VarMap;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use trgail_nets::{tanh, varmap_to_bytes, InferencePolicy, PolicyNet};
use trgail_proto::{NetSpec, ObsNormState};

/// Median seconds per call of `f` over `reps` calls, in 9 rounds.
fn time(reps: usize, mut f: impl FnMut()) -> f64 {
    let mut rounds: Vec<f64> = (0..9)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..reps {
                f();
            }
            t.elapsed().as_secs_f64() / reps as f64
        })
        .collect();
    rounds.sort_by(f64::total_cmp);
    rounds[4]
}

fn bench_tanh() -> candle_core::Result<()> {
    let (rows, cols) = (512, 64);
    let x = Var::from_tensor(&(Tensor::randn(0f32, 1.5, (rows, cols), &Device::Cpu)?))?;
    // The backward pass gets a contiguous upstream gradient, as in a network: d/dy sum(y · w) = w.
    let w = Tensor::randn(0f32, 1.0, (rows, cols), &Device::Cpu)?;
    type Act = fn(&Tensor) -> candle_core::Result<Tensor>;
    let variants: [(&str, Act); 3] = [
        ("candle Tensor::tanh", |t| t.tanh()),
        ("2*sigmoid(2x)-1", |t| {
            (candle_nn::ops::sigmoid(&(t * 2.0)?)? * 2.0)? - 1.0
        }),
        ("nets::tanh (rational, fused bwd)", |t| tanh(t)),
    ];
    println!(
        "tanh on [{rows}, {cols}] f32 (one PPO minibatch-sized hidden layer); fwd+bwd includes"
    );
    println!("the same `· w`, sum and backward-pass bookkeeping for every variant:");
    for (name, f) in variants {
        let fwd = time(200, || {
            black_box(f(x.as_tensor()).ok());
        });
        let both = time(200, || {
            let y = f(x.as_tensor())
                .and_then(|y| y.mul(&w))
                .and_then(|y| y.sum_all())
                .and_then(|s| s.backward());
            black_box(y.ok());
        });
        let el = (rows * cols) as f64;
        println!(
            "  {name:36} fwd {:7.1} us ({:5.2} ns/el)   fwd+bwd {:7.1} us ({:5.2} ns/el)",
            fwd * 1e6,
            fwd * 1e9 / el,
            both * 1e6,
            both * 1e9 / el
        );
    }
    Ok(())
}

fn bench_act() -> Result<(), Box<dyn std::error::Error>> {
    let spec = NetSpec::new(23, 7);
    let mut rng = StdRng::seed_from_u64(0);
    let mut vm = VarMap::new();
    let net = PolicyNet::init(&mut vm, &spec, &mut rng)?;
    let weights = varmap_to_bytes(&vm)?;
    let p = InferencePolicy::from_parts(0, &spec, &weights, &ObsNormState::new(23, 10.0))?;
    println!("policy 23 -> 64 -> 64 -> 7, per call (normalize + forward + sample + logp):");
    for n in [1usize, 8, 64] {
        let obs: Vec<f32> = (0..n * 23).map(|_| rng.random_range(-2.0..2.0)).collect();
        let (mut a, mut lp) = (vec![0.0; n * 7], vec![0.0; n]);
        let reps = 20_000 / n;
        let fast = time(reps, || {
            p.act(black_box(&obs), false, &mut rng, &mut a, &mut lp)
                .ok();
        });
        let x = Tensor::from_vec(obs.clone(), (n, 23), &Device::Cpu)?;
        let candle = time(reps.min(2000), || {
            black_box(net.mean(&x).ok());
        });
        println!(
            "  n = {n:2}: InferencePolicy::act {:7.2} us ({:5.2} us/obs)   candle PolicyNet::mean alone {:7.2} us",
            fast * 1e6,
            fast * 1e6 / n as f64,
            candle * 1e6
        );
    }
    let _ = DType::F32;
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    println!(
        "RAYON_NUM_THREADS={}",
        std::env::var("RAYON_NUM_THREADS").unwrap_or_else(|_| "unset".into())
    );
    bench_tanh()?;
    bench_act()
}
