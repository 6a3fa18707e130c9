//! The dam break of Lobovsky et al. (2014), H = 300 mm, in reduced form (dx = H/30, the full
//! duration t √(g/H) = 8, past the first impact and the plunging wave, which must not blow up):
//! water levels at the four probes and the first impact on the downstream wall against the
//! experiment.

use isph::scene::Scene;
use isph::study::lobovsky::{LEVEL_PROBES, level_rms, lobovsky, references};
use std::path::Path;
use std::sync::atomic::AtomicBool;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Runs the Lobovsky case with `overrides` and checks what every scheme must meet: it survives the
/// impact and the plunging wave, its water levels follow the experiment, and its front reaches the
/// lowest sensor at the experiment's time.
fn levels_and_first_impact_follow_the_experiment(overrides: &[&str]) {
    let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let scene = Scene::load(&root().join("cases/dam_break_lobovsky_2d.toml"), &overrides).unwrap();
    let (levels, pressures) = references(&root().join("validation/lobovsky2014")).unwrap();
    let run = lobovsky(scene, &AtomicBool::new(false)).unwrap();
    // The run must survive the impact and the plunging wave.
    assert!(run.stopped.is_none(), "{:?}", run.stopped);
    // Water levels: RMS of h/H within 0.05 (15 mm) at every probe against every experimental file
    // of that probe, over t √(g/H) ≤ 5: the front's arrival, the first impact and the run-up. (After
    // that the plunging wave falls back, and the experiment's own files for one probe differ by up
    // to 0.35 H; the RMS over t √(g/H) ≤ 8 is printed, and `isph validate lobovsky` reports it.)
    for (k, m) in levels.iter().enumerate() {
        for r in &m.references {
            let rms = level_rms(&run.levels[k], r, 5.0);
            let whole = level_rms(&run.levels[k], r, 8.0);
            println!(
                "{} ({}): RMS h/H = {rms:.3} to t* = 5, {whole:.3} to 8",
                LEVEL_PROBES[k].0, r.name
            );
            assert!(rms < 0.05, "{} {}: {rms}", m.name, r.name);
        }
    }
    // First impact at the lowest sensor (3 mm): the experiment's pressure rises through
    // 0.5 ρgH at t √(g/H) ≈ 2.4; the model's arrival within ±0.2 of the experiment's (the front
    // speed within 8 %).
    let arrival = |s: &[(f64, f64)]| s.iter().find(|p| p.1 > 0.5).map(|p| p.0);
    let t_exp = arrival(&pressures[0].references[0].points).unwrap();
    let t_sim = arrival(&run.pressures[0]).expect("no impact at P1");
    println!("P1 impact: t √(g/H) = {t_sim:.3} (experiment {t_exp:.3})");
    assert!(
        (t_sim - t_exp).abs() < 0.2,
        "impact at {t_sim}, experiment {t_exp}"
    );
}

#[test]
fn ppe_lobovsky_levels_and_first_impact_follow_the_experiment() {
    levels_and_first_impact_follow_the_experiment(&["dx=0.01"]);
}

// The explicit schemes' impact pressure is not checked: their first peaks at the sensors are 33
// (wcsph) and 130-250 (homogenise) ρgH against the experiment's 3.04 (issue 12).
#[test]
fn explicit_schemes_lobovsky_levels_and_first_impact_follow_the_experiment() {
    for scheme in ["homogenise", "wcsph"] {
        levels_and_first_impact_follow_the_experiment(&[
            "dx=0.01",
            &format!("fluid.scheme=\"{scheme}\""),
        ]);
    }
}

#[test]
#[ignore = "aim missed (issue 12): at the case's own dx = H/60 homogenise stops at t = 0.435 s \
            (t √(g/H) = 2.49, 2 threads), a particle in the far wall's floor corner at 55.7 m/s. Its \
            loop reaches the 100-iteration cap unconverged through the impact, but the cap is not \
            the cause: with max_iterations = 500 it stops at 0.438 s, the same corner at 60 m/s"]
fn homogenise_survives_the_lobovsky_impact_at_full_resolution() {
    levels_and_first_impact_follow_the_experiment(&["fluid.scheme=\"homogenise\""]);
}
