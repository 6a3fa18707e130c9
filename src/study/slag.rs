//! The flux-melting paper's probes on one frame of a run (welding_scenes.md G13.1–2): the slag
//! thickness along the travel direction, a transverse profile of it, and the flux bed's height
//! profile against the run's first frame. The welding scenes travel along x with z up, so the
//! band that the profiles along x are taken in is a band of y.
//!
//! - **Slag**: particles of the flux body that have been fully molten and are solid again
//!   ([`PhaseState::Resolidified`]; not fluid, f_l = 0). In each bin of width w (default the
//!   grain diameter d) along x inside the band, and behind the carrier (the wire, travelling
//!   along +x or −x) when there is one, the thickness is z_top − z_bottom + d of the slag there: the extent of the centres plus a
//!   particle's own height. The re-solidified length runs from the first to the last bin with
//!   slag; the mean is over all its bins, a bin without slag inside it counting as 0. The
//!   transverse profile is the same thickness in bins along y over |x − x_s| ≤ w/2.
//! - **Bed height**: per bin along x inside the band, z_top + d/2 of the flux body's particles
//!   (powder, melt and slag), in the first frame and at the probed time.

use super::{StudyError, create_dir, write};
use crate::output::Frame;
use crate::output::plot::{Scale, Series, Style, line_plot};
use crate::particles::Kind;
use crate::thermal::PhaseState;
use std::fmt::Write as _;
use std::path::Path;

/// What the probes are asked.
#[derive(Debug, Clone, Default)]
pub struct SlagOptions {
    /// The frame at or before this time [s] (default: the last frame).
    pub time: Option<f64>,
    /// The flux body (default: the scene's only grain body).
    pub body: Option<String>,
    /// The band along y: centre and half width [m] (default: the flux body's middle ± d/2).
    pub band: Option<(f64, f64)>,
    /// Bin width along x and y [m] (default: the flux body's grain diameter, else dx).
    pub bin: Option<f64>,
    /// x of the transverse profile [m] (default: the middle of the re-solidified length).
    pub section_x: Option<f64>,
    /// The body whose mean x is the arc's position; slag is taken behind it (default: the
    /// `[bead]` carrier, if the scene has one).
    pub carrier: Option<String>,
}

/// The particles the probes read from a frame, in the run's own numbering.
pub struct FluxParticles {
    /// Positions [m].
    pub x: Vec<[f64; 3]>,
    /// The flux body's particles that are still in the run.
    pub flux: Vec<bool>,
    /// Of those, the re-solidified ones (slag).
    pub slag: Vec<bool>,
}

impl FluxParticles {
    /// The flux body `body`'s particles of `frame`, and which of them are slag: the frame's
    /// `state` field, or for runs written before it the state that kind, liquid fraction and
    /// `molten_once` give.
    pub fn of(frame: &Frame, body: usize) -> Result<Self, StudyError> {
        let field = |name: &str| {
            frame
                .field(name)
                .ok_or_else(|| StudyError::Study(format!("the frame has no field `{name}`")))
        };
        let (px, py, pz) = (field("x")?, field("y")?, field("z")?);
        let (kind, bodies) = (field("kind")?, field("body")?);
        let state = frame.field("state");
        let fl = frame.field("liquid_fraction");
        let molten = frame.field("molten_once");
        let n = frame.len();
        let mut out = FluxParticles {
            x: (0..n).map(|i| [px.get(i), py.get(i), pz.get(i)]).collect(),
            flux: vec![false; n],
            slag: vec![false; n],
        };
        for i in 0..n {
            let k = kind.get(i) as u8;
            if bodies.get(i) as usize != body || k == Kind::Removed as u8 {
                continue;
            }
            out.flux[i] = true;
            let s = match state {
                Some(s) => PhaseState::from_code(s.get(i)),
                None => fl.map(|fl| {
                    let kind = Kind::ALL.get(k as usize).copied().unwrap_or(Kind::Solid);
                    PhaseState::of(kind, fl.get(i), molten.is_some_and(|m| m.get(i) > 0.5))
                }),
            };
            out.slag[i] = s == Some(PhaseState::Resolidified);
        }
        Ok(out)
    }
}

