//! Fuzzing (issue 18, item 3): seeded mutations of every scene in `cases/` and `tests/scenes/` —
//! `--set` overrides of existing and made-up keys with hostile values (0, negatives, NaN, ±inf,
//! 1e308, subnormals, wrong types and lengths), deleted, duplicated and cut lines, numbers
//! replaced in the text — through the parser and the validator, and one step of each accepted
//! scene small enough to build (at most [`STEP_PARTICLES`] particles). A case passes when it
//! neither panics nor hangs (more than [`HANG_S`] seconds), and a refusal names what it refuses:
//! the key it was given (`--set` key, or a key of the message), or the line of a syntax error.
//!
//! `cargo test --release --test fuzz` runs a fixed-seed batch of [`CI_CASES`];
//! `FUZZ_CASES=100000 FUZZ_SEED=… cargo test --release --test fuzz -- --ignored --nocapture`
//! runs a long one. A failing case prints its seed scene, overrides and text change, so it can
//! be replayed; found failures are kept as fixed cases in [`REGRESSIONS`].

use isph::scene::Scene;
use isph::sim::Simulation;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// Cases of the batch CI runs.
const CI_CASES: usize = 1500;
/// Largest estimated particle count for which a case also builds the scene and takes a step.
const STEP_PARTICLES: f64 = 20_000.0;
/// A case taking longer than this is a hang.
const HANG_S: u64 = 60;

/// Hostile values for `--set` and for numbers in the text.
const VALUES: &[&str] = &[
    "0",
    "-1",
    "1",
    "0.5",
    "2",
    "3",
    "7",
    "1e9",
    "1e308",
    "-1e308",
    "1e-308",
    "5e-324",
    "nan",
    "inf",
    "-inf",
    "-0.0",
    "\"\"",
    "\"x\"",
    "\"fluid\"",
    "\"wall\"",
    "\"grain\"",
    "\"box\"",
    "true",
    "false",
    "[]",
    "[0.0]",
    "[1.0, 2.0]",
    "[1.0, 2.0, 3.0]",
    "[0.0, 0.0, 0.0, 0.0]",
    "[nan, 0.0, 0.0]",
    "[1e308, -1e308]",
    "{}",
    "{ type = \"box\" }",
    "{ type = \"ball\" }",
    "18446744073709551615",
    "-9223372036854775808",
    "65536",
    "1e-30",
    "0.001",
    "100",
];

/// A replayed case: seed scene, overrides, and a text edit (the first `from` becomes `to`).
type Regression = (
    &'static str,
    &'static [&'static str],
    Option<(&'static str, &'static str)>,
);

/// Cases found by the long runs, replayed every time.
const REGRESSIONS: &[Regression] = &[
    // Hung: k_n = 1e308 gave a DEM step of 0 and endless sub-steps; now refused by the validator.
    (
        "cases/column_collapse_2d.toml",
        &["dem.materials.0.stiffness=1e308"],
        Some(("gravity = [0.0, -9.81]\n", "")),
    ),
    // A step of 1e-308 s overflows the PPE's right-hand side: the stop now says when.
    ("cases/dam_break_2d.toml", &["time.t_end=1e-308"], None),
    ("cases/tank_2d.toml", &["gravity=[1e308, -1e308]"], None),
    (
        "cases/dam_break_2d.toml",
        &["materials.0.density=5e-324"],
        None,
    ),
];

/// SplitMix64 (Steele, Lea & Flood 2014): a seeded, portable stream.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    fn pick<'a, T>(&mut self, v: &'a [T]) -> &'a T {
        &v[self.below(v.len())]
    }
}

/// Every scene of the corpus: (path, text).
fn corpus() -> Vec<(String, String)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut out = Vec::new();
    for dir in ["cases", "tests/scenes"] {
        let mut files: Vec<_> = std::fs::read_dir(root.join(dir))
            .unwrap()
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect();
        files.sort();
        for f in files {
            let text = std::fs::read_to_string(&f).unwrap();
            out.push((f.strip_prefix(root).unwrap().display().to_string(), text));
        }
    }
    out
}

/// Hostile values of the type a key holds: numbers for numbers, arrays for arrays, strings for
/// strings (the whole of [`VALUES`] otherwise).
fn values_like(v: Option<&toml::Value>) -> Vec<&'static str> {
    let number = |s: &&str| s.parse::<f64>().is_ok() || ["nan", "inf", "-inf"].contains(s);
    match v {
        Some(toml::Value::Float(_) | toml::Value::Integer(_)) => {
            VALUES.iter().copied().filter(number).collect()
        }
        Some(toml::Value::Array(_)) => VALUES
            .iter()
            .copied()
            .filter(|s| s.starts_with('['))
            .collect(),
        Some(toml::Value::String(_)) => VALUES
            .iter()
            .copied()
            .filter(|s| s.starts_with('"'))
            .collect(),
        _ => VALUES.to_vec(),
    }
}

