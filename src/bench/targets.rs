//! What a run of the timed cases says: each case's row (median, best, every
//! sample in round order), the performance targets and the machine
//! reference, each a per-round quantity with the distribution-free
//! interval of its median (`stats::median_ci`), and the per-regime
//! comparison of the kernel with the two straightforward implementations
//! (the literal baseline and the sliding one, `bench::baseline`).

use super::baseline::Sums;
use super::{Case, REGIME_CASES};
use serde::Serialize;

#[derive(Clone, Debug, Serialize)]
pub struct Timing {
    pub case: &'static str,
    /// Site-updates per step (all replicas of an ensemble case).
    pub site_updates_per_step: usize,
    pub threads: usize,
    pub steps_per_sample: u64,
    pub samples: u64,
    /// Median over samples.
    pub ns_per_site_update: f64,
    pub ns_per_site_update_min: f64,
    pub ms_per_step: f64,
    /// Every sample, in the order taken (sample `i` of every case comes
    /// from round `i`, so cases can be compared round by round).
    pub samples_ns_per_site_update: Vec<f64>,
}

/// A case's row from its samples (seconds per step, in the order taken):
/// the median (type 7, as the targets' medians) and the best, and every
/// sample in ns per site-update, still in round order.
pub fn row(c: &Case, steps: u64, taken: &[f64]) -> Timing {
    let n = c.site_updates_per_step() as f64;
    let median = crate::stats::quantile(taken, 0.5).unwrap_or(f64::NAN);
    let best = taken.iter().copied().fold(f64::INFINITY, f64::min);
    Timing {
        case: c.name,
        site_updates_per_step: c.site_updates_per_step(),
        threads: c.threads,
        steps_per_sample: steps,
        samples: taken.len() as u64,
        ns_per_site_update: median * 1e9 / n,
        ns_per_site_update_min: best * 1e9 / n,
        ms_per_step: median * 1e3,
        samples_ns_per_site_update: taken.iter().map(|t| t * 1e9 / n).collect(),
    }
}

/// A per-round quantity of this run: a time, a ratio of two cases, or the
/// spread of three.
#[derive(Clone, Debug, Serialize)]
pub struct Estimate {
    /// From the best sample of each case: on a shared machine the fastest
    /// of several interleaved samples is the least disturbed estimate.
    pub best: f64,
    /// The median over rounds of the per-round value (the cases of a round
    /// ran back to back, so they shared the machine's state).
    pub median: f64,
    /// The median's order-statistic interval at `level` (`[lo, hi]`), what
    /// a verdict rests on. Rounds drift together when the machine's load
    /// changes, so its coverage is nominal; and eight targets at 95 % each
    /// are not 95 % jointly.
    pub interval: Option<[f64; 2]>,
    pub level: f64,
    /// Why there is no interval (too few rounds, or a non-finite sample).
    pub why_no_interval: Option<String>,
}

impl Estimate {
    pub fn of(best: f64, per_round: &[f64]) -> Estimate {
        let level = crate::stats::DEFAULT_LEVEL;
        let median = crate::stats::quantile(per_round, 0.5).unwrap_or(f64::NAN);
        let (interval, why_no_interval) = match crate::stats::median_ci(per_round, level) {
            Ok(e) => (Some([e.lo, e.hi]), None),
            Err(u) => (None, Some(u.reason)),
        };
        Estimate { best, median, interval, level, why_no_interval }
    }

    pub fn interval_text(&self) -> String {
        match (&self.interval, &self.why_no_interval) {
            (Some([lo, hi]), _) => format!("[{lo:.3}, {hi:.3}]"),
            (None, why) => format!("(no interval: {})", why.as_deref().unwrap_or("")),
        }
    }
}

/// One performance target as this run measured it.
#[derive(Clone, Debug, Serialize)]
pub struct Target {
    pub name: String,
    #[serde(flatten)]
    pub estimate: Estimate,
    pub limit: f64,
    /// `value ≤ limit` (else `value ≥ limit`).
    pub at_most: bool,
    /// `met` or `not met` when the interval lies on one side of the limit,
    /// `undetermined` when it holds the limit (or there is no interval).
    pub verdict: &'static str,
}

