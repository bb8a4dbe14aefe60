//! The FMI 2.0 variable table of an FMU, and what is derived from it.
//!
//! An FMU crate declares its interface once, as a `static` [`ModelInfo`] holding a slice of
//! [`VarDef`]s. From that one table come:
//! - [`check`]: the FMI 2.0 rules on the table (unique names and value references, legal
//!   causality/variability/initial combinations, start values required or forbidden, ranges,
//!   units, model structure), as readable messages naming the variable;
//! - [`token`]: the instantiation token (`guid`), a hash of the whole table, so any change of
//!   the interface changes it;
//! - [`documentation_page`]: `documentation/index.html` from the same table.
//! - [`to_xml`]: `modelDescription.xml` (FMI 2.0 Co-Simulation; Model Exchange too when
//!   [`ModelInfo::model_exchange`] is set), valid against the FMI 2.0 XSD element order and
//!   fmpy's semantic checks (see `tests/validate_xml.py`).
//!
//! Everything here is plain data (`&'static str`, `Option<f64>`, enums), so a table is a
//! `const`/`static`. Struct-update syntax with [`VarDef::DEFAULT`] and [`ModelInfo::DEFAULT`]
//! keeps tables short:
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
//! ```

mod html;
mod xml;

pub use html::documentation_page;

/// Gives a string built at run time the `'static` life a [`VarDef`] needs: for tables built
/// once (in a `OnceLock`) from computed designs, so never freed while the binary is loaded.
pub fn leak_str(s: String) -> &'static str {
    Box::leak(s.into_boxed_str())
}
pub use xml::to_xml;

/// Base type of a scalar variable (strings and enumerations are not used by this project).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
}

/// FMI 2.0 `causality`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
    Independent,
}

/// FMI 2.0 `variability`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

/// FMI 2.0 `initial`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}

impl VarType {
    pub const fn as_str(self) -> &'static str {
        match self {
            VarType::Real => "Real",
            VarType::Integer => "Integer",
            VarType::Boolean => "Boolean",
        }
    }
}

impl Causality {
    pub const fn as_str(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
            Causality::Independent => "independent",
        }
    }
}

impl Variability {
    pub const fn as_str(self) -> &'static str {
        match self {
            Variability::Constant => "constant",
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }
}

impl Initial {
    pub const fn as_str(self) -> &'static str {
        match self {
            Initial::Exact => "exact",
            Initial::Approx => "approx",
            Initial::Calculated => "calculated",
        }
    }
}

/// What the FMI 2.0 table (section 2.2.7, causality × variability) allows for `initial`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InitialRule {
    /// The combination itself is not allowed.
    Illegal,
    /// `initial` must not be given (inputs, independent variable).
    NotAllowed,
    /// `initial` may be given from `allowed`; `default` applies when it is absent.
    Allowed { default: Initial, allowed: &'static [Initial] },
}

const A: InitialRule = InitialRule::Allowed { default: Initial::Exact, allowed: &[Initial::Exact] };
const B: InitialRule =
    InitialRule::Allowed { default: Initial::Calculated, allowed: &[Initial::Approx, Initial::Calculated] };
const C: InitialRule = InitialRule::Allowed {
    default: Initial::Calculated,
    allowed: &[Initial::Exact, Initial::Approx, Initial::Calculated],
};

/// The FMI 2.0 rule for `initial` of a causality/variability combination.
pub const fn initial_rule(causality: Causality, variability: Variability) -> InitialRule {
    use Causality as Ca;
    use Variability as V;
    match (variability, causality) {
        (V::Constant, Ca::Output | Ca::Local) => A,
        (V::Fixed | V::Tunable, Ca::Parameter) => A,
        (V::Fixed | V::Tunable, Ca::CalculatedParameter | Ca::Local) => B,
        (V::Discrete | V::Continuous, Ca::Input) => InitialRule::NotAllowed,
        (V::Discrete | V::Continuous, Ca::Output | Ca::Local) => C,
        (V::Continuous, Ca::Independent) => InitialRule::NotAllowed,
        _ => InitialRule::Illegal,
    }
}

