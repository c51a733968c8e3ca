//! The statistical tier's reference tables: the moments of every compared
//! observable at every record step over [`REPLICAS`] replicas of this
//! engine, in `golden/conformance/reference.csv` (compiled into the
//! binary), and a digest of every block of [`BLOCK`] replicas' values in
//! `golden/conformance/blocks.csv`, so that any block can be regenerated and
//! checked on its own.
//!
//! `ripples conform reference --out golden/conformance` regenerates both;
//! the numbers are a function of the cases and this engine only (replica
//! `r` of every case has seed `replica_seed(REFERENCE_SEED, r)`, values are
//! reduced in replica order), so the files are reproduced byte for byte on
//! any machine and thread count.

use super::{Error, KitCase};
use crate::conformance::judge::{Point, point_values, reference_from, reference_points};
use crate::conformance::moments::Moments;
use crate::conformance::{Tier, subject};
use crate::ensemble::{map_replicas, replica_seed};
use crate::observe::Quantity;

/// Replicas of every reference.
pub const REPLICAS: usize = 10_000;
/// Replicas per block digest.
pub const BLOCK: usize = 100;
/// The base of the reference replicas' seeds.
pub const REFERENCE_SEED: u64 = 0x5245_4645_5245_4e43;

pub const REFERENCE_FILE: &str = "reference.csv";
pub const BLOCKS_FILE: &str = "blocks.csv";
const REFERENCE_TEXT: &str = include_str!("../../golden/conformance/reference.csv");
const BLOCKS_TEXT: &str = include_str!("../../golden/conformance/blocks.csv");

const REFERENCE_HEADER: &str = "case,quantity,step,n,mean,var,m4";
const BLOCKS_HEADER: &str = "case,block,replicas,xxh3";

/// One replica's values at the case's reference points.
pub fn replica_values(case: &KitCase, r: usize) -> Vec<f64> {
    point_values(&case.case, &subject::run(&case.case, replica_seed(REFERENCE_SEED, r), None))
}

/// The digest of a block's values: xxh3-64 of every value's bits, replica
/// by replica.
pub fn block_digest(values: &[Vec<f64>]) -> String {
    let mut x = xxhash_rust::xxh3::Xxh3::new();
    for v in values {
        for f in v {
            x.update(&f.to_bits().to_le_bytes());
        }
    }
    crate::lattice::digest_hex(x.digest())
}

/// The reference of `case` computed now, with its block digests.
pub fn compute(case: &KitCase, replicas: usize, threads: usize) -> (Vec<Point>, Vec<String>) {
    let values = map_replicas(replicas, threads, |r| replica_values(case, r));
    let blocks = values.chunks(BLOCK).map(block_digest).collect();
    (reference_from(&case.case, &values), blocks)
}

/// The two files' text for `cases` (statistical ones only), computed now.
pub fn render(cases: &[KitCase], threads: usize, progress: &mut dyn FnMut(&str)) -> (String, String) {
    let mut table = format!("{REFERENCE_HEADER}\n");
    let mut blocks = format!("{BLOCKS_HEADER}\n");
    for c in cases.iter().filter(|c| c.case.tier == Tier::Statistical) {
        let (points, digests) = compute(c, REPLICAS, threads);
        for p in &points {
            let m = &p.moments;
            table += &format!("{},{},{},{},{},{},{}\n", c.name(), p.quantity.name(), p.step, m.n, m.mean, m.var, m.m4);
        }
        for (b, d) in digests.iter().enumerate() {
            blocks += &format!("{},{b},{},{d}\n", c.name(), BLOCK.min(REPLICAS - b * BLOCK));
        }
        progress(c.name());
    }
    (table, blocks)
}

/// The bundled reference of `case`, or why there is none.
pub fn bundled(case: &KitCase) -> Result<Vec<Point>, Error> {
    let want = reference_points(&case.case);
    let mut out = Vec::with_capacity(want.len());
    for (k, line) in REFERENCE_TEXT.lines().enumerate().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        if f.first() != Some(&case.name()) {
            continue;
        }
        let bad = || Error::Cases(format!("golden/conformance/{REFERENCE_FILE}:{}: not a reference row", k + 1));
        let [_, q, step, n, mean, var, m4] = f[..] else { return Err(bad()) };
        let quantity = Quantity::ALL.into_iter().find(|x| x.name() == q).ok_or_else(bad)?;
        let num = |s: &str| s.parse::<f64>().map_err(|_| bad());
        out.push(Point {
            quantity,
            step: step.parse().map_err(|_| bad())?,
            moments: Moments { n: n.parse().map_err(|_| bad())?, mean: num(mean)?, var: num(var)?, m4: num(m4)? },
        });
    }
    let have: Vec<(Quantity, u64)> = out.iter().map(|p| (p.quantity, p.step)).collect();
    if have != want {
        return Err(Error::Cases(format!(
            "golden/conformance/{REFERENCE_FILE} has no complete reference for case {} ({} of {} points); \
             regenerate it with `ripples conform reference --out golden/conformance`",
            case.name(),
            have.len(),
            want.len()
        )));
    }
    Ok(out)
}

/// The bundled digest of block `b` of `case`.
pub fn bundled_block(case: &str, b: usize) -> Option<String> {
    BLOCKS_TEXT.lines().skip(1).find_map(|line| {
        let f: Vec<&str> = line.split(',').collect();
        (f.len() == 4 && f[0] == case && f[1] == b.to_string()).then(|| f[3].to_owned())
    })
}

/// The bundled files' text (for `conform reference --check`).
pub fn bundled_text() -> (&'static str, &'static str) {
    (REFERENCE_TEXT, BLOCKS_TEXT)
}
