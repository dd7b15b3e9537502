//! The editable `.ovc` text form of a problem; it round-trips with the JSON of CONTRACTS §2.
//!
//! One statement per line, `#` starts a comment, names are bare (`loc_1`) or quoted
//! (`"small bolt storage"`), numbers are written so they read back exactly:
//!
//! ```text
//! version 1
//! frame workpiece parent bench pose 0.55 0.02 0.03 0 0 0.087 0.996
//! location loc_1 frame workpiece pose 0.1 0 0 0 0 0 1
//! storage "small bolt storage" frame "small bolt storage" corners loc_1 loc_2 locations loc_5 loc_6
//! group g1 o1 o2
//! ovc o1 arms any
//!   action glue point locations loc_11 duration 1.7 2.3
//! constraint starts_after_end g1 o3 max_gap 20
//! template "glue a small bolt" parameters loc_11
//!   ovc t1 arms any
//!     action glue point locations loc_11
//!   constraint starts_after_end t1 t2
//! end
//! ```
//!
//! An advanced user adds constraints here that speech cannot express (the paper, IV-E).

use std::collections::HashMap;
use std::fmt::Write as _;

use duet_protocol::{
    Action, Constraint, FrameDef, LocationDef, Ovc, Pose, Problem, StorageDef, TemplateDef,
};

use super::check::{self, Item};
use super::error::LanguageError;

fn name(s: &str) -> String {
    let bare = !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "_-./:".contains(c));
    if bare {
        s.to_string()
    } else {
        format!("{s:?}")
    }
}

fn pose(p: &Pose) -> String {
    let v: Vec<String> = p.p.iter().chain(p.q.iter()).map(|&x| num(x)).collect();
    v.join(" ")
}

fn num(x: f64) -> String {
    let s = format!("{x:?}");
    s.strip_suffix(".0").map(str::to_string).unwrap_or(s)
}

/// Writes the `.ovc` text of a problem.
pub fn to_text(p: &Problem) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "# Duet OVC problem; edit freely, then `duet check FILE`."
    );
    let _ = writeln!(o, "version {}", p.version);
    for (n, f) in &p.frames {
        let _ = writeln!(
            o,
            "frame {} parent {} pose {}",
            name(n),
            name(&f.parent),
            pose(&f.pose)
        );
    }
    for (n, l) in &p.locations {
        let _ = writeln!(
            o,
            "location {} frame {} pose {}",
            name(n),
            name(&l.frame),
            pose(&l.pose)
        );
    }
    for (n, s) in &p.storages {
        let list = |v: &[String]| v.iter().map(|x| name(x)).collect::<Vec<_>>().join(" ");
        let _ = writeln!(
            o,
            "storage {} frame {} corners {} locations {}",
            name(n),
            name(&s.frame),
            list(&s.corners),
            list(&s.locations)
        );
    }
    for (n, t) in &p.templates {
        let params: Vec<String> = t.parameters.iter().map(|x| name(x)).collect();
        let _ = writeln!(
            o,
            "template {} parameters {}",
            name(n),
            params.join(" ").trim()
        );
        write_ovcs(&mut o, &t.ovcs, &t.constraints, "  ");
        let _ = writeln!(o, "end");
    }
    for (n, m) in &p.groups {
        let m: Vec<String> = m.iter().map(|x| name(x)).collect();
        let _ = writeln!(o, "group {} {}", name(n), m.join(" "));
    }
    write_ovcs(&mut o, &p.ovcs, &p.constraints, "");
    o
}

fn write_ovcs(o: &mut String, ovcs: &[Ovc], cs: &[Constraint], indent: &str) {
    for ovc in ovcs {
        let arms = match &ovc.arms {
            None => "any".to_string(),
            Some(a) => a.iter().map(|x| name(x)).collect::<Vec<_>>().join(" "),
        };
        let _ = writeln!(o, "{indent}ovc {} arms {arms}", name(&ovc.name));
        for a in &ovc.actions {
            let locs: Vec<String> = a.locations.iter().map(|x| name(x)).collect();
            let dur = a
                .duration
                .map(|[lo, hi]| format!(" duration {} {}", num(lo), num(hi)))
                .unwrap_or_default();
            let _ = writeln!(
                o,
                "{indent}  action {} {} locations {}{dur}",
                name(&a.kind),
                name(&a.object),
                locs.join(" ")
            );
        }
    }
    for c in cs {
        let gap = c
            .max_gap
            .map(|g| format!(" max_gap {}", num(g)))
            .unwrap_or_default();
        let _ = writeln!(
            o,
            "{indent}constraint {} {} {}{gap}",
            name(&c.kind),
            name(&c.first),
            name(&c.then)
        );
    }
}

