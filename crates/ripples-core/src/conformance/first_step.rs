//! The first-step tier: one step of one BFS process from a given profile,
//! whose outcome distribution at every site is known in closed form.
//!
//! With deposition the only process, the grains site `i` deposits are
//! `Binomial(n_i, P_dep(k_i))` (binomial sampler), or for the per-grain
//! sampler the chain of `n_i` trials whose probability is recomputed after
//! every deposit (`k` grows by `2R − 2·c` per deposit, `c` the times the
//! site lies in its own window). With erosion the only process, a site with
//! grains erodes one with probability `P_er(k_i)`. `k_i` comes from the
//! heights the site sees at its visit: the initial ones for the synchronous
//! order; for a sequential sweep, the final heights of the sites visited
//! before it and the initial ones of the rest (each site changes only at its
//! own visit, so the step's result tells what every site saw).
//!
//! Sites with the same grains and the same `k` have the same distribution:
//! they form a class. Over the replicas, each class's outcome counts are
//! compared with their expectation by Pearson's χ² (cells merged until
//! every expected count is at least 5), summed over classes into one test
//! per case. In the synchronous order the sites are independent, so the
//! statistic is χ² in the limit; in a sweep each outcome is drawn from its
//! class's distribution given the outcomes before it, and the martingale
//! central limit theorem gives the same limit. Classes too small to form two
//! cells drop out of χ², so a second statistic uses every site: the grains
//! moved in all, against their expectation, `Z = Σ(d − E d)/√(Σ Var d)`
//! (standard normal in the limit, by the same theorem). An outcome the model gives
//! probability 0 (a deposit where `P_dep = 0`, an erosion at bedrock, grains
//! that appear or vanish) fails the case outright.
//!
//! The window sums and numerators here are written from the rule's
//! definition, not taken from the kernels, so a kit run against this engine
//! checks its kernels against the formula too.

use crate::lattice::State;
use crate::metropolis::Accept;
use crate::model::{KernelSpec, ModelParams, bfs::BfsParams};
use crate::stats::dist::chi_squared_sf;
use crate::update::{Order, Sampler};
use std::collections::BTreeMap;

/// The one process a first-step case runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Process {
    Deposition,
    Erosion,
}

/// Smallest expected count of a χ² cell.
pub const MIN_EXPECTED: f64 = 5.0;

/// Sites with one outcome distribution: `grains` that may move (flowing
/// grains for deposition; 1, or 0 at bedrock, for erosion) and the energy
/// numerator `k` at the visit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct Class {
    pub grains: u64,
    pub k: i64,
}

/// An outcome the model cannot produce.
#[derive(Clone, Debug, PartialEq)]
pub struct Impossible {
    pub site: usize,
    pub what: String,
}

/// The χ² test of one case.
#[derive(Clone, Debug, PartialEq)]
pub struct Fit {
    pub chi2: f64,
    pub dof: u64,
    pub p: f64,
    /// Sites observed (over all replicas), and the classes that formed cells.
    pub samples: u64,
    pub classes: usize,
    /// The class contributing most to χ², with its observed and expected
    /// counts per merged cell.
    pub worst: Option<(Class, Vec<u64>, Vec<f64>)>,
    /// The grains moved in all against their expectation (standard normal),
    /// with its two-sided p-value.
    pub z_total: f64,
    pub p_total: f64,
}

/// The accumulated outcomes of a first-step case.
pub struct FirstStep {
    params: BfsParams,
    order: Order,
    sampler: Sampler,
    process: Process,
    initial: State,
    counts: BTreeMap<Class, Vec<u64>>,
    pmfs: BTreeMap<Class, Vec<f64>>,
    samples: u64,
    /// `Σ(d − E d)` and `Σ Var d` over every site of every replica.
    deviation: f64,
    variance: f64,
}

impl FirstStep {
    /// A first-step judge for `spec` from `initial`, or why the case is not
    /// one: BFS, exactly one of deposition and erosion, no transport, a
    /// deterministic visit order.
    pub fn new(spec: &KernelSpec, initial: &State) -> Result<FirstStep, String> {
        let ModelParams::Bfs(params) = spec.model else {
            return Err(format!("model {} has no first-step tier", spec.model.kind()));
        };
        let e = spec.effects;
        let process = match (e.deposition, e.erosion, e.transport, spec.avalanche) {
            (true, false, false, None) => Process::Deposition,
            (false, true, false, None) => Process::Erosion,
            _ => return Err("a first-step case runs exactly one of deposition and erosion, nothing else".into()),
        };
        if spec.order == Order::Random {
            return Err("the random order's visits are not recorded, so its first step has no closed form".into());
        }
        if spec.sampler == Sampler::Grain16 {
            return Err("the grain16 approximation is not part of the model".into());
        }
        Ok(FirstStep {
            params,
            order: spec.order,
            sampler: spec.sampler,
            process,
            initial: initial.clone(),
            counts: BTreeMap::new(),
            pmfs: BTreeMap::new(),
            samples: 0,
            deviation: 0.0,
            variance: 0.0,
        })
    }

