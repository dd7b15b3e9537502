//! A teaching session, compiled utterance by utterance.
//!
//! The session keeps the demonstration stream (frames, tool poses, trigger presses) and the
//! problem built so far. [`Session::utterance`] compiles one utterance against the
//! demonstrations since the previous utterance and applies it atomically: on error the
//! problem, the templates and the location stack are unchanged (the demonstrations shown
//! with a rejected utterance are dropped with it, so the instructor simply repeats both).

use std::collections::BTreeMap;
use std::sync::{Arc, OnceLock};

use duet_protocol::recording::{ButtonRecord, FrameRecord, PoseRecord, SpeechRecord, Word};
use duet_protocol::{Constraint, FrameDef, LocationDef, Pose, Problem, TemplateDef};

use super::Language;
use super::align::{self, Demo, DwellParams};
use super::apply::{self, State};
use super::error::LanguageError;
use super::semantics;
use super::tokens::tokenize;

/// Settings of a session (all with documented defaults, see [`Default`]).
#[derive(Debug, Clone, PartialEq)]
pub struct SessionOptions {
    /// Frame implicit (`here`) locations are stored in, when the bench shows it
    /// (default `workpiece`); otherwise the reference frame.
    pub location_frame: String,
    /// Demonstrations up to this long (s) after an utterance's last word still belong to it
    /// (default 1.5).
    pub slack: f64,
    /// Relative tolerance of a said duration: `d` becomes `[(1-tol) d, (1+tol) d]`
    /// (default 0.15, the paper's (1.7, 2.3) for 2 s).
    pub duration_tolerance: f64,
    /// Dwell radius (m) for benches without a trigger (default 0.005).
    pub dwell_radius: f64,
    /// Minimum dwell time (s) (default 0.5).
    pub dwell_min_duration: f64,
    /// Seconds per word when an utterance has no word times (default 0.35).
    pub seconds_per_word: f64,
}

impl Default for SessionOptions {
    fn default() -> Self {
        SessionOptions {
            location_frame: "workpiece".into(),
            slack: 1.5,
            duration_tolerance: 0.15,
            dwell_radius: 0.005,
            dwell_min_duration: 0.5,
            seconds_per_word: 0.35,
        }
    }
}

/// What one accepted utterance did.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct UtteranceEffect {
    /// The parse tree, rendered (`(S (SPEC ...))`).
    pub tree: String,
    /// OVCs added, in order.
    pub ovcs: Vec<String>,
    /// Constraints added.
    pub constraints: Vec<Constraint>,
    /// Locations added.
    pub locations: Vec<String>,
    /// Human-readable tasks (one per OVC added).
    pub tasks: Vec<String>,
    /// Other effects: a storage defined, a template saved, a location named.
    pub notes: Vec<String>,
    /// Template taught by this utterance.
    pub taught: Option<String>,
}

impl UtteranceEffect {
    /// The constraints as text for feedback: `o2 starts after o1 ends (within 20 s)`.
    pub fn constraint_texts(&self) -> Vec<String> {
        self.constraints
            .iter()
            .map(|c| {
                let gap = c
                    .max_gap
                    .map(|g| format!(" (within {g} s)"))
                    .unwrap_or_default();
                format!("{} starts after {} ends{gap}", c.then, c.first)
            })
            .collect()
    }
}

/// A template taught in this session, with the locations it refers to.
#[derive(Debug, Clone, PartialEq)]
pub struct TaughtTemplate {
    /// Its name.
    pub name: String,
    /// The template.
    pub template: TemplateDef,
    /// Definitions of every location its OVCs use.
    pub locations: BTreeMap<String, LocationDef>,
}

/// A teaching session (see the module docs).
#[derive(Debug, Clone)]
pub struct Session {
    lang: Arc<Language>,
    options: SessionOptions,
    reference_frame: String,
    poses: Vec<(f64, Pose)>,
    presses: Vec<(f64, Option<f64>)>,
    cursor: f64,
    state: State,
}

fn builtin() -> Arc<Language> {
    static LANG: OnceLock<Arc<Language>> = OnceLock::new();
    LANG.get_or_init(|| Arc::new(Language::builtin())).clone()
}

