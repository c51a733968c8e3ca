//! The Bagnoli–Fanelli–Sguanci model: erosion and deposition by Metropolis
//! rates against the mean height of a shifted window, and transport.
//!
//! Window of site `i`: the `R` sites `i − S − ⌊R/2⌋ + k (mod N)`, `k < R`.
//! With `Σ` the window sum, the energy changes are `ΔE = k/R` with the exact
//! integers `k_er = 2Σ − 2R·h_i + R` and `k_dep = 2R·h_i − 2Σ + R`.

mod sequential;
mod slide;
mod synchronous;

use crate::binomial;
use crate::lattice::Cell;
use crate::metropolis::{Accept, AcceptTable, ThresholdTable};
use crate::rng::{Positions, substream, unit_open0};
use crate::update::{Effects, Order, Sampler};
use rand::Rng;

pub use sequential::{Sequential, random_order_uses_tree};
pub use slide::Lanes;
pub use synchronous::{Synchronous, buffer_bytes as synchronous_buffer_bytes};

/// BFS parameters in core form (validated by the scene layer).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BfsParams {
    /// `R ≥ 1`. `R > N` is defined: the window wraps and counts sites with
    /// multiplicity, so `h_m` is still the mean of `R` heights.
    pub window: u64,
    /// `S`, any integer; only `S mod N` matters. Positive shifts upwind.
    pub shift: i64,
    pub beta_erosion: f64,
    pub beta_deposition: f64,
    /// A planted defect, for calibrating the acceptance suite only.
    pub defect: Defect,
}

/// Deliberate errors the acceptance suite must detect (its calibration
/// plants them; no scene can select them). Defects that are scene changes
/// (a flipped `S`, swapped `β`s, transport off) need no kernel support.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Defect {
    #[default]
    None,
    /// `ΔE` without its `+½`: `k_er = 2Σ − 2R·h`, `k_dep = 2R·h − 2Σ`.
    DropHalf,
    /// `P_dep` frozen at its flat-bed value `exp(−β_d)` (`k_dep = R`).
    FrozenDeposition,
}

/// Where each site's window lies, reduced modulo `N` once per scene.
#[derive(Clone, Copy, Debug)]
pub struct Geometry {
    pub sites: usize,
    /// Window start of site `i` is `(i + offset) mod N`.
    pub offset: usize,
    /// `R = cycles·N + rem`: every site counts `cycles` times, plus `rem`
    /// sites from the window start.
    pub cycles: u64,
    pub rem: usize,
    /// How many times site `i` lies in its own window (the same for all i).
    pub self_count: u64,
}

impl Geometry {
    pub fn new(sites: usize, window: u64, shift: i64) -> Geometry {
        let n = sites as i128;
        let offset = (-(shift as i128) - (window / 2) as i128).rem_euclid(n) as usize;
        // Site i sits at position a = (N − offset) mod N of its window and
        // recurs every N positions while the position is below R.
        let a = ((sites - offset) % sites) as u64;
        let self_count = if a < window { (window - 1 - a) / sites as u64 + 1 } else { 0 };
        Geometry { sites, offset, cycles: window / sites as u64, rem: (window % sites as u64) as usize, self_count }
    }

    #[inline]
    pub fn start(&self, i: usize) -> usize {
        let s = i + self.offset;
        if s >= self.sites { s - self.sites } else { s }
    }

    /// The window sum of the window starting at `w`, computed directly.
    /// `total` is `Σh` (only read when `R ≥ N`).
    pub fn sum_at<C: Cell>(&self, h: &[C], w: usize, total: u64) -> u64 {
        // At most two runs of consecutive sites: to the end of the lattice,
        // then from its start.
        let first = self.rem.min(self.sites - w);
        let wrapped = self.rem - first;
        self.cycles * total + C::run_sum(&h[w..w + first]) + C::run_sum(&h[..wrapped])
    }
}

/// A sliding window sum: `Σ` of the current site's window, kept exact while
/// the current site moves by one in either direction.
#[derive(Clone, Copy, Debug)]
pub struct Slider {
    pub sum: u64,
    /// First site of the window, and the site just past its end.
    lo: usize,
    hi: usize,
    n: usize,
}

impl Slider {
    pub fn at<C: Cell>(geo: &Geometry, h: &[C], i: usize, total: u64) -> Slider {
        let lo = geo.start(i);
        let hi = (lo + geo.rem) % geo.sites;
        Slider { sum: geo.sum_at(h, lo, total), lo, hi, n: geo.sites }
    }

