//! Shape and finiteness checks of a [`RolloutFragment`].
//!
//! Checks run cheapest first and stop at the first failure: header, dimensions, array lengths,
//! the `final_obs_index` bookkeeping, then every float.

use super::{RolloutFragment, MAX_ACT_DIM, MAX_N_ENVS, MAX_OBS_DIM, MAX_STEPS, MAX_TRANSITIONS};
use crate::error::ValidationError;
use crate::validate::{check_dim, check_finite, check_len};

/// Every check of [`Message::validate`](crate::Message::validate) for a fragment.
pub(crate) fn validate_fragment(f: &RolloutFragment) -> Result<(), ValidationError> {
    f.header.validate()?;

    check_dim("n_envs", f.n_envs, 1, MAX_N_ENVS)?;
    check_dim("steps", f.steps, 1, MAX_STEPS)?;
    check_dim("obs_dim", f.obs_dim, 1, MAX_OBS_DIM)?;
    check_dim("act_dim", f.act_dim, 1, MAX_ACT_DIM)?;
    // All factors are bounded above, so these products cannot overflow a u64.
    let transitions = u64::from(f.steps) * u64::from(f.n_envs);
    if transitions > MAX_TRANSITIONS {
        return Err(ValidationError::TooManyTransitions {
            steps: f.steps,
            n_envs: f.n_envs,
            transitions,
            max: MAX_TRANSITIONS,
        });
    }
    let obs_dim = u64::from(f.obs_dim);

    check_len("obs", f.obs.len(), transitions * obs_dim)?;
    check_len("action", f.action.len(), transitions * u64::from(f.act_dim))?;
    check_len("logp", f.logp.len(), transitions)?;
    check_len("task_reward", f.task_reward.len(), transitions)?;
    check_len("dense_reward", f.dense_reward.len(), transitions)?;
    check_len("terminated", f.terminated.len(), transitions)?;
    check_len("truncated", f.truncated.len(), transitions)?;
    check_len("next_obs", f.next_obs.len(), u64::from(f.n_envs) * obs_dim)?;

    check_final_obs_index(f, transitions)?;
    check_len(
        "final_obs",
        f.final_obs.len(),
        f.final_obs_index.len() as u64 * obs_dim,
    )?;

    check_finite("obs", &f.obs)?;
    check_finite("action", &f.action)?;
    check_finite("logp", &f.logp)?;
    check_finite("task_reward", &f.task_reward)?;
    check_finite("dense_reward", &f.dense_reward)?;
    check_finite("final_obs", &f.final_obs)?;
    check_finite("next_obs", &f.next_obs)?;
    Ok(())
}

