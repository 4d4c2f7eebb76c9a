//! The search: a trial scores a config on every scene, and narrowing, widening and
//! stepping back move through the knobs while the bound holds.

use super::*;

/// How one config does on the scenes: worst max LSB, worst PSNR.
#[derive(Debug, Clone, Copy)]
pub(super) struct Score {
    pub(super) max_lsb: u64,
    pub(super) psnr: f64,
}

pub(super) fn score(cfg: &Resolved, unit: Unit, scenes: &[scene::render::Staged]) -> Result<Score> {
    score_with(cfg, unit, scenes, &scene::render::BitTrue::new(cfg, unit))
}

/// [`score`] with the unit's bit-true pass given, built once for every scene.
fn score_with(
    cfg: &Resolved,
    unit: Unit,
    scenes: &[scene::render::Staged],
    bit_true: &scene::render::BitTrue,
) -> Result<Score> {
    let mut s = Score {
        max_lsb: 0,
        psnr: f64::INFINITY,
    };
    for sc in scenes {
        let prep = sc
            .prepare(cfg)
            .with_context(|| format!("preparing {}", sc.scene().path))?;
        let m = sc.metrics(&prep, unit, bit_true);
        s.max_lsb = s.max_lsb.max(m.max_abs_lsb);
        s.psnr = s.psnr.min(m.psnr_db);
    }
    Ok(s)
}

/// A config the search considers, parsed and traced once: its GE and every scene a trial
/// shades it on read the same netlist.
pub(super) struct Candidate {
    pub(super) cfg: Resolved,
    net: ir::Netlist,
    ge: std::cell::OnceCell<f64>,
}

/// Candidates kept for reuse: narrowing prices every knob's step, then tries them in turn.
const CANDIDATES_KEPT: usize = 64;

/// The first scene a trial's config misses the bound on, with its figures.
pub(super) struct Miss {
    pub(super) scene: String,
    pub(super) score: Score,
}

/// The trials of a fit, counted. A trial renders the scenes one at a time and stops at the
/// first that misses the bound, which the next trial then renders first: near the end of a
/// search most trials miss, mostly on the same scene (the one the tightest knob serves), so
/// a refused step costs about one scene's render rather than all of them. The order
/// depends only on the trials before, so a fit stays deterministic.
pub(super) struct Trials<'a> {
    pub(super) o: &'a FitOpts<'a>,
    pub(super) scenes: &'a [scene::render::Staged<'a>],
    pub(super) unit: Unit,
    pub(super) order: Vec<usize>,
    pub(super) count: usize,
    pub(super) pb: indicatif::ProgressBar,
    /// The candidates parsed last, by text, newest last.
    pub(super) kept: std::collections::VecDeque<(String, std::rc::Rc<Candidate>)>,
}

impl Trials<'_> {
    /// The config `text` as a candidate, parsed and traced (or kept from before); the
    /// inner error is the config's refusal by validation, the outer one a failure to trace
    /// a config that validated, which is not a step's to refuse.
    pub(super) fn parse(&mut self, text: &str) -> Result<Result<std::rc::Rc<Candidate>>> {
        if let Some((_, c)) = self.kept.iter().find(|(t, _)| t == text) {
            return Ok(Ok(c.clone()));
        }
        let cfg = match self.o.setup.parse(text, "fit", "fitted") {
            Ok(cfg) => cfg,
            Err(e) => return Ok(Err(e)),
        };
        let net = ir::Netlist::build(&cfg, self.unit)?;
        let c = std::rc::Rc::new(Candidate {
            cfg,
            net,
            ge: Default::default(),
        });
        if self.kept.len() == CANDIDATES_KEPT {
            self.kept.pop_front();
        }
        self.kept.push_back((text.to_string(), c.clone()));
        Ok(Ok(c))
    }

    pub(super) fn ok(&self, s: &Score) -> bool {
        s.max_lsb <= self.o.max_lsb && self.o.min_psnr.is_none_or(|p| s.psnr >= p)
    }

    pub(super) fn ge(&self, c: &Candidate) -> Result<f64> {
        if let Some(&ge) = c.ge.get() {
            return Ok(ge);
        }
        let ge = crate::netlist_ge(&c.cfg, &c.net, &self.o.setup.calibration_for(&c.cfg)?)?;
        Ok(*c.ge.get_or_init(|| ge))
    }

    /// The worst score over the scenes if every one meets the bound, else the first miss.
    pub(super) fn run(&mut self, c: &Candidate, what: &str) -> Result<Result<Score, Miss>> {
        let bit_true = scene::render::BitTrue::with_netlist(&c.cfg, self.unit, &c.net);
        self.count += 1;
        self.pb.set_message(format!("trial {}: {what}", self.count));
        self.pb.tick();
        let mut worst = Score {
            max_lsb: 0,
            psnr: f64::INFINITY,
        };
        for i in 0..self.order.len() {
            let sc = &self.scenes[self.order[i]];
            let s = score_with(&c.cfg, self.unit, std::slice::from_ref(sc), &bit_true)?;
            if !self.ok(&s) {
                let first = self.order.remove(i);
                self.order.insert(0, first);
                return Ok(Err(Miss {
                    scene: self.scenes[first].scene().name.clone(),
                    score: s,
                }));
            }
            worst.max_lsb = worst.max_lsb.max(s.max_lsb);
            worst.psnr = worst.psnr.min(s.psnr);
        }
        Ok(Ok(worst))
    }
}

