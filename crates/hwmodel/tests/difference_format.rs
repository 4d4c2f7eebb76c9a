//! `Format::of_difference` is the narrowest format that holds every exact difference:
//! exhaustively for small formats with alignment shifts, by hand for the named cases, and
//! at shifts too large to form the aligned values.

use hwmodel::fixed::Format;
use hwmodel::Error;

/// Every format of 1..=5 bits, signed and unsigned, with fraction bits -2..=4, so that
/// operands are aligned by up to six bits either way.
fn small_formats() -> Vec<Format> {
    let mut v = Vec::new();
    for signed in [false, true] {
        for width in 1..=5 {
            for frac in -2..=4 {
                v.push(Format::new(signed, width, frac, "test").unwrap());
            }
        }
    }
    v
}

/// The rule this one replaced: the wider operand as signed, plus one integer bit.
fn old_width(a: Format, b: Format) -> u32 {
    let as_signed = |f: Format| f.int_bits() + i32::from(!f.signed);
    let frac = a.frac().max(b.frac());
    (as_signed(a).max(as_signed(b)) + 1 + frac) as u32
}

#[test]
fn every_difference_fits_and_no_narrower_format_holds_them_all() {
    let fs = small_formats();
    let (mut pairs, mut narrower) = (0, 0);
    for &fa in &fs {
        for &fb in &fs {
            let d = Format::of_difference(fa, fb).unwrap();
            let frac = fa.frac().max(fb.frac());
            assert_eq!(d.frac(), frac, "{fa} - {fb}");
            let (sa, sb) = ((frac - fa.frac()) as u32, (frac - fb.frac()) as u32);
            // The extreme differences and a pair of raw codes reaching each.
            let (mut lo, mut hi) = ((i128::MAX, (0, 0)), (i128::MIN, (0, 0)));
            for x in fa.min_raw()..=fa.max_raw() {
                for y in fb.min_raw()..=fb.max_raw() {
                    let diff = (x << sa) - (y << sb);
                    assert!(d.contains_raw(diff), "{fa} - {fb} = {d}: {x} - {y} escapes");
                    if diff < lo.0 {
                        lo = (diff, (x, y));
                    }
                    if diff > hi.0 {
                        hi = (diff, (x, y));
                    }
                }
            }
            // Minimal: every format with fewer bits at this binary point misses lo or hi,
            // so the pairs reaching them force the width.
            for w in 1..d.width() {
                for signed in [false, true] {
                    let f = Format::new(signed, w as i64, frac as i64, "test").unwrap();
                    assert!(
                        !(f.contains_raw(lo.0) && f.contains_raw(hi.0)),
                        "{fa} - {fb} = {d}, but {f} holds {} - {} = {} .. {} - {} = {}",
                        lo.1 .0,
                        lo.1 .1,
                        lo.0,
                        hi.1 .0,
                        hi.1 .1,
                        hi.0
                    );
                }
            }
            // Signed exactly when some difference is negative.
            assert_eq!(d.signed, lo.0 < 0, "{fa} - {fb} = {d}");
            // Each operand, aligned, fits inside the result (the emitter extends both to it).
            assert!(d.width() >= fa.width() + sa && d.width() >= fb.width() + sb);
            let old = old_width(fa, fb);
            assert!(d.width() <= old, "{fa} - {fb} = {d}, wider than {old} bits");
            pairs += 1;
            narrower += usize::from(d.width() < old);
        }
    }
    eprintln!("{pairs} format pairs, {narrower} narrower than the old rule");
    assert!(narrower > 0);
}

#[test]
fn named_cases_by_hand() {
    let u = Format::unsigned;
    let s = Format::signed;
    let diff = |a, b| Format::of_difference(a, b).unwrap();
    // u − u. u8.6 − u8.6: raw 0..=255 each, differences −255..=255; ±255 needs eight
    // magnitude bits and a sign. The old rule gave s10.6.
    assert_eq!(diff(u(8, 6), u(8, 6)), s(9, 6));
    // u − u aligned. u8.0 − u4.2: a raw 0..=255 becomes 0..=1020 at frac 2, b 0..=15;
    // −15..=1020 needs 2^10 > 1020: s11.2.
    assert_eq!(diff(u(8, 0), u(4, 2)), s(11, 2));
    // s − s. s8.4 − s8.4: −128 − 127 = −255 .. 127 + 128 = 255: s9.4 (as before).
    assert_eq!(diff(s(8, 4), s(8, 4)), s(9, 4));
    // s − s aligned. s8.0 − s1.4: a −128..=127 becomes −2048..=2032 at frac 4, b is −1 or
    // 0; −2048 − 0 .. 2032 + 1 = −2048..=2033 fits s12.4. The old rule gave s13.4.
    assert_eq!(diff(s(8, 0), s(1, 4)), s(12, 4));
    // u − s aligned. u8.0 − s2.4: a 0..=4080 at frac 4, b −2..=1; −1..=4082: s13.4 (was
    // s14.4).
    assert_eq!(diff(u(8, 0), s(2, 4)), s(13, 4));
    // s − u. s8.8 − u8.8: −128 − 255 = −383 .. 127 − 0: 2^9 ≥ 383, s10.8 (as before).
    assert_eq!(diff(s(8, 8), u(8, 8)), s(10, 8));
    // u − s, same frac. u8.8 − s8.8: 0 − 127 = −127 .. 255 + 128 = 383: s10.8.
    assert_eq!(diff(u(8, 8), s(8, 8)), s(10, 8));
    // u − s1, never negative. u8.0 − s1.0: b is −1 or 0, so 0..=256: u9.0 (was s10.0).
    assert_eq!(diff(u(8, 0), s(1, 0)), u(9, 0));
    // The normalizer's Newton step 3/2 − m·y²/2 at the default widths: u2.1 − u16.15,
    // 3·2^14 − 0 = 49152 .. 0 − 65535: s17.15 (was s18.15).
    assert_eq!(diff(u(2, 1), u(16, 15)), s(17, 15));
}

#[test]
fn large_widths_and_shifts_are_exact_or_width_errors() {
    let u = Format::unsigned;
    let s = Format::signed;
    let diff = Format::of_difference;
    // The widest results the core holds.
    assert_eq!(diff(u(125, 0), u(1, 0)).unwrap(), s(126, 0));
    assert_eq!(diff(s(125, 0), s(125, 0)).unwrap(), s(126, 0));
    // b = 0 or 2^125 at frac 0: −2^125..=1 is exactly s126.
    assert_eq!(diff(u(1, 0), u(1, -125)).unwrap(), s(126, 0));
    // One bit past the limit, and shifts far past any integer type: b = 0 or 2^130 gives
    // −2^130..=1 (131 bits); a = −1 or 0 at frac 200 against b·2^200, b = −1 or 0, gives
    // −1..=2^200 (202 bits); u126 − u1.1000 shifts a by 1000 bits.
    let width_err = |a, b| match diff(a, b) {
        Err(Error::Width { width, what: "sub" }) => width,
        other => panic!("{a} - {b}: {other:?}"),
    };
    assert_eq!(width_err(u(126, 0), u(1, 0)), 127);
    assert_eq!(width_err(u(1, 0), u(1, -130)), 131);
    assert_eq!(width_err(s(1, 200), s(1, 0)), 202);
    assert_eq!(width_err(u(126, 0), u(1, 1000)), 1127);
}
