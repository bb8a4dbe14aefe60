//! The glue's test model as a real FMU binary (cdylib), for the end-to-end check with fmpy
//! (`tests/fmpy_e2e.py`). An FMU crate looks like this file plus its model.
#[path = "../tests/common/mod.rs"]
mod common;

lv_fmi2::export_fmi2!(common::Integrator);
