//! The compiled, robot-agnostic OVC problem (CONTRACTS §2).
//!
//! Maps are `BTreeMap`s so every printed or serialised form is sorted. Constraint and action
//! kinds are plain fields (not serde-tagged enums) so the same types also travel in the
//! binary wire codec.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::geometry::Pose;

/// Version of the problem format written by this crate.
pub const PROBLEM_VERSION: u32 = 1;

/// Canonical action type: apply glue (objects `point`, `line`).
pub const ACTION_GLUE: &str = "glue";
/// Canonical action type: pick an object.
pub const ACTION_PICK: &str = "pick";
/// Canonical action type: place the object picked before in the same OVC.
pub const ACTION_PLACE: &str = "place";
/// The one constraint type of CONTRACTS §2.
pub const STARTS_AFTER_END: &str = "starts_after_end";

/// A robot-agnostic STAAMS problem: locations relative to frames, OVCs and constraints.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct Problem {
    /// Format version ([`PROBLEM_VERSION`]).
    pub version: u32,
    /// Frames taught at the bench: a tree rooted at the recording's reference frame.
    pub frames: BTreeMap<String, FrameDef>,
    /// Every location, its pose in its `frame`.
    pub locations: BTreeMap<String, LocationDef>,
    /// Storages (holders of equivalent parts), by name.
    pub storages: BTreeMap<String, StorageDef>,
    /// Task templates taught in this session (or used from the fleet library).
    pub templates: BTreeMap<String, TemplateDef>,
    /// Named groups of OVCs (a template use); a constraint may name a group instead of an OVC.
    #[serde(default)]
    pub groups: BTreeMap<String, Vec<String>>,
    /// OVCs in the order the instructor mentioned them.
    pub ovcs: Vec<Ovc>,
    /// Ordering and temporal constraints between OVCs or groups.
    pub constraints: Vec<Constraint>,
}

/// A frame: its pose in `parent`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct FrameDef {
    /// Name of the parent frame.
    pub parent: String,
    /// `parent_from_frame`.
    pub pose: Pose,
}

/// A location: a 6-DoF tool pose in a frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct LocationDef {
    /// Frame the pose is expressed in (`workpiece`, a storage, …).
    pub frame: String,
    /// `frame_from_tool`.
    pub pose: Pose,
}

/// A storage: a frame from its corners and the slots inside it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct StorageDef {
    /// The storage's own frame (origin at the mean of its corners).
    pub frame: String,
    /// Corner locations, in demonstration order.
    pub corners: Vec<String>,
    /// Slot locations (each used at most once by a plan).
    pub locations: Vec<String>,
}

/// A task template: OVCs and constraints to copy with new locations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct TemplateDef {
    /// The template's OVCs, with the locations of the demonstration that taught it.
    pub ovcs: Vec<Ovc>,
    /// Constraints among the template's OVCs.
    pub constraints: Vec<Constraint>,
    /// Locations that a use replaces with newly demonstrated ones, in order (the `here`s
    /// of the teaching demonstration). Other locations (storage slots) are kept.
    #[serde(default)]
    pub parameters: Vec<String>,
}

/// An Ordered Visiting Constraint: actions done in sequence by one arm.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct Ovc {
    /// Unique name (`o1`, `o2`, …).
    pub name: String,
    /// Arms allowed to do it; `None` means any arm with a suitable tool.
    pub arms: Option<Vec<String>>,
    /// The actions, in order.
    pub actions: Vec<Action>,
}

/// One action of an OVC.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct Action {
    /// Action type: [`ACTION_GLUE`], [`ACTION_PICK`], [`ACTION_PLACE`] (or a user-defined one).
    #[serde(rename = "type")]
    pub kind: String,
    /// The object (`point`, `line`, `small bolt`, …).
    pub object: String,
    /// Locations the solver may choose from (one when the place is fixed). A `line` lists
    /// its start and end, both visited.
    pub locations: Vec<String>,
    /// `[min, max]` seconds, or `None` for the action type's default.
    pub duration: Option<[f64; 2]>,
}

/// A constraint between OVCs (or groups of OVCs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct Constraint {
    /// Constraint type; [`STARTS_AFTER_END`] is the one defined so far.
    #[serde(rename = "type")]
    pub kind: String,
    /// OVC or group that ends first.
    pub first: String,
    /// OVC or group that starts after `first` ends.
    pub then: String,
    /// When set, `then` starts no later than this many seconds after `first` ends.
    pub max_gap: Option<f64>,
}

impl Constraint {
    /// A `starts_after_end` constraint.
    pub fn starts_after_end(
        first: impl Into<String>,
        then: impl Into<String>,
        max_gap: Option<f64>,
    ) -> Self {
        Constraint {
            kind: STARTS_AFTER_END.to_string(),
            first: first.into(),
            then: then.into(),
            max_gap,
        }
    }
}

impl Problem {
    /// An empty problem of the current version.
    pub fn new() -> Self {
        Problem {
            version: PROBLEM_VERSION,
            ..Default::default()
        }
    }

    /// The OVC of this name.
    pub fn ovc(&self, name: &str) -> Option<&Ovc> {
        self.ovcs.iter().find(|o| o.name == name)
    }

    /// The OVC names a constraint endpoint stands for (a group's members, or the OVC itself).
    pub fn members<'a>(&'a self, endpoint: &'a str) -> Vec<&'a str> {
        match self.groups.get(endpoint) {
            Some(g) => g.iter().map(String::as_str).collect(),
            None => vec![endpoint],
        }
    }
}
