//! Every bad scene in tests/scenes/ is refused with a message naming the key, the value and what is
//! allowed, by the library and by `isph check` (non-zero exit). No mutation of a good scene panics.

use isph::scene::Scene;
use std::path::{Path, PathBuf};
use std::process::Command;

fn scene_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/scenes")
        .join(name)
}

/// The library's error for a scene file: parse/validate, then the geometric checks.
fn library_error(path: &Path) -> String {
    match Scene::load(path, &[]) {
        Err(e) => e.to_string(),
        Ok(scene) => match isph::run::check(&scene) {
            Err(e) => e.to_string(),
            Ok(_) => panic!("{} was accepted", path.display()),
        },
    }
}

fn assert_refused(file: &str, fragments: &[&str]) {
    let path = scene_path(file);
    let msg = library_error(&path);
    for f in fragments {
        assert!(msg.contains(f), "{file}: message {msg:?} lacks {f:?}");
    }
    let out = Command::new(env!("CARGO_BIN_EXE_isph"))
        .arg("check")
        .arg(&path)
        .output()
        .expect("running isph");
    assert!(!out.status.success(), "isph check {file} exited 0");
    let stderr = String::from_utf8_lossy(&out.stderr);
    for f in fragments {
        assert!(
            stderr.contains(f),
            "isph check {file}: stderr {stderr:?} lacks {f:?}"
        );
    }
    assert!(!stderr.contains("panicked"), "isph check {file} panicked");
}

#[test]
fn negative_dx() {
    assert_refused("bad_dx.toml", &["`dx`", "-0.01", "must be > 0"]);
}

#[test]
fn h_over_dx_out_of_range() {
    assert_refused("bad_h_over_dx.toml", &["`h_over_dx`", "3.5", "[1, 3]"]);
}

#[test]
fn neighbour_skin_out_of_range() {
    assert_refused(
        "bad_neighbour_skin.toml",
        &["`neighbour_skin`", "0.7", "[0, 0.5]"],
    );
}

#[test]
fn dim_not_2_or_3() {
    assert_refused("bad_dim.toml", &["`dim`", "4", "must be 2 or 3"]);
}

#[test]
fn t_end_not_positive() {
    assert_refused("bad_t_end.toml", &["`time.t_end`", "0.0", "must be > 0"]);
}

#[test]
fn body_outside_domain() {
    assert_refused(
        "bad_outside.toml",
        &["`bodies[0].shape`", "water", "outside the domain"],
    );
}

#[test]
fn overlapping_bodies() {
    assert_refused(
        "bad_overlap.toml",
        &["bodies `water` and `tank` overlap", "apart"],
    );
}

#[test]
fn unknown_key() {
    assert_refused(
        "bad_unknown_key.toml",
        &["line 19", "unknown field `ctl`", "expected one of"],
    );
}

#[test]
fn missing_key() {
    assert_refused("bad_missing_key.toml", &["missing field `output_interval`"]);
}

#[test]
fn malformed_toml_names_the_line() {
    assert_refused("bad_malformed.toml", &["line 22", "1000.0.0"]);
}

#[test]
fn override_errors_name_the_argument() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/tank_2d.toml");
    let e = Scene::load(&path, &["time.t_end=-1".into()])
        .unwrap_err()
        .to_string();
    assert!(e.contains("`time.t_end` = -1"), "{e}");
    let e = Scene::load(&path, &["bodies.9.kind=fluid".into()])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("--set bodies.9.kind=fluid") && e.contains("out of range"),
        "{e}"
    );
    let e = Scene::load(&path, &["time.cfl=fast".into()])
        .unwrap_err()
        .to_string();
    assert!(e.contains("cfl"), "{e}");
}

#[test]
fn no_mutation_of_a_good_scene_panics() {
    // Every line of the tank scene replaced by hostile values, one at a time: each must give Ok or a
    // clean error, never a panic, a hang or an attempt to allocate without bound.
    let good =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/tank_2d.toml"))
            .unwrap();
    let lines: Vec<&str> = good.lines().collect();
    let hostile = [
        "",
        "0",
        "-1",
        "1e308",
        "-1e308",
        "nan",
        "inf",
        "1e-300",
        "\"x\"",
        "[]",
        "[1e-300, 1e300]",
        "[0.0]",
        "[0.0, 0.0, 0.0]",
        "{}",
        "true",
    ];
    let mut tried = 0;
    for (i, line) in lines.iter().enumerate() {
        let variants: Vec<String> = match line.split_once('=') {
            Some((key, _)) => hostile.iter().map(|h| format!("{key}= {h}")).collect(),
            None => vec![String::new(), "[[bodies]]".into(), "garbage ]".into()],
        };
        for v in variants {
            let mut text: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
            text[i] = v.clone();
            let text = text.join("\n");
            let result = std::panic::catch_unwind(|| {
                if let Ok(scene) = Scene::parse(&text, "mutant", &[])
                    && scene.validate().is_ok()
                {
                    let _ = isph::run::check(&scene);
                }
            });
            assert!(result.is_ok(), "line {} replaced by {v:?} panicked", i + 1);
            tried += 1;
        }
    }
    assert!(tried > 300);
}

#[test]
fn thermal_theta_below_one_half() {
    assert_refused(
        "bad_thermal_theta.toml",
        &["`thermal.theta`", "0.3", "[0.5, 1]"],
    );
}

#[test]
fn thermal_material_names_no_material() {
    assert_refused(
        "bad_thermal_material.toml",
        &["`thermal.materials[0].material`", "stel", "[[materials]]"],
    );
}

#[test]
fn thermal_scene_without_fluid_needs_a_fixed_step() {
    assert_refused("bad_thermal_no_dt.toml", &["`time.dt`", "fixed time.dt"]);
}

#[test]
fn dem_grain_larger_than_the_neighbour_list() {
    assert_refused(
        "bad_dem_diameter.toml",
        &["`dem.materials[0].diameter`", "0.003", "neighbour list"],
    );
}

#[test]
fn dem_stiffness_and_collision_time_both_given() {
    assert_refused(
        "bad_dem_stiffness.toml",
        &[
            "`dem.materials[0].stiffness`",
            "exactly one of stiffness and collision_time",
        ],
    );
}

#[test]
fn dem_negative_gas_conductivity() {
    assert_refused(
        "bad_dem_gas.toml",
        &["`dem.gas_conductivity`", "-0.026", "≥ 0"],
    );
}

#[test]
fn dem_with_a_fluid_in_two_dimensions() {
    assert_refused("bad_dem_fluid_2d.toml", &["`dem`", "2-D", "3-D model"]);
}

/// A fixed step that would take more than 10^9 steps to t_end (issue 18: `--set time.dt=1e-30`
/// used to pass `isph check`) is refused with the count, unless `time.max_steps` bounds the run.
#[test]
fn an_absurd_step_count_is_refused_unless_bounded() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/tank_2d.toml");
    let e = Scene::load(&path, &["time.dt=1e-30".into()])
        .unwrap_err()
        .to_string();
    assert!(e.contains("time.dt") && e.contains("steps"), "{e}");
    Scene::load(&path, &["time.dt=1e-30".into(), "time.max_steps=10".into()]).unwrap();
    Scene::load(&path, &["time.dt=1e-8".into()]).unwrap();
}
