//! Applying a sentence's meaning to the session state: locations, OVCs, constraints,
//! groups, storages, templates. Works on a copy of the state; the session keeps the copy
//! only when everything succeeded.

use std::collections::BTreeMap;

use duet_protocol::{Action, Constraint, LocationDef, Ovc, Pose, Problem};

use super::align::Demo;
use super::error::LanguageError;
use super::semantics::{Duration, Elem, LocRef, Rel, Sentence, Source, TaskSpec, Verb};
use super::session::{SessionOptions, UtteranceEffect};
use super::tokens::{Name, NameKind, Token};

/// The tasks of the last utterance that added any (what `this task is called` saves).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LastTasks {
    pub(super) ovcs: Vec<String>,
    pub(super) heres: Vec<String>,
}

/// Everything an utterance may change.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// The problem so far.
    pub problem: Problem,
    /// Locations in the order they were added or mentioned (the paper's LIFO).
    pub lifo: Vec<String>,
    /// Names the tokenizer recognises.
    pub names: Vec<Name>,
    /// Templates taught in this session.
    pub taught: Vec<String>,
    pub(super) last: Option<LastTasks>,
    last_object: Option<String>,
    next_loc: usize,
    next_ovc: usize,
    next_group: usize,
}

/// What an utterance is compiled against.
pub struct Ctx<'a> {
    /// The utterance (quoted in errors).
    pub utterance: &'a str,
    /// Its tokens.
    pub tokens: &'a [Token],
    /// Demonstrated locations, one per `here`, in order.
    pub demos: &'a [Demo],
    /// The session's reference frame.
    pub reference_frame: &'a str,
    /// Options.
    pub options: &'a SessionOptions,
    /// Mask bit of the `HERE` terminal.
    pub here_mask: u64,
}

impl State {
    /// An empty state.
    pub fn new() -> State {
        State {
            problem: Problem::new(),
            lifo: Vec::new(),
            names: Vec::new(),
            taught: Vec::new(),
            last: None,
            last_object: None,
            next_loc: 1,
            next_ovc: 1,
            next_group: 1,
        }
    }

    pub(super) fn rebuild_names(&mut self) {
        let mut names: Vec<Name> = Vec::new();
        names.extend(
            self.problem
                .templates
                .keys()
                .map(|n| Name::new(NameKind::Template, n)),
        );
        names.extend(
            self.problem
                .storages
                .keys()
                .map(|n| Name::new(NameKind::Storage, n)),
        );
        names.extend(
            self.problem
                .locations
                .keys()
                .filter(|n| !is_auto_name(n))
                .map(|n| Name::new(NameKind::Location, n)),
        );
        self.names = names;
    }

    pub(super) fn fresh_loc(&mut self) -> String {
        loop {
            let n = format!("loc_{}", self.next_loc);
            self.next_loc += 1;
            if !self.problem.locations.contains_key(&n) {
                return n;
            }
        }
    }

    fn fresh_ovc(&mut self) -> String {
        loop {
            let n = format!("o{}", self.next_ovc);
            self.next_ovc += 1;
            if self.problem.ovc(&n).is_none() && !self.problem.groups.contains_key(&n) {
                return n;
            }
        }
    }
}

pub(super) fn is_auto_name(n: &str) -> bool {
    n.strip_prefix("loc_")
        .is_some_and(|d| d.chars().all(|c| c.is_ascii_digit()))
}

/// `reference_from_frame`, walking the frame tree up to the reference frame.
pub fn reference_from(problem: &Problem, reference: &str, frame: &str) -> Option<Pose> {
    let mut pose = Pose::IDENTITY;
    let mut cur = frame;
    for _ in 0..=problem.frames.len() {
        if cur == reference {
            return Some(pose);
        }
        let f = problem.frames.get(cur)?;
        pose = f.pose.compose(&pose);
        cur = &f.parent;
    }
    None
}

/// Entry and exit OVCs of a compiled part (what a relation before / after it connects).
pub(super) struct Ends {
    pub(super) entry: Vec<String>,
    pub(super) exit: Vec<String>,
}

pub(super) struct Builder<'s, 'c> {
    pub(super) st: &'s mut State,
    pub(super) ctx: &'c Ctx<'c>,
    pub(super) effect: UtteranceEffect,
    pub(super) heres: Vec<String>,
    /// token index of each `here` → its demonstration index
    here_index: BTreeMap<usize, usize>,
    /// Groups created by this sentence (removed again if it fails).
    new_groups: Vec<String>,
}