    /// Move to the next site (with the wind).
    #[inline]
    pub fn forward<C: Cell>(&mut self, h: &[C]) {
        // Window(i+1) = window(i) − {lo} + {lo + R}; lo + R ≡ hi (mod N).
        self.sum = self.sum - h[self.lo].into() + h[self.hi].into();
        self.lo = if self.lo + 1 == self.n { 0 } else { self.lo + 1 };
        self.hi = if self.hi + 1 == self.n { 0 } else { self.hi + 1 };
    }

    /// The window sums of `out.len()` consecutive sites from the current
    /// one, moving past them. The window's ends advance through at most
    /// three runs that wrap neither end, each a plain zip.
    #[inline]
    pub fn fill<C: Lanes>(&mut self, h: &[C], out: &mut [u64]) {
        let mut done = 0;
        while done < out.len() {
            let m = (out.len() - done).min(self.n - self.lo).min(self.n - self.hi);
            // Each site's sum is the one before the slide.
            out[done] = self.sum;
            let (leave, enter) = (&h[self.lo..self.lo + m], &h[self.hi..self.hi + m]);
            self.sum = slide::slide(self.sum, &leave[..m - 1], &enter[..m - 1], &mut out[done + 1..done + m]);
            self.sum = self.sum + h[self.hi + m - 1].into() - h[self.lo + m - 1].into();
            self.lo = if self.lo + m == self.n { 0 } else { self.lo + m };
            self.hi = if self.hi + m == self.n { 0 } else { self.hi + m };
            done += m;
        }
    }

    /// Move to the previous site (against the wind).
    #[inline]
    pub fn backward<C: Cell>(&mut self, h: &[C]) {
        self.lo = if self.lo == 0 { self.n - 1 } else { self.lo - 1 };
        self.hi = if self.hi == 0 { self.n - 1 } else { self.hi - 1 };
        self.sum = self.sum + h[self.lo].into() - h[self.hi].into();
    }
}

/// The per-site rule, shared by every update order. The energy numerators
/// are `k_dep = 2·((R·h − Σ) & dep_mask) + dep_c` and
/// `k_er = 2·(Σ − R·h) + er_c`: `dep_mask` is all ones and both constants
/// `R` for the model, and they differ only for a planted [`Defect`], so a
/// defect costs no branch.
#[derive(Clone, Debug)]
pub struct Rule {
    r: i64,
    dep_mask: i64,
    dep_c: i64,
    er_c: i64,
    dep: AcceptTable,
    /// The binomial search's constants for the deposition acceptances.
    dep_rows: binomial::SearchRows,
    ero: ThresholdTable,
    /// Change of `k_dep` per grain the site itself deposits: `2R − 2·self_count`.
    dep_step: i64,
    /// Change of the window sum per grain the site gains or loses.
    pub self_count: u64,
}

impl Rule {
    pub fn new(p: &BfsParams, geo: &Geometry) -> Rule {
        let r = p.window as i64;
        let half = if p.defect == Defect::DropHalf { 0 } else { r };
        let frozen = p.defect == Defect::FrozenDeposition;
        let dep_c = if frozen { r } else { half };
        Rule {
            r,
            dep_mask: if frozen { 0 } else { -1 },
            dep_c,
            er_c: half,
            // Numerators have the parity of their constant (the `h` and `Σ`
            // coefficients are even).
            dep: AcceptTable::for_window(p.beta_deposition / p.window as f64, p.window, dep_c),
            dep_rows: binomial::SearchRows::build(p.beta_deposition / p.window as f64, dep_c),
            ero: ThresholdTable::for_window(p.beta_erosion / p.window as f64, p.window, half),
            dep_step: if frozen { 0 } else { 2 * r - 2 * geo.self_count as i64 },
            self_count: geo.self_count,
        }
    }

    /// `(R·h − Σ) & dep_mask`: `k_dep` is twice it plus `dep_c`.
    #[inline]
    fn dep_part(&self, h: u64, sum: u64) -> i64 {
        (self.r * h as i64 - sum as i64) & self.dep_mask
    }

    #[inline]
    pub fn k_dep(&self, h: u64, sum: u64) -> i64 {
        2 * self.dep_part(h, sum) + self.dep_c
    }

    #[inline]
    pub fn k_er(&self, h: u64, sum: u64) -> i64 {
        2 * (sum as i64 - self.r * h as i64) + self.er_c
    }

    #[inline]
    pub fn p_dep(&self, h: u64, sum: u64) -> Accept {
        self.dep.get(self.k_dep(h, sum))
    }