/// One scalar variable of the table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VarDef {
    pub name: &'static str,
    /// Value reference; unique over the whole table (this project uses no aliases).
    pub vr: u32,
    pub ty: VarType,
    pub causality: Causality,
    pub variability: Variability,
    /// `None`: the FMI default for the causality/variability combination.
    pub initial: Option<Initial>,
    /// Start value (Integer and Boolean too, as f64; Boolean: 0 or 1).
    pub start: Option<f64>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    /// Name of a [`UnitDef`] of [`ModelInfo::units`] (Real only).
    pub unit: Option<&'static str>,
    /// Name of a display unit of `unit`.
    pub display_unit: Option<&'static str>,
    pub description: &'static str,
}

impl VarDef {
    /// A continuous local Real without start, unit or range: the base for struct-update syntax.
    pub const DEFAULT: VarDef = VarDef {
        name: "",
        vr: 0,
        ty: VarType::Real,
        causality: Causality::Local,
        variability: Variability::Continuous,
        initial: None,
        start: None,
        min: None,
        max: None,
        unit: None,
        display_unit: None,
        description: "",
    };

    /// `initial` as written, or the FMI default for the combination. Inputs count as `exact`
    /// (they must have a start value and are settable like exact variables); the independent
    /// variable and illegal combinations give `None`.
    pub const fn effective_initial(&self) -> Option<Initial> {
        if let Some(i) = self.initial {
            return Some(i);
        }
        match initial_rule(self.causality, self.variability) {
            InitialRule::Allowed { default, .. } => Some(default),
            InitialRule::NotAllowed => match self.causality {
                Causality::Input => Some(Initial::Exact),
                _ => None,
            },
            InitialRule::Illegal => None,
        }
    }

    /// Whether the FMI 2.0 rules require a start value for this variable.
    pub const fn start_required(&self) -> bool {
        matches!(self.causality, Causality::Input | Causality::Parameter)
            || matches!(self.effective_initial(), Some(Initial::Exact | Initial::Approx))
    }

    /// Whether the FMI 2.0 rules forbid a start value for this variable.
    pub const fn start_forbidden(&self) -> bool {
        matches!(self.causality, Causality::Independent)
            || matches!(self.effective_initial(), Some(Initial::Calculated))
    }
}

/// Exponents of the SI base units (and rad) of a unit: `value_SI = factor*value + offset`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct BaseUnit {
    pub kg: i32,
    pub m: i32,
    pub s: i32,
    pub a: i32,
    pub k: i32,
    pub mol: i32,
    pub cd: i32,
    pub rad: i32,
}

impl BaseUnit {
    pub const NONE: BaseUnit = BaseUnit { kg: 0, m: 0, s: 0, a: 0, k: 0, mol: 0, cd: 0, rad: 0 };
}

/// A display unit of a unit: `value_display = factor*value_unit + offset`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DisplayUnit {
    pub name: &'static str,
    pub factor: f64,
    pub offset: f64,
}

/// A `<Unit>` of `<UnitDefinitions>`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnitDef {
    pub name: &'static str,
    pub base: BaseUnit,
    pub factor: f64,
    pub offset: f64,
    pub display_units: &'static [DisplayUnit],
}

/// Ready-made units used by the project's FMUs (angles displayable in degrees).
pub mod units {
    use super::{BaseUnit, DisplayUnit, UnitDef};

    /// 180/π: degrees per radian.
    pub const DEG_PER_RAD: f64 = 57.29577951308232;