/// Applies a sentence to `st`.
pub fn apply(
    st: &mut State,
    ctx: &Ctx<'_>,
    sentence: &Sentence,
) -> Result<UtteranceEffect, LanguageError> {
    let here_index = ctx
        .tokens
        .iter()
        .enumerate()
        .filter(|(_, t)| t.mask & ctx.here_mask != 0)
        .enumerate()
        .map(|(k, (i, _))| (i, k))
        .collect();
    let mut b = Builder {
        st,
        ctx,
        effect: UtteranceEffect::default(),
        heres: Vec::new(),
        here_index,
        new_groups: Vec::new(),
    };
    match sentence {
        Sentence::Spec(elem) => {
            // Specifications only append, so a failure is undone by truncating (cheaper
            // than the copy of the whole state the other sentence kinds are applied to).
            let mark = (
                b.st.problem.ovcs.len(),
                b.st.problem.constraints.len(),
                b.st.lifo.len(),
            );
            let counters = (
                b.st.next_loc,
                b.st.next_ovc,
                b.st.next_group,
                b.st.last_object.clone(),
            );
            if let Err(e) = b.elem(elem) {
                let st = &mut *b.st;
                st.problem.ovcs.truncate(mark.0);
                st.problem.constraints.truncate(mark.1);
                st.lifo.truncate(mark.2);
                for l in &b.effect.locations {
                    st.problem.locations.remove(l);
                }
                for g in &b.new_groups {
                    st.problem.groups.remove(g);
                }
                (st.next_loc, st.next_ovc, st.next_group, st.last_object) = counters;
                return Err(e);
            }
            if !b.effect.ovcs.is_empty() {
                b.st.last = Some(LastTasks {
                    ovcs: b.effect.ovcs.clone(),
                    heres: b.heres.clone(),
                });
            }
        }
        Sentence::Teach(name) => b.teach(name)?,
        Sentence::NameLocation(name) => b.name_location(name)?,
        Sentence::Show(name, items) => b.show(name, items)?,
    }
    Ok(b.effect)
}

impl Builder<'_, '_> {
    pub(super) fn err(&self, message: String) -> LanguageError {
        LanguageError::Meaning {
            utterance: self.ctx.utterance.to_string(),
            message,
        }
    }

    pub(super) fn demo(&self, token: usize) -> Result<Demo, LanguageError> {
        self.here_index
            .get(&token)
            .and_then(|&k| self.ctx.demos.get(k))
            .copied()
            .ok_or_else(|| self.err("a `here` has no demonstrated location".into()))
    }

    /// Stores a demonstrated pose as a new location in `frame` (`reference_from_tool` given).
    pub(super) fn add_location(
        &mut self,
        reference_from_tool: Pose,
        frame: &str,
    ) -> Result<String, LanguageError> {
        let reference_from_frame =
            reference_from(&self.st.problem, self.ctx.reference_frame, frame).ok_or_else(|| {
                self.err(format!(
                    "frame {frame:?} is not connected to the reference frame"
                ))
            })?;
        let exact = reference_from_frame
            .inverse()
            .compose(&reference_from_tool)
            .normalized();
        // Micrometres and nine-digit quaternions: far below any tracker's noise, and readable.
        let frame_from_tool = Pose {
            p: exact.p.map(round6),
            q: exact.q.map(|v| (v * 1e9).round() / 1e9),
        };
        let name = self.st.fresh_loc();
        self.st.problem.locations.insert(
            name.clone(),
            LocationDef {
                frame: frame.to_string(),
                pose: frame_from_tool,
            },
        );
        self.effect.locations.push(name.clone());
        Ok(name)
    }

    fn location_frame(&self) -> String {
        let f = &self.ctx.options.location_frame;
        if self.st.problem.frames.contains_key(f) {
            f.clone()
        } else {
            self.ctx.reference_frame.to_string()
        }
    }

    pub(super) fn resolve(&mut self, l: &LocRef) -> Result<String, LanguageError> {
        match l {
            LocRef::Here(tok) => {
                let d = self.demo(*tok)?;
                let frame = self.location_frame();
                let name = self.add_location(d.pose, &frame)?;
                self.heres.push(name.clone());
                self.st.lifo.push(name.clone());
                Ok(name)
            }
            LocRef::Same => self.st.lifo.last().cloned().ok_or_else(|| {
                self.err("`the same location` but no location was given before".into())
            }),
            LocRef::Named(n) => {
                if !self.st.problem.locations.contains_key(n) {
                    return Err(self.unknown_location(n));
                }
                self.st.lifo.push(n.clone());
                Ok(n.clone())
            }
            LocRef::Unknown(n) => Err(self.unknown_location(n)),
        }
    }

    fn unknown_location(&self, n: &str) -> LanguageError {
        LanguageError::UnknownLocation {
            utterance: self.ctx.utterance.to_string(),
            name: n.to_string(),
            known: self
                .st
                .problem
                .locations
                .keys()
                .filter(|k| !is_auto_name(k))
                .cloned()
                .collect(),
        }
    }

