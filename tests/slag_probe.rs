//! The flux-melting paper's probes (welding_scenes.md G13.1–3) on synthetic frames of known
//! answer: a 4.5 mm slab of slag reads 4.5 mm to round-off, a dome of slag its crest and edge
//! heights, a sloped bed its slope; the cross-section sorts each particle into its temperature
//! band and its body's state. The frames are built here, particle by particle, on a lattice of
//! spacing d, so every expected value is a count of layers times d.

use isph::output::{FieldData, Frame, McapWriter};
use isph::particles::Kind;
use isph::study::slag::{Bins, FluxParticles, parse_band, slag_along, thickness_profile};
use isph::thermal::PhaseState;
use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

const D: f64 = 0.0005;

/// One synthetic particle: position, kind, body, state and temperature.
#[derive(Clone, Copy)]
struct P {
    x: [f64; 3],
    kind: Kind,
    body: u16,
    state: Option<PhaseState>,
    t: f64,
}

fn frame(t: f64, parts: &[P]) -> Frame {
    let col = |f: &dyn Fn(&P) -> f64| FieldData::F64(parts.iter().map(f).collect());
    Frame {
        t,
        step: 0,
        fields: vec![
            ("x".into(), col(&|p| p.x[0])),
            ("y".into(), col(&|p| p.x[1])),
            ("z".into(), col(&|p| p.x[2])),
            ("temperature".into(), col(&|p| p.t)),
            (
                "state".into(),
                col(&|p| p.state.map_or(f64::NAN, |s| s as u8 as f64)),
            ),
            (
                "kind".into(),
                FieldData::U8(parts.iter().map(|p| p.kind as u8).collect()),
            ),
            (
                "body".into(),
                FieldData::U16(parts.iter().map(|p| p.body).collect()),
            ),
        ],
    }
}

/// A column of `n` particles of `body` at lattice site (i, j) from height `z0` up.
fn column(i: i64, j: i64, z0: f64, n: usize, body: u16, kind: Kind, state: PhaseState) -> Vec<P> {
    (0..n)
        .map(|k| P {
            x: [
                (i as f64 + 0.5) * D,
                (j as f64 + 0.5) * D,
                z0 + (k as f64 + 0.5) * D,
            ],
            kind,
            body,
            state: Some(state),
            t: 300.0,
        })
        .collect()
}

/// A bed of the flux body (0): on each site 6 layers of powder, then `slag(i, j)` layers of slag,
/// then `powder_top(i)` more layers of powder; and under it a plate (body 1) of 4 layers, molten
/// once and solid again (re-solidified base metal must not read as slag).
fn bed(slag: impl Fn(i64, i64) -> usize, powder_top: impl Fn(i64) -> usize) -> Vec<P> {
    let mut parts = Vec::new();
    for i in 0..40 {
        for j in 0..20 {
            parts.extend(column(
                i,
                j,
                0.0,
                4,
                1,
                Kind::Solid,
                PhaseState::Resolidified,
            ));
            let base = 4.0 * D;
            parts.extend(column(i, j, base, 6, 0, Kind::Grain, PhaseState::Solid));
            let s = slag(i, j);
            parts.extend(column(
                i,
                j,
                base + 6.0 * D,
                s,
                0,
                Kind::Solid,
                PhaseState::Resolidified,
            ));
            let top = base + (6 + s) as f64 * D;
            parts.extend(column(
                i,
                j,
                top,
                powder_top(i),
                0,
                Kind::Grain,
                PhaseState::Solid,
            ));
        }
    }
    parts
}

fn bins() -> Bins {
    Bins {
        origin: 0.5 * D,
        width: D,
    }
}

