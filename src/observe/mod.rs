//! Observables of a state, computed only when a scene asks for them.

pub mod ripples;
pub mod velocity;
use crate::lattice::State;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Quantity {
    /// Peak-to-trough amplitude `max h − min h`.
    HMax,
    /// `max h`.
    Crest,
    /// `min h`.
    Trough,
    /// Mean resting height `Σh / N`.
    Mean,
    /// Root-mean-square of `h − mean`.
    Roughness,
    /// Flowing grains `Σn`.
    Flowing,
    /// Total mass `Σh + Σn` (conserved: a built-in self-check).
    Mass,
}

impl Quantity {
    pub const ALL: [Quantity; 7] = [
        Quantity::HMax,
        Quantity::Crest,
        Quantity::Trough,
        Quantity::Mean,
        Quantity::Roughness,
        Quantity::Flowing,
        Quantity::Mass,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Quantity::HMax => "h_max",
            Quantity::Crest => "crest",
            Quantity::Trough => "trough",
            Quantity::Mean => "mean",
            Quantity::Roughness => "roughness",
            Quantity::Flowing => "flowing",
            Quantity::Mass => "mass",
        }
    }
}

/// A measured value. Integer observables stay integers (exact in CSV);
/// `None` is an undetermined value (empty in CSV), e.g. on an empty lattice.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value {
    Int(u64),
    Float(f64),
    None,
}

impl Value {
    pub fn as_f64(self) -> Option<f64> {
        match self {
            Value::Int(i) => Some(i as f64),
            Value::Float(f) => Some(f),
            Value::None => None,
        }
    }
}

impl std::fmt::Display for Value {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Value::Int(i) => write!(f, "{i}"),
            Value::Float(x) => write!(f, "{x}"),
            Value::None => Ok(()),
        }
    }
}

/// Evaluate `quantities` on `s`, in order. Serial and in site order, so
/// float results are bitwise reproducible.
pub fn measure(s: &State, quantities: &[Quantity]) -> Vec<Value> {
    quantities.iter().map(|&q| measure_one(s, q)).collect()
}

pub fn measure_one(s: &State, q: Quantity) -> Value {
    let h = &s.h;
    let min = h.iter().copied().min();
    let max = h.iter().copied().max();
    let mean = || s.resting() as f64 / h.len() as f64;
    match (q, min, max) {
        (Quantity::HMax, Some(lo), Some(hi)) => Value::Int(hi - lo),
        (Quantity::Crest, _, Some(hi)) => Value::Int(hi),
        (Quantity::Trough, Some(lo), _) => Value::Int(lo),
        (Quantity::Mean, Some(_), _) => Value::Float(mean()),
        (Quantity::Roughness, Some(_), _) => {
            let m = mean();
            let ss: f64 = h.iter().map(|&x| (x as f64 - m) * (x as f64 - m)).sum();
            Value::Float((ss / h.len() as f64).sqrt())
        }
        (Quantity::Flowing, ..) => Value::Int(s.flowing()),
        (Quantity::Mass, ..) => Value::Int(s.mass()),
        _ => Value::None,
    }
}
