//! The lexicon (loaded from `lexicon.toml`): homophones, fillers, synonyms, numbers, time
//! units, verbs, objects, adjectives, articles and keywords, and the word classes
//! (grammar terminals) each word may be.

use std::collections::{BTreeMap, HashMap, HashSet};
use std::hash::{BuildHasherDefault, Hasher};

use serde::Deserialize;

use super::error::LanguageError;

/// The lexicon as written in `lexicon.toml`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct LexiconFile {
    #[serde(default)]
    homophones: BTreeMap<String, String>,
    #[serde(default)]
    fillers: WordList,
    #[serde(default)]
    synonyms: BTreeMap<String, String>,
    #[serde(default)]
    numbers: BTreeMap<String, f64>,
    #[serde(default)]
    time_units: BTreeMap<String, f64>,
    #[serde(default)]
    verbs: BTreeMap<String, String>,
    #[serde(default)]
    objects: BTreeMap<String, String>,
    #[serde(default)]
    adjectives: WordList,
    #[serde(default)]
    articles: WordList,
    #[serde(default)]
    keywords: BTreeMap<String, Vec<String>>,
}

#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct WordList {
    words: Vec<String>,
}

/// FNV-1a: a fast hash for short words (the maps are built from trusted lexicon files).
#[derive(Debug, Clone, Copy)]
pub struct Fnv(u64);

impl Default for Fnv {
    fn default() -> Self {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
}

impl Hasher for Fnv {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
    }
}

/// A hash map keyed by words.
pub type WordMap<V> = HashMap<String, V, BuildHasherDefault<Fnv>>;
/// A set of words.
pub type WordSet = HashSet<String, BuildHasherDefault<Fnv>>;

/// What the lexicon says about one word.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Entry {
    /// Grammar terminal names this word may be.
    pub terminals: Vec<String>,
    /// Canonical form (the action type of a verb, the object of a noun, else the word).
    pub canonical: String,
    /// The value of a number word.
    pub number: Option<f64>,
    /// Seconds of a time unit.
    pub seconds: Option<f64>,
    /// The grammar terminals as a token mask (set when the language is assembled).
    pub mask: u64,
}

/// A loaded lexicon.
#[derive(Debug, Clone)]
pub struct Lexicon {
    pub(crate) homophones: WordMap<String>,
    pub(crate) fillers: WordSet,
    /// Phrases (as word lists) and their replacements, longest phrase first.
    pub(crate) synonyms: Vec<(Vec<String>, Vec<String>)>,
    pub(crate) articles: WordSet,
    pub(crate) entries: WordMap<Entry>,
}

/// Terminal names the lexicon's tables produce (besides the `[keywords]` keys).
pub const VERB_GENERIC: &str = "VACT";
/// Terminal of pick verbs.
pub const VERB_PICK: &str = "VPICK";
/// Terminal of place verbs.
pub const VERB_PLACE: &str = "VPLACE";

