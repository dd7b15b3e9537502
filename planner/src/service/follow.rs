//! Following one teaching session: [`Follower`] turns the session's wire messages (in any
//! order, with duplicates) into language-session calls, applies each utterance once the
//! pose/button stream has reached its `ready_at` (or at the session's end), and says what to
//! publish ([`Outputs`]). No network and no store here: the service feeds it live messages,
//! its own log after a restart, and a bench's [`SessionLog`] after a gap, all the same way.
//!
//! Duplicates are recognised per kind (pose: device + `seq`; utterance: `seq`; button:
//! device + time + state; frame: name + time). A button or frame older than the stream
//! (recovered late) makes the follower rebuild its language session from the raw stream
//! and re-apply the accepted utterances in order (demonstration windows are by time, so the
//! result is what an in-order stream gives).

use std::collections::{BTreeMap, BTreeSet};

use duet_protocol::messages::{
    AnyMessage, Feedback, SessionBegin, SessionEnd, SessionLog, StaticFrame, TemplateMessage,
    ToolPose, TriggerEvent, Utterance,
};
use duet_protocol::recording::{ButtonRecord, FrameRecord, PoseRecord, SpeechRecord};

use crate::language::{Session, TaughtTemplate};

/// What a follower asks the service to publish after a step.
#[derive(Debug, Default)]
pub struct Outputs {
    /// Feedback, one per utterance handled.
    pub feedback: Vec<Feedback>,
    /// The problem changed (publish and store it).
    pub problem_changed: bool,
    /// Templates taught by the handled utterances.
    pub taught: Vec<TaughtTemplate>,
    /// The session ended with this step.
    pub finished: bool,
}

/// One session being followed (see the module docs).
pub struct Follower {
    bench: String,
    id: String,
    begin: Option<SessionBegin>,
    end: Option<SessionEnd>,
    seeds: Vec<TemplateMessage>,
    frames: Vec<StaticFrame>,
    poses: Vec<ToolPose>,
    buttons: Vec<TriggerEvent>,
    utterances: BTreeMap<u64, Utterance>,
    seen_poses: BTreeSet<(String, u64)>,
    seen_buttons: BTreeSet<(String, u64, bool)>,
    seen_frames: BTreeSet<(String, u64)>,
    last_pose_seq: BTreeMap<String, u64>,
    lang: Option<Session>,
    dirty: bool,
    stream_t: f64,
    next_seq: u64,
    finished: bool,
    gap: bool,
    recovered: bool,
}

fn reference_of(begin: Option<&SessionBegin>) -> String {
    begin.map_or_else(|| "bench".to_string(), |b| b.reference_frame.clone())
}

impl Follower {
    /// A follower of session `id` at `bench`, seeded with the fleet's templates.
    pub fn new(bench: &str, id: &str, seeds: Vec<TemplateMessage>) -> Follower {
        Follower {
            bench: bench.to_string(),
            id: id.to_string(),
            begin: None,
            end: None,
            seeds,
            frames: Vec::new(),
            poses: Vec::new(),
            buttons: Vec::new(),
            utterances: BTreeMap::new(),
            seen_poses: BTreeSet::new(),
            seen_buttons: BTreeSet::new(),
            seen_frames: BTreeSet::new(),
            last_pose_seq: BTreeMap::new(),
            lang: None,
            dirty: true,
            stream_t: f64::NEG_INFINITY,
            next_seq: 0,
            finished: false,
            gap: false,
            recovered: false,
        }
    }

    /// The bench.
    pub fn bench(&self) -> &str {
        &self.bench
    }
    /// The session id.
    pub fn id(&self) -> &str {
        &self.id
    }
    /// The templates the session was seeded with.
    pub fn seeds(&self) -> &[TemplateMessage] {
        &self.seeds
    }
    /// True once the session ended and every utterance was handled.
    pub fn finished(&self) -> bool {
        self.finished
    }
    /// True when messages are known to be missing (no begin, a `seq` gap, utterances short
    /// of the end's count): the service should fetch the bench's log. Cleared by
    /// [`Follower::recovery_done`].
    pub fn needs_recovery(&self) -> bool {
        self.gap && !self.finished
    }
    /// The service tried to recover (successfully or not): stop asking until a new gap.
    pub fn recovery_done(&mut self) {
        self.gap = false;
        self.recovered = true;
    }
    /// Utterances handled so far.
    pub fn handled(&self) -> u64 {
        self.next_seq
    }

