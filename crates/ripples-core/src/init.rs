//! Initial conditions in core form. Profiles read from files arrive here as
//! values: this module does no I/O.

use crate::lattice::{Cell, State};
use crate::rng::{Lane, stream};
use rand::RngExt;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BumpShape {
    Triangle,
    Gaussian,
}

/// One ripple of a `bumps` profile.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bump {
    pub shape: BumpShape,
    /// Centre, in sites (may be fractional).
    pub position: f64,
    /// Height above the base, in grains.
    pub height: u64,
    /// Triangle: full base width; Gaussian: standard deviation (sites).
    pub width: f64,
}

#[derive(Clone, Debug, PartialEq)]
pub enum Profile {
    /// `height` plus independent uniform integer noise in `[-noise, noise]`,
    /// clamped at 0 (bedrock).
    Flat { height: u64, noise: u64 },
    /// Independent uniform integers in `[lo, hi]`.
    Uniform { lo: u64, hi: u64 },
    /// `round(mean + amplitude · sin(2π · periods · i / N))`, `amplitude ≤ mean`.
    Sine { mean: u64, amplitude: u64, periods: u64 },
    /// `base` plus the sum of the bumps (periodic distance), rounded.
    Bumps { base: u64, bumps: Vec<Bump> },
    /// Explicit heights, one per site.
    Heights(Vec<u64>),
    /// Explicit heights and flowing grains, one of each per site (a
    /// profile file with a `flowing` column, e.g. a run's `final.csv`).
    State { heights: Vec<u64>, flowing: Vec<u64> },
}

impl Profile {
    /// An upper bound on any initial height (for the loader's mass check).
    pub fn max_height(&self) -> u64 {
        match self {
            Profile::Flat { height, noise } => height.saturating_add(*noise),
            Profile::Uniform { hi, .. } => *hi,
            Profile::Sine { mean, amplitude, .. } => mean.saturating_add(*amplitude),
            Profile::Bumps { base, bumps } => bumps.iter().fold(*base, |a, b| a.saturating_add(b.height)),
            Profile::Heights(h) | Profile::State { heights: h, .. } => h.iter().copied().max().unwrap_or(0),
        }
    }

    /// The most flowing grains the profile puts on one site (0 unless it
    /// sets the flowing layer itself).
    pub fn max_flowing(&self) -> u64 {
        match self {
            Profile::State { flowing, .. } => flowing.iter().copied().max().unwrap_or(0),
            _ => 0,
        }
    }
}

/// The initial state: heights from `profile`, `flowing` grains on every
/// site (or the profile's own flowing layer). Random profiles draw from the
/// seed's `Initial` lane, in site order.
pub fn build(profile: &Profile, flowing: u64, sites: usize, seed: u64) -> State {
    build_in(profile, flowing, sites, seed)
}

/// [`build`] in cells `C`, which the caller has checked the mass fits
/// ([`mass_bound`]): the same values, never held in wider cells first.
pub fn build_in<C: Cell>(profile: &Profile, flowing: u64, sites: usize, seed: u64) -> State<C> {
    // Checked even in release builds (once per count, at construction): a
    // bound that failed to cover a profile must not truncate a height.
    let cell = |x: u64| C::checked(x).unwrap_or_else(|| panic!("an initial count of {x} beyond the mass bound"));
    let cells = |v: &[u64]| -> Vec<C> { v.iter().map(|&x| cell(x)).collect() };
    if let Profile::State { heights, flowing } = profile {
        return State::new(cells(heights), cells(flowing));
    }
    let mut g = stream(seed, 0, 0, Lane::Initial);
    let h: Vec<C> = match profile {
        Profile::Flat { height, noise } => {
            let a = *noise as i128;
            (0..sites).map(|_| cell((*height as i128 + g.random_range(-a..=a)).max(0) as u64)).collect()
        }
        Profile::Uniform { lo, hi } => (0..sites).map(|_| cell(g.random_range(*lo..=*hi))).collect(),
        Profile::Sine { mean, amplitude, periods } => (0..sites)
            .map(|i| {
                let x = 2.0 * core::f64::consts::PI * (*periods as f64) * i as f64 / sites as f64;
                cell(libm::round(*mean as f64 + *amplitude as f64 * libm::sin(x)).max(0.0) as u64)
            })
            .collect(),
        Profile::Bumps { base, bumps } => (0..sites)
            .map(|i| {
                let extra: f64 = bumps.iter().map(|b| bump_at(b, i as f64, sites as f64)).sum();
                cell(base + libm::round(extra) as u64)
            })
            .collect(),
        Profile::Heights(h) => cells(h),
        Profile::State { .. } => unreachable!("returned above"),
    };
    State::new(h, vec![cell(flowing); sites])
}

/// An upper bound on the initial mass of [`build`]'s state: exact for
/// profiles that list their heights, `N · (largest height + flowing)` for
/// the others.
pub fn mass_bound(profile: &Profile, flowing: u64, sites: usize) -> u128 {
    let sum = |v: &[u64]| v.iter().map(|&x| x as u128).sum::<u128>();
    match profile {
        Profile::State { heights, flowing } => sum(heights) + sum(flowing),
        Profile::Heights(h) => sum(h) + sites as u128 * flowing as u128,
        _ => sites as u128 * (profile.max_height() as u128 + flowing as u128),
    }
}

fn bump_at(b: &Bump, x: f64, n: f64) -> f64 {
    let d = libm::fabs(x - b.position);
    let d = d % n;
    let d = d.min(n - d);
    let h = b.height as f64;
    match b.shape {
        BumpShape::Triangle => h * (1.0 - d / (b.width / 2.0)).max(0.0),
        BumpShape::Gaussian => h * libm::exp(-d * d / (2.0 * b.width * b.width)),
    }
}
