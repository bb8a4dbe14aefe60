//! Declare each variable once: [`variables!`](crate::variables) and the constructors it calls.
//!
//! One entry per variable gives its name (the Rust identifier *is* the FMI name), value
//! reference, Rust type (f64 → Real, i32 → Integer, bool → Boolean), kind (the constructor:
//! causality and variability), start value, description, and, through builder methods of
//! [`VarDef`], its unit, display unit, range and [`Rule`](lv_model_description::Rule). From
//! the entries the macro generates:
//! - `pub mod vr`: one `u32` constant per variable, the upper-cased name (`theta` → `vr::THETA`;
//!   write `g [G_ACC]` to choose another constant name), and `pub mod names` with the names;
//! - the table function (`fn variables() -> &'static [VarDef]`, built once in a `OnceLock`, so
//!   start values and descriptions may be computed at run time; the block after `fn name()`
//!   runs first and may define what the entries use);
//! - for each section but `independent`, a struct with one field per variable: `read(&values)`
//!   for inputs and parameters (each value checked against its table entry, so an error names
//!   the variable and says what is allowed), `write(&self, &mut values)` for outputs and
//!   calculated parameters.
//!
//! Sections come in this order, each optional: `independent`, `inputs`, `outputs`, `locals`,
//! `parameters`, `calculated`; the table keeps the order of the entries. The constructor of an
//! entry must belong to its section (a compile error otherwise): `independent(description)`,
//! `input(start, description)`, `output(description)`, `local(description)` or `derivative(state vr, description)` (a
//! continuous state's derivative: Model Exchange), `tunable(start, description)` or
//! `fixed(start, description)`, `calculated(description)`. A description is a `&'static str`
//! or a `String` (then leaked: tables are built once).
//!
//! **Shared declarations.** A variable that several FMUs have (the plant's parameters in the
//! plant and in the closed loop) is declared once, as a function returning a [`Shared`], and
//! each FMU's entry is `name: type = vr => shared(module)` or `shared(module, args…)`: it calls
//! `module::name(name, vr, args…)` (the function's name is the variable's name). The entry
//! compiles only in the section of the function's return type (`Shared<parameters::Parameter>`
//! among the parameters); the builder methods may follow it as after any constructor.
//!
//! ```
//! lv_fmu_core::variables! {
//!     /// The table of the demo FMU.
//!     pub fn variables() {
//!         let k0 = 2.0; // e.g. from a computed design
//!     }
//!     independent {
//!         time: f64 = 0 => independent("Simulation time").unit("s"),
//!     }
//!     inputs Inputs {
//!         u: f64 = 1 => input(0.0, "Input u").unit("rad").display("deg"),
//!     }
//!     outputs Outputs {
//!         y: f64 = 2 => output("y = k·u").unit("rad"),
//!     }
//!     parameters Params {
//!         k: f64 = 3 => tunable(k0, format!("Gain, > 0; default {k0}")).check(|x| x > 0.0, "{name} > 0"),
//!         n [STEPS]: i32 = 4 => fixed(1.0, "Sub-steps").range(1.0, 100.0),
//!     }
//! }
//! use lv_fmu_core::lv_model_description::units;
//! use lv_fmu_core::{ModelInfo, Values};
//! static INFO: std::sync::OnceLock<ModelInfo> = std::sync::OnceLock::new();
//! let info = INFO.get_or_init(|| ModelInfo {
//!     model_name: "demo", model_identifier: "demo", variables: variables(),
//!     units: &[units::RAD, units::S], outputs_depend_on: &[(vr::Y, &[vr::U])], ..ModelInfo::DEFAULT
//! });
//! assert!(lv_fmu_core::lv_model_description::check(info).is_empty());
//! assert_eq!((vr::K, vr::STEPS, names::K), (3, 4, "k"));
//! let mut v = Values::start(info);
//! let p = Params::read(&v).unwrap();
//! assert_eq!((p.k, p.n), (2.0, 1));
//! Outputs { y: p.k * Inputs::read(&v).unwrap().u }.write(&mut v).unwrap();
//! v.set_real(vr::K, -1.0).unwrap();
//! let e = Params::read(&v).unwrap_err().to_string();
//! assert_eq!(e, "parameter `k` = -1 is not allowed: expected k > 0");
//! ```