    /// Whether a site erodes one grain, from its draw; a bare site (`h = 0`)
    /// erodes none, and it and a certain erosion take no draw (see
    /// [`Deposit`]).
    #[inline]
    pub fn erodes(&self, h: u64, sum: u64, draw: impl FnOnce() -> u64) -> bool {
        if h == 0 {
            return false;
        }
        // k_er = 2x + c, and its index (k_er >> 1) + 1 = x + (c >> 1) + 1.
        let x = sum as i64 - self.r * h as i64;
        let k = 2 * x + self.er_c;
        k <= 0 || self.ero.accepts_at(k, (x + (self.er_c >> 1) + 1) as usize, draw)
    }
}

/// Number of the `n` flowing grains of a site that deposit, from its draw.
/// A trait so each sampler is a separate monomorphised kernel.
///
/// The draw is a closure, called only when the outcome is random: never
/// for `n = 0` (no grains deposit none whatever the draw; on a developed
/// bed most sites have none), and by the exact samplers
/// not for a certain or impossible deposit either. The kernels compute
/// draws by position, so skipping one changes no value.
pub trait Deposit: Send + Sync + 'static {
    /// The sampler's body, for the synchronous pass's tight loop, where
    /// inlining its common path pays (implementations mark it
    /// `#[inline(always)]`).
    fn deposits_inline(rule: &Rule, n: u64, h: u64, sum: u64, draw: impl FnOnce() -> u64) -> u64;

    /// The same as an ordinary call, for the sequential visit, where
    /// inlining the sampler costs (ascending 100 → 135).
    #[inline]
    fn deposits(rule: &Rule, n: u64, h: u64, sum: u64, draw: impl FnOnce() -> u64) -> u64 {
        Self::deposits_inline(rule, n, h, sum, draw)
    }

    /// Deposition of one chunk of the synchronous step against start-of-step
    /// heights `h` (window sums `sums`, draws `g`): each site's deposits
    /// taken from `n`, `h + d` written to `post`. Site by site, as
    /// [`Deposit::deposits_inline`] decides them; a sampler may settle its
    /// common outcomes faster, with the same values.
    #[inline]
    fn deposit_chunk<C: Cell>(rule: &Rule, g: &Positions, sums: &[u64], h: &[C], n: &mut [C], post: &mut [C]) {
        let len = h.len();
        let (sums, n, post) = (&sums[..len], &mut n[..len], &mut post[..len]);
        for j in 0..len {
            let (hj, nj): (u64, u64) = (h[j].into(), n[j].into());
            // A site without flowing grains writes nothing else. One store
            // of the height in each branch: a store before the branch and
            // another in it cost one more at every site with grains.
            if nj != 0 {
                let d = Self::deposits_inline(rule, nj, hj, sums[j], move || g.at(j));
                n[j] = C::of(nj - d);
                post[j] = C::of(hj + d);
            } else {
                post[j] = h[j];
            }
        }
    }
}

pub struct BinomialDeposit;
pub struct PerGrainDeposit;
pub struct Grain16Deposit;

impl Deposit for BinomialDeposit {
    /// The common outcomes from the tables: a certain move (no draw), then
    /// no rarer outcome (`metropolis::NoRarer`), then no rarer outcome or
    /// one, from the draw's top bits and the row of the numerator and the
    /// trials (`binomial::Firsts`); the rest by the whole sampler.
    #[inline(always)]
    fn deposits_inline(rule: &Rule, n: u64, h: u64, sum: u64, draw: impl FnOnce() -> u64) -> u64 {
        // No flowing grains, no lookup and no draw.
        if n == 0 {
            return 0;
        }
        let x = rule.dep_part(h, sum);
        let k = 2 * x + rule.dep_c;
        if k <= 0 {
            return n;
        }
        // Index (k >> 1) + 1 = x + (c >> 1) + 1 (k > 0, so at least 1).
        let i = (x + (rule.dep_c >> 1) + 1) as usize;
        let Some(z) = rule.dep.no_rarer_entries().get(i) else { return deposits_rest(rule, n, k, draw) };
        let d = draw();
        // Small means: no rarer outcome, from the rarer side's probability
        // alone, in integers. The loader's mass bound keeps `n` below 2^63.
        if let Some(deposits) = z.deposits(n, d) {
            return deposits;
        }
        // Larger ones, from the thresholds of the first two outcomes; the
        // clamps land numerators past the rows, and counts past the
        // columns, on [0, 0], which decides nothing.
        let e = rule.dep_rows.firsts()[i.min(FIRSTS_ROWS - 1)][(n as usize).min(FIRSTS_LAST)];
        binomial::first_deposits(e, n, (d >> 48) as u16).unwrap_or_else(|| deposits_rest(rule, n, k, move || d))
    }
}

use binomial::{FIRSTS_LAST, FIRSTS_ROWS};

