//! Units: `<UnitDefinitions>` entries and the ready-made units used by the project's FMUs
//! (angles displayable in degrees).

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
pub const KG_M2_PER_S: UnitDef = UnitDef {
    name: "kg.m2/s",
    base: BaseUnit { kg: 1, m: 2, s: -1, ..B },
    factor: 1.0,
    offset: 0.0,
    display_units: &[],
};
pub const PER_S2: UnitDef =
    UnitDef { name: "1/s2", base: BaseUnit { s: -2, ..B }, factor: 1.0, offset: 0.0, display_units: &[] };