    /// The window sum of site `i` in `h`, from the definition: the `R` sites
    /// `i − S − ⌊R/2⌋ + k (mod N)`, with multiplicity when `R > N`.
    fn window_sum(&self, h: &[u64], i: usize) -> u64 {
        let n = h.len() as i128;
        let start = i as i128 - self.params.shift as i128 - (self.params.window / 2) as i128;
        let (cycles, rem) = (self.params.window / h.len() as u64, (self.params.window % h.len() as u64) as i128);
        let total: u64 = if cycles > 0 { h.iter().sum() } else { 0 };
        cycles * total + (0..rem).map(|k| h[(start + k).rem_euclid(n) as usize]).sum::<u64>()
    }

    /// How many times a site lies in its own window.
    fn self_count(&self, sites: usize) -> u64 {
        let n = sites as i128;
        let start = -(self.params.shift as i128) - (self.params.window / 2) as i128;
        // Positions k < R with start + k ≡ 0 (mod N).
        let first = (-start).rem_euclid(n) as u64;
        if first < self.params.window { (self.params.window - 1 - first) / sites as u64 + 1 } else { 0 }
    }

    fn class_at(&self, h: &[u64], n: &[u64], i: usize) -> Class {
        let (r, sum) = (self.params.window as i64, self.window_sum(h, i) as i64);
        let hi = h[i] as i64;
        match self.process {
            Process::Deposition => Class { grains: n[i], k: 2 * r * hi - 2 * sum + r },
            Process::Erosion => Class { grains: u64::from(h[i] > 0), k: 2 * sum - 2 * r * hi + r },
        }
    }

    /// The outcome distribution of a class: `pmf[d]` for `d` grains moved.
    fn pmf(&self, c: Class) -> Vec<f64> {
        let r = self.params.window as f64;
        match self.process {
            Process::Erosion => {
                let a = Accept::of(c.k, self.params.beta_erosion / r);
                if c.grains == 0 { vec![1.0, 0.0] } else { vec![a.q, a.p] }
            }
            Process::Deposition => {
                let step = match self.sampler {
                    Sampler::PerGrain => {
                        2 * self.params.window as i64 - 2 * self.self_count(self.initial.sites()) as i64
                    }
                    _ => 0,
                };
                // Trial t succeeds with P(k + j·step), j the deposits so far.
                let mut dist = vec![1.0];
                for _ in 0..c.grains {
                    let mut next = vec![0.0; dist.len() + 1];
                    for (j, &w) in dist.iter().enumerate() {
                        let a = Accept::of(c.k + j as i64 * step, self.params.beta_deposition / r);
                        next[j] += w * a.q;
                        next[j + 1] += w * a.p;
                    }
                    dist = next;
                }
                dist
            }
        }
    }

