//! Particle lattices from scene shapes, and the geometric checks that need particles: bodies
//! outside the domain and bodies that overlap (or particles on top of each other).

use crate::neighbours::{Domain, NeighbourList};
use crate::output::mcap::RunFile;
use crate::particles::{Kind, Particles, Vector};
use crate::scene::{Face, Flow, Scene, SceneError, Shape};
use std::path::Path;

/// Particles closer than this fraction of dx count as overlapping.
const OVERLAP_FRACTION: f64 = 0.5;

/// The scene's domain as a [`Domain`].
pub fn domain<const D: usize>(scene: &Scene) -> Domain<D> {
    let periodic = scene.periodic();
    Domain {
        min: Vector::<D>::from_fn(|k, _| scene.domain.min[k]),
        max: Vector::<D>::from_fn(|k, _| scene.domain.max[k]),
        periodic: std::array::from_fn(|k| periodic[k]),
    }
}

/// Builds all particles of a validated scene, body by body, and checks them against the domain and
/// against each other.
pub fn build<const D: usize>(scene: &Scene) -> Result<Particles<D>, SceneError> {
    assert_eq!(scene.dim, D, "scene dimension and instantiation differ");
    let dom = domain::<D>(scene);
    let mut parts = Particles::<D>::default();
    for (bi, body) in scene.bodies.iter().enumerate() {
        let mi = scene.material_index(&body.material).unwrap_or(0);
        let rho0 = scene.materials[mi].density;
        let mass = rho0 * scene.dx.powi(D as i32);
        // A driven body starts at its prescribed velocity, unless a start trigger holds it.
        let held = scene.time.start_after_melted.is_some();
        let v0 = match (&body.velocity, &body.motion) {
            (Some(v), _) => Vector::<D>::from_fn(|k, _| v[k]),
            (None, Some(m)) if !held => m.velocity_vector::<D>(),
            _ => Vector::<D>::zeros(),
        };
        let before = parts.len();
        let sites: Vec<(Vector<D>, Option<Vector<D>>)> = match &body.shape {
            Shape::Frame {
                file,
                body: name,
                time,
            } => frame_body::<D>(bi, file, name, *time, scene.dx)?
                .into_iter()
                .map(|(x, v)| (x, Some(v)))
                .collect(),
            shape => lattice::<D>(shape, scene.dx)
                .into_iter()
                .map(|x| (x, None))
                .collect(),
        };
        for (x, v_frame) in sites {
            let outside_within =
                !body.within.is_empty() && !body.within.iter().any(|w| w.contains(&x, scene.dx));
            if outside_within || body.exclude.iter().any(|e| e.contains(&x, scene.dx)) {
                continue;
            }
            if !dom.contains(&x) {
                return Err(SceneError::invalid(
                    format!("bodies[{bi}].shape"),
                    &body.name,
                    format!(
                        "body `{}` has a particle at {:?}, outside the domain {:?}..{:?}",
                        body.name,
                        x.as_slice(),
                        scene.domain.min,
                        scene.domain.max
                    ),
                ));
            }
            parts.push(
                x,
                // A driven body moves by its motion whatever velocity a frame recorded.
                match v_frame {
                    Some(v) if body.kind != Kind::Driven => v,
                    _ => v0,
                },
                mass,
                rho0,
                body.kind,
                mi as u16,
                bi as u16,
            );
            if let (Some(flow), Shape::Box { min, max }) = (&body.flow, &body.shape) {
                let i = parts.len() - 1;
                let (v, p) = flow_at::<D>(flow, min, max[0] - min[0], &x, rho0);
                parts.v[i] = v;
                parts.p[i] = p;
            }
        }
        if parts.len() == before && !matches!(body.shape, Shape::Empty {}) {
            return Err(SceneError::invalid(
                format!("bodies[{bi}].shape"),
                &body.name,
                format!(
                    "body `{}` creates no particle at dx = {}",
                    body.name, scene.dx
                ),
            ));
        }
    }
    check_overlaps(scene, &parts, &dom)?;
    Ok(parts)
}

