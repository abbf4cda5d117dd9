//! Invalid messages are refused on both sides of the wire: `encode` will not write them, and
//! `decode` will not return them even when a peer writes them anyway.

use proptest::prelude::*;
use rand::rngs::StdRng;
use rand::SeedableRng;
use serde::Serialize;
use trgail_proto::{
    decode, encode, DecodeError, EncodeError, EpisodeSummary, FragmentDims, Message,
    PolicySnapshot, RolloutFragment, ValidationError, MAGIC, PROTOCOL_VERSION,
};

/// A random fragment with at least one episode end, so `final_obs` is not empty.
fn fragment_with_an_end(seed: u64) -> RolloutFragment {
    let dims = FragmentDims {
        n_envs: 3,
        steps: 4,
        obs_dim: 5,
        act_dim: 2,
    };
    let mut f = RolloutFragment::random(&mut StdRng::seed_from_u64(seed), dims);
    if f.final_obs_index.is_empty() {
        f.truncated[0] = true;
        f.final_obs_index = vec![0];
        f.final_obs = vec![0.25; 5];
    }
    f
}

/// Prefix + unvalidated bincode body.
fn raw<M: Message + Serialize>(m: &M) -> Vec<u8> {
    let mut out = MAGIC.to_vec();
    out.extend_from_slice(&PROTOCOL_VERSION.to_le_bytes());
    out.push(M::KIND);
    out.extend(bincode::serde::encode_to_vec(m, bincode::config::standard()).unwrap());
    out
}

/// The validation error both `encode` and `decode` report for `m`.
fn refused<M: Message + Serialize + std::fmt::Debug>(m: &M) -> ValidationError {
    let on_encode = match encode(m) {
        Err(EncodeError::Invalid { message, source }) => {
            assert_eq!(message, M::NAME);
            source
        }
        other => panic!("encode accepted or failed otherwise: {other:?}"),
    };
    let on_decode = match decode::<M>(&raw(m)) {
        Err(DecodeError::Invalid { message, source }) => {
            assert_eq!(message, M::NAME);
            source
        }
        other => panic!("decode accepted or failed otherwise: {other:?}"),
    };
    assert_eq!(format!("{on_encode:?}"), format!("{on_decode:?}"));
    on_encode
}

type FloatField = (&'static str, fn(&mut RolloutFragment) -> &mut Vec<f32>);

const FLOAT_FIELDS: [FloatField; 7] = [
    ("obs", |f| &mut f.obs),
    ("action", |f| &mut f.action),
    ("logp", |f| &mut f.logp),
    ("task_reward", |f| &mut f.task_reward),
    ("dense_reward", |f| &mut f.dense_reward),
    ("final_obs", |f| &mut f.final_obs),
    ("next_obs", |f| &mut f.next_obs),
];

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    #[test]
    fn a_non_finite_float_in_any_field_is_named(
        seed in any::<u64>(),
        field in 0..FLOAT_FIELDS.len(),
        at in any::<prop::sample::Index>(),
        bad in prop::sample::select(vec![f32::NAN, f32::INFINITY, f32::NEG_INFINITY]),
    ) {
        let (name, get) = FLOAT_FIELDS[field];
        let mut f = fragment_with_an_end(seed);
        let values = get(&mut f);
        let i = at.index(values.len());
        values[i] = bad;
        match refused(&f) {
            ValidationError::NonFinite { field, index, .. } => {
                prop_assert_eq!(field, name);
                prop_assert_eq!(index, i);
            }
            other => prop_assert!(false, "{:?}", other),
        }
    }

    #[test]
    fn a_wrong_length_in_any_field_is_named(
        seed in any::<u64>(),
        field in 0..FLOAT_FIELDS.len(),
        grow in any::<bool>(),
    ) {
        let (name, get) = FLOAT_FIELDS[field];
        let mut f = fragment_with_an_end(seed);
        let values = get(&mut f);
        if grow { values.push(0.0); } else { values.pop(); }
        match refused(&f) {
            ValidationError::Length { field, .. } => prop_assert_eq!(field, name),
            other => prop_assert!(false, "{:?}", other),
        }
    }
}

