//! Welding-scene geometry (issue 15, G1): cylinder and half-ellipsoid lattices against their
//! analytic volumes, `exclude` carving a wire out of powder, and a body read from a run file's
//! frame bit for bit.

use isph::geometry;
use isph::output::RunFile;
use isph::particles::{Kind, Vector};
use isph::scene::{Scene, Shape};
use isph::sim::Discard;
use std::f64::consts::PI;
use std::sync::atomic::AtomicBool;

fn cylinder(base: [f64; 3], axis: [f64; 3], radius: f64, length: f64) -> Shape {
    Shape::Cylinder {
        base: base.to_vec(),
        axis: axis.to_vec(),
        radius,
        length,
    }
}

/// Lattice counts against πr²L/Δx³ (axis along z and tilted) and (2/3)π l_x l_y l_z/Δx³: within
/// 3 % at radii of 5Δx and more (the issue's bound). For a cylinder that bound holds for the RMS
/// over radii, not at every radius: lattice sites sample a circle like the Gauss circle problem,
/// so the count jumps by a whole shell as r passes √(i² + j²) Δx (at r = 5Δx exactly 81 sites for
/// 78.5, +3.1 %; just below a shell up to −9 %). The sweep covers 5 … 12.5 Δx in steps of Δx/40.
#[test]
fn cylinder_and_half_ellipsoid_fill_their_volumes() {
    let dx = 1.0;
    for axis in [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.3, -0.4, 1.0]] {
        let (mut sq, mut worst, mut count) = (0.0f64, 0.0f64, 0);
        for k in 0..=300 {
            let r = 5.0 + k as f64 / 40.0;
            let n = geometry::lattice::<3>(&cylinder([0.2, -0.1, 0.3], axis, r, 20.0), dx).len();
            let err = n as f64 / (PI * r * r * 20.0) - 1.0;
            sq += err * err;
            worst = worst.max(err.abs());
            count += 1;
        }
        let rms = (sq / count as f64).sqrt();
        println!("cylinder axis {axis:?}, r 5..12.5 dx: RMS {rms:.4}, largest {worst:.4}");
        assert!(rms <= 0.03, "cylinder axis {axis:?}: RMS {rms:.4}");
    }
    // Komen et al. 2018, Eq. 7: the arc space (4.3, 4.5, 4.3 mm, up the vertical) at the paper's
    // Δx = 0.5 mm and at half of it; and 2-D half-ellipses.
    for dx in [0.5e-3, 0.25e-3] {
        let shape = Shape::HalfEllipsoid {
            centre: vec![0.02, 0.01, 0.005],
            semi_axes: vec![4.3e-3, 4.3e-3, 4.5e-3],
            up: "z+".into(),
        };
        let n = geometry::lattice::<3>(&shape, dx).len();
        let exact = 2.0 / 3.0 * PI * 4.3e-3 * 4.3e-3 * 4.5e-3 / dx.powi(3);
        let err = n as f64 / exact - 1.0;
        println!("arc space at dx {dx}: {n} sites, {err:+.4}");
        assert!(err.abs() <= 0.03, "arc space at dx {dx}: {err:+.4}");
    }
    // 2-D half-ellipses b = 1.3 a, a = 5 … 12.5 Δx: the same sampling as the cylinder's section.
    let (mut sq, mut count) = (0.0f64, 0);
    for k in 0..=300 {
        let a = 5.0 + k as f64 / 40.0;
        let shape = Shape::HalfEllipsoid {
            centre: vec![0.0, 0.0],
            semi_axes: vec![a, 1.3 * a],
            up: "y-".into(),
        };
        let x = geometry::lattice::<2>(&shape, 1.0);
        let err = x.len() as f64 / (0.5 * PI * 1.3 * a * a) - 1.0;
        sq += err * err;
        count += 1;
        assert!(x.iter().all(|p| p[1] < 0.0), "a site above the flat face");
    }
    let rms = (sq / count as f64).sqrt();
    println!("half ellipses a 5..12.5 dx: RMS {rms:.4}");
    assert!(rms <= 0.03, "half ellipses: RMS {rms:.4}");
}

