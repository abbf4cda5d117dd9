//! The networks of trgail: the candle definitions that policy and discriminator snapshots
//! load into, the actors' and the learner's fast inference, initialisation, the optimizer and
//! the checkpoint files, shared by actor, learner and discriminator so weights always mean the
//! same thing.
//!
//! The wire types (`PolicySnapshot`, `DiscriminatorSnapshot`) and the plain data they carry
//! (`NetSpec`, `ObsNormState`) are in `trgail-proto`; this crate turns them into networks and
//! back. It knows nothing of zenoh, MuJoCo or PPO's loss.
//!
//! # Data flow
//!
//! ```text
//! learner: VarMap ── PolicyNet::init / ValueNet::init (orthogonal init, vb.pp("policy"/"value"))
//!             │ train (PolicyNet::log_prob, ValueNet::forward, on ObsNormalizer-normalized obs)
//!             └─ varmap_to_bytes ─► PolicySnapshot { spec, weights, obs_norm, version } ─► wire
//! actor:   PolicySnapshot ─► InferencePolicy::from_snapshot (names/shapes checked against spec)
//!             └─ act(raw obs [n, obs]) ─► unclipped actions [n, act], logp [n]
//! discriminator service: Mlp under vb.pp("disc") ─ varmap_to_bytes ─► DiscriminatorSnapshot
//! learner: DiscriminatorSnapshot ─► DiscScorer::from_snapshot ─► logits [n] (for log D)
//! ```
//!
//! - [`Linear`], [`Mlp`]: the candle layers (fused [`linear`] op, [`tanh`] hidden layers) the
//!   policy, value network and discriminator are made of.
//! - [`PolicyNet`], [`ValueNet`]: plain structs built from a `VarBuilder` path, with the
//!   Gaussian helpers [`gaussian_log_prob`] and [`gaussian_entropy`]; [`gaussian`] has the
//!   same on plain slices with the chain rule through them (the learner's hot path).
//! - [`linear`]: `x · Wᵀ + b` as one op with a lean backward.
//! - [`HostMlp`]: an MLP's forward and backward passes on plain slices through [`gemm`]'s
//!   register-blocked products (AVX-512 / AVX2+FMA picked at run time): the learner's
//!   minibatch step.
//! - [`tanh`]: the activation, a fast rational tanh with its own backward (see [`tanh`] for
//!   why not candle's).
//! - [`orthogonal`], [`init_mlp`]: seeded orthogonal initialisation.
//! - [`ObsNormalizer`], [`merge_moments`]: running observation normalization over a
//!   [`trgail_proto::ObsNormState`].
//! - [`InferencePolicy`]: the actor's fast batch forward pass over a loaded snapshot.
//! - [`DiscScorer`]: a [`DiscriminatorSnapshot`](trgail_proto::DiscriminatorSnapshot) loaded
//!   for scoring (plain-Rust forward pass); [`disc_tensors`] is its weights' schema and
//!   [`disc_action`] the action scaling shared with training.
//! - [`tensors_to_bytes`], [`varmap_to_bytes`], [`load_checked`]: safetensors bytes.
//! - [`Adam`]: Adam with host-side, checkpointable moments and global gradient-norm clipping,
//!   shared by the learner and the discriminator.
//! - [`checkpoint`]: the files of a checkpoint directory (atomic writes, `meta.json` format
//!   check, checked safetensors) and their error, [`CheckpointError`].
//!
//! Every fallible call returns [`NetError`] (or candle's error for tensor ops), never panics.
//!
//! # Features
//!
//! `testing`: `random_policy_weights` and `random_policy_snapshot` (loadable) for tests in
//! other crates.

mod adam;
pub mod checkpoint;
mod disc;
mod error;
pub mod gaussian;
pub mod gemm;
mod host_mlp;
mod inference;
mod init;
mod layers;
mod linear;
mod multiversion;
mod normalize;
mod policy;
mod tanh;
pub mod transpose;
mod weights;

pub use adam::{Adam, BETA1, BETA2};
pub use checkpoint::CheckpointError;
pub use disc::{disc_action, disc_layer_dims, disc_tensors, DiscScorer, DISC_HEAD, DISC_PREFIX};
pub use error::NetError;
pub use host_mlp::{with_layer_grads, HostMlp, LayerGrads, LayerParams};
pub use inference::InferencePolicy;
pub use init::{init_mlp, orthogonal, HIDDEN_GAIN, POLICY_HEAD_GAIN, VALUE_HEAD_GAIN};
pub use layers::{Linear, Mlp};
pub use linear::{linear, sum_rows};
pub use normalize::{batch_moments, merge_moments, ObsNormalizer, DEFAULT_OBS_CLIP, NORM_EPS};
pub use policy::{gaussian_entropy, gaussian_log_prob, PolicyNet, ValueNet, LN_2PI};
pub use tanh::{tanh, tanh_backward_in_place, tanh_f32, tanh_in_place, tanh_into};
pub use weights::{
    load_checked, parse_f32_tensors, tensors_to_bytes, to_candle, varmap_to_bytes, F32Tensor,
};

/// safetensors bytes of a freshly initialised policy of `spec` whose `log_std` is drawn uniform
/// in [−1, 0.5), for tests. `spec` must be valid.
#[cfg(any(test, feature = "testing"))]
pub fn random_policy_weights<R: rand::Rng + ?Sized>(
    spec: &trgail_proto::NetSpec,
    rng: &mut R,
) -> Vec<u8> {
    let mut vm = candle_nn::VarMap::new();
    PolicyNet::init(&mut vm, spec, rng).expect("a valid spec initialises");
    let act = spec.act_dim as usize;
    let log_std: Vec<f32> = (0..act).map(|_| rng.random_range(-1.0..0.5)).collect();
    let t =
        candle_core::Tensor::from_vec(log_std, act, &candle_core::Device::Cpu).expect("a vector");
    vm.set_one(format!("{}.log_std", trgail_proto::POLICY_PREFIX), &t)
        .expect("log_std exists");
    varmap_to_bytes(&vm).expect("f32 CPU tensors serialize")
}

/// [`trgail_proto::PolicySnapshot::random`] with loadable weights ([`random_policy_weights`]
/// of its spec), for tests.
#[cfg(any(test, feature = "testing"))]
pub fn random_policy_snapshot<R: rand::Rng + ?Sized>(rng: &mut R) -> trgail_proto::PolicySnapshot {
    let mut snap = trgail_proto::PolicySnapshot::random(rng);
    snap.weights = random_policy_weights(&snap.spec, rng);
    snap
}
