//! The statistical acceptance suite: the paper's laws as tests over
//! ensembles with fixed, documented seeds, each reporting its measured
//! parameters with confidence intervals and a verdict.
//!
//! Each law states its regime (where the model under our conventions shows
//! it). A claim of the paper that the model does not reproduce under the
//! documented conventions is reported with the verdict `finding` and its
//! evidence, not bent into a pass (see docs/findings.md).

mod laws;
mod models;
pub mod planted;
pub mod row;
pub mod variant;

pub use planted::Planted;
pub use row::{Check, Fmt, Measured, OnFailure, Op, Param};
pub use variant::Variant;

use crate::engine::RunSpec;
use crate::init::Profile;
use crate::model::bfs::BfsParams;
use crate::model::{KernelSpec, ModelParams};
use crate::update::{Effects, Order, Sampler};

/// How much work a suite run does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// What CI runs: a few replicas per law.
    Quick,
    /// Four times the replicas: tighter intervals.
    Full,
}

impl Mode {
    fn replicas(self, quick: usize) -> usize {
        match self {
            Mode::Quick => quick,
            Mode::Full => 4 * quick,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    Pass,
    Fail,
    /// The paper's claim is not reproduced under our conventions: recorded,
    /// not counted as a failure of the implementation.
    Finding,
    /// The statistic could not be computed from the ensemble (too few
    /// determined replicas, a fit that does not converge): fails the suite,
    /// as a failure does.
    Undetermined,
}

impl Verdict {
    pub const ALL: [Verdict; 4] = [Verdict::Pass, Verdict::Fail, Verdict::Finding, Verdict::Undetermined];

    /// As the table prints it (failing verdicts in capitals).
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Pass => "pass",
            Verdict::Fail => "FAIL",
            Verdict::Finding => "finding",
            Verdict::Undetermined => "UNDETERMINED",
        }
    }

    /// As `verify --json` writes it.
    pub fn key(self) -> &'static str {
        match self {
            Verdict::Pass => "pass",
            Verdict::Fail => "fail",
            Verdict::Finding => "finding",
            Verdict::Undetermined => "undetermined",
        }
    }

    /// The verdict of a name or key.
    pub fn parse(s: &str) -> Option<Verdict> {
        Verdict::ALL.into_iter().find(|v| v.name() == s || v.key() == s)
    }

    /// Whether the row fails the suite (a failure or an undetermined row).
    pub fn fails(self) -> bool {
        matches!(self, Verdict::Fail | Verdict::Undetermined)
    }
}

/// One line of the verification table.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    pub law: &'static str,
    pub regime: String,
    /// The table's text, rendered from `params`.
    pub measured: String,
    pub expected: String,
    pub verdict: Verdict,
    /// Why the verdict: the checks that did not hold, or why the statistic
    /// is undetermined.
    pub reason: String,
    pub params: Vec<Param>,
    /// The expectation as numbers; the verdict is what they say.
    pub checks: Vec<Check>,
    /// The replica seeds the row rests on.
    pub seeds: Vec<u64>,
    /// Wall time of the work done for this row (see [`row::Rows`]).
    pub seconds: f64,
    /// The data behind the verdict, for the report's figure.
    pub data: Vec<row::Panel>,
    /// The reading it was judged under ([`Variant::name`]).
    pub variant: &'static str,
}

impl Row {
    /// The model a row is about: `bfs` for the laws, the kind named first
    /// in the regime for the comparison models.
    pub fn model(&self) -> &'static str {
        if self.law != "models" {
            return "bfs";
        }
        let first = self.regime.split_whitespace().next().unwrap_or("");
        crate::model::Kind::from_name(first).map_or("bfs", |k| k.name())
    }
}

/// How to run the suite.
#[derive(Clone, Copy, Debug)]
pub struct Config {
    pub mode: Mode,
    pub threads: usize,
    /// Added to every law's documented base seed (0 in CI; the calibration
    /// varies it to draw independent ensembles).
    pub seed_offset: u64,
    pub planted: Planted,
    /// The update order and sampler every law runs under.
    pub variant: Variant,
}

impl Config {
    pub fn new(mode: Mode, threads: usize) -> Config {
        Config { mode, threads, seed_offset: 0, planted: Planted::None, variant: Variant::REFERENCE }
    }

    /// `spec` as this configuration runs it: under its variant, with its
    /// planted defect.
    pub fn prepare(&self, spec: &mut RunSpec) {
        self.variant.apply(spec);
        self.planted.apply(spec);
    }
}