/// A config that meets the bound: its text, score and GE, and why each knob stopped where
/// it is.
#[derive(Clone)]
pub(super) struct Point {
    pub(super) text: String,
    pub(super) score: Score,
    pub(super) ge: f64,
    pub(super) stopped: std::collections::BTreeMap<Knob, String>,
}

/// Narrow `p` one knob one step at a time while the bound holds: each pass tries the knobs
/// in order of the GE a step saves, largest first, each as far as it goes, and passes
/// repeat until none narrows. The knobs `hold` names (a format key holds its `#int` too)
/// stay as they are.
pub(super) fn narrow(
    t: &mut Trials,
    mut p: Point,
    ranges: &[KeyRange],
    hold: &[Knob],
) -> Result<Point> {
    // A held format holds its integer bits too.
    let held = |k: Knob| hold.iter().any(|h| h.key() == k.key());
    loop {
        let doc: crate::edit::ConfigDoc = p.text.parse()?;
        // (knob, GE one step saves)
        let mut order: Vec<(Knob, f64)> = Vec::new();
        for k in knob_keys(&doc, t.unit, ranges) {
            if held(k) {
                continue;
            }
            match Step::narrow(k, &doc, ranges) {
                Some(edit) => {
                    let text = edit.apply(&p.text)?;
                    if let Ok(c) = t.parse(&text)? {
                        order.push((k, p.ge - t.ge(&c)?));
                    } else {
                        p.stopped
                            .insert(k, "one step narrower is refused by validation".into());
                    }
                }
                None => {
                    p.stopped.insert(k, k.floor_reason().into());
                }
            }
        }
        order.sort_by(|a, b| b.1.partial_cmp(&a.1).expect("finite"));
        let mut changed = false;
        for (key, _) in order {
            loop {
                let doc: crate::edit::ConfigDoc = p.text.parse()?;
                let Some(edit) = Step::narrow(key, &doc, ranges) else {
                    p.stopped.insert(key, key.floor_reason().into());
                    break;
                };
                let text = edit.apply(&p.text)?;
                let Ok(c) = t.parse(&text)? else {
                    p.stopped
                        .insert(key, "one step narrower is refused by validation".into());
                    break;
                };
                // The analytic model can price a narrower table above a wider one (a few
                // GE); such a step is not taken, so narrowing never grows the GE and the
                // search below cannot cycle between a knob's two values.
                let ge = t.ge(&c)?;
                if ge > p.ge {
                    p.stopped.insert(
                        key,
                        format!("one step narrower is {:.0} GE larger", ge - p.ge),
                    );
                    break;
                }
                match t.run(&c, &edit.step.to_string())? {
                    Err(m) => {
                        p.stopped.insert(
                            key,
                            format!(
                                "one step narrower gives max {} LSB, {:.2} dB on {}",
                                m.score.max_lsb, m.score.psnr, m.scene
                            ),
                        );
                        break;
                    }
                    Ok(s) => {
                        p.ge = ge;
                        p.text = text;
                        p.score = s;
                        changed = true;
                    }
                }
            }
        }
        if !changed {
            return Ok(p);
        }
    }
}

/// Greedy narrowing stops where the knobs it narrowed first have spent the error budget
/// that later ones needed more. So from a converged point each narrowed knob in turn goes
/// back one step and the others narrow again with it held; a point that ends smaller is
/// kept (and narrowed once more with nothing held), and the rounds repeat until no knob's
/// step back pays. Steps back are tried cheapest first.
pub(super) fn step_back(
    t: &mut Trials,
    mut p: Point,
    ranges: &[KeyRange],
    cap: &crate::edit::ConfigDoc,
) -> Result<Point> {
    loop {
        // (key, the wider text, the GE the step back costs)
        let mut moves: Vec<(Knob, String, f64)> = Vec::new();
        let doc: crate::edit::ConfigDoc = p.text.parse()?;
        for k in knob_keys(&doc, t.unit, ranges) {
            let Some(edit) = Step::widen(k, &doc, cap) else {
                continue;
            };
            let text = edit.apply(&p.text)?;
            if let Ok(c) = t.parse(&text)? {
                let ge = t.ge(&c)?;
                moves.push((k, text, ge - p.ge));
            }
        }
        moves.sort_by(|a, b| a.2.partial_cmp(&b.2).expect("finite"));
        let mut better = None;
        for (key, text, cost) in moves {
            let q = Point {
                text: text.clone(),
                ge: p.ge + cost,
                ..p.clone()
            };
            let held = [key];
            let q = narrow(t, q, ranges, &held)?;
            if q.ge >= p.ge {
                continue;
            }
            // Kept only once a trial passes it: a narrowing that did, or the wider point
            // itself where the analytic model prices it below `p`.
            let passed = q.text != text || {
                let c = t.parse(&q.text)??;
                t.run(&c, &format!("{key} back alone"))?.is_ok()
            };
            if passed {
                better = Some(q);
                break;
            }
        }
        match better {
            Some(q) => p = narrow(t, q, ranges, &[])?,
            None => return Ok(p),
        }
    }
}