/// A word of a line and its 1-based column.
#[derive(Debug, Clone)]
struct Tok {
    text: String,
    col: usize,
}

fn split_line(line: &str, line_no: usize, file: &str) -> Result<Vec<Tok>, LanguageError> {
    let mut out = Vec::new();
    let chars: Vec<char> = line.chars().collect();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        if c == '#' {
            break;
        }
        if c.is_whitespace() {
            i += 1;
            continue;
        }
        let col = i + 1;
        if c == '"' {
            let mut s = String::new();
            i += 1;
            loop {
                match chars.get(i) {
                    None => return Err(perr(file, line_no, col, "unterminated quoted name")),
                    Some('"') => break,
                    Some('\\') if chars.get(i + 1).is_some() => {
                        s.push(chars[i + 1]);
                        i += 2;
                    }
                    Some(&ch) => {
                        s.push(ch);
                        i += 1;
                    }
                }
            }
            i += 1;
            out.push(Tok { text: s, col });
        } else {
            let start = i;
            while i < chars.len() && !chars[i].is_whitespace() && chars[i] != '#' {
                i += 1;
            }
            out.push(Tok {
                text: chars[start..i].iter().collect(),
                col,
            });
        }
    }
    Ok(out)
}

fn perr(file: &str, line: usize, column: usize, message: &str) -> LanguageError {
    LanguageError::Problem {
        file: file.to_string(),
        line,
        column,
        message: message.to_string(),
    }
}

struct Line<'a> {
    toks: Vec<Tok>,
    i: usize,
    line: usize,
    file: &'a str,
    end_col: usize,
}

impl Line<'_> {
    fn err(&self, col: usize, m: String) -> LanguageError {
        perr(self.file, self.line, col, &m)
    }
    fn col(&self) -> usize {
        self.toks.get(self.i).map_or(self.end_col, |t| t.col)
    }
    fn next(&mut self, what: &str) -> Result<String, LanguageError> {
        let t = self
            .toks
            .get(self.i)
            .cloned()
            .ok_or_else(|| self.err(self.end_col, format!("expected {what}")))?;
        self.i += 1;
        Ok(t.text)
    }
    fn keyword(&mut self, kw: &str) -> Result<(), LanguageError> {
        let col = self.col();
        let t = self.next(&format!("`{kw}`"))?;
        if t != kw {
            return Err(self.err(col, format!("expected `{kw}`, found `{t}`")));
        }
        Ok(())
    }
    fn number(&mut self, what: &str) -> Result<f64, LanguageError> {
        let col = self.col();
        let t = self.next(what)?;
        t.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| self.err(col, format!("expected {what}, found `{t}`")))
    }
    fn pose(&mut self) -> Result<Pose, LanguageError> {
        self.keyword("pose")?;
        let col = self.col();
        let mut v = [0.0; 7];
        for (k, x) in v.iter_mut().enumerate() {
            *x = self.number(&format!("pose number {} of 7 (x y z qx qy qz qw)", k + 1))?;
        }
        let p = Pose {
            p: [v[0], v[1], v[2]],
            q: [v[3], v[4], v[5], v[6]],
        };
        p.validate().map_err(|m| self.err(col, m))?;
        Ok(p)
    }
    /// Names up to the next keyword in `stops` (or the end of the line).
    fn names_until(&mut self, stops: &[&str]) -> Vec<String> {
        let mut out = Vec::new();
        while let Some(t) = self.toks.get(self.i) {
            if stops.contains(&t.text.as_str()) {
                break;
            }
            out.push(t.text.clone());
            self.i += 1;
        }
        out
    }
    fn done(&self) -> Result<(), LanguageError> {
        match self.toks.get(self.i) {
            Some(t) => Err(self.err(t.col, format!("unexpected `{}`", t.text))),
            None => Ok(()),
        }
    }
}

/// Where each item was defined: line, column.
pub type Positions = HashMap<Item, (usize, usize)>;

