//! The reports read back typed results: a field that is renamed or missing is an error
//! that names the file, never a silent default.

use explore::soak::SoakSummary;

#[test]
fn a_result_round_trips_and_a_renamed_field_is_refused() {
    let s = SoakSummary {
        configs: 3,
        seed: 7,
        disagreements: vec!["unit proposed: first mismatch".into()],
        ..Default::default()
    };
    let text = serde_json::to_string_pretty(&s).unwrap();
    let back: SoakSummary = serde_json::from_str(&text).unwrap();
    assert_eq!((back.configs, back.seed), (3, 7));
    assert_eq!(back.disagreements, s.disagreements);
    let renamed = text.replace("\"configs\"", "\"config_count\"");
    assert!(serde_json::from_str::<SoakSummary>(&renamed).is_err());
}

#[test]
fn the_reliability_report_names_a_soak_file_it_cannot_read() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n);
    std::fs::write(p("corpus.md"), "| file | verdict |\n|---|---|\n").unwrap();
    let fuzz = r#"{"t": {"engine": "proptest", "executions": 1, "per_second": 1, "coverage": 0, "crashes": 0, "seconds": 1}}"#;
    std::fs::write(p("fuzz.json"), fuzz).unwrap();
    std::fs::write(p("soak.json"), "{\"config_count\": 3}").unwrap();
    let e = explore::reliability::write(
        &p("corpus.md"),
        &p("fuzz.json"),
        &p("soak.json"),
        &p("r.md"),
    )
    .unwrap_err();
    let msg = format!("{e:#}");
    assert!(
        msg.contains("soak.json") && msg.contains("soak --json"),
        "{msg}"
    );
    assert!(!p("r.md").exists(), "nothing half-written");
}