    const B: BaseUnit = BaseUnit::NONE;
    pub const RAD: UnitDef = UnitDef {
        name: "rad",
        base: BaseUnit { rad: 1, ..B },
        factor: 1.0,
        offset: 0.0,
        display_units: &[DisplayUnit { name: "deg", factor: DEG_PER_RAD, offset: 0.0 }],
    };
    pub const RAD_PER_S: UnitDef = UnitDef {
        name: "rad/s",
        base: BaseUnit { rad: 1, s: -1, ..B },
        factor: 1.0,
        offset: 0.0,
        display_units: &[DisplayUnit { name: "deg/s", factor: DEG_PER_RAD, offset: 0.0 }],
    };
    pub const M_PER_S: UnitDef = UnitDef {
        name: "m/s",
        base: BaseUnit { m: 1, s: -1, ..B },
        factor: 1.0,
        offset: 0.0,
        display_units: &[DisplayUnit { name: "km/h", factor: 3.6, offset: 0.0 }],
    };
    pub const KG: UnitDef =
        UnitDef { name: "kg", base: BaseUnit { kg: 1, ..B }, factor: 1.0, offset: 0.0, display_units: &[] };
    pub const KG_PER_S: UnitDef =
        UnitDef { name: "kg/s", base: BaseUnit { kg: 1, s: -1, ..B }, factor: 1.0, offset: 0.0, display_units: &[] };
    pub const KG_M2: UnitDef =
        UnitDef { name: "kg.m2", base: BaseUnit { kg: 1, m: 2, ..B }, factor: 1.0, offset: 0.0, display_units: &[] };
    pub const N: UnitDef =
        UnitDef { name: "N", base: BaseUnit { kg: 1, m: 1, s: -2, ..B }, factor: 1.0, offset: 0.0, display_units: &[] };
    pub const M_PER_S2: UnitDef =
        UnitDef { name: "m/s2", base: BaseUnit { m: 1, s: -2, ..B }, factor: 1.0, offset: 0.0, display_units: &[] };
    pub const S: UnitDef =
        UnitDef { name: "s", base: BaseUnit { s: 1, ..B }, factor: 1.0, offset: 0.0, display_units: &[] };
    pub const M: UnitDef =
        UnitDef { name: "m", base: BaseUnit { m: 1, ..B }, factor: 1.0, offset: 0.0, display_units: &[] };
    pub const ONE_PER_S: UnitDef =
        UnitDef { name: "1/s", base: BaseUnit { s: -1, ..B }, factor: 1.0, offset: 0.0, display_units: &[] };
}

/// A `<Category>` of `<LogCategories>`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LogCategory {
    pub name: &'static str,
    pub description: &'static str,
}

/// The categories the `lv-fmi2` glue logs to; [`check`] requires all three.
pub const STANDARD_LOG_CATEGORIES: &[LogCategory] = &[
    LogCategory { name: "logStatusError", description: "Errors: refused calls, invalid values, failed steps" },
    LogCategory { name: "logStatusWarning", description: "Warnings" },
    LogCategory { name: "logAll", description: "Everything, including a trace of the FMI calls" },
];

/// `<DefaultExperiment>`; `None` fields are left out.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DefaultExperiment {
    pub start_time: Option<f64>,
    pub stop_time: Option<f64>,
    pub tolerance: Option<f64>,
    pub step_size: Option<f64>,
}

/// The whole interface of one FMU.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelInfo {
    pub model_name: &'static str,
    /// File name of the binary and of the `.fmu`; a C identifier.
    pub model_identifier: &'static str,
    pub description: &'static str,
    pub author: &'static str,
    pub version: &'static str,
    pub variables: &'static [VarDef],
    /// Direct feedthrough: `(output vr, inputs it depends on)`. An output listed with `&[]`
    /// depends on no input; an output not listed is declared as depending on all of them.
    pub outputs_depend_on: &'static [(u32, &'static [u32])],
    pub default_experiment: Option<DefaultExperiment>,
    pub can_handle_variable_step: bool,
    pub can_get_and_set_fmu_state: bool,
    pub can_serialize: bool,
    /// Also write a `<ModelExchange>` element (the glue does not implement ME yet).
    pub model_exchange: bool,
    pub units: &'static [UnitDef],
    pub log_categories: &'static [LogCategory],
}

impl ModelInfo {
    /// Empty table with the project's defaults: variable step, FMU state get/set and
    /// serialization on, Co-Simulation only, the standard log categories.
    pub const DEFAULT: ModelInfo = ModelInfo {
        model_name: "",
        model_identifier: "",
        description: "",
        author: "",
        version: "0.1.0",
        variables: &[],
        outputs_depend_on: &[],
        default_experiment: None,
        can_handle_variable_step: true,
        can_get_and_set_fmu_state: true,
        can_serialize: true,
        model_exchange: false,
        units: &[],
        log_categories: STANDARD_LOG_CATEGORIES,
    };

