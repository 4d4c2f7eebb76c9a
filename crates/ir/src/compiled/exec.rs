//! Running the compiled program: each instruction over a batch's lanes, `i64` columns
//! in loops the compiler vectorizes, `i128` ones by the scalar definition.

use super::*;

/// A result format's range, for the overflow modes: raw bounds, and for `WRAP` the shift
/// `k = 64 - width` that sign- or zero-extends the low bits.
#[derive(Clone, Copy, Debug)]
pub(super) struct Bounds {
    lo: i64,
    hi: i64,
    k: u32,
    signed: bool,
}

impl Bounds {
    pub(super) fn of(f: Format) -> Bounds {
        Bounds {
            lo: f.min_raw() as i64,
            hi: f.max_raw() as i64,
            k: 64 - f.width(),
            signed: f.signed,
        }
    }
}

/// The low `64 - k` bits of `v`, sign- or zero-extended (`fixed::wrap` in an `i64`).
#[inline(always)]
pub(super) fn wrap_low(v: i64, k: u32, signed: bool) -> i64 {
    if signed {
        (v << k) >> k
    } else {
        ((v << k) as u64 >> k) as i64
    }
}

/// The overflow mode on a column, in place (as `fixed::overflow`).
#[inline(always)]
pub(super) fn overflow_lanes(o: &mut Col, ov: Overflow, b: Bounds) {
    match ov {
        Overflow::Sat => {
            for x in o.iter_mut() {
                *x = (*x).clamp(b.lo, b.hi);
            }
        }
        Overflow::SatSym => {
            let lo = if b.signed { -b.hi } else { b.lo };
            for x in o.iter_mut() {
                *x = (*x).clamp(lo, b.hi);
            }
        }
        Overflow::SatZero => {
            for x in o.iter_mut() {
                *x = if *x < b.lo || *x > b.hi { 0 } else { *x };
            }
        }
        Overflow::Wrap => {
            let k = b.k;
            if b.signed {
                for x in o.iter_mut() {
                    *x = (*x << k) >> k;
                }
            } else {
                for x in o.iter_mut() {
                    *x = ((*x << k) as u64 >> k) as i64;
                }
            }
        }
    }
}

/// Drop `s >= 1` fraction bits of each lane, rounding by `q`: the decision is
/// `fixed::rounds_up`, the one definition, called with `q` a constant in each arm so the
/// loop vectorizes.
#[inline(always)]
pub(super) fn round_lanes(o: &mut Col, a: &Col, s: u32, q: Quant) {
    let half = 1i64 << (s - 1);
    let mask = (1i64 << s) - 1;
    macro_rules! each {
        ($q:expr) => {
            for i in 0..LANES {
                let x = a[i];
                let floor = x >> s;
                let rem = x & mask;
                let up = fixed::rounds_up($q, x < 0, floor & 1 == 1, rem.cmp(&half), rem != 0);
                o[i] = floor + up as i64;
            }
        };
    }
    match q {
        Quant::Trn => each!(Quant::Trn),
        Quant::TrnZero => each!(Quant::TrnZero),
        Quant::Rnd => each!(Quant::Rnd),
        Quant::RndZero => each!(Quant::RndZero),
        Quant::RndInf => each!(Quant::RndInf),
        Quant::RndMinInf => each!(Quant::RndMinInf),
        Quant::RndConv => each!(Quant::RndConv),
        Quant::RndConvOdd => each!(Quant::RndConvOdd),
    }
}