    fn duration(&self, d: Option<Duration>) -> Option<[f64; 2]> {
        d.map(|d| {
            if d.at_most {
                [0.0, d.seconds]
            } else {
                let tol = self.ctx.options.duration_tolerance;
                [
                    round6((1.0 - tol) * d.seconds),
                    round6((1.0 + tol) * d.seconds),
                ]
            }
        })
    }

    pub(super) fn add_ovc(&mut self, actions: Vec<Action>) -> String {
        let name = self.st.fresh_ovc();
        self.effect.tasks.push(describe(&name, &actions));
        self.st.problem.ovcs.push(Ovc {
            name: name.clone(),
            arms: None,
            actions,
        });
        self.effect.ovcs.push(name.clone());
        name
    }

    fn elem(&mut self, e: &Elem) -> Result<Ends, LanguageError> {
        match e {
            Elem::Task(t) => self.task(t, None),
            Elem::Group(items) => {
                let mut all = Vec::new();
                let mut i = 0;
                while i < items.len() {
                    let ends = match (&items[i], items.get(i + 1)) {
                        (Elem::Task(p), Some(Elem::Task(q))) if is_pick_then_place(p, q) => {
                            i += 1;
                            self.task(p, Some(q))?
                        }
                        (e, _) => self.elem(e)?,
                    };
                    all.extend(ends.entry);
                    i += 1;
                }
                Ok(Ends {
                    entry: all.clone(),
                    exit: all,
                })
            }
            Elem::Seq(items) => self.seq(items),
        }
    }

    fn seq(&mut self, items: &[(Option<Rel>, Elem)]) -> Result<Ends, LanguageError> {
        let mut parts: Vec<(Option<Rel>, Ends)> = Vec::new();
        let mut i = 0;
        while i < items.len() {
            let (rel, e) = &items[i];
            let ends = match (e, items.get(i + 1)) {
                (Elem::Task(p), Some((r, Elem::Task(q)))) if is_pick_then_place(p, q) => {
                    if r.is_some_and(|r| r.gap.is_some() || r.reversed) {
                        return Err(self.err("a pick and the place of the same object are one task; say `pick … and place it …` without a time between them".into()));
                    }
                    i += 1;
                    self.task(p, Some(q))?
                }
                _ => self.elem(e)?,
            };
            parts.push((*rel, ends));
            i += 1;
        }
        let n = parts.len();
        let mut has_in = vec![false; n];
        let mut has_out = vec![false; n];
        for k in 1..n {
            let Some(rel) = parts[k].0 else { continue };
            let (a, b) = if rel.reversed { (k, k - 1) } else { (k - 1, k) };
            let first = self.endpoint(&parts[a].1.exit);
            let then = self.endpoint(&parts[b].1.entry);
            let c = Constraint::starts_after_end(first, then, rel.gap);
            self.st.problem.constraints.push(c.clone());
            self.effect.constraints.push(c);
            has_out[a] = true;
            has_in[b] = true;
        }
        let mut ends = Ends {
            entry: Vec::new(),
            exit: Vec::new(),
        };
        for (k, (_, e)) in parts.into_iter().enumerate() {
            if !has_in[k] {
                ends.entry.extend(e.entry.iter().cloned());
            }
            if !has_out[k] {
                ends.exit.extend(e.exit);
            }
        }
        Ok(ends)
    }

    /// The constraint endpoint for a set of OVCs: the OVC itself, or a group.
    fn endpoint(&mut self, ovcs: &[String]) -> String {
        if let [one] = ovcs {
            return one.clone();
        }
        if let Some((name, _)) = self
            .st
            .problem
            .groups
            .iter()
            .find(|(_, m)| m.as_slice() == ovcs)
        {
            return name.clone();
        }
        loop {
            let n = format!("g{}", self.st.next_group);
            self.st.next_group += 1;
            if !self.st.problem.groups.contains_key(&n) && self.st.problem.ovc(&n).is_none() {
                self.st.problem.groups.insert(n.clone(), ovcs.to_vec());
                self.new_groups.push(n.clone());
                self.effect
                    .notes
                    .push(format!("group {n}: {}", ovcs.join(", ")));
                return n;
            }
        }
    }

    fn object(&self, t: &TaskSpec) -> Result<String, LanguageError> {
        match &t.object {
            Some(o) => Ok(o.clone()),
            None => self
                .st
                .last_object
                .clone()
                .ok_or_else(|| self.err("`it` refers to no object picked before".into())),
        }
    }