    /// The problem so far.
    pub fn problem(&mut self) -> duet_protocol::Problem {
        self.ensure_lang();
        self.lang.as_ref().map(|l| l.problem()).unwrap_or_default()
    }

    /// Takes one message; true when it was new (the service logs only new ones). Messages
    /// of other kinds are ignored (false).
    pub fn accept(&mut self, msg: &AnyMessage) -> bool {
        match msg {
            AnyMessage::SessionBegin(b) => {
                if self.begin.is_some() {
                    return false;
                }
                self.begin = Some(b.clone());
                self.dirty = true;
                true
            }
            AnyMessage::SessionEnd(e) => {
                if self.end.is_some() {
                    return false;
                }
                if e.utterances > self.utterances.len() as u64 {
                    self.gap = true;
                }
                self.end = Some(e.clone());
                true
            }
            AnyMessage::StaticFrame(f) => {
                if !self.seen_frames.insert((f.name.clone(), f.t.to_bits())) {
                    return false;
                }
                self.frames.push(f.clone());
                self.dirty = true; // frames are few: rebuild (parents may come in any order)
                self.stream_t = self.stream_t.max(f.t);
                true
            }
            AnyMessage::ToolPose(p) => {
                if !self.seen_poses.insert((p.device.clone(), p.seq)) {
                    return false;
                }
                let last = self.last_pose_seq.get(&p.device).copied();
                match last {
                    None if p.seq > 0 => self.gap = true,
                    Some(l) if p.seq > l + 1 => self.gap = true,
                    _ => {}
                }
                if last.is_none_or(|l| p.seq > l) {
                    self.last_pose_seq.insert(p.device.clone(), p.seq);
                }
                self.poses.push(p.clone());
                if let Some(lang) = self.lang.as_mut().filter(|_| !self.dirty) {
                    if let Err(e) = lang.add_pose(&pose_record(p)) {
                        tracing::warn!(session = %self.id, error = %e, "pose dropped");
                    }
                }
                self.stream_t = self.stream_t.max(p.t);
                true
            }
            AnyMessage::TriggerEvent(b) => {
                if !self
                    .seen_buttons
                    .insert((b.device.clone(), b.t.to_bits(), b.pressed))
                {
                    return false;
                }
                let late = self.buttons.last().is_some_and(|l| l.t > b.t);
                self.buttons.push(b.clone());
                if late {
                    self.dirty = true;
                } else if let Some(lang) = self.lang.as_mut().filter(|_| !self.dirty) {
                    lang.add_button(&button_record(b));
                }
                self.stream_t = self.stream_t.max(b.t);
                true
            }
            AnyMessage::Utterance(u) => {
                if u.seq < self.next_seq || self.utterances.contains_key(&u.seq) {
                    return false;
                }
                if u.seq > self.next_seq && !self.utterances.contains_key(&(u.seq - 1)) {
                    self.gap = true;
                }
                self.utterances.insert(u.seq, u.clone());
                true
            }
            _ => false,
        }
    }

    /// Takes every message of a bench's session log (in time order, duplicates dropped);
    /// returns the new ones, for the service's log.
    pub fn accept_log(&mut self, log: &SessionLog) -> Vec<AnyMessage> {
        let mut all: Vec<(f64, u8, AnyMessage)> = Vec::new();
        if let Some(b) = &log.begin {
            all.push((f64::NEG_INFINITY, 0, AnyMessage::SessionBegin(b.clone())));
        }
        all.extend(
            log.frames
                .iter()
                .map(|f| (f.t, 1, AnyMessage::StaticFrame(f.clone()))),
        );
        all.extend(
            log.poses
                .iter()
                .map(|p| (p.t, 2, AnyMessage::ToolPose(p.clone()))),
        );
        all.extend(
            log.buttons
                .iter()
                .map(|b| (b.t, 2, AnyMessage::TriggerEvent(b.clone()))),
        );
        all.extend(
            log.utterances
                .iter()
                .map(|u| (u.t, 3, AnyMessage::Utterance(u.clone()))),
        );
        if let Some(e) = &log.end {
            all.push((f64::INFINITY, 4, AnyMessage::SessionEnd(e.clone())));
        }
        all.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let mut new = Vec::new();
        for (_, _, m) in all {
            if self.accept(&m) {
                new.push(m);
            }
        }
        new
    }

