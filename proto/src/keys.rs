//! Key expressions of a run: every topic lives under `trgail/<run>/`.
//!
//! | key | publisher | message |
//! | --- | --- | --- |
//! | `trgail/<run>/rollout/<actor>` | actor | [`RolloutFragment`](crate::RolloutFragment) |
//! | `trgail/<run>/episodes/<actor>` | actor | [`EpisodeSummary`](crate::EpisodeSummary) |
//! | `trgail/<run>/expert` | expert source | expert transitions |
//! | `trgail/<run>/policy` | learner | [`PolicySnapshot`](crate::PolicySnapshot) |
//! | `trgail/<run>/disc` | discriminator | discriminator snapshots |
//! | `trgail/<run>/metrics/<role>` | any role | metrics |
//! | `trgail/<run>/alive/<role>/<id>` | any role | liveliness token |
//!
//! Every segment (run, actor, role, id) is checked by [`validate_segment`], so a key built here
//! never holds a key-expression operator and never spans more segments than intended.

use crate::error::KeyError;

/// The first segment of every key.
pub const ROOT: &str = "trgail";

/// Longest run id or segment, in bytes.
pub const MAX_SEGMENT_LEN: usize = 64;

/// Checks that `segment` is 1 to [`MAX_SEGMENT_LEN`] bytes of `[A-Za-z0-9_.-]`.
///
/// `what` names the segment in the error (`"run"`, `"actor"`, ...).
pub fn validate_segment(what: &'static str, segment: &str) -> Result<(), KeyError> {
    if segment.is_empty() {
        return Err(KeyError::Empty { what });
    }
    if segment.len() > MAX_SEGMENT_LEN {
        return Err(KeyError::TooLong {
            what,
            len: segment.len(),
            max: MAX_SEGMENT_LEN,
        });
    }
    match segment
        .char_indices()
        .find(|&(_, c)| !(c.is_ascii_alphanumeric() || matches!(c, '_' | '.' | '-')))
    {
        Some((index, ch)) => Err(KeyError::InvalidChar { what, ch, index }),
        None => Ok(()),
    }
}

/// The key expressions of one run, built from a validated run id.
///
/// ```
/// let keys = trgail_proto::Keys::new("pusher-01").unwrap();
/// assert_eq!(keys.rollout("actor-3").unwrap(), "trgail/pusher-01/rollout/actor-3");
/// assert_eq!(keys.all(), "trgail/pusher-01/**");
/// ```
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Keys {
    run: String,
    prefix: String,
}

impl Keys {
    /// Builds the keys of run `run`, which must pass [`validate_segment`].
    pub fn new(run: &str) -> Result<Self, KeyError> {
        validate_segment("run", run)?;
        Ok(Self {
            run: run.to_owned(),
            prefix: format!("{ROOT}/{run}"),
        })
    }

    /// The run id.
    pub fn run(&self) -> &str {
        &self.run
    }

    /// `trgail/<run>`: the prefix of every key of the run.
    pub fn prefix(&self) -> String {
        self.prefix.clone()
    }

    /// `trgail/<run>/**`: everything of the run (what the recorder subscribes to).
    pub fn all(&self) -> String {
        self.join(&["**"])
    }

    /// `trgail/<run>/rollout/<actor>`: rollout fragments of one actor.
    pub fn rollout(&self, actor: &str) -> Result<String, KeyError> {
        validate_segment("actor", actor)?;
        Ok(self.join(&["rollout", actor]))
    }

    /// `trgail/<run>/rollout/*`: rollout fragments of every actor.
    pub fn rollout_all(&self) -> String {
        self.join(&["rollout", "*"])
    }

    /// `trgail/<run>/expert`: the expert stream.
    pub fn expert(&self) -> String {
        self.join(&["expert"])
    }

    /// `trgail/<run>/policy`: policy snapshots.
    pub fn policy(&self) -> String {
        self.join(&["policy"])
    }

    /// `trgail/<run>/disc`: discriminator snapshots.
    pub fn disc(&self) -> String {
        self.join(&["disc"])
    }

    /// `trgail/<run>/episodes/<actor>`: episode summaries of one actor.
    pub fn episodes(&self, actor: &str) -> Result<String, KeyError> {
        validate_segment("actor", actor)?;
        Ok(self.join(&["episodes", actor]))
    }

    /// `trgail/<run>/episodes/*`: episode summaries of every actor.
    pub fn episodes_all(&self) -> String {
        self.join(&["episodes", "*"])
    }

    /// `trgail/<run>/metrics/<role>`: metrics of one role.
    pub fn metrics(&self, role: &str) -> Result<String, KeyError> {
        validate_segment("role", role)?;
        Ok(self.join(&["metrics", role]))
    }

    /// `trgail/<run>/metrics/*`: metrics of every role.
    pub fn metrics_all(&self) -> String {
        self.join(&["metrics", "*"])
    }

