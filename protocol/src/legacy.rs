//! Messages written by older envelope versions, upgraded to today's layout before they
//! are decoded (see [`crate::codec::ENVELOPE_VERSION`] for what changed when).

use serde::{Deserialize, Serialize};

use crate::codec::{CodecError, WireMessage, config};
use crate::messages::{Job, ProblemRef};

/// A [`Job`] as envelope version 1 laid it out: no work limits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct JobV1 {
    pub id: String,
    pub problem: ProblemRef,
    pub workcell: String,
    pub time_limit: Option<f64>,
    pub execute: bool,
}

impl From<JobV1> for Job {
    fn from(j: JobV1) -> Job {
        Job {
            id: j.id,
            problem: j.problem,
            workcell: j.workcell,
            time_limit: j.time_limit,
            execute: j.execute,
            move_limit: None,
            node_limit: None,
        }
    }
}

/// The payload of a `kind` message written by envelope `version`, re-encoded in today's
/// layout; `None` where the layout has not changed since (decode it as it is).
pub(crate) fn upgrade(
    version: u8,
    kind: u16,
    payload: &[u8],
) -> Result<Option<Vec<u8>>, CodecError> {
    if version >= 2 || kind != Job::KIND {
        return Ok(None);
    }
    let (old, used) =
        bincode::serde::decode_from_slice::<JobV1, _>(payload, config()).map_err(|e| {
            CodecError::Payload {
                kind: "Job (envelope version 1)",
                detail: e.to_string(),
            }
        })?;
    if used != payload.len() {
        return Err(CodecError::Trailing {
            kind: "Job (envelope version 1)",
            extra: payload.len() - used,
        });
    }
    bincode::serde::encode_to_vec(Job::from(old), config())
        .map(Some)
        .map_err(|e| CodecError::Encode {
            kind: Job::NAME,
            detail: e.to_string(),
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec::{HEADER_LEN, MAGIC, decode};
    use crate::messages::{AnyMessage, SessionEnd};

    fn envelope(version: u8, kind: u16, payload: &[u8]) -> Vec<u8> {
        let mut out = MAGIC.to_vec();
        out.push(version);
        out.extend_from_slice(&kind.to_le_bytes());
        out.extend_from_slice(payload);
        assert_eq!(out.len(), HEADER_LEN + payload.len());
        out
    }

    #[test]
    fn a_version_one_job_decodes_without_work_limits() {
        let old = JobV1 {
            id: "j7".into(),
            problem: ProblemRef::Stored("s1".into()),
            workcell: "cell-b".into(),
            time_limit: Some(3.0),
            execute: true,
        };
        let payload = bincode::serde::encode_to_vec(&old, config()).unwrap();
        let bytes = envelope(1, Job::KIND, &payload);
        let job: Job = decode(&bytes).unwrap();
        assert_eq!(job, Job::from(old.clone()));
        assert_eq!((job.move_limit, job.node_limit), (None, None));
        // the store's untyped path upgrades it too
        assert_eq!(AnyMessage::decode(&bytes).unwrap(), AnyMessage::Job(job));
        // a version-1 job with a byte missing names the old layout
        let err = decode::<Job>(&bytes[..bytes.len() - 1]).unwrap_err();
        assert!(err.to_string().contains("envelope version 1"), "{err}");
    }

    #[test]
    fn other_version_one_messages_decode_as_they_are_and_newer_versions_are_refused() {
        let end = SessionEnd {
            bench: "bench-1".into(),
            session: "s1".into(),
            t: 12.5,
            utterances: 4,
        };
        let payload = bincode::serde::encode_to_vec(&end, config()).unwrap();
        let v1 = envelope(1, SessionEnd::KIND, &payload);
        assert_eq!(decode::<SessionEnd>(&v1).unwrap(), end);
        let v3 = envelope(3, SessionEnd::KIND, &payload);
        let err = decode::<SessionEnd>(&v3).unwrap_err();
        assert_eq!(err, CodecError::UnknownVersion { found: 3 });
        assert!(err.to_string().contains("versions 1 to 2"), "{err}");
    }
}