    /// Add one replica's state after the step. An impossible outcome is
    /// returned (the case fails); nothing is added then.
    pub fn add(&mut self, after: &State) -> Result<(), Impossible> {
        let init = &self.initial;
        let sites = init.sites();
        let mut seen = init.h.clone();
        let visits: Vec<usize> = match self.order {
            Order::Descending => (0..sites).rev().collect(),
            _ => (0..sites).collect(),
        };
        let mut outcomes = Vec::with_capacity(sites);
        for &i in &visits {
            let class = self.class_at(&seen, &init.n, i);
            let (h0, n0, h1, n1) = (init.h[i], init.n[i], after.h[i], after.n[i]);
            let impossible = |what: String| Impossible { site: i, what };
            if h0 + n0 != h1 + n1 {
                return Err(impossible(format!("grains at the site went from {} to {} (h + n)", h0 + n0, h1 + n1)));
            }
            let moved = match self.process {
                Process::Deposition if h1 >= h0 => h1 - h0,
                Process::Erosion if h1 <= h0 => h0 - h1,
                Process::Deposition => {
                    return Err(impossible(format!("h fell from {h0} to {h1} with deposition only")));
                }
                Process::Erosion => return Err(impossible(format!("h rose from {h0} to {h1} with erosion only"))),
            };
            if !self.pmfs.contains_key(&class) {
                let p = self.pmf(class);
                self.pmfs.insert(class, p);
            }
            if self.pmfs[&class].get(moved as usize).is_none_or(|&p| p == 0.0) {
                let what = match self.process {
                    Process::Deposition => format!(
                        "{moved} of {n0} flowing grains deposited, which has probability 0 (k_dep = {})",
                        class.k
                    ),
                    Process::Erosion if h0 == 0 => "a grain eroded from bedrock (h = 0)".to_owned(),
                    Process::Erosion => format!("{moved} grains eroded, which has probability 0 (k_er = {})", class.k),
                };
                return Err(impossible(what));
            }
            outcomes.push((class, moved));
            if self.order != Order::Synchronous {
                seen[i] = h1;
            }
        }
        for (class, moved) in outcomes {
            let pmf = &self.pmfs[&class];
            let mean: f64 = pmf.iter().enumerate().map(|(d, p)| d as f64 * p).sum();
            let second: f64 = pmf.iter().enumerate().map(|(d, p)| (d * d) as f64 * p).sum();
            self.deviation += moved as f64 - mean;
            self.variance += (second - mean * mean).max(0.0);
            let c = self.counts.entry(class).or_insert_with(|| vec![0; pmf.len()]);
            c[moved as usize] += 1;
        }
        self.samples += sites as u64;
        Ok(())
    }

    /// Pearson's χ² over every class.
    pub fn fit(&self) -> Fit {
        let (mut chi2, mut dof, mut classes) = (0.0, 0u64, 0usize);
        let mut worst: Option<(f64, Class, Vec<u64>, Vec<f64>)> = None;
        for (class, counts) in &self.counts {
            let pmf = &self.pmfs[class];
            let total: u64 = counts.iter().sum();
            let (obs, exp) = merged_cells(counts, pmf, total as f64);
            if obs.len() < 2 {
                continue;
            }
            let part: f64 = obs.iter().zip(&exp).map(|(&o, &e)| (o as f64 - e) * (o as f64 - e) / e).sum();
            chi2 += part;
            dof += obs.len() as u64 - 1;
            classes += 1;
            if worst.as_ref().is_none_or(|w| part > w.0) {
                worst = Some((part, *class, obs, exp));
            }
        }
        let p = if dof == 0 { 1.0 } else { chi_squared_sf(chi2, dof as f64) };
        // Without variance every outcome was certain (and matched, or `add`
        // would have refused it).
        let z_total = if self.variance > 0.0 { self.deviation / self.variance.sqrt() } else { 0.0 };
        let worst = worst.map(|(_, c, o, e)| (c, o, e));
        Fit {
            chi2,
            dof,
            p,
            samples: self.samples,
            classes,
            worst,
            z_total,
            p_total: super::moments::two_sided(z_total),
        }
    }
}