    /// `trgail/<run>/status/<role>`: a role's state changes (JSON), e.g. the learner's
    /// `{"state": "finished"}` once its training ends, so the other roles stop with success.
    pub fn status(&self, role: &str) -> Result<String, KeyError> {
        validate_segment("role", role)?;
        Ok(self.join(&["status", role]))
    }

    /// `trgail/<run>/alive/<role>/<id>`: the liveliness token of one process.
    pub fn alive(&self, role: &str, id: &str) -> Result<String, KeyError> {
        validate_segment("role", role)?;
        validate_segment("id", id)?;
        Ok(self.join(&["alive", role, id]))
    }

    /// `trgail/<run>/alive/**`: the liveliness tokens of every process.
    pub fn alive_all(&self) -> String {
        self.join(&["alive", "**"])
    }

    /// `trgail/<run>/alive/<role>/*`: the liveliness tokens of every process of one role.
    pub fn alive_role(&self, role: &str) -> Result<String, KeyError> {
        validate_segment("role", role)?;
        Ok(self.join(&["alive", role, "*"]))
    }

    fn join(&self, segments: &[&str]) -> String {
        let mut key = self.prefix.clone();
        for s in segments {
            key.push('/');
            key.push_str(s);
        }
        key
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builds_every_key() {
        let k = Keys::new("run_1.a-b").unwrap();
        assert_eq!(k.run(), "run_1.a-b");
        assert_eq!(k.prefix(), "trgail/run_1.a-b");
        assert_eq!(k.all(), "trgail/run_1.a-b/**");
        assert_eq!(k.rollout("a0").unwrap(), "trgail/run_1.a-b/rollout/a0");
        assert_eq!(k.rollout_all(), "trgail/run_1.a-b/rollout/*");
        assert_eq!(k.expert(), "trgail/run_1.a-b/expert");
        assert_eq!(k.policy(), "trgail/run_1.a-b/policy");
        assert_eq!(k.disc(), "trgail/run_1.a-b/disc");
        assert_eq!(k.episodes("a0").unwrap(), "trgail/run_1.a-b/episodes/a0");
        assert_eq!(k.episodes_all(), "trgail/run_1.a-b/episodes/*");
        assert_eq!(
            k.metrics("learner").unwrap(),
            "trgail/run_1.a-b/metrics/learner"
        );
        assert_eq!(k.metrics_all(), "trgail/run_1.a-b/metrics/*");
        assert_eq!(
            k.alive("actor", "7").unwrap(),
            "trgail/run_1.a-b/alive/actor/7"
        );
        assert_eq!(k.alive_all(), "trgail/run_1.a-b/alive/**");
        assert_eq!(
            k.alive_role("actor").unwrap(),
            "trgail/run_1.a-b/alive/actor/*"
        );
    }

    #[test]
    fn rejects_bad_run_ids() {
        assert_eq!(Keys::new(""), Err(KeyError::Empty { what: "run" }));
        let long = "x".repeat(MAX_SEGMENT_LEN + 1);
        assert_eq!(
            Keys::new(&long),
            Err(KeyError::TooLong {
                what: "run",
                len: MAX_SEGMENT_LEN + 1,
                max: MAX_SEGMENT_LEN
            })
        );
        assert!(Keys::new(&"x".repeat(MAX_SEGMENT_LEN)).is_ok());
        for (bad, ch, index) in [
            ("a/b", '/', 1),
            ("*", '*', 0),
            ("ab**", '*', 2),
            ("a b", ' ', 1),
            ("é", 'é', 0),
        ] {
            assert_eq!(
                Keys::new(bad),
                Err(KeyError::InvalidChar {
                    what: "run",
                    ch,
                    index
                })
            );
        }
        for bad in ["$x", "a?b", "a#b", "a\n", "a:b"] {
            assert!(
                matches!(Keys::new(bad), Err(KeyError::InvalidChar { .. })),
                "{bad}"
            );
        }
    }

    #[test]
    fn rejects_bad_segments_naming_them() {
        let k = Keys::new("r").unwrap();
        assert_eq!(k.rollout(""), Err(KeyError::Empty { what: "actor" }));
        assert_eq!(
            k.episodes("a/b"),
            Err(KeyError::InvalidChar {
                what: "actor",
                ch: '/',
                index: 1
            })
        );
        assert_eq!(
            k.metrics("*"),
            Err(KeyError::InvalidChar {
                what: "role",
                ch: '*',
                index: 0
            })
        );
        assert_eq!(k.alive("", "1"), Err(KeyError::Empty { what: "role" }));
        assert_eq!(
            k.alive("actor", "**"),
            Err(KeyError::InvalidChar {
                what: "id",
                ch: '*',
                index: 0
            })
        );
        assert_eq!(
            k.alive_role("a b"),
            Err(KeyError::InvalidChar {
                what: "role",
                ch: ' ',
                index: 1
            })
        );
    }

    #[test]
    fn error_messages_name_the_segment() {
        let e = Keys::new("a/b").unwrap_err().to_string();
        assert!(e.contains("run") && e.contains("'/'"), "{e}");
    }
}
