//! Thermal references of `[reference]`: the body's temperature against the Fourier series or the
//! erfc solution, and the melting front against the Neumann solution (`thermal::analytic`).

use super::accuracy::Measured;
use crate::scene::{Scene, Shape};
use crate::sim::Simulation;
use crate::thermal::analytic;
use crate::thermal::enthalpy::Conductivity;
use crate::thermal::spec::Face;

/// What a thermal reference compares.
#[derive(Debug, Clone)]
pub enum HeatKind {
    /// Fourier series over the bounded axes.
    Conduction {
        /// Axes with both faces fixed.
        bounded: Vec<usize>,
    },
    /// erfc from the one fixed face.
    SemiInfinite,
    /// Neumann melting front from the one fixed face.
    Stefan {
        /// Root λ of the Neumann problem.
        lambda: f64,
        /// Liquid diffusivity [m²/s].
        alpha_liquid: f64,
        /// Melting point [K].
        t_melt: f64,
        /// Face area [m^{D−1}].
        area: f64,
        /// Stefan numbers (liquid, solid).
        stefan: (f64, f64),
    },
}

/// A thermal reference resolved from the scene.
#[derive(Debug, Clone)]
pub struct HeatReference {
    /// Body index.
    pub body: u16,
    /// Body box.
    pub min: Vec<f64>,
    /// Body box.
    pub max: Vec<f64>,
    /// (Solid) diffusivity k/(ρ c) [m²/s].
    pub alpha: f64,
    /// Initial temperature [K].
    pub t_init: f64,
    /// Face temperature [K].
    pub t_wall: f64,
    /// The fixed face for the one-face references.
    pub face: Option<Face>,
    /// Which comparison.
    pub kind: HeatKind,
}

fn constant(k: &Conductivity, what: &str) -> Result<f64, String> {
    match k {
        Conductivity::Constant(v) => Ok(*v),
        Conductivity::Table(_) => Err(format!(
            "the analytic reference needs a constant {what} conductivity"
        )),
    }
}

