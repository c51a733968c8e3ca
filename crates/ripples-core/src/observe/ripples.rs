//! Ripple segmentation of a height profile, per-ripple geometry (the paper's
//! aspect ratio `σ = x_s / x_l`, fig. 7) and scene-level summaries.
//!
//! Conventions: the lattice is periodic, the wind blows toward increasing
//! index, so a ripple's gentle **stoss** slope rises from its *upwind* trough
//! (lower index) to the crest and its steep **lee** slope falls from the crest
//! to its *downwind* trough (higher index). Lengths are in sites and heights
//! in grains; one grain is one site tall (lattice units), which is the unit
//! of the repose angle.
//!
//! Everything here is a pure, serial function of the profile: extrema are
//! found on exact integer window sums, sums over ripples run in increasing
//! crest order, and the transcendental functions (FFT twiddles, `atan`) come
//! from the pure-Rust `libm`, so the results do not depend on the platform's
//! math library. No function panics or returns NaN on any input (empty,
//! one-site, flat or `u64::MAX`-high profiles included).

use super::fft::{C, dft};

/// Parameters of [`segment`].
///
/// **Smoothing.** Extrema are located on the periodic moving average of `h`
/// over `width` sites centred on each site (`width / 2` on either side). An
/// even `width` is reduced by one, `0` counts as `1` (no smoothing) and the
/// window is clamped to the largest odd number `≤ N`, so no site is counted
/// twice in a window. The window is an absolute length in sites: it is meant
/// to remove grain-level roughness, not to depend on the lattice size.
///
/// **Hysteresis (prominence).** Walking once around the lattice from the
/// global minimum of the smoothed profile, a running maximum is confirmed as
/// a crest as soon as the smoothed profile has fallen *strictly more* than
/// `prominence` grains below it, and a running minimum is confirmed as a
/// trough as soon as the profile has risen strictly more than `prominence`
/// grains above it (a zig-zag / Schmitt-trigger rule). Consequently every
/// crest exceeds *both* its troughs by more than `prominence` on the smoothed
/// profile, each crest is the highest smoothed value between its two troughs
/// and each trough the lowest between its two crests. A smoothed profile that
/// never varies by more than `prominence` has no ripples. A negative or NaN
/// `prominence` counts as 0; `+∞` finds no ripples.
///
/// Defaults: `width = 5`, `prominence = 4.0`. With these, any profile within
/// ±2 grains of a constant has zero ripples whatever `N` is (its moving
/// average stays within the same ±2 band, so no rise or fall can exceed 4),
/// while a ripple more than 4 grains high is kept.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segmentation {
    /// Moving-average window in sites (odd; see above). Default 5.
    pub width: usize,
    /// Minimum rise and fall around a crest, in grains of the smoothed
    /// profile (strict). Default 4.0.
    pub prominence: f64,
}

impl Default for Segmentation {
    fn default() -> Self {
        Segmentation { width: 5, prominence: 4.0 }
    }
}

/// One ripple: a crest between two troughs.
///
/// Positions are *refined* on the raw profile: each trough is the lowest raw
/// site within `width / 2` sites of its smoothed trough, each crest the
/// highest raw site within `width / 2` sites of its smoothed crest (ties go
/// to the site nearest the smoothed extremum, then the upwind one). Search
/// windows never reach a neighbouring extremum, so along the wind the order
/// is always `trough_up < crest < trough_down` (cyclically), and `stoss ≥ 1`,
/// `lee ≥ 1`. This undoes the smoothing's bias (a moving average moves the
/// crest of an asymmetric ripple toward the gentle side and the trough toward
/// the steep side by about a site each, which would shrink σ noticeably).
/// A flat, constant stretch of smoothed profile resolves to its midpoint, so
/// on a flat gap between ripples half the gap counts to each neighbour.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ripple {
    /// Site of the crest.
    pub crest: usize,
    /// `h[crest] − (h[trough_up] + h[trough_down]) / 2` on the raw profile,
    /// in grains: the crest above the *mean* of its two troughs. It exceeds
    /// `prominence` whenever the refinement windows are not cut short by a
    /// neighbouring extremum (slopes longer than `width / 2` sites); it is not
    /// clamped, so a profile with structure below the smoothing scale can in
    /// principle give a smaller or negative value.
    pub height: f64,
    /// Site of the upwind trough (foot of the stoss slope).
    pub trough_up: usize,
    /// Site of the downwind trough (foot of the lee slope). Equal to
    /// `trough_up` when a single ripple spans the whole lattice.
    pub trough_down: usize,
    /// `x_s`: sites from `trough_up` to `crest` along the wind (periodic).
    pub stoss: usize,
    /// `x_l`: sites from `crest` to `trough_down` along the wind (periodic).
    pub lee: usize,
}

impl Ripple {
    /// The aspect ratio `σ = x_s / x_l` (finite: `lee ≥ 1`).
    pub fn sigma(&self) -> f64 {
        self.stoss as f64 / self.lee.max(1) as f64
    }

    /// The lee-side repose angle `atan(height / x_l)` in radians, lattice
    /// units (one grain = one site).
    pub fn repose(&self) -> f64 {
        libm::atan(self.height / self.lee.max(1) as f64)
    }
}

