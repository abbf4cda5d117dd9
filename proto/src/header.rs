//! The header every message carries: who sent it, in which run, in what order, when.

use std::time::{SystemTime, UNIX_EPOCH};

use serde::{Deserialize, Serialize};

use crate::error::ValidationError;
use crate::keys::validate_segment;

/// Version of the wire protocol. Bumped on any change to a message's layout or meaning; a peer
/// of another version is rejected, never misread.
pub const PROTOCOL_VERSION: u16 = 1;

/// The header of every message.
///
/// Valid when `protocol == PROTOCOL_VERSION` and `run` and `sender` pass
/// [`validate_segment`] (1 to 64 bytes of `[A-Za-z0-9_.-]`), so both can name keys and files.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Header {
    /// Protocol version the sender speaks: [`PROTOCOL_VERSION`].
    pub protocol: u16,
    /// Run id, as in the key prefix `trgail/<run>/`.
    pub run: String,
    /// The sending process, e.g. `"actor-3"`; with `seq` it identifies a message.
    pub sender: String,
    /// Per-sender sequence number, increasing by one per message the sender publishes on a key.
    pub seq: u64,
    /// Wall-clock send time, ns since the UNIX epoch.
    pub time_ns: u64,
}

impl Header {
    /// A header of the current [`PROTOCOL_VERSION`], stamped with the wall-clock time now.
    ///
    /// The names are not checked here; [`Message::validate`](crate::Message::validate) (and so
    /// [`encode`](crate::encode)) checks them.
    pub fn new(run: impl Into<String>, sender: impl Into<String>, seq: u64) -> Self {
        Self {
            protocol: PROTOCOL_VERSION,
            run: run.into(),
            sender: sender.into(),
            seq,
            time_ns: now_ns(),
        }
    }

    /// Checks the protocol version and the run and sender names.
    pub fn validate(&self) -> Result<(), ValidationError> {
        if self.protocol != PROTOCOL_VERSION {
            return Err(ValidationError::Protocol {
                got: self.protocol,
                expected: PROTOCOL_VERSION,
            });
        }
        validate_segment("run", &self.run).map_err(ValidationError::Name)?;
        validate_segment("sender", &self.sender).map_err(ValidationError::Name)?;
        Ok(())
    }
}

/// Wall-clock time in ns since the UNIX epoch; 0 if the clock is before the epoch, saturating
/// at `u64::MAX` (the year 2554).
pub fn now_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX))
        .unwrap_or(0)
}

#[cfg(any(test, feature = "testing"))]
impl Header {
    /// A valid header with random run, sender, sequence number and time.
    pub fn random<R: rand::Rng + ?Sized>(rng: &mut R) -> Self {
        Self {
            protocol: PROTOCOL_VERSION,
            run: format!("run-{}", rng.random_range(0..1000u32)),
            sender: format!("actor-{}", rng.random_range(0..64u32)),
            seq: rng.random(),
            time_ns: rng.random(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::KeyError;

    #[test]
    fn new_stamps_version_and_time() {
        let before = now_ns();
        let h = Header::new("run", "learner", 5);
        assert_eq!(h.protocol, PROTOCOL_VERSION);
        assert_eq!(
            (h.run.as_str(), h.sender.as_str(), h.seq),
            ("run", "learner", 5)
        );
        assert!(h.time_ns >= before && h.time_ns > 1_600_000_000_000_000_000);
        assert_eq!(h.validate(), Ok(()));
    }

    #[test]
    fn rejects_other_versions_and_bad_names() {
        let mut h = Header::new("run", "a", 0);
        h.protocol = 2;
        assert_eq!(
            h.validate(),
            Err(ValidationError::Protocol {
                got: 2,
                expected: 1
            })
        );
        let h = Header::new("", "a", 0);
        assert_eq!(
            h.validate(),
            Err(ValidationError::Name(KeyError::Empty { what: "run" }))
        );
        let h = Header::new("r", "", 0);
        assert_eq!(
            h.validate(),
            Err(ValidationError::Name(KeyError::Empty { what: "sender" }))
        );
        let h = Header::new("r", "a/b", 0);
        assert!(matches!(
            h.validate(),
            Err(ValidationError::Name(KeyError::InvalidChar {
                what: "sender",
                ..
            }))
        ));
    }

    #[test]
    fn random_is_valid() {
        let mut rng = rand::rng();
        for _ in 0..20 {
            assert_eq!(Header::random(&mut rng).validate(), Ok(()));
        }
    }
}
