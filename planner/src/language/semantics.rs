//! From the parse tree to what the sentence means ([`Sentence`]), before any location is
//! resolved: tasks with their verbs, objects, location references and durations, grouped
//! and ordered as said.

use super::Language;
use super::error::LanguageError;
use super::grammar::Tree;
use super::tokens::Token;

/// What a sentence means.
#[derive(Debug, Clone, PartialEq)]
pub enum Sentence {
    /// Tasks and their relations.
    Spec(Elem),
    /// `this task is called NAME`.
    Teach(String),
    /// `this location is called NAME`.
    NameLocation(String),
    /// `showing NAME corner here … location here …`: item kinds in order (true = corner).
    Show(String, Vec<(bool, usize)>),
}

/// A part of a specification.
#[derive(Debug, Clone, PartialEq)]
pub enum Elem {
    /// One task.
    Task(TaskSpec),
    /// Tasks joined by `and`: no order among them.
    Group(Vec<Elem>),
    /// Parts joined by relations; the first has no relation.
    Seq(Vec<(Option<Rel>, Elem)>),
}

/// A relation between consecutive parts of a sequence.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rel {
    /// `after`: the part after the relation comes first.
    pub reversed: bool,
    /// `then within 5 seconds`: the max gap.
    pub gap: Option<f64>,
}

/// The verb of a task.
#[derive(Debug, Clone, PartialEq)]
pub enum Verb {
    /// A glue-like action of this canonical type.
    Act(String),
    /// Pick.
    Pick,
    /// Place.
    Place,
    /// A taught template, by name.
    Template(String),
}

/// A location reference.
#[derive(Debug, Clone, PartialEq)]
pub enum LocRef {
    /// `here`: a demonstrated location (the token index).
    Here(usize),
    /// `the same location`: the most recent location.
    Same,
    /// A named location.
    Named(String),
    /// Words that would name a location that does not exist.
    Unknown(String),
}

/// Where a pick takes its object.
#[derive(Debug, Clone, PartialEq)]
pub enum Source {
    /// A known storage.
    Storage(String),
    /// Words that would name a storage that does not exist.
    UnknownStorage(String),
    /// A location.
    Loc(LocRef),
}

/// A duration said on a task.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Duration {
    /// Seconds.
    pub seconds: f64,
    /// `within`: at most; otherwise about (±15 %).
    pub at_most: bool,
}

/// One task as said.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskSpec {
    /// Verb.
    pub verb: Verb,
    /// Object (adjectives and noun), `None` for `it`.
    pub object: Option<String>,
    /// Locations (a line's points, or one task per location for points).
    pub locs: Vec<LocRef>,
    /// `from here to here`.
    pub from_to: bool,
    /// Pick source.
    pub source: Option<Source>,
    /// Duration.
    pub duration: Option<Duration>,
    /// Token index of the verb (for messages).
    pub at: usize,
}

/// Parses tokens with the language's grammar.
pub fn parse_tokens(
    lang: &Language,
    utterance: &str,
    tokens: &[Token],
) -> Result<Tree, LanguageError> {
    let masks: Vec<u64> = tokens.iter().map(|t| t.mask).collect();
    lang.grammar.parse_masks(&masks).map_err(|f| {
        let at = match tokens.get(f.at) {
            Some(t) => format!("word {} {:?}", t.position, t.text),
            None => "the end".to_string(),
        };
        LanguageError::NoParse {
            utterance: utterance.to_string(),
            at,
            expected: f.expected,
        }
    })
}

struct Reader<'a> {
    lang: &'a Language,
    tokens: &'a [Token],
    utterance: &'a str,
}

/// Reads the meaning of a parse tree.
pub fn interpret(
    lang: &Language,
    utterance: &str,
    tokens: &[Token],
    tree: &Tree,
) -> Result<Sentence, LanguageError> {
    let r = Reader {
        lang,
        tokens,
        utterance,
    };
    let top = tree
        .children()
        .first()
        .ok_or_else(|| r.err("empty parse"))?;
    match r.name(top) {
        "TEACH" => Ok(Sentence::Teach(r.namestr(top)?)),
        "NAMELOC" => Ok(Sentence::NameLocation(r.namestr(top)?)),
        "SHOW" => {
            let name = r.namestr(top)?;
            let mut items = Vec::new();
            r.collect_show(top, &mut items);
            Ok(Sentence::Show(name, items))
        }
        _ => Ok(Sentence::Spec(r.elem(top)?)),
    }
}