/// Cyclic distance from `a` to `b` along the wind, in `0..n`.
#[inline]
fn fwd(a: usize, b: usize, n: usize) -> usize {
    (b + n - a) % n
}

/// The effective (odd, `≤ n`) smoothing window.
fn effective_width(width: usize, n: usize) -> usize {
    let w = width.max(1).min(n.max(1));
    if w.is_multiple_of(2) { w - 1 } else { w }
}

/// Periodic window sums `Σ_{|j| ≤ half} h[i + j]`, exact.
fn window_sums(h: &[u64], w: usize) -> Vec<u128> {
    let n = h.len();
    let half = w / 2;
    let mut s = Vec::with_capacity(n);
    let mut acc: u128 = (0..w).map(|j| h[(j + n - half) % n] as u128).sum();
    s.push(acc);
    for i in 1..n {
        acc += h[(i + half) % n] as u128;
        acc -= h[(i + n - half - 1) % n] as u128;
        s.push(acc);
    }
    s
}

/// A running extremum candidate: the first site of a contiguous plateau of
/// the extreme value and its length.
#[derive(Clone, Copy)]
struct Candidate {
    value: u128,
    start: usize,
    len: usize,
    open: bool,
}

impl Candidate {
    fn at(value: u128, site: usize) -> Candidate {
        Candidate { value, start: site, len: 1, open: true }
    }

    /// Feed the next site; `better` says whether `v` beats the candidate.
    fn feed(&mut self, v: u128, site: usize, better: bool) {
        if better {
            *self = Candidate::at(v, site);
        } else if v == self.value && self.open {
            self.len += 1;
        } else {
            self.open = false;
        }
    }

    fn midpoint(&self, n: usize) -> usize {
        (self.start + (self.len - 1) / 2) % n
    }
}

/// Smoothed extrema by the hysteresis rule: `(troughs, crests)` with crest
/// `k` between trough `k` and trough `k + 1` (cyclically), in walk order from
/// the global minimum. Empty when there are no ripples.
fn smoothed_extrema(s: &[u128], threshold: f64) -> (Vec<usize>, Vec<usize>) {
    let n = s.len();
    let lo = *s.iter().min().unwrap();
    let hi = *s.iter().max().unwrap();
    let relief = (hi - lo) as f64;
    // A NaN threshold finds no ripples.
    if threshold.is_nan() || relief <= threshold {
        return (Vec::new(), Vec::new());
    }
    // The start: the midpoint of the (cyclic) plateau of the global minimum
    // that contains its first occurrence.
    let first = s.iter().position(|&v| v == lo).unwrap();
    let mut back = 0;
    while back + 1 < n && s[(first + n - back - 1) % n] == lo {
        back += 1;
    }
    let mut ahead = 0;
    while back + ahead + 1 < n && s[(first + ahead + 1) % n] == lo {
        ahead += 1;
    }
    let g = (first + n - back + (back + ahead) / 2) % n;

    let rises = |from: u128, to: u128| to > from && (to - from) as f64 > threshold;
    let mut troughs = vec![g];
    let mut crests = Vec::new();
    let mut seeking_max = true;
    let mut cand = Candidate::at(s[g], g);
    for step in 1..=n {
        let i = (g + step) % n;
        let v = s[i];
        if seeking_max {
            if rises(v, cand.value) {
                crests.push(cand.midpoint(n));
                seeking_max = false;
                cand = Candidate::at(v, i);
            } else {
                cand.feed(v, i, v > cand.value);
            }
        } else if rises(cand.value, v) {
            // Never at the last step: nothing rises above the minimum at `g`.
            troughs.push(cand.midpoint(n));
            seeking_max = true;
            cand = Candidate::at(v, i);
        } else {
            cand.feed(v, i, v < cand.value);
        }
    }
    // Walking back into `g` either confirmed nothing (flat within the
    // threshold) or ended while seeking a minimum: that pending trough is the
    // one at `g`, already first in the list.
    if crests.is_empty() || seeking_max {
        return (Vec::new(), Vec::new());
    }
    debug_assert_eq!(troughs.len(), crests.len());
    (troughs, crests)
}

/// Raw extremum near `centre`: offsets `0, −1, +1, …, ±half` in that order,
/// kept only strictly inside the cyclic arc `(from, from + span)`; strict
/// improvement, so ties go to the nearest, then upwind, site.
fn refine(h: &[u64], centre: usize, half: usize, from: usize, span: usize, highest: bool) -> usize {
    let n = h.len();
    let mut best = centre;
    for d in 1..=half {
        for site in [(centre + n - d) % n, (centre + d) % n] {
            let a = fwd(from, site, n);
            if a == 0 || a >= span {
                continue;
            }
            let better = if highest { h[site] > h[best] } else { h[site] < h[best] };
            if better {
                best = site;
            }
        }
    }
    best
}