impl Compiled {
    #[inline(always)]
    pub(super) fn exec_prog(&mut self, prog: &[Ins]) {
        let tables = self.tables.clone();
        for ins in prog {
            if let Ins::Wide {
                node,
                args,
                nargs,
                o,
            } = *ins
            {
                self.exec_wide(node, args, nargs as usize, o);
                continue;
            }
            let base = self.narrow.as_mut_ptr();
            // SAFETY: every instruction's result column differs from its operand columns
            // (the result is allocated before any operand is freed), and all indices are
            // in range (they were allocated from this vector, which never grows after
            // compilation). So the shared operand borrows never alias the mutable result
            // borrow, and none outlives this iteration.
            let col = |s: u32| -> &Col { unsafe { &*base.add(s as usize) } };
            #[allow(clippy::mut_from_ref)]
            let out = |s: u32| -> &mut Col { unsafe { &mut *base.add(s as usize) } };
            match *ins {
                Ins::Add { a, sa, b, sb, o } => {
                    let (a, b, o) = (col(a), col(b), out(o));
                    for i in 0..LANES {
                        o[i] = (a[i] << sa) + (b[i] << sb);
                    }
                }
                Ins::Sub { a, sa, b, sb, o } => {
                    let (a, b, o) = (col(a), col(b), out(o));
                    for i in 0..LANES {
                        o[i] = (a[i] << sa) - (b[i] << sb);
                    }
                }
                Ins::Mul { a, b, o } => {
                    let (a, b, o) = (col(a), col(b), out(o));
                    for i in 0..LANES {
                        o[i] = a[i] * b[i];
                    }
                }
                Ins::Mul32 { a, b, o } => {
                    let (a, b, o) = (col(a), col(b), out(o));
                    for i in 0..LANES {
                        o[i] = (a[i] as i32 as i64) * (b[i] as i32 as i64);
                    }
                }
                Ins::Neg { a, o } => {
                    let (a, o) = (col(a), out(o));
                    for i in 0..LANES {
                        o[i] = -a[i];
                    }
                }
                Ins::ShlSat { a, d, lo, hi, o } => {
                    let (a, o) = (col(a), out(o));
                    for i in 0..LANES {
                        o[i] = (a[i] << d).clamp(lo, hi);
                    }
                }
                Ins::RndSat { a, s, lo, hi, o } => {
                    let (a, o) = (col(a), out(o));
                    round_lanes(o, a, s, Quant::Rnd);
                    for x in o.iter_mut() {
                        *x = (*x).clamp(lo, hi);
                    }
                }
                Ins::TrnSat { a, s, lo, hi, o } => {
                    let (a, o) = (col(a), out(o));
                    round_lanes(o, a, s, Quant::Trn);
                    for x in o.iter_mut() {
                        *x = (*x).clamp(lo, hi);
                    }
                }
                Ins::TrnWrap { a, s, k, signed, o } => {
                    // Truncation is the floor: no rounding decision to make.
                    let (a, o) = (col(a), out(o));
                    if signed {
                        for i in 0..LANES {
                            o[i] = ((a[i] >> s) << k) >> k;
                        }
                    } else {
                        for i in 0..LANES {
                            o[i] = (((a[i] >> s) << k) as u64 >> k) as i64;
                        }
                    }
                }
                Ins::Round {
                    a,
                    s,
                    quant,
                    ov,
                    b,
                    o,
                } => {
                    let (a, o) = (col(a), out(o));
                    round_lanes(o, a, s, quant);
                    overflow_lanes(o, ov, b);
                }
                Ins::ShlOv { a, d, ov, b, o } => {
                    let (a, o) = (col(a), out(o));
                    for i in 0..LANES {
                        o[i] = a[i] << d;
                    }
                    overflow_lanes(o, ov, b);
                }
                Ins::Lzc { a, w, o } => {
                    let (a, o) = (col(a), out(o));
                    for i in 0..LANES {
                        // An unsigned w-bit code: its leading zeros within w bits.
                        o[i] = if a[i] == 0 {
                            w as i64
                        } else {
                            (a[i].leading_zeros() - (64 - w)) as i64
                        };
                    }
                }
                Ins::Shl {
                    a,
                    k,
                    w,
                    kk,
                    signed,
                    o,
                } => {
                    let (a, k, o) = (col(a), col(k), out(o));
                    for i in 0..LANES {
                        let amt = k[i];
                        let shifted = a[i].wrapping_shl(amt as u32);
                        let v = if signed {
                            (shifted << kk) >> kk
                        } else {
                            ((shifted << kk) as u64 >> kk) as i64
                        };
                        o[i] = if amt >= w || amt < 0 { 0 } else { v };
                    }
                }
                Ins::Shr { a, k, o } => {
                    let (a, k, o) = (col(a), col(k), out(o));
                    for i in 0..LANES {
                        o[i] = a[i] >> k[i].clamp(0, 63);
                    }
                }
                Ins::Slice { a, lo, mask, o } => {
                    let (a, o) = (col(a), out(o));
                    for i in 0..LANES {
                        o[i] = (a[i] >> lo) & mask;
                    }
                }
                Ins::Cmp {
                    op,
                    a,
                    sa,
                    b,
                    sb,
                    o,
                } => {
                    let (a, b, o) = (col(a), col(b), out(o));
                    match op {
                        CmpOp::Lt => {
                            for i in 0..LANES {
                                o[i] = ((a[i] << sa) < (b[i] << sb)) as i64;
                            }
                        }
                        CmpOp::Ge => {
                            for i in 0..LANES {
                                o[i] = ((a[i] << sa) >= (b[i] << sb)) as i64;
                            }
                        }
                        CmpOp::Eq => {
                            for i in 0..LANES {
                                o[i] = ((a[i] << sa) == (b[i] << sb)) as i64;
                            }
                        }
                    }
                }
                Ins::Select { c, t, f, o } => {
                    let (c, t, f, o) = (col(c), col(t), col(f), out(o));
                    for i in 0..LANES {
                        o[i] = if c[i] != 0 { t[i] } else { f[i] };
                    }
                }
                Ins::Lut { a, table, o } => {
                    let (a, o) = (col(a), out(o));
                    let t = &tables[table as usize];
                    for i in 0..LANES {
                        o[i] = t[a[i] as usize];
                    }
                }
                Ins::Wide { .. } => unreachable!("run above"),
            }
        }
    }

    #[inline(never)]
    pub(super) fn exec_wide(&mut self, node: NodeId, args: [Loc; 3], nargs: usize, o: Loc) {
        for lane in 0..LANES {
            let mut v = [0i128; 3];
            for k in 0..nargs {
                v[k] = match args[k] {
                    Loc::N(s) => self.narrow[s as usize][lane] as i128,
                    Loc::W(s) => self.wide[s as usize][lane],
                };
            }
            let r = scalar(&self.net_nodes, &self.wide_tables, node, &v[..nargs]);
            match o {
                Loc::N(s) => self.narrow[s as usize][lane] = r as i64,
                Loc::W(s) => self.wide[s as usize][lane] = r,
            }
        }
    }
}