impl Reader<'_> {
    fn err(&self, message: &str) -> LanguageError {
        LanguageError::Meaning {
            utterance: self.utterance.to_string(),
            message: message.to_string(),
        }
    }

    fn name(&self, t: &Tree) -> &str {
        match t {
            Tree::Leaf(i) => self.term(*i, t),
            Tree::Node(s, _) => self.lang.grammar.name(*s),
        }
    }

    /// For a leaf: which terminal it matched is not recorded, so leaves are identified by
    /// their token; this returns the token text.
    fn term<'b>(&'b self, i: usize, _t: &Tree) -> &'b str {
        self.tokens.get(i).map_or("", |t| t.text.as_str())
    }

    fn tok(&self, t: &Tree) -> Option<&Token> {
        match t {
            Tree::Leaf(i) => self.tokens.get(*i),
            Tree::Node(..) => None,
        }
    }

    fn is(&self, t: &Tree, terminal: &str) -> bool {
        self.tok(t)
            .is_some_and(|k| k.mask & self.lang.terminal_mask(terminal) != 0)
    }

    fn leaves(&self, t: &Tree, out: &mut Vec<usize>) {
        match t {
            Tree::Leaf(i) => out.push(*i),
            Tree::Node(_, c) => c.iter().for_each(|c| self.leaves(c, out)),
        }
    }

    fn text_of(&self, t: &Tree) -> String {
        let mut ix = Vec::new();
        self.leaves(t, &mut ix);
        ix.iter()
            .map(|&i| self.tokens[i].canonical.as_str())
            .collect::<Vec<_>>()
            .join(" ")
    }

    fn namestr(&self, t: &Tree) -> Result<String, LanguageError> {
        let mut ix = Vec::new();
        self.leaves(t, &mut ix);
        ix.iter()
            .map(|&i| &self.tokens[i])
            .find(|k| k.name == Some(None))
            .map(|k| k.text.clone())
            .ok_or_else(|| self.err("missing name"))
    }

    fn collect_show(&self, t: &Tree, out: &mut Vec<(bool, usize)>) {
        for c in t.children() {
            match c {
                Tree::Node(..) if self.name(c) == "SITEM" => {
                    let corner = c.children().first().is_some_and(|k| self.is(k, "CORNER"));
                    if let Some(Tree::Leaf(h)) = c.children().iter().find(|k| self.is(k, "HERE")) {
                        out.push((corner, *h));
                    }
                }
                Tree::Node(..) => self.collect_show(c, out),
                Tree::Leaf(_) => {}
            }
        }
    }

    fn elem(&self, t: &Tree) -> Result<Elem, LanguageError> {
        match self.name(t) {
            "TASK" => Ok(Elem::Task(self.task(t)?)),
            "GROUP" => {
                let mut items = Vec::new();
                self.flatten_group(t, &mut items)?;
                Ok(if items.len() == 1 {
                    items.remove(0)
                } else {
                    Elem::Group(items)
                })
            }
            "SPEC" | "CHAIN" | "NESTED" | "LINKS" => {
                let mut items: Vec<(Option<Rel>, Elem)> = Vec::new();
                self.flatten_seq(t, &mut items)?;
                Ok(if items.len() == 1 {
                    items.remove(0).1
                } else {
                    Elem::Seq(items)
                })
            }
            other => {
                let c = t.children();
                if c.len() == 1 {
                    self.elem(&c[0])
                } else {
                    Err(self.err(&format!("cannot read a {other} as tasks")))
                }
            }
        }
    }

    fn flatten_group(&self, t: &Tree, out: &mut Vec<Elem>) -> Result<(), LanguageError> {
        for c in t.children() {
            match self.name(c) {
                "GROUP" => self.flatten_group(c, out)?,
                "TASK" => out.push(Elem::Task(self.task(c)?)),
                _ => {}
            }
        }
        Ok(())
    }

    fn flatten_seq(
        &self,
        t: &Tree,
        out: &mut Vec<(Option<Rel>, Elem)>,
    ) -> Result<(), LanguageError> {
        let mut rel: Option<Rel> = None;
        for c in t.children() {
            match self.name(c) {
                "LINKS" | "CHAIN" => self.flatten_seq(c, out)?,
                "RELP" => rel = Some(self.rel(c)),
                "NESTED" => {
                    let e = self.elem(c)?;
                    out.push((rel.take(), e));
                }
                "GROUP" | "TASK" => {
                    let e = self.elem(c)?;
                    out.push((rel.take(), e));
                }
                _ => {}
            }
        }
        Ok(())
    }

    fn rel(&self, t: &Tree) -> Rel {
        let reversed = t.children().first().is_some_and(|c| self.is(c, "AFTER"));
        let gap = t
            .children()
            .iter()
            .find(|c| self.name(c) == "TP")
            .map(|tp| self.tp(tp).seconds);
        Rel { reversed, gap }
    }

    fn tp(&self, t: &Tree) -> Duration {
        let c = t.children();
        let at_most = c
            .first()
            .and_then(|k| self.tok(k))
            .is_some_and(|k| k.text == "within");
        let num = c
            .iter()
            .filter_map(|k| self.tok(k))
            .find(|k| k.number.is_some() && k.seconds.is_none());
        let unit = c
            .iter()
            .filter_map(|k| self.tok(k))
            .find_map(|k| k.seconds)
            .unwrap_or(1.0);
        let n = if c.len() == 3 && self.is(&c[1], "DET") && !self.is(&c[1], "NUM") {
            1.0
        } else {
            num.and_then(|k| k.number).unwrap_or(1.0)
        };
        Duration {
            seconds: n * unit,
            at_most,
        }
    }

    fn task(&self, t: &Tree) -> Result<TaskSpec, LanguageError> {
        let c = t.children();
        let head = c.first().ok_or_else(|| self.err("empty task"))?;
        let head_tok = self
            .tok(head)
            .ok_or_else(|| self.err("task without a verb"))?;
        let at = match head {
            Tree::Leaf(i) => *i,
            Tree::Node(..) => 0,
        };
        let verb = if self.is(head, "TNAME") {
            Verb::Template(head_tok.text.clone())
        } else if self.is(head, "VPICK") {
            Verb::Pick
        } else if self.is(head, "VPLACE") {
            Verb::Place
        } else {
            Verb::Act(head_tok.canonical.clone())
        };
        let mut spec = TaskSpec {
            verb,
            object: None,
            locs: Vec::new(),
            from_to: false,
            source: None,
            duration: None,
            at,
        };
        let mut after_from = false;
        for k in &c[1..] {
            match self.name(k) {
                "NP" => spec.object = self.np(k),
                "LOCS" => self.locs(k, &mut spec.locs),
                "LOC" => {
                    spec.locs.push(self.loc(k));
                    if after_from {
                        spec.from_to = true;
                    }
                }
                "TP" => spec.duration = Some(self.tp(k)),
                "SRC" => spec.source = Some(self.src(k)),
                _ if self.is(k, "PFROM") => after_from = true,
                _ => {}
            }
        }
        Ok(spec)
    }

    fn np(&self, t: &Tree) -> Option<String> {
        if t.children().iter().any(|c| self.is(c, "IT")) {
            return None;
        }
        let noun = t.children().iter().find(|c| self.name(c) == "NOUN")?;
        Some(self.text_of(noun))
    }

    fn locs(&self, t: &Tree, out: &mut Vec<LocRef>) {
        for c in t.children() {
            match self.name(c) {
                "LOCS" => self.locs(c, out),
                "LOC" => out.push(self.loc(c)),
                _ => {}
            }
        }
    }

    fn loc(&self, t: &Tree) -> LocRef {
        for c in t.children() {
            if let Tree::Leaf(i) = c {
                if self.is(c, "HERE") {
                    return LocRef::Here(*i);
                }
                if self.is(c, "LNAME") {
                    return LocRef::Named(self.tokens[*i].text.clone());
                }
            }
            match self.name(c) {
                "SAMELOC" => return LocRef::Same,
                "REFWORDS" => return LocRef::Unknown(self.text_of(c)),
                _ => {}
            }
        }
        LocRef::Unknown(self.text_of(t))
    }

    fn src(&self, t: &Tree) -> Source {
        for c in t.children() {
            if let Tree::Leaf(i) = c {
                if self.is(c, "HERE") {
                    return Source::Loc(LocRef::Here(*i));
                }
            }
            match self.name(c) {
                "LOC" => return Source::Loc(self.loc(c)),
                "SREF" => {
                    return match c.children() {
                        [k] if self.is(k, "SNAME") => Source::Storage(self.text_of(k)),
                        _ => Source::UnknownStorage(self.text_of(c)),
                    };
                }
                _ => {}
            }
        }
        Source::UnknownStorage(self.text_of(t))
    }
}