#[test]
fn a_slab_of_slag_reads_its_thickness() {
    // 4.5 mm = 9 layers on columns 10..30 along x, over the whole width.
    let parts = bed(|i, _| if (10..30).contains(&i) { 9 } else { 0 }, |_| 3);
    let f = frame(1.0, &parts);
    let flux = FluxParticles::of(&f, 0).unwrap();
    assert_eq!(
        flux.slag.iter().filter(|&&s| s).count(),
        20 * 20 * 9,
        "slag particles"
    );
    let centre = 10.5 * D;
    let profile = thickness_profile(
        &flux.x,
        |i| flux.slag[i] && (flux.x[i][1] - centre).abs() <= D / 2.0,
        0,
        bins(),
        D,
    );
    let slag = slag_along(&profile, bins());
    assert_eq!(slag.along.len(), 20);
    for (x, t) in &slag.along {
        assert!((t - 4.5e-3).abs() < 1e-12, "x = {x}: {t}");
    }
    assert!((slag.mean - 4.5e-3).abs() < 1e-12, "mean {}", slag.mean);
    assert!((slag.max - 4.5e-3).abs() < 1e-12);
    assert!((slag.length - 20.0 * D).abs() < 1e-12);
    // A run written before frames carried `state`: the same slag from kind, liquid fraction and
    // the molten-once flag.
    let mut old = f.clone();
    old.fields.retain(|(name, _)| name != "state");
    let col = |g: &dyn Fn(&P) -> f64| FieldData::F64(parts.iter().map(g).collect());
    old.fields.push(("liquid_fraction".into(), col(&|_| 0.0)));
    old.fields.push((
        "molten_once".into(),
        col(&|p| f64::from(u8::from(p.state == Some(PhaseState::Resolidified)))),
    ));
    assert_eq!(FluxParticles::of(&old, 0).unwrap().slag, flux.slag);
}

/// Slag layers n(i, j) = ⌊12 (1 − ((i − 20)/10)² − ((j − 10)/8)²)⌋ where positive: the crest at
/// (20, 10) holds 12 layers (6 mm); along the centre row the profile is n(i, 10), and the
/// transverse profile through the crest n(20, j), whose outermost non-empty rows are its edges.
/// A gap inside the length (column 20 emptied at the band) counts as 0 in the mean.
#[test]
fn a_dome_of_slag_reads_its_crest_and_edges() {
    let n = |i: i64, j: i64| -> usize {
        let (u, v) = ((i - 20) as f64 / 10.0, (j - 10) as f64 / 8.0);
        (12.0 * (1.0 - u * u - v * v)).floor().max(0.0) as usize
    };
    let parts = bed(n, |_| 2);
    let f = frame(1.0, &parts);
    let flux = FluxParticles::of(&f, 0).unwrap();
    let at = |c: f64, axis: usize, i: usize| (flux.x[i][axis] - c).abs() <= D / 2.0;
    let along = thickness_profile(
        &flux.x,
        |i| flux.slag[i] && at(10.5 * D, 1, i),
        0,
        bins(),
        D,
    );
    let slag = slag_along(&along, bins());
    let expected: Vec<usize> = (0..40).map(|i| n(i, 10)).filter(|&k| k > 0).collect();
    assert_eq!(slag.along.len(), expected.len());
    for ((x, t), k) in slag.along.iter().zip(&expected) {
        assert!(
            (t - *k as f64 * D).abs() < 1e-12,
            "x = {x}: {t} vs {k} layers"
        );
    }
    assert!((slag.max - 12.0 * D).abs() < 1e-12, "crest {}", slag.max);
    let mean = expected.iter().sum::<usize>() as f64 * D / expected.len() as f64;
    assert!((slag.mean - mean).abs() < 1e-12);
    let across = thickness_profile(
        &flux.x,
        |i| flux.slag[i] && at(20.5 * D, 0, i),
        1,
        bins(),
        D,
    );
    let rows: Vec<usize> = (0..20).map(|j| n(20, j)).filter(|&k| k > 0).collect();
    assert_eq!(across.len(), rows.len());
    let (first, last) = (across[0].1, across[across.len() - 1].1);
    assert!((first - rows[0] as f64 * D).abs() < 1e-12, "edge {first}");
    assert!(
        (last - rows[rows.len() - 1] as f64 * D).abs() < 1e-12,
        "edge {last}"
    );
    // Column 20 emptied at the band: the mean takes it as 0 over the same length.
    let holed: Vec<(f64, f64)> = along
        .iter()
        .copied()
        .filter(|p| bins().index(p.0) != 20)
        .collect();
    let with_gap = slag_along(&holed, bins());
    assert_eq!(with_gap.along.len(), expected.len());
    let gap_mean = (expected.iter().sum::<usize>() - 12) as f64 * D / expected.len() as f64;
    assert!((with_gap.mean - gap_mean).abs() < 1e-12);
}

