//! Compiling a whole recording at once.

use std::sync::Arc;

use duet_protocol::{Problem, Record, Recording};

use super::Language;
use super::error::LanguageError;
use super::session::{Session, SessionOptions};

/// Compiles a recording with the built-in language and default options.
pub fn compile(recording: &Recording) -> Result<Problem, LanguageError> {
    compile_with(
        recording,
        Arc::new(Language::builtin()),
        SessionOptions::default(),
    )
    .map(|s| s.problem())
}

/// Compiles a recording; returns the session (its problem, taught templates).
///
/// Demonstrations are fed first, then the utterances in order; utterance `i` takes the
/// demonstrations after the previous one's window up to `slack` after its last word, but
/// not past the midpoint of the pause before utterance `i+1`. The last one takes the rest.
pub fn compile_with(
    recording: &Recording,
    lang: Arc<Language>,
    options: SessionOptions,
) -> Result<Session, LanguageError> {
    let reference = recording
        .header
        .as_ref()
        .map_or("bench", |h| h.reference_frame.as_str());
    let spw = options.seconds_per_word;
    let slack = options.slack;
    let mut session = Session::with_language(reference, lang, options);
    for r in &recording.records {
        match r {
            Record::Frame(f) => session.add_frame(f)?,
            Record::Pose(p) => session.add_pose(p)?,
            Record::Button(b) => session.add_button(b),
            Record::Header(_) | Record::Speech(_) => {}
        }
    }
    let utterances = recording.utterances(spw);
    for (i, u) in utterances.iter().enumerate() {
        let end = u.words.last().map_or(u.t, |w| w.t1);
        let until = match utterances.get(i + 1) {
            Some(next) => (end + slack).min(0.5 * (end + next.t)).max(end),
            None => f64::INFINITY,
        };
        session.utterance_until(u, until)?;
    }
    Ok(session)
}
