//! The versioned codec: a 7-byte prefix, then the bincode-2 serde body.
//!
//! ```text
//! offset 0  4 bytes  magic b"TRGL"
//! offset 4  2 bytes  protocol version, u16 little-endian
//! offset 6  1 byte   message kind (Message::KIND)
//! offset 7  ...      bincode::serde body, config::standard() (varint integers,
//!                    f32 as 4 little-endian bytes, so float arrays are contiguous LE f32)
//! ```
//!
//! [`encode`] validates before writing, [`decode`] validates after reading: neither an invalid
//! message nor a panic can come out of either, whatever the input.

use bincode::config::{self, Config};
use bincode::enc::write::Writer;

use crate::error::{DecodeError, EncodeError};
use crate::header::PROTOCOL_VERSION;
use crate::any::AnyMessage;
use crate::message::Message;
use crate::{DiscriminatorSnapshot, EpisodeSummary, ExpertBatch, PolicySnapshot, RolloutFragment};

/// First four bytes of every encoded message.
pub const MAGIC: [u8; 4] = *b"TRGL";

/// Length of the fixed prefix: magic, version, kind.
pub const PREFIX_LEN: usize = 7;

/// Largest body [`encode`] writes and [`decode`] reads: 512 MiB. Also the bincode decode
/// limit, so a hostile length prefix cannot make the decoder allocate more.
pub const MAX_BODY_BYTES: usize = 512 << 20;

/// bincode configuration of the body on decode: standard, with the size limit.
fn decode_config() -> impl Config {
    config::standard().with_limit::<MAX_BODY_BYTES>()
}

/// Appends to a `Vec<u8>` without the per-call overhead of `std::io::Write`.
struct VecWriter<'a>(&'a mut Vec<u8>);

impl Writer for VecWriter<'_> {
    fn write(&mut self, bytes: &[u8]) -> Result<(), bincode::error::EncodeError> {
        self.0.extend_from_slice(bytes);
        Ok(())
    }
}

/// Validates `msg`, then writes the prefix and its bincode body.
///
/// Fails with [`EncodeError::Invalid`] for an invalid message (nothing invalid is ever sent)
/// and [`EncodeError::TooLarge`] for a body over [`MAX_BODY_BYTES`].
pub fn encode<M: Message>(msg: &M) -> Result<Vec<u8>, EncodeError> {
    msg.validate().map_err(|source| EncodeError::Invalid {
        message: M::NAME,
        source,
    })?;
    let mut out = Vec::with_capacity(PREFIX_LEN.saturating_add(msg.size_hint()));
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&PROTOCOL_VERSION.to_le_bytes());
    out.push(M::KIND);
    bincode::serde::encode_into_writer(msg, VecWriter(&mut out), config::standard())?;
    let len = out.len() - PREFIX_LEN;
    if len > MAX_BODY_BYTES {
        return Err(EncodeError::TooLarge {
            len,
            max: MAX_BODY_BYTES,
        });
    }
    Ok(out)
}

/// Reads the prefix: `(protocol version, kind)`, for routers and recorders that file messages
/// without decoding them. Checks only the length and the magic, not the version.
pub fn peek_kind(bytes: &[u8]) -> Result<(u16, u8), DecodeError> {
    split_prefix(bytes).map(|(version, kind, _)| (version, kind))
}

/// Decodes a message of type `M`: checks magic, version ([`DecodeError::Version`]) and kind
/// ([`DecodeError::Kind`]), reads the body under the size limit, rejects trailing bytes, then
/// validates ([`DecodeError::Invalid`]).
pub fn decode<M: Message>(bytes: &[u8]) -> Result<M, DecodeError> {
    let (kind, body) = split_checked(bytes)?;
    if kind != M::KIND {
        return Err(DecodeError::Kind {
            got: kind,
            expected: M::KIND,
        });
    }
    decode_body(body)
}

/// Decodes a message of any known kind, as [`decode`] does; an unknown kind gives
/// [`DecodeError::UnknownKind`].
pub fn decode_any(bytes: &[u8]) -> Result<AnyMessage, DecodeError> {
    let (kind, body) = split_checked(bytes)?;
    match kind {
        RolloutFragment::KIND => decode_body::<RolloutFragment>(body).map(AnyMessage::from),
        EpisodeSummary::KIND => decode_body::<EpisodeSummary>(body).map(AnyMessage::from),
        PolicySnapshot::KIND => decode_body::<PolicySnapshot>(body).map(AnyMessage::from),
        ExpertBatch::KIND => decode_body::<ExpertBatch>(body).map(AnyMessage::from),
        DiscriminatorSnapshot::KIND => decode_body::<DiscriminatorSnapshot>(body).map(AnyMessage::from),
        got => Err(DecodeError::UnknownKind { got }),
    }
}

