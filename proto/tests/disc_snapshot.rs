//! `DiscriminatorSnapshot` through the codec: roundtrip, every truncation,
//! and its invariants.

use proptest::prelude::*;
use rand::rngs::StdRng;
use rand::SeedableRng;
use trgail_proto::{decode, decode_any, encode, AnyMessage, DiscriminatorSnapshot, Message, ValidationError};

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn roundtrip_and_truncations(seed in any::<u64>()) {
        let d = DiscriminatorSnapshot::random(&mut StdRng::seed_from_u64(seed));
        let bytes = encode(&d).unwrap();
        prop_assert_eq!(decode::<DiscriminatorSnapshot>(&bytes).unwrap(), d.clone());
        prop_assert_eq!(decode_any(&bytes).unwrap(), AnyMessage::DiscriminatorSnapshot(d));
        for n in 0..bytes.len() {
            prop_assert!(decode::<DiscriminatorSnapshot>(&bytes[..n]).is_err());
        }
    }
}

#[test]
fn invariants_are_checked() {
    let good = DiscriminatorSnapshot::random(&mut StdRng::seed_from_u64(9));
    assert_eq!(good.validate(), Ok(()));
    let mut d = good.clone();
    d.weights.clear();
    assert_eq!(d.validate(), Err(ValidationError::Empty { field: "weights" }));
    let mut d = good.clone();
    d.act_high[0] = d.act_low[0] - 1.0;
    assert!(matches!(d.validate(), Err(ValidationError::Range { field: "act_high", .. })));
    let mut d = good.clone();
    d.act_low[0] = f32::NAN;
    assert!(encode(&d).is_err());
    let mut d = good;
    d.act_low.pop();
    assert!(matches!(d.validate(), Err(ValidationError::Length { field: "act_low", .. })));
}
