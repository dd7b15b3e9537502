//! The context-free grammar (loaded from `grammar.cfg`) and its Earley chart parser.
//!
//! Earley's algorithm parses any CFG in O(n³) time (O(n²) for unambiguous grammars), unlike
//! the recursive-descent parser of the paper, which is exponential on ambiguous prefixes.
//! Terminals are word classes: each token carries a bit mask of the terminals it may be
//! (`place` is both a verb and a noun), so the grammar has at most 64 terminals.
//!
//! The tree is read back from the chart top-down; where a span has several derivations the
//! alternative written first in the grammar file wins, which makes the result deterministic.

use std::cell::RefCell;
use std::collections::HashMap;

use super::error::LanguageError;

/// A grammar symbol id: terminals first (`0..terminals.len()`), then nonterminals.
pub type Sym = u16;

/// A context-free grammar with an Earley parser.
#[derive(Debug, Clone)]
pub struct Grammar {
    terminals: Vec<String>,
    nonterminals: Vec<String>,
    index: HashMap<String, Sym>,
    rules: Vec<Rule>,
    rules_of: Vec<Vec<u16>>,
    /// Dotted-rule id of (rule, dot 0).
    dotted_base: Vec<u32>,
    dotted_count: usize,
    start: Sym,
    /// Terminals that can begin each rule / each nonterminal.
    first_of_rule: Vec<u64>,
    first_of_nt: Vec<u64>,
}

#[derive(Debug, Clone)]
struct Rule {
    lhs: Sym,
    rhs: Vec<Sym>,
}

/// A parse tree.
#[derive(Debug, Clone, PartialEq)]
pub enum Tree {
    /// A token (its index in the token list) matched as a terminal.
    Leaf(usize),
    /// A nonterminal and its children.
    Node(Sym, Vec<Tree>),
}

