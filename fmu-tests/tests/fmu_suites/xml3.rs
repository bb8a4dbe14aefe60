#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
//! FMI 3.0 `modelDescription.xml` of every registry FMU: `check3` is clean and fmpy validates
//! `to_xml3` (FMI 3.0 XSD and rules), through `glue::check_and_validate_xml3` — the FMU
//! crates' 2.0 tests do the same with `check_and_validate_xml`.

use lv_fmu_tests::glue::check_and_validate_xml3;
use lv_fmus::FMUS;

#[test]
fn every_registry_fmu_has_a_valid_fmi3_model_description() {
    assert!(!FMUS.is_empty());
    for f in FMUS {
        println!("{}:", f.id);
        check_and_validate_xml3((f.model_info)());
    }
}