/// Positions and velocities of the particles of body `name` in a frame of the run file `file`: the
/// last frame at or before `time` (the last frame if `None`), leaving out particles taken out of
/// that run. Values are copied bit for bit. The run must have this scene's dimension and spacing
/// `dx` (masses and contact radii follow from it).
fn frame_body<const D: usize>(
    bi: usize,
    file: &str,
    name: &str,
    time: Option<f64>,
    dx: f64,
) -> Result<Vec<(Vector<D>, Vector<D>)>, SceneError> {
    let key = format!("bodies[{bi}].shape");
    let bad = |what: String| SceneError::invalid(format!("{key}.file"), file, what);
    let run = RunFile::open(Path::new(file)).map_err(|e| bad(e.to_string()))?;
    let text = run.scene_text().map_err(|e| bad(e.to_string()))?;
    let earlier = Scene::parse(&text, file, &[]).map_err(|e| bad(e.to_string()))?;
    if earlier.dim != D {
        return Err(bad(format!(
            "the run is {}-D, this scene {D}-D",
            earlier.dim
        )));
    }
    if earlier.dx != dx {
        return Err(bad(format!(
            "the run has dx = {}, this scene dx = {dx}: a body keeps its spacing",
            earlier.dx
        )));
    }
    let Some(index) = earlier.bodies.iter().position(|b| b.name == name) else {
        let names: Vec<&str> = earlier.bodies.iter().map(|b| b.name.as_str()).collect();
        return Err(SceneError::invalid(
            format!("{key}.body"),
            name,
            format!("must name a body of the run's scene, one of {names:?}"),
        ));
    };
    let chosen = run.frame_at(time).map_err(|e| bad(e.to_string()))?;
    let frame = chosen.ok_or_else(|| {
        bad(match time {
            Some(t) => format!("the run has no frame at or before t = {t} s"),
            None => "the run has no frame".into(),
        })
    })?;
    let field = |f: &str| {
        frame
            .field(f)
            .ok_or_else(|| bad(format!("the frame has no field `{f}`")))
    };
    let pos = [field("x")?, field("y")?, field("z")?];
    let vel = [field("vx")?, field("vy")?, field("vz")?];
    let body = field("body")?;
    let kind = field("kind")?;
    Ok((0..frame.len())
        .filter(|&i| body.get(i) as usize == index && kind.get(i) as u8 != Kind::Removed as u8)
        .map(|i| {
            (
                Vector::<D>::from_fn(|k, _| pos[k].get(i)),
                Vector::<D>::from_fn(|k, _| vel[k].get(i)),
            )
        })
        .collect())
}

/// Velocity and pressure of `flow` at `x` over a box starting at `min` with period `length`.
fn flow_at<const D: usize>(
    flow: &Flow,
    min: &[f64],
    length: f64,
    x: &Vector<D>,
    rho: f64,
) -> (Vector<D>, f64) {
    match *flow {
        Flow::TaylorGreen { speed } => {
            let (u, v, p) = taylor_green(speed, length, 0.0, x[0] - min[0], x[1] - min[1], rho);
            (Vector::<D>::from_fn(|k, _| [u, v][k.min(1)]), p)
        }
    }
}

/// The Taylor–Green vortex (Taylor & Green 1937): (u, v, p) at (x, y) for amplitude `u0`, period
/// `length` and density `rho`, at the time t where `decay_bt` = b t, b = 8π²ν/L² (the velocity decays
/// as e^{−bt}, the pressure as e^{−2bt}).
pub fn taylor_green(
    u0: f64,
    length: f64,
    decay_bt: f64,
    x: f64,
    y: f64,
    rho: f64,
) -> (f64, f64, f64) {
    let k = 2.0 * std::f64::consts::PI / length;
    let e = (-decay_bt).exp();
    let u = -u0 * e * (k * x).cos() * (k * y).sin();
    let v = u0 * e * (k * x).sin() * (k * y).cos();
    let p = -0.25 * rho * u0 * u0 * e * e * ((2.0 * k * x).cos() + (2.0 * k * y).cos());
    (u, v, p)
}

/// Refuses particle pairs closer than half a spacing: overlapping bodies, or a body on top of
/// another one.
fn check_overlaps<const D: usize>(
    scene: &Scene,
    parts: &Particles<D>,
    dom: &Domain<D>,
) -> Result<(), SceneError> {
    let r = OVERLAP_FRACTION * scene.dx;
    let nl = NeighbourList::build(&parts.x, r, dom);
    for a in 0..parts.len() {
        if let Some(&b) = nl.of(a).first() {
            let (ba, bb) = (parts.body[a] as usize, parts.body[b as usize] as usize);
            let (na, nb) = (&scene.bodies[ba].name, &scene.bodies[bb].name);
            let what = if ba == bb {
                format!("body `{na}` has two particles closer than {OVERLAP_FRACTION} dx")
            } else {
                format!("bodies `{na}` and `{nb}` overlap")
            };
            return Err(SceneError::invalid(
                format!("bodies[{}].shape", ba.max(bb)),
                &scene.bodies[ba.max(bb)].name,
                format!(
                    "{what}: particles {a} at {:?} and {b} at {:?} are {:.3e} m apart (less than {OVERLAP_FRACTION}·dx = {r:.3e} m)",
                    parts.x[a].as_slice(),
                    parts.x[b as usize].as_slice(),
                    dom.displacement(&parts.x[a], &parts.x[b as usize]).norm(),
                ),
            ));
        }
    }
    Ok(())
}

/// Number of lattice sites along an extent `len` with spacing `dx` (at least one site once the
/// extent reaches half a spacing).
fn sites(len: f64, dx: f64) -> usize {
    (len / dx + 1e-9).round().max(0.0) as usize
}