/// `final_obs_index` must list, strictly increasing, exactly the steps that ended an episode.
/// Assumes `terminated` and `truncated` have `transitions` elements.
fn check_final_obs_index(f: &RolloutFragment, transitions: u64) -> Result<(), ValidationError> {
    let mut previous: Option<u32> = None;
    for (position, &index) in f.final_obs_index.iter().enumerate() {
        if let Some(previous) = previous.filter(|&p| index <= p) {
            return Err(ValidationError::FinalObsIndexOrder {
                position,
                index,
                previous,
            });
        }
        if u64::from(index) >= transitions {
            return Err(ValidationError::FinalObsIndexRange {
                position,
                index,
                transitions,
            });
        }
        if !f.is_done(index as usize) {
            return Err(ValidationError::FinalObsIndexNotDone { position, index });
        }
        previous = Some(index);
    }
    // The listed entries are distinct, increasing done steps; walk the done steps alongside
    // them and name the first one not listed.
    let mut listed = f.final_obs_index.iter().peekable();
    for i in (0..f.terminated.len()).filter(|&i| f.is_done(i)) {
        if listed.next_if(|&&k| k as usize == i).is_none() {
            return Err(ValidationError::FinalObsMissing { index: i as u64 });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fragment::FragmentDims;
    use crate::validate::check_finite;
    use crate::header::Header;
    use crate::Message;
    use rand::SeedableRng;

    fn fragment() -> RolloutFragment {
        let mut rng = rand::rngs::StdRng::seed_from_u64(7);
        let dims = FragmentDims {
            n_envs: 3,
            steps: 5,
            obs_dim: 4,
            act_dim: 2,
        };
        let mut f = RolloutFragment::random(&mut rng, dims);
        // Make sure there is a done step to play with: env 1 terminates at t = 2.
        f.terminated = vec![false; 15];
        f.truncated = vec![false; 15];
        f.terminated[7] = true;
        f.final_obs_index = vec![7];
        f.final_obs = vec![0.5; 4];
        f
    }

    #[test]
    fn finite_check_names_index_and_value() {
        assert_eq!(check_finite("x", &[0.0, 1.0]), Ok(()));
        assert_eq!(check_finite("x", &[]), Ok(()));
        let e = check_finite("x", &[0.0, f32::INFINITY, f32::NAN]);
        assert_eq!(
            e,
            Err(ValidationError::NonFinite {
                field: "x",
                index: 1,
                value: f32::INFINITY
            })
        );
    }

    #[test]
    fn valid_fragment_passes() {
        assert_eq!(fragment().validate(), Ok(()));
    }

    #[test]
    fn dims_out_of_bounds_are_rejected() {
        let mut f = fragment();
        f.obs_dim = 0;
        assert!(matches!(
            f.validate(),
            Err(ValidationError::Dim {
                field: "obs_dim",
                value: 0,
                ..
            })
        ));
        let mut f = fragment();
        f.act_dim = MAX_ACT_DIM + 1;
        assert!(matches!(
            f.validate(),
            Err(ValidationError::Dim {
                field: "act_dim",
                ..
            })
        ));
        let mut f = fragment();
        f.n_envs = 0;
        assert!(matches!(
            f.validate(),
            Err(ValidationError::Dim {
                field: "n_envs",
                ..
            })
        ));
        let mut f = fragment();
        f.steps = MAX_STEPS;
        f.n_envs = MAX_N_ENVS;
        assert!(matches!(
            f.validate(),
            Err(ValidationError::TooManyTransitions { .. })
        ));
    }

    #[test]
    fn wrong_lengths_are_rejected_naming_the_field() {
        type Mutation = (&'static str, fn(&mut RolloutFragment));
        let cases: [Mutation; 10] = [
            ("obs", |f| f.obs.push(0.0)),
            ("action", |f| {
                f.action.pop();
            }),
            ("logp", |f| f.logp.push(0.0)),
            ("task_reward", |f| f.task_reward.clear()),
            ("dense_reward", |f| f.dense_reward.push(0.0)),
            ("terminated", |f| f.terminated.push(false)),
            ("truncated", |f| {
                f.truncated.pop();
            }),
            ("next_obs", |f| f.next_obs.push(0.0)),
            ("final_obs", |f| f.final_obs.push(0.0)),
            ("final_obs", |f| f.final_obs.clear()),
        ];
        for (name, mutate) in cases {
            let mut f = fragment();
            mutate(&mut f);
            match f.validate() {
                Err(ValidationError::Length { field, .. }) => assert_eq!(field, name),
                other => panic!("{name}: {other:?}"),
            }
        }
    }

    #[test]
    fn final_obs_index_bookkeeping_is_checked() {
        let mut f = fragment();
        f.final_obs_index = vec![20];
        assert!(matches!(
            f.validate(),
            Err(ValidationError::FinalObsIndexRange { index: 20, .. })
        ));
        let mut f = fragment();
        f.final_obs_index = vec![3];
        assert!(matches!(
            f.validate(),
            Err(ValidationError::FinalObsIndexNotDone { index: 3, .. })
        ));
        let mut f = fragment();
        f.truncated[9] = true;
        assert_eq!(
            f.validate(),
            Err(ValidationError::FinalObsMissing { index: 9 })
        );
        f.final_obs_index = vec![9, 7];
        f.final_obs = vec![0.5; 8];
        assert_eq!(
            f.validate(),
            Err(ValidationError::FinalObsIndexOrder {
                position: 1,
                index: 7,
                previous: 9
            })
        );
        f.final_obs_index = vec![7, 7];
        assert!(matches!(
            f.validate(),
            Err(ValidationError::FinalObsIndexOrder { .. })
        ));
        f.final_obs_index = vec![7, 9];
        assert_eq!(f.validate(), Ok(()));
        let mut f = fragment();
        f.final_obs_index.clear();
        f.final_obs.clear();
        assert_eq!(
            f.validate(),
            Err(ValidationError::FinalObsMissing { index: 7 })
        );
    }

    #[test]
    fn bad_header_is_rejected() {
        let mut f = fragment();
        f.header = Header {
            protocol: 0,
            ..f.header
        };
        assert_eq!(
            f.validate(),
            Err(ValidationError::Protocol {
                got: 0,
                expected: 1
            })
        );
    }
}
