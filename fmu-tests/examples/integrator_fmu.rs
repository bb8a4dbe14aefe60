//! lv-fmi2's demo model as a real FMU binary (cdylib), for the end-to-end check with fmpy
//! (`fmi2/tests/fmpy_e2e.py`). An FMU crate looks like this file plus its model.

lv_fmi2::export_fmi2!(lv_fmu_tests::demo::Integrator);
