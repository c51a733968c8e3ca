//! The statistical acceptance suite in `cargo test`: the quick suite with
//! its documented seeds must pass, under the descending order it must fail
//! only where docs/findings.md says that reading differs, and it must fail
//! for every planted defect (the full calibration over many seeds is `ripples verify
//! --calibrate`, see docs/acceptance.md).

use ripples::verify::{self, Config, Mode, Planted, Variant};

fn table(rows: &[verify::Row]) -> String {
    rows.iter()
        .map(|r| format!("{:<8} {:<18} {} | {}", r.verdict.name(), r.law, r.regime, r.measured))
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn the_quick_suite_passes_for_the_model_and_under_descending_differs_only_where_documented() {
    let rows = verify::run(&Config::new(Mode::Quick, 2), None, &mut |_, _| {});
    println!("{}", table(&rows));
    assert!(rows.len() >= 7, "every law reports");
    for (law, _) in verify::LAWS {
        assert!(rows.iter().any(|r| r.law == law), "{law} has no row");
    }
    assert!(verify::passed(&rows), "a law failed:\n{}", table(&rows));
    under_a_sequential_order_only_the_sigma_ansatz_at_s_over_r_one_eighth_fails(&rows);
}

/// The quick matrix's second column (docs/findings.md, "Under other
/// readings"): under the descending order, with the same seeds, every law
/// holds but the sigma(t) ansatz at S = 4, which the sequential orders fit
/// with R2 below 0.9; and the laws the orders share keep synchronous's
/// verdict row by row.
fn under_a_sequential_order_only_the_sigma_ansatz_at_s_over_r_one_eighth_fails(reference: &[verify::Row]) {
    let cfg = Config { variant: Variant::from_name("descending").unwrap(), ..Config::new(Mode::Quick, 2) };
    let rows = verify::run(&cfg, None, &mut |_, _| {});
    println!("descending:\n{}", table(&rows));
    assert_eq!(rows.len(), reference.len());
    let failed: Vec<&str> = rows.iter().filter(|r| r.verdict.fails()).map(|r| r.regime.as_str()).collect();
    assert_eq!(failed.len(), 1, "{failed:?}");
    assert!(failed[0].starts_with("N=4096 R=32 S=4 "), "{failed:?}");
    for (d, s) in rows.iter().zip(reference) {
        assert_eq!((d.law, &d.regime, d.variant, s.variant), (s.law, &s.regime, "descending", "synchronous"));
        assert_eq!(d.seeds, s.seeds, "common random numbers: {}", d.regime);
        if ["instability", "coarsening", "deposition-length", "size-speed", "collisions"].contains(&d.law) {
            assert_eq!(d.verdict, s.verdict, "{}: {}", d.law, d.regime);
        }
    }
}

#[test]
fn the_quick_suite_fails_for_every_planted_defect() {
    if !crate::common::process::slow_tier("the quick suite once per planted defect") {
        return;
    }
    for defect in Planted::DEFECTS {
        let cfg = Config { planted: defect, ..Config::new(Mode::Quick, 2) };
        let rows = verify::run(&cfg, None, &mut |_, _| {});
        let mut failed: Vec<&str> = rows.iter().filter(|r| r.verdict.fails()).map(|r| r.law).collect();
        failed.dedup();
        println!("{}: caught by {failed:?}", defect.name());
        assert!(!failed.is_empty(), "{} passed the suite:\n{}", defect.name(), table(&rows));
    }
}
