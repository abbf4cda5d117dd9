//! Micro-benchmarks behind the choices in `nets`: the tanh implementation (forward and
//! backward through candle), the actor's `InferencePolicy::act` latency against the candle
//! forward pass, and the learner's matrix products (`gemm`, on every instruction set this
//! CPU has) against candle's matmul on the PPO update's shapes.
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
use trgail_nets::gemm::{gemm_on, Isa, RowMajor, Strided};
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

/// The default update's products (128-row minibatch, 23 → 64 → 64 → 7): `gemm` per ISA and
/// candle's matmul on the same `[m × k] · [k × n]`, GFLOP/s and the ratio.
fn bench_gemm() -> candle_core::Result<()> {
    println!("matrix products of a 128-row PPO minibatch, GFLOP/s (ratio to candle's matmul):");
    let mut rng = StdRng::seed_from_u64(3);
    let mut r = |n: usize| -> Vec<f32> { (0..n).map(|_| rng.random_range(-1.0..1.0)).collect() };
    // (what, m, k, n, A transposed): forward X·Wᵀ, input gradient ∂Z·W, weight gradient ∂Zᵀ·H.
    let shapes = [
        ("forward l0", 128, 23, 64, false),
        ("forward l1", 128, 64, 64, false),
        ("forward head (7 → 16)", 128, 64, 16, false),
        ("input grad l1", 128, 64, 64, false),
        ("weight grad l1", 64, 128, 64, true),
        ("weight grad l0 (23 → 32)", 64, 128, 32, true),
    ];
    for (what, m, k, n, transposed) in shapes {
        let (a, b) = (r(m * k), r(k * n));
        let mut c = vec![0.0f32; m * n];
        let flops = 2.0 * (m * k * n) as f64;
        let dev = Device::Cpu;
        let at = if transposed {
            Tensor::from_slice(&a, (k, m), &dev)?.t()?
        } else {
            Tensor::from_slice(&a, (m, k), &dev)?
        };
        let bt = Tensor::from_slice(&b, (k, n), &dev)?;
        let candle = flops / time(2000, || {
            black_box(at.matmul(&bt).expect("matmul"));
        }) / 1e9;
        let mut line = format!("  {what:<26} [{m}×{k}]·[{k}×{n}]: candle {candle:6.1}");
        for isa in Isa::available() {
            let view = if transposed {
                Strided::transposed(&a, m, k, m)
            } else {
                Strided::rows(&a, m, k, k)
            };
            let g = flops / time(2000, || {
                gemm_on(isa, view, RowMajor { data: &b, stride: n }, n, &mut c, n, None);
                black_box(&c);
            }) / 1e9;
            line += &format!(", {} {g:6.1} ({:.2}x)", isa.name(), g / candle);
        }
        println!("{line}");
    }
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    println!(
        "RAYON_NUM_THREADS={}",
        std::env::var("RAYON_NUM_THREADS").unwrap_or_else(|_| "unset".into())
    );
    bench_tanh()?;
    bench_gemm()?;
    bench_act()
}