/// Lattice points of one shape.
pub fn lattice<const D: usize>(shape: &Shape, dx: f64) -> Vec<Vector<D>> {
    let mut out = Vec::new();
    match shape {
        Shape::Box { min, max } => {
            let n: [usize; D] = std::array::from_fn(|k| sites(max[k] - min[k], dx));
            for_each_index(&n.map(|c| c as isize), &[0; D], |idx| {
                out.push(site(min, idx, dx));
            });
        }
        Shape::Container {
            min,
            max,
            layers,
            open_top,
        } => {
            let n: [isize; D] = std::array::from_fn(|k| sites(max[k] - min[k], dx) as isize);
            let l = *layers as isize;
            let lo = [-l; D];
            let mut hi: [isize; D] = std::array::from_fn(|k| n[k] + l);
            if *open_top {
                hi[D - 1] = n[D - 1];
            }
            let span: [isize; D] = std::array::from_fn(|k| hi[k] - lo[k]);
            for_each_index(&span, &lo, |idx| {
                // Every site of the padded box that lies outside the inner box.
                if (0..D).any(|k| idx[k] < 0 || idx[k] >= n[k]) {
                    out.push(site(min, idx, dx));
                }
            });
        }
        Shape::Cylinder { base, axis, .. } => {
            let a = crate::setup::unit::<D>(axis);
            // Half a spacing along a coordinate axis, so that n Δx of length hold n layers.
            let shift: [f64; D] =
                std::array::from_fn(|k| if a[k].abs() > 1.0 - 1e-12 { 0.5 } else { 0.0 });
            let (bmin, bmax) = shape.cylinder_bounds(D).unwrap_or_default();
            let lo: [isize; D] =
                std::array::from_fn(|k| ((bmin[k] - base[k]) / dx).floor() as isize - 1);
            let span: [isize; D] =
                std::array::from_fn(|k| ((bmax[k] - base[k]) / dx).ceil() as isize + 2 - lo[k]);
            for_each_index(&span, &lo, |idx| {
                let x = shifted_site(base, idx, &shift, dx);
                if shape.contains(&x, dx) {
                    out.push(x);
                }
            });
        }
        Shape::HalfEllipsoid {
            centre,
            semi_axes,
            up,
            ..
        } => {
            let Some(face) = Face::parse(up, D) else {
                return out;
            };
            let shift: [f64; D] = std::array::from_fn(|k| if k == face.axis { 0.5 } else { 0.0 });
            let lo: [isize; D] =
                std::array::from_fn(|k| -((semi_axes[k] / dx).ceil() as isize) - 1);
            let span: [isize; D] = std::array::from_fn(|k| 2 * (-lo[k]) + 1);
            for_each_index(&span, &lo, |idx| {
                let x = shifted_site(centre, idx, &shift, dx);
                if shape.contains(&x, dx) {
                    out.push(x);
                }
            });
        }
        // Not a lattice: `build` reads the frame's particles; an empty body has none.
        Shape::Frame { .. } | Shape::Empty {} => {}
        Shape::Ball { centre, radius } => {
            let nr = (radius / dx).ceil() as isize + 1;
            let span = [2 * nr; D];
            let lo = [-nr; D];
            // Lattice aligned so that sites sit at centre + (i + ½) dx.
            for_each_index(&span, &lo, |idx| {
                let x = site(centre, idx, dx);
                let c = Vector::<D>::from_fn(|k, _| centre[k]);
                if (x - c).norm() <= *radius {
                    out.push(x);
                }
            });
        }
    }
    out
}

/// Lattice site `origin + (idx + ½) dx`.
fn site<const D: usize>(origin: &[f64], idx: &[isize; D], dx: f64) -> Vector<D> {
    shifted_site(origin, idx, &[0.5; D], dx)
}

/// Lattice site `origin + (idx + shift) dx`.
fn shifted_site<const D: usize>(
    origin: &[f64],
    idx: &[isize; D],
    shift: &[f64; D],
    dx: f64,
) -> Vector<D> {
    Vector::<D>::from_fn(|k, _| origin[k] + (idx[k] as f64 + shift[k]) * dx)
}

/// Calls `f` for every index `lo + i` with `0 ≤ i < span`, last axis slowest (rows of x first).
fn for_each_index<const D: usize>(
    span: &[isize; D],
    lo: &[isize; D],
    mut f: impl FnMut(&[isize; D]),
) {
    if span.iter().any(|&s| s <= 0) {
        return;
    }
    let total: isize = span.iter().product();
    let mut idx = [0isize; D];
    for m in 0..total {
        let mut r = m;
        for k in 0..D {
            idx[k] = lo[k] + r % span[k];
            r /= span[k];
        }
        f(&idx);
    }
}

/// Fluid column height along the last axis (used for velocity scales √(2gH) in time-step limits).
pub fn fluid_height<const D: usize>(parts: &Particles<D>) -> f64 {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for i in 0..parts.len() {
        if parts.kind[i] == Kind::Fluid {
            lo = lo.min(parts.x[i][D - 1]);
            hi = hi.max(parts.x[i][D - 1]);
        }
    }
    if hi >= lo { hi - lo } else { 0.0 }
}
