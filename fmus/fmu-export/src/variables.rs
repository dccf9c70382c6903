//! Variable declarations: what a model exposes, written once and used for the FMI 2.0 and
//! FMI 3.0 getters/setters, for range and NaN checks, and for modelDescription.xml.
//!
//! A model lists its variables as a `static` table of [`Variable`]s whose accessors are plain
//! function pointers into the model struct, so the model never sees a raw pointer and the
//! export layer never needs to know the model's fields.

// Causality, variability and initial are the FMI vocabulary shared with the master's
// importer: one definition, one spelling (crate `fmi-schema`).
pub use fmi_schema::{Causality, Initial, Variability};

/// An enumeration type, emitted under `<TypeDefinitions>`.
#[derive(Debug)]
pub struct EnumType {
    pub name: &'static str,
    pub description: &'static str,
    /// `(item name, value, description)`; values are 1-based by convention.
    pub items: &'static [(&'static str, i32, &'static str)],
}

impl EnumType {
    pub fn contains(&self, value: i32) -> bool {
        self.items.iter().any(|(_, v, _)| *v == value)
    }
}

/// A Rust enum offered as an FMI enumeration: its [`EnumType`] and the variant behind each
/// item, in the same order. The model stores the enum itself (no `i32` with a fallback);
/// the variable's getter is `|m| ITEMS.value_of(m.field)` and its setter
/// `|m, v| if let Some(x) = ITEMS.from_value(v) { m.field = x }` — the export layer refuses
/// a value that is not an item before the setter runs, so `from_value` is always `Some`
/// there.
pub struct EnumItems<T: 'static> {
    pub ty: EnumType,
    /// `variants[i]` is the item `ty.items[i]`.
    pub variants: &'static [T],
}

impl<T: Copy + PartialEq + 'static> EnumItems<T> {
    /// The FMI value of a variant (0, which no item uses, for a variant missing from the
    /// table — a table error the modelDescription test would show as an invalid start).
    pub fn value_of(&self, variant: T) -> i32 {
        self.variants
            .iter()
            .position(|v| *v == variant)
            .map_or(0, |i| self.ty.items[i].1)
    }

    /// The variant of an FMI value, `None` if no item has it.
    pub fn from_value(&self, value: i32) -> Option<T> {
        self.ty
            .items
            .iter()
            .position(|(_, v, _)| *v == value)
            .and_then(|i| self.variants.get(i).copied())
    }
}

/// How a variable's value is read from and written to the model.
pub enum Access<M: 'static> {
    Float64 {
        get: fn(&M) -> f64,
        set: Option<fn(&mut M, f64)>,
    },
    Int32 {
        get: fn(&M) -> i32,
        set: Option<fn(&mut M, i32)>,
    },
    Boolean {
        get: fn(&M) -> bool,
        set: Option<fn(&mut M, bool)>,
    },
    String {
        get: for<'a> fn(&'a M) -> &'a str,
        set: Option<fn(&mut M, &str)>,
    },
    Enumeration {
        ty: &'static EnumType,
        get: fn(&M) -> i32,
        set: Option<fn(&mut M, i32)>,
    },
}

// Manual impls: a derive would demand `M: Clone`, but only function pointers are copied.
impl<M: 'static> Clone for Access<M> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<M: 'static> Copy for Access<M> {}

/// The FMI base type of a variable, as the getters/setters see it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VarType {
    Float64,
    Int32,
    Boolean,
    String,
    Enumeration,
}

impl VarType {
    /// Element name in an FMI 2.0 `<ScalarVariable>`.
    pub fn fmi2_name(self) -> &'static str {
        match self {
            VarType::Float64 => "Real",
            VarType::Int32 => "Integer",
            VarType::Boolean => "Boolean",
            VarType::String => "String",
            VarType::Enumeration => "Enumeration",
        }
    }
    /// Element name of an FMI 3.0 variable.
    pub fn fmi3_name(self) -> &'static str {
        match self {
            VarType::Float64 => "Float64",
            VarType::Int32 => "Int32",
            VarType::Boolean => "Boolean",
            VarType::String => "String",
            VarType::Enumeration => "Enumeration",
        }
    }
}