/// Splits `bytes` into version, kind and body, checking length and magic.
fn split_prefix(bytes: &[u8]) -> Result<(u16, u8, &[u8]), DecodeError> {
    let truncated = || DecodeError::Truncated {
        len: bytes.len(),
        needed: PREFIX_LEN,
    };
    let (magic, rest) = bytes.split_first_chunk::<4>().ok_or_else(truncated)?;
    let (version, rest) = rest.split_first_chunk::<2>().ok_or_else(truncated)?;
    let (&kind, body) = rest.split_first().ok_or_else(truncated)?;
    if *magic != MAGIC {
        return Err(DecodeError::Magic { got: *magic });
    }
    Ok((u16::from_le_bytes(*version), kind, body))
}

/// [`split_prefix`], then checks the version: `(kind, body)`.
fn split_checked(bytes: &[u8]) -> Result<(u8, &[u8]), DecodeError> {
    let (version, kind, body) = split_prefix(bytes)?;
    if version != PROTOCOL_VERSION {
        return Err(DecodeError::Version {
            got: version,
            expected: PROTOCOL_VERSION,
        });
    }
    Ok((kind, body))
}

/// Decodes and validates a body that must fill `body` exactly.
fn decode_body<M: Message>(body: &[u8]) -> Result<M, DecodeError> {
    if body.len() > MAX_BODY_BYTES {
        return Err(DecodeError::TooLarge {
            len: body.len(),
            max: MAX_BODY_BYTES,
        });
    }
    let (msg, read): (M, usize) = bincode::serde::decode_from_slice(body, decode_config())?;
    if read != body.len() {
        return Err(DecodeError::TrailingBytes {
            count: body.len().saturating_sub(read),
        });
    }
    msg.validate().map_err(|source| DecodeError::Invalid {
        message: M::NAME,
        source,
    })?;
    Ok(msg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::ValidationError;
    use crate::header::Header;

    fn summary() -> EpisodeSummary {
        EpisodeSummary {
            header: Header::new("r", "a", 1),
            policy_version: 2,
            env: 0,
            score: 3,
            ret: 1.0,
            task_return: 3.0,
            length: 100,
            success: true,
        }
    }

    #[test]
    fn prefix_layout() {
        let s = summary();
        let bytes = encode(&s).unwrap();
        assert_eq!(&bytes[..4], b"TRGL");
        assert_eq!(&bytes[4..6], &PROTOCOL_VERSION.to_le_bytes());
        assert_eq!(bytes[6], EpisodeSummary::KIND);
        assert_eq!(
            peek_kind(&bytes).unwrap(),
            (PROTOCOL_VERSION, EpisodeSummary::KIND)
        );
        let body = bincode::serde::encode_to_vec(&s, config::standard()).unwrap();
        assert_eq!(&bytes[PREFIX_LEN..], &body[..]);
    }

    #[test]
    fn roundtrip_and_decode_any() {
        let s = summary();
        let bytes = encode(&s).unwrap();
        assert_eq!(decode::<EpisodeSummary>(&bytes).unwrap(), s);
        let any = decode_any(&bytes).unwrap();
        assert_eq!(any.kind(), EpisodeSummary::KIND);
        assert_eq!(any.name(), "EpisodeSummary");
        assert_eq!(any.header(), &s.header);
        assert_eq!(any, AnyMessage::EpisodeSummary(s));
    }

    #[test]
    fn encode_refuses_invalid_messages() {
        let s = EpisodeSummary {
            ret: f32::NAN,
            ..summary()
        };
        match encode(&s) {
            Err(EncodeError::Invalid {
                message: "EpisodeSummary",
                source: ValidationError::NonFinite { field: "ret", .. },
            }) => {}
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn prefix_errors() {
        assert!(matches!(
            peek_kind(b"TRGL\x01\x00"),
            Err(DecodeError::Truncated { len: 6, needed: 7 })
        ));
        assert!(matches!(
            peek_kind(b""),
            Err(DecodeError::Truncated { len: 0, .. })
        ));
        assert!(matches!(
            peek_kind(b"TRGX\x01\x00\x02"),
            Err(DecodeError::Magic {
                got: [b'T', b'R', b'G', b'X']
            })
        ));
        assert_eq!(peek_kind(b"TRGL\x09\x00\x02").unwrap(), (9, 2));
        let mut bytes = encode(&summary()).unwrap();
        bytes[6] = 200;
        assert!(matches!(
            decode_any(&bytes),
            Err(DecodeError::UnknownKind { got: 200 })
        ));
        assert!(matches!(
            decode::<RolloutFragment>(&encode(&summary()).unwrap()),
            Err(DecodeError::Kind {
                got: 2,
                expected: 1
            })
        ));
    }
}
