//! From an utterance's words to grammar tokens: the "ease of use" pipeline of the paper
//! (Section IV-D): homophones, fillers, taught names, synonyms, numbers, word classes.

use duet_protocol::recording::Word;

use super::Language;
use super::error::LanguageError;

/// What a taught name stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum NameKind {
    /// A task template (`glue a small bolt`).
    Template,
    /// A storage (`small bolt storage`).
    Storage,
    /// A named location.
    Location,
}

/// A taught name the tokenizer recognises as one token.
#[derive(Debug, Clone, PartialEq)]
pub struct Name {
    /// What it names.
    pub kind: NameKind,
    /// The name (its words joined by single spaces).
    pub name: String,
    words: Vec<String>,
}

impl Name {
    /// A name of `kind`; its words are matched with any article standing for any article.
    pub fn new(kind: NameKind, name: &str) -> Name {
        Name {
            kind,
            name: name.to_string(),
            words: name.split_whitespace().map(str::to_string).collect(),
        }
    }
}

/// One grammar token.
#[derive(Debug, Clone, PartialEq)]
pub struct Token {
    /// The (normalised) word, or the name for name tokens.
    pub text: String,
    /// Canonical meaning (action type of a verb, object of a noun, else `text`).
    pub canonical: String,
    /// Bit `i` set when the token may be grammar terminal `i`.
    pub mask: u64,
    /// Value of a number.
    pub number: Option<f64>,
    /// Seconds of a time unit.
    pub seconds: Option<f64>,
    /// Time span of the words it came from.
    pub t0: f64,
    /// End of that span.
    pub t1: f64,
    /// 1-based position of its first word in the utterance.
    pub position: usize,
    /// A taught name (with what it names) or a free-form `NAMESTR` (kind `None`).
    pub name: Option<Option<NameKind>>,
}

#[derive(Debug, Clone)]
struct W {
    text: String,
    t0: f64,
    t1: f64,
    pos: usize,
}

/// Splits the utterance into normalised words with times (lower-case, punctuation dropped).
fn words_of(words: &[Word]) -> Vec<W> {
    let mut out = Vec::with_capacity(words.len());
    for (i, w) in words.iter().enumerate() {
        for piece in w.w.split(['-', '/']) {
            let mut s = String::with_capacity(piece.len());
            let chars: Vec<char> = piece.chars().collect();
            for (k, &c) in chars.iter().enumerate() {
                let keep_dot = c == '.'
                    && k > 0
                    && chars[k - 1].is_ascii_digit()
                    && chars.get(k + 1).is_some_and(char::is_ascii_digit);
                if c.is_alphanumeric() || keep_dot {
                    s.extend(c.to_lowercase());
                }
            }
            if !s.is_empty() {
                out.push(W {
                    text: s,
                    t0: w.t0,
                    t1: w.t1,
                    pos: i + 1,
                });
            }
        }
    }
    out
}

/// Tokenizes an utterance. `names` are the session's taught names; `utterance` is quoted
/// in errors.
pub fn tokenize(
    lang: &Language,
    utterance: &str,
    words: &[Word],
    names: &[Name],
) -> Result<Vec<Token>, LanguageError> {
    let lex = &lang.lexicon;
    let mut ws: Vec<W> = words_of(words);
    for w in &mut ws {
        if let Some(h) = lex.homophones.get(&w.text) {
            w.text = h.clone();
        }
    }
    ws.retain(|w| !lex.fillers.contains(&w.text));

    // Free-form names: after `is called`/`is named`, and between `showing` and the first
    // `corner`/`location`.
    let mut namestr: Option<(usize, W)> = None;
    if let Some(i) = (0..ws.len().saturating_sub(1))
        .find(|&i| ws[i].text == "is" && matches!(ws[i + 1].text.as_str(), "called" | "named"))
    {
        ws[i + 1].text = "called".into();
        let rest: Vec<W> = ws.split_off(i + 2);
        if let Some(w) = join_name(lex, &rest) {
            namestr = Some((ws.len(), w));
        }
    } else if ws
        .first()
        .is_some_and(|w| has_terminal(lang, &w.text, "SHOWING"))
    {
        let start = if ws.get(1).is_some_and(|w| lex.is_article(&w.text)) {
            2
        } else {
            1
        };
        let end = (start..ws.len())
            .find(|&k| {
                has_terminal(lang, &ws[k].text, "CORNER") || has_terminal(lang, &ws[k].text, "SLOT")
            })
            .unwrap_or(ws.len());
        if end > start {
            let name: Vec<W> = ws.drain(start..end).collect();
            if let Some(w) = join_name(lex, &name) {
                namestr = Some((start, w));
            }
        }
    }

    let mut tokens: Vec<Token> = Vec::with_capacity(ws.len() + 1);
    let mut i = 0;
    let mut pending: Vec<W> = Vec::new();
    while i <= ws.len() {
        if let Some((at, w)) = &namestr {
            if *at == i {
                flush(lang, utterance, &mut pending, &mut tokens)?;
                tokens.push(name_token(lang, w, None));
            }
        }
        if i == ws.len() {
            break;
        }
        // Longest taught name starting here.
        let best = names
            .iter()
            .filter(|n| matches_at(lex, &ws, i, &n.words))
            .max_by_key(|n| n.words.len());
        if let Some(n) = best {
            flush(lang, utterance, &mut pending, &mut tokens)?;
            let last = &ws[i + n.words.len() - 1];
            let w = W {
                text: n.name.clone(),
                t0: ws[i].t0,
                t1: last.t1,
                pos: ws[i].pos,
            };
            tokens.push(name_token(lang, &w, Some(n.kind)));
            i += n.words.len();
        } else {
            pending.push(ws[i].clone());
            i += 1;
        }
    }
    flush(lang, utterance, &mut pending, &mut tokens)?;
    Ok(tokens)
}