impl HeatReference {
    /// Resolves `body` of `scene` for the reference `kind` (`conduction`, `semi_infinite`,
    /// `stefan`).
    pub fn new(scene: &Scene, body: &str, kind: &str) -> Result<Self, String> {
        let thermal = scene
            .thermal
            .as_ref()
            .ok_or("a thermal reference needs a [thermal] table")?;
        let bi = scene
            .bodies
            .iter()
            .position(|b| b.name == body)
            .ok_or_else(|| format!("reference.body `{body}` names no body"))?;
        let b = &scene.bodies[bi];
        let Shape::Box { min, max } = &b.shape else {
            return Err(format!("reference.body `{body}` must be of shape `box`"));
        };
        let mi = scene.material_index(&b.material).unwrap_or(0);
        let tm = thermal
            .material(&scene.materials, mi)
            .ok_or_else(|| format!("material of `{body}` has no [[thermal.materials]] entry"))?;
        let rho = scene.materials[mi].density;
        let k_s = constant(&tm.conductivity, "solid")?;
        let alpha = k_s / (rho * tm.specific_heat);
        let t_init = thermal
            .bodies
            .iter()
            .find(|t| t.body == body)
            .and_then(|t| t.initial)
            .or(thermal.initial)
            .unwrap_or(thermal.ambient);
        let mut faces = Vec::new();
        for c in thermal.boundaries.iter().filter(|c| c.body == body) {
            if let Some(t) = c.temperature {
                for f in &c.faces {
                    if let Some(face) = Face::parse(f, scene.dim) {
                        faces.push((face, t));
                    }
                }
            }
        }
        let Some(&(first, t_wall)) = faces.first() else {
            return Err(format!(
                "body `{body}` has no face with a fixed temperature"
            ));
        };
        if faces.iter().any(|f| f.1 != t_wall) {
            return Err("the analytic references need one face temperature".into());
        }
        let one_face = || -> Result<Option<Face>, String> {
            if faces.len() != 1 {
                return Err(format!(
                    "this reference needs exactly one fixed face on `{body}`; it has {}",
                    faces.len()
                ));
            }
            Ok(Some(first))
        };
        let (face, kind) = match kind {
            "conduction" => {
                let bounded: Vec<usize> = (0..scene.dim)
                    .filter(|&k| faces.iter().any(|f| f.0.axis == k && f.0.side < 0))
                    .filter(|&k| faces.iter().any(|f| f.0.axis == k && f.0.side > 0))
                    .collect();
                if bounded.len() * 2 != faces.len() {
                    return Err(
                        "the Fourier reference needs both faces fixed on every axis that has one"
                            .into(),
                    );
                }
                (None, HeatKind::Conduction { bounded })
            }
            "semi_infinite" => (one_face()?, HeatKind::SemiInfinite),
            _ => {
                let face = one_face()?;
                let t_melt = tm
                    .melting_point
                    .ok_or("the Stefan reference needs a melting_point")?;
                if tm.latent_heat <= 0.0 {
                    return Err("the Stefan reference needs a latent_heat > 0".into());
                }
                if !(t_wall > t_melt && t_init <= t_melt) {
                    return Err(format!(
                        "the Stefan reference melts: the face ({t_wall} K) must be above and the body ({t_init} K) at or below the melting point ({t_melt} K)"
                    ));
                }
                let k_l = match &tm.liquid_conductivity {
                    Some(k) => constant(k, "liquid")?,
                    None => k_s,
                };
                let c_l = tm.liquid_specific_heat.unwrap_or(tm.specific_heat);
                let alpha_liquid = k_l / (rho * c_l);
                let st_l = c_l * (t_wall - t_melt) / tm.latent_heat;
                let st_s = tm.specific_heat * (t_melt - t_init) / tm.latent_heat;
                let lambda = if st_s == 0.0 {
                    analytic::neumann_one_phase(st_l)
                } else {
                    analytic::neumann_two_phase(st_l, st_s, (alpha_liquid / alpha).sqrt())
                };
                let axis = face.map(|f| f.axis).unwrap_or(0);
                let area = (0..scene.dim)
                    .filter(|&k| k != axis)
                    .map(|k| max[k] - min[k])
                    .product();
                (
                    face,
                    HeatKind::Stefan {
                        lambda,
                        alpha_liquid,
                        t_melt,
                        area,
                        stefan: (st_l, st_s),
                    },
                )
            }
        };
        Ok(HeatReference {
            body: bi as u16,
            min: min.clone(),
            max: max.clone(),
            alpha,
            t_init,
            t_wall,
            face,
            kind,
        })
    }

    /// Depth of `x` below the fixed face.
    fn depth(&self, x: &[f64]) -> f64 {
        let f = self.face.unwrap_or(Face { axis: 0, side: -1 });
        if f.side < 0 {
            x[f.axis] - self.min[f.axis]
        } else {
            self.max[f.axis] - x[f.axis]
        }
    }

    /// The exact temperature at `x` and time `t`.
    pub fn exact(&self, x: &[f64], t: f64) -> f64 {
        match &self.kind {
            HeatKind::Conduction { bounded } => {
                let coords: Vec<f64> = bounded.iter().map(|&k| x[k] - self.min[k]).collect();
                let lengths: Vec<f64> =
                    bounded.iter().map(|&k| self.max[k] - self.min[k]).collect();
                analytic::box_fourier(&coords, &lengths, self.alpha, t, self.t_init, self.t_wall)
            }
            HeatKind::SemiInfinite => {
                analytic::semi_infinite(self.depth(x), self.alpha, t, self.t_init, self.t_wall)
            }
            HeatKind::Stefan {
                lambda,
                alpha_liquid,
                t_melt,
                ..
            } => analytic::stefan_temperature(
                self.depth(x),
                t,
                *lambda,
                *alpha_liquid,
                self.alpha,
                self.t_wall,
                *t_melt,
                self.t_init,
            ),
        }
    }