/// The ripples of the periodic profile `h`, in increasing crest index.
/// Consecutive ripples share troughs (ripple `k`'s `trough_down` is ripple
/// `k + 1`'s `trough_up`, cyclically). See [`Segmentation`] for the rule and
/// [`Ripple`] for the refinement. Empty for an empty, flat or too-smooth
/// profile.
pub fn segment(h: &[u64], params: &Segmentation) -> Vec<Ripple> {
    let n = h.len();
    if n < 2 {
        return Vec::new();
    }
    let w = effective_width(params.width, n);
    let half = w / 2;
    let p = if params.prominence > 0.0 { params.prominence } else { 0.0 };
    let s = window_sums(h, w);
    let (st, sc) = smoothed_extrema(&s, p * w as f64);
    let m = sc.len();
    if m == 0 {
        return Vec::new();
    }
    let span = |a: usize, b: usize| match fwd(a, b, n) {
        0 => n,
        d => d,
    };
    // Troughs first, each strictly between its two smoothed crests.
    let troughs: Vec<usize> = (0..m)
        .map(|k| {
            let prev = sc[(k + m - 1) % m];
            refine(h, st[k], half, prev, span(prev, sc[k]), false)
        })
        .collect();
    let mut ripples: Vec<Ripple> = (0..m)
        .map(|k| {
            let (up, down) = (troughs[k], troughs[(k + 1) % m]);
            let crest = refine(h, sc[k], half, up, span(up, down), true);
            let stoss = fwd(up, crest, n);
            let lee = fwd(crest, down, n);
            let height = h[crest] as f64 - (h[up] as f64 + h[down] as f64) / 2.0;
            Ripple { crest, height, trough_up: up, trough_down: down, stoss, lee }
        })
        .collect();
    // Rotate into increasing crest order (the walk is already cyclically
    // ordered along the wind).
    if let Some(first) = (0..m).min_by_key(|&k| ripples[k].crest) {
        ripples.rotate_left(first);
    }
    ripples
}

/// Scene-level ripple summary; see [`stats`].
///
/// Undetermined fields (`None`, i.e. [`super::Value::None`]):
/// - `wavelength_count`, `sigma_median`, `sigma_mean`, `repose_mean`,
///   `height_mean`: exactly when `count == 0` (empty, one-site, flat or
///   sub-prominence profile).
/// - `wavelength_spectral`: exactly when `N < 2` or `h` is constant. It is a
///   property of the profile, not of the segmentation, so it is determined on
///   a rough bed with no ripples yet (e.g. the linear-instability wavelength
///   before the ripples reach the prominence).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RippleStats {
    /// Number of ripples.
    pub count: usize,
    /// `N / count`, sites.
    pub wavelength_count: Option<f64>,
    /// `N / k*`, sites, where `k* ∈ 1..=N/2` maximises the structure factor
    /// (smallest `k*` on an exact tie). See [`dominant_wavenumber`].
    pub wavelength_spectral: Option<f64>,
    /// Median of `σ = x_s / x_l` over ripples (mean of the two middle values
    /// for an even count).
    pub sigma_median: Option<f64>,
    /// Mean of `σ` over ripples.
    pub sigma_mean: Option<f64>,
    /// Mean over ripples of `atan(height / x_l)`, radians, lattice units.
    pub repose_mean: Option<f64>,
    /// Mean ripple height, grains.
    pub height_mean: Option<f64>,
}