    /// The variable with value reference `vr`.
    pub fn var(&self, vr: u32) -> Option<&'static VarDef> {
        self.variables.iter().find(|v| v.vr == vr)
    }

    /// The variable called `name`.
    pub fn var_by_name(&self, name: &str) -> Option<&'static VarDef> {
        self.variables.iter().find(|v| v.name == name)
    }

    /// 1-based position of the variable with value reference `vr` in `<ModelVariables>`.
    pub fn index_of(&self, vr: u32) -> Option<usize> {
        self.variables.iter().position(|v| v.vr == vr).map(|p| p + 1)
    }

    /// Variables of `<ModelStructure><InitialUnknowns>`, in table order (FMI 2.0 section
    /// 2.2.8): outputs with initial approx/calculated, and all calculated parameters. (States
    /// and derivatives also belong there, but Co-Simulation tables declare none.)
    pub fn initial_unknowns(&self) -> impl Iterator<Item = &'static VarDef> {
        self.variables.iter().filter(|v| {
            v.causality == Causality::CalculatedParameter
                || (v.causality == Causality::Output
                    && matches!(v.effective_initial(), Some(Initial::Approx | Initial::Calculated)))
        })
    }
}

// ---------------------------------------------------------------------------------------------
// Token
// ---------------------------------------------------------------------------------------------

/// 64-bit FNV-1a.
#[derive(Clone, Copy)]
pub struct Fnv1a(pub u64);

impl Fnv1a {
    pub const OFFSET_BASIS: u64 = 0xcbf2_9ce4_8422_2325;
    const PRIME: u64 = 0x0000_0100_0000_01b3;

    pub fn new() -> Self {
        Fnv1a(Self::OFFSET_BASIS)
    }

    pub fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(Self::PRIME);
        }
    }

    pub fn finish(self) -> u64 {
        self.0
    }
}

impl Default for Fnv1a {
    fn default() -> Self {
        Self::new()
    }
}

/// Canonical byte encoding of the table: every field, length-prefixed, in a fixed order.
fn canonical_bytes(info: &ModelInfo) -> Vec<u8> {
    struct Enc(Vec<u8>);
    impl Enc {
        fn str(&mut self, s: &str) {
            self.0.extend_from_slice(&(s.len() as u64).to_le_bytes());
            self.0.extend_from_slice(s.as_bytes());
        }
        fn ostr(&mut self, s: Option<&str>) {
            match s {
                None => self.0.push(0),
                Some(s) => {
                    self.0.push(1);
                    self.str(s);
                }
            }
        }
        fn f(&mut self, x: f64) {
            self.0.extend_from_slice(&x.to_bits().to_le_bytes());
        }
        fn of(&mut self, x: Option<f64>) {
            match x {
                None => self.0.push(0),
                Some(x) => {
                    self.0.push(1);
                    self.f(x);
                }
            }
        }
        fn u(&mut self, x: u64) {
            self.0.extend_from_slice(&x.to_le_bytes());
        }
        fn i(&mut self, x: i32) {
            self.0.extend_from_slice(&x.to_le_bytes());
        }
        fn b(&mut self, x: bool) {
            self.0.push(u8::from(x));
        }
    }
    let mut e = Enc(Vec::with_capacity(1024));
    e.str("lvfmu-model-description-v1");
    e.str(info.model_name);
    e.str(info.model_identifier);
    e.str(info.description);
    e.str(info.author);
    e.str(info.version);
    e.u(info.variables.len() as u64);
    for v in info.variables {
        e.str(v.name);
        e.u(u64::from(v.vr));
        e.str(v.ty.as_str());
        e.str(v.causality.as_str());
        e.str(v.variability.as_str());
        e.ostr(v.initial.map(Initial::as_str));
        e.of(v.start);
        e.of(v.min);
        e.of(v.max);
        e.ostr(v.unit);
        e.ostr(v.display_unit);
        e.str(v.description);
    }
    e.u(info.outputs_depend_on.len() as u64);
    for (o, deps) in info.outputs_depend_on {
        e.u(u64::from(*o));
        e.u(deps.len() as u64);
        for d in *deps {
            e.u(u64::from(*d));
        }
    }
    match &info.default_experiment {
        None => e.b(false),
        Some(d) => {
            e.b(true);
            e.of(d.start_time);
            e.of(d.stop_time);
            e.of(d.tolerance);
            e.of(d.step_size);
        }
    }
    e.b(info.can_handle_variable_step);
    e.b(info.can_get_and_set_fmu_state);
    e.b(info.can_serialize);
    e.b(info.model_exchange);
    e.u(info.units.len() as u64);
    for u in info.units {
        e.str(u.name);
        for x in [u.base.kg, u.base.m, u.base.s, u.base.a, u.base.k, u.base.mol, u.base.cd, u.base.rad] {
            e.i(x);
        }
        e.f(u.factor);
        e.f(u.offset);
        e.u(u.display_units.len() as u64);
        for d in u.display_units {
            e.str(d.name);
            e.f(d.factor);
            e.f(d.offset);
        }
    }
    e.u(info.log_categories.len() as u64);
    for c in info.log_categories {
        e.str(c.name);
        e.str(c.description);
    }
    e.0
}