#[test]
fn bands_parse_and_bad_ones_say_why() {
    assert_eq!(parse_band("y=0.005±0.00025"), Ok((0.005, 0.00025)));
    assert_eq!(parse_band("0.005+-0.00025"), Ok((0.005, 0.00025)));
    assert!(
        parse_band("z=0.005±0.001")
            .unwrap_err()
            .contains("band of y")
    );
    assert!(parse_band("y=0.005").unwrap_err().contains("CENTRE±HALF"));
    assert!(parse_band("y=0.005±-1").unwrap_err().contains("positive"));
    assert!(parse_band("y=a±1").unwrap_err().contains("not a number"));
}

const SCENE: &str = r#"
dim = 3
dx = 0.0005
[domain]
min = [-0.001, -0.001, -0.001]
max = [0.021, 0.011, 0.02]
[time]
t_end = 1.0
output_interval = 0.5
[[materials]]
name = "flux"
density = 3230.0
[[materials]]
name = "steel"
density = 7800.0
[[bodies]]
name = "powder"
kind = "grain"
material = "flux"
shape = { type = "box", min = [0.0, 0.0, 0.002], max = [0.02, 0.01, 0.0065] }
[[bodies]]
name = "plate"
kind = "solid"
material = "steel"
shape = { type = "box", min = [0.0, 0.0, 0.0], max = [0.02, 0.01, 0.002] }
[[bodies]]
name = "wire"
kind = "driven"
material = "steel"
motion = { velocity = [0.005, 0.0, 0.0] }
shape = { type = "box", min = [0.0, 0.0, 0.01], max = [0.001, 0.001, 0.011] }
[dem]
[[dem.materials]]
material = "flux"
diameter = 0.0005
stiffness = 100.0
[thermal]
[[thermal.materials]]
material = "flux"
conductivity = 4.0
specific_heat = 1000.0
melting_point = 1486.0
[[thermal.materials]]
material = "steel"
conductivity = 30.0
specific_heat = 700.0
melting_point = 1750.0
"#;

fn wire_at(x: f64) -> Vec<P> {
    (0..4)
        .map(|k| P {
            x: [x, 5.25e-3, 0.012 + k as f64 * D],
            kind: Kind::Driven,
            body: 2,
            state: None,
            t: f64::NAN,
        })
        .collect()
}

