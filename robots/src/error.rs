//! The one error type of the `robots` crate.

use std::path::PathBuf;

/// Everything that can go wrong while loading models and workcells or planning on them.
///
/// Each variant names what failed and where: the file, the TOML key (`arms[1].home`), the
/// URDF joint or link, or the location.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RobotsError {
    /// A file could not be read.
    #[error("cannot read {path}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating-system error.
        source: std::io::Error,
    },
    /// The URDF text is not valid XML/URDF.
    #[error("URDF {robot}: {message}")]
    UrdfParse {
        /// Which URDF (file name or the name it was given).
        robot: String,
        /// The parser's message.
        message: String,
    },
    /// The URDF is valid but not usable as a serial arm.
    #[error("URDF {robot}: {element}: {message}")]
    UrdfModel {
        /// Which URDF.
        robot: String,
        /// The joint or link at fault (`joint "a4"`).
        element: String,
        /// What is wrong.
        message: String,
    },
    /// The workcell TOML is not valid TOML or misses/mistypes a key.
    #[error("workcell {file}: {key}: {message}")]
    Workcell {
        /// The workcell file (or `<text>`).
        file: String,
        /// The key path, e.g. `arms[1].home`.
        key: String,
        /// What is wrong.
        message: String,
    },
    /// A joint vector has the wrong length.
    #[error("arm {arm}: {got} joint values, the arm has {expected} joints")]
    JointCount {
        /// The arm.
        arm: String,
        /// Its number of joints.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// A problem's location cannot be grounded in the workcell.
    #[error("location {location}: {message}")]
    Location {
        /// The location name.
        location: String,
        /// What is wrong (unknown frame, ...).
        message: String,
    },
    /// A roadmap cache file could not be written or decoded.
    #[error("roadmap cache {path}: {message}")]
    Cache {
        /// The cache file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}