/// A speech record with words spread evenly (`seconds_per_word` each) from `t`.
pub fn speech(t: f64, text: &str, seconds_per_word: f64) -> SpeechRecord {
    SpeechRecord {
        t,
        text: text.to_string(),
        words: Vec::new(),
    }
    .with_word_times(seconds_per_word)
}

impl Session {
    /// A session with the built-in language and default options.
    pub fn new(reference_frame: &str) -> Session {
        Session::with_language(reference_frame, builtin(), SessionOptions::default())
    }

    /// A session with a given language and options.
    pub fn with_language(
        reference_frame: &str,
        lang: Arc<Language>,
        options: SessionOptions,
    ) -> Session {
        Session {
            lang,
            options,
            reference_frame: reference_frame.to_string(),
            poses: Vec::new(),
            presses: Vec::new(),
            cursor: f64::NEG_INFINITY,
            state: State::new(),
        }
    }

    /// The session's reference frame.
    pub fn reference_frame(&self) -> &str {
        &self.reference_frame
    }

    /// Adds a static frame (its parent must be the reference frame or a known frame).
    pub fn add_frame(&mut self, f: &FrameRecord) -> Result<(), LanguageError> {
        f.pose
            .validate()
            .map_err(|m| LanguageError::Demonstration {
                t: f.t,
                message: format!("frame {:?}: {m}", f.name),
            })?;
        if f.name == self.reference_frame {
            return Err(LanguageError::Demonstration {
                t: f.t,
                message: format!("frame {:?} is the reference frame", f.name),
            });
        }
        if f.parent != self.reference_frame && !self.state.problem.frames.contains_key(&f.parent) {
            return Err(LanguageError::Demonstration {
                t: f.t,
                message: format!("frame {:?} has unknown parent {:?}", f.name, f.parent),
            });
        }
        self.state.problem.frames.insert(
            f.name.clone(),
            FrameDef {
                parent: f.parent.clone(),
                pose: f.pose.normalized(),
            },
        );
        Ok(())
    }

    /// `reference_from_frame` for the reference frame or a known frame.
    fn reference_from(&self, frame: &str) -> Option<Pose> {
        apply::reference_from(&self.state.problem, &self.reference_frame, frame)
    }

    /// Adds a tool pose (in the reference frame or a known frame).
    pub fn add_pose(&mut self, p: &PoseRecord) -> Result<(), LanguageError> {
        p.pose
            .validate()
            .map_err(|m| LanguageError::Demonstration {
                t: p.t,
                message: format!("pose: {m}"),
            })?;
        let reference_from_parent =
            self.reference_from(&p.parent)
                .ok_or_else(|| LanguageError::Demonstration {
                    t: p.t,
                    message: format!("pose in unknown frame {:?}", p.parent),
                })?;
        let pose = reference_from_parent.compose(&p.pose);
        match self.poses.last() {
            Some((t, _)) if *t > p.t => {
                let i = self.poses.partition_point(|(pt, _)| *pt <= p.t);
                self.poses.insert(i, (p.t, pose));
            }
            _ => self.poses.push((p.t, pose)),
        }
        Ok(())
    }

    /// Adds a trigger press or release.
    pub fn add_button(&mut self, b: &ButtonRecord) {
        if b.pressed {
            self.presses.push((b.t, None));
        } else if let Some(last) = self.presses.last_mut() {
            if last.1.is_none() && b.t >= last.0 {
                last.1 = Some(b.t);
            }
        }
    }

    /// The stream time a live caller should wait for before [`Session::utterance`]: the
    /// utterance's last word plus `slack` (presses up to then belong to it).
    pub fn ready_at(&self, s: &SpeechRecord) -> f64 {
        let s = s.with_word_times(self.options.seconds_per_word);
        s.words.last().map_or(s.t, |w| w.t1) + self.options.slack
    }

    /// Compiles one utterance; its demonstrations are those since the previous utterance up
    /// to `slack` seconds after its last word (see [`Session::ready_at`]).
    pub fn utterance(&mut self, s: &SpeechRecord) -> Result<UtteranceEffect, LanguageError> {
        let s = s.with_word_times(self.options.seconds_per_word);
        let end = s.words.last().map_or(s.t, |w| w.t1);
        self.utterance_until(&s, end + self.options.slack)
    }

