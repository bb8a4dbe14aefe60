//! lv-fmi3's demo model ("lag") as a real FMI 3.0 binary (cdylib): `tests/fmu_suites/fmi3_exports.rs`
//! reads its dynamic symbol table (built by `cargo test`, which builds the examples).

lv_fmi3::export_fmi3!(lv_fmu_tests::demo3::Lag);
