//! Cross-sections of one frame (welding_scenes.md G13.3): the particles within half a spacing of
//! a plane, drawn twice — coloured by temperature band and by what they are (each body in each
//! [`PhaseState`]: powder, molten flux, slag, base metal, molten metal, wire, arc …) — with the
//! same points as CSV. The temperature bands are split at the scene's melting points (1486 and
//! 1750 K in the flux-melting scene: powder, molten flux, molten steel).

use super::{StudyError, create_dir, write};
use crate::output::plot::{Group, scatter_plot};
use crate::particles::Kind;
use crate::thermal::PhaseState;
use std::fmt::Write as _;
use std::path::Path;

/// Where to cut and when.
#[derive(Debug, Clone, Default)]
pub struct SectionOptions {
    /// The frame at or before this time [s] (default: the last frame).
    pub time: Option<f64>,
    /// The plane: axis (0 x, 1 y, 2 z) and coordinate [m]; 3-D runs only (default: y through
    /// the middle of the particles).
    pub plane: Option<(usize, f64)>,
    /// Half thickness of the slice [m] (default dx/2).
    pub half_thickness: Option<f64>,
}

/// Colours, in order of use: distinct on white.
const PALETTE: [(u8, u8, u8); 12] = [
    (230, 159, 0),
    (213, 94, 0),
    (0, 114, 178),
    (86, 180, 233),
    (0, 158, 115),
    (204, 121, 167),
    (240, 228, 66),
    (120, 120, 120),
    (0, 0, 0),
    (153, 0, 0),
    (0, 80, 0),
    (90, 0, 140),
];

/// Parses a plane `x=C`, `y=C` or `z=C`.
pub fn parse_plane(s: &str) -> Result<(usize, f64), String> {
    let (axis, value) = s
        .split_once('=')
        .ok_or_else(|| format!("plane `{s}`: write AXIS=VALUE, e.g. y=0.005"))?;
    let axis = match axis.trim() {
        "x" => 0,
        "y" => 1,
        "z" => 2,
        a => return Err(format!("plane `{s}`: axis `{a}` is not x, y or z")),
    };
    let value: f64 = value
        .trim()
        .parse()
        .map_err(|_| format!("plane `{s}`: `{value}` is not a number"))?;
    Ok((axis, value))
}

