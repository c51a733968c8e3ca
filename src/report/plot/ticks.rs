//! Axes and ticks: nice steps, labels (powers of ten as superscripts),
//! and tick sets whose labels fit.

#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Axis {
    pub(super) lo: f64,
    pub(super) hi: f64,
    pub(super) log: bool,
}

impl Axis {
    /// Position of `v` in [0, 1] along the axis.
    pub(super) fn frac(&self, v: f64) -> f64 {
        if self.log {
            (v.log10() - self.lo.log10()) / (self.hi.log10() - self.lo.log10())
        } else {
            (v - self.lo) / (self.hi - self.lo)
        }
    }

    /// Whether `v` can be drawn on this kind of axis.
    pub(super) fn usable(log: bool, v: f64) -> bool {
        v.is_finite() && v.abs() <= 1e300 && (!log || v >= 1e-300)
    }

    /// The padded range of `values` (already [`Axis::usable`]); `None` when
    /// there are none.
    pub(super) fn fit(values: impl Iterator<Item = f64>, log: bool) -> Option<Axis> {
        let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
        if lo > hi {
            return None;
        }
        Some(if log {
            let (a, b) = (lo.log10(), hi.log10());
            let (a, b) = if b - a < 1e-9 { (a - 0.5, b + 0.5) } else { (a - 0.04 * (b - a), b + 0.04 * (b - a)) };
            Axis { lo: 10f64.powf(a), hi: 10f64.powf(b), log }
        } else {
            let span = hi - lo;
            let mag = lo.abs().max(hi.abs());
            let pad =
                if span <= mag * 1e-9 || span == 0.0 { if mag == 0.0 { 1.0 } else { mag * 0.1 } } else { span * 0.04 };
            Axis { lo: lo - pad, hi: hi + pad, log }
        })
    }

    pub(super) fn empty(log: bool) -> Axis {
        if log { Axis { lo: 1.0, hi: 10.0, log } } else { Axis { lo: 0.0, hi: 1.0, log } }
    }
}

#[derive(Clone, Debug, Default, PartialEq)]
pub(super) struct Ticks {
    /// Labelled ticks, with grid lines.
    pub(super) major: Vec<(f64, String)>,
    /// Short unlabelled ticks (log axes).
    pub(super) minor: Vec<f64>,
}

/// The smallest of 1, 2, 5 × 10^k that is at least `raw`.
pub(super) fn nice_at_least(raw: f64) -> f64 {
    let e = raw.log10().floor();
    let b = 10f64.powf(e);
    for m in [1.0, 2.0, 5.0, 10.0] {
        if m * b >= raw * (1.0 - 1e-9) {
            return m * b;
        }
    }
    10.0 * b
}

/// A 1–2–5 step as (mantissa, power of ten), robust to rounding.
pub(super) fn split_nice(step: f64) -> (f64, f64) {
    let mut b = 10f64.powf(step.log10().floor());
    let mut m = step / b;
    if m >= 7.5 {
        b *= 10.0;
        m /= 10.0;
    }
    let m = if m < 1.5 {
        1.0
    } else if m < 3.5 {
        2.0
    } else {
        5.0
    };
    (m, b)
}

/// The next coarser 1–2–5 step.
pub(super) fn next_nice(step: f64) -> f64 {
    match split_nice(step) {
        (1.0, b) => 2.0 * b,
        (2.0, b) => 5.0 * b,
        (_, b) => 10.0 * b,
    }
}

/// The next finer 1–2–5 step.
pub(super) fn prev_nice(step: f64) -> f64 {
    match split_nice(step) {
        (1.0, b) => 0.5 * b,
        (2.0, b) => b,
        (_, b) => 2.0 * b,
    }
}

pub(super) const SUPERSCRIPT: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];

pub(super) fn pow10_label(e: i32) -> String {
    let mut s = String::from("10");
    if e < 0 {
        s.push('⁻');
    }
    for d in e.unsigned_abs().to_string().bytes() {
        s.push(SUPERSCRIPT[(d - b'0') as usize]);
    }
    s
}

/// Typographic minus, and no "-0".
pub(super) fn tidy(s: String) -> String {
    if s.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') {
        s.trim_start_matches('-').to_string()
    } else if let Some(rest) = s.strip_prefix('-') {
        format!("−{rest}")
    } else {
        s
    }
}

/// Labels for ticks `values` that are multiples of `step`: plain decimals,
/// or a mantissa × 10ⁿ with a common exponent for very large or small values.
pub(super) fn linear_labels(values: &[f64], step: f64) -> Vec<String> {
    let max = values.iter().fold(0f64, |m, v| m.max(v.abs()));
    let decimals = |step: f64| (-(step.log10()) - 1e-9).ceil().max(0.0) as usize;
    if max >= 1e5 || (max > 0.0 && max < 1e-3) {
        let e = max.log10().floor() as i32;
        let scale = 10f64.powi(e);
        let d = decimals(step / scale);
        values
            .iter()
            .map(|&v| if v == 0.0 { "0".into() } else { tidy(format!("{:.*}×{}", d, v / scale, pow10_label(e))) })
            .collect()
    } else {
        let d = decimals(step);
        values.iter().map(|&v| tidy(format!("{v:.d$}"))).collect()
    }
}

/// A label for a single value on a log axis (1–2–5 ticks).
pub(super) fn log_value_label(v: f64) -> String {
    let e = v.log10().floor() as i32;
    if !(-3..5).contains(&e) {
        let m = v / 10f64.powi(e);
        if (m - 1.0).abs() < 1e-6 { pow10_label(e) } else { format!("{}×{}", m.round(), pow10_label(e)) }
    } else {
        tidy(format!("{:.*}", (-e).max(0) as usize, v))
    }
}

