//! Codec property tests: roundtrips, and malformed input of every kind through the same decode
//! path that live consumers and replay use. Nothing may panic; every bad input is an `Err`.

use proptest::prelude::*;
use rand::rngs::StdRng;
use rand::SeedableRng;
use serde::Serialize;
use trgail_proto::{
    decode, decode_any, encode, peek_kind, AnyMessage, DecodeError, EpisodeSummary, FragmentDims,
    Header, Message, PolicySnapshot, RolloutFragment, ValidationError, MAGIC, PREFIX_LEN,
    PROTOCOL_VERSION,
};

/// Small fragment dimensions, and a seed for the contents.
fn fragment() -> impl Strategy<Value = RolloutFragment> {
    (any::<u64>(), 1..=4u32, 1..=8u32, 1..=23u32, 1..=7u32).prop_map(
        |(seed, n_envs, steps, obs_dim, act_dim)| {
            let dims = FragmentDims {
                n_envs,
                steps,
                obs_dim,
                act_dim,
            };
            RolloutFragment::random(&mut StdRng::seed_from_u64(seed), dims)
        },
    )
}

fn summary() -> impl Strategy<Value = EpisodeSummary> {
    any::<u64>().prop_map(|seed| EpisodeSummary::random(&mut StdRng::seed_from_u64(seed)))
}

/// A small random architecture with real weights and a random normalizer state.
fn snapshot() -> impl Strategy<Value = PolicySnapshot> {
    any::<u64>().prop_map(|seed| PolicySnapshot::random(&mut StdRng::seed_from_u64(seed)))
}

/// Prefix + bincode body of `body`, with no validation: how a hostile or buggy peer writes.
fn raw<T: Serialize>(version: u16, kind: u8, body: &T) -> Vec<u8> {
    let mut out = MAGIC.to_vec();
    out.extend_from_slice(&version.to_le_bytes());
    out.push(kind);
    out.extend(bincode::serde::encode_to_vec(body, bincode::config::standard()).unwrap());
    out
}

/// Every decode entry point; none may panic.
fn decode_all_ways(bytes: &[u8]) -> [bool; 5] {
    [
        decode::<RolloutFragment>(bytes).is_ok(),
        decode::<EpisodeSummary>(bytes).is_ok(),
        decode::<PolicySnapshot>(bytes).is_ok(),
        decode_any(bytes).is_ok(),
        peek_kind(bytes).is_ok(),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn fragments_roundtrip(f in fragment()) {
        let bytes = encode(&f).unwrap();
        prop_assert_eq!(peek_kind(&bytes).unwrap(), (PROTOCOL_VERSION, RolloutFragment::KIND));
        let back: RolloutFragment = decode(&bytes).unwrap();
        prop_assert_eq!(&back, &f);
        prop_assert_eq!(encode(&back).unwrap(), bytes.clone());
        prop_assert_eq!(decode_any(&bytes).unwrap(), AnyMessage::RolloutFragment(f));
    }

    #[test]
    fn summaries_roundtrip(s in summary()) {
        let bytes = encode(&s).unwrap();
        prop_assert_eq!(peek_kind(&bytes).unwrap(), (PROTOCOL_VERSION, EpisodeSummary::KIND));
        prop_assert_eq!(&decode::<EpisodeSummary>(&bytes).unwrap(), &s);
        prop_assert_eq!(decode_any(&bytes).unwrap(), AnyMessage::EpisodeSummary(s));
    }

    #[test]
    fn snapshots_roundtrip(p in snapshot()) {
        let bytes = encode(&p).unwrap();
        prop_assert_eq!(peek_kind(&bytes).unwrap(), (PROTOCOL_VERSION, PolicySnapshot::KIND));
        let back: PolicySnapshot = decode(&bytes).unwrap();
        prop_assert_eq!(&back, &p);
        prop_assert_eq!(encode(&back).unwrap(), bytes.clone());
        prop_assert_eq!(decode_any(&bytes).unwrap(), AnyMessage::PolicySnapshot(p));
    }

    #[test]
    fn random_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..512)) {
        decode_all_ways(&bytes);
    }

    #[test]
    fn random_bodies_behind_a_valid_prefix_never_panic(
        kind in 0u8..5,
        body in prop::collection::vec(any::<u8>(), 0..512),
    ) {
        let mut bytes = MAGIC.to_vec();
        bytes.extend_from_slice(&PROTOCOL_VERSION.to_le_bytes());
        bytes.push(kind);
        bytes.extend(body);
        decode_all_ways(&bytes);
    }

    #[test]
    fn every_truncation_is_an_error(f in fragment(), s in summary(), p in snapshot()) {
        for bytes in [encode(&f).unwrap(), encode(&s).unwrap(), encode(&p).unwrap()] {
            for len in 0..bytes.len() {
                let [a, b, c, d, _] = decode_all_ways(&bytes[..len]);
                prop_assert!(!a && !b && !c && !d, "prefix of {} of {} bytes decoded", len, bytes.len());
                prop_assert_eq!(peek_kind(&bytes[..len]).is_ok(), len >= PREFIX_LEN);
            }
        }
    }

    #[test]
    fn corrupted_bytes_never_panic_nor_yield_invalid_messages(
        f in fragment(),
        edits in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..8),
    ) {
        let mut bytes = encode(&f).unwrap();
        for (at, value) in edits {
            let i = at.index(bytes.len());
            bytes[i] = value;
        }
        if let Ok(m) = decode::<RolloutFragment>(&bytes) {
            prop_assert_eq!(m.validate(), Ok(()));
        }
        decode_all_ways(&bytes);
    }

    #[test]
    fn corrupted_snapshots_never_panic_nor_yield_invalid_messages(
        p in snapshot(),
        edits in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..8),
    ) {
        let mut bytes = encode(&p).unwrap();
        for (at, value) in edits {
            let i = at.index(bytes.len());
            bytes[i] = value;
        }
        if let Ok(m) = decode::<PolicySnapshot>(&bytes) {
            prop_assert_eq!(m.validate(), Ok(()));
        }
        decode_all_ways(&bytes);
    }

    #[test]
    fn trailing_bytes_are_rejected(s in summary(), extra in prop::collection::vec(any::<u8>(), 1..16)) {
        let mut bytes = encode(&s).unwrap();
        bytes.extend(&extra);
        match decode::<EpisodeSummary>(&bytes) {
            Err(DecodeError::TrailingBytes { count }) => prop_assert_eq!(count, extra.len()),
            other => prop_assert!(false, "{:?}", other),
        }
    }
}