/// Parses `.ovc` text (`file` names it in errors) into a problem and the position of every
/// item; syntax errors carry line:column.
pub fn parse(text: &str, file: &str) -> Result<(Problem, Positions), LanguageError> {
    let mut p = Problem {
        version: 0,
        ..Problem::default()
    };
    let mut pos = Positions::new();
    let mut template: Option<(String, TemplateDef, usize)> = None;
    let mut saw_version = false;
    for (i, raw) in text.lines().enumerate() {
        let line_no = i + 1;
        let toks = split_line(raw, line_no, file)?;
        if toks.is_empty() {
            continue;
        }
        let mut l = Line {
            toks,
            i: 0,
            line: line_no,
            file,
            end_col: raw.chars().count() + 1,
        };
        let col = l.col();
        let kw = l.next("a statement")?;
        let here = (line_no, col);
        match kw.as_str() {
            "version" => {
                let c = l.col();
                let v = l.number("a version")?;
                if v.fract() != 0.0 || v < 0.0 {
                    return Err(l.err(c, "version must be a whole number".into()));
                }
                p.version = v as u32;
                saw_version = true;
            }
            "frame" => {
                let n = l.next("a frame name")?;
                l.keyword("parent")?;
                let parent = l.next("a parent frame")?;
                let pose = l.pose()?;
                pos.insert(Item::Frame(n.clone()), here);
                p.frames.insert(n, FrameDef { parent, pose });
            }
            "location" => {
                let n = l.next("a location name")?;
                l.keyword("frame")?;
                let frame = l.next("a frame")?;
                let pose = l.pose()?;
                if p.locations.contains_key(&n) {
                    return Err(l.err(col, format!("location {n:?} is defined twice")));
                }
                pos.insert(Item::Location(n.clone()), here);
                p.locations.insert(n, LocationDef { frame, pose });
            }
            "storage" => {
                let n = l.next("a storage name")?;
                l.keyword("frame")?;
                let frame = l.next("a frame")?;
                l.keyword("corners")?;
                let corners = l.names_until(&["locations"]);
                l.keyword("locations")?;
                let locations = l.names_until(&[]);
                pos.insert(Item::Storage(n.clone()), here);
                p.storages.insert(
                    n,
                    StorageDef {
                        frame,
                        corners,
                        locations,
                    },
                );
            }
            "group" => {
                let n = l.next("a group name")?;
                let members = l.names_until(&[]);
                pos.insert(Item::Group(n.clone()), here);
                p.groups.insert(n, members);
            }
            "template" => {
                if template.is_some() {
                    return Err(l.err(col, "template inside a template (missing `end`?)".into()));
                }
                let n = l.next("a template name")?;
                l.keyword("parameters")?;
                let parameters = l.names_until(&[]);
                pos.insert(Item::Template(n.clone()), here);
                template = Some((
                    n,
                    TemplateDef {
                        parameters,
                        ..TemplateDef::default()
                    },
                    line_no,
                ));
            }
            "end" => {
                let Some((n, t, _)) = template.take() else {
                    return Err(l.err(col, "`end` without `template`".into()));
                };
                p.templates.insert(n, t);
            }
            "ovc" => {
                let n = l.next("an OVC name")?;
                l.keyword("arms")?;
                let c = l.col();
                let arms = l.names_until(&[]);
                let arms = match arms.as_slice() {
                    [a] if a == "any" => None,
                    [] => return Err(l.err(c, "expected `any` or arm names".into())),
                    _ => Some(arms),
                };
                let tname = template.as_ref().map(|t| t.0.clone());
                pos.insert(Item::Ovc(tname, n.clone()), here);
                let ovcs = match &mut template {
                    Some((_, t, _)) => &mut t.ovcs,
                    None => &mut p.ovcs,
                };
                ovcs.push(Ovc {
                    name: n,
                    arms,
                    actions: Vec::new(),
                });
            }
            "action" => {
                let kind = l.next("an action type")?;
                let object = l.next("an object")?;
                l.keyword("locations")?;
                let locations = l.names_until(&["duration"]);
                let duration = if l.toks.get(l.i).is_some() {
                    l.keyword("duration")?;
                    Some([
                        l.number("a minimum duration")?,
                        l.number("a maximum duration")?,
                    ])
                } else {
                    None
                };
                let ovcs = match &mut template {
                    Some((_, t, _)) => &mut t.ovcs,
                    None => &mut p.ovcs,
                };
                let Some(last) = ovcs.last_mut() else {
                    return Err(l.err(col, "`action` before any `ovc`".into()));
                };
                last.actions.push(Action {
                    kind,
                    object,
                    locations,
                    duration,
                });
            }
            "constraint" => {
                let kind = l.next("a constraint type")?;
                let first = l.next("the first OVC or group")?;
                let then = l.next("the OVC or group after it")?;
                let max_gap = if l.toks.get(l.i).is_some() {
                    l.keyword("max_gap")?;
                    Some(l.number("a max gap in seconds")?)
                } else {
                    None
                };
                let c = Constraint {
                    kind,
                    first,
                    then,
                    max_gap,
                };
                let tname = template.as_ref().map(|t| t.0.clone());
                let cs = match &mut template {
                    Some((_, t, _)) => &mut t.constraints,
                    None => &mut p.constraints,
                };
                pos.insert(Item::Constraint(tname, cs.len()), here);
                cs.push(c);
            }
            other => {
                return Err(l.err(
                    col,
                    format!("unknown statement `{other}` (version, frame, location, storage, group, template, end, ovc, action, constraint)"),
                ));
            }
        }
        l.done()?;
    }
    if let Some((n, _, line)) = template {
        return Err(perr(file, line, 1, &format!("template {n:?} has no `end`")));
    }
    if !saw_version {
        return Err(perr(file, 1, 1, "missing `version` line"));
    }
    Ok((p, pos))
}