/// The targets whose cases this run timed. Each is a function of one
/// round's samples: a time, a ratio of two cases, or the spread of three.
pub fn targets(t: &[Timing]) -> Vec<Target> {
    let get = |name: &str| t.iter().find(|x| x.case == name);
    let ratio = |name: &str, over: &str, under: &str, limit: f64, at_most: bool| {
        let (best, per) = paired(t, over, under)?;
        Some(target(name, best, &per, limit, at_most))
    };
    let mut out = Vec::new();
    if let Some(s) = get("synchronous") {
        let name = "synchronous, 1 thread: ns per site-update";
        out.push(target(name, s.ns_per_site_update_min, &s.samples_ns_per_site_update, 3.0, true));
    }
    out.extend(ratio("ascending / synchronous", "ascending", "synchronous", 1.5, true));
    out.extend(ratio("descending / synchronous", "descending", "synchronous", 1.5, true));
    out.extend(ratio("random / synchronous", "random", "synchronous", 1.5, true));
    let rs: Vec<&Timing> =
        ["synchronous/R=2", "synchronous", "synchronous/R=1024"].iter().filter_map(|n| get(n)).collect();
    if rs.len() == 3 {
        let spread = |of: &dyn Fn(&Timing) -> f64| {
            let xs = rs.iter().map(|t| of(t));
            xs.clone().fold(0f64, f64::max) / xs.fold(f64::INFINITY, f64::min)
        };
        let best = spread(&|t| t.ns_per_site_update_min);
        let rounds = rs[0].samples_ns_per_site_update.len();
        let per: Vec<f64> = (0..rounds).map(|i| spread(&|t| t.samples_ns_per_site_update[i])).collect();
        out.push(target("R = 2 … 1024: largest / smallest", best, &per, 1.15, true));
    }
    let one_two = "synchronous/N=2^20/1-thread";
    out.extend(ratio("N = 2^20, 2 threads / 1 thread throughput", one_two, "synchronous/N=2^20/2-threads", 1.8, false));
    out.extend(ratio(
        "64 replicas, 2 threads / 1 thread throughput",
        "ensemble/64/1-thread",
        "ensemble/64/2-threads",
        1.9,
        false,
    ));
    out.extend(ratio(
        "scene with only the three processes / bare kernel",
        "scene/effects-only",
        "synchronous",
        1.03,
        true,
    ));
    for rc in REGIME_CASES {
        let sliding = rc.baselines[1];
        for (limit, what) in [(SPEEDUP_TARGET, ""), (SPEEDUP_STRETCH, " (stretch)")] {
            let name = format!("{}: sliding baseline / kernel, 1 thread{what}", rc.regime.name());
            out.extend(ratio(&name, sliding, rc.kernel, limit, false));
        }
    }
    // Each regime's two-thread gain over the machine's own, round by round.
    if let Some((machine_best, machine)) = paired(t, "machine/1-thread", "machine/2-threads") {
        for rc in REGIME_CASES {
            if let Some((best, gain)) = paired(t, rc.one_thread, rc.two_threads) {
                let per: Vec<f64> = gain.iter().zip(&machine).map(|(g, m)| g / m).collect();
                let name = format!("{}: N = 2^20 2 / 1-thread gain / machine reference gain", rc.regime.name());
                out.push(target(&name, best / machine_best, &per, GAIN_TARGET, false));
            }
        }
    }
    out
}

/// How many times faster than the sliding baseline every regime's kernel
/// must be on one thread, and the stretch goal.
pub const SPEEDUP_TARGET: f64 = 6.0;
pub const SPEEDUP_STRETCH: f64 = 8.0;

/// The share of the machine reference's own 2 / 1-thread gain the kernel
/// must get at `N = 2^20`.
pub const GAIN_TARGET: f64 = 0.9;

/// One regime's kernel beside the straightforward implementations, timed
/// in the same rounds.
#[derive(Serialize)]
pub struct RegimeFigures {
    pub regime: &'static str,
    /// How its fixture is made.
    pub fixture: String,
    pub kernel_case: &'static str,
    /// The median over the rounds.
    pub kernel_ns_per_site_update: f64,
    /// Each baseline this run timed: the literal one, then the sliding one.
    pub baselines: Vec<BaselineFigures>,
}