fn isph(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_isph"))
        .args(args)
        .output()
        .expect("running isph");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn csv(path: &Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect()
}

/// `isph slag` on a run file of two frames: a flat bed of 3 powder layers over 6 at t = 0, and at
/// t = 1 s a 4.5 mm slab of slag on columns 5..15 behind the wire (at x = 16.25 mm; the columns
/// 35..40 ahead of it also hold slag, which is not behind the arc and must not count), the powder
/// on top rising by 1 layer per 4 columns ahead of the wire and sunk to none behind it. Then
/// `isph section` through the band: each particle in its temperature band and body state.
#[test]
fn the_slag_command_reads_a_run_file() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run.mcap");
    let mut start = BTreeMap::new();
    start.insert("scene".to_string(), SCENE.to_string());
    let mut w = McapWriter::create(&run, start).unwrap();
    let mut first = bed(|_, _| 0, |_| 3);
    first.extend(wire_at(2.0e-3));
    w.write_frame(&frame(0.0, &first)).unwrap();
    let slab = |i: i64, _| {
        if (5..15).contains(&i) || (35..40).contains(&i) {
            9
        } else {
            0
        }
    };
    let rise = |i: i64| {
        if i >= 33 {
            3 + ((i - 33) / 4) as usize
        } else if i < 32 {
            0
        } else {
            3
        }
    };
    let mut later = bed(slab, rise);
    for p in later
        .iter_mut()
        .filter(|p| p.state == Some(PhaseState::Resolidified) && p.body == 0)
    {
        p.t = 1600.0;
    }
    later.extend(wire_at(16.25e-3));
    w.write_frame(&frame(1.0, &later)).unwrap();
    w.finish(BTreeMap::new()).unwrap();

    let out = dir.path().join("slag");
    let (ok, table, err) = isph(&[
        "slag",
        run.to_str().unwrap(),
        "--carrier",
        "wire",
        "--band",
        "y=0.00525±0.00025",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    println!("{table}");
    let slag = csv(&out.join("slag.csv"));
    assert_eq!(slag.len(), 10, "bins behind the wire: {slag:?}");
    for row in &slag {
        assert!((row[1] - 4.5e-3).abs() < 1e-12, "{row:?}");
    }
    assert!(table.contains("| mean thickness | 4.500 mm |"), "{table}");
    assert!(
        table.contains("| re-solidified length | 5.000 mm |"),
        "{table}"
    );
    // The bed's mean change: ahead of the wire (columns 33..40; slag 9 on 35..40, powder 3, 3,
    // 3, 3, 4, 4, 4 for 3 before) 48 layers over 7 columns; behind it (columns 0..=32: slag 9 on
    // 5..15, no powder but on column 32) −6 layers over 33.
    let ahead = format!(
        "| mean bed height change ahead of the arc | +{:.3} mm |",
        48.0 / 7.0 * D * 1e3
    );
    let behind = format!(
        "| mean bed height change behind the arc | {:.3} mm |",
        -6.0 / 33.0 * D * 1e3
    );
    for row in [ahead, behind] {
        assert!(table.contains(&row), "missing {row:?} in\n{table}");
    }
    let across = csv(&out.join("slag_transverse.csv"));
    assert_eq!(across.len(), 20, "the slab spans the width");
    let bed_rows = csv(&out.join("bed.csv"));
    assert_eq!(bed_rows.len(), 40);
    for row in &bed_rows {
        let i = ((row[0] / D) - 0.5).round() as i64;
        let layers = 6 + slab(i, 10) + rise(i);
        let top = 4.0 * D + layers as f64 * D;
        assert!((row[2] - top).abs() < 1e-12, "column {i}: {row:?}");
        assert!((row[1] - 13.0 * D).abs() < 1e-12, "first frame, column {i}");
    }
    for f in ["slag.png", "slag_transverse.png", "bed.png"] {
        assert!(out.join(f).exists(), "{f}");
    }

    let out = dir.path().join("section");
    let (ok, table, err) = isph(&[
        "section",
        run.to_str().unwrap(),
        "--plane",
        "y=0.00525",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    println!("{table}");
    // One row of sites: 40 columns of plate (4), powder and slag; the slag at 1600 K.
    let slag_count: usize = (0..40).map(|i| slab(i, 10)).sum();
    let powder: usize = (0..40).map(|i| 6 + rise(i)).sum();
    for line in [
        format!("| powder: re-solidified | {slag_count} |"),
        format!("| powder: solid | {powder} |"),
        "| plate: re-solidified | 160 |".to_string(),
        format!("| 1486 K <= T < 1750 K | {slag_count} |"),
        format!("| T < 1486 K | {} |", powder + 160),
    ] {
        assert!(table.contains(&line), "missing {line:?} in\n{table}");
    }
    for f in [
        "section_temperature.png",
        "section_state.png",
        "section.csv",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
}