//!
//! A shared declaration (in practice in a crate both FMUs depend on), used by two tables:
//!
//! ```
//! mod decl {
//!     use lv_fmu_core::variables::parameters::{fixed, Parameter};
//!     use lv_fmu_core::variables::Shared;
//!     /// The gain k; `what` is the part the FMUs word differently.
//!     pub fn k(name: &'static str, vr: u32, what: &str) -> Shared<Parameter> {
//!         Shared::new(fixed(name, vr, 2.0, format!("Gain {what}, > 0")).check(|x| x > 0.0, "{name} > 0"))
//!     }
//! }
//! mod a {
//!     lv_fmu_core::variables! {
//!         pub fn variables() {}
//!         parameters Params {
//!             k: f64 = 3 => shared(super::decl, "of a"),
//!         }
//!     }
//! }
//! mod b {
//!     lv_fmu_core::variables! {
//!         pub fn variables() {}
//!         parameters Params {
//!             n: i32 = 1 => fixed(1.0, "Sub-steps"),
//!             k: f64 = 3 => shared(super::decl, "of b").unit("1/s"),
//!         }
//!     }
//! }
//! fn main() {
//!     let (ka, kb) = (&a::variables()[0], &b::variables()[1]);
//!     assert_eq!((ka.name, ka.vr, ka.start, ka.description), ("k", 3, Some(2.0), "Gain of a, > 0"));
//!     assert_eq!((kb.name, kb.rule, kb.unit), ("k", ka.rule, Some("1/s")));
//!     assert_eq!(a::Params { k: 1.0 }.k, b::Params { n: 1, k: 1.0 }.k);
//! }
//! ```
//!
//! A constructor outside its section does not compile (here an output among the inputs):
//!
//! ```compile_fail
//! lv_fmu_core::variables! {
//!     fn variables() {}
//!     inputs Inputs {
//!         y: f64 = 1 => output("y"),
//!     }
//! }
//! ```
//!
//! Nor does a shared declaration outside its section (here a parameter among the outputs):
//!
//! ```compile_fail
//! mod decl {
//!     use lv_fmu_core::variables::{parameters::{fixed, Parameter}, Shared};
//!     pub fn k(name: &'static str, vr: u32) -> Shared<Parameter> {
//!         Shared::new(fixed(name, vr, 2.0, "Gain"))
//!     }
//! }
//! lv_fmu_core::variables! {
//!     fn variables() {}
//!     outputs Outputs {
//!         k: f64 = 1 => shared(decl),
//!     }
//! }
//! fn main() {
//!     let _ = variables();
//! }
//! ```

use lv_model_description::{leak_str, VarDef};
use std::marker::PhantomData;

/// A description: `&'static str`, or a `String` built at run time (leaked: tables are built
/// once).
pub trait Text {
    fn into_static(self) -> &'static str;
}

impl Text for &'static str {
    fn into_static(self) -> &'static str {
        self
    }
}

impl Text for String {
    fn into_static(self) -> &'static str {
        leak_str(self)
    }
}

/// A variable declared once for the tables of several FMUs, for the section `S` (the marker
/// type of a section module: [`independent::Independent`], [`inputs::Input`],
/// [`outputs::Output`], [`locals::Local`], [`parameters::Parameter`],
/// [`calculated::Calculated`]).
///
/// A `shared(module, args…)` entry named `x` calls `module::x(name, vr, args…)`, a function
/// returning `Shared<S>`: the function's name is the variable's name, the entry gives its value
/// reference and type, and the entry compiles only in the section `S` of the function's
/// signature. The function builds the whole [`VarDef`] (start, unit, range, rule, description)
/// with the section's constructors; a legitimate difference between the FMUs is one of its
/// arguments.
#[derive(Debug, Clone, PartialEq)]
pub struct Shared<S> {
    def: VarDef,
    section: PhantomData<fn() -> S>,
}

impl<S> Shared<S> {
    /// The declaration `def`, for the section named by the return type (e.g.
    /// `Shared<parameters::Parameter>`): built with that section's constructors.
    pub fn new(def: VarDef) -> Self {
        Shared { def, section: PhantomData }
    }