/// One baseline of a regime.
#[derive(Serialize)]
pub struct BaselineFigures {
    /// `literal` (every window summed with `%` indexing) or `sliding`
    /// (sliding window sums).
    pub form: &'static str,
    pub case: &'static str,
    /// The median over the rounds.
    pub ns_per_site_update: f64,
    /// Baseline time over kernel time, round by round (the speed-up).
    pub speedup: Estimate,
}

/// The regimes whose kernel and at least one baseline this run timed.
pub fn regimes(t: &[Timing]) -> Vec<RegimeFigures> {
    let get = |name: &str| t.iter().find(|x| x.case == name);
    REGIME_CASES
        .iter()
        .filter_map(|rc| {
            let k = get(rc.kernel)?;
            let baselines: Vec<BaselineFigures> = Sums::ALL
                .iter()
                .zip(rc.baselines)
                .filter_map(|(sums, case)| {
                    let (best, per) = paired(t, case, rc.kernel)?;
                    Some(BaselineFigures {
                        form: sums.name(),
                        case,
                        ns_per_site_update: get(case)?.ns_per_site_update,
                        speedup: Estimate::of(best, &per),
                    })
                })
                .collect();
            (!baselines.is_empty()).then(|| RegimeFigures {
                regime: rc.regime.name(),
                fixture: rc.regime.describe(),
                kernel_case: rc.kernel,
                kernel_ns_per_site_update: k.ns_per_site_update,
                baselines,
            })
        })
        .collect()
}

/// Case `over`'s samples divided by case `under`'s, round by round (the
/// cases of a round shared the machine's state), and the ratio of their
/// best samples; `None` unless both ran.
pub fn paired(t: &[Timing], over: &str, under: &str) -> Option<(f64, Vec<f64>)> {
    let get = |name: &str| t.iter().find(|x| x.case == name);
    let (a, b) = (get(over)?, get(under)?);
    let per = a.samples_ns_per_site_update.iter().zip(&b.samples_ns_per_site_update).map(|(x, y)| x / y).collect();
    Some((a.ns_per_site_update_min / b.ns_per_site_update_min, per))
}

/// A per-round figure printed beside the targets: not a target.
#[derive(Serialize)]
pub struct Reference {
    pub name: String,
    #[serde(flatten)]
    pub estimate: Estimate,
}

/// The machine reference's 2 / 1-thread throughput ratio, and the
/// ensemble's ratio over it, round by round; empty unless both machine cases
/// ran. The other virtual CPU of a shared machine is disturbed from one
/// round to the next, so the quotient says what the kernel made of the
/// gain the machine gave in that round.
pub fn machine_reference(t: &[Timing]) -> Vec<Reference> {
    let Some((best, machine)) = paired(t, "machine/1-thread", "machine/2-threads") else { return Vec::new() };
    let name = |s: &str| s.to_string();
    let mut out = vec![Reference {
        name: name("machine reference, 2 threads / 1 thread"),
        estimate: Estimate::of(best, &machine),
    }];
    // (The N = 2^20 gains over the machine's are targets, per regime.)
    if let Some((b, gain)) = paired(t, "ensemble/64/1-thread", "ensemble/64/2-threads") {
        let per: Vec<f64> = gain.iter().zip(&machine).map(|(g, m)| g / m).collect();
        out.push(Reference {
            name: name("64 replicas gain / machine reference gain"),
            estimate: Estimate::of(b / best, &per),
        });
    }
    out
}

/// Per pair of [`super::CELL_PAIRS`] that ran: the `u64` cells' time over
/// the `u32` cells', round by round (above 1: the narrow state is faster).
pub fn cells(t: &[Timing]) -> Vec<Reference> {
    super::CELL_PAIRS
        .iter()
        .filter_map(|&(narrow, wide)| {
            let (best, per) = paired(t, wide, narrow)?;
            Some(Reference { name: format!("{narrow}: u64 cells / u32 cells"), estimate: Estimate::of(best, &per) })
        })
        .collect()
}

pub fn target(name: &str, best: f64, per_round: &[f64], limit: f64, at_most: bool) -> Target {
    let estimate = Estimate::of(best, per_round);
    let verdict = match estimate.interval {
        Some([lo, hi]) if (at_most && hi <= limit) || (!at_most && lo >= limit) => "met",
        Some([lo, hi]) if (at_most && lo > limit) || (!at_most && hi < limit) => "not met",
        _ => "undetermined",
    };
    Target { name: name.to_string(), estimate, limit, at_most, verdict }
}