/// The deposits of `n` grains at numerator `k > 0` by the whole sampler,
/// with the tables' constants where they hold them.
#[inline(never)]
fn deposits_rest(rule: &Rule, n: u64, k: i64, draw: impl FnOnce() -> u64) -> u64 {
    binomial::sample_with(n, rule.dep.get(k), || rule.dep_rows.get(k), draw)
}

/// Most flowing grains per site that [`Grain16Deposit`] tries one by one
/// (four 16-bit slices of one 64-bit draw).
pub const GRAIN16_MAX: u64 = 4;

impl Deposit for Grain16Deposit {
    #[inline(always)]
    fn deposits_inline(rule: &Rule, n: u64, h: u64, sum: u64, draw: impl FnOnce() -> u64) -> u64 {
        if n == 0 {
            return 0;
        }
        if n > GRAIN16_MAX {
            return BinomialDeposit::deposits_inline(rule, n, h, sum, draw);
        }
        // Grain j deposits when slice j of the draw, u_j·2^-16, is below
        // P, i.e. u_j < P·2^16 (exact in floats: u_j and the power-of-two
        // scaling are exact), so P acts as if rounded up to the 2^-16 grid.
        // P = 1 deposits every grain and P = 0 none, whatever the draw.
        let p = rule.p_dep(h, sum).p;
        if p == 1.0 {
            return n;
        }
        if p == 0.0 {
            return 0;
        }
        let (draw, x) = (draw(), p * 65536.0);
        let mut d = 0;
        for j in 0..n {
            d += ((((draw >> (16 * j)) & 0xffff) as f64) < x) as u64;
        }
        d
    }
}

impl Deposit for PerGrainDeposit {
    fn deposits_inline(rule: &Rule, n: u64, h: u64, sum: u64, draw: impl FnOnce() -> u64) -> u64 {
        if n == 0 {
            return 0;
        }
        per_grain(rule, n, rule.k_dep(h, sum), draw())
    }
}

/// The per-grain reading of the paper's deposition loop: grains are tried
/// one at a time, each deposit raising `k_dep` by `dep_step`. Failures do
/// not change the state, so the failures before each deposit are drawn at
/// once (geometric), and runs of deposits whose probability is exactly 1 in
/// floating point are taken in one go: the cost is O(deposits with p < 1).
/// `n > 0`.
fn per_grain(rule: &Rule, n: u64, k0: i64, draw: u64) -> u64 {
    if rule.dep_step == 0 {
        // The probability cannot change: this is exactly a binomial.
        return binomial::sample(n, rule.dep.get(k0), || draw);
    }
    let b = &rule.dep;
    let step = rule.dep_step;
    let mut g = substream(draw);
    let (mut left, mut d, mut k) = (n, 0u64, k0);
    while left > 0 {
        let a = b.get(k);
        if a.p == 1.0 {
            // Largest run j ≤ left with p(k + (j−1)·step) == 1; p falls in k.
            let (mut lo, mut hi) = (1u64, left);
            while lo < hi {
                let mid = lo + (hi - lo).div_ceil(2);
                if b.get(k + (mid - 1) as i64 * step).p == 1.0 { lo = mid } else { hi = mid - 1 }
            }
            d += lo;
            left -= lo;
            k += lo as i64 * step;
            continue;
        }
        if a.p == 0.0 {
            break;
        }
        let ln_fail = if a.p < 0.5 { libm::log1p(-a.p) } else { libm::log(a.q) };
        let fails = libm::floor(libm::log(unit_open0(g.next_u64())) / ln_fail);
        // A NaN count of failures (it cannot arise for 0 < p < 1) stops too.
        if fails.is_nan() || fails >= left as f64 {
            break;
        }
        left -= fails as u64 + 1;
        d += 1;
        k += step;
    }
    d
}

/// Deposition and erosion acceptance of every site of `h` as the synchronous
/// step would compute them (diagnostics and tests; not used by the kernels).
pub fn acceptances(p: &BfsParams, h: &[u64]) -> Vec<(Accept, Accept)> {
    let geo = Geometry::new(h.len(), p.window, p.shift);
    let rule = Rule::new(p, &geo);
    let total = if geo.cycles > 0 { h.iter().sum() } else { 0 };
    let mut w = Slider::at(&geo, h, 0, total);
    (0..h.len())
        .map(|i| {
            let a = (rule.p_dep(h[i], w.sum), rule.ero.accept(rule.k_er(h[i], w.sum)));
            w.forward(h);
            a
        })
        .collect()
}

/// Everything a BFS stepper needs, resolved once per scene.
#[derive(Clone, Debug)]
pub struct Kernel {
    pub seed: u64,
    pub geo: Geometry,
    pub rule: Rule,
    pub effects: Effects,
    pub hop: usize,
}