    /// Exact melting front 2λ√(α_l t) (Stefan only).
    pub fn exact_front(&self, t: f64) -> Option<f64> {
        match &self.kind {
            HeatKind::Stefan {
                lambda,
                alpha_liquid,
                ..
            } => Some(2.0 * lambda * (alpha_liquid * t).sqrt()),
            _ => None,
        }
    }

    /// Front of the run: molten volume of the body over the face area.
    pub fn front<const D: usize>(&self, sim: &Simulation<D>) -> Option<f64> {
        let HeatKind::Stefan { area, .. } = &self.kind else {
            return None;
        };
        let th = sim.thermal.as_ref()?;
        let p = &sim.particles;
        let fl = th.liquid_fraction(p);
        let v: f64 = (0..p.len())
            .filter(|&a| p.body[a] == self.body && p.thermal.active[a])
            .map(|a| fl[a] * p.volume(a))
            .sum();
        Some(v / area)
    }

    /// L2 and max temperature error over the body at the simulation's time, relative to
    /// |T_w − T_i|.
    pub fn temperature_error<const D: usize>(&self, sim: &Simulation<D>) -> (f64, f64) {
        if sim.thermal.is_none() {
            return (f64::NAN, f64::NAN);
        }
        let p = &sim.particles;
        let scale = (self.t_wall - self.t_init).abs().max(f64::MIN_POSITIVE);
        let (mut sum, mut max, mut n) = (0.0, 0.0f64, 0usize);
        for a in (0..p.len()).filter(|&a| p.body[a] == self.body && p.thermal.active[a]) {
            let e = (p.thermal.temperature[a] - self.exact(p.x[a].as_slice(), sim.t)) / scale;
            sum += e * e;
            max = max.max(e.abs());
            n += 1;
        }
        ((sum / n.max(1) as f64).sqrt(), max)
    }

    /// The largest relative front error |X/X_exact − 1| over the (t, X) history once the exact
    /// front has crossed `spacings` particle spacings of size `dx` (NaN if it never has), and the
    /// time where it occurs.
    pub fn front_error(&self, history: &[(f64, f64)], dx: f64, spacings: f64) -> (f64, f64) {
        history
            .iter()
            .filter_map(|&(t, x)| {
                let exact = self.exact_front(t)?;
                (exact >= spacings * dx).then(|| ((x / exact - 1.0), t))
            })
            .fold((f64::NAN, f64::NAN), |best, (e, t)| {
                if best.0.is_nan() || e.abs() > best.0.abs() {
                    (e, t)
                } else {
                    best
                }
            })
    }

    /// The reference's accuracy metric for the run: the temperature error of the final state, or
    /// for Stefan the largest front error of the `front` history (t, X) once the front has crossed
    /// ten particles.
    pub fn measure<const D: usize>(&self, sim: &Simulation<D>, front: &[(f64, f64)]) -> Measured {
        let (l2, max) = self.temperature_error(sim);
        match &self.kind {
            HeatKind::Stefan { stefan, .. } => {
                let x = self.front(sim).unwrap_or(f64::NAN);
                let exact = self.exact_front(sim.t).unwrap_or(f64::NAN);
                let (signed, t_worst) = self.front_error(front, sim.scene.dx, 10.0);
                Measured {
                    metric: "front error (max, X > 10 dx)",
                    value: signed.abs(),
                    signed,
                    detail: format!(
                        "worst at t = {t_worst:.4e} s; at the end X {x:.5e} m vs 2λ√(α_l t) {exact:.5e} m ({:.1} spacings; St_l {}, St_s {}); T L2 {l2:.3e}, max {max:.3e}",
                        exact / sim.scene.dx,
                        stefan.0,
                        stefan.1
                    ),
                }
            }
            _ => Measured {
                metric: "temperature L2 error",
                value: l2,
                signed: l2,
                detail: format!("max {max:.3e} of |T_w − T_i| at t = {:.4e} s", sim.t),
            },
        }
    }
}
