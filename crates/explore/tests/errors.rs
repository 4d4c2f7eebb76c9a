//! explore's failures are one typed enum: a caller can tell a bad option from a file it
//! cannot read and from a tool's failure without reading the message, and `{:#}` still
//! prints the step and its cause.

use explore::Error;

#[test]
fn a_bad_option_is_invalid_and_names_itself() {
    let e = explore::sweep::parse_axes(&["normalizer.lut_bits".to_string()]).unwrap_err();
    let Error::Invalid(msg) = &e else {
        panic!("not Invalid: {e:?}")
    };
    assert!(
        msg.contains("--vary `normalizer.lut_bits`: expected KEY=RANGE"),
        "{msg}"
    );
}

#[test]
fn a_missing_file_keeps_its_io_cause_under_the_step() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("no-such-shard.json");
    let e = explore::sweep::merge(std::slice::from_ref(&missing)).unwrap_err();
    let Error::While { what, source } = &e else {
        panic!("not a step with a cause: {e:?}")
    };
    assert!(what.contains("no-such-shard.json"), "{what}");
    let Error::Io(io) = source.as_ref() else {
        panic!("the cause is not the I/O error: {source:?}")
    };
    assert_eq!(io.kind(), std::io::ErrorKind::NotFound);
    // The chain reads as the binary prints it: the step, then the cause.
    let shown = format!("{:#}", anyhow::Error::from(e));
    assert!(
        shown.starts_with("reading ") && shown.contains(": "),
        "{shown}"
    );
}

#[test]
fn a_key_with_an_empty_segment_is_refused_not_guessed() {
    let base = "[normalizer]\nlut_bits = 6\n";
    for key in ["normalizer..lut_bits", ".lut_bits"] {
        let e =
            explore::edit::point_text(base, &[(key.to_string(), "4".to_string())]).expect_err(key);
        assert!(
            matches!(e, Error::Invalid(_)) && e.to_string().contains("has no ``"),
            "{key}: {e}"
        );
    }
    let ok = explore::edit::point_text(base, &[("normalizer.lut_bits".into(), "4".into())]);
    assert!(ok.unwrap().contains("lut_bits = 4"));
}