impl RippleStats {
    /// Column names and values, in field order, for tabular output.
    pub fn columns(&self) -> [(&'static str, super::Value); 7] {
        use super::Value;
        let f = |x: Option<f64>| x.map_or(Value::None, Value::Float);
        [
            ("ripple_count", Value::Int(self.count as u64)),
            ("wavelength_count", f(self.wavelength_count)),
            ("wavelength_spectral", f(self.wavelength_spectral)),
            ("sigma_median", f(self.sigma_median)),
            ("sigma_mean", f(self.sigma_mean)),
            ("repose_mean", f(self.repose_mean)),
            ("height_mean", f(self.height_mean)),
        ]
    }
}

/// Segment `h` with `params` and summarise: [`summarize`] of [`segment`].
pub fn stats(h: &[u64], params: &Segmentation) -> RippleStats {
    summarize(h, &segment(h, params))
}

/// Summarise already-segmented `ripples` of the profile `h` (sums in the
/// given order, which [`segment`] makes increasing crest order).
pub fn summarize(h: &[u64], ripples: &[Ripple]) -> RippleStats {
    let n = h.len();
    let count = ripples.len();
    let mean = |f: &dyn Fn(&Ripple) -> f64| (count > 0).then(|| ripples.iter().map(f).sum::<f64>() / count as f64);
    let sigma_median = (count > 0).then(|| {
        let mut s: Vec<f64> = ripples.iter().map(Ripple::sigma).collect();
        s.sort_by(f64::total_cmp);
        if count % 2 == 1 { s[count / 2] } else { (s[count / 2 - 1] + s[count / 2]) / 2.0 }
    });
    RippleStats {
        count,
        wavelength_count: (count > 0).then(|| n as f64 / count as f64),
        wavelength_spectral: dominant_wavenumber(h).map(|k| n as f64 / k as f64),
        sigma_median,
        sigma_mean: mean(&Ripple::sigma),
        repose_mean: mean(&Ripple::repose),
        height_mean: mean(&|r: &Ripple| r.height),
    }
}

/// The structure factor `S(k) = |Σ_j (h_j − h̄) e^{−2πi jk/N}|² / N` for
/// `k = 0..=N/2` (`S(0) = 0`). Empty for an empty profile.
///
/// Cost O(N log N): a radix-2 FFT when `N` is a power of two, otherwise
/// Bluestein's chirp-z transform on a power-of-two size `M < 4N`; both in
/// [`super::fft`], bitwise platform-independent.
pub fn structure_factor(h: &[u64]) -> Vec<f64> {
    let n = h.len();
    if n == 0 {
        return Vec::new();
    }
    let sum: u128 = h.iter().map(|&x| x as u128).sum();
    let mean = sum as f64 / n as f64;
    let x: Vec<C> = h.iter().map(|&v| C { re: v as f64 - mean, im: 0.0 }).collect();
    let spectrum = dft(x);
    let mut out: Vec<f64> = spectrum[..=n / 2].iter().map(|z| z.norm2() / n as f64).collect();
    out[0] = 0.0;
    out
}

/// `k* ∈ 1..=N/2` with the largest structure factor (the smallest such `k`
/// on an exact tie); `None` when `N < 2` or `h` is constant.
pub fn dominant_wavenumber(h: &[u64]) -> Option<usize> {
    let (lo, hi) = (h.iter().min()?, h.iter().max()?);
    if h.len() < 2 || lo == hi {
        return None;
    }
    let s = structure_factor(h);
    let mut best = 1;
    for k in 2..s.len() {
        if s[k] > s[best] {
            best = k;
        }
    }
    Some(best)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A periodic profile of `count` identical ripples on a base of `base`
    /// grains, each rising `rise` grains per site over `stoss` sites and then
    /// falling `rise·stoss/lee` grains per site over `lee` sites (which must
    /// be whole), the first trough at site `offset`.
    pub(crate) fn sawtooth(count: usize, stoss: usize, lee: usize, rise: u64, base: u64, offset: usize) -> Vec<u64> {
        let lambda = stoss + lee;
        let top = rise * stoss as u64;
        assert_eq!(top % lee as u64, 0, "lee slope must be whole grains per site");
        let drop = top / lee as u64;
        let n = count * lambda;
        let mut h = vec![0; n];
        for (i, x) in h.iter_mut().enumerate() {
            let p = (i + n - offset % n.max(1)) % lambda;
            *x = base + if p <= stoss { rise * p as u64 } else { top - drop * (p - stoss) as u64 };
        }
        h
    }

    /// Deterministic pseudo-noise in `−a..=a` from the SplitMix64 finaliser.
    pub(crate) fn noise(i: usize, salt: u64, a: u64) -> i64 {
        (crate::rng::mix64(i as u64 ^ salt.wrapping_mul(0x9e37_79b9_7f4a_7c15)) % (2 * a + 1)) as i64 - a as i64
    }

    fn add_noise(h: &mut [u64], salt: u64, a: u64) {
        for (i, x) in h.iter_mut().enumerate() {
            *x = (*x as i64 + noise(i, salt, a)) as u64;
        }
    }

    #[test]
    fn sawtooth_four_ripples() {
        // Rise 1 grain/site over 30 sites, drop 3 grains/site over 10 sites.
        let h = sawtooth(4, 30, 10, 1, 10, 0);
        let r = segment(&h, &Segmentation::default());
        assert_eq!(r.len(), 4, "{r:?}");
        for (k, rip) in r.iter().enumerate() {
            // The moving average alone would put the crest one site upwind
            // and the trough one site downwind (σ = 28/12); the raw
            // refinement must recover the exact corners, hence σ exactly 3.
            assert_eq!(rip.crest, 40 * k + 30);
            assert_eq!(rip.trough_up, 40 * k);
            assert_eq!(rip.trough_down, (40 * k + 40) % 160);
            assert_eq!((rip.stoss, rip.lee), (30, 10));
            assert_eq!(rip.height, 30.0);
            assert_eq!(rip.sigma(), 3.0);
        }
        // Shared troughs.
        for k in 0..4 {
            assert_eq!(r[k].trough_down, r[(k + 1) % 4].trough_up);
        }
        let s = stats(&h, &Segmentation::default());
        assert_eq!(s.count, 4);
        assert_eq!(s.wavelength_count, Some(40.0));
        assert_eq!(s.wavelength_spectral, Some(40.0));
        assert_eq!(s.sigma_median, Some(3.0));
        assert_eq!(s.sigma_mean, Some(3.0));
        assert_eq!(s.height_mean, Some(30.0));
        let theta = s.repose_mean.unwrap();
        assert!((theta - (3.0f64).atan()).abs() < 1e-12, "{theta}");
    }

    #[test]
    fn noisy_sawtooth_keeps_four_ripples() {
        let p = Segmentation::default();
        // ±1 grain of noise. Window sums of the clean profile: 191 at the
        // smoothed crest 29, 190/188 at 28/30, ≤ 185 elsewhere; 59 at the
        // smoothed trough 1, ≤ 69 only on −1..=3. Noise moves a window sum
        // by ≤ 5, so the smoothed crest is where the clean sum is ≥ 191 − 10
        // (28..=30) and the smoothed trough where it is ≤ 59 + 10 (−1..=3).
        // Both ±2 refinement windows then contain the true corner (30, 0),
        // so the raw winner is within 2 grains of it: crest ∈ 28..=30,
        // trough ∈ 0..=2. Hence stoss ∈ 26..=30, lee ∈ 10..=14 and
        // σ ∈ [26/14, 3].
        for salt in 0..20 {
            let mut h = sawtooth(4, 30, 10, 1, 10, 0);
            add_noise(&mut h, salt, 1);
            let r = segment(&h, &p);
            assert_eq!(r.len(), 4, "salt {salt}");
            for (k, r) in r.iter().enumerate() {
                assert!((40 * k + 28..=40 * k + 30).contains(&r.crest), "salt {salt}: {r:?}");
                assert!((40 * k..=40 * k + 2).contains(&r.trough_up), "salt {salt}: {r:?}");
                assert!((26..=30).contains(&r.stoss) && (10..=14).contains(&r.lee), "salt {salt}: {r:?}");
            }
            let s = summarize(&h, &r);
            let sigma = s.sigma_median.unwrap();
            assert!((26.0 / 14.0..=3.0).contains(&sigma), "salt {salt}: {sigma}");
            assert_eq!(s.wavelength_spectral, Some(40.0));
        }
        // ±2 grains: still exactly four ripples of wavelength 40.
        for salt in 0..20 {
            let mut h = sawtooth(4, 30, 10, 1, 10, 0);
            add_noise(&mut h, salt, 2);
            let s = stats(&h, &p);
            assert_eq!((s.count, s.wavelength_spectral), (4, Some(40.0)), "salt {salt}");
        }
    }

    #[test]
    fn noisy_flat_bed_has_no_ripples() {
        for (n, salt) in [(1000usize, 1u64), (4096, 2), (65536, 3)] {
            let mut h = vec![100u64; n];
            add_noise(&mut h, salt, 2);
            assert!(h.contains(&98) && h.contains(&102));
            let s = stats(&h, &Segmentation::default());
            assert_eq!(s.count, 0, "n={n}");
            assert_eq!(s.wavelength_count, None);
            assert_eq!(s.sigma_median, None);
            assert_eq!(s.sigma_mean, None);
            assert_eq!(s.repose_mean, None);
            assert_eq!(s.height_mean, None);
            // Rough but not flat: the spectral wavelength is determined.
            assert!(s.wavelength_spectral.is_some());
        }
        // A lower prominence does find noise "ripples": the default matters.
        let mut h = vec![100u64; 4096];
        add_noise(&mut h, 2, 2);
        assert!(!segment(&h, &Segmentation { width: 5, prominence: 1.0 }).is_empty());
    }

    #[test]
    fn sub_prominence_bump_does_not_split_a_ripple() {
        let mut h = sawtooth(2, 30, 10, 1, 10, 0);
        // A 3-grain notch half-way up the first stoss slope.
        h[14..17].iter_mut().for_each(|x| *x -= 3);
        let r = segment(&h, &Segmentation::default());
        assert_eq!(r.len(), 2, "{r:?}");
        assert_eq!((r[0].crest, r[0].stoss, r[0].lee), (30, 30, 10));
        // A one-site pit or spike of 6 grains on the stoss exceeds the
        // prominence on the raw profile, but the moving average spreads it
        // over 5 windows (the smoothed slope only flattens by 0.2 grain), so
        // the ripple is not split.
        for delta in [-6i64, 6] {
            let mut h = sawtooth(2, 30, 10, 1, 10, 0);
            h[15] = (h[15] as i64 + delta) as u64;
            assert_eq!(segment(&h, &Segmentation { width: 1, prominence: 4.0 }).len(), 3, "raw, {delta}");
            let r = segment(&h, &Segmentation::default());
            assert_eq!(r.len(), 2, "{delta}: {r:?}");
            assert_eq!((r[0].crest, r[0].stoss, r[0].lee), (30, 30, 10));
        }
        // A deep notch (10 grains) is a ripple of its own.
        let mut h = sawtooth(2, 30, 10, 1, 10, 0);
        h[12..18].iter_mut().for_each(|x| *x -= 10);
        assert_eq!(segment(&h, &Segmentation::default()).len(), 3);
    }

    /// Flat plateaus of `len` sites at the given heights, one after the
    /// other around the lattice.
    fn plateaus(levels: &[u64], len: usize) -> Vec<u64> {
        levels.iter().flat_map(|&l| std::iter::repeat_n(l, len)).collect()
    }

    #[test]
    fn hysteresis_needs_a_rise_and_a_fall_of_more_than_the_prominence() {
        // Plateaus of 10 sites, at least twice the window: a window covers
        // at most two neighbouring plateaus, so between plateau centres the
        // smoothed profile moves monotonically from one height to the next
        // and its only extrema are the plateaus, at exactly their heights
        // (window sums `w · level`, against a threshold `w · 4`). The walk
        // starts on the plateau at 0.
        for width in [1, 5] {
            let p = Segmentation { width, prominence: 4.0 };
            let count = |levels: &[u64]| segment(&plateaus(levels, 10), &p).len();
            // 0 → 10 → 3 → R → 0: the crest at 10 is confirmed by the fall
            // to 3 (7 > 4). The rise from 3 to R = 7 is exactly the
            // prominence: 3 is not confirmed as a trough, so 7 is not a
            // second crest and the walk ends back at 0 with one ripple. At
            // R = 8 the rise is 5 > 4: 3 is a trough and 8 a crest (the fall
            // from 8 to 0 confirms it), two ripples.
            assert_eq!(count(&[0, 10, 3, 7]), 1, "width {width}: a rise of exactly 4 grains");
            assert_eq!(count(&[0, 10, 3, 8]), 2, "width {width}: a rise of 5 grains");
            // 0 → F → 3 → 10 → 0: the fall from F to 3 decides whether F is
            // a crest of its own. F = 7 falls exactly 4 grains: one ripple
            // (crest 10); F = 8 falls 5: two ripples (crests F and 10).
            assert_eq!(count(&[0, 7, 3, 10]), 1, "width {width}: a fall of exactly 4 grains");
            assert_eq!(count(&[0, 8, 3, 10]), 2, "width {width}: a fall of 5 grains");
            // A lone bump: relief 4 gives no ripple, relief 5 one.
            assert_eq!(count(&[0, 4]), 0, "width {width}: relief of exactly 4 grains");
            assert_eq!(count(&[0, 5]), 1, "width {width}: relief of 5 grains");
        }
    }

    #[test]
    fn one_ripple_spanning_the_lattice() {
        for offset in [0, 5, 50, 63] {
            let h = sawtooth(1, 48, 16, 1, 3, offset);
            let r = segment(&h, &Segmentation::default());
            assert_eq!(r.len(), 1, "offset {offset}: {r:?}");
            let r = r[0];
            assert_eq!(r.trough_up, offset % 64);
            assert_eq!(r.trough_down, r.trough_up);
            assert_eq!(r.crest, (offset + 48) % 64);
            assert_eq!((r.stoss, r.lee), (48, 16));
            assert_eq!(r.height, 48.0);
            let s = stats(&h, &Segmentation::default());
            assert_eq!(s.wavelength_count, Some(64.0));
            assert_eq!(s.wavelength_spectral, Some(64.0));
            assert_eq!(s.sigma_median, Some(3.0));
        }
    }

    #[test]
    fn wrap_around_ripple_straddling_zero() {
        // Troughs at 25, 65, 105, 145: the last ripple rises from 145 over
        // index 0 to its crest at 15 and falls to 25.
        let h = sawtooth(4, 30, 10, 1, 10, 25);
        let r = segment(&h, &Segmentation::default());
        assert_eq!(r.len(), 4);
        assert_eq!(r.iter().map(|r| r.crest).collect::<Vec<_>>(), vec![15, 55, 95, 135]);
        assert_eq!((r[0].trough_up, r[0].trough_down), (145, 25));
        assert!(r.iter().all(|r| (r.stoss, r.lee) == (30, 10)));
        // Lee straddling zero instead: crest at 155, trough at 5.
        let h = sawtooth(4, 30, 10, 1, 10, 5);
        let r = segment(&h, &Segmentation::default());
        assert_eq!(r.iter().map(|r| r.crest).collect::<Vec<_>>(), vec![35, 75, 115, 155]);
        assert_eq!((r[3].trough_up, r[3].trough_down), (125, 5));
        assert!(r.iter().all(|r| (r.stoss, r.lee) == (30, 10)));
        assert_eq!(stats(&h, &Segmentation::default()).sigma_mean, Some(3.0));
    }

    #[test]
    fn flat_plateaus_resolve_to_midpoints() {
        // Two ripples on a flat bed with 5-site flat crests (30..=34 and
        // 80..=84): the crests are the plateau midpoints.
        let mut h = vec![10u64; 100];
        for (start, cr) in [(20usize, 30usize), (70, 80)] {
            for (j, x) in h[start..cr].iter_mut().enumerate() {
                *x = 10 + j as u64 * 2; // 10..=28
            }
            h[cr..cr + 5].fill(30);
            for (j, x) in h[cr + 5..cr + 9].iter_mut().enumerate() {
                *x = 25 - j as u64 * 5; // 25, 20, 15, 10
            }
        }
        let r = segment(&h, &Segmentation::default());
        assert_eq!(r.len(), 2, "{r:?}");
        assert_eq!(r.iter().map(|r| r.crest).collect::<Vec<_>>(), vec![32, 82]);
        assert_eq!(r.iter().map(|r| r.height).collect::<Vec<_>>(), vec![20.0, 20.0]);
    }

    #[test]
    fn flat_crests_and_troughs_of_odd_and_even_length_resolve_to_their_middle() {
        // Two ripples on bedrock (N = 100): rises of 2 grains per site over
        // 10 sites, flat crests of 20 grains on 20..=30 (11 sites) and 60..=71
        // (12 sites), falls 16, 12, 8, 4 to 0.
        let mut h = vec![0u64; 100];
        for (rise, top, len) in [(10usize, 20usize, 11usize), (50, 60, 12)] {
            for j in 0..10 {
                h[rise + j] = 2 * j as u64;
            }
            h[top..top + len].fill(20);
            for (j, x) in h[top + len..top + len + 4].iter_mut().enumerate() {
                *x = 16 - 4 * j as u64;
            }
        }
        // Windows of 5 sites lie wholly on a crest for the 7 centres 22..=28
        // and the 8 centres 62..=69: the smoothed crests are their middles,
        // 25 and 62 + (8 − 1)/2 = 65 (the upwind one of the middle pair). The
        // smoothed bed is 0 for the 12 centres 37..=48 between the ripples
        // (trough 37 + 11/2 = 42) and for the 31 centres 78..=99, 0..=8
        // across the wrap (trough 78 + 30/2 = 93). The raw profile is flat
        // within 2 sites of each, so the refinement keeps them.
        let r = segment(&h, &Segmentation::default());
        let sites: Vec<_> = r.iter().map(|r| (r.trough_up, r.crest, r.trough_down)).collect();
        assert_eq!(sites, [(93, 25, 42), (42, 65, 93)]);
    }

    #[test]
    fn the_walk_starts_in_the_middle_of_a_lowest_stretch_across_the_wrap() {
        // No smoothing. The lowest stretch is 16..=19, 0..=7 (12 sites, from
        // 4 sites before index 0 to 7 after it): its middle, 5 sites on from
        // 16, is site 1, the trough of the one ripple (8..=15, up to 10).
        let mut h = vec![0u64; 20];
        h[8..16].copy_from_slice(&[2, 5, 8, 10, 10, 7, 4, 1]);
        let r = segment(&h, &Segmentation { width: 1, prominence: 4.0 });
        assert_eq!(r.len(), 1, "{r:?}");
        assert_eq!((r[0].trough_up, r[0].crest, r[0].trough_down), (1, 11, 1));
    }

    #[test]
    fn refinement_stays_strictly_inside_its_arc() {
        // Around centre 3, two sites either way, inside the arc (1, 1 + 4):
        // sites 2, 3 and 4 are candidates; 1 (the arc's start), 5 (its end)
        // and beyond are not, however high or low.
        let h = [50, 60, 9, 8, 7, 70, 0, 0];
        assert_eq!(refine(&h, 3, 2, 1, 4, true), 2);
        assert_eq!(refine(&h, 3, 2, 1, 4, false), 4);
        // The whole lattice but the start: everything within reach counts.
        assert_eq!(refine(&h, 3, 2, 0, 8, true), 5);
        assert_eq!(refine(&h, 3, 2, 6, 8, true), 5);
        // Ties keep the nearest site, then the upwind one.
        let flat = [5, 0, 0, 0, 0, 0, 5, 5];
        assert_eq!(refine(&flat, 3, 2, 7, 8, false), 3);
        assert_eq!(refine(&[1, 2, 1, 2, 1], 2, 2, 0, 5, true), 1);
    }

    #[test]
    fn a_trough_is_refined_only_between_its_own_two_smoothed_crests() {
        // Width 3, prominence 4 (12 on window sums). The window sums are
        //   site  0  1  2  3  4  5 6  7  8  9 10 11 12 13 14 15 16 17
        //   h     0  0 10 30 10  0 0  5 40  0 10  5 40 10  0  0  0  0
        //   sum   0 10 40 50 40 10 5 45 45 50 15 55 55 50 10  0  0  0
        // The walk starts at 16 (middle of the lowest stretch 15..=17, 0) and
        // confirms the crest 3, the trough 6, the crest 9 (50 falls to 15),
        // the trough 10 (15 rises to 55) and the crest 11 (the plateau
        // 11..=12 falls to 10 at 14). The trough between the smoothed crests
        // 9 and 11 can only be site 10, although site 9, one site away, is
        // lower (0 grains); its ripple's crest is then the highest of 11 and
        // 12, site 12.
        let h = [0, 0, 10, 30, 10, 0, 0, 5, 40, 0, 10, 5, 40, 10, 0, 0, 0, 0];
        let r = segment(&h, &Segmentation { width: 3, prominence: 4.0 });
        let sites: Vec<_> = r.iter().map(|r| (r.trough_up, r.crest, r.trough_down)).collect();
        assert_eq!(sites, [(16, 3, 6), (6, 8, 10), (10, 12, 16)]);
    }

    /// A ripple with the given stoss and lee (the sites do not matter to
    /// the summary).
    fn ripple(stoss: usize, lee: usize, height: f64) -> Ripple {
        Ripple { crest: 0, height, trough_up: 0, trough_down: 0, stoss, lee }
    }

    #[test]
    fn summaries_of_known_ripples() {
        let h = vec![0u64; 40];
        // σ = 1, 5, 2, 3 (in that order): sorted 1, 2, 3, 5, median
        // (2 + 3)/2 = 2.5, mean 11/4.
        let r = [ripple(4, 4, 1.0), ripple(10, 2, 3.0), ripple(6, 3, 2.0), ripple(9, 3, 6.0)];
        let s = summarize(&h, &r);
        assert_eq!((s.count, s.wavelength_count), (4, Some(10.0)));
        assert_eq!((s.sigma_median, s.sigma_mean, s.height_mean), (Some(2.5), Some(2.75), Some(3.0)));
        // Odd count: the middle one, 3.
        let s = summarize(&h, &r[1..]);
        assert_eq!(s.sigma_median, Some(3.0));
        // A flat bed has no spectral wavelength.
        assert_eq!(s.wavelength_spectral, None);
    }

    #[test]
    fn structure_factor_known_values() {
        // 0, 2, 0, 2: deviations ∓1, X_2 = Σ (−1)^j x_j = −4, S(2) = 16/4 = 4,
        // S(1) = 0 (exact in the radix-2 transform).
        assert_eq!(structure_factor(&[0, 2, 0, 2]), [0.0, 0.0, 4.0]);
        // 0, 3 repeated over 6 sites (Bluestein): X_3 = −9, S(3) = 81/6.
        let s = structure_factor(&[0, 3, 0, 3, 0, 3]);
        assert_eq!(s.len(), 4);
        for (k, want) in [(1, 0.0), (2, 0.0), (3, 13.5)] {
            assert!((s[k] - want).abs() < 1e-9, "S({k}) = {}", s[k]);
        }
        // A single grain: |X_k| = 1 for every k ≥ 1, S = 1/4 at k = 1 and 2.
        // On the exact tie the smaller wavenumber wins.
        assert_eq!(structure_factor(&[1, 0, 0, 0]), [0.0, 0.25, 0.25]);
        assert_eq!(dominant_wavenumber(&[1, 0, 0, 0]), Some(1));
    }

    #[test]
    fn structure_factor_ignores_a_constant_height() {
        // h and h + 10^9 have the same deviations from their means (both
        // means, 2 and 10^9 + 2, are exact), so the same spectrum, to the bit.
        let h = [0u64, 1, 5, 2, 3, 0, 4, 1];
        let high: Vec<u64> = h.iter().map(|x| x + 1_000_000_000).collect();
        assert_eq!(structure_factor(&high), structure_factor(&h));
        let h = [0u64, 1, 5, 2, 3, 0, 4, 1, 2, 2];
        let high: Vec<u64> = h.iter().map(|x| x + 1_000_000_000).collect();
        assert_eq!(structure_factor(&high), structure_factor(&h));
    }

    #[test]
    fn large_lattice_structure_factor_and_count() {
        // N = 65536, wavelength 64 (power-of-two FFT) and N = 65000 (Bluestein).
        let h = sawtooth(1024, 48, 16, 1, 1000, 7);
        let s = stats(&h, &Segmentation::default());
        assert_eq!((s.count, s.wavelength_count, s.wavelength_spectral), (1024, Some(64.0), Some(64.0)));
        let h = sawtooth(1625, 30, 10, 1, 1000, 3);
        let s = stats(&h, &Segmentation::default());
        assert_eq!((s.count, s.wavelength_spectral), (1625, Some(40.0)));
    }

    #[test]
    fn degenerate_inputs_do_not_panic() {
        let p = Segmentation::default();
        let weird = [
            Segmentation { width: 0, prominence: 0.0 },
            Segmentation { width: 4, prominence: -1.0 },
            Segmentation { width: 1000, prominence: f64::NAN },
            Segmentation { width: usize::MAX, prominence: f64::INFINITY },
        ];
        let profiles: Vec<Vec<u64>> = vec![
            vec![],
            vec![7],
            vec![0, 100],
            vec![100, 0, 100],
            vec![5; 10],
            vec![u64::MAX; 9],
            vec![0, u64::MAX, 0, u64::MAX, 0, 0, u64::MAX],
            (0..20).map(|i| if i % 2 == 0 { 0 } else { 50 }).collect(),
        ];
        for h in &profiles {
            for q in std::iter::once(&p).chain(&weird) {
                let r = segment(h, q);
                let s = summarize(h, &r);
                for rip in &r {
                    assert!(rip.stoss >= 1 && rip.lee >= 1 && rip.stoss + rip.lee <= h.len().max(2));
                    assert!(rip.crest < h.len() && rip.trough_up < h.len() && rip.trough_down < h.len());
                }
                for (_, v) in s.columns() {
                    if let Some(x) = v.as_f64() {
                        assert!(x.is_finite(), "{h:?} {q:?} {s:?}");
                    }
                }
                assert_eq!(s.count, r.len());
            }
        }
        assert_eq!(stats(&[], &p).wavelength_spectral, None);
        assert_eq!(stats(&[7], &p).wavelength_spectral, None);
        assert_eq!(stats(&[5; 10], &p).wavelength_spectral, None);
        assert_eq!(structure_factor(&[]), Vec::<f64>::new());
        // Two sites: one ripple of stoss 1 and lee 1 (window clamped to 1).
        let r = segment(&[0, 100], &p);
        assert_eq!(r.len(), 1);
        assert_eq!((r[0].trough_up, r[0].crest, r[0].stoss, r[0].lee), (0, 1, 1, 1));
        assert_eq!(stats(&[0, 100], &p).wavelength_spectral, Some(2.0));
    }

    #[test]
    fn deterministic() {
        let mut h = sawtooth(13, 27, 9, 1, 50, 11);
        add_noise(&mut h, 9, 3);
        let a = stats(&h, &Segmentation::default());
        let b = stats(&h, &Segmentation::default());
        assert_eq!(format!("{a:?}"), format!("{b:?}"));
    }
}