/// Why a sentence did not parse: the first token no parse could continue with (or the end).
#[derive(Debug, Clone, PartialEq)]
pub struct ParseFailure {
    /// Index of the token where every parse stopped (`len` for "sentence ended too early").
    pub at: usize,
    /// Terminals that could have come there.
    pub expected: Vec<String>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Item {
    rule: u16,
    dot: u8,
    origin: u16,
}

impl Grammar {
    /// Reads a grammar: lines `LHS -> A B | C`, `#` comments. The first rule's left-hand
    /// side is the start symbol. Symbols never on a left-hand side are terminals.
    pub fn parse(text: &str) -> Result<Grammar, LanguageError> {
        let err = |line: usize, message: String| LanguageError::Grammar { line, message };
        let mut raw: Vec<(usize, String, Vec<String>)> = Vec::new();
        for (i, line) in text.lines().enumerate() {
            let line_no = i + 1;
            let line = line.split('#').next().unwrap_or("").trim();
            if line.is_empty() {
                continue;
            }
            let (lhs, rhs) = line
                .split_once("->")
                .ok_or_else(|| err(line_no, "expected `LHS -> symbols`".into()))?;
            let lhs = lhs.trim();
            if lhs.is_empty() || lhs.contains(char::is_whitespace) {
                return Err(err(line_no, format!("bad left-hand side `{lhs}`")));
            }
            for alt in rhs.split('|') {
                let syms: Vec<String> = alt.split_whitespace().map(str::to_string).collect();
                if syms.is_empty() {
                    return Err(err(line_no, format!("empty alternative for {lhs}")));
                }
                raw.push((line_no, lhs.to_string(), syms));
            }
        }
        let Some(first) = raw.first() else {
            return Err(err(0, "the grammar has no rules".into()));
        };
        let start_name = first.1.clone();
        let mut nonterminals: Vec<String> = Vec::new();
        for (_, lhs, _) in &raw {
            if !nonterminals.contains(lhs) {
                nonterminals.push(lhs.clone());
            }
        }
        let mut terminals: Vec<String> = Vec::new();
        for (_, _, rhs) in &raw {
            for s in rhs {
                if !nonterminals.contains(s) && !terminals.contains(s) {
                    terminals.push(s.clone());
                }
            }
        }
        if terminals.len() > 64 {
            return Err(err(0, format!("{} terminals; at most 64", terminals.len())));
        }
        let mut index = HashMap::new();
        for (i, t) in terminals.iter().enumerate() {
            index.insert(t.clone(), i as Sym);
        }
        for (i, n) in nonterminals.iter().enumerate() {
            index.insert(n.clone(), (terminals.len() + i) as Sym);
        }
        let mut rules = Vec::new();
        let mut rules_of = vec![Vec::new(); nonterminals.len()];
        let mut dotted_base = Vec::new();
        let mut dotted_count = 0usize;
        for (_, lhs, rhs) in &raw {
            let lhs = index[lhs];
            let rhs: Vec<Sym> = rhs.iter().map(|s| index[s]).collect();
            rules_of[lhs as usize - terminals.len()].push(rules.len() as u16);
            dotted_base.push(dotted_count as u32);
            dotted_count += rhs.len() + 1;
            rules.push(Rule { lhs, rhs });
        }
        let start = index[&start_name];
        let tn = terminals.len();
        let mut first_of_nt = vec![0u64; nonterminals.len()];
        loop {
            let mut changed = false;
            for r in &rules {
                let f = r.rhs[0] as usize;
                let m = if f < tn {
                    1u64 << f
                } else {
                    first_of_nt[f - tn]
                };
                let slot = &mut first_of_nt[r.lhs as usize - tn];
                if *slot | m != *slot {
                    *slot |= m;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        let first_of_rule = rules
            .iter()
            .map(|r| {
                let f = r.rhs[0] as usize;
                if f < tn {
                    1u64 << f
                } else {
                    first_of_nt[f - tn]
                }
            })
            .collect();
        Ok(Grammar {
            first_of_rule,
            first_of_nt,
            terminals,
            nonterminals,
            index,
            rules,
            rules_of,
            dotted_base,
            dotted_count,
            start,
        })
    }

    /// The terminal names, in id order (bit `i` of a token mask is terminal `i`).
    pub fn terminals(&self) -> &[String] {
        &self.terminals
    }

    /// The id of a symbol by name.
    pub fn symbol(&self, name: &str) -> Option<Sym> {
        self.index.get(name).copied()
    }

    /// The name of a symbol.
    pub fn name(&self, sym: Sym) -> &str {
        let t = self.terminals.len();
        if (sym as usize) < t {
            &self.terminals[sym as usize]
        } else {
            &self.nonterminals[sym as usize - t]
        }
    }

    fn is_terminal(&self, sym: Sym) -> bool {
        (sym as usize) < self.terminals.len()
    }

    /// Parses tokens given as terminal masks; returns the tree of the start symbol.
    pub fn parse_masks(&self, masks: &[u64]) -> Result<Tree, ParseFailure> {
        thread_local! {
            static SCRATCH: RefCell<Scratch> = RefCell::new(Scratch::default());
        }
        SCRATCH.with(|cell| {
            let mut sc = cell.take();
            let result = self.parse_with(masks, &mut sc);
            *cell.borrow_mut() = sc;
            result
        })
    }

    fn parse_with(&self, masks: &[u64], sc: &mut Scratch) -> Result<Tree, ParseFailure> {
        let n = masks.len();
        let t = self.terminals.len();
        if sc.chart.len() < n + 1 {
            sc.chart.resize_with(n + 1, Vec::new);
            sc.waiting.resize_with(n + 1, Vec::new);
            sc.done.resize_with(n + 1, Vec::new);
        }
        let chart = &mut sc.chart[..=n];
        chart.iter_mut().for_each(Vec::clear);
        // Items waiting for a nonterminal, per finished set, sorted by that nonterminal.
        let waiting = &mut sc.waiting[..=n];
        // seen: bit (k, dotted rule, origin)
        let stride = self.dotted_count * (n + 1);
        sc.seen.clear();
        sc.seen.resize((stride * (n + 1)).div_ceil(64), 0);
        let seen = &mut sc.seen;
        let nt = self.nonterminals.len();
        sc.predicted.clear();
        sc.predicted.resize(nt * (n + 1), false);
        let predicted = &mut sc.predicted;
        let add = |chart: &mut [Vec<Item>], seen: &mut Vec<u64>, k: usize, it: Item| {
            let d = self.dotted_base[it.rule as usize] as usize + it.dot as usize;
            let bit = k * stride + d * (n + 1) + it.origin as usize;
            let (w, b) = (bit / 64, bit % 64);
            if seen[w] & (1 << b) == 0 {
                seen[w] |= 1 << b;
                chart[k].push(it);
            }
        };
        // Prediction with one token of lookahead: a rule is only worth adding when its
        // FIRST set contains the next token (the grammar has no empty rules).
        let predict = |chart: &mut [Vec<Item>],
                       seen: &mut Vec<u64>,
                       predicted: &mut Vec<bool>,
                       ni: usize,
                       k: usize| {
            if predicted[ni * (n + 1) + k] || k >= n {
                return;
            }
            predicted[ni * (n + 1) + k] = true;
            for &r in &self.rules_of[ni] {
                if self.first_of_rule[r as usize] & masks[k] != 0 {
                    add(
                        chart,
                        seen,
                        k,
                        Item {
                            rule: r,
                            dot: 0,
                            origin: k as u16,
                        },
                    );
                }
            }
        };
        predict(chart, seen, predicted, self.start as usize - t, 0);
        let mut last_nonempty = 0;
        for k in 0..=n {
            if chart[k].is_empty() {
                break;
            }
            last_nonempty = k;
            let mut i = 0;
            while i < chart[k].len() {
                let it = chart[k][i];
                i += 1;
                let rule = &self.rules[it.rule as usize];
                if (it.dot as usize) < rule.rhs.len() {
                    let next = rule.rhs[it.dot as usize];
                    if self.is_terminal(next) {
                        if k < n && masks[k] & (1u64 << next) != 0 {
                            add(
                                chart,
                                seen,
                                k + 1,
                                Item {
                                    dot: it.dot + 1,
                                    ..it
                                },
                            );
                        }
                    } else {
                        predict(chart, seen, predicted, next as usize - t, k);
                    }
                } else {
                    // Completion: advance the items of the (finished) origin set waiting for lhs.
                    let w = &waiting[it.origin as usize];
                    let lhs = rule.lhs;
                    let from = w.partition_point(|(s, _)| *s < lhs);
                    for &(s, wi) in &w[from..] {
                        if s != lhs {
                            break;
                        }
                        add(
                            chart,
                            seen,
                            k,
                            Item {
                                dot: wi.dot + 1,
                                ..wi
                            },
                        );
                    }
                }
            }
            let wk = &mut waiting[k];
            wk.clear();
            wk.extend(chart[k].iter().filter_map(|it| {
                let next = *self.rules[it.rule as usize].rhs.get(it.dot as usize)?;
                (!self.is_terminal(next)).then_some((next, *it))
            }));
            wk.sort_by_key(|(s, _)| *s);
        }
        // Spans of completed nonterminals: done[i] = (sym, end), deduplicated.
        let done = &mut sc.done[..=n];
        done.iter_mut().for_each(Vec::clear);
        let syms = t + nt;
        sc.have.clear();
        sc.have.resize(((n + 1) * syms * (n + 1)).div_ceil(64), 0);
        let have = &mut sc.have;
        for (k, set) in chart.iter().enumerate() {
            for it in set {
                let rule = &self.rules[it.rule as usize];
                if it.dot as usize == rule.rhs.len() {
                    let o = it.origin as usize;
                    let key = (o * syms + rule.lhs as usize) * (n + 1) + k;
                    if have[key / 64] & (1 << (key % 64)) == 0 {
                        have[key / 64] |= 1 << (key % 64);
                        done[o].push((rule.lhs, k));
                    }
                }
            }
        }
        let spans = Spans {
            done,
            have,
            syms,
            n,
            masks,
        };
        if spans.has(self.start, 0, n) {
            if let Some(tree) = self.build(&spans, self.start, 0, n) {
                return Ok(tree);
            }
        }
        let at = if chart[n].is_empty() {
            last_nonempty
        } else {
            n
        };
        let mut expected: Vec<String> = chart[at]
            .iter()
            .filter_map(|it| {
                let rule = &self.rules[it.rule as usize];
                rule.rhs.get(it.dot as usize).copied()
            })
            .flat_map(|s| {
                let mask = if self.is_terminal(s) {
                    1u64 << s
                } else {
                    self.first_of_nt[s as usize - self.terminals.len()]
                };
                (0..self.terminals.len()).filter(move |&b| mask & (1u64 << b) != 0)
            })
            .map(|b| self.terminals[b].clone())
            .collect();
        expected.sort();
        expected.dedup();
        Err(ParseFailure { at, expected })
    }

    /// The derivation of `sym` over `i..j`, first alternative first.
    fn build(&self, sp: &Spans<'_>, sym: Sym, i: usize, j: usize) -> Option<Tree> {
        let nt = sym as usize - self.terminals.len();
        let rhs = self.rules_of[nt]
            .iter()
            .map(|&r| self.rules[r as usize].rhs.as_slice())
            .find(|rhs| self.derives(sp, rhs, i, j))?;
        let mut children = Vec::with_capacity(rhs.len());
        let mut pos = i;
        for (k, &s) in rhs.iter().enumerate() {
            if self.is_terminal(s) {
                children.push(Tree::Leaf(pos));
                pos += 1;
                continue;
            }
            let rest = &rhs[k + 1..];
            let end = if rest.is_empty() {
                j
            } else {
                sp.done[pos]
                    .iter()
                    .find(|&&(s2, e)| s2 == s && e < j && self.derives(sp, rest, e, j))?
                    .1
            };
            children.push(self.build(sp, s, pos, end)?);
            pos = end;
        }
        Some(Tree::Node(sym, children))
    }

    /// Whether the symbols `rhs` derive exactly the tokens `i..j` (using the chart's spans).
    fn derives(&self, sp: &Spans<'_>, rhs: &[Sym], i: usize, j: usize) -> bool {
        let Some((&first, rest)) = rhs.split_first() else {
            return i == j;
        };
        if rhs.len() > j.saturating_sub(i) {
            return false;
        }
        if self.is_terminal(first) {
            return sp.masks[i] & (1u64 << first) != 0 && self.derives(sp, rest, i + 1, j);
        }
        if rest.is_empty() {
            return sp.has(first, i, j);
        }
        sp.done[i]
            .iter()
            .any(|&(s, e)| s == first && e < j && self.derives(sp, rest, e, j))
    }
}

/// Buffers reused from parse to parse (per thread), so parsing allocates little.
#[derive(Debug, Default)]
struct Scratch {
    chart: Vec<Vec<Item>>,
    waiting: Vec<Vec<(Sym, Item)>>,
    seen: Vec<u64>,
    predicted: Vec<bool>,
    done: Vec<Vec<(Sym, usize)>>,
    have: Vec<u64>,
}

/// Completed spans of a parse: `done[i]` lists `(symbol, end)`; `have` answers "does
/// `symbol` span `i..e`" in O(1).
struct Spans<'a> {
    done: &'a [Vec<(Sym, usize)>],
    have: &'a [u64],
    syms: usize,
    n: usize,
    masks: &'a [u64],
}

impl Spans<'_> {
    fn has(&self, sym: Sym, i: usize, e: usize) -> bool {
        let key = (i * self.syms + sym as usize) * (self.n + 1) + e;
        self.have[key / 64] & (1 << (key % 64)) != 0
    }
}

impl Tree {
    /// The children of a node (none for a leaf).
    pub fn children(&self) -> &[Tree] {
        match self {
            Tree::Leaf(_) => &[],
            Tree::Node(_, c) => c,
        }
    }