#[cfg(test)]
mod tests {
    use super::{Timing, cells, machine_reference, regimes, row, target, targets};

    /// The verdict is the side of the limit the whole interval lies on, for
    /// both kinds of target; an interval holding the limit, or none at all,
    /// is undetermined.
    #[test]
    fn a_verdict_needs_the_whole_interval_on_one_side() {
        let rounds = |lo: f64| -> Vec<f64> { (0..7).map(|i| lo + 0.1 * i as f64).collect() }; // [lo, lo + 0.6]
        let v = |r: &[f64], limit: f64, at_most: bool| target("t", r[0], r, limit, at_most).verdict;
        assert_eq!(v(&rounds(1.0), 2.0, true), "met");
        assert_eq!(v(&rounds(2.1), 2.0, true), "not met");
        assert_eq!(v(&rounds(1.5), 2.0, true), "undetermined");
        assert_eq!(v(&rounds(2.0), 1.9, false), "met");
        assert_eq!(v(&rounds(1.0), 1.9, false), "not met");
        assert_eq!(v(&rounds(1.5), 1.9, false), "undetermined");
        // Five rounds give no 95 % interval, however clear they look; the
        // median is still reported.
        let t = target("t", 1.0, &rounds(1.0)[..5], 9.0, true);
        assert_eq!((t.verdict, t.estimate.interval, t.estimate.median), ("undetermined", None, 1.2));
        let t = target("t", 1.0, &rounds(1.0), 2.0, true);
        assert_eq!((t.estimate.interval, t.estimate.median), (Some([1.0, 1.6]), 1.3));
    }

    fn case(name: &'static str, ns: &[f64]) -> Timing {
        // One site-update per step, so seconds are ns / 1e9.
        let taken: Vec<f64> = ns.iter().map(|x| x * 1e-9).collect();
        let mut t = row(&crate::bench::find(name).expect("a case"), 1, &taken);
        t.samples_ns_per_site_update = ns.to_vec(); // exactly, for the arithmetic below
        t
    }

    /// Targets find their cases by name: a renamed case would silently drop
    /// its target from every table. With every case timed, every target and
    /// every reference is there.
    #[test]
    fn every_target_and_reference_finds_its_cases() {
        let all: Vec<Timing> = crate::bench::CASES.iter().map(|c| case(c.name, &[1.0; 7])).collect();
        let names: Vec<String> = targets(&all).into_iter().map(|t| t.name).collect();
        // Eight of the shallow fixture, and per regime the speed-up over
        // the sliding baseline (the target and the stretch) and the
        // two-thread gain over the machine's.
        assert_eq!(names.len(), 8 + 3 * 3, "{names:?}");
        assert_eq!(machine_reference(&all).len(), 2);
        assert_eq!(cells(&all).len(), crate::bench::CELL_PAIRS.len());
        let r: Vec<(&str, Vec<&str>)> =
            regimes(&all).iter().map(|r| (r.regime, r.baselines.iter().map(|b| b.form).collect())).collect();
        let both = vec!["literal", "sliding"];
        assert_eq!(r, [("shallow", both.clone()), ("growing", both.clone()), ("deep", both)]);
    }

    /// A row keeps its samples in the order taken, beside its median and best.
    #[test]
    fn a_row_keeps_its_samples_in_round_order() {
        let c = crate::bench::find("synchronous").unwrap();
        let n = c.site_updates_per_step() as f64;
        let t = row(&c, 4, &[3.0 * n * 1e-9, 1.0 * n * 1e-9, 2.0 * n * 1e-9, 9.0 * n * 1e-9]);
        let close = |a: f64, b: f64| (a - b).abs() < 1e-9;
        assert!(close(t.ns_per_site_update, 2.5) && close(t.ns_per_site_update_min, 1.0), "median and best");
        let order: Vec<f64> = t.samples_ns_per_site_update.iter().map(|x| x.round()).collect();
        assert_eq!(order, [3.0, 1.0, 2.0, 9.0]);
    }