    /// The declaration (what a `shared` entry puts in the table).
    pub fn def(self) -> VarDef {
        self.def
    }
}

/// Constructors allowed in the `independent` section.
pub mod independent {
    use super::{Shared, Text, VarDef};
    /// The marker of the `independent` section for [`Shared`] declarations.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub enum Independent {}
    /// A declaration shared by several FMUs (the `shared(module, …)` entry).
    pub fn shared(decl: Shared<Independent>) -> VarDef {
        decl.def()
    }
    pub fn independent(name: &'static str, vr: u32, description: impl Text) -> VarDef {
        VarDef::independent(name, vr, description.into_static())
    }
}

/// Constructors allowed in the `inputs` section.
pub mod inputs {
    use super::{Shared, Text, VarDef};
    /// The marker of the `inputs` section for [`Shared`] declarations.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub enum Input {}
    /// A declaration shared by several FMUs (the `shared(module, …)` entry).
    pub fn shared(decl: Shared<Input>) -> VarDef {
        decl.def()
    }
    pub fn input(name: &'static str, vr: u32, start: f64, description: impl Text) -> VarDef {
        VarDef::input(name, vr, start, description.into_static())
    }
}

/// Constructors allowed in the `outputs` section.
pub mod outputs {
    use super::{Shared, Text, VarDef};
    /// The marker of the `outputs` section for [`Shared`] declarations.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub enum Output {}
    /// A declaration shared by several FMUs (the `shared(module, …)` entry).
    pub fn shared(decl: Shared<Output>) -> VarDef {
        decl.def()
    }
    pub fn output(name: &'static str, vr: u32, description: impl Text) -> VarDef {
        VarDef::output(name, vr, description.into_static())
    }
}

/// Constructors allowed in the `locals` section: continuous locals computed by the model, and
/// derivatives of continuous states (Model Exchange).
pub mod locals {
    use super::{Shared, Text, VarDef};
    /// The marker of the `locals` section for [`Shared`] declarations.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub enum Local {}
    /// A declaration shared by several FMUs (the `shared(module, …)` entry).
    pub fn shared(decl: Shared<Local>) -> VarDef {
        decl.def()
    }
    pub fn local(name: &'static str, vr: u32, description: impl Text) -> VarDef {
        VarDef::local(name, vr, description.into_static())
    }
    /// The time derivative of the state with value reference `state`.
    pub fn derivative(name: &'static str, vr: u32, state: u32, description: impl Text) -> VarDef {
        VarDef::derivative(name, vr, state, description.into_static())
    }
}

/// Constructors allowed in the `parameters` section.
pub mod parameters {
    use super::{Shared, Text, VarDef};
    /// The marker of the `parameters` section for [`Shared`] declarations.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub enum Parameter {}
    /// A declaration shared by several FMUs (the `shared(module, …)` entry).
    pub fn shared(decl: Shared<Parameter>) -> VarDef {
        decl.def()
    }
    pub fn tunable(name: &'static str, vr: u32, start: f64, description: impl Text) -> VarDef {
        VarDef::tunable(name, vr, start, description.into_static())
    }
    pub fn fixed(name: &'static str, vr: u32, start: f64, description: impl Text) -> VarDef {
        VarDef::fixed(name, vr, start, description.into_static())
    }
}

/// Constructors allowed in the `calculated` section.
pub mod calculated {
    use super::{Shared, Text, VarDef};
    /// The marker of the `calculated` section for [`Shared`] declarations.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub enum Calculated {}
    /// A declaration shared by several FMUs (the `shared(module, …)` entry).
    pub fn shared(decl: Shared<Calculated>) -> VarDef {
        decl.def()
    }
    pub fn calculated(name: &'static str, vr: u32, description: impl Text) -> VarDef {
        VarDef::calculated(name, vr, description.into_static())
    }
}