/// The instantiation token (`guid`): `{xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx}` from two
/// independent 64-bit FNV-1a hashes of the canonical encoding of the whole table. Any change
/// of the table (a name, a range, a description, a unit...) changes it.
pub fn token(info: &ModelInfo) -> String {
    let bytes = canonical_bytes(info);
    let mut h1 = Fnv1a::new();
    h1.write(&bytes);
    // Second hash: another basis (the FNV-1a hash of a salt) and the bytes in reverse order.
    let mut h2 = Fnv1a::new();
    h2.write(b"lvfmu token, second half");
    for b in bytes.iter().rev() {
        h2.write(&[*b]);
    }
    let a = h1.finish();
    let b = h2.finish();
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        a >> 32,
        (a >> 16) & 0xffff,
        a & 0xffff,
        b >> 48,
        b & 0xffff_ffff_ffff
    )
}

// ---------------------------------------------------------------------------------------------
// Checks
// ---------------------------------------------------------------------------------------------

fn is_c_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    match chars.next() {
        Some(c) if c.is_ascii_alphabetic() || c == '_' => {}
        _ => return false,
    }
    chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

fn fmt_opt(x: Option<f64>) -> String {
    match x {
        Some(x) => format!("{x}"),
        None => "-".to_string(),
    }
}