impl Kernel {
    pub fn new(seed: u64, sites: usize, p: &BfsParams, effects: Effects, hop: u64) -> Kernel {
        let geo = Geometry::new(sites, p.window, p.shift);
        Kernel { seed, geo, rule: Rule::new(p, &geo), effects, hop: (hop % sites as u64) as usize }
    }

    /// `P_dep` at `site`, with the window sum computed directly.
    pub fn deposition_acceptance(&self, h: &[u64], site: usize) -> f64 {
        let total = if self.geo.cycles > 0 { h.iter().sum() } else { 0 };
        self.rule.p_dep(h[site], self.geo.sum_at(h, self.geo.start(site), total)).p
    }

    /// Transport: every flowing grain moves `hop` sites downwind.
    #[inline]
    pub fn transport<C: Cell>(&self, n: &mut [C]) {
        if self.effects.transport && self.hop != 0 {
            n.rotate_right(self.hop);
        }
    }
}

/// Build the stepper for an order and sampler: each combination is its own
/// monomorphised kernel, so neither is a per-site branch.
pub fn stepper<C: Lanes>(
    k: Kernel,
    order: Order,
    sampler: Sampler,
    pool: std::sync::Arc<rayon::ThreadPool>,
) -> Box<dyn super::Stepper<C>> {
    match (order, sampler) {
        (Order::Synchronous, Sampler::Binomial) => Box::new(Synchronous::<BinomialDeposit, C>::new(k, pool)),
        (Order::Synchronous, Sampler::PerGrain) => Box::new(Synchronous::<PerGrainDeposit, C>::new(k, pool)),
        (Order::Synchronous, Sampler::Grain16) => Box::new(Synchronous::<Grain16Deposit, C>::new(k, pool)),
        (o, Sampler::Binomial) => sequential::boxed::<BinomialDeposit, C>(k, o),
        (o, Sampler::PerGrain) => sequential::boxed::<PerGrainDeposit, C>(k, o),
        (o, Sampler::Grain16) => sequential::boxed::<Grain16Deposit, C>(k, o),
    }
}

/// BFS as the scene layer and the comparison of kinds see it.
pub const FACTS: super::Facts = super::Facts {
    name: "bfs",
    params: &["window", "shift", "beta_erosion", "beta_deposition"],
    effects: &["deposition", "erosion", "transport", "tracers", "avalanche"],
    default_effects: &["deposition", "erosion", "transport"],
    required_effects: &[],
    flowing: true,
    comparison: super::Comparison {
        model: super::ModelParams::Bfs(BfsParams {
            window: 32,
            shift: 8,
            beta_erosion: 1.0,
            beta_deposition: 1.0,
            defect: Defect::None,
        }),
        effects: Effects::ALL,
        sampler: Sampler::Binomial,
        hop: 1,
        avalanche: None,
    },
    scene: "ripple-evolution",
};

/// The stepper's buffers and tables for `spec` (see [`super::buffer_bytes`]).
pub fn buffer_bytes(spec: &super::KernelSpec, p: &BfsParams) -> u64 {
    let n = spec.sites as u64;
    let geo = Geometry::new(spec.sites, p.window, p.shift);
    let buffers = match spec.order {
        // The delay lines, window sums and transport carry, for the most
        // blocks any thread count gives.
        Order::Synchronous => synchronous_buffer_bytes(&geo, spec.effects, (spec.hop % n) as usize, None),
        // The draws' streams (two states per chunk; the powers' table is a
        // static).
        Order::Ascending | Order::Descending => crate::rng::Draws::bytes(spec.sites),
        // The draws' streams, the permutation and, for wide windows, the
        // Fenwick tree (in u64 cells: an upper estimate for u32 ones).
        Order::Random => {
            let tree = random_order_uses_tree(&geo);
            crate::rng::Draws::bytes(spec.sites) + 4 * n + if tree { 8 * (n + 1) } else { 0 }
        }
    };
    // The two acceptance tables and the binomial search's rows.
    buffers
        + AcceptTable::bytes_for_window(p.window)
        + ThresholdTable::bytes_for_window(p.window)
        + binomial::SearchRows::bytes_max()
}