/// Writes `section_temperature.png`, `section_state.png` and `section.csv` into `out`; returns
/// the count of each group as markdown.
pub fn study(run: &Path, opts: &SectionOptions, out: &Path) -> Result<String, StudyError> {
    let (file, scene) = super::open_run(run)?;
    let frame = super::frame_of(&file, run, opts.time)?;
    let field = |name: &str| {
        frame
            .field(name)
            .ok_or_else(|| StudyError::Study(format!("the frame has no field `{name}`")))
    };
    let pos = [field("x")?, field("y")?, field("z")?];
    let (kind, body) = (field("kind")?, field("body")?);
    let temperature = frame.field("temperature");
    let state = frame.field("state");
    let n = frame.len();
    let live: Vec<usize> = (0..n)
        .filter(|&i| kind.get(i) as u8 != Kind::Removed as u8)
        .collect();
    // The plane and the two axes drawn.
    let (cut, axes) = if scene.dim == 3 {
        let (axis, c) = match opts.plane {
            Some(p) => p,
            None => {
                let ys: Vec<f64> = live.iter().map(|&i| pos[1].get(i)).collect();
                let (lo, hi) = ys
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &y| {
                        (a.min(y), b.max(y))
                    });
                (1, (lo + hi) / 2.0)
            }
        };
        let axes = match axis {
            0 => [1, 2],
            1 => [0, 2],
            _ => [0, 1],
        };
        (Some((axis, c)), axes)
    } else {
        if opts.plane.is_some() {
            return Err(StudyError::Study(
                "a 2-D run is its own section: give no --plane".into(),
            ));
        }
        (None, [0, 1])
    };
    let half = opts.half_thickness.unwrap_or(scene.dx / 2.0);
    let slice: Vec<usize> = live
        .into_iter()
        .filter(|&i| cut.is_none_or(|(a, c)| (pos[a].get(i) - c).abs() <= half))
        .collect();
    if slice.is_empty() {
        return Err(StudyError::Study(format!(
            "no particle within {half} m of the plane"
        )));
    }
    let point = |i: usize| (pos[axes[0]].get(i) * 1e3, pos[axes[1]].get(i) * 1e3);

    // Temperature bands split at the scene's melting points.
    let mut cuts: Vec<f64> = scene
        .thermal
        .as_ref()
        .map(|t| t.materials.iter().filter_map(|m| m.melting_point).collect())
        .unwrap_or_default();
    cuts.sort_by(f64::total_cmp);
    cuts.dedup();
    let band_names: Vec<String> = (0..=cuts.len())
        .map(|k| match (k.checked_sub(1).map(|j| cuts[j]), cuts.get(k)) {
            (None, Some(hi)) => format!("T < {hi} K"),
            (Some(lo), Some(hi)) => format!("{lo} K <= T < {hi} K"),
            (Some(lo), None) => format!("T >= {lo} K"),
            (None, None) => "T".to_string(),
        })
        .collect();
    let band_colors = [(0, 114, 178), (230, 159, 0), (213, 94, 0), (153, 0, 0)];
    let mut bands: Vec<Group> = band_names
        .iter()
        .enumerate()
        .map(|(k, name)| Group {
            name: name.clone(),
            color: band_colors[k.min(band_colors.len() - 1)],
            points: Vec::new(),
        })
        .collect();
    bands.push(Group {
        name: "no temperature".into(),
        color: (190, 190, 190),
        points: Vec::new(),
    });
    // What each particle is: its body, and its state where it has one.
    let mut kinds: Vec<Group> = Vec::new();
    let mut csv = String::from("a_mm,b_mm,body,state,temperature_K\n");
    for &i in &slice {
        let t = temperature.map_or(f64::NAN, |f| f.get(i));
        let band = if t.is_nan() {
            bands.len() - 1
        } else {
            cuts.iter().filter(|&&c| t >= c).count()
        };
        bands[band].points.push(point(i));
        let b = body.get(i) as usize;
        let body_name = scene.bodies.get(b).map_or("?", |b| b.name.as_str());
        let s = state.and_then(|f| PhaseState::from_code(f.get(i)));
        let label = match s {
            Some(s) => format!("{body_name}: {}", s.name()),
            None => body_name.to_string(),
        };
        let at = match kinds.iter().position(|g| g.name == label) {
            Some(k) => k,
            None => {
                kinds.push(Group {
                    name: label.clone(),
                    color: PALETTE[kinds.len() % PALETTE.len()],
                    points: Vec::new(),
                });
                kinds.len() - 1
            }
        };
        kinds[at].points.push(point(i));
        let (a, c) = point(i);
        let _ = writeln!(
            csv,
            "{a:.6},{c:.6},{body_name},{},{t:.3}",
            s.map_or("", PhaseState::name)
        );
    }
    create_dir(out)?;
    write(&out.join("section.csv"), &csv)?;
    let names = ["x", "y", "z"];
    let where_ = cut.map_or(String::new(), |(a, c)| {
        format!(", {} = {:.3} mm", names[a], c * 1e3)
    });
    let (xl, yl) = (
        format!("{} [mm]", names[axes[0]]),
        format!("{} [mm]", names[axes[1]]),
    );
    let size = scene.dx * 1e3;
    scatter_plot(
        &out.join("section_temperature.png"),
        &format!("temperature at t = {:.3} s{where_}", frame.t),
        &xl,
        &yl,
        &bands,
        size,
    )
    .map_err(StudyError::Study)?;
    scatter_plot(
        &out.join("section_state.png"),
        &format!("state at t = {:.3} s{where_}", frame.t),
        &xl,
        &yl,
        &kinds,
        size,
    )
    .map_err(StudyError::Study)?;
    let mut md = format!(
        "| section at t = {:.4} s{where_} | particles |\n|---|---|\n",
        frame.t
    );
    for g in bands.iter().chain(&kinds).filter(|g| !g.points.is_empty()) {
        let _ = writeln!(md, "| {} | {} |", g.name, g.points.len());
    }
    Ok(md)
}