/// The FMI 2.0 rules on a table; empty when the table is fine. Each message names the variable
/// (or unit, category...) concerned.
pub fn check(info: &ModelInfo) -> Vec<String> {
    let mut p = Vec::new();

    if info.model_name.is_empty() {
        p.push("modelName is empty".to_string());
    }
    if !is_c_identifier(info.model_identifier) {
        p.push(format!("modelIdentifier \"{}\" is not a C identifier ([A-Za-z_][A-Za-z0-9_]*)", info.model_identifier));
    }
    if info.variables.is_empty() {
        p.push("the table has no variable (ModelVariables needs at least one)".to_string());
    }
    if info.can_serialize && !info.can_get_and_set_fmu_state {
        p.push("canSerializeFMUstate requires canGetAndSetFMUstate".to_string());
    }

    // Units.
    for (i, u) in info.units.iter().enumerate() {
        if u.name.is_empty() {
            p.push(format!("unit #{} has an empty name", i + 1));
        }
        if info.units.iter().take(i).any(|o| o.name == u.name) {
            p.push(format!("unit \"{}\" is declared twice", u.name));
        }
        if !u.factor.is_finite() || u.factor == 0.0 || !u.offset.is_finite() {
            p.push(format!("unit \"{}\": factor must be finite and non-zero, offset finite", u.name));
        }
        for (j, d) in u.display_units.iter().enumerate() {
            if d.name.is_empty() {
                p.push(format!("unit \"{}\": display unit #{} has an empty name", u.name, j + 1));
            }
            if u.display_units.iter().take(j).any(|o| o.name == d.name) {
                p.push(format!("unit \"{}\": display unit \"{}\" is declared twice", u.name, d.name));
            }
            if !d.factor.is_finite() || d.factor == 0.0 || !d.offset.is_finite() {
                p.push(format!(
                    "unit \"{}\": display unit \"{}\" needs a finite non-zero factor and a finite offset",
                    u.name, d.name
                ));
            }
        }
    }

    // Log categories.
    for (i, c) in info.log_categories.iter().enumerate() {
        if c.name.is_empty() {
            p.push(format!("log category #{} has an empty name", i + 1));
        }
        if info.log_categories.iter().take(i).any(|o| o.name == c.name) {
            p.push(format!("log category \"{}\" is declared twice", c.name));
        }
    }
    for std in STANDARD_LOG_CATEGORIES {
        if !info.log_categories.iter().any(|c| c.name == std.name) {
            p.push(format!("log category \"{}\" is missing (the FMI glue logs to it)", std.name));
        }
    }

    // Variables.
    let mut independents = 0;
    for (i, v) in info.variables.iter().enumerate() {
        let n = v.name;
        if n.is_empty() {
            p.push(format!("variable #{} (vr {}) has an empty name", i + 1, v.vr));
        }
        if n.contains(['\r', '\n', '\t']) {
            p.push(format!("variable \"{n}\": the name contains a CR, LF or TAB character"));
        }
        if let Some(o) = info.variables.iter().take(i).find(|o| o.name == n) {
            p.push(format!("variable \"{n}\" is declared twice (vr {} and vr {})", o.vr, v.vr));
        }
        if let Some(o) = info.variables.iter().take(i).find(|o| o.vr == v.vr) {
            p.push(format!("variable \"{n}\": value reference {} is already used by \"{}\"", v.vr, o.name));
        }

        // causality × variability × initial
        match initial_rule(v.causality, v.variability) {
            InitialRule::Illegal => p.push(format!(
                "variable \"{n}\": causality=\"{}\" with variability=\"{}\" is not allowed by FMI 2.0",
                v.causality.as_str(),
                v.variability.as_str()
            )),
            InitialRule::NotAllowed => {
                if let Some(ini) = v.initial {
                    p.push(format!(
                        "variable \"{n}\": a variable with causality=\"{}\" must not have initial (got \"{}\")",
                        v.causality.as_str(),
                        ini.as_str()
                    ));
                }
            }
            InitialRule::Allowed { allowed, .. } => {
                if let Some(ini) = v.initial {
                    if !allowed.contains(&ini) {
                        let names: Vec<&str> = allowed.iter().map(|a| a.as_str()).collect();
                        p.push(format!(
                            "variable \"{n}\": initial=\"{}\" is not allowed for causality=\"{}\", variability=\"{}\" (allowed: {})",
                            ini.as_str(),
                            v.causality.as_str(),
                            v.variability.as_str(),
                            names.join(", ")
                        ));
                    }
                }
            }
        }
        if v.ty != VarType::Real && v.variability == Variability::Continuous {
            p.push(format!(
                "variable \"{n}\": a {} variable cannot be continuous (use discrete, fixed, tunable or constant)",
                v.ty.as_str()
            ));
        }
        if v.causality == Causality::Independent {
            independents += 1;
            if v.ty != VarType::Real {
                p.push(format!("variable \"{n}\": the independent variable must be Real"));
            }
        }

        // start value required / forbidden
        if v.start.is_none() && v.start_required() {
            p.push(format!(
                "variable \"{n}\": a start value is required (causality=\"{}\", variability=\"{}\", initial=\"{}\")",
                v.causality.as_str(),
                v.variability.as_str(),
                v.effective_initial().map_or("none", Initial::as_str)
            ));
        }
        if v.start.is_some() && v.start_forbidden() {
            p.push(format!(
                "variable \"{n}\": must not have a start value (causality=\"{}\", initial=\"{}\")",
                v.causality.as_str(),
                v.effective_initial().map_or("none", Initial::as_str)
            ));
        }

        // numbers
        for (what, x) in [("start", v.start), ("min", v.min), ("max", v.max)] {
            if let Some(x) = x {
                if !x.is_finite() {
                    p.push(format!("variable \"{n}\": {what} = {x} is not finite"));
                }
                match v.ty {
                    VarType::Real => {}
                    VarType::Integer => {
                        if x.fract() != 0.0 || x < f64::from(i32::MIN) || x > f64::from(i32::MAX) {
                            p.push(format!("variable \"{n}\": {what} = {x} is not a 32-bit integer"));
                        }
                    }
                    VarType::Boolean => {
                        if what != "start" {
                            p.push(format!("variable \"{n}\": a Boolean variable has no {what}"));
                        } else if x != 0.0 && x != 1.0 {
                            p.push(format!("variable \"{n}\": Boolean start must be 0 or 1 (got {x})"));
                        }
                    }
                }
            }
        }
        if let (Some(lo), Some(hi)) = (v.min, v.max) {
            if lo > hi {
                p.push(format!("variable \"{n}\": min = {lo} is greater than max = {hi}"));
            }
        }
        if let Some(s) = v.start {
            if v.min.is_some_and(|lo| s < lo) || v.max.is_some_and(|hi| s > hi) {
                p.push(format!(
                    "variable \"{n}\": start = {s} is outside [min, max] = [{}, {}]",
                    fmt_opt(v.min),
                    fmt_opt(v.max)
                ));
            }
        }

        // units
        if v.ty != VarType::Real && (v.unit.is_some() || v.display_unit.is_some()) {
            p.push(format!("variable \"{n}\": only Real variables have a unit"));
        }
        match (v.unit, v.display_unit) {
            (None, Some(d)) => {
                p.push(format!("variable \"{n}\": displayUnit \"{d}\" given without a unit"));
            }
            (Some(u), d) => match info.units.iter().find(|x| x.name == u) {
                None => p.push(format!("variable \"{n}\": unit \"{u}\" is not declared in the unit definitions")),
                Some(ud) => {
                    if let Some(d) = d {
                        if !ud.display_units.iter().any(|x| x.name == d) {
                            let names: Vec<&str> = ud.display_units.iter().map(|x| x.name).collect();
                            p.push(format!(
                                "variable \"{n}\": displayUnit \"{d}\" is not a display unit of \"{u}\" (declared: {})",
                                if names.is_empty() { "none".to_string() } else { names.join(", ") }
                            ));
                        }
                    }
                }
            },
            (None, None) => {}
        }
    }
    if independents > 1 {
        p.push(format!("{independents} variables have causality=\"independent\"; at most one may"));
    }

    // Model structure.
    for (i, (o, deps)) in info.outputs_depend_on.iter().enumerate() {
        match info.var(*o) {
            None => p.push(format!("outputs_depend_on: vr {o} is not a variable of the table")),
            Some(ov) => {
                if ov.causality != Causality::Output {
                    p.push(format!(
                        "outputs_depend_on: \"{}\" (vr {o}) is not an output (causality=\"{}\")",
                        ov.name,
                        ov.causality.as_str()
                    ));
                }
                if info.outputs_depend_on.iter().take(i).any(|(x, _)| x == o) {
                    p.push(format!("outputs_depend_on: output \"{}\" is listed twice", ov.name));
                }
                for (j, d) in deps.iter().enumerate() {
                    match info.var(*d) {
                        None => p.push(format!(
                            "outputs_depend_on: output \"{}\" depends on vr {d}, which is not a variable of the table",
                            ov.name
                        )),
                        Some(dv) => {
                            if dv.causality != Causality::Input {
                                p.push(format!(
                                    "outputs_depend_on: output \"{}\" depends on \"{}\", which is not an input (causality=\"{}\")",
                                    ov.name,
                                    dv.name,
                                    dv.causality.as_str()
                                ));
                            }
                            if deps.iter().take(j).any(|x| x == d) {
                                p.push(format!(
                                    "outputs_depend_on: output \"{}\" lists \"{}\" twice",
                                    ov.name, dv.name
                                ));
                            }
                        }
                    }
                }
            }
        }
    }

    if let Some(d) = &info.default_experiment {
        for (what, x) in [
            ("startTime", d.start_time),
            ("stopTime", d.stop_time),
            ("tolerance", d.tolerance),
            ("stepSize", d.step_size),
        ] {
            if let Some(x) = x {
                if !x.is_finite() {
                    p.push(format!("DefaultExperiment: {what} = {x} is not finite"));
                }
            }
        }
        if let (Some(a), Some(b)) = (d.start_time, d.stop_time) {
            if b <= a {
                p.push(format!("DefaultExperiment: stopTime = {b} is not after startTime = {a}"));
            }
        }
        if d.tolerance.is_some_and(|t| t <= 0.0) {
            p.push("DefaultExperiment: tolerance must be > 0".to_string());
        }
        if d.step_size.is_some_and(|t| t <= 0.0) {
            p.push("DefaultExperiment: stepSize must be > 0".to_string());
        }
    }
    p
}