fn has_terminal(lang: &Language, word: &str, terminal: &str) -> bool {
    lang.lexicon
        .entry(word)
        .is_some_and(|e| e.terminals.iter().any(|t| t == terminal))
}

fn join_name(lex: &super::lexicon::Lexicon, ws: &[W]) -> Option<W> {
    let skip = usize::from(ws.len() > 1 && lex.is_article(&ws[0].text));
    let ws = &ws[skip..];
    let first = ws.first()?;
    let last = ws.last()?;
    let text = ws
        .iter()
        .map(|w| w.text.as_str())
        .collect::<Vec<_>>()
        .join(" ");
    Some(W {
        text,
        t0: first.t0,
        t1: last.t1,
        pos: first.pos,
    })
}

fn matches_at(lex: &super::lexicon::Lexicon, ws: &[W], i: usize, name: &[String]) -> bool {
    if name.is_empty() || i + name.len() > ws.len() {
        return false;
    }
    name.iter()
        .zip(&ws[i..])
        .all(|(n, w)| *n == w.text || (lex.is_article(n) && lex.is_article(&w.text)))
}

fn name_token(lang: &Language, w: &W, kind: Option<NameKind>) -> Token {
    let terminal = match kind {
        None => "NAMESTR",
        Some(NameKind::Template) => "TNAME",
        Some(NameKind::Storage) => "SNAME",
        Some(NameKind::Location) => "LNAME",
    };
    Token {
        text: w.text.clone(),
        canonical: w.text.clone(),
        mask: lang.terminal_mask(terminal),
        number: None,
        seconds: None,
        t0: w.t0,
        t1: w.t1,
        position: w.pos,
        name: Some(kind),
    }
}

/// Applies synonyms and numbers to ordinary words and looks up their word classes.
fn flush(
    lang: &Language,
    utterance: &str,
    pending: &mut Vec<W>,
    out: &mut Vec<Token>,
) -> Result<(), LanguageError> {
    if pending.is_empty() {
        return Ok(());
    }
    let lex = &lang.lexicon;
    let ws = std::mem::take(pending);
    // Synonyms, longest phrase first at each position.
    let mut syn: Vec<W> = Vec::with_capacity(ws.len());
    let mut i = 0;
    while i < ws.len() {
        let hit = lex.synonyms.iter().find(|(phrase, _)| {
            i + phrase.len() <= ws.len() && phrase.iter().zip(&ws[i..]).all(|(p, w)| *p == w.text)
        });
        match hit {
            Some((phrase, repl)) => {
                let (t0, t1, pos) = (ws[i].t0, ws[i + phrase.len() - 1].t1, ws[i].pos);
                for r in repl {
                    syn.push(W {
                        text: r.clone(),
                        t0,
                        t1,
                        pos,
                    });
                }
                i += phrase.len();
            }
            None => {
                syn.push(ws[i].clone());
                i += 1;
            }
        }
    }
    let mut k = 0;
    while k < syn.len() {
        let w = &syn[k];
        let mut number = w.text.parse::<f64>().ok().filter(|v| v.is_finite());
        let mut t1 = w.t1;
        let entry = lex.entry(&w.text);
        if number.is_none() {
            number = entry.and_then(|e| e.number);
        }
        let mut consumed = 1;
        // "twenty five" = 25
        if let Some(v) = number {
            if v >= 20.0 && v % 10.0 == 0.0 {
                if let Some(next) = syn
                    .get(k + 1)
                    .and_then(|n| lex.entry(&n.text))
                    .and_then(|e| e.number)
                {
                    if (1.0..10.0).contains(&next) && next.fract() == 0.0 {
                        number = Some(v + next);
                        t1 = syn[k + 1].t1;
                        consumed = 2;
                    }
                }
            }
        }
        let mut mask = entry.map_or(0, |e| e.mask);
        if number.is_some() {
            mask |= lang.terminal_mask("NUM");
        }
        if mask == 0 {
            return Err(LanguageError::UnknownWord {
                utterance: utterance.to_string(),
                word: w.text.clone(),
                position: w.pos,
                closest: lex.closest(&w.text),
            });
        }
        out.push(Token {
            text: w.text.clone(),
            canonical: entry
                .map(|e| e.canonical.clone())
                .unwrap_or_else(|| w.text.clone()),
            mask,
            number,
            seconds: entry.and_then(|e| e.seconds),
            t0: w.t0,
            t1,
            position: w.pos,
            name: None,
        });
        k += consumed;
    }
    Ok(())
}