/// Finds an item's line and column in the file it came from.
type Locate = Box<dyn Fn(&Item) -> (usize, usize)>;

/// Reads a problem from `.ovc` text or JSON (detected by a leading `{`) and checks it;
/// the first finding is an error with line:column.
pub fn read_checked(text: &str, file: &str) -> Result<Problem, LanguageError> {
    let (p, place): (Problem, Locate) = if text.trim_start().starts_with('{') {
        let p: Problem = serde_json::from_str(text)
            .map_err(|e| perr(file, e.line(), e.column(), &e.to_string()))?;
        let text = text.to_string();
        (p, Box::new(move |item: &Item| json_position(&text, item)))
    } else {
        let (p, pos) = parse(text, file)?;
        (
            p,
            Box::new(move |item: &Item| pos.get(item).copied().unwrap_or((0, 0))),
        )
    };
    if let Some(f) = check::check(&p).into_iter().next() {
        let (line, column) = place(&f.item);
        return Err(perr(
            file,
            line,
            column,
            &format!("{}: {}", f.item.describe(), f.message),
        ));
    }
    Ok(p)
}

/// Where an item's name first appears as a JSON string (an approximation good enough to
/// point an editor at it).
fn json_position(text: &str, item: &Item) -> (usize, usize) {
    let needle = match item {
        Item::Problem => "\"version\"".to_string(),
        Item::Frame(n)
        | Item::Location(n)
        | Item::Storage(n)
        | Item::Group(n)
        | Item::Template(n) => format!("{n:?}"),
        Item::Ovc(_, n) => format!("{n:?}"),
        Item::Constraint(..) => "\"constraints\"".to_string(),
    };
    text.find(&needle).map_or((0, 0), |at| {
        let before = &text[..at];
        let line = before.matches('\n').count() + 1;
        let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        (line, col)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_carry_line_and_column() {
        let e = parse(
            "version 1\nlocation a frame w pose 1 2 x 0 0 0 1\n",
            "f.ovc",
        )
        .unwrap_err();
        assert_eq!(
            e,
            perr(
                "f.ovc",
                2,
                29,
                "expected pose number 3 of 7 (x y z qx qy qz qw), found `x`"
            )
        );
        let e = read_checked(
            "version 1\novc o1 arms any\n  action glue point locations nowhere\n",
            "f.ovc",
        )
        .unwrap_err();
        assert!(
            matches!(
                e,
                LanguageError::Problem {
                    line: 2,
                    column: 1,
                    ..
                }
            ),
            "{e}"
        );
        assert!(
            e.to_string().contains("unknown location \"nowhere\""),
            "{e}"
        );
        let e = read_checked("{\"version\": 1,\n \"frames\": 3}", "f.json").unwrap_err();
        assert!(matches!(e, LanguageError::Problem { line: 2, .. }), "{e}");
    }
}
