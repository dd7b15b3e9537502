//! The wire codec: a versioned envelope around a bincode 2 (serde) payload.
//!
//! ```text
//! byte 0..2  magic  b"DU"
//! byte 2     envelope version (ENVELOPE_VERSION; older ones down to OLDEST_ENVELOPE_VERSION
//!            are read and upgraded, see `legacy`)
//! byte 3..5  message kind, u16 little-endian (WireMessage::KIND)
//! byte 5..   bincode 2, standard config, of the message
//! ```
//! Decoding checks all three before touching the payload, rejects trailing bytes, and names
//! what it found in the error.

use serde::{Serialize, de::DeserializeOwned};
use thiserror::Error;

/// The envelope version this build writes (and reads).
///
/// - 1: the first layout.
/// - 2: [`crate::messages::Job`] gained its work limits (`move_limit`, `node_limit`); every
///   other message is laid out as in version 1.
pub const ENVELOPE_VERSION: u8 = 2;
/// The oldest envelope version this build still reads: a version-1 message is decoded in
/// its own layout and upgraded (a version-1 job has no work limits), so stores and peers
/// of the previous release keep working.
pub const OLDEST_ENVELOPE_VERSION: u8 = 1;
/// First two bytes of every Duet message.
pub const MAGIC: [u8; 2] = *b"DU";
pub(crate) const HEADER_LEN: usize = 5;

/// A message type that crosses the wire.
pub trait WireMessage: Serialize + DeserializeOwned {
    /// Unique kind number, written into the envelope.
    const KIND: u16;
    /// Type name, for errors.
    const NAME: &'static str;
}

/// What went wrong decoding (or, rarely, encoding) a message.
#[derive(Debug, Error, PartialEq)]
#[non_exhaustive]
pub enum CodecError {
    /// Fewer bytes than an envelope header.
    #[error("message too short: {len} bytes, an envelope needs at least {HEADER_LEN}")]
    Truncated {
        /// Bytes received.
        len: usize,
    },
    /// Not a Duet message.
    #[error("not a Duet message: magic bytes {found:02x?}, expected {MAGIC:02x?}")]
    BadMagic {
        /// The first two bytes.
        found: [u8; 2],
    },
    /// Written by a newer (or unknown) protocol version.
    #[error(
        "unknown envelope version {found} (this build reads versions {OLDEST_ENVELOPE_VERSION} to {ENVELOPE_VERSION})"
    )]
    UnknownVersion {
        /// Version byte found.
        found: u8,
    },
    /// A kind number no message type has.
    #[error("unknown message kind {kind}")]
    UnknownKind {
        /// Kind found.
        kind: u16,
    },
    /// A known kind, but not the one the reader expected.
    #[error("expected a {expected} message (kind {expected_kind}), got kind {found}")]
    WrongKind {
        /// Name of the expected type.
        expected: &'static str,
        /// Its kind.
        expected_kind: u16,
        /// Kind found.
        found: u16,
    },
    /// The payload does not decode as the kind's type.
    #[error("malformed {kind} payload: {detail}")]
    Payload {
        /// Type name.
        kind: &'static str,
        /// What bincode said.
        detail: String,
    },
    /// Bytes left after the payload.
    #[error("{kind} message has {extra} trailing bytes")]
    Trailing {
        /// Type name.
        kind: &'static str,
        /// Bytes left over.
        extra: usize,
    },
    /// Encoding failed (a type that bincode cannot represent).
    #[error("cannot encode {kind}: {detail}")]
    Encode {
        /// Type name.
        kind: &'static str,
        /// What bincode said.
        detail: String,
    },
}

/// Largest payload the decoder will allocate for (a plan with dense trajectories fits).
pub const MAX_PAYLOAD: usize = 256 << 20;

pub(crate) fn config() -> impl bincode::config::Config {
    bincode::config::standard().with_limit::<MAX_PAYLOAD>()
}

/// Encodes a message into a fresh buffer.
pub fn encode<T: WireMessage>(msg: &T) -> Result<Vec<u8>, CodecError> {
    let mut out = Vec::with_capacity(64);
    encode_into(msg, &mut out)?;
    Ok(out)
}

/// Encodes a message, appending to `out` (reuse the buffer on hot paths).
pub fn encode_into<T: WireMessage>(msg: &T, out: &mut Vec<u8>) -> Result<(), CodecError> {
    out.extend_from_slice(&MAGIC);
    out.push(ENVELOPE_VERSION);
    out.extend_from_slice(&T::KIND.to_le_bytes());
    bincode::serde::encode_into_std_write(msg, out, config()).map_err(|e| CodecError::Encode {
        kind: T::NAME,
        detail: e.to_string(),
    })?;
    Ok(())
}

/// Reads the envelope: `(kind, payload)`, checking magic and version.
pub fn peek_kind(bytes: &[u8]) -> Result<(u16, &[u8]), CodecError> {
    peek(bytes).map(|(_, kind, payload)| (kind, payload))
}

/// Reads the envelope: `(version, kind, payload)`, checking magic and version.
pub fn peek(bytes: &[u8]) -> Result<(u8, u16, &[u8]), CodecError> {
    if bytes.len() < HEADER_LEN {
        return Err(CodecError::Truncated { len: bytes.len() });
    }
    let magic = [bytes[0], bytes[1]];
    if magic != MAGIC {
        return Err(CodecError::BadMagic { found: magic });
    }
    let version = bytes[2];
    if !(OLDEST_ENVELOPE_VERSION..=ENVELOPE_VERSION).contains(&version) {
        return Err(CodecError::UnknownVersion { found: version });
    }
    let kind = u16::from_le_bytes([bytes[3], bytes[4]]);
    Ok((version, kind, &bytes[HEADER_LEN..]))
}

/// Decodes a message of type `T`.
pub fn decode<T: WireMessage>(bytes: &[u8]) -> Result<T, CodecError> {
    let (version, kind, payload) = peek(bytes)?;
    if kind != T::KIND {
        if !crate::messages::KINDS.iter().any(|(k, _)| *k == kind) {
            return Err(CodecError::UnknownKind { kind });
        }
        return Err(CodecError::WrongKind {
            expected: T::NAME,
            expected_kind: T::KIND,
            found: kind,
        });
    }
    let upgraded = crate::legacy::upgrade(version, kind, payload)?;
    let payload = upgraded.as_deref().unwrap_or(payload);
    let (msg, used) =
        bincode::serde::decode_from_slice::<T, _>(payload, config()).map_err(|e| {
            CodecError::Payload {
                kind: T::NAME,
                detail: e.to_string(),
            }
        })?;
    if used != payload.len() {
        return Err(CodecError::Trailing {
            kind: T::NAME,
            extra: payload.len() - used,
        });
    }
    Ok(msg)
}
