//! A missing Verilator is reported as the tool error that names its package and its
//! override variable. Its own test binary: it sets BUMPMUX_VERILATOR for the process.

use eda::flow::build;
use eda::sim::{self, Simulator};
use eda::Error;
use hwmodel::{config, Unit};
use std::path::PathBuf;

#[test]
fn a_missing_verilator_is_a_tool_error_naming_the_package() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let cfg = config::load(&root.join("configs/minimal.toml")).unwrap();
    let u = build(&cfg, Unit::Phong).unwrap();
    let work = tempfile::tempdir().unwrap();
    let vec_dir = work.path().join("vectors");
    let (layout, _) =
        hwmodel::vectors::write_set(&cfg, Unit::Phong, 10, 1, &vec_dir, &|_| {}).unwrap();
    std::env::set_var("BUMPMUX_VERILATOR", work.path().join("no-such-verilator"));
    let err = sim::simulate_vectors(
        Simulator::Verilator,
        &u.rtl,
        &u.testbench,
        &vec_dir,
        layout.vectors,
        work.path(),
    )
    .unwrap_err();
    assert!(
        matches!(
            err,
            Error::ToolMissing {
                program: "verilator",
                ..
            }
        ),
        "{err}"
    );
    let text = err.to_string();
    assert!(
        text.contains("BUMPMUX_VERILATOR") && text.contains("apt-get install -y verilator"),
        "{text}"
    );
}