    /// Ratios pair the cases round by round (not their sorted samples),
    /// the spread is largest over smallest, and the thread targets divide
    /// the one-thread time by the two-thread time.
    #[test]
    fn targets_pair_rounds_and_point_the_right_way() {
        let sync = case("synchronous", &[1.0, 2.0, 4.0, 1.0, 3.0, 9.0, 8.0]);
        let asc = case("ascending", &[1.0, 4.0, 2.0, 8.0, 3.0, 9.0, 5.0]);
        let t = targets(&[sync, asc]);
        // Round by round 1, 2, 0.5, 8, 1, 1, 0.625: median 1 in [0.5, 8];
        // sorted samples would give 1.25.
        let a = t.iter().find(|x| x.name == "ascending / synchronous").unwrap();
        assert_eq!((a.estimate.median, a.estimate.interval), (1.0, Some([0.5, 8.0])));

        let r = |x: f64| [x, x * 1.01, x * 0.99, x, x * 1.02, x, x * 0.98];
        let spread = targets(&[
            case("synchronous/R=2", &r(5.0)),
            case("synchronous", &r(7.0)),
            case("synchronous/R=1024", &r(8.0)),
        ]);
        let s = &spread[1];
        assert_eq!(s.name, "R = 2 … 1024: largest / smallest");
        assert!(
            (s.estimate.median - 1.6).abs() < 1e-12 && s.verdict == "not met",
            "spread {} {}",
            s.estimate.median,
            s.verdict
        );

        let one = case("synchronous/N=2^20/1-thread", &r(7.0));
        let two = case("synchronous/N=2^20/2-threads", &r(3.5));
        let th = targets(&[one, two]);
        assert_eq!(th.len(), 1);
        assert!(
            th[0].estimate.median > 1.9 && th[0].estimate.median < 2.1 && th[0].verdict == "met",
            "{} {}",
            th[0].estimate.median,
            th[0].verdict
        );
        // The machine reference is no target, and pairs its rounds too.
        let m = [case("machine/1-thread", &r(3.0)), case("machine/2-threads", &r(2.0))];
        assert!(targets(&m).is_empty());
        let e = &machine_reference(&m)[0].estimate;
        assert!((e.median - 1.5).abs() < 1e-12, "{}", e.median);
        assert!(machine_reference(&m[..1]).is_empty());
        // A thread target over the machine's gain, round by round: 2 / 1.5.
        let both = [
            case("machine/1-thread", &r(3.0)),
            case("machine/2-threads", &r(2.0)),
            case("synchronous/N=2^20/1-thread", &r(7.0)),
            case("synchronous/N=2^20/2-threads", &r(3.5)),
        ];
        assert_eq!(machine_reference(&both).len(), 1);
        let t = targets(&both);
        let g = t.iter().find(|x| x.name.starts_with("shallow: N = 2^20")).expect("the gain target");
        assert!((g.estimate.median - 2.0 / 1.5).abs() < 1e-12 && g.verdict == "met", "{}", g.estimate.median);
        // The speed-up is each baseline's time over the kernel's, round by
        // round; the target (at least 6, stretch 8) is the sliding one's.
        let fast = [
            case("growing/synchronous", &r(10.0)),
            case("growing/baseline/literal", &r(300.0)),
            case("growing/baseline/sliding", &r(70.0)),
        ];
        let f = regimes(&fast);
        assert_eq!((f.len(), f[0].regime), (1, "growing"));
        for (b, (form, want)) in f[0].baselines.iter().zip([("literal", 30.0), ("sliding", 7.0)]) {
            let medians = b.ns_per_site_update / f[0].kernel_ns_per_site_update;
            assert_eq!(b.form, form);
            assert!((b.speedup.median - want).abs() < 1e-12 && (medians - want).abs() < 1e-9, "{form}: {medians}");
        }
        let v = |k: f64| -> Vec<&str> {
            let t = [case("growing/synchronous", &r(k)), case("growing/baseline/sliding", &r(70.0))];
            targets(&t).iter().map(|t| t.verdict).collect()
        };
        // A kernel at 10 ns is 7× faster (the target met, not the stretch),
        // at 7 ns 10× (both), at 14 ns 5× (neither).
        assert_eq!(
            (v(10.0), v(7.0), v(14.0)),
            (vec!["met", "not met"], vec!["met", "met"], vec!["not met", "not met"])
        );
        let literal_only = [case("growing/synchronous", &r(10.0)), case("growing/baseline/literal", &r(90.0))];
        assert!(targets(&literal_only).is_empty(), "the literal baseline's ratio is no target");
        assert_eq!(regimes(&literal_only)[0].baselines.len(), 1);
    }
}