    /// Renders the tree with symbol names, e.g. `(S (SPEC ...))`, leaves as token texts.
    pub fn render(&self, grammar: &Grammar, words: &[String]) -> String {
        let mut out = String::with_capacity(256);
        self.render_into(grammar, words, &mut out);
        out
    }

    fn render_into(&self, grammar: &Grammar, words: &[String], out: &mut String) {
        match self {
            Tree::Leaf(i) => out.push_str(words.get(*i).map_or("", String::as_str)),
            Tree::Node(s, c) => {
                out.push('(');
                out.push_str(grammar.name(*s));
                for t in c {
                    out.push(' ');
                    t.render_into(grammar, words, out);
                }
                out.push(')');
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_left_recursive_and_ambiguous_grammars() {
        let g = Grammar::parse("S -> S P S | a\nP -> p").unwrap();
        let a = 1u64 << g.symbol("a").unwrap();
        let p = 1u64 << g.symbol("p").unwrap();
        let tree = g.parse_masks(&[a, p, a, p, a]).unwrap();
        assert!(matches!(tree, Tree::Node(_, ref c) if c.len() == 3));
        let fail = g.parse_masks(&[a, p, p]).unwrap_err();
        assert_eq!(fail.at, 2);
        assert_eq!(fail.expected, vec!["a".to_string()]);
        let end = g.parse_masks(&[a, p]).unwrap_err();
        assert_eq!(end.at, 2);
    }

    #[test]
    fn rejects_bad_grammar_lines_with_their_line() {
        let e = Grammar::parse("S -> a\nnonsense\n").unwrap_err();
        assert!(matches!(e, LanguageError::Grammar { line: 2, .. }), "{e}");
    }
}