/// One model variable.
pub struct Variable<M: 'static> {
    pub name: &'static str,
    pub vr: u32,
    pub causality: Causality,
    pub variability: Variability,
    /// `None`: the default the standard gives for this causality/variability.
    pub initial: Option<Initial>,
    pub description: &'static str,
    pub unit: Option<&'static str>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    /// For outputs: value references of the inputs this output depends on directly
    /// (direct feedthrough). Empty: depends on no input.
    pub depends_on: &'static [u32],
    pub access: Access<M>,
}

impl<M: 'static> Clone for Variable<M> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<M: 'static> Copy for Variable<M> {}

impl<M: 'static> Variable<M> {
    const fn new(name: &'static str, vr: u32, access: Access<M>) -> Self {
        Variable {
            name,
            vr,
            causality: Causality::Local,
            variability: Variability::Continuous,
            initial: None,
            description: "",
            unit: None,
            min: None,
            max: None,
            depends_on: &[],
            access,
        }
    }

    /// A Float64 (FMI 2.0 `Real`) variable read with `get`.
    pub const fn float64(name: &'static str, vr: u32, get: fn(&M) -> f64) -> Self {
        Self::new(name, vr, Access::Float64 { get, set: None })
    }
    pub const fn int32(name: &'static str, vr: u32, get: fn(&M) -> i32) -> Self {
        Self::new(name, vr, Access::Int32 { get, set: None })
    }
    pub const fn boolean(name: &'static str, vr: u32, get: fn(&M) -> bool) -> Self {
        Self::new(name, vr, Access::Boolean { get, set: None })
    }
    pub const fn string(name: &'static str, vr: u32, get: for<'a> fn(&'a M) -> &'a str) -> Self {
        Self::new(name, vr, Access::String { get, set: None })
    }
    pub const fn enumeration(
        name: &'static str,
        vr: u32,
        ty: &'static EnumType,
        get: fn(&M) -> i32,
    ) -> Self {
        Self::new(name, vr, Access::Enumeration { ty, get, set: None })
    }

    /// Attach a Float64 setter (panics at compile time of the table if the types differ,
    /// because the table is a `static` evaluated in const context).
    pub const fn set_f64(mut self, set: fn(&mut M, f64)) -> Self {
        match self.access {
            Access::Float64 { get, .. } => {
                self.access = Access::Float64 {
                    get,
                    set: Some(set),
                }
            }
            _ => panic!("set_f64 on a variable that is not Float64"),
        }
        self
    }
    pub const fn set_i32(mut self, set: fn(&mut M, i32)) -> Self {
        match self.access {
            Access::Int32 { get, .. } => {
                self.access = Access::Int32 {
                    get,
                    set: Some(set),
                }
            }
            Access::Enumeration { ty, get, .. } => {
                self.access = Access::Enumeration {
                    ty,
                    get,
                    set: Some(set),
                }
            }
            _ => panic!("set_i32 on a variable that is not Int32 or Enumeration"),
        }
        self
    }
    pub const fn set_bool(mut self, set: fn(&mut M, bool)) -> Self {
        match self.access {
            Access::Boolean { get, .. } => {
                self.access = Access::Boolean {
                    get,
                    set: Some(set),
                }
            }
            _ => panic!("set_bool on a variable that is not Boolean"),
        }
        self
    }
    pub const fn set_str(mut self, set: fn(&mut M, &str)) -> Self {
        match self.access {
            Access::String { get, .. } => {
                self.access = Access::String {
                    get,
                    set: Some(set),
                }
            }
            _ => panic!("set_str on a variable that is not String"),
        }
        self
    }

    /// A fixed parameter (settable before initialization ends).
    pub const fn parameter(mut self) -> Self {
        self.causality = Causality::Parameter;
        self.variability = Variability::Fixed;
        self
    }
    /// A tunable parameter (also settable between steps).
    pub const fn tunable(mut self) -> Self {
        self.causality = Causality::Parameter;
        self.variability = Variability::Tunable;
        self
    }
    pub const fn input(mut self) -> Self {
        self.causality = Causality::Input;
        self
    }
    /// An output; list the inputs it depends on directly with [`Variable::depends_on`].
    pub const fn output(mut self) -> Self {
        self.causality = Causality::Output;
        self
    }
    pub const fn discrete(mut self) -> Self {
        self.variability = Variability::Discrete;
        self
    }
    /// The variable's unit; `""` means dimensionless (no unit attribute).
    pub const fn unit(mut self, unit: &'static str) -> Self {
        self.unit = if unit.is_empty() { None } else { Some(unit) };
        self
    }
    pub const fn describe(mut self, description: &'static str) -> Self {
        self.description = description;
        self
    }
    pub const fn min(mut self, min: f64) -> Self {
        self.min = Some(min);
        self
    }
    pub const fn max(mut self, max: f64) -> Self {
        self.max = Some(max);
        self
    }
    pub const fn range(self, min: f64, max: f64) -> Self {
        self.min(min).max(max)
    }
    /// The declared range of an Int32 (or Enumeration) variable; the modelDescription writes
    /// it as integers, as the FMI schemas require (`xs:int`). Every `i32` is exact in `f64`.
    pub const fn int_range(self, min: i32, max: i32) -> Self {
        self.min(min as f64).max(max as f64)
    }
    pub const fn depends_on(mut self, inputs: &'static [u32]) -> Self {
        self.depends_on = inputs;
        self
    }

    pub fn var_type(&self) -> VarType {
        match self.access {
            Access::Float64 { .. } => VarType::Float64,
            Access::Int32 { .. } => VarType::Int32,
            Access::Boolean { .. } => VarType::Boolean,
            Access::String { .. } => VarType::String,
            Access::Enumeration { .. } => VarType::Enumeration,
        }
    }

    /// The `initial` attribute in force (explicit, or the standard's default).
    pub fn effective_initial(&self) -> Option<Initial> {
        if self.initial.is_some() {
            return self.initial;
        }
        self.causality.default_initial()
    }

    /// Whether the XML carries a start value for this variable.
    pub fn has_start(&self) -> bool {
        matches!(
            self.effective_initial(),
            Some(Initial::Exact) | Some(Initial::Approx)
        ) || self.variability == Variability::Constant
    }

    /// Whether this variable is one the host sets.
    pub fn is_settable(&self) -> bool {
        match &self.access {
            Access::Float64 { set, .. } => set.is_some(),
            Access::Int32 { set, .. } => set.is_some(),
            Access::Boolean { set, .. } => set.is_some(),
            Access::String { set, .. } => set.is_some(),
            Access::Enumeration { set, .. } => set.is_some(),
        }
    }
}

