//! What the rules must do on a regime's bed, counted over one synchronous
//! step from its fixture with the kernel's own draws: the rates the floor
//! of each regime is derived from (docs/performance.md). Counted by
//! following the rules outside the kernel (the acceptances, the exact
//! binomial of `binomial::sample`), so they say what any implementation
//! of the step must decide, not what the kernel happens to do.

use super::{FIXTURE_SEED, Regime};
use crate::binomial;
use crate::lattice::State;
use crate::metropolis::Accept;
use crate::model::bfs::{BfsParams, acceptances};
use crate::rng::{CHUNK, Lane, Positions};
use serde::Serialize;

/// Shares of the sites of one step (each per site-update).
#[derive(Clone, Debug, Default, Serialize)]
pub struct Rates {
    pub regime: &'static str,
    /// Sites with flowing grains at the start of the step.
    pub flowing: f64,
    /// Of all sites: deposition certain (`ΔE ≤ 0`), impossible (`p = 0`),
    /// random (a draw is taken).
    pub deposition_certain: f64,
    pub deposition_impossible: f64,
    pub deposition_draws: f64,
    /// Draws whose outcome of the rarer side (deposits if `p ≤ ½`, grains
    /// kept otherwise) is at least 1, which the inversion search finds one
    /// term at a time; and those terms, per site.
    pub deposition_outcomes_at_least_1: f64,
    pub search_terms: f64,
    /// Draws with a mean of the rarer side of 10 or more (BTRS).
    pub deposition_rejection: f64,
    /// Mean flowing grains at sites with flowing grains.
    pub flowing_per_flowing_site: f64,
    /// Sites with grains after deposition, and of all sites: erosion
    /// certain, impossible, random (a draw).
    pub grains: f64,
    pub erosion_certain: f64,
    pub erosion_impossible: f64,
    pub erosion_draws: f64,
}

/// The rates of one step of the bench's kernel (`R = 32`, `S = 8`,
/// `β_e = β_d = 1`, seed [`FIXTURE_SEED`]) from `fixture`.
pub fn of(regime: Regime, fixture: &State) -> Rates {
    let p = BfsParams { window: 32, shift: 8, beta_erosion: 1.0, beta_deposition: 1.0, defect: Default::default() };
    let t = fixture.step;
    let draw = |lane, i: usize| Positions::new(FIXTURE_SEED, t, (i / CHUNK) as u64, lane).at(i % CHUNK);
    let mut r = Rates { regime: regime.name(), ..Rates::default() };
    let mut grains = 0u64;
    let mut post = fixture.h.clone();
    for (i, ((a, _), &n)) in acceptances(&p, &fixture.h).iter().zip(&fixture.n).enumerate() {
        if n == 0 {
            continue;
        }
        r.flowing += 1.0;
        grains += n;
        if a.q == 0.0 {
            r.deposition_certain += 1.0;
            post[i] += n;
        } else if a.p == 0.0 {
            r.deposition_impossible += 1.0;
        } else {
            r.deposition_draws += 1.0;
            let d = binomial::sample(n, *a, || draw(Lane::Deposition, i));
            let (s, rarer) = if a.p <= 0.5 { (a.p, d) } else { (a.q, n - d) };
            if n as f64 * s >= 10.0 {
                r.deposition_rejection += 1.0;
            } else if rarer >= 1 {
                r.deposition_outcomes_at_least_1 += 1.0;
                r.search_terms += rarer as f64;
            }
            post[i] += d;
        }
    }
    for (&h, (_, Accept { p, q })) in post.iter().zip(acceptances(&p, &post)) {
        if h == 0 {
            continue;
        }
        r.grains += 1.0;
        *(if q == 0.0 {
            &mut r.erosion_certain
        } else if p == 0.0 {
            &mut r.erosion_impossible
        } else {
            &mut r.erosion_draws
        }) += 1.0;
    }
    r.flowing_per_flowing_site = grains as f64 / r.flowing.max(1.0);
    let sites = fixture.sites() as f64;
    for x in [
        &mut r.flowing,
        &mut r.deposition_certain,
        &mut r.deposition_impossible,
        &mut r.deposition_draws,
        &mut r.deposition_outcomes_at_least_1,
        &mut r.search_terms,
        &mut r.deposition_rejection,
        &mut r.grains,
        &mut r.erosion_certain,
        &mut r.erosion_impossible,
        &mut r.erosion_draws,
    ] {
        *x /= sites;
    }
    r
}