/// Bins of width `width` along one axis, the first centred on `origin`.
#[derive(Debug, Clone, Copy)]
pub struct Bins {
    pub origin: f64,
    pub width: f64,
}

impl Bins {
    /// The bin holding coordinate `c`.
    pub fn index(&self, c: f64) -> i64 {
        ((c - self.origin) / self.width + 0.5).floor() as i64
    }

    /// The centre of bin `i`.
    pub fn centre(&self, i: i64) -> f64 {
        self.origin + i as f64 * self.width
    }
}

/// Thickness z_top − z_bottom + d of the particles `take` in each bin of `bins` along `axis`
/// (0: x, 1: y), as (bin centre, thickness), bins in order, only bins that hold one.
pub fn thickness_profile(
    x: &[[f64; 3]],
    take: impl Fn(usize) -> bool,
    axis: usize,
    bins: Bins,
    d: f64,
) -> Vec<(f64, f64)> {
    let mut extent: std::collections::BTreeMap<i64, (f64, f64)> = Default::default();
    for (i, p) in x.iter().enumerate() {
        if take(i) {
            let e = extent
                .entry(bins.index(p[axis]))
                .or_insert((f64::INFINITY, f64::NEG_INFINITY));
            e.0 = e.0.min(p[2]);
            e.1 = e.1.max(p[2]);
        }
    }
    extent
        .into_iter()
        .map(|(b, (lo, hi))| (bins.centre(b), hi - lo + d))
        .collect()
}

/// Top z_max + d/2 of the particles `take` in each bin of `bins` along x, as (bin centre, top).
pub fn top_profile(
    x: &[[f64; 3]],
    take: impl Fn(usize) -> bool,
    bins: Bins,
    d: f64,
) -> Vec<(f64, f64)> {
    let mut top: std::collections::BTreeMap<i64, f64> = Default::default();
    for (i, p) in x.iter().enumerate() {
        if take(i) {
            let t = top.entry(bins.index(p[0])).or_insert(f64::NEG_INFINITY);
            *t = t.max(p[2]);
        }
    }
    top.into_iter()
        .map(|(b, z)| (bins.centre(b), z + d / 2.0))
        .collect()
}

/// The slag along the travel: per-bin thickness, the re-solidified length and the mean and
/// largest thickness over it.
#[derive(Debug, Clone)]
pub struct SlagProfile {
    /// (bin centre x, thickness) over the re-solidified length, 0 where a bin inside holds none.
    pub along: Vec<(f64, f64)>,
    /// From the first bin's lower edge to the last bin's upper edge [m] (0 without slag).
    pub length: f64,
    /// Mean thickness over the length [m].
    pub mean: f64,
    /// Largest thickness [m].
    pub max: f64,
}

/// The slag profile of `thickness` (bins of `bins` along x in order, as [`thickness_profile`]
/// gives them), gaps inside the re-solidified length filled with 0.
pub fn slag_along(thickness: &[(f64, f64)], bins: Bins) -> SlagProfile {
    let (Some(first), Some(last)) = (thickness.first(), thickness.last()) else {
        return SlagProfile {
            along: Vec::new(),
            length: 0.0,
            mean: 0.0,
            max: 0.0,
        };
    };
    let (i0, i1) = (bins.index(first.0), bins.index(last.0));
    let along: Vec<(f64, f64)> = (i0..=i1)
        .map(|i| {
            let c = bins.centre(i);
            let t = thickness
                .iter()
                .find(|p| bins.index(p.0) == i)
                .map_or(0.0, |p| p.1);
            (c, t)
        })
        .collect();
    let mean = along.iter().map(|p| p.1).sum::<f64>() / along.len() as f64;
    let max = along.iter().map(|p| p.1).fold(0.0, f64::max);
    SlagProfile {
        length: along.len() as f64 * bins.width,
        along,
        mean,
        max,
    }
}

