//! On-disk cache of built roadmaps (bincode 2 + serde), keyed by BLAKE3.

use std::path::{Path, PathBuf};

use super::{RoadmapOptions, Roadmaps, Target};
use crate::{RobotsError, Workcell};

/// Bumped whenever the stored layout or the build algorithm changes.
const FORMAT_VERSION: u32 = 2;

/// Hex key of a build: BLAKE3 over the format version, the workcell's sources, every target
/// (name and pose) and the options.
pub(crate) fn key_hex(cell: &Workcell, targets: &[Target], options: &RoadmapOptions) -> String {
    let mut h = blake3::Hasher::new();
    h.update(&FORMAT_VERSION.to_le_bytes());
    h.update(&cell.source_hash());
    for t in targets {
        h.update(&(t.name.len() as u64).to_le_bytes());
        h.update(t.name.as_bytes());
        let p = t.world_from_tcp.translation.vector;
        let q = t.world_from_tcp.rotation.coords;
        for x in p.iter().chain(q.iter()) {
            h.update(&x.to_le_bytes());
        }
    }
    let opts = format!("{options:?}");
    h.update(opts.as_bytes());
    h.finalize().to_hex().to_string()
}

impl Roadmaps {
    /// The cache file a build would use in `dir`.
    pub fn cache_path(
        dir: &Path,
        cell: &Workcell,
        targets: &[Target],
        options: &RoadmapOptions,
    ) -> PathBuf {
        dir.join(format!("roadmaps-{}.bin", key_hex(cell, targets, options)))
    }

    /// Loads the roadmaps from `dir` when a file with the same key exists, else builds them
    /// and stores them (written to a temporary file, then renamed, so readers never see a
    /// partial file). Returns the roadmaps and whether the cache was hit. An unreadable cache
    /// file is rebuilt and replaced.
    pub fn build_cached(
        cell: &Workcell,
        targets: &[Target],
        options: &RoadmapOptions,
        dir: &Path,
    ) -> Result<(Roadmaps, bool), RobotsError> {
        let path = Roadmaps::cache_path(dir, cell, targets, options);
        if let Ok(bytes) = std::fs::read(&path) {
            if let Ok(r) = Roadmaps::decode(&bytes) {
                if r.key == key_hex(cell, targets, options) {
                    return Ok((r, true));
                }
            }
            tracing::warn!(path = %path.display(), "ignoring unreadable roadmap cache");
        }
        let built = Roadmaps::build(cell, targets, options);
        let bytes = built.encode().map_err(|m| RobotsError::Cache {
            path: path.clone(),
            message: m,
        })?;
        std::fs::create_dir_all(dir).map_err(|e| RobotsError::Cache {
            path: dir.to_path_buf(),
            message: e.to_string(),
        })?;
        let tmp = path.with_extension(format!("tmp{}", std::process::id()));
        std::fs::write(&tmp, &bytes).map_err(|e| RobotsError::Cache {
            path: tmp.clone(),
            message: e.to_string(),
        })?;
        std::fs::rename(&tmp, &path).map_err(|e| RobotsError::Cache {
            path: path.clone(),
            message: e.to_string(),
        })?;
        Ok((built, false))
    }

    /// bincode encoding.
    pub fn encode(&self) -> Result<Vec<u8>, String> {
        bincode::serde::encode_to_vec(self, bincode::config::standard()).map_err(|e| e.to_string())
    }

    /// Decodes [`Roadmaps::encode`] output.
    pub fn decode(bytes: &[u8]) -> Result<Roadmaps, String> {
        let (r, _): (Roadmaps, usize) =
            bincode::serde::decode_from_slice(bytes, bincode::config::standard())
                .map_err(|e| e.to_string())?;
        Ok(r)
    }
}