    /// Rebuilds the language session from the raw stream when needed; utterances already
    /// handled are applied again (their feedback was sent before).
    fn ensure_lang(&mut self) {
        if !self.dirty && self.lang.is_some() {
            return;
        }
        let reference = reference_of(self.begin.as_ref());
        let mut lang = Session::new(&reference);
        for t in &self.seeds {
            if let Err(e) = lang.add_template(&t.name, &t.template, &t.locations) {
                tracing::warn!(session = %self.id, template = %t.name, error = %e, "seed refused");
            }
        }
        let mut frames: Vec<&StaticFrame> = self.frames.iter().collect();
        frames.sort_by(|a, b| a.t.total_cmp(&b.t));
        // parents before children: retry the refused ones while progress is made
        let mut pending: Vec<&StaticFrame> = frames;
        loop {
            let before = pending.len();
            pending.retain(|f| lang.add_frame(&frame_record(f)).is_err());
            if pending.is_empty() || pending.len() == before {
                break;
            }
        }
        for p in &self.poses {
            if let Err(e) = lang.add_pose(&pose_record(p)) {
                tracing::warn!(session = %self.id, error = %e, "pose dropped");
            }
        }
        self.buttons.sort_by(|a, b| a.t.total_cmp(&b.t));
        for b in &self.buttons {
            lang.add_button(&button_record(b));
        }
        for seq in 0..self.next_seq {
            if let Some(u) = self.utterances.get(&seq) {
                let _ = lang.utterance(&speech_record(u));
            }
        }
        self.lang = Some(lang);
        self.dirty = false;
    }

    /// Applies every utterance that is ready: the next in `seq` order once the stream has
    /// reached its `ready_at`; at the session's end all of them (skipping any still missing
    /// once recovery was tried).
    pub fn step(&mut self) -> Outputs {
        let mut out = Outputs::default();
        if self.finished {
            return out;
        }
        self.ensure_lang();
        let ending = self.end.is_some() && (!self.gap || self.recovered);
        while let Some(lang) = self.lang.as_mut() {
            let Some(u) = self.utterances.get(&self.next_seq) else {
                let more = self.utterances.range(self.next_seq..).next().is_some();
                if ending && more {
                    tracing::warn!(session = %self.id, seq = self.next_seq, "utterance never received");
                    self.next_seq += 1;
                    continue;
                }
                break;
            };
            let sr = speech_record(u);
            if !ending && lang.ready_at(&sr) > self.stream_t {
                break;
            }
            let mut fb = Feedback {
                session: self.id.clone(),
                seq: u.seq,
                text: u.text.clone(),
                tasks: vec![],
                constraints: vec![],
                notes: vec![],
                error: None,
            };
            match lang.utterance(&sr) {
                Ok(effect) => {
                    fb.tasks = effect.tasks.clone();
                    fb.constraints = effect.constraint_texts();
                    fb.notes = effect.notes.clone();
                    out.problem_changed = true;
                    if let Some(name) = &effect.taught {
                        if let Some(t) = lang
                            .taught_templates()
                            .into_iter()
                            .find(|t| &t.name == name)
                        {
                            out.taught.push(t);
                        }
                    }
                }
                Err(e) => fb.error = Some(e.to_string()),
            }
            out.feedback.push(fb);
            self.next_seq += 1;
        }
        if ending && self.utterances.range(self.next_seq..).next().is_none() {
            self.finished = true;
            out.finished = true;
            out.problem_changed = true;
        }
        out
    }
}

fn pose_record(p: &ToolPose) -> PoseRecord {
    PoseRecord {
        t: p.t,
        device: p.device.clone(),
        parent: p.parent.clone(),
        pose: p.pose,
    }
}

fn button_record(b: &TriggerEvent) -> ButtonRecord {
    ButtonRecord {
        t: b.t,
        device: b.device.clone(),
        pressed: b.pressed,
    }
}

fn frame_record(f: &StaticFrame) -> FrameRecord {
    FrameRecord {
        t: f.t,
        name: f.name.clone(),
        parent: f.parent.clone(),
        pose: f.pose,
    }
}

fn speech_record(u: &Utterance) -> SpeechRecord {
    SpeechRecord {
        t: u.t,
        text: u.text.clone(),
        words: u.words.clone(),
    }
}