/// The papers' wire, Ø 1.5 mm at Δx = 0.5 mm, is 3 × 3 sites per layer with one on the axis
/// (Komen et al. 2018, l.63: a droplet of three tip layers is 27 particles); 8 mm long is 16 layers.
#[test]
fn the_papers_wire_is_nine_sites_per_layer() {
    let dx = 0.5e-3;
    let x = geometry::lattice::<3>(
        &cylinder([0.01, 0.005, 0.0045], [0.0, 0.0, 1.0], 0.75e-3, 8e-3),
        dx,
    );
    assert_eq!(x.len(), 9 * 16);
    let on_axis = x
        .iter()
        .filter(|p| (p[0] - 0.01).abs() < 1e-12 && (p[1] - 0.005).abs() < 1e-12)
        .count();
    assert_eq!(on_axis, 16);
    let lowest = x.iter().map(|p| p[2]).fold(f64::INFINITY, f64::min);
    assert!(
        (lowest - (0.0045 + 0.5 * dx)).abs() < 1e-12,
        "first layer at {lowest}"
    );
}

const POWDER_WITH_WIRE: &str = r#"
dim = 3
dx = 0.0005
[domain]
min = [-0.002, -0.002, -0.002]
max = [0.012, 0.008, 0.012]
[time]
t_end = 0.001
dt = 1e-5
output_interval = 0.001
[[materials]]
name = "flux"
density = 3230.0
[[bodies]]
name = "powder"
kind = "grain"
material = "flux"
shape = { type = "box", min = [0.0, 0.0, 0.0], max = [0.01, 0.006, 0.006] }
exclude = [{ type = "cylinder", base = [0.005, 0.003, 0.002], axis = [0.0, 0.0, 1.0], radius = 0.001, length = 0.009 }]
[[bodies]]
name = "wire"
kind = "driven"
material = "flux"
motion = { velocity = [0.005, 0.0, 0.0] }
shape = { type = "cylinder", base = [0.005, 0.003, 0.0025], axis = [0.0, 0.0, 1.0], radius = 0.00075, length = 0.008 }
"#;

/// A wire carved out of a powder box: no powder site inside the excluded cylinder (distance to its
/// axis computed here, not by the library), every other site of the box kept, and the wire body
/// builds beside the powder without an overlap error.
#[test]
fn exclude_carves_a_wire_out_of_the_powder() {
    let scene = Scene::parse(POWDER_WITH_WIRE, "powder_with_wire", &[]).unwrap();
    scene.validate().unwrap();
    let parts = geometry::build::<3>(&scene).expect("powder and wire build without overlap");
    let inside = |x: &Vector<3>| {
        let r = ((x[0] - 0.005).powi(2) + (x[1] - 0.003).powi(2)).sqrt();
        r <= 0.001 && x[2] >= 0.002
    };
    let powder: Vec<usize> = (0..parts.len()).filter(|&i| parts.body[i] == 0).collect();
    assert!(powder.iter().all(|&i| !inside(&parts.x[i])));
    let full = geometry::lattice::<3>(&scene.bodies[0].shape, scene.dx);
    let carved = full.iter().filter(|x| inside(x)).count();
    assert!(carved > 0);
    assert_eq!(powder.len(), full.len() - carved);
    let wire = (0..parts.len()).filter(|&i| parts.body[i] == 1).count();
    assert_eq!(wire, 9 * 16);
    // An excluded container or frame is an error that names the key.
    let bad = POWDER_WITH_WIRE.replace(
        "exclude = [{ type = \"cylinder\"",
        "exclude = [{ type = \"ball\", centre = [0.0, 0.0], radius = 0.001 }, { type = \"cylinder\"",
    );
    let err = Scene::parse(&bad, "bad", &[])
        .unwrap()
        .validate()
        .unwrap_err();
    assert!(
        err.to_string().contains("bodies[0].exclude[0].centre"),
        "{err}"
    );
    let bad = POWDER_WITH_WIRE.replace(
        "exclude = [{ type = \"cylinder\"",
        "exclude = [{ type = \"container\", min = [0.0, 0.0, 0.0], max = [0.001, 0.001, 0.001] }, { type = \"cylinder\"",
    );
    let err = Scene::parse(&bad, "bad", &[])
        .unwrap()
        .validate()
        .unwrap_err();
    assert!(
        err.to_string().contains("bodies[0].exclude[0].type"),
        "{err}"
    );
    let bad = POWDER_WITH_WIRE.replace(
        "type = \"cylinder\", base = [0.005, 0.003, 0.0025], axis = [0.0, 0.0, 1.0], radius = 0.00075, length = 0.008",
        "type = \"half_ellipsoid\", centre = [0.005, 0.003, 0.0025], semi_axes = [0.001, 0.001, 0.001], up = \"w+\"",
    );
    let err = Scene::parse(&bad, "bad", &[])
        .unwrap()
        .validate()
        .unwrap_err();
    assert!(err.to_string().contains("bodies[1].shape.up"), "{err}");
}