/// Declares the variables of an FMU once; see the [module documentation](crate::variables).
#[macro_export]
macro_rules! variables {
    (
        $(#[$tmeta:meta])*
        $tvis:vis fn $table:ident() { $($prelude:tt)* }
        $( independent { $($ind:tt)* } )?
        $( inputs $Inputs:ident { $($inp:tt)* } )?
        $( outputs $Outputs:ident { $($out:tt)* } )?
        $( locals $Locals:ident { $($loc:tt)* } )?
        $( parameters $Params:ident { $($par:tt)* } )?
        $( calculated $Calc:ident { $($cal:tt)* } )?
    ) => {
        /// Value references (generated by `lv_fmu_core::variables!` from the variable table).
        pub mod vr {
            $( $crate::__lv_variables!(@consts vr; $($ind)*); )?
            $( $crate::__lv_variables!(@consts vr; $($inp)*); )?
            $( $crate::__lv_variables!(@consts vr; $($out)*); )?
            $( $crate::__lv_variables!(@consts vr; $($loc)*); )?
            $( $crate::__lv_variables!(@consts vr; $($par)*); )?
            $( $crate::__lv_variables!(@consts vr; $($cal)*); )?
        }

        /// Variable names, by the constant names of [`vr`] (generated by `lv_fmu_core::variables!`).
        pub mod names {
            $( $crate::__lv_variables!(@consts names; $($ind)*); )?
            $( $crate::__lv_variables!(@consts names; $($inp)*); )?
            $( $crate::__lv_variables!(@consts names; $($out)*); )?
            $( $crate::__lv_variables!(@consts names; $($loc)*); )?
            $( $crate::__lv_variables!(@consts names; $($par)*); )?
            $( $crate::__lv_variables!(@consts names; $($cal)*); )?
        }

        $(#[$tmeta])*
        $tvis fn $table() -> &'static [$crate::lv_model_description::VarDef] {
            static TABLE: ::std::sync::OnceLock<&'static [$crate::lv_model_description::VarDef]> =
                ::std::sync::OnceLock::new();
            TABLE.get_or_init(|| {
                $($prelude)*
                let mut table = ::std::vec::Vec::new();
                $( table.extend($crate::__lv_variables!(@defs independent; $($ind)*)); )?
                $( table.extend($crate::__lv_variables!(@defs inputs; $($inp)*)); )?
                $( table.extend($crate::__lv_variables!(@defs outputs; $($out)*)); )?
                $( table.extend($crate::__lv_variables!(@defs locals; $($loc)*)); )?
                $( table.extend($crate::__lv_variables!(@defs parameters; $($par)*)); )?
                $( table.extend($crate::__lv_variables!(@defs calculated; $($cal)*)); )?
                ::std::boxed::Box::leak(table.into_boxed_slice())
            })
        }

        $( $crate::__lv_variables!(@read $Inputs, "The inputs"; $($inp)*); )?
        $( $crate::__lv_variables!(@write $Outputs, "The outputs"; $($out)*); )?
        $( $crate::__lv_variables!(@write $Locals, "The local variables"; $($loc)*); )?
        $( $crate::__lv_variables!(@read $Params, "The parameters"; $($par)*); )?
        $( $crate::__lv_variables!(@write $Calc, "The calculated parameters"; $($cal)*); )?
    };
}

/// The parts of [`variables!`](crate::variables) (not public API).
#[doc(hidden)]
#[macro_export]
macro_rules! __lv_variables {
    // One constant per entry, in `mod vr` (u32) or `mod names` (&str).
    (@consts $what:ident; $(
        $(#[$m:meta])* $field:ident $([$k:ident])? : $rty:ty = $vr:literal
        => $kind:ident ( $($arg:tt)* ) $(. $meth:ident ( $($marg:expr),* $(,)? ))*
    ),* $(,)?) => {
        $( $crate::__lv_variables!(@const $what; $(#[$m])* $field $([$k])? = $vr); )*
    };
    (@const vr; $(#[$m:meta])* $field:ident [$k:ident] = $vr:literal) => {
        $(#[$m])*
        pub const $k: u32 = $vr;
    };
    (@const vr; $(#[$m:meta])* $field:ident = $vr:literal) => {
        $crate::pastey::paste! {
            $(#[$m])*
            pub const [<$field:upper>]: u32 = $vr;
        }
    };
    (@const names; $(#[$m:meta])* $field:ident [$k:ident] = $vr:literal) => {
        pub const $k: &str = stringify!($field);
    };
    (@const names; $(#[$m:meta])* $field:ident = $vr:literal) => {
        $crate::pastey::paste! {
            pub const [<$field:upper>]: &str = stringify!($field);
        }
    };

    // The table entries of a section, as an array.
    (@defs $section:ident; $(
        $(#[$m:meta])* $field:ident $([$k:ident])? : $rty:ty = $vr:literal
        => $kind:ident ( $($arg:tt)* ) $(. $meth:ident ( $($marg:expr),* $(,)? ))*
    ),* $(,)?) => {
        [$(
            $crate::__lv_variables!(@def $section, $field, $vr, $kind, ($($arg)*))
                .of_type(<$rty as $crate::Scalar>::TYPE)
                $(.$meth($($marg),*))*
        ),*]
    };
    // A declaration shared by several FMUs: the function `$field` of the module `$m`, with the
    // name and value reference of the entry and the entry's arguments.
    (@def $section:ident, $field:ident, $vr:literal, shared, ($($m:ident)::+ $(, $a:expr)* $(,)?)) => {
        $crate::variables::$section::shared($($m)::+ :: $field(stringify!($field), $vr $(, $a)*))
    };
    (@def $section:ident, $field:ident, $vr:literal, $kind:ident, ($($arg:tt)*)) => {
        $crate::variables::$section::$kind(stringify!($field), $vr, $($arg)*)
    };

    // A struct of the values a model reads (inputs, parameters).
    (@read $Name:ident, $what:literal; $(
        $(#[$m:meta])* $field:ident $([$k:ident])? : $rty:ty = $vr:literal
        => $kind:ident ( $($arg:tt)* ) $(. $meth:ident ( $($marg:expr),* $(,)? ))*
    ),* $(,)?) => {
        #[doc = concat!($what, " of the model, one field per variable (generated by `lv_fmu_core::variables!`).")]
        #[allow(non_snake_case)]
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub struct $Name {
            $( $(#[$m])* pub $field: $rty, )*
        }

        impl $Name {
            /// Reads every field from `values` in declaration order, each checked against its
            /// table entry (finite, and its rule): the first refused value is the error.
            pub fn read(values: &$crate::Values) -> ::std::result::Result<Self, $crate::ModelError> {
                ::std::result::Result::Ok($Name { $( $field: values.read_checked::<$rty>($vr)?, )* })
            }
        }
    };

    // A struct of the values a model writes (outputs, calculated parameters).
    (@write $Name:ident, $what:literal; $(
        $(#[$m:meta])* $field:ident $([$k:ident])? : $rty:ty = $vr:literal
        => $kind:ident ( $($arg:tt)* ) $(. $meth:ident ( $($marg:expr),* $(,)? ))*
    ),* $(,)?) => {
        #[doc = concat!($what, " of the model, one field per variable (generated by `lv_fmu_core::variables!`).")]
        #[allow(non_snake_case)]
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub struct $Name {
            $( $(#[$m])* pub $field: $rty, )*
        }

        impl $Name {
            /// Writes every field into `values`, in declaration order.
            pub fn write(&self, values: &mut $crate::Values) -> ::std::result::Result<(), $crate::ModelError> {
                $( values.write::<$rty>($vr, self.$field)?; )*
                ::std::result::Result::Ok(())
            }

            /// Reads every field back from `values` in declaration order, each checked against
            /// its table entry (finite, and its rule): what [`Self::write`] stored, or the error
            /// that names the first value a restored FMU state got wrong.
            #[allow(dead_code)]
            pub fn read(values: &$crate::Values) -> ::std::result::Result<Self, $crate::ModelError> {
                ::std::result::Result::Ok($Name { $( $field: values.read_checked::<$rty>($vr)?, )* })
            }

            /// Whether every field of `self` and `other` is the same value bit for bit (so that
            /// writing one over the other changes nothing, not even the sign of a zero).
            #[allow(dead_code)]
            pub fn same_bits(&self, other: &Self) -> bool {
                true $( && $crate::Scalar::to_f64(self.$field).to_bits() == $crate::Scalar::to_f64(other.$field).to_bits() )*
            }
        }
    };
}
