//! Validation of a problem (what `duet check` reports): every reference resolves, numbers
//! make sense, frames form one tree, constraints have no cycle.

use std::collections::{BTreeMap, BTreeSet};

use duet_protocol::problem::{PROBLEM_VERSION, STARTS_AFTER_END};
use duet_protocol::{Constraint, Ovc, Problem};

/// The item a finding is about (so a reader can say where it is in its file).
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Item {
    /// The whole problem (its version).
    Problem,
    /// A frame.
    Frame(String),
    /// A location.
    Location(String),
    /// A storage.
    Storage(String),
    /// A group.
    Group(String),
    /// An OVC (in a template when the first field is set), by name.
    Ovc(Option<String>, String),
    /// A constraint: template (if any) and index.
    Constraint(Option<String>, usize),
    /// A template.
    Template(String),
}

/// One problem found.
#[derive(Debug, Clone, PartialEq)]
pub struct Finding {
    /// Where.
    pub item: Item,
    /// What is wrong.
    pub message: String,
}

impl Item {
    /// A short name: `location loc_3`, `ovc o2`, `constraint 4`, `template "x" ovc t1`.
    pub fn describe(&self) -> String {
        let tpl = |t: &Option<String>| {
            t.as_ref()
                .map(|t| format!("template {t:?} "))
                .unwrap_or_default()
        };
        match self {
            Item::Problem => "problem".into(),
            Item::Frame(n) => format!("frame {n:?}"),
            Item::Location(n) => format!("location {n:?}"),
            Item::Storage(n) => format!("storage {n:?}"),
            Item::Group(n) => format!("group {n:?}"),
            Item::Ovc(t, n) => format!("{}ovc {n:?}", tpl(t)),
            Item::Constraint(t, i) => format!("{}constraint {}", tpl(t), i + 1),
            Item::Template(n) => format!("template {n:?}"),
        }
    }
}

/// Every problem found in `p` (empty when it is valid).
pub fn check(p: &Problem) -> Vec<Finding> {
    let mut out = Vec::new();
    let mut bad = |item: Item, message: String| out.push(Finding { item, message });
    if p.version != PROBLEM_VERSION {
        bad(
            Item::Problem,
            format!(
                "version {} (this reader knows {PROBLEM_VERSION})",
                p.version
            ),
        );
    }
    // Frames: one tree.
    let mut roots = BTreeSet::new();
    for (name, f) in &p.frames {
        if let Err(m) = f.pose.validate() {
            bad(Item::Frame(name.clone()), m);
        }
        let mut cur = name.as_str();
        let mut steps = 0;
        while let Some(def) = p.frames.get(cur) {
            cur = &def.parent;
            steps += 1;
            if steps > p.frames.len() {
                bad(Item::Frame(name.clone()), "its parents form a cycle".into());
                break;
            }
        }
        if steps <= p.frames.len() {
            roots.insert(cur.to_string());
        }
    }
    if roots.len() > 1 {
        let first = p.frames.keys().next().cloned().unwrap_or_default();
        bad(
            Item::Frame(first),
            format!(
                "frames have several roots: {}",
                roots.iter().cloned().collect::<Vec<_>>().join(", ")
            ),
        );
    }
    let frame_known = |f: &str| {
        p.frames.contains_key(f) || roots.contains(f) || (roots.is_empty() && !f.is_empty())
    };
    for (name, l) in &p.locations {
        if !frame_known(&l.frame) {
            bad(
                Item::Location(name.clone()),
                format!("unknown frame {:?}", l.frame),
            );
        }
        if let Err(m) = l.pose.validate() {
            bad(Item::Location(name.clone()), m);
        }
    }
    for (name, s) in &p.storages {
        if !frame_known(&s.frame) {
            bad(
                Item::Storage(name.clone()),
                format!("unknown frame {:?}", s.frame),
            );
        }
        for l in s.corners.iter().chain(&s.locations) {
            if !p.locations.contains_key(l) {
                bad(
                    Item::Storage(name.clone()),
                    format!("unknown location {l:?}"),
                );
            }
        }
        if s.locations.is_empty() {
            bad(Item::Storage(name.clone()), "has no locations".into());
        }
    }
    let names = check_ovcs(p, None, &p.ovcs, &mut bad);
    for (g, members) in &p.groups {
        if names.contains(g) {
            bad(Item::Group(g.clone()), "has the name of an OVC".into());
        }
        if members.is_empty() {
            bad(Item::Group(g.clone()), "is empty".into());
        }
        for m in members {
            if !names.contains(m) {
                bad(Item::Group(g.clone()), format!("unknown OVC {m:?}"));
            }
        }
    }
    let groups = &p.groups;
    check_constraints(None, &p.constraints, &names, groups, &mut bad);
    let empty = BTreeMap::new();
    for (t, def) in &p.templates {
        let names = check_ovcs(p, Some(t), &def.ovcs, &mut bad);
        check_constraints(Some(t), &def.constraints, &names, &empty, &mut bad);
        for l in &def.parameters {
            if !p.locations.contains_key(l) {
                bad(
                    Item::Template(t.clone()),
                    format!("unknown parameter location {l:?}"),
                );
            }
        }
        if def.ovcs.is_empty() {
            bad(Item::Template(t.clone()), "has no OVCs".into());
        }
    }
    out
}