/// Adjacent outcome cells merged, from the lowest, until each expected
/// count reaches [`MIN_EXPECTED`]; a short remainder joins the last cell.
fn merged_cells(counts: &[u64], pmf: &[f64], total: f64) -> (Vec<u64>, Vec<f64>) {
    let (mut obs, mut exp) = (Vec::new(), Vec::new());
    let (mut o, mut e) = (0u64, 0.0);
    for (&c, &p) in counts.iter().zip(pmf) {
        o += c;
        e += total * p;
        if e >= MIN_EXPECTED {
            obs.push(o);
            exp.push(e);
            (o, e) = (0, 0.0);
        }
    }
    if let (Some(lo), Some(le)) = (obs.last_mut(), exp.last_mut()) {
        *lo += o;
        *le += e;
    }
    (obs, exp)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Comparison, bfs::Defect};
    use crate::update::Effects;

    fn spec(order: Order, sampler: Sampler, deposition: bool, beta: f64, window: u64, shift: i64) -> KernelSpec {
        let p = BfsParams { window, shift, beta_erosion: beta, beta_deposition: beta, defect: Defect::None };
        let effects = Effects { deposition, erosion: !deposition, transport: false };
        Comparison { model: ModelParams::Bfs(p), effects, sampler, hop: 1, avalanche: None }.kernel(1, 64, order)
    }

    #[test]
    fn the_window_sum_follows_the_definition_with_multiplicity() {
        let initial = State::new((0..10).collect(), vec![0; 10]);
        let f = FirstStep::new(&spec(Order::Synchronous, Sampler::Binomial, true, 1.0, 3, 1), &initial).unwrap();
        // Window of 0: −1 − 1 + k → sites 8, 9, 0.
        assert_eq!(f.window_sum(&initial.h, 0), 8 + 9);
        let wide = FirstStep::new(&spec(Order::Synchronous, Sampler::Binomial, true, 1.0, 23, 0), &initial).unwrap();
        // 23 = 2·10 + 3 sites: twice every site, then 3 from the start −11 ≡ 9.
        assert_eq!(wide.window_sum(&initial.h, 0), 2 * 45 + 9 + 1, "sites 9, 0 and 1 once more");
        assert_eq!(wide.self_count(10), 3);
        assert_eq!(f.self_count(10), 1, "sites 8, 9, 0 hold site 0");
        let upwind = FirstStep::new(&spec(Order::Synchronous, Sampler::Binomial, true, 1.0, 3, 5), &initial).unwrap();
        assert_eq!(upwind.self_count(10), 0, "sites 4, 5, 6 for site 0");
        let centred = FirstStep::new(&spec(Order::Synchronous, Sampler::Binomial, true, 1.0, 3, 0), &initial).unwrap();
        assert_eq!(centred.self_count(10), 1);
    }

    /// The per-grain chain's distribution for two grains, by hand.
    #[test]
    fn the_per_grain_distribution_recomputes_after_each_deposit() {
        let initial = State::new(vec![5; 16], vec![2; 16]);
        let f = FirstStep::new(&spec(Order::Synchronous, Sampler::PerGrain, true, 1.0, 4, 0), &initial).unwrap();
        let k = 4; // flat bed: k_dep = R
        let step = 2 * 4 - 2; // the site lies once in its own window
        let p = |k: i64| (-(k as f64) / 4.0).exp();
        let pmf = f.pmf(Class { grains: 2, k });
        let want = [(1.0 - p(k)) * (1.0 - p(k)), (1.0 - p(k)) * p(k) + p(k) * (1.0 - p(k + step)), p(k) * p(k + step)];
        for (a, b) in pmf.iter().zip(want) {
            assert!((a - b).abs() < 1e-15, "{pmf:?} vs {want:?}");
        }
        let b = FirstStep::new(&spec(Order::Synchronous, Sampler::Binomial, true, 1.0, 4, 0), &initial).unwrap();
        let bin = b.pmf(Class { grains: 2, k });
        assert!((bin[2] - p(k) * p(k)).abs() < 1e-15);
    }

    #[test]
    fn impossible_outcomes_fail_at_once_and_name_the_site() {
        let initial = State::new(vec![0, 3, 3, 3], vec![0, 0, 0, 0]);
        let mut f = FirstStep::new(&spec(Order::Synchronous, Sampler::Binomial, false, 1.0, 2, 0), &initial).unwrap();
        let from_bedrock = State::new(vec![1, 3, 3, 3], vec![0, 0, 0, 0]);
        let e = f.add(&from_bedrock).unwrap_err();
        assert_eq!(e.site, 0);
        let eroded_at_bedrock = State::new(vec![0, 2, 3, 3], vec![0, 1, 0, 0]);
        f.add(&eroded_at_bedrock).unwrap();
        let two = State::new(vec![0, 1, 3, 3], vec![0, 2, 0, 0]);
        assert!(f.add(&two).unwrap_err().what.contains("probability 0"));
        let lost = State::new(vec![0, 2, 3, 3], vec![0, 0, 0, 0]);
        assert!(f.add(&lost).unwrap_err().what.contains("went from 3 to 2"));
    }

    #[test]
    fn cells_merge_until_each_expects_five() {
        let (o, e) = merged_cells(&[1, 2, 30, 40, 1], &[0.01, 0.02, 0.4, 0.5, 0.07], 100.0);
        // 1 + 2 + 40 expected ≥ 5 at the third cell; the last (7) stands.
        assert_eq!(o, [33, 40, 1]);
        assert!((e[0] - 43.0).abs() < 1e-9 && (e[2] - 7.0).abs() < 1e-9, "{e:?}");
        let (o, _) = merged_cells(&[3, 1], &[0.98, 0.02], 100.0);
        assert_eq!(o, [4], "the remainder joins the last cell");
    }
}
