//! [`EpisodeSummary`]: the outcome of one finished episode, for logs and evaluation curves.

use serde::{Deserialize, Serialize};

use crate::error::ValidationError;
use crate::header::Header;
use crate::message::{kind, Message};
use crate::validate::{check_dim, check_finite};

/// One finished episode of one environment of an actor.
///
/// Key: `trgail/<run>/episodes/<actor>` ([`Keys::episodes`](crate::Keys::episodes)); kind
/// [`kind::EPISODE_SUMMARY`]; protocol version 1.
///
/// Valid when `1 <= length`, `score <= length`, `success == (score > 0)` and both returns are
/// finite.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeSummary {
    /// Sender, run, sequence number, time.
    pub header: Header,
    /// Version of the policy that acted for (the end of) the episode.
    pub policy_version: u64,
    /// Index of the environment within the actor's batch.
    pub env: u32,
    /// Number of steps at which the task was achieved, `0..=length`: the paper's score.
    pub score: u32,
    /// Undiscounted sum of the dense reward.
    pub ret: f32,
    /// Undiscounted sum of the task-achievement reward.
    pub task_return: f32,
    /// Episode length in steps, at least 1.
    pub length: u32,
    /// `score > 0`.
    pub success: bool,
}

impl Message for EpisodeSummary {
    const KIND: u8 = kind::EPISODE_SUMMARY;
    const NAME: &'static str = "EpisodeSummary";

    fn header(&self) -> &Header {
        &self.header
    }

    fn validate(&self) -> Result<(), ValidationError> {
        self.header.validate()?;
        check_dim("length", self.length, 1, u32::MAX)?;
        if self.score > self.length {
            return Err(ValidationError::Score {
                score: self.score,
                length: self.length,
            });
        }
        if self.success != (self.score > 0) {
            return Err(ValidationError::Success {
                success: self.success,
                score: self.score,
            });
        }
        check_finite("ret", &[self.ret])?;
        check_finite("task_return", &[self.task_return])?;
        Ok(())
    }

    fn size_hint(&self) -> usize {
        64 + self.header.run.len() + self.header.sender.len()
    }
}

#[cfg(any(test, feature = "testing"))]
impl EpisodeSummary {
    /// A valid summary with a random header, length in 1..=100 and consistent score/success.
    pub fn random<R: rand::Rng + ?Sized>(rng: &mut R) -> Self {
        let length = rng.random_range(1..=100u32);
        let score = if rng.random_bool(0.5) {
            0
        } else {
            rng.random_range(0..=length)
        };
        Self {
            header: Header::random(rng),
            policy_version: rng.random_range(0..1_000_000),
            env: rng.random_range(0..64),
            score,
            ret: rng.random_range(-100.0..100.0),
            task_return: score as f32,
            length,
            success: score > 0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn summary() -> EpisodeSummary {
        EpisodeSummary {
            header: Header::new("r", "actor-0", 1),
            policy_version: 2,
            env: 0,
            score: 10,
            ret: -3.5,
            task_return: 10.0,
            length: 100,
            success: true,
        }
    }

    #[test]
    fn valid_and_random_summaries_pass() {
        assert_eq!(summary().validate(), Ok(()));
        let mut rng = rand::rng();
        for _ in 0..50 {
            assert_eq!(EpisodeSummary::random(&mut rng).validate(), Ok(()));
        }
    }

    #[test]
    fn invariants_are_checked() {
        let s = EpisodeSummary {
            score: 101,
            ..summary()
        };
        assert_eq!(
            s.validate(),
            Err(ValidationError::Score {
                score: 101,
                length: 100
            })
        );
        let s = EpisodeSummary {
            success: false,
            ..summary()
        };
        assert_eq!(
            s.validate(),
            Err(ValidationError::Success {
                success: false,
                score: 10
            })
        );
        let s = EpisodeSummary {
            score: 0,
            ..summary()
        };
        assert_eq!(
            s.validate(),
            Err(ValidationError::Success {
                success: true,
                score: 0
            })
        );
        let s = EpisodeSummary {
            length: 0,
            score: 0,
            success: false,
            ..summary()
        };
        assert!(matches!(
            s.validate(),
            Err(ValidationError::Dim {
                field: "length",
                ..
            })
        ));
    }

    #[test]
    fn non_finite_returns_are_rejected_by_name() {
        let s = EpisodeSummary {
            ret: f32::NAN,
            ..summary()
        };
        assert!(matches!(
            s.validate(),
            Err(ValidationError::NonFinite { field: "ret", .. })
        ));
        let s = EpisodeSummary {
            task_return: f32::NEG_INFINITY,
            ..summary()
        };
        assert!(matches!(
            s.validate(),
            Err(ValidationError::NonFinite {
                field: "task_return",
                ..
            })
        ));
    }
}