/// `R`, `S`, `β_e`, `β_d`, then the processes switched off and a sampler
/// other than the exact binomial.
pub fn describe(spec: &super::KernelSpec, p: &BfsParams) -> super::Description {
    let params = vec![
        ("R", p.window.to_string()),
        ("S", p.shift.to_string()),
        ("β_e", p.beta_erosion.to_string()),
        ("β_d", p.beta_deposition.to_string()),
    ];
    let e = spec.effects;
    let mut notes: Vec<String> = [(e.deposition, "deposition"), (e.erosion, "erosion"), (e.transport, "transport")]
        .into_iter()
        .filter(|&(on, _)| !on)
        .map(|(_, name)| format!("no {name}"))
        .collect();
    match spec.sampler {
        Sampler::Binomial => {}
        Sampler::PerGrain => notes.push("deposition per grain".into()),
        Sampler::Grain16 => notes.push("precision grain16".into()),
    }
    super::Description { params, notes }
}

/// Every integer the kernel forms (window sums, `2R·h`, the energy numerators
/// `k`) stays below 2^63 when the total mass `M` satisfies
/// `(2R + 2(⌊R/N⌋ + 1))·M + R ≤ i64::MAX`. `M` is bounded from the scene by
/// `N · (largest initial height + initial flowing grains per site)`.
pub fn mass_limit(sites: u64, window: u64) -> u128 {
    let factor = 2 * window as u128 + 2 * (window / sites + 1) as u128;
    (i64::MAX as u128 - window as u128) / factor
}