/// The value at a dotted path.
fn at<'a>(v: &'a toml::Value, path: &str) -> Option<&'a toml::Value> {
    path.split('.').try_fold(v, |v, k| match v {
        toml::Value::Table(t) => t.get(k),
        toml::Value::Array(a) => k.parse::<usize>().ok().and_then(|i| a.get(i)),
        _ => None,
    })
}

/// The dotted paths of the leaves of a TOML value (array entries by index).
fn leaves(v: &toml::Value, prefix: &str, out: &mut Vec<String>) {
    let join = |k: &str| {
        if prefix.is_empty() {
            k.to_string()
        } else {
            format!("{prefix}.{k}")
        }
    };
    match v {
        toml::Value::Table(t) => {
            for (k, x) in t {
                out.push(join(k));
                leaves(x, &join(k), out);
            }
        }
        toml::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                out.push(join(&i.to_string()));
                leaves(x, &join(&i.to_string()), out);
            }
        }
        _ => {}
    }
}

/// One mutated case.
#[derive(Debug, Clone)]
struct Case {
    scene: String,
    text: String,
    overrides: Vec<String>,
    edit: Option<String>,
}

fn mutate(rng: &mut Rng, corpus: &[(String, String)]) -> Case {
    let (scene, text) = rng.pick(corpus).clone();
    let mut keys = Vec::new();
    let tree = text.parse::<toml::Table>().ok().map(toml::Value::Table);
    if let Some(v) = &tree {
        leaves(v, "", &mut keys);
    }
    let mut case = Case {
        scene,
        text,
        overrides: Vec::new(),
        edit: None,
    };
    let what = rng.below(4);
    if what != 1 {
        for _ in 0..1 + rng.below(3) {
            let key = if keys.is_empty() || rng.below(5) == 0 {
                let made_up = ["zzz", "dt", "0", "max", "min", "type", "1"];
                let base = if keys.is_empty() {
                    "time".to_string()
                } else {
                    rng.pick(&keys).clone()
                };
                format!("{base}.{}", rng.pick(&made_up))
            } else {
                rng.pick(&keys).clone()
            };
            let like = values_like(tree.as_ref().and_then(|t| at(t, &key)));
            let pool = if rng.below(5) == 0 {
                VALUES.to_vec()
            } else {
                like
            };
            case.overrides.push(format!("{key}={}", rng.pick(&pool)));
        }
    }
    if what != 0 {
        let lines: Vec<&str> = case.text.lines().collect();
        let i = rng.below(lines.len());
        let mut out: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
        let edit = match rng.below(4) {
            0 => {
                out.remove(i);
                format!("line {} deleted", i + 1)
            }
            1 => {
                out.insert(i, lines[i].to_string());
                format!("line {} duplicated", i + 1)
            }
            2 => {
                let cut = rng.below(case.text.len());
                let cut = (0..=cut)
                    .rev()
                    .find(|&c| case.text.is_char_boundary(c))
                    .unwrap_or(0);
                out = case.text[..cut].lines().map(|s| s.to_string()).collect();
                format!("cut at byte {cut}")
            }
            _ => {
                // The first number on the line becomes a hostile value.
                let line = &lines[i];
                let start = line.find(|c: char| c.is_ascii_digit());
                match start {
                    Some(s) => {
                        let end = line[s..]
                            .find(|c: char| !(c.is_ascii_alphanumeric() || c == '.' || c == '-'))
                            .map_or(line.len(), |e| s + e);
                        let v = rng.pick(VALUES);
                        out[i] = format!("{}{v}{}", &line[..s], &line[end..]);
                        format!("line {}: number → {v}", i + 1)
                    }
                    None => "no number on the line".into(),
                }
            }
        };
        case.text = out.join("\n");
        case.edit = Some(edit);
    }
    case
}

