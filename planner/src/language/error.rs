//! The teaching language's one error type.

use thiserror::Error;

/// Everything that can go wrong loading the language, compiling an utterance, or reading
/// and checking a problem. Utterance errors quote the utterance; nothing of a rejected
/// utterance is applied.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum LanguageError {
    /// The lexicon file is not valid.
    #[error("lexicon {file}: {message}")]
    Lexicon {
        /// File (or `built-in`).
        file: String,
        /// What is wrong, with the TOML line:column when known.
        message: String,
    },
    /// The grammar file is not valid.
    #[error("grammar line {line}: {message}")]
    Grammar {
        /// 1-based line in the grammar file.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A word neither the lexicon nor the session knows.
    #[error("utterance {utterance:?}: unknown word {word:?} (word {position}){}", closest_hint(.closest))]
    UnknownWord {
        /// The utterance.
        utterance: String,
        /// The word as spoken.
        word: String,
        /// 1-based position of the word in the utterance.
        position: usize,
        /// The closest known word, when one is close.
        closest: Option<String>,
    },
    /// The words are known but do not form a sentence of the grammar.
    #[error("utterance {utterance:?} does not parse: stopped at {at}; expected {}", expected.join(", "))]
    NoParse {
        /// The utterance.
        utterance: String,
        /// Where every parse stopped: `word N "w"`, or `the end`.
        at: String,
        /// Word classes that could have come there.
        expected: Vec<String>,
    },
    /// A storage name that was never shown.
    #[error("utterance {utterance:?}: unknown storage {name:?} (known: {})", known.join(", "))]
    UnknownStorage {
        /// The utterance.
        utterance: String,
        /// The name as said.
        name: String,
        /// The storages defined so far.
        known: Vec<String>,
    },
    /// A location name that was never given.
    #[error("utterance {utterance:?}: unknown location {name:?} (known: {})", known.join(", "))]
    UnknownLocation {
        /// The utterance.
        utterance: String,
        /// The name as said.
        name: String,
        /// The named locations so far.
        known: Vec<String>,
    },
    /// A template name that is not known (or has the wrong number of locations).
    #[error("utterance {utterance:?}: template {name:?}: {message}")]
    Template {
        /// The utterance.
        utterance: String,
        /// The template.
        name: String,
        /// What is wrong.
        message: String,
    },
    /// The number of location denominators (`here`) differs from the demonstrated locations.
    #[error(
        "utterance {utterance:?} has {heres} location denominator(s) (`here`) but {demonstrations} demonstrated location(s) go with it"
    )]
    CountMismatch {
        /// The utterance.
        utterance: String,
        /// `here`s in it.
        heres: usize,
        /// Demonstrated locations in its time window.
        demonstrations: usize,
    },
    /// The sentence parses but means nothing we can compile.
    #[error("utterance {utterance:?}: {message}")]
    Meaning {
        /// The utterance.
        utterance: String,
        /// What is wrong.
        message: String,
    },
    /// A frame or pose in the demonstration is unusable.
    #[error("demonstration at t={t}: {message}")]
    Demonstration {
        /// Time of the record.
        t: f64,
        /// What is wrong.
        message: String,
    },
    /// A problem file (`.ovc` or JSON) is malformed or inconsistent.
    #[error("{file}:{line}:{column}: {message}")]
    Problem {
        /// The file (or `<input>`).
        file: String,
        /// 1-based line (0 when the error has no single place).
        line: usize,
        /// 1-based column.
        column: usize,
        /// What is wrong, naming the item (`ovcs[2].actions[0]`, `location loc_3`).
        message: String,
    },
}

fn closest_hint(closest: &Option<String>) -> String {
    match closest {
        Some(c) => format!("; did you mean {c:?}?"),
        None => String::new(),
    }
}
