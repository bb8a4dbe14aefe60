//! Prints the modelDescription.xml of lv-fmi2's demo model (used by `fmi2/tests/fmpy_e2e.py`).

fn main() {
    print!("{}", lv_fmu_core::lv_model_description::to_xml(&lv_fmu_tests::demo::INFO, "2024-01-01T00:00:00Z"));
}
