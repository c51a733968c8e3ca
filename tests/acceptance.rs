//! The statistical acceptance suite in `cargo test`: the quick suite with
//! its documented seeds must pass, and it must fail for every planted
//! defect (the full calibration over many seeds is `ripples verify
//! --calibrate`, see docs/acceptance.md).

use ripples::verify::{self, Config, Mode, Planted};

fn table(rows: &[verify::Row]) -> String {
    rows.iter()
        .map(|r| format!("{:<8} {:<18} {} | {}", r.verdict.name(), r.law, r.regime, r.measured))
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn the_quick_suite_passes_for_the_model() {
    let rows = verify::run(&Config::new(Mode::Quick, 2), None, &mut |_, _| {});
    println!("{}", table(&rows));
    assert!(rows.len() >= 7, "every law reports");
    for (law, _) in verify::LAWS {
        assert!(rows.iter().any(|r| r.law == law), "{law} has no row");
    }
    assert!(verify::passed(&rows), "a law failed:\n{}", table(&rows));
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