    /// Compiles one utterance with the demonstrations up to `until` (a batch compiler that
    /// knows when the next utterance starts uses this).
    pub fn utterance_until(
        &mut self,
        s: &SpeechRecord,
        until: f64,
    ) -> Result<UtteranceEffect, LanguageError> {
        let s = s.with_word_times(self.options.seconds_per_word);
        let after = self.cursor;
        self.cursor = self.cursor.max(until);
        let demos = self.demonstrations(after, until);
        self.apply_words(&s.text, &s.words, &demos)
    }

    fn demonstrations(&self, after: f64, until: f64) -> Vec<Demo> {
        if self.presses.is_empty() {
            let params = DwellParams {
                radius: self.options.dwell_radius,
                min_duration: self.options.dwell_min_duration,
            };
            align::from_dwells(&self.poses, after, until, params)
        } else {
            align::from_presses(&self.presses, &self.poses, after, until)
        }
    }

    /// Compiles an utterance against explicitly given demonstrated locations (one per
    /// `here`, in order; poses `reference_from_tool`). For tests and tools.
    pub fn utterance_with_locations(
        &mut self,
        text: &str,
        locations: &[Pose],
    ) -> Result<UtteranceEffect, LanguageError> {
        let sp = speech(0.0, text, self.options.seconds_per_word);
        let demos: Vec<Demo> = locations
            .iter()
            .enumerate()
            .map(|(i, &pose)| Demo { t: i as f64, pose })
            .collect();
        self.apply_words(text, &sp.words, &demos)
    }

    fn apply_words(
        &mut self,
        text: &str,
        words: &[Word],
        demos: &[Demo],
    ) -> Result<UtteranceEffect, LanguageError> {
        let lang = &*self.lang;
        let tokens = tokenize(lang, text, words, &self.state.names)?;
        let tree = semantics::parse_tokens(lang, text, &tokens)?;
        let sentence = semantics::interpret(lang, text, &tokens, &tree)?;
        let here_mask = lang.terminal_mask("HERE");
        let heres = tokens.iter().filter(|t| t.mask & here_mask != 0).count();
        if heres != demos.len() {
            return Err(LanguageError::CountMismatch {
                utterance: text.to_string(),
                heres,
                demonstrations: demos.len(),
            });
        }
        let ctx = apply::Ctx {
            utterance: text,
            tokens: &tokens,
            demos,
            reference_frame: &self.reference_frame,
            options: &self.options,
            here_mask,
        };
        let mut effect = if matches!(sentence, semantics::Sentence::Spec(_)) {
            // applied in place; `apply` undoes a failed specification itself
            apply::apply(&mut self.state, &ctx, &sentence)?
        } else {
            let mut next = self.state.clone();
            let effect = apply::apply(&mut next, &ctx, &sentence)?;
            self.state = next;
            effect
        };
        let words: Vec<String> = tokens.iter().map(|t| t.text.clone()).collect();
        effect.tree = tree.render(&lang.grammar, &words);
        Ok(effect)
    }

    /// The problem compiled so far.
    pub fn problem(&self) -> Problem {
        self.state.problem.clone()
    }

    /// The problem compiled so far, borrowed.
    pub fn problem_ref(&self) -> &Problem {
        &self.state.problem
    }

    /// Seeds the session with a template from the fleet library and the locations it uses.
    /// Locations whose names are taken in this session are renamed.
    pub fn add_template(
        &mut self,
        name: &str,
        template: &TemplateDef,
        locations: &BTreeMap<String, LocationDef>,
    ) -> Result<(), LanguageError> {
        let mut next = self.state.clone();
        super::define::seed_template(&mut next, name, template, locations, &self.reference_frame)?;
        self.state = next;
        Ok(())
    }

    /// Templates taught in this session (not the seeded ones), in teaching order.
    pub fn taught_templates(&self) -> Vec<TaughtTemplate> {
        self.state
            .taught
            .iter()
            .filter_map(|name| {
                let template = self.state.problem.templates.get(name)?.clone();
                let mut locations = BTreeMap::new();
                for o in &template.ovcs {
                    for a in &o.actions {
                        for l in &a.locations {
                            if let Some(d) = self.state.problem.locations.get(l) {
                                locations.insert(l.clone(), d.clone());
                            }
                        }
                    }
                }
                Some(TaughtTemplate {
                    name: name.clone(),
                    template,
                    locations,
                })
            })
            .collect()
    }
}