/// Runs the probes on `run` and writes `slag.csv`, `slag_transverse.csv`, `bed.csv` and their
/// PNGs into `out`; returns the summary as markdown.
pub fn study(run: &Path, opts: &SlagOptions, out: &Path) -> Result<String, StudyError> {
    let (file, scene) = super::open_run(run)?;
    if scene.dim != 3 {
        return Err(StudyError::Study(format!(
            "the slag probes read 3-D runs (travel along x, z up); this run is {}-D",
            scene.dim
        )));
    }
    let body_index = |name: &str| {
        scene
            .bodies
            .iter()
            .position(|b| b.name == name)
            .ok_or_else(|| {
                let names: Vec<&str> = scene.bodies.iter().map(|b| b.name.as_str()).collect();
                StudyError::Study(format!("no body `{name}` in the run's scene: {names:?}"))
            })
    };
    let body = match &opts.body {
        Some(name) => body_index(name)?,
        None => {
            let grains: Vec<usize> = (0..scene.bodies.len())
                .filter(|&b| scene.bodies[b].kind == Kind::Grain)
                .collect();
            match grains[..] {
                [b] => b,
                _ => {
                    return Err(StudyError::Study(format!(
                        "the scene has {} grain bodies: name the flux body with --body",
                        grains.len()
                    )));
                }
            }
        }
    };
    let material = &scene.bodies[body].material;
    let d = scene
        .dem
        .as_ref()
        .and_then(|dem| dem.materials.iter().find(|m| &m.material == material))
        .map_or(scene.dx, |m| m.diameter);
    let w = opts.bin.unwrap_or(d);
    if !(w > 0.0) {
        return Err(StudyError::Study(format!("bin width {w} must be positive")));
    }
    let first_frame = file
        .first_frame()
        .map_err(|e| StudyError::Study(e.to_string()))?
        .ok_or_else(|| StudyError::Study(format!("{} has no frame", run.display())))?;
    let first = FluxParticles::of(&first_frame, body)?;
    let frame = super::frame_of(&file, run, opts.time)?;
    let now = FluxParticles::of(&frame, body)?;
    // Bins start at the flux body's first particle along x (and y) in the first frame.
    let low = |k: usize| {
        (0..first.x.len())
            .filter(|&i| first.flux[i])
            .map(|i| first.x[i][k])
            .fold(f64::INFINITY, f64::min)
    };
    let high = |k: usize| {
        (0..first.x.len())
            .filter(|&i| first.flux[i])
            .map(|i| first.x[i][k])
            .fold(f64::NEG_INFINITY, f64::max)
    };
    if !low(0).is_finite() {
        return Err(StudyError::Study(format!(
            "body `{}` has no particle in the first frame",
            scene.bodies[body].name
        )));
    }
    let (x_bins, y_bins) = (
        Bins {
            origin: low(0),
            width: w,
        },
        Bins {
            origin: low(1),
            width: w,
        },
    );
    let (yc, half) = opts.band.unwrap_or(((low(1) + high(1)) / 2.0, d / 2.0));
    let carrier = match (&opts.carrier, &scene.bead) {
        (Some(name), _) => Some(body_index(name)?),
        (None, Some(bead)) => Some(body_index(&bead.carrier)?),
        (None, None) => None,
    };
    // The travel's sign along x: the carrier's velocity (the profiles run along x, so a carrier
    // that travels along y is refused).
    let travel = match carrier {
        Some(c) => {
            let v = scene.bodies[c]
                .motion
                .as_ref()
                .map(|m| m.velocity.clone())
                .unwrap_or_default();
            let (vx, vy) = (
                v.first().copied().unwrap_or(0.0),
                v.get(1).copied().unwrap_or(0.0),
            );
            if vx == 0.0 || vy.abs() > vx.abs() {
                return Err(StudyError::Study(format!(
                    "carrier `{}` does not travel along x (velocity {v:?}): the slag probes run along x",
                    scene.bodies[c].name
                )));
            }
            vx.signum()
        }
        None => 1.0,
    };
    let arc_x = match carrier {
        Some(c) => {
            let bodies = frame
                .field("body")
                .ok_or_else(|| StudyError::Study("the frame has no field `body`".into()))?;
            let xs: Vec<f64> = (0..now.x.len())
                .filter(|&i| bodies.get(i) as usize == c)
                .map(|i| now.x[i][0])
                .collect();
            (!xs.is_empty()).then(|| xs.iter().sum::<f64>() / xs.len() as f64)
        }
        None => None,
    };
    let in_band = |p: &[f64; 3]| (p[1] - yc).abs() <= half;
    let behind = |p: &[f64; 3]| arc_x.is_none_or(|xa| (p[0] - xa) * travel < 0.0);
    let slag = |i: usize| now.slag[i] && behind(&now.x[i]);
    let profile = slag_along(
        &thickness_profile(&now.x, |i| slag(i) && in_band(&now.x[i]), 0, x_bins, d),
        x_bins,
    );
    // Default: the middle bin of the re-solidified length.
    let section_x = opts.section_x.unwrap_or_else(|| {
        profile
            .along
            .get(profile.along.len() / 2)
            .map_or(x_bins.origin, |p| p.0)
    });
    let transverse = thickness_profile(
        &now.x,
        |i| slag(i) && (now.x[i][0] - section_x).abs() <= w / 2.0,
        1,
        y_bins,
        d,
    );
    let bed0 = top_profile(
        &first.x,
        |i| first.flux[i] && in_band(&first.x[i]),
        x_bins,
        d,
    );
    let bed = top_profile(&now.x, |i| now.flux[i] && in_band(&now.x[i]), x_bins, d);

    create_dir(out)?;
    let mut csv = String::from("x_m,thickness_m\n");
    for (x, t) in &profile.along {
        let _ = writeln!(csv, "{x:.6e},{t:.6e}");
    }
    write(&out.join("slag.csv"), &csv)?;
    let mut csv = String::from("y_m,thickness_m\n");
    for (y, t) in &transverse {
        let _ = writeln!(csv, "{y:.6e},{t:.6e}");
    }
    write(&out.join("slag_transverse.csv"), &csv)?;
    let mut csv = String::from("x_m,top_first_frame_m,top_m,change_m\n");
    for (x, top) in &bed {
        let before = bed0
            .iter()
            .find(|p| x_bins.index(p.0) == x_bins.index(*x))
            .map(|p| p.1);
        let change = before.map_or(f64::NAN, |b| top - b);
        let _ = writeln!(
            csv,
            "{x:.6e},{:.6e},{top:.6e},{change:.6e}",
            before.unwrap_or(f64::NAN)
        );
    }
    write(&out.join("bed.csv"), &csv)?;
    let mm = |v: &[(f64, f64)]| -> Vec<(f64, f64)> {
        v.iter().map(|p| (p.0 * 1e3, p.1 * 1e3)).collect()
    };
    let plot = |name: &str, title: &str, x_label: &str, y_label: &str, series: Vec<Series>| {
        if series.iter().any(|s| !s.points.is_empty()) {
            line_plot(
                &out.join(name),
                title,
                x_label,
                y_label,
                &series,
                Scale::Linear,
            )
            .map_err(StudyError::Study)
        } else {
            Ok(())
        }
    };
    let t = frame.t;
    let line = |name: &str, points| Series {
        name: name.to_string(),
        points,
        style: Style::Line,
    };
    plot(
        "slag.png",
        &format!(
            "slag thickness at t = {t:.3} s, y = {:.2} ± {:.2} mm",
            yc * 1e3,
            half * 1e3
        ),
        "x [mm]",
        "thickness [mm]",
        vec![line("slag", mm(&profile.along))],
    )?;
    plot(
        "slag_transverse.png",
        &format!(
            "slag thickness at t = {t:.3} s, x = {:.2} mm",
            section_x * 1e3
        ),
        "y [mm]",
        "thickness [mm]",
        vec![line("slag", mm(&transverse))],
    )?;
    plot(
        "bed.png",
        &format!("flux bed top, y = {:.2} ± {:.2} mm", yc * 1e3, half * 1e3),
        "x [mm]",
        "top [mm]",
        vec![
            line(&format!("t = {:.3} s", first_frame.t), mm(&bed0)),
            line(&format!("t = {t:.3} s"), mm(&bed)),
        ],
    )?;

    let mut md = format!(
        "| slag of `{}` at t = {t:.4} s, y = {:.3} ± {:.3} mm, bins {:.3} mm | value |\n|---|---|\n",
        scene.bodies[body].name,
        yc * 1e3,
        half * 1e3,
        w * 1e3
    );
    let mut row = |k: &str, v: String| {
        let _ = writeln!(md, "| {k} | {v} |");
    };
    row(
        "arc (carrier) x",
        arc_x.map_or("none".into(), |x| format!("{:.3} mm", x * 1e3)),
    );
    row(
        "re-solidified length",
        format!("{:.3} mm", profile.length * 1e3),
    );
    row("mean thickness", format!("{:.3} mm", profile.mean * 1e3));
    row("largest thickness", format!("{:.3} mm", profile.max * 1e3));
    let t_max = transverse.iter().map(|p| p.1).fold(0.0, f64::max);
    let edges = match (transverse.first(), transverse.last()) {
        (Some(a), Some(b)) => format!("{:.3} / {:.3} mm", a.1 * 1e3, b.1 * 1e3),
        _ => "none".into(),
    };
    row(
        &format!("transverse at x = {:.3} mm: largest", section_x * 1e3),
        format!("{:.3} mm", t_max * 1e3),
    );
    row("transverse: edge values", edges);
    let change = |ahead: bool| {
        let v: Vec<f64> = bed
            .iter()
            .filter(|p| arc_x.is_some_and(|xa| ((p.0 - xa) * travel > 0.0) == ahead))
            .filter_map(|p| {
                bed0.iter()
                    .find(|q| x_bins.index(q.0) == x_bins.index(p.0))
                    .map(|q| p.1 - q.1)
            })
            .collect();
        (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
    };
    for (label, ahead) in [("ahead of", true), ("behind", false)] {
        row(
            &format!("mean bed height change {label} the arc"),
            change(ahead).map_or("none".into(), |c| format!("{:+.3} mm", c * 1e3)),
        );
    }
    Ok(md)
}

/// Parses a band `y=C±H` (or `C±H`, `C+-H`): its centre and half width [m].
pub fn parse_band(s: &str) -> Result<(f64, f64), String> {
    let body = match s.split_once('=') {
        Some((axis, rest)) if axis.trim() == "y" => rest,
        Some((axis, _)) => {
            return Err(format!(
                "band `{s}`: the profiles run along x in a band of y, not of `{}`",
                axis.trim()
            ));
        }
        None => s,
    };
    let (c, h) = body
        .split_once('±')
        .or_else(|| body.split_once("+-"))
        .ok_or_else(|| format!("band `{s}`: write y=CENTRE±HALF, e.g. y=0.005±0.00025"))?;
    let number = |v: &str| {
        v.trim()
            .parse::<f64>()
            .map_err(|_| format!("band `{s}`: `{}` is not a number", v.trim()))
    };
    let (c, h) = (number(c)?, number(h)?);
    if !(h > 0.0) {
        return Err(format!("band `{s}`: the half width must be positive"));
    }
    Ok((c, h))
}