/// Whether labels at `pos` (pixels along the axis) with extents `ext`
/// (pixels along the axis) keep at least `gap` between neighbours.
pub(super) fn labels_fit(pos: &[f64], ext: &[f64], gap: f64) -> bool {
    pos.windows(2).zip(ext.windows(2)).all(|(p, e)| (p[1] - p[0]).abs() >= (e[0] + e[1]) / 2.0 + gap)
}

/// Ticks for `axis` drawn over `len` pixels. `extent` gives a label's size
/// along the axis; `spacing` is the preferred distance between ticks.
pub(super) fn ticks(
    axis: &Axis,
    len: f64,
    spacing: f64,
    gap: f64,
    extent: &dyn Fn(&str) -> f64,
    integer: bool,
) -> Ticks {
    let fits = |vals: &[f64], labels: &[String]| {
        let pos: Vec<f64> = vals.iter().map(|&v| axis.frac(v) * len).collect();
        let ext: Vec<f64> = labels.iter().map(|l| extent(l)).collect();
        labels_fit(&pos, &ext, gap)
    };
    if axis.log {
        let (a, b) = (axis.lo.log10(), axis.hi.log10());
        let (k0, k1) = ((a - 1e-9).ceil() as i32, (b + 1e-9).floor() as i32);
        if k1 - k0 >= 2 {
            let decades: Vec<i32> = (k0..=k1).collect();
            let plain = decades.iter().all(|k| (-3..5).contains(k));
            let label = |k: i32| if plain { log_value_label(10f64.powi(k)) } else { pow10_label(k) };
            let mut best = None;
            for s in [1, 2, 3, 5, 10, 20, 50, 100, 200, 500] {
                let ks: Vec<i32> = decades.iter().copied().filter(|k| k.rem_euclid(s) == 0).collect();
                if ks.len() < 2 && best.is_some() {
                    break;
                }
                let vals: Vec<f64> = ks.iter().map(|&k| 10f64.powi(k)).collect();
                let labels: Vec<String> = ks.iter().map(|&k| label(k)).collect();
                let too_dense = vals.len() as f64 > (len / spacing).max(2.0) * 1.5;
                let ok = !too_dense && fits(&vals, &labels);
                let minor: Vec<f64> = if s == 1 {
                    (k0 - 1..=k1)
                        .flat_map(|k| (2..10).map(move |m| f64::from(m) * 10f64.powi(k)))
                        .filter(|&v| v >= axis.lo && v <= axis.hi)
                        .collect()
                } else {
                    decades.iter().filter(|k| k.rem_euclid(s) != 0).map(|&k| 10f64.powi(k)).collect()
                };
                best = Some(Ticks { major: vals.into_iter().zip(labels).collect(), minor });
                if ok {
                    break;
                }
            }
            return best.unwrap_or_default();
        }
        if b - a >= 0.7 {
            let minor_all: Vec<f64> = (k0 - 1..=k1)
                .flat_map(|k| (1..10).map(move |m| f64::from(m) * 10f64.powi(k)))
                .filter(|&v| v >= axis.lo && v <= axis.hi)
                .collect();
            for mant in [&[1.0, 2.0, 5.0][..], &[1.0, 3.0][..], &[1.0][..]] {
                let vals: Vec<f64> = (k0 - 1..=k1)
                    .flat_map(|k| mant.iter().map(move |m| m * 10f64.powi(k)))
                    .filter(|&v| v >= axis.lo && v <= axis.hi)
                    .collect();
                let labels: Vec<String> = vals.iter().map(|&v| log_value_label(v)).collect();
                if vals.len() >= 2 && fits(&vals, &labels) {
                    let minor =
                        minor_all.iter().copied().filter(|v| !vals.iter().any(|m| (m - v).abs() < 1e-9 * v)).collect();
                    return Ticks { major: vals.into_iter().zip(labels).collect(), minor };
                }
            }
        }
        // Narrow log range: evenly stepped values read best.
    }
    let span = axis.hi - axis.lo;
    let n = (len / spacing).floor().clamp(1.0, 8.0);
    let min_step = if integer { 1.0 } else { 0.0 };
    let count = |step: f64| (axis.hi / step + 1e-9).floor() - (axis.lo / step - 1e-9).ceil() + 1.0;
    let mut step = nice_at_least(span / n).max(min_step);
    // At least two ticks where a finer step allows it.
    for _ in 0..4 {
        if count(step) >= 2.0 || prev_nice(step) < min_step {
            break;
        }
        step = prev_nice(step);
    }
    let mut best: Option<Ticks> = None;
    for _ in 0..40 {
        let (k0, k1) = ((axis.lo / step - 1e-9).ceil(), (axis.hi / step + 1e-9).floor());
        if k1 - k0 > 1000.0 {
            step = next_nice(step);
            continue;
        }
        let vals: Vec<f64> = (k0 as i64..=k1 as i64).map(|k| k as f64 * step).collect();
        if vals.is_empty() || (vals.len() < 2 && best.is_some()) {
            break;
        }
        let labels = linear_labels(&vals, step);
        let ok = fits(&vals, &labels);
        best = Some(Ticks { major: vals.into_iter().zip(labels).collect(), minor: vec![] });
        if ok {
            break;
        }
        step = next_nice(step);
    }
    best.unwrap_or_default()
}