/// A short settling run of the reduced box fill writes a run file; a scene whose powder is
/// `shape = { type = "frame", … }` then starts from that frame: positions and velocities equal to
/// the frame's bit for bit (the DEM's start jitter is not applied again), in the frame's order, and
/// `time` picks the last frame at or before it.
#[test]
fn a_body_read_from_a_frame_equals_the_frame_bit_for_bit() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let settle = Scene::load(
        &root.join("cases/dem_box_fill.toml"),
        &[
            "bodies.0.shape.max=[0.0042, 0.0042, 0.0042]".into(),
            "bodies.1.shape.max=[0.0042, 0.0042, 0.0063]".into(),
            "time.t_end=0.004".into(),
            "time.output_interval=0.002".into(),
        ],
    )
    .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("bed.mcap");
    isph::run::run_to_file(settle, &run, &mut Discard, &AtomicBool::new(false)).unwrap();
    let frames = RunFile::open(&run).unwrap().frames().unwrap();
    assert!(frames.len() >= 3);
    let base = std::fs::read_to_string(root.join("cases/dem_box_fill.toml")).unwrap();
    let from = base.replace(
        "shape = { type = \"box\", min = [0.0, 0.0, 0.0], max = [0.0105, 0.021, 0.0504] }",
        &format!(
            "shape = {{ type = \"frame\", file = \"{}\", body = \"powder\" }}",
            run.display()
        ),
    );
    for (time, frame) in [(None, frames.last().unwrap()), (Some(0.0025), &frames[1])] {
        let text = match time {
            Some(t) => from.replace(
                "body = \"powder\" }",
                &format!("body = \"powder\", time = {t} }}"),
            ),
            None => from.clone(),
        };
        let scene = Scene::parse(
            &text,
            "from_frame",
            &["bodies.1.shape.max=[0.0042, 0.0042, 0.0063]".into()],
        )
        .unwrap();
        scene.validate().unwrap();
        let sim = isph::sim::Simulation::<3>::new(scene).unwrap();
        let p = &sim.particles;
        let body = frame.field("body").unwrap();
        let grains: Vec<usize> = (0..frame.len()).filter(|&i| body.get(i) == 0.0).collect();
        let mine: Vec<usize> = (0..p.len()).filter(|&i| p.body[i] == 0).collect();
        assert_eq!(mine.len(), grains.len());
        for (&a, &i) in mine.iter().zip(&grains) {
            assert_eq!(p.kind[a], Kind::Grain);
            for (k, (f, v)) in [("x", "vx"), ("y", "vy"), ("z", "vz")].iter().enumerate() {
                assert_eq!(
                    p.x[a][k].to_bits(),
                    frame.field(f).unwrap().get(i).to_bits()
                );
                assert_eq!(
                    p.v[a][k].to_bits(),
                    frame.field(v).unwrap().get(i).to_bits()
                );
            }
        }
        // The bed moved in the settling run (the test would pass trivially on a start frame).
        let moved = grains
            .iter()
            .any(|&i| frame.field("vz").unwrap().get(i) != 0.0);
        assert!(moved, "frame at t = {} holds a bed at rest", frame.t);
    }
    // A run of another spacing is refused, naming the key.
    let other = from.replace("dx = 0.000525", "dx = 0.0006");
    let scene = Scene::parse(
        &other,
        "other dx",
        &["bodies.1.shape.max=[0.0042, 0.0042, 0.0063]".into()],
    )
    .unwrap();
    let err = isph::sim::Simulation::<3>::new(scene)
        .err()
        .expect("a dx mismatch is an error");
    assert!(err.to_string().contains("bodies[0].shape.file"), "{err}");
}