#[test]
fn wrong_magic_version_and_kind_give_typed_errors() {
    let s = EpisodeSummary::random(&mut StdRng::seed_from_u64(1));
    let good = encode(&s).unwrap();

    let mut bytes = good.clone();
    bytes[0] = b'X';
    assert!(
        matches!(decode::<EpisodeSummary>(&bytes), Err(DecodeError::Magic { got }) if got == *b"XRGL")
    );
    assert!(matches!(peek_kind(&bytes), Err(DecodeError::Magic { .. })));

    let mut bytes = good.clone();
    bytes[4..6].copy_from_slice(&7u16.to_le_bytes());
    assert_eq!(peek_kind(&bytes).unwrap(), (7, EpisodeSummary::KIND));
    assert!(matches!(
        decode::<EpisodeSummary>(&bytes),
        Err(DecodeError::Version {
            got: 7,
            expected: PROTOCOL_VERSION
        })
    ));
    assert!(matches!(
        decode_any(&bytes),
        Err(DecodeError::Version { got: 7, .. })
    ));

    assert!(matches!(
        decode::<RolloutFragment>(&good),
        Err(DecodeError::Kind { got, expected }) if got == EpisodeSummary::KIND && expected == RolloutFragment::KIND
    ));
    let mut bytes = good;
    bytes[6] = 99;
    assert!(matches!(
        decode_any(&bytes),
        Err(DecodeError::UnknownKind { got: 99 })
    ));
}

#[test]
fn header_version_inside_the_body_is_checked_too() {
    let mut s = EpisodeSummary::random(&mut StdRng::seed_from_u64(2));
    s.header.protocol = PROTOCOL_VERSION + 1;
    let bytes = raw(PROTOCOL_VERSION, EpisodeSummary::KIND, &s);
    assert!(matches!(
        decode::<EpisodeSummary>(&bytes),
        Err(DecodeError::Invalid {
            source: ValidationError::Protocol { .. },
            ..
        })
    ));
}

#[test]
fn hostile_length_prefixes_fail_without_allocating() {
    // The fields before `obs`, then a varint claiming u64::MAX / 2 elements and nothing else.
    let head = (Header::new("r", "a", 0), 0u64, 1u32, 1u32, 1u32, 1u32);
    let mut bytes = raw(PROTOCOL_VERSION, RolloutFragment::KIND, &head);
    bytes.push(253);
    bytes.extend_from_slice(&(u64::MAX / 2).to_le_bytes());
    assert!(matches!(
        decode::<RolloutFragment>(&bytes),
        Err(DecodeError::Bincode(_))
    ));

    // A run id claiming an enormous string.
    let mut bytes = MAGIC.to_vec();
    bytes.extend_from_slice(&PROTOCOL_VERSION.to_le_bytes());
    bytes.extend([EpisodeSummary::KIND, 1, 253]);
    bytes.extend_from_slice(&(u64::MAX - 1).to_le_bytes());
    assert!(matches!(
        decode::<EpisodeSummary>(&bytes),
        Err(DecodeError::Bincode(_))
    ));
}

#[test]
fn float_arrays_are_contiguous_little_endian() {
    let mut f = RolloutFragment::random(
        &mut StdRng::seed_from_u64(3),
        FragmentDims {
            n_envs: 1,
            steps: 1,
            obs_dim: 3,
            act_dim: 1,
        },
    );
    f.obs = vec![1.5, -2.25, 1e-3];
    let bytes = encode(&f).unwrap();
    let want: Vec<u8> = f.obs.iter().flat_map(|v| v.to_le_bytes()).collect();
    assert!(bytes.windows(want.len()).any(|w| w == want));
}