/// A unit known to the export layer: its SI base-unit exponents and optional display unit,
/// emitted under `<UnitDefinitions>` for every unit a model uses.
pub struct UnitInfo {
    pub name: &'static str,
    /// Exponents of kg, m, s, A, K, mol, cd, rad.
    pub exponents: [i8; 8],
    /// Optional display unit `(name, factor)`: display = factor · value.
    pub display: Option<(&'static str, f64)>,
}

/// The units exocosim models use. A model naming a unit not listed here fails the
/// modelDescription consistency test and the packaging step.
pub static UNITS: &[UnitInfo] = &[
    UnitInfo {
        name: "s",
        exponents: [0, 0, 1, 0, 0, 0, 0, 0],
        display: Some(("ms", 1e3)),
    },
    UnitInfo {
        name: "Hz",
        exponents: [0, 0, -1, 0, 0, 0, 0, 0],
        display: None,
    },
    UnitInfo {
        name: "rad",
        exponents: [0, 0, 0, 0, 0, 0, 0, 1],
        display: Some(("deg", 57.295_779_513_082_32)),
    },
    UnitInfo {
        name: "rad/s",
        exponents: [0, 0, -1, 0, 0, 0, 0, 1],
        display: Some(("rpm", 9.549_296_585_513_72)),
    },
    UnitInfo {
        name: "rad/s2",
        exponents: [0, 0, -2, 0, 0, 0, 0, 1],
        display: None,
    },
    UnitInfo {
        name: "m",
        exponents: [0, 1, 0, 0, 0, 0, 0, 0],
        display: Some(("mm", 1e3)),
    },
    UnitInfo {
        name: "m/rad",
        exponents: [0, 1, 0, 0, 0, 0, 0, -1],
        display: Some(("mm/rad", 1e3)),
    },
    UnitInfo {
        name: "m/s",
        exponents: [0, 1, -1, 0, 0, 0, 0, 0],
        display: None,
    },
    UnitInfo {
        name: "kg",
        exponents: [1, 0, 0, 0, 0, 0, 0, 0],
        display: None,
    },
    UnitInfo {
        name: "kg.m2",
        exponents: [1, 2, 0, 0, 0, 0, 0, 0],
        display: Some(("g.cm2", 1e7)),
    },
    UnitInfo {
        name: "N",
        exponents: [1, 1, -2, 0, 0, 0, 0, 0],
        display: None,
    },
    UnitInfo {
        name: "N.m",
        exponents: [1, 2, -2, 0, 0, 0, 0, 0],
        display: Some(("mN.m", 1e3)),
    },
    UnitInfo {
        name: "N.m/rad",
        exponents: [1, 2, -2, 0, 0, 0, 0, -1],
        display: None,
    },
    UnitInfo {
        name: "N.m.s/rad",
        exponents: [1, 2, -1, 0, 0, 0, 0, -1],
        display: None,
    },
    UnitInfo {
        name: "N.m.s",
        exponents: [1, 2, -1, 0, 0, 0, 0, 0],
        display: None,
    },
    UnitInfo {
        name: "A/rad",
        exponents: [0, 0, 0, 1, 0, 0, 0, -1],
        display: None,
    },
    UnitInfo {
        name: "A.s/rad",
        exponents: [0, 0, 1, 1, 0, 0, 0, -1],
        display: None,
    },
    UnitInfo {
        name: "A.s2/rad",
        exponents: [0, 0, 2, 1, 0, 0, 0, -1],
        display: None,
    },
    UnitInfo {
        // A bit is a count: dimensionally 1/s.
        name: "bit/s",
        exponents: [0, 0, -1, 0, 0, 0, 0, 0],
        display: Some(("kbit/s", 1e-3)),
    },
    UnitInfo {
        name: "N.m/A",
        exponents: [1, 2, -2, -1, 0, 0, 0, 0],
        display: None,
    },
    UnitInfo {
        name: "V.s/rad",
        exponents: [1, 2, -2, -1, 0, 0, 0, -1],
        display: None,
    },
    UnitInfo {
        name: "A",
        exponents: [0, 0, 0, 1, 0, 0, 0, 0],
        display: None,
    },
    UnitInfo {
        name: "V",
        exponents: [1, 2, -3, -1, 0, 0, 0, 0],
        display: None,
    },
    UnitInfo {
        name: "Ohm",
        exponents: [1, 2, -3, -2, 0, 0, 0, 0],
        display: None,
    },
    UnitInfo {
        name: "H",
        exponents: [1, 2, -2, -2, 0, 0, 0, 0],
        display: Some(("mH", 1e3)),
    },
    UnitInfo {
        name: "W",
        exponents: [1, 2, -3, 0, 0, 0, 0, 0],
        display: None,
    },
    UnitInfo {
        name: "J",
        exponents: [1, 2, -2, 0, 0, 0, 0, 0],
        display: None,
    },
    UnitInfo {
        name: "K",
        exponents: [0, 0, 0, 0, 1, 0, 0, 0],
        display: None,
    },
    UnitInfo {
        name: "m/s2",
        exponents: [0, 1, -2, 0, 0, 0, 0, 0],
        display: None,
    },
];

pub fn unit_info(name: &str) -> Option<&'static UnitInfo> {
    UNITS.iter().find(|u| u.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Clone, Copy, PartialEq)]
    enum Shape {
        Line,
        Square,
        Unlisted,
    }

    static SHAPES: EnumItems<Shape> = EnumItems {
        variants: &[Shape::Line, Shape::Square],
        ty: EnumType {
            name: "Shape",
            description: "",
            items: &[("line", 1, ""), ("square", 7, "")],
        },
    };

    #[test]
    fn enum_items_map_variants_to_their_fmi_values_and_back() {
        assert_eq!(SHAPES.value_of(Shape::Square), 7);
        assert_eq!(SHAPES.from_value(7), Some(Shape::Square));
        assert_eq!(SHAPES.from_value(1), Some(Shape::Line));
        assert_eq!(SHAPES.from_value(2), None);
        assert_eq!(SHAPES.value_of(Shape::Unlisted), 0);
        assert!(!SHAPES.ty.contains(0));
    }
}
