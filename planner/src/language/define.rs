//! Sentences that define things rather than tasks: a storage (`showing …`), a template
//! (`this task is called …`), a location name (`this location is called …`); and seeding a
//! session with a fleet template; and the uses of templates.

use std::collections::BTreeMap;

use duet_protocol::{
    Action, Constraint, FrameDef, LocationDef, Ovc, Pose, StorageDef, TemplateDef,
};

use super::apply::{Builder, Ends, State, round6};
use super::error::LanguageError;
use super::semantics::TaskSpec;

impl Builder<'_, '_> {
    /// A use of a taught template: its OVCs copied, its parameters replaced by the
    /// locations given (or kept when none are), its internal constraints copied.
    pub(super) fn template_use(&mut self, name: &str, t: &TaskSpec) -> Result<Ends, LanguageError> {
        let terr = |m: String| LanguageError::Template {
            utterance: self.ctx.utterance.to_string(),
            name: name.to_string(),
            message: m,
        };
        let Some(tpl) = self.st.problem.templates.get(name).cloned() else {
            return Err(terr("not taught".into()));
        };
        if t.duration.is_some() {
            return Err(terr(
                "a template use takes no duration (its tasks have their own)".into(),
            ));
        }
        if !t.locs.is_empty() && t.locs.len() != tpl.parameters.len() {
            return Err(terr(format!(
                "takes {} location(s), {} given",
                tpl.parameters.len(),
                t.locs.len()
            )));
        }
        let mut subst: BTreeMap<String, String> = BTreeMap::new();
        for (p, l) in tpl.parameters.iter().zip(&t.locs) {
            let loc = self.resolve(l)?;
            subst.insert(p.clone(), loc);
        }
        let mut renamed: BTreeMap<String, String> = BTreeMap::new();
        let mut names = Vec::new();
        for o in &tpl.ovcs {
            let actions = o
                .actions
                .iter()
                .map(|a| Action {
                    locations: a
                        .locations
                        .iter()
                        .map(|l| subst.get(l).cloned().unwrap_or_else(|| l.clone()))
                        .collect(),
                    ..a.clone()
                })
                .collect();
            let n = self.add_ovc(actions);
            if let Some(arms) = &o.arms {
                if let Some(last) = self.st.problem.ovcs.last_mut() {
                    last.arms = Some(arms.clone());
                }
            }
            renamed.insert(o.name.clone(), n.clone());
            names.push(n);
        }
        for c in &tpl.constraints {
            let (Some(f), Some(th)) = (renamed.get(&c.first), renamed.get(&c.then)) else {
                return Err(terr(format!(
                    "constraint {} -> {} names an OVC not in the template",
                    c.first, c.then
                )));
            };
            let c = Constraint {
                first: f.clone(),
                then: th.clone(),
                ..c.clone()
            };
            self.st.problem.constraints.push(c.clone());
            self.effect.constraints.push(c);
        }
        self.effect
            .notes
            .push(format!("template {name:?}: {}", names.join(", ")));
        Ok(Ends {
            entry: names.clone(),
            exit: names,
        })
    }
    pub(super) fn teach(&mut self, name: &str) -> Result<(), LanguageError> {
        let Some(last) = self.st.last.clone() else {
            return Err(
                self.err("`this task is called …` but no task was demonstrated before".into())
            );
        };
        let p = &self.st.problem;
        let mut rename: BTreeMap<String, String> = BTreeMap::new();
        let mut ovcs = Vec::new();
        for (i, o) in last.ovcs.iter().enumerate() {
            let Some(ovc) = p.ovc(o) else { continue };
            let t = format!("t{}", i + 1);
            rename.insert(o.clone(), t.clone());
            ovcs.push(Ovc {
                name: t,
                ..ovc.clone()
            });
        }
        let mut constraints = Vec::new();
        for c in &p.constraints {
            for f in p.members(&c.first) {
                for th in p.members(&c.then) {
                    if let (Some(f), Some(th)) = (rename.get(f), rename.get(th)) {
                        let nc = Constraint {
                            first: f.clone(),
                            then: th.clone(),
                            ..c.clone()
                        };
                        if !constraints.contains(&nc) {
                            constraints.push(nc);
                        }
                    }
                }
            }
        }
        let used: Vec<&String> = ovcs
            .iter()
            .flat_map(|o| o.actions.iter().flat_map(|a| a.locations.iter()))
            .collect();
        let parameters: Vec<String> = last
            .heres
            .iter()
            .filter(|h| used.contains(h))
            .cloned()
            .collect();
        let again = self.st.problem.templates.contains_key(name);
        self.st.problem.templates.insert(
            name.to_string(),
            TemplateDef {
                ovcs,
                constraints,
                parameters,
            },
        );
        if !self.st.taught.iter().any(|n| n == name) {
            self.st.taught.push(name.to_string());
        }
        self.st.rebuild_names();
        self.effect.taught = Some(name.to_string());
        let verb = if again { "taught again" } else { "saved" };
        self.effect.notes.push(format!(
            "template {name:?} {verb} ({} task(s))",
            last.ovcs.len()
        ));
        Ok(())
    }

