//! Key-expression properties: valid segments always build keys of the expected shape, and any
//! segment with a character outside `[A-Za-z0-9_.-]` is refused.

use proptest::prelude::*;
use trgail_proto::{validate_segment, KeyError, Keys, MAX_SEGMENT_LEN};

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn valid_segments_build_keys(run in "[A-Za-z0-9_.-]{1,64}", actor in "[A-Za-z0-9_.-]{1,64}") {
        let keys = Keys::new(&run).unwrap();
        let key = keys.rollout(&actor).unwrap();
        prop_assert_eq!(key.split('/').collect::<Vec<_>>(), vec!["trgail", run.as_str(), "rollout", actor.as_str()]);
        prop_assert!(key.starts_with(&keys.prefix()));
        prop_assert_eq!(keys.alive("actor", &actor).unwrap().split('/').count(), 5);
    }

    #[test]
    fn any_other_character_is_refused(
        head in "[a-z]{0,10}",
        bad in any::<char>().prop_filter("disallowed", |c| !(c.is_ascii_alphanumeric() || "_.-".contains(*c))),
        tail in "[a-z]{0,10}",
    ) {
        let s = format!("{head}{bad}{tail}");
        prop_assume!(s.len() <= MAX_SEGMENT_LEN);
        let err = Keys::new(&s).unwrap_err();
        prop_assert_eq!(err, KeyError::InvalidChar { what: "run", ch: bad, index: head.len() });
        let keys = Keys::new("r").unwrap();
        prop_assert!(keys.episodes(&s).is_err());
        prop_assert!(keys.metrics(&s).is_err());
        prop_assert!(keys.alive("actor", &s).is_err());
    }

    #[test]
    fn overlong_segments_are_refused(len in (MAX_SEGMENT_LEN + 1)..300) {
        let s = "a".repeat(len);
        prop_assert_eq!(validate_segment("id", &s), Err(KeyError::TooLong { what: "id", len, max: MAX_SEGMENT_LEN }));
    }
}
