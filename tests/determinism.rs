//! Determinism across thread counts (issue 18, item 4): the same scene run by the binary with
//! `--threads 1` and `--threads 2` writes identical frames, bit for bit, and identical per-step
//! diagnostics but for the wall times (`wall_*` keys) — for each pressure scheme and solver, the
//! DEM, the thermal step and a scene coupling all three.

use isph::output::mcap::RunFile;

mod common;
use std::path::Path;

/// Runs `case` (a file of cases/ with `--set`/`--scheme` arguments) at 1 and 2 threads and
/// compares the two run files.
fn same_at_one_and_two_threads(case: &str, args: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let scene = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("cases")
        .join(case);
    let run = |threads: &str| {
        let path = dir.path().join(format!("t{threads}.mcap"));
        let status = std::process::Command::new(env!("CARGO_BIN_EXE_isph"))
            .args(["--threads", threads, "run", "--quiet"])
            .args(args)
            .arg("--out")
            .arg(&path)
            .arg(&scene)
            .status()
            .unwrap();
        assert!(
            status.success(),
            "{case} {args:?} at {threads} threads failed"
        );
        RunFile::open(&path).unwrap()
    };
    let (one, two) = (run("1"), run("2"));
    common::assert_same_run(
        &one,
        &two,
        |k| k.starts_with("wall_"),
        &format!("{case} {args:?}"),
    );
}

#[test]
fn the_projection_is_the_same_at_one_and_two_threads_with_every_solver() {
    for solver in ["cholesky", "pcg-ic0", "pcg-amg", "pcg-jacobi"] {
        same_at_one_and_two_threads(
            "dam_break_2d.toml",
            &[
                "--set",
                "time.t_end=0.05",
                "--scheme",
                &format!("ppe:{solver}"),
            ],
        );
    }
}

#[test]
fn the_explicit_schemes_are_the_same_at_one_and_two_threads() {
    same_at_one_and_two_threads(
        "dam_break_2d.toml",
        &["--set", "time.t_end=0.05", "--scheme", "homogenise"],
    );
    same_at_one_and_two_threads(
        "dam_break_2d.toml",
        &["--set", "time.t_end=0.02", "--scheme", "wcsph"],
    );
}

#[test]
fn dem_thermal_and_coupled_scenes_are_the_same_at_one_and_two_threads() {
    same_at_one_and_two_threads(
        "dem_settling_3d.toml",
        &[
            "--set",
            "time.t_end=0.005",
            "--set",
            "time.output_interval=0.001",
        ],
    );
    same_at_one_and_two_threads("melting_block_2d.toml", &["--set", "time.t_end=0.05"]);
    // Fluid, grains and heat in one scene (molten flux on a powder bed).
    same_at_one_and_two_threads(
        "melt_on_bed_3d.toml",
        &[
            "--set",
            "time.t_end=0.005",
            "--set",
            "time.output_interval=0.001",
        ],
    );
}
