//! Observables of a state, computed only when a scene asks for them.

mod fft;
pub mod islands;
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
    /// Number of ripples (see [`ripples::segment`]).
    Ripples,
    /// `N / ripples`.
    Wavelength,
    /// `N / k*` at the peak of the structure factor `|FFT(h − mean)|²`.
    WavelengthSpectral,
    /// Median aspect ratio `x_s / x_l` over the ripples.
    Sigma,
    /// Mean aspect ratio over the ripples.
    SigmaMean,
    /// Mean dynamic repose angle `atan(height / x_l)`, in degrees.
    Repose,
    /// Mean ripple height (crest above the mean of its troughs).
    RippleHeight,
}

impl Quantity {
    pub const ALL: [Quantity; 14] = [
        Quantity::HMax,
        Quantity::Crest,
        Quantity::Trough,
        Quantity::Mean,
        Quantity::Roughness,
        Quantity::Flowing,
        Quantity::Mass,
        Quantity::Ripples,
        Quantity::Wavelength,
        Quantity::WavelengthSpectral,
        Quantity::Sigma,
        Quantity::SigmaMean,
        Quantity::Repose,
        Quantity::RippleHeight,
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
            Quantity::Ripples => "ripples",
            Quantity::Wavelength => "wavelength",
            Quantity::WavelengthSpectral => "wavelength_spectral",
            Quantity::Sigma => "sigma",
            Quantity::SigmaMean => "sigma_mean",
            Quantity::Repose => "repose",
            Quantity::RippleHeight => "ripple_height",
        }
    }

    /// Whether the quantity needs the ripple segmentation.
    pub fn segmented(self) -> bool {
        matches!(
            self,
            Quantity::Ripples
                | Quantity::Wavelength
                | Quantity::WavelengthSpectral
                | Quantity::Sigma
                | Quantity::SigmaMean
                | Quantity::Repose
                | Quantity::RippleHeight
        )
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
    // The segmentation is done once, and only when a ripple quantity is asked.
    let seg = quantities.iter().any(|q| q.segmented()).then(|| ripples::stats(&s.h, &ripples::Segmentation::default()));
    quantities
        .iter()
        .map(|&q| seg.as_ref().and_then(|st| ripple_value(st, q)).unwrap_or_else(|| measure_one(s, q)))
        .collect()
}

fn ripple_value(st: &ripples::RippleStats, q: Quantity) -> Option<Value> {
    let f = |x: Option<f64>| Some(x.map_or(Value::None, Value::Float));
    match q {
        Quantity::Ripples => Some(Value::Int(st.count as u64)),
        Quantity::Wavelength => f(st.wavelength_count),
        Quantity::WavelengthSpectral => f(st.wavelength_spectral),
        Quantity::Sigma => f(st.sigma_median),
        Quantity::SigmaMean => f(st.sigma_mean),
        Quantity::Repose => f(st.repose_mean.map(f64::to_degrees)),
        Quantity::RippleHeight => f(st.height_mean),
        _ => None,
    }
}

pub fn measure_one(s: &State, q: Quantity) -> Value {
    if q.segmented() {
        let st = ripples::stats(&s.h, &ripples::Segmentation::default());
        return ripple_value(&st, q).unwrap_or(Value::None);
    }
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

#[cfg(test)]
mod tests {
    use super::Quantity::*;
    use super::Value::{Float, Int};
    use super::*;

    #[test]
    fn quantity_names_are_the_column_names() {
        let names: Vec<&str> = Quantity::ALL.iter().map(|q| q.name()).collect();
        assert_eq!(
            names,
            [
                "h_max",
                "crest",
                "trough",
                "mean",
                "roughness",
                "flowing",
                "mass",
                "ripples",
                "wavelength",
                "wavelength_spectral",
                "sigma",
                "sigma_mean",
                "repose",
                "ripple_height"
            ]
        );
    }

    #[test]
    fn values_as_numbers_and_as_text() {
        assert_eq!((Int(3).as_f64(), Float(-0.5).as_f64(), Value::None.as_f64()), (Some(3.0), Some(-0.5), None));
        assert_eq!(format!("{} {} [{}]", Int(3), Float(0.25), Value::None), "3 0.25 []");
    }

    /// `measure` (one segmentation for all the quantities) and `measure_one`
    /// (one quantity at a time) agree on every quantity.
    fn agree(s: &State) {
        let all = measure(s, &Quantity::ALL);
        assert_eq!(all.len(), Quantity::ALL.len());
        for (q, v) in Quantity::ALL.iter().zip(&all) {
            assert_eq!(measure_one(s, *q), *v, "{q:?}");
            assert_eq!(measure(s, &[*q]), [*v], "{q:?}");
        }
    }

    #[test]
    fn bed_observables_of_a_small_state() {
        // h = 1, 3, 5, 7: min 1, max 7, mean 16/4 = 4, squared deviations
        // 9 + 1 + 1 + 9 = 20, roughness √(20/4) = √5; flowing 0 + 1 + 0 + 2
        // = 3, mass 16 + 3 = 19.
        let s = State::new(vec![1, 3, 5, 7], vec![0, 1, 0, 2]);
        let q = [HMax, Crest, Trough, Mean, Roughness, Flowing, Mass];
        assert_eq!(measure(&s, &q), [Int(6), Int(7), Int(1), Float(4.0), Float(5f64.sqrt()), Int(3), Int(19)]);
        agree(&s);
        // An empty lattice: no heights to measure, nothing flowing.
        let empty = State::new(vec![], vec![]);
        let v = measure(&empty, &Quantity::ALL);
        for (q, v) in Quantity::ALL.iter().zip(&v) {
            let want = match q {
                Flowing | Mass | Ripples => Int(0),
                _ => Value::None,
            };
            assert_eq!(*v, want, "{q:?}");
        }
        agree(&empty);
    }

    #[test]
    fn the_roughness_far_above_bedrock_keeps_its_digits() {
        // The same bed, 10^9 grains higher: the deviations from the mean and
        // so the roughness are the same. The mean is not a whole number, and
        // squaring the deviations (not x² − m²) keeps the digits.
        let low = [0u64, 1, 1, 2, 5, 0, 3];
        let high: Vec<u64> = low.iter().map(|h| h + 1_000_000_000).collect();
        let r = |h: &[u64]| measure_one(&State::new(h.to_vec(), vec![0; h.len()]), Roughness).as_f64().unwrap();
        let (a, b) = (r(&high), r(&low));
        assert!((a - b).abs() <= 1e-12 * b, "{a} vs {b}");
    }

    #[test]
    fn ripple_observables_of_a_sawtooth() {
        // Four ripples rising 30 grains over 30 sites and falling over 10
        // (see ripples::tests::sawtooth_four_ripples): N / count = 40, σ = 3,
        // height 30, repose atan(30 / 10) in degrees.
        let h = ripples::tests::sawtooth(4, 30, 10, 1, 10, 0);
        let s = State::new(h.clone(), vec![0; h.len()]);
        let q = [Ripples, Wavelength, WavelengthSpectral, Sigma, SigmaMean, RippleHeight];
        assert_eq!(measure(&s, &q), [Int(4), Float(40.0), Float(40.0), Float(3.0), Float(3.0), Float(30.0)]);
        let repose = measure_one(&s, Repose).as_f64().unwrap();
        assert!((repose - 3f64.atan().to_degrees()).abs() < 1e-9, "{repose}");
        agree(&s);
    }
}
