//! A model's variables by name, for tests that drive a model directly through its
//! variable table (what the export layer does per value reference), without the C ABI.
//! Each function panics naming the variable when it is missing or of another kind.

use crate::model::FmuModel;
use crate::variables::{Access, Variable};

/// The variable called `name` in `M`'s table.
pub fn variable<M: FmuModel>(name: &str) -> &'static Variable<M> {
    M::variables()
        .iter()
        .find(|v| v.name == name)
        .unwrap_or_else(|| panic!("no variable {name}"))
}

/// Sets a settable Float64.
pub fn set_f64<M: FmuModel>(m: &mut M, name: &str, x: f64) {
    match variable::<M>(name).access {
        Access::Float64 { set: Some(s), .. } => s(m, x),
        _ => panic!("{name} is not a settable Float64"),
    }
}

/// Reads a Float64.
pub fn get_f64<M: FmuModel>(m: &M, name: &str) -> f64 {
    match variable::<M>(name).access {
        Access::Float64 { get, .. } => get(m),
        _ => panic!("{name} is not a Float64"),
    }
}

/// Sets a settable Int32 or enumeration (by item value).
pub fn set_i32<M: FmuModel>(m: &mut M, name: &str, v: i32) {
    match variable::<M>(name).access {
        Access::Int32 { set: Some(s), .. } | Access::Enumeration { set: Some(s), .. } => s(m, v),
        _ => panic!("{name} is not a settable Int32 or enumeration"),
    }
}

/// Sets a settable Boolean.
pub fn set_bool<M: FmuModel>(m: &mut M, name: &str, v: bool) {
    match variable::<M>(name).access {
        Access::Boolean { set: Some(s), .. } => s(m, v),
        _ => panic!("{name} is not a settable Boolean"),
    }
}

/// Reads a Boolean.
pub fn get_bool<M: FmuModel>(m: &M, name: &str) -> bool {
    match variable::<M>(name).access {
        Access::Boolean { get, .. } => get(m),
        _ => panic!("{name} is not a Boolean"),
    }
}

/// Sets a settable String.
pub fn set_str<M: FmuModel>(m: &mut M, name: &str, v: &str) {
    match variable::<M>(name).access {
        Access::String { set: Some(s), .. } => s(m, v),
        _ => panic!("{name} is not a settable String"),
    }
}