/// Runs one case; `Err` describes a failure (a refusal that names nothing, or a panic).
fn check(case: &Case) -> Result<&'static str, String> {
    let scene = match Scene::parse(&case.text, &case.scene, &case.overrides) {
        Ok(s) => s,
        Err(e) => {
            let message = e.to_string();
            // A scene that parses alone and not with the overrides is refused for an override:
            // the message must name it, not a line of a rewritten scene the user never saw.
            let alone = case.text.parse::<toml::Table>().is_ok()
                && toml::from_str::<Scene>(&case.text).is_ok();
            if alone && !case.overrides.is_empty() && !message.starts_with("--set ") {
                return Err(format!("an override's refusal does not name it: {message}"));
            }
            return names_its_key(case, &message).map(|_| "refused by the parser");
        }
    };
    if let Err(e) = scene.validate() {
        return names_its_key(case, &e.to_string()).map(|_| "refused by the validator");
    }
    if scene.particle_estimate() > STEP_PARTICLES {
        return Ok("accepted (not stepped: large)");
    }
    let step = |r: Result<(), isph::sim::SimError>| match r {
        Ok(()) => Ok("accepted and stepped"),
        Err(e) => {
            names_its_key(case, &e.to_string()).map(|_| "accepted, refused at set-up or stopped")
        }
    };
    match scene.dim {
        2 => step(Simulation::<2>::new(scene).and_then(|mut s| s.step_once().map(|_| ()))),
        _ => step(Simulation::<3>::new(scene).and_then(|mut s| s.step_once().map(|_| ()))),
    }
}

/// A refusal must say what it refuses: a scene key (`scene key`, `--set`, a `key`/`for key` of
/// the parser), a line of the text, a body, or the particle, time and cause of a stop.
fn names_its_key(case: &Case, message: &str) -> Result<(), String> {
    if std::env::var("FUZZ_SHOW").is_ok() {
        eprintln!(
            "REFUSAL {:?} {:?}\n    {message}",
            case.overrides, case.edit
        );
    }
    let named = [
        "scene key `",
        "--set ",
        "key `",
        "line ",
        "body `",
        "particle ",
        "at t = ",
    ]
    .iter()
    .any(|m| message.contains(m));
    if named {
        Ok(())
    } else {
        Err(format!("refusal names nothing: {message}"))
    }
}

/// Runs `case` on its own thread; a panic or a hang is a failure.
fn run_guarded(case: &Case) -> Result<&'static str, String> {
    let (tx, rx) = mpsc::channel();
    let c = case.clone();
    std::thread::spawn(move || {
        let r = catch_unwind(AssertUnwindSafe(|| check(&c)));
        let _ = tx.send(r.unwrap_or_else(|p| {
            let msg = p
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            Err(format!("panic: {msg}"))
        }));
    });
    match rx.recv_timeout(Duration::from_secs(HANG_S)) {
        Ok(r) => r,
        Err(_) => {
            eprintln!("HANG (> {HANG_S} s): {case:?}");
            std::process::exit(2);
        }
    }
}

fn batch(cases: usize, seed: u64) {
    // Panics are caught and reported per case; the default hook would print each one.
    std::panic::set_hook(Box::new(|_| {}));
    let corpus = corpus();
    let mut rng = Rng(seed);
    let mut failures = Vec::new();
    let mut outcomes = std::collections::BTreeMap::<&str, usize>::new();
    let start = Instant::now();
    let replay = REGRESSIONS.iter().map(|(scene, set, edit)| {
        let text = corpus
            .iter()
            .find(|c| c.0 == *scene)
            .map(|c| c.1.clone())
            .unwrap_or_default();
        let text = match edit {
            Some((from, to)) => text.replacen(from, to, 1),
            None => text,
        };
        Case {
            scene: scene.to_string(),
            text,
            overrides: set.iter().map(|s| s.to_string()).collect(),
            edit: edit.map(|(f, t)| format!("{f} → {t}")),
        }
    });
    let cases: Vec<Case> = replay
        .chain((0..cases).map(|_| mutate(&mut rng, &corpus)))
        .collect();
    for case in &cases {
        match run_guarded(case) {
            Ok(kind) => *outcomes.entry(kind).or_default() += 1,
            Err(e) => failures.push(format!(
                "{e}\n    {} {:?} {:?}",
                case.scene, case.overrides, case.edit
            )),
        }
    }
    let _ = std::panic::take_hook();
    println!(
        "{} cases (seed {seed}) in {:.1} s: {outcomes:?}, {} failures",
        cases.len(),
        start.elapsed().as_secs_f64(),
        failures.len()
    );
    for f in failures.iter().take(30) {
        println!("  {f}");
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases failed",
        failures.len(),
        cases.len()
    );
}

#[test]
fn a_fixed_seed_batch_of_mutated_scenes_neither_panics_nor_hangs_and_every_refusal_names_its_key() {
    batch(CI_CASES, 0x15F4);
}

#[test]
#[ignore = "long: FUZZ_CASES (default 100000) cases from FUZZ_SEED"]
fn a_long_batch_of_mutated_scenes() {
    let env = |k: &str, d: u64| {
        std::env::var(k)
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(d)
    };
    batch(env("FUZZ_CASES", 100_000) as usize, env("FUZZ_SEED", 1));
}