fn check_ovcs(
    p: &Problem,
    tpl: Option<&String>,
    ovcs: &[Ovc],
    bad: &mut impl FnMut(Item, String),
) -> BTreeSet<String> {
    let mut names = BTreeSet::new();
    for o in ovcs {
        let item = || Item::Ovc(tpl.cloned(), o.name.clone());
        if !names.insert(o.name.clone()) {
            bad(item(), "is defined twice".into());
        }
        if o.arms.as_ref().is_some_and(Vec::is_empty) {
            bad(
                item(),
                "allows no arm (use `null`/`any` for any arm)".into(),
            );
        }
        if o.actions.is_empty() {
            bad(item(), "has no actions".into());
        }
        for (i, a) in o.actions.iter().enumerate() {
            let at = format!("action {}", i + 1);
            if a.kind.is_empty() {
                bad(item(), format!("{at}: empty type"));
            }
            if a.locations.is_empty() {
                bad(item(), format!("{at}: no locations"));
            }
            for l in &a.locations {
                if !p.locations.contains_key(l) {
                    bad(item(), format!("{at}: unknown location {l:?}"));
                }
            }
            if let Some([lo, hi]) = a.duration {
                if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && lo <= hi) {
                    bad(
                        item(),
                        format!("{at}: duration [{lo}, {hi}] is not 0 ≤ min ≤ max"),
                    );
                }
            }
        }
    }
    names
}

fn check_constraints(
    tpl: Option<&String>,
    cs: &[Constraint],
    ovcs: &BTreeSet<String>,
    groups: &BTreeMap<String, Vec<String>>,
    bad: &mut impl FnMut(Item, String),
) {
    let members = |e: &str| -> Vec<String> {
        groups
            .get(e)
            .cloned()
            .unwrap_or_else(|| vec![e.to_string()])
    };
    let mut edges: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (i, c) in cs.iter().enumerate() {
        let item = || Item::Constraint(tpl.cloned(), i);
        if c.kind != STARTS_AFTER_END {
            bad(
                item(),
                format!(
                    "unknown constraint type {:?} (known: {STARTS_AFTER_END})",
                    c.kind
                ),
            );
        }
        for e in [&c.first, &c.then] {
            if !ovcs.contains(e) && !groups.contains_key(e) {
                bad(item(), format!("unknown OVC or group {e:?}"));
            }
        }
        if c.first == c.then {
            bad(item(), format!("orders {:?} after itself", c.first));
        }
        if let Some(g) = c.max_gap {
            if !(g.is_finite() && g >= 0.0) {
                bad(item(), format!("max_gap {g} is not a non-negative number"));
            }
        }
        for f in members(&c.first) {
            for t in members(&c.then) {
                edges.entry(f.clone()).or_default().insert(t);
            }
        }
    }
    // Cycle detection (iterative DFS with colours).
    let mut colour: BTreeMap<&str, u8> = BTreeMap::new();
    for start in edges.keys() {
        if colour.get(start.as_str()).copied().unwrap_or(0) != 0 {
            continue;
        }
        let mut stack: Vec<(&str, Vec<&str>)> =
            vec![(start, edges[start].iter().map(String::as_str).collect())];
        colour.insert(start, 1);
        while let Some((node, next)) = stack.last_mut() {
            match next.pop() {
                Some(n) => match colour.get(n).copied().unwrap_or(0) {
                    0 => {
                        colour.insert(n, 1);
                        let succ = edges
                            .get(n)
                            .map(|s| s.iter().map(String::as_str).collect())
                            .unwrap_or_default();
                        stack.push((n, succ));
                    }
                    1 => {
                        bad(
                            Item::Constraint(tpl.cloned(), 0),
                            format!("constraints form a cycle through {n:?}"),
                        );
                        return;
                    }
                    _ => {}
                },
                None => {
                    colour.insert(node, 2);
                    stack.pop();
                }
            }
        }
    }
}
