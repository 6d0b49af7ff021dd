//! The units this project's FMUs use, as FMI 2.0 `<Unit>` definitions (SI base-unit exponents,
//! factor and offset: `value_in_base = factor * value + offset`).
//!
//! A variable names its unit by a string; [`lookup`] finds its definition, and the generator
//! writes `<UnitDefinitions>` with exactly the units the model uses. An unknown unit name is an
//! error of the variable table, caught by `model_description`.

/// One `<Unit>`: name, exponents of the SI base units, factor, offset.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnitDef {
    pub name: &'static str,
    pub kg: i32,
    pub m: i32,
    pub s: i32,
    pub a: i32,
    pub k: i32,
    pub factor: f64,
    pub offset: f64,
}

const fn unit(name: &'static str, kg: i32, m: i32, s: i32, a: i32, k: i32) -> UnitDef {
    UnitDef {
        name,
        kg,
        m,
        s,
        a,
        k,
        factor: 1.0,
        offset: 0.0,
    }
}

/// Every unit known to the generator.
pub const UNITS: &[UnitDef] = &[
    // Temperatures are in degC at every interface (DESIGN.md 3.1): degC = K - 273.15.
    UnitDef {
        offset: 273.15,
        ..unit("degC", 0, 0, 0, 0, 1)
    },
    unit("K", 0, 0, 0, 0, 1),
    unit("s", 0, 0, 1, 0, 0),
    unit("Hz", 0, 0, -1, 0, 0),
    unit("1/s", 0, 0, -1, 0, 0),
    unit("V", 1, 2, -3, -1, 0),
    unit("A", 0, 0, 0, 1, 0),
    unit("Ohm", 1, 2, -3, -2, 0),
    unit("F", -1, -2, 4, 2, 0),
    // MOSFET transconductance Kp of eq. ifet: A/V^2 = A^3 s^6 / (kg^2 m^4).
    unit("A/V2", -2, -4, 6, 3, 0),
    // Actuator gain of A(V) = gain V: K/(s V) = K A s^2 / (kg m^2).
    unit("K/(s.V)", -1, -2, 2, 1, 1),
    // A temperature rate, for ramps: K/s.
    unit("K/s", 0, 0, -1, 0, 1),
    // A voltage rate, the derivatives of the regulator's states (Model Exchange): V/s.
    unit("V/s", 1, 2, -4, -1, 0),
    // The Peltier plant's Seebeck coefficient, conductances and heat capacities.
    unit("V/K", 1, 2, -3, -1, -1),
    unit("W/K", 1, 2, -3, 0, -1),
    unit("J/K", 1, 2, -2, 0, -1),
];

/// The definition of a unit name, if the generator knows it.
pub fn lookup(name: &str) -> Option<&'static UnitDef> {
    UNITS.iter().find(|u| u.name == name)
}
