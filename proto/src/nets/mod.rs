//! The candle network definitions that policy snapshots load into, shared by actor, learner and
//! discriminator so weights always mean the same thing.
//!
//! # Data flow
//!
//! ```text
//! learner: VarMap ── PolicyNet::init / ValueNet::init (orthogonal init, vb.pp("policy"/"value"))
//!             │ train (PolicyNet::log_prob, ValueNet::forward, on ObsNormalizer-normalized obs)
//!             └─ varmap_to_bytes ─► PolicySnapshot { spec, weights, obs_norm, version } ─► wire
//! actor:   PolicySnapshot ─► InferencePolicy::from_snapshot (names/shapes checked against spec)
//!             └─ act(raw obs [n, obs]) ─► unclipped actions [n, act], logp [n]
//! ```
//!
//! - [`NetSpec`]: the architecture; its [`NetSpec::policy_tensors`] is the checkpoint schema.
//! - [`PolicyNet`], [`ValueNet`]: plain structs built from a `VarBuilder` path, with the
//!   Gaussian helpers [`gaussian_log_prob`] and [`gaussian_entropy`].
//! - [`linear`]: `x · Wᵀ + b` as one op with a lean backward.
//! - [`tanh`]: the activation, a fast rational tanh with its own backward (see [`tanh`] for
//!   why not candle's).
//! - [`orthogonal`], [`init_mlp`]: seeded orthogonal initialisation.
//! - [`ObsNormalizer`], [`ObsNormState`], [`merge_moments`]: running observation normalization.
//! - [`InferencePolicy`]: the actor's fast batch forward pass over a loaded snapshot.
//! - [`tensors_to_bytes`], [`varmap_to_bytes`], [`load_checked`]: safetensors bytes.
//! - [`Adam`]: Adam with host-side, checkpointable moments and global gradient-norm clipping,
//!   shared by the learner and the discriminator.
//! - [`DiscScorer`]: a [`DiscriminatorSnapshot`](crate::DiscriminatorSnapshot) loaded for
//!   scoring (plain-Rust forward pass); [`disc_tensors`] is its weights' schema.
//!
//! Every fallible call returns [`NetError`] (or candle's error for tensor ops), never panics.

mod adam;
mod disc;
mod error;
mod inference;
mod init;
mod linear;
mod normalize;
mod policy;
mod spec;
mod tanh;
mod weights;

pub use adam::{Adam, BETA1, BETA2};
pub use disc::{disc_action, disc_tensors, DiscScorer, DISC_HEAD, DISC_PREFIX};
pub use error::NetError;
pub use inference::InferencePolicy;
pub use init::{init_mlp, orthogonal, HIDDEN_GAIN, POLICY_HEAD_GAIN, VALUE_HEAD_GAIN};
pub use linear::{linear, sum_rows};
pub use normalize::{
    batch_moments, merge_moments, ObsNormState, ObsNormalizer, DEFAULT_OBS_CLIP, INITIAL_COUNT,
    NORM_EPS,
};
pub use policy::{
    gaussian_entropy, gaussian_log_prob, PolicyNet, ValueNet, LN_2PI, POLICY_PREFIX, VALUE_PREFIX,
};
pub use spec::{Activation, NetSpec, MAX_HIDDEN_LAYERS, MAX_HIDDEN_WIDTH};
pub use tanh::{tanh, tanh_f32, tanh_in_place};
pub use weights::{
    load_checked, parse_f32_tensors, tensors_to_bytes, to_candle, varmap_to_bytes, F32Tensor,
};

/// safetensors bytes of a freshly initialised policy of `spec` whose `log_std` is drawn uniform
/// in [−1, 0.5), for tests. `spec` must be valid.
#[cfg(any(test, feature = "testing"))]
pub fn random_policy_weights<R: rand::Rng + ?Sized>(spec: &NetSpec, rng: &mut R) -> Vec<u8> {
    let mut vm = candle_nn::VarMap::new();
    PolicyNet::init(&mut vm, spec, rng).expect("a valid spec initialises");
    let act = spec.act_dim as usize;
    let log_std: Vec<f32> = (0..act).map(|_| rng.random_range(-1.0..0.5)).collect();
    let t =
        candle_core::Tensor::from_vec(log_std, act, &candle_core::Device::Cpu).expect("a vector");
    vm.set_one(format!("{POLICY_PREFIX}.log_std"), &t)
        .expect("log_std exists");
    varmap_to_bytes(&vm).expect("f32 CPU tensors serialize")
}