/// A law of the suite: its name and the function that checks it.
pub type Law = (&'static str, fn(&Config) -> Vec<Row>);

/// The laws, in the order the paper states them.
pub const LAWS: [Law; 8] = [
    ("instability", laws::instability),
    ("coarsening", laws::coarsening),
    ("sigma-saturation", laws::sigma_saturation),
    ("hmax-saturation", laws::hmax_saturation),
    ("deposition-length", laws::deposition_length),
    ("size-speed", laws::size_speed),
    ("collisions", laws::collisions),
    ("models", models::models),
];

/// Whether a law is selected by a filter: a comma-separated list of
/// substrings of law names (no filter selects every law).
pub fn selects(filter: Option<&str>, name: &str) -> bool {
    filter.is_none_or(|f| f.split(',').map(str::trim).any(|part| !part.is_empty() && name.contains(part)))
}

/// Run every law (or those [`selects`] picks), calling `progress` after
/// each.
pub fn run(cfg: &Config, filter: Option<&str>, progress: &mut dyn FnMut(&str, &[Row])) -> Vec<Row> {
    let mut rows = Vec::new();
    for (name, law) in LAWS {
        if !selects(filter, name) {
            continue;
        }
        let mut these = law(cfg);
        for r in &mut these {
            r.variant = cfg.variant.name();
        }
        progress(name, &these);
        rows.extend(these);
    }
    rows
}

/// [`run`] under each of `variants` in turn, with `base`'s seeds and mode:
/// the rows of the first reading, then the next. `progress` is called after
/// each law with the reading it ran under.
pub fn run_readings(
    base: &Config,
    variants: &[Variant],
    filter: Option<&str>,
    progress: &mut dyn FnMut(Variant, &str, &[Row]),
) -> Vec<Row> {
    let mut rows = Vec::new();
    for &variant in variants {
        let cfg = Config { variant, ..*base };
        rows.extend(run(&cfg, filter, &mut |name, these| progress(variant, name, these)));
    }
    rows
}

/// All rows pass (findings do not fail the suite).
pub fn passed(rows: &[Row]) -> bool {
    rows.iter().all(|r| !r.verdict.fails())
}

/// Calibration: how often each law fails, over `seeds` independent
/// ensembles (seed offsets `1..=seeds`, times 10^6 so they never meet the
/// documented bases), for the correct model and each planted defect.
pub struct Calibration {
    pub variant: Planted,
    /// `(law, failures, runs)`.
    pub laws: Vec<(&'static str, usize, usize)>,
    /// Runs in which at least one law failed.
    pub suite_failures: usize,
    pub runs: usize,
    /// Every failed row with the seed offset of its run, for diagnosis.
    pub failed_rows: Vec<(u64, Row)>,
}

pub fn calibrate(
    mode: Mode,
    threads: usize,
    reading: Variant,
    variant: Planted,
    seeds: u64,
    filter: Option<&str>,
    progress: &mut dyn FnMut(u64),
) -> Calibration {
    let mut laws: Vec<(&'static str, usize, usize)> = Vec::new();
    let mut suite_failures = 0;
    let mut failed_rows = Vec::new();
    for k in 1..=seeds {
        let cfg =
            Config { seed_offset: k * 1_000_000, planted: variant, variant: reading, ..Config::new(mode, threads) };
        let mut any = false;
        for (name, law) in LAWS {
            if !selects(filter, name) {
                continue;
            }
            let rows = law(&cfg);
            let failed = !passed(&rows);
            failed_rows.extend(rows.into_iter().filter(|r| r.verdict.fails()).map(|r| (cfg.seed_offset, r)));
            any |= failed;
            match laws.iter_mut().find(|l| l.0 == name) {
                Some(l) => {
                    l.1 += failed as usize;
                    l.2 += 1;
                }
                None => laws.push((name, failed as usize, 1)),
            }
        }
        suite_failures += any as usize;
        progress(k);
    }
    Calibration { variant, laws, suite_failures, runs: seeds as usize, failed_rows }
}

/// A Nishimori–Ouchi (or, with `avalanche`, SCA) scene in core form: `N`
/// sites, a flat bed of `height ± 2`, `q = 1, l0 = 20, b = 1, D = 0.1` (the
/// bundled scenes' parameters).
pub(crate) fn nishimori_ouchi(sites: usize, height: u64, steps: u64, avalanche: Option<u64>) -> RunSpec {
    let p = crate::model::NoParams { q: 1.0, l0: 20.0, b: 1.0, d: 0.1, saltation: true, creep: true };
    let mut spec = bfs(sites, height, 0, 1.0, 1.0, steps);
    spec.kernel.model = match avalanche {
        Some(_) => ModelParams::Sca(p),
        None => ModelParams::NishimoriOuchi(p),
    };
    spec.kernel.effects = Effects { deposition: false, erosion: false, transport: false };
    spec.kernel.avalanche = avalanche.map(|slope| crate::model::Avalanche { slope, lee_only: false });
    spec
}

/// A BFS scene in core form: `N` sites, a flat bed of `height ± 2`, `R = 32`.
pub(crate) fn bfs(sites: usize, height: u64, shift: i64, beta_e: f64, beta_d: f64, steps: u64) -> RunSpec {
    RunSpec {
        kernel: KernelSpec {
            seed: 0,
            sites,
            model: ModelParams::Bfs(BfsParams {
                window: 32,
                shift,
                beta_erosion: beta_e,
                beta_deposition: beta_d,
                defect: Default::default(),
            }),
            order: Order::Synchronous,
            sampler: Sampler::Binomial,
            effects: Effects::ALL,
            hop: 1,
            avalanche: None,
        },
        steps,
        profile: Profile::Flat { height, noise: 2 },
        flowing: 0,
        tracers: None,
    }
}

/// A row as a JUnit test case: class `ripples.<law>`, named
/// `<law>: <regime>`; a finding is skipped with its reason.
fn case(r: &Row) -> crate::junit::Case {
    use crate::junit::{Case, Outcome};
    // The reference reading keeps the plain class and name; another is
    // named in both, so a page keyed by names holds every reading's row.
    let (class, name) = if r.variant == Variant::REFERENCE.name() {
        (format!("ripples.{}", r.law), format!("{}: {}", r.law, r.regime))
    } else {
        (format!("ripples.{}.{}", r.variant, r.law), format!("{} ({}): {}", r.law, r.variant, r.regime))
    };
    Case {
        class,
        name,
        seconds: Some(r.seconds),
        outcome: match r.verdict {
            Verdict::Pass => Outcome::Pass,
            Verdict::Fail => Outcome::Failure(r.reason.clone()),
            Verdict::Undetermined => Outcome::Error(format!("undetermined: {}", r.reason)),
            Verdict::Finding => Outcome::Skipped(format!("finding: {}", r.reason)),
        },
        out: format!("{} {}: measured {}; expected {}", r.verdict.key(), r.law, r.measured, r.expected),
    }
}

/// Each row's key: its JUnit test case's name (unique, ASCII), so a
/// report's row, the JSON's and the test case are found by one name.
pub fn keys(rows: &[Row]) -> Vec<String> {
    crate::junit::names(&rows.iter().map(case).collect::<Vec<_>>())
}

/// The suite as JUnit XML (see [`crate::junit`]): a test case per row in
/// the class `ripples.<law>`; a finding is skipped with `finding: …`, an
/// undetermined row is an error.
pub fn junit(rows: &[Row], seconds: f64, timestamp: &str, properties: &[(String, String)]) -> String {
    use crate::junit::Suite;
    let cases = rows.iter().map(case).collect();
    let suite = Suite {
        name: "ripples verify".into(),
        timestamp: timestamp.to_owned(),
        seconds,
        properties: properties.to_vec(),
        cases,
    };
    crate::junit::render(&suite)
}

#[cfg(test)]
mod tests {
    use super::row::{Check, Measured, Op, judge, undetermined};
    use super::{Verdict, passed, selects};

    #[test]
    fn verdict_names_keys_and_which_fail_the_suite() {
        let table = [
            (Verdict::Pass, "pass", "pass", false),
            (Verdict::Fail, "FAIL", "fail", true),
            (Verdict::Finding, "finding", "finding", false),
            (Verdict::Undetermined, "UNDETERMINED", "undetermined", true),
        ];
        for (v, name, key, fails) in table {
            assert_eq!((v.name(), v.key(), v.fails()), (name, key, fails), "{v:?}");
            assert_eq!(Verdict::parse(name), Some(v), "{name}");
            assert_eq!(Verdict::parse(key), Some(v), "{key}");
        }
        assert_eq!(Verdict::parse("Fail"), None);
        assert_eq!(Verdict::parse(""), None);
    }

    #[test]
    fn the_suite_passes_unless_a_row_fails_or_is_undetermined() {
        let row = |v: f64| {
            let m = Measured::new().val("x", v, Default::default());
            let checks = vec![
                Check::fail("x", Op::ValueAbove { bound: 0.0 }),
                Check::finding("x", Op::ValueAbove { bound: 1.0 }),
            ];
            judge("instability", "r", "x > 0", m, checks)
        };
        let (pass, finding, fail) = (row(2.0), row(0.5), row(-1.0));
        assert_eq!((pass.verdict, finding.verdict, fail.verdict), (Verdict::Pass, Verdict::Finding, Verdict::Fail));
        let undetermined = undetermined("instability", "r", "too few", "x > 0", vec![], vec![]);
        assert!(passed(&[]));
        assert!(passed(&[pass.clone(), finding.clone()]));
        assert!(!passed(&[pass.clone(), fail]));
        assert!(!passed(&[undetermined, pass, finding]));
    }

    #[test]
    fn law_filter_is_a_comma_separated_list_of_name_parts() {
        assert!(selects(None, "collisions"));
        assert!(selects(Some("hmax,sigma"), "sigma-saturation") && selects(Some("hmax, sigma"), "hmax-saturation"));
        assert!(!selects(Some("hmax,sigma"), "coarsening"));
        assert!(!selects(Some(","), "coarsening") && !selects(Some(""), "coarsening"));
    }
}