    fn task(&mut self, t: &TaskSpec, place: Option<&TaskSpec>) -> Result<Ends, LanguageError> {
        let one = |n: String| Ends {
            entry: vec![n.clone()],
            exit: vec![n],
        };
        match &t.verb {
            Verb::Template(name) => self.template_use(name, t),
            Verb::Act(kind) => {
                let object = self.object(t)?;
                let duration = self.duration(t.duration);
                if t.locs.is_empty() {
                    return Err(
                        self.err(format!("`{kind} {object}` needs a location (say `here`)"))
                    );
                }
                let mut names = Vec::new();
                if t.from_to || object.split_whitespace().last() == Some("line") {
                    if t.locs.len() < 2 {
                        return Err(self.err(format!(
                            "a {object} needs two locations (`from here to here`)"
                        )));
                    }
                    let mut locs = Vec::new();
                    for l in &t.locs {
                        locs.push(self.resolve(l)?);
                    }
                    names.push(self.add_ovc(vec![Action {
                        kind: kind.clone(),
                        object,
                        locations: locs,
                        duration,
                    }]));
                } else {
                    for l in &t.locs {
                        let loc = self.resolve(l)?;
                        let a = Action {
                            kind: kind.clone(),
                            object: object.clone(),
                            locations: vec![loc],
                            duration,
                        };
                        names.push(self.add_ovc(vec![a]));
                    }
                }
                Ok(Ends {
                    entry: names.clone(),
                    exit: names,
                })
            }
            Verb::Pick => {
                let pick = self.pick_action(t)?;
                let mut actions = vec![pick];
                if let Some(p) = place {
                    actions.push(self.place_action(p)?);
                }
                Ok(one(self.add_ovc(actions)))
            }
            Verb::Place => {
                let a = self.place_action(t)?;
                Ok(one(self.add_ovc(vec![a])))
            }
        }
    }

    fn pick_action(&mut self, t: &TaskSpec) -> Result<Action, LanguageError> {
        let Some(object) = t.object.clone() else {
            return Err(self.err("say what to pick (`pick a small bolt …`), not `it`".into()));
        };
        let locations = match (&t.source, t.locs.as_slice()) {
            (Some(Source::Storage(s)), _) => self.storage_slots(s)?,
            (Some(Source::UnknownStorage(s)), _) => return Err(self.unknown_storage(s)),
            (Some(Source::Loc(l)), _) => vec![self.resolve(l)?],
            (None, [l]) => vec![self.resolve(l)?],
            (None, []) => {
                let s = format!("{object} storage");
                if self.st.problem.storages.contains_key(&s) {
                    self.storage_slots(&s)?
                } else {
                    return Err(LanguageError::UnknownStorage {
                        utterance: self.ctx.utterance.to_string(),
                        name: s,
                        known: self.st.problem.storages.keys().cloned().collect(),
                    });
                }
            }
            (None, _) => return Err(self.err("a pick takes one location or a storage".into())),
        };
        self.st.last_object = Some(object.clone());
        Ok(Action {
            kind: "pick".into(),
            object,
            locations,
            duration: self.duration(t.duration),
        })
    }

    fn place_action(&mut self, t: &TaskSpec) -> Result<Action, LanguageError> {
        let object = self.object(t)?;
        let [l] = t.locs.as_slice() else {
            return Err(self.err(format!("placing the {object} needs one location")));
        };
        let loc = self.resolve(l)?;
        Ok(Action {
            kind: "place".into(),
            object,
            locations: vec![loc],
            duration: self.duration(t.duration),
        })
    }

    fn storage_slots(&self, s: &str) -> Result<Vec<String>, LanguageError> {
        self.st
            .problem
            .storages
            .get(s)
            .map(|d| d.locations.clone())
            .ok_or_else(|| self.unknown_storage(s))
    }

    fn unknown_storage(&self, s: &str) -> LanguageError {
        LanguageError::UnknownStorage {
            utterance: self.ctx.utterance.to_string(),
            name: s.to_string(),
            known: self.st.problem.storages.keys().cloned().collect(),
        }
    }
}

fn is_pick_then_place(p: &TaskSpec, q: &TaskSpec) -> bool {
    p.verb == Verb::Pick && q.verb == Verb::Place && (q.object.is_none() || q.object == p.object)
}

pub(super) fn round6(v: f64) -> f64 {
    (v * 1e6).round() / 1e6
}

/// A one-line description of an OVC for feedback.
pub fn describe(name: &str, actions: &[Action]) -> String {
    let parts: Vec<String> = actions
        .iter()
        .map(|a| {
            let locs = if a.locations.len() > 3 {
                format!("one of {} locations", a.locations.len())
            } else {
                a.locations
                    .join(if a.kind == "glue" { " to " } else { " or " })
            };
            let dur = a
                .duration
                .map(|[lo, hi]| format!(" in {lo}–{hi} s"))
                .unwrap_or_default();
            format!("{} {} at {locs}{dur}", a.kind, a.object)
        })
        .collect();
    format!("{name}: {}", parts.join(", then "))
}