impl Lexicon {
    /// Reads a lexicon from TOML text; `file` names it in errors.
    pub fn parse(text: &str, file: &str) -> Result<Lexicon, LanguageError> {
        let f: LexiconFile = toml::from_str(text).map_err(|e| LanguageError::Lexicon {
            file: file.to_string(),
            message: e.to_string().trim().to_string(),
        })?;
        let mut entries: WordMap<Entry> = WordMap::default();
        let mut add = |word: &str, terminal: &str, canonical: Option<&str>| {
            let e = entries.entry(word.to_string()).or_insert_with(|| Entry {
                canonical: word.to_string(),
                ..Entry::default()
            });
            if !e.terminals.iter().any(|t| t == terminal) {
                e.terminals.push(terminal.to_string());
            }
            if let Some(c) = canonical {
                e.canonical = c.to_string();
            }
        };
        for (w, kind) in &f.verbs {
            let t = match kind.as_str() {
                "pick" => VERB_PICK,
                "place" => VERB_PLACE,
                _ => VERB_GENERIC,
            };
            add(w, t, Some(kind));
        }
        for (w, c) in &f.objects {
            add(w, "OBJ", Some(c));
        }
        for w in &f.adjectives.words {
            add(w, "ADJ", None);
        }
        for w in &f.articles.words {
            add(w, "DET", None);
        }
        for w in f.time_units.keys() {
            add(w, "UNIT", None);
        }
        for w in f.numbers.keys() {
            add(w, "NUM", None);
        }
        for (terminal, words) in &f.keywords {
            for w in words {
                add(w, terminal, None);
            }
        }
        for (w, v) in &f.numbers {
            if let Some(e) = entries.get_mut(w) {
                e.number = Some(*v);
            }
        }
        for (w, v) in &f.time_units {
            if let Some(e) = entries.get_mut(w) {
                e.seconds = Some(*v);
            }
        }
        let split = |s: &str| -> Vec<String> { s.split_whitespace().map(str::to_string).collect() };
        let mut synonyms: Vec<(Vec<String>, Vec<String>)> = f
            .synonyms
            .iter()
            .map(|(a, b)| (split(a), split(b)))
            .collect();
        if let Some((a, _)) = synonyms.iter().find(|(a, _)| a.is_empty()) {
            return Err(LanguageError::Lexicon {
                file: file.to_string(),
                message: format!("empty synonym phrase {a:?}"),
            });
        }
        synonyms.sort_by(|a, b| b.0.len().cmp(&a.0.len()).then_with(|| a.0.cmp(&b.0)));
        Ok(Lexicon {
            homophones: f.homophones.into_iter().collect(),
            fillers: f.fillers.words.into_iter().collect(),
            synonyms,
            articles: f.articles.words.into_iter().collect(),
            entries,
        })
    }

    /// What the lexicon knows about a (normalised) word.
    pub fn entry(&self, word: &str) -> Option<&Entry> {
        self.entries.get(word)
    }

    /// Whether the word is an article (`a`, `the`, …).
    pub fn is_article(&self, word: &str) -> bool {
        self.articles.contains(word)
    }

    /// The known word closest to `word` (edit distance at most 1/3 of its length, ≥ 1),
    /// ties broken alphabetically.
    pub fn closest(&self, word: &str) -> Option<String> {
        let known = self
            .entries
            .keys()
            .chain(self.homophones.keys())
            .chain(self.fillers.iter());
        let limit = (word.chars().count() / 3).max(1);
        let mut best: Option<(usize, &String)> = None;
        for k in known {
            let d = edit_distance(word, k);
            if d <= limit && best.is_none_or(|(bd, bw)| d < bd || (d == bd && k < bw)) {
                best = Some((d, k));
            }
        }
        best.map(|(_, w)| w.clone())
    }
}

/// Levenshtein distance between two words.
pub fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    let mut cur = vec![0; b.len() + 1];
    for i in 1..=a.len() {
        cur[0] = i;
        for j in 1..=b.len() {
            let sub = prev[j - 1] + usize::from(a[i - 1] != b[j - 1]);
            cur[j] = sub.min(prev[j] + 1).min(cur[j - 1] + 1);
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    prev[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn built_in_lexicon_loads_and_knows_the_papers_words() {
        let lex = Lexicon::parse(super::super::BUILTIN_LEXICON, "built-in").unwrap();
        assert_eq!(lex.entry("take").unwrap().canonical, "pick");
        assert_eq!(lex.entry("put").unwrap().canonical, "place");
        assert!(
            lex.entry("one")
                .unwrap()
                .terminals
                .contains(&"DET".to_string())
        );
        assert_eq!(lex.entry("one").unwrap().number, Some(1.0));
        assert_eq!(lex.closest("glu"), Some("glue".to_string()));
        assert_eq!(lex.closest("screwdriver"), None);
    }

    #[test]
    fn bad_lexicon_names_the_problem() {
        let e = Lexicon::parse("[verbs]\nglue = 3\n", "x.toml").unwrap_err();
        assert!(e.to_string().contains("x.toml"), "{e}");
    }

    #[test]
    fn edit_distance_counts_edits() {
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("", "ab"), 2);
    }
}
