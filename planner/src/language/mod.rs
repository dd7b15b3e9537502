//! The teaching language: speech plus demonstration in, an OVC problem out (the paper's
//! Section IV, made precise).
//!
//! - [`Language`]: the lexicon (`lexicon/lexicon.toml`) and grammar (`lexicon/grammar.cfg`),
//!   built in and replaceable at run time ([`Language::load`]).
//! - Tokens: homophones, fillers, taught names, synonyms, numbers, word classes; an unknown
//!   word is an error naming it and the closest known word.
//! - An Earley chart parser (polynomial) gives the parse tree.
//! - [`Session`]: compiles a teaching session utterance by utterance; each utterance applies
//!   atomically (a rejected one changes nothing). Demonstrated locations come from trigger
//!   presses (or tool dwells when the bench has no trigger); each `here` takes them in order.
//! - Semantics: `and` groups tasks, `then`/`before`/`after` order them (`starts_after_end`),
//!   a time on a relation is its `max_gap`, on a task its duration `[0.85 d, 1.15 d]`;
//!   `pick … and place it …` is one OVC; `the same location` is the most recent location
//!   (LIFO); `showing NAME corner here … location here …` defines a storage;
//!   `this task is called NAME` saves the previous utterance's tasks as a template.
//! - [`compile()`]: a whole [`Recording`](duet_protocol::Recording) at once.
//! - [`ovc_text`]: the editable `.ovc` form, round-tripping with the JSON of CONTRACTS §2,
//!   and [`check`]: validation with line:column errors.
//! - [`showcases`]: the paper's four showcases as seeded recordings.
//!
//! ```
//! use duet_planner::language::{Session, speech};
//! use duet_protocol::{Pose, recording::{ButtonRecord, PoseRecord}};
//!
//! let mut s = Session::new("bench");
//! for (t, x) in [(1.0, 0.1), (2.0, 0.2)] {
//!     let pose = Pose::from_translation([x, 0.0, 0.0]);
//!     s.add_pose(&PoseRecord { t, device: "tool".into(), parent: "bench".into(), pose }).unwrap();
//!     s.add_button(&ButtonRecord { t, device: "tool".into(), pressed: true });
//!     s.add_button(&ButtonRecord { t: t + 0.05, device: "tool".into(), pressed: false });
//! }
//! let effect = s.utterance(&speech(0.5, "First glue a point here and then glue a point here", 0.4)).unwrap();
//! assert_eq!(effect.ovcs.len(), 2);
//! assert_eq!(s.problem().constraints.len(), 1);
//! ```

mod align;
mod apply;
pub mod check;
mod compile;
mod define;
mod error;
mod grammar;
mod lexicon;
pub mod ovc_text;
mod semantics;
mod session;
pub mod showcases;
mod tokens;

use std::path::Path;

pub use compile::{compile, compile_with};
pub use error::LanguageError;
pub use grammar::{Grammar, ParseFailure, Tree};
pub use lexicon::{Entry, Lexicon, edit_distance};
pub use session::{Session, SessionOptions, TaughtTemplate, UtteranceEffect, speech};
pub use tokens::{Name, NameKind, Token, tokenize};

/// The built-in lexicon (`planner/lexicon/lexicon.toml`).
pub const BUILTIN_LEXICON: &str = include_str!("../../lexicon/lexicon.toml");
/// The built-in grammar (`planner/lexicon/grammar.cfg`).
pub const BUILTIN_GRAMMAR: &str = include_str!("../../lexicon/grammar.cfg");

/// A lexicon with its grammar: everything needed to read an utterance.
#[derive(Debug, Clone)]
pub struct Language {
    pub(crate) lexicon: Lexicon,
    pub(crate) grammar: Grammar,
}

impl Language {
    /// The built-in lexicon and grammar.
    pub fn builtin() -> Language {
        // The built-in files are tested; failing here is a build defect, not bad input.
        #[allow(clippy::expect_used)]
        Language::from_texts(BUILTIN_LEXICON, "built-in lexicon.toml", BUILTIN_GRAMMAR)
            .expect("the built-in lexicon and grammar are valid")
    }

    /// A language from lexicon TOML text (`lexicon_file` names it in errors) and grammar text.
    pub fn from_texts(
        lexicon: &str,
        lexicon_file: &str,
        grammar: &str,
    ) -> Result<Language, LanguageError> {
        let mut lexicon = Lexicon::parse(lexicon, lexicon_file)?;
        let grammar = Grammar::parse(grammar)?;
        for (word, e) in &lexicon.entries {
            if let Some(t) = e.terminals.iter().find(|t| grammar.symbol(t).is_none()) {
                return Err(LanguageError::Lexicon {
                    file: lexicon_file.to_string(),
                    message: format!(
                        "word {word:?} has word class {t:?}, which the grammar does not use"
                    ),
                });
            }
        }
        for needed in ["NUM", "HERE", "NAMESTR", "TNAME", "SNAME", "LNAME"] {
            if grammar.symbol(needed).is_none() {
                return Err(LanguageError::Grammar {
                    line: 0,
                    message: format!("the grammar must use terminal {needed}"),
                });
            }
        }
        let mut lang = Language {
            lexicon: lexicon.clone(),
            grammar,
        };
        for e in lexicon.entries.values_mut() {
            e.mask = lang.mask_of(&e.terminals);
        }
        lang.lexicon = lexicon;
        Ok(lang)
    }

    /// Loads `dir/lexicon.toml` and `dir/grammar.cfg`.
    pub fn load(dir: &Path) -> Result<Language, LanguageError> {
        let read = |name: &str| {
            let path = dir.join(name);
            std::fs::read_to_string(&path).map_err(|e| LanguageError::Lexicon {
                file: path.display().to_string(),
                message: e.to_string(),
            })
        };
        let lex_path = dir.join("lexicon.toml");
        Language::from_texts(
            &read("lexicon.toml")?,
            &lex_path.display().to_string(),
            &read("grammar.cfg")?,
        )
    }

    /// The grammar.
    pub fn grammar(&self) -> &Grammar {
        &self.grammar
    }

    /// The lexicon.
    pub fn lexicon(&self) -> &Lexicon {
        &self.lexicon
    }

    /// The mask bit of a terminal (0 when the grammar does not use it).
    pub(crate) fn terminal_mask(&self, terminal: &str) -> u64 {
        self.grammar
            .symbol(terminal)
            .filter(|&s| (s as usize) < 64)
            .map_or(0, |s| 1u64 << s)
    }

    pub(crate) fn mask_of(&self, terminals: &[String]) -> u64 {
        terminals.iter().fold(0, |m, t| m | self.terminal_mask(t))
    }

    /// Tokenizes and parses a sentence with no session context (no taught names); returns
    /// the tree rendered with symbol names. For tests, tools and benchmarks.
    pub fn parse_text(&self, text: &str) -> Result<String, LanguageError> {
        let sp = speech(0.0, text, 0.3);
        let tokens = tokenize(self, text, &sp.words, &[])?;
        let tree = semantics::parse_tokens(self, text, &tokens)?;
        let words: Vec<String> = tokens.iter().map(|t| t.text.clone()).collect();
        Ok(tree.render(&self.grammar, &words))
    }
}
