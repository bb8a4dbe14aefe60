//! The variable table of an FMU, and what is derived from it: FMI 2.0 and FMI 3.0
//! `modelDescription.xml`, the checks for each, the token, the documentation page.
//!
//! An FMU crate declares its interface once, as a `static` [`ModelInfo`] holding a slice of
//! [`VarDef`]s. From that one table come:
//! - [`check`]: the FMI 2.0 rules on the table (unique names and value references, legal
//!   causality/variability/initial combinations, start values required or forbidden, ranges,
//!   units, model structure), as readable messages naming the variable;
//! - [`token`]: the instantiation token (`guid`), a hash of the whole table, so any change of
//!   the interface changes it;
//! - [`documentation_page`]: `documentation/index.html` from the same table, and
//!   [`documentation_markdown`] the same rows as Markdown (`docs/fmus/<id>.md`); an FMU's
//!   [`Documentation`] (intro and equations, HTML fragments written once) gives both pages,
//!   through [`html_to_markdown`] for the Markdown one.
//! - [`to_xml`]: `modelDescription.xml` (FMI 2.0 Co-Simulation; Model Exchange too when
//!   [`ModelInfo::model_exchange`] is set), valid against the FMI 2.0 XSD element order and
//!   fmpy's semantic checks (see `tests/validate_xml.py`);
//! - [`to_xml3`]: the FMI 3.0 `modelDescription.xml` of the same table (same token, as
//!   `instantiationToken`; `<Float64>`/`<Int32>`/`<Boolean>` variables; value references in
//!   `<ModelStructure>` and `derivative`), valid against the FMI 3.0 XSD and fmpy's checks;
//!   [`check3`] adds to [`check`] what FMI 3.0 and this writer require (exactly one
//!   independent variable, no event indicators). Both writers share the units, log
//!   categories, default experiment and number formatting.
//!
//! Everything here is plain data (`&'static str`, `Option<f64>`, enums), so a table is a
//! `const`/`static`. The constructors of [`declare`] ([`VarDef::input`], [`VarDef::output`],
//! [`VarDef::tunable`], [`VarDef::fixed`], [`VarDef::calculated`], [`VarDef::independent`] and
//! builder methods such as [`VarDef::unit`]) or struct-update syntax with [`VarDef::DEFAULT`]
//! and [`ModelInfo::DEFAULT`] keep tables short (FMU crates declare theirs through
//! `lv_fmu_core::variables!`, which also generates the value-reference constants and typed reads):
//!
//! ```
//! use lv_model_description::*;
//! static VARS: [VarDef; 2] = [
//!     VarDef { name: "u", vr: 0, causality: Causality::Input, start: Some(0.0), ..VarDef::DEFAULT },
//!     VarDef { name: "y", vr: 1, causality: Causality::Output, ..VarDef::DEFAULT },
//! ];
//! static INFO: ModelInfo = ModelInfo {
//!     model_name: "demo", model_identifier: "demo", variables: &VARS,
//!     outputs_depend_on: &[(1, &[0])], ..ModelInfo::DEFAULT
//! };
//! assert!(check(&INFO).is_empty());
//! assert!(to_xml(&INFO, "2024-01-01T00:00:00Z").contains(&token(&INFO)));
//! // FMI 3.0 requires the independent variable: this table has none.
//! assert_eq!(check3(&INFO).len(), 1);
//! ```

//!
//! Modules: [`types`] (the table), [`declare`] (constructors), [`units`], [`token`](mod@token),
//! [`checks`], and the XML and HTML writers.

mod arrays;
pub mod checks;
pub mod declare;
mod doc_table;
mod html;
mod html_md;
mod markdown;
mod md_inline;
pub mod token;
pub mod types;
pub mod units;
mod xml;
mod xml3;
mod xml_shared;

pub use checks::{check, check3};
pub use declare::Rule;
pub use doc_table::Documentation;
pub use html::documentation_page;
pub use html_md::{html_to_markdown, MarkupError};
pub use markdown::documentation_markdown;
pub use md_inline::escape_markdown;
pub use token::{token, Fnv1a};
pub use types::*;
pub use units::{BaseUnit, DisplayUnit, UnitDef};
pub use xml::to_xml;
pub use xml3::to_xml3;

/// Gives a string built at run time the `'static` life a [`VarDef`] needs: for tables built
/// once (in a `OnceLock`) from computed designs, so never freed while the binary is loaded.
pub fn leak_str(s: String) -> &'static str {
    Box::leak(s.into_boxed_str())
}