#[test]
fn episode_summary_invariants_hold_on_the_wire() {
    let base = EpisodeSummary::random(&mut StdRng::seed_from_u64(5));
    let nan = EpisodeSummary {
        ret: f32::NAN,
        ..base.clone()
    };
    assert!(matches!(
        refused(&nan),
        ValidationError::NonFinite { field: "ret", .. }
    ));
    let inf = EpisodeSummary {
        task_return: f32::INFINITY,
        ..base.clone()
    };
    assert!(matches!(
        refused(&inf),
        ValidationError::NonFinite {
            field: "task_return",
            ..
        }
    ));
    let over = EpisodeSummary {
        score: base.length + 1,
        success: true,
        ..base.clone()
    };
    assert!(matches!(refused(&over), ValidationError::Score { .. }));
    let liar = EpisodeSummary {
        score: 0,
        success: true,
        ..base.clone()
    };
    assert!(matches!(refused(&liar), ValidationError::Success { .. }));
    let mut nameless = base;
    nameless.header.sender.clear();
    assert!(matches!(refused(&nameless), ValidationError::Name(_)));
}

#[test]
fn fragment_shape_errors_are_refused() {
    let mut f = fragment_with_an_end(9);
    f.obs_dim = 0;
    assert!(matches!(
        refused(&f),
        ValidationError::Dim {
            field: "obs_dim",
            ..
        }
    ));

    let mut f = fragment_with_an_end(9);
    f.obs_dim = trgail_proto::MAX_OBS_DIM + 1;
    assert!(matches!(
        refused(&f),
        ValidationError::Dim {
            field: "obs_dim",
            ..
        }
    ));

    let mut f = fragment_with_an_end(9);
    f.terminated.pop();
    assert!(matches!(
        refused(&f),
        ValidationError::Length {
            field: "terminated",
            ..
        }
    ));

    let mut f = fragment_with_an_end(9);
    let last = f.final_obs_index.len() - 1;
    f.final_obs_index[last] = 12;
    assert!(matches!(
        refused(&f),
        ValidationError::FinalObsIndexRange { index: 12, .. }
    ));

    let mut f = fragment_with_an_end(9);
    f.final_obs_index.push(f.final_obs_index[0]);
    f.final_obs.extend(vec![0.0; 5]);
    assert!(matches!(
        refused(&f),
        ValidationError::FinalObsIndexOrder { .. }
    ));

    let mut f = fragment_with_an_end(9);
    f.final_obs_index.remove(0);
    f.final_obs.drain(..5);
    assert!(matches!(
        refused(&f),
        ValidationError::FinalObsMissing { .. }
    ));
}

#[test]
fn policy_snapshot_invariants_hold_on_the_wire() {
    let base = PolicySnapshot::random(&mut StdRng::seed_from_u64(6));
    let mut empty = base.clone();
    empty.weights.clear();
    assert_eq!(refused(&empty), ValidationError::Empty { field: "weights" });
    let mut nan = base.clone();
    nan.obs_norm.mean[0] = f64::NAN;
    assert!(matches!(
        refused(&nan),
        ValidationError::NonFinite {
            field: "obs_norm.mean",
            index: 0,
            ..
        }
    ));
    let mut negative = base.clone();
    let last = negative.obs_norm.var.len() - 1;
    negative.obs_norm.var[last] = -1e-3;
    assert!(matches!(
        refused(&negative),
        ValidationError::Range {
            field: "obs_norm.var",
            ..
        }
    ));
    let mut zero = base.clone();
    zero.obs_norm.count = 0.0;
    assert!(matches!(
        refused(&zero),
        ValidationError::Range {
            field: "obs_norm.count",
            ..
        }
    ));
    let mut short = base.clone();
    short.obs_norm.var.pop();
    assert!(matches!(
        refused(&short),
        ValidationError::Length {
            field: "obs_norm.var",
            ..
        }
    ));
    let mut wide = base;
    wide.spec.hidden = vec![trgail_proto::MAX_HIDDEN_WIDTH + 1];
    assert!(matches!(
        refused(&wide),
        ValidationError::Dim {
            field: "spec.hidden",
            ..
        }
    ));
}