/// Why a bed of `sites` sites, heights up to `max_h` and `flowing` grains
/// per site is too massive for window `window`; `None` when it is not.
pub fn mass_excess(sites: u64, window: u64, max_h: u64, flowing: u64) -> Option<String> {
    let bound = sites as u128 * (max_h as u128 + flowing as u128);
    let limit = mass_limit(sites, window);
    (bound > limit).then(|| {
        format!(
            "the total mass could reach {bound} grains (sites × (largest height + flowing)), above the limit {limit} \
             for window {window} on {sites} sites (window sums and 2R·h must stay below 2^63); lower the heights or the window"
        )
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::rng::unit;

    /// The window sum of site `i` from the definition, one site at a time.
    pub(crate) fn direct_sum(h: &[u64], i: usize, window: u64, shift: i64) -> u64 {
        let n = h.len() as i128;
        (0..window as i128)
            .map(|k| h[(i as i128 - shift as i128 - (window / 2) as i128 + k).rem_euclid(n) as usize])
            .sum()
    }

    #[test]
    fn sliding_sums_match_the_window_definition_for_any_window_and_shift() {
        for n in [1usize, 2, 3, 7, 16] {
            let h: Vec<u64> = (0..n).map(|i| (i as u64 * 37 + 11) % 23).collect();
            let total: u64 = h.iter().sum();
            for window in [1u64, 2, 3, 5, 16, 17, 40] {
                for shift in [-20i64, -3, 0, 1, 4, 15, 33] {
                    let geo = Geometry::new(n, window, shift);
                    let mut fwd = Slider::at(&geo, &h, 0, total);
                    let mut bwd = Slider::at(&geo, &h, n - 1, total);
                    // `fill` over two turns of the lattice from any start.
                    for start in 0..n {
                        let mut sums = vec![0; 2 * n + 1];
                        Slider::at(&geo, &h, start, total).fill(&h, &mut sums);
                        for (j, s) in sums.iter().enumerate() {
                            assert_eq!(*s, direct_sum(&h, (start + j) % n, window, shift), "fill n={n} R={window}");
                        }
                    }
                    for i in 0..n {
                        assert_eq!(fwd.sum, direct_sum(&h, i, window, shift), "fwd n={n} R={window} S={shift} i={i}");
                        assert_eq!(bwd.sum, direct_sum(&h, n - 1 - i, window, shift), "bwd");
                        fwd.forward(&h);
                        bwd.backward(&h);
                    }
                    let count = (0..window as i128)
                        .filter(|k| (-(shift as i128) - (window / 2) as i128 + k).rem_euclid(n as i128) == 0)
                        .count() as u64;
                    assert_eq!(geo.self_count, count, "self count n={n} R={window} S={shift}");
                }
            }
        }
    }

    /// The fast per-grain sampler (geometric skips, bulk certain runs) has
    /// the distribution of the literal loop "for each grain: draw r, deposit
    /// if r < P, recompute P": means and variances agree within 5 standard
    /// errors over 20 000 samples each, on a case that crosses from certain
    /// deposits (k ≤ 0) into the exponential tail.
    #[test]
    fn per_grain_sampler_matches_the_literal_grain_loop() {
        let p = BfsParams { window: 4, shift: 1, beta_erosion: 1.0, beta_deposition: 0.7, defect: Default::default() };
        let geo = Geometry::new(50, 4, 1);
        let rule = Rule::new(&p, &geo);
        let (n, h, sum) = (40u64, 3u64, 20u64); // k0 = 24 − 40 + 4 = −12
        let mut g = crate::rng::stream(3, 0, 0, crate::rng::Lane::Deposition);
        let reps = 20_000;
        let (mut fast, mut slow) = (Vec::new(), Vec::new());
        for _ in 0..reps {
            fast.push(PerGrainDeposit::deposits(&rule, n, h, sum, || g.next_u64()) as f64);
            let (mut hh, mut ss, mut d) = (h, sum, 0u64);
            for _ in 0..n {
                if unit(g.next_u64()) < rule.p_dep(hh, ss).p {
                    hh += 1;
                    ss += rule.self_count;
                    d += 1;
                }
            }
            slow.push(d as f64);
        }
        let stats = |v: &[f64]| {
            let m = v.iter().sum::<f64>() / v.len() as f64;
            (m, v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (v.len() - 1) as f64)
        };
        let ((mf, vf), (ms, vs)) = (stats(&fast), stats(&slow));
        let se = ((vf + vs) / reps as f64).sqrt();
        assert!((mf - ms).abs() < 5.0 * se, "means {mf} vs {ms} (se {se})");
        assert!((vf / vs - 1.0).abs() < 0.1, "variances {vf} vs {vs}");
        assert!(ms > 3.0 && vs > 0.1, "the case must be non-trivial: mean {ms}, variance {vs}");
    }

    /// `grain16` is Binomial(n, P') with `P' = ⌈P·2^16⌉ / 2^16` for
    /// `n ≤ 4` (means within 5 standard errors and variances within 15 %
    /// over 40 000 draws at P ≈ 0.22, 0.05, 1.2e-4; the rounding itself is
    /// checked at a P below the grid), and the exact sampler, draw for
    /// draw, above.
    #[test]
    fn grain16_is_a_binomial_with_p_rounded_up_to_the_16_bit_grid() {
        let p = BfsParams { window: 4, shift: 1, beta_erosion: 1.0, beta_deposition: 3.0, defect: Default::default() };
        let geo = Geometry::new(50, 4, 1);
        let rule = Rule::new(&p, &geo);
        let mut g = crate::rng::stream(5, 0, 0, crate::rng::Lane::Deposition);
        // (h, Σ): k_dep = 8h − 2Σ + 4; P = exp(−0.75 k).
        for (h, sum) in [(2u64, 9u64), (2, 8), (3, 8)] {
            assert!(rule.p_dep(h, sum).p < 0.3 && rule.p_dep(h, sum).p > 1e-4, "a case in the tail");
            let a = rule.p_dep(h, sum);
            let rounded = (a.p * 65536.0).ceil() / 65536.0;
            for n in 1..=GRAIN16_MAX {
                let reps = 40_000;
                let d: Vec<f64> =
                    (0..reps).map(|_| Grain16Deposit::deposits(&rule, n, h, sum, || g.next_u64()) as f64).collect();
                let mean = d.iter().sum::<f64>() / reps as f64;
                let var = d.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (reps - 1) as f64;
                let (want, want_var) = (n as f64 * rounded, n as f64 * rounded * (1.0 - rounded));
                let se = (want_var / reps as f64).sqrt().max(1e-9);
                assert!((mean - want).abs() <= 5.0 * se, "h {h} Σ {sum} n {n}: mean {mean} vs {want} (P {})", a.p);
                // Independent slices: the variance of a binomial, not the
                // n²·P(1 − P) of one slice shared by every grain.
                if want >= 0.1 {
                    assert!((var / want_var - 1.0).abs() < 0.15, "h {h} Σ {sum} n {n}: variance {var} vs {want_var}");
                }
            }
            for n in [GRAIN16_MAX + 1, 40] {
                for _ in 0..100 {
                    let d = g.next_u64();
                    assert_eq!(
                        Grain16Deposit::deposits(&rule, n, h, sum, || d),
                        BinomialDeposit::deposits(&rule, n, h, sum, || d)
                    );
                }
            }
        }
        assert_eq!(Grain16Deposit::deposits(&rule, 0, 3, 14, || u64::MAX), 0);
        // Certain deposition (k ≤ 0) and a probability below the grid.
        assert_eq!(Grain16Deposit::deposits(&rule, 4, 0, 20, || u64::MAX), 4);
        assert!(rule.p_dep(5, 0).p < 1.0 / 65536.0);
        assert_eq!(Grain16Deposit::deposits(&rule, 4, 5, 0, || 0), 4, "u = 0 accepts any P > 0");
        assert_eq!(Grain16Deposit::deposits(&rule, 4, 5, 0, || 0x0001_0001_0001_0001), 0);
    }

    /// The kernels compute draws by position and skip those no rule reads:
    /// a sampler must not draw for a site without flowing grains, nor the
    /// erosion test for a bare site, nor either for a certain outcome. (At
    /// most one draw per site and process needs no test: the draw is an
    /// `FnOnce`.)
    #[test]
    fn sites_that_cannot_act_take_no_draw() {
        let p = BfsParams { window: 4, shift: 1, beta_erosion: 1.0, beta_deposition: 1.0, defect: Default::default() };
        let rule = Rule::new(&p, &Geometry::new(50, 4, 1));
        let never = || -> u64 { panic!("a draw was taken") };
        // Certain, impossible and uncertain outcomes of both processes.
        for (h, sum) in [(0u64, 0u64), (3, 2), (1, 40), (2, 9)] {
            assert_eq!(BinomialDeposit::deposits(&rule, 0, h, sum, never), 0);
            assert_eq!(PerGrainDeposit::deposits(&rule, 0, h, sum, never), 0);
            assert_eq!(Grain16Deposit::deposits(&rule, 0, h, sum, never), 0);
            assert!(!rule.erodes(0, sum, never));
        }
        // Certain outcomes take no draw either (the exact samplers and the
        // erosion test; the per-grain sampler seeds its substream first).
        assert!(rule.k_dep(1, 40) <= 0 && rule.k_er(3, 2) <= 0);
        assert_eq!(BinomialDeposit::deposits(&rule, 7, 1, 40, never), 7);
        assert_eq!(Grain16Deposit::deposits(&rule, 3, 1, 40, never), 3);
        assert!(rule.erodes(3, 2, never));
    }

    /// The binomial kernel's tabulated decisions (certain moves, the
    /// shortcut, the first two outcomes' thresholds) are the plain
    /// sampler's, draw for draw: over numerators inside and past the rows
    /// and the tables, counts inside and past the columns, random draws and
    /// draws whose top bits sit at and around each entry's thresholds, for
    /// both parities, several windows and a planted defect.
    #[test]
    fn the_binomial_kernels_tables_are_the_sampler() {
        let mut g = crate::rng::stream(23, 0, 0, crate::rng::Lane::Deposition);
        let mut decided = 0u64;
        for (window, beta, defect) in
            [(32, 1.0, Defect::None), (33, 0.7, Defect::None), (1024, 0.3, Defect::None), (2, 2.0, Defect::DropHalf)]
        {
            let p = BfsParams { window, shift: 1, beta_erosion: 1.0, beta_deposition: beta, defect };
            let rule = Rule::new(&p, &Geometry::new(4096, window, 1));
            for _ in 0..200_000 {
                let h = g.next_u64() % 60;
                // Window sums around R·h, and far below it (numerators past the tables).
                let spread = if g.next_u64().is_multiple_of(8) { 4000 * window } else { 16 * window };
                let sum = (window * h + spread).saturating_sub(g.next_u64() % (2 * spread));
                let n = 1 + g.next_u64() % 160;
                let k = rule.k_dep(h, sum);
                let i = ((k >> 1) + 1).max(0) as usize;
                let entry = rule.dep_rows.firsts()[i.min(FIRSTS_ROWS - 1)][(n as usize).min(FIRSTS_LAST)];
                let mut draws = vec![g.next_u64()];
                for t in entry {
                    let t = t as u64;
                    draws.extend(
                        [t.saturating_sub(1), t, t + 1].map(|top| (top.min(0xffff) << 48) | g.next_u64() >> 16),
                    );
                }
                for d in draws {
                    let want = binomial::sample(n, rule.dep.get(k), || d);
                    assert_eq!(
                        BinomialDeposit::deposits(&rule, n, h, sum, || d),
                        want,
                        "R {window} h {h} Σ {sum} n {n}"
                    );
                    decided += (binomial::first_deposits(entry, n, (d >> 48) as u16).is_some()) as u64;
                }
            }
        }
        assert!(decided > 100_000, "the thresholds must decide: {decided}");
    }

    #[test]
    fn energy_changes_are_the_papers_formulas_times_r() {
        let p = BfsParams { window: 4, shift: 0, beta_erosion: 1.0, beta_deposition: 1.0, defect: Default::default() };
        let geo = Geometry::new(10, 4, 0);
        let rule = Rule::new(&p, &geo);
        // h_i = 3, Σ = 10 (h_m = 2.5): ΔE_er = 2(2.5 − 3 + 0.5) = 0, ΔE_dep = 2(3 − 2.5 + 0.5) = 2.
        assert_eq!(rule.k_er(3, 10), 0);
        assert_eq!(rule.k_dep(3, 10), 2 * 4);
    }
}