    pub(super) fn name_location(&mut self, name: &str) -> Result<(), LanguageError> {
        let Some(old) = self.st.lifo.last().cloned() else {
            return Err(
                self.err("`this location is called …` but no location was given before".into())
            );
        };
        if self.st.problem.locations.contains_key(name) {
            return Err(self.err(format!("a location is already called {name:?}")));
        }
        rename_location(self.st, &old, name);
        self.st.rebuild_names();
        self.effect
            .notes
            .push(format!("location {old} is now called {name:?}"));
        Ok(())
    }

    pub(super) fn show(
        &mut self,
        name: &str,
        items: &[(bool, usize)],
    ) -> Result<(), LanguageError> {
        if self.st.problem.storages.contains_key(name) {
            return Err(self.err(format!("storage {name:?} is already defined")));
        }
        let corners: Vec<Pose> = items
            .iter()
            .filter(|i| i.0)
            .map(|i| self.demo(i.1).map(|d| d.pose))
            .collect::<Result<_, _>>()?;
        let slots: Vec<Pose> = items
            .iter()
            .filter(|i| !i.0)
            .map(|i| self.demo(i.1).map(|d| d.pose))
            .collect::<Result<_, _>>()?;
        if corners.len() < 2 || slots.is_empty() {
            return Err(self.err(format!(
                "a storage needs at least two corners and one location ({} corner(s), {} location(s) shown)",
                corners.len(),
                slots.len()
            )));
        }
        let n = corners.len() as f64;
        let mut origin = [0.0; 3];
        for c in &corners {
            for (o, v) in origin.iter_mut().zip(c.p) {
                *o += v / n;
            }
        }
        let edge = [
            corners[1].p[0] - corners[0].p[0],
            corners[1].p[1] - corners[0].p[1],
        ];
        let yaw = if edge[0].hypot(edge[1]) > 1e-9 {
            edge[1].atan2(edge[0])
        } else {
            0.0
        };
        let reference_from_storage = Pose::from_xyz_yaw(origin.map(round6), yaw);
        self.st.problem.frames.insert(
            name.to_string(),
            FrameDef {
                parent: self.ctx.reference_frame.to_string(),
                pose: reference_from_storage,
            },
        );
        let mut corner_names = Vec::new();
        let mut slot_names = Vec::new();
        for &(corner, tok) in items {
            let d = self.demo(tok)?;
            let loc = self.add_location(d.pose, name)?;
            if corner {
                corner_names.push(loc)
            } else {
                slot_names.push(loc)
            }
        }
        self.effect.notes.push(format!(
            "storage {name:?}: {} corners, {} locations",
            corner_names.len(),
            slot_names.len()
        ));
        self.st.problem.storages.insert(
            name.to_string(),
            StorageDef {
                frame: name.to_string(),
                corners: corner_names,
                locations: slot_names,
            },
        );
        self.st.rebuild_names();
        Ok(())
    }
}

/// Renames a location everywhere it is referred to.
fn rename_location(st: &mut State, old: &str, new: &str) {
    let p = &mut st.problem;
    if let Some(def) = p.locations.remove(old) {
        p.locations.insert(new.to_string(), def);
    }
    let fix = |v: &mut Vec<String>| {
        v.iter_mut()
            .filter(|l| *l == old)
            .for_each(|l| *l = new.to_string())
    };
    for o in &mut p.ovcs {
        o.actions.iter_mut().for_each(|a| fix(&mut a.locations));
    }
    for s in p.storages.values_mut() {
        fix(&mut s.corners);
        fix(&mut s.locations);
    }
    for t in p.templates.values_mut() {
        fix(&mut t.parameters);
        for o in &mut t.ovcs {
            o.actions.iter_mut().for_each(|a| fix(&mut a.locations));
        }
    }
    fix(&mut st.lifo);
    if let Some(l) = &mut st.last {
        fix(&mut l.heres);
    }
}

/// Adds a fleet template and its locations to the state.
pub fn seed_template(
    st: &mut State,
    name: &str,
    template: &TemplateDef,
    locations: &BTreeMap<String, LocationDef>,
    _reference: &str,
) -> Result<(), LanguageError> {
    let mut map: BTreeMap<String, String> = BTreeMap::new();
    for (l, def) in locations {
        def.pose.validate().map_err(|m| LanguageError::Template {
            utterance: String::new(),
            name: name.to_string(),
            message: format!("location {l}: {m}"),
        })?;
        let target = match st.problem.locations.get(l) {
            None => l.clone(),
            Some(d) if d == def => l.clone(),
            Some(_) => st.fresh_loc(),
        };
        st.problem.locations.insert(target.clone(), def.clone());
        map.insert(l.clone(), target);
    }
    let sub = |l: &String| map.get(l).cloned().unwrap_or_else(|| l.clone());
    let mut t = template.clone();
    for o in &mut t.ovcs {
        for a in &mut o.actions {
            for l in &mut a.locations {
                if !map.contains_key(l) && !st.problem.locations.contains_key(l) {
                    return Err(LanguageError::Template {
                        utterance: String::new(),
                        name: name.to_string(),
                        message: format!("location {l} of OVC {} is not given", o.name),
                    });
                }
                *l = sub(l);
            }
        }
    }
    t.parameters = t.parameters.iter().map(sub).collect();
    st.problem.templates.insert(name.to_string(), t);
    st.rebuild_names();
    Ok(())
}
