//! Prints the modelDescription.xml of the test model (used by `tests/fmpy_e2e.py`).
#[path = "../tests/common/mod.rs"]
mod common;

fn main() {
    print!("{}", lv_fmi2::lv_model_description::to_xml(&common::INFO, "2024-01-01T00:00:00Z"));
}
