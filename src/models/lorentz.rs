//! The Lorentz force j × B of the arc current on the molten metal (issue 16, G12; Komen et al.
//! 2018, Eq. 3), from an axisymmetric current about the vertical axis of a region (the arc,
//! moving with it):
//!
//! - `gaussian`: the current of Kou & Sun (1985, Metall. Trans. B 16:203) entering a plate of
//!   thickness c as a Gaussian surface density I/(2πσ²) e^{−r²/2σ²}, at depth ζ below its top
//!   j_z = (I/2π) ∫ λ J₀(λr) G S dλ, j_r = (I/2π) ∫ λ J₁(λr) G C dλ,
//!   B_θ = (μ₀ I/2π) ∫ J₁(λr) G S dλ, with G = e^{−λ²σ²/2}, S = sinh(λ(c − ζ))/sinh(λc) and
//!   C = cosh(λ(c − ζ))/sinh(λc) (j_z downward into the plate, j_r outward); tabulated once on an
//!   (r, ζ) grid of spacing (σ/20, c/40) and interpolated bilinearly;
//! - `column`: a uniform axial current I/(πR²) in r < R (B_θ = μ₀ I r/(2πR²) inside, μ₀ I/(2πr)
//!   outside), the pinch of a current-carrying liquid column.
//!
//! The acceleration j × B/ρ0 acts on the fluid particles of the listed materials (3-D scenes).

use super::{Loads, Region};
use crate::particles::{Kind, Particles, Vector};
use crate::setup::{Material, SceneError};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Vacuum permeability μ₀ [H/m] (4π × 10⁻⁷; CODATA 2018 differs by 5.5e-10 relative).
pub const MU_0: f64 = 4.0e-7 * PI;

/// The current's shape.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum CurrentShape {
    /// Kou & Sun (1985): a Gaussian surface current of radius σ into a plate of thickness c.
    Gaussian {
        /// σ [m].
        sigma: f64,
        /// Plate thickness c [m].
        thickness: f64,
    },
    /// A uniform axial current in a column of radius R.
    Column {
        /// R [m].
        radius: f64,
    },
}

/// The `[lorentz]` table.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LorentzSpec {
    /// The `[[regions]]` entry whose vertical axis carries the current (and moves with it).
    pub region: String,
    /// Height of the plate's top surface on the last axis, where the current enters [m].
    pub surface: f64,
    /// Current I [A].
    pub current: f64,
    /// Its shape.
    pub shape: CurrentShape,
    /// Fluid materials that feel the force (default: every fluid particle).
    #[serde(default)]
    pub materials: Vec<String>,
}

impl LorentzSpec {
    /// Checks the table against the scene's regions and materials; `dim` is the scene's.
    pub fn validate(
        &self,
        regions: &[String],
        materials: &[Material],
        dim: usize,
    ) -> Result<(), SceneError> {
        let positive = |k: &str, v: f64| {
            if v > 0.0 && v.is_finite() {
                Ok(())
            } else {
                Err(SceneError::invalid(
                    format!("lorentz.{k}"),
                    v,
                    "must be > 0 and finite",
                ))
            }
        };
        if dim != 3 {
            return Err(SceneError::invalid(
                "lorentz",
                dim,
                "the axisymmetric current needs a 3-D scene",
            ));
        }
        super::Selector::validate(
            "lorentz",
            super::Selection::Inside,
            Some(&self.region),
            &self.materials,
            regions,
            materials,
            false,
        )?;
        positive("current", self.current)?;
        if !self.surface.is_finite() {
            return Err(SceneError::invalid(
                "lorentz.surface",
                self.surface,
                "must be finite",
            ));
        }
        match self.shape {
            CurrentShape::Gaussian { sigma, thickness } => {
                positive("shape.sigma", sigma)?;
                positive("shape.thickness", thickness)
            }
            CurrentShape::Column { radius } => positive("shape.radius", radius),
        }
    }
}

/// The current density and field at one point: j_r (outward), j_z (downward) [A/m²] and B_θ [T]
/// (about the downward current, right-handed).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CurrentField {
    pub j_r: f64,
    pub j_z: f64,
    pub b_theta: f64,
}

/// Bessel function J_n(x) of the first kind, n = 0 or 1: for x ≤ 25 the trapezoid rule on a full
/// period of J_n(x) = (1/2π) ∫₀^{2π} cos(nτ − x sin τ) dτ (exponentially convergent), beyond it
/// Hankel's asymptotic expansion (Abramowitz & Stegun 9.2.5, 9.2.9–10) to 12 terms.
pub fn bessel_j(n: u32, x: f64) -> f64 {
    let (x, sign) = if x < 0.0 && n == 1 {
        (-x, -1.0)
    } else {
        (x.abs(), 1.0)
    };
    if x <= 25.0 {
        let m = 2 * (x.ceil() as usize + 24);
        let h = 2.0 * PI / m as f64;
        let sum: f64 = (0..m)
            .map(|k| {
                let tau = k as f64 * h;
                (n as f64 * tau - x * tau.sin()).cos()
            })
            .sum();
        return sign * sum / m as f64;
    }
    let mu = 4.0 * (n * n) as f64;
    let (mut p, mut q, mut term) = (1.0, 0.0, 1.0);
    for k in 1..=12 {
        let odd = (2 * k - 1) as f64;
        term *= (mu - odd * odd) / (k as f64 * 8.0 * x);
        match k % 4 {
            1 => q += term,
            2 => p -= term,
            3 => q -= term,
            _ => p += term,
        }
    }
    let chi = x - (n as f64 * 0.5 + 0.25) * PI;
    sign * (2.0 / (PI * x)).sqrt() * (p * chi.cos() - q * chi.sin())
}

/// Kou & Sun's integrals at (r, ζ), evaluated directly: Simpson's rule over λ ∈ [0, 10/σ]
/// (G < e^{−50} beyond) with `intervals` intervals.
pub fn kou_sun(
    current: f64,
    sigma: f64,
    c: f64,
    r: f64,
    depth: f64,
    intervals: usize,
) -> CurrentField {
    kou_sun_at_depths(current, sigma, c, r, &[depth], intervals)[0]
}

/// [`kou_sun`] at one radius and several depths, the Bessel functions evaluated once per λ.
fn kou_sun_at_depths(
    current: f64,
    sigma: f64,
    c: f64,
    r: f64,
    depths: &[f64],
    intervals: usize,
) -> Vec<CurrentField> {
    let lambda_max = 10.0 / sigma;
    let n = intervals + intervals % 2;
    let h = lambda_max / n as f64;
    let mut sums = vec![[0.0f64; 3]; depths.len()];
    for k in 0..=n {
        let l = k as f64 * h;
        let w = if k == 0 || k == n {
            1.0
        } else if k % 2 == 1 {
            4.0
        } else {
            2.0
        };
        let bessel = (bessel_j(0, l * r), bessel_j(1, l * r));
        for (sum, &depth) in sums.iter_mut().zip(depths) {
            for (s, v) in sum
                .iter_mut()
                .zip(kou_sun_integrands(sigma, c, depth, l, bessel))
            {
                *s += w * v;
            }
        }
    }
    let f = h / 3.0 / (2.0 * PI) * current;
    sums.iter()
        .map(|s| CurrentField {
            j_z: f * s[0],
            j_r: f * s[1],
            b_theta: f * MU_0 * s[2],
        })
        .collect()
}

/// The three integrands λ J₀ G S, λ J₁ G C, J₁ G S at λ, with (J₀, J₁)(λr) given (their λ → 0
/// limits at 0).
fn kou_sun_integrands(sigma: f64, c: f64, depth: f64, l: f64, (j0, j1): (f64, f64)) -> [f64; 3] {
    if l == 0.0 {
        // λ J₀ S → 0; λ J₁ C → λ (λr/2) / (λc) → 0; J₁ S → 0.
        return [0.0, 0.0, 0.0];
    }
    let g = (-0.5 * l * l * sigma * sigma).exp();
    // sinh(λ(c − ζ))/sinh(λc) and cosh(λ(c − ζ))/sinh(λc) without overflow.
    let e_depth = (-l * depth).exp();
    let e_rest = (-2.0 * l * (c - depth)).exp();
    let den = -(-2.0 * l * c).exp_m1();
    let s = e_depth * (1.0 - e_rest) / den;
    let cc = e_depth * (1.0 + e_rest) / den;
    [l * j0 * g * s, l * j1 * g * cc, j1 * g * s]
}

/// The Lorentz force during a run.
#[derive(Debug, Clone)]
pub struct Lorentz {
    spec: LorentzSpec,
    /// Its region and materials.
    selector: super::Selector,
    /// The Gaussian current tabulated on the (r, ζ) grid: spacing, node counts, values.
    table: Option<Table>,
}

#[derive(Debug, Clone)]
struct Table {
    dr: f64,
    dz: f64,
    nr: usize,
    nz: usize,
    values: Vec<CurrentField>,
}

impl Lorentz {
    /// The force of a validated table for a scene whose regions and materials are named so, the
    /// current's table reaching `reach` [m] from the axis.
    pub fn new(spec: &LorentzSpec, regions: &[String], materials: &[Material], reach: f64) -> Self {
        let table = match spec.shape {
            CurrentShape::Gaussian { sigma, thickness } => {
                let (dr, dz) = (sigma / 20.0, thickness / 40.0);
                let nr = (reach / dr).ceil() as usize + 2;
                let nz = 41;
                let depths: Vec<f64> = (0..nz).map(|k| (k as f64 * dz).min(thickness)).collect();
                let values: Vec<CurrentField> = (0..nr)
                    .into_par_iter()
                    .flat_map_iter(|i| {
                        kou_sun_at_depths(
                            spec.current,
                            sigma,
                            thickness,
                            i as f64 * dr,
                            &depths,
                            2000,
                        )
                    })
                    .collect();
                Some(Table {
                    dr,
                    dz,
                    nr,
                    nz,
                    values,
                })
            }
            CurrentShape::Column { .. } => None,
        };
        Lorentz {
            selector: super::Selector::new(
                super::Selection::Inside,
                Some(&spec.region),
                &spec.materials,
                regions,
                materials,
            ),
            table,
            spec: spec.clone(),
        }
    }

    /// The current and field at distance `r` from the axis and `depth` below the surface.
    pub fn field(&self, r: f64, depth: f64) -> CurrentField {
        let i_cur = self.spec.current;
        match (&self.spec.shape, &self.table) {
            (CurrentShape::Column { radius }, _) => {
                if r < *radius {
                    CurrentField {
                        j_r: 0.0,
                        j_z: i_cur / (PI * radius * radius),
                        b_theta: MU_0 * i_cur * r / (2.0 * PI * radius * radius),
                    }
                } else {
                    CurrentField {
                        j_r: 0.0,
                        j_z: 0.0,
                        b_theta: MU_0 * i_cur / (2.0 * PI * r),
                    }
                }
            }
            (CurrentShape::Gaussian { thickness, .. }, Some(t)) => {
                if depth < 0.0 || depth > *thickness {
                    return CurrentField::default();
                }
                let (fi, fk) = (r / t.dr, depth / t.dz);
                let (i, k) = (
                    (fi.floor() as usize).min(t.nr - 2),
                    (fk.floor() as usize).min(t.nz - 2),
                );
                let (a, b) = ((fi - i as f64).min(1.0), (fk - k as f64).min(1.0));
                let at = |i: usize, k: usize| t.values[i * t.nz + k];
                let mix = |f: fn(&CurrentField) -> f64| {
                    (1.0 - a) * ((1.0 - b) * f(&at(i, k)) + b * f(&at(i, k + 1)))
                        + a * ((1.0 - b) * f(&at(i + 1, k)) + b * f(&at(i + 1, k + 1)))
                };
                CurrentField {
                    j_r: mix(|v| v.j_r),
                    j_z: mix(|v| v.j_z),
                    b_theta: mix(|v| v.b_theta),
                }
            }
            _ => CurrentField::default(),
        }
    }

    /// The current density and field vectors at `x` [A/m², T] for the axis at `axis` (horizontal
    /// components used), in scene axes (the current flows down the last axis).
    pub fn vectors<const D: usize>(
        &self,
        x: &Vector<D>,
        axis: &Vector<D>,
    ) -> (Vector<D>, Vector<D>) {
        let mut radial = *x - axis;
        radial[D - 1] = 0.0;
        let r = radial.norm();
        let f = self.field(r, self.spec.surface - x[D - 1]);
        let mut j = Vector::<D>::zeros();
        j[D - 1] = -f.j_z;
        let mut b = Vector::<D>::zeros();
        if r > 0.0 && D == 3 {
            let e = radial / r;
            j += e * f.j_r;
            // θ̂ = (−e_z) × r̂ = (e_y, −e_x, 0) for r̂ = (e_x, e_y, 0): about the downward current.
            b[0] = f.b_theta * e[1];
            b[1] = -f.b_theta * e[0];
        }
        (j, b)
    }

    /// Adds j × B/ρ0 to the fluid particles of its materials, the axis that of its region among
    /// `regions` (with offsets).
    pub fn apply<const D: usize>(
        &self,
        parts: &Particles<D>,
        regions: &[(&Region<D>, Vector<D>)],
        loads: &mut Loads<D>,
    ) {
        let Some((region, offset)) = self.selector.region(regions) else {
            return;
        };
        let axis = region.centre() + offset;
        for (a, sum) in loads.acceleration.iter_mut().enumerate() {
            if parts.kind[a] != Kind::Fluid || !self.selector.takes(parts, a) {
                continue;
            }
            let (j, b) = self.vectors(&parts.x[a], &axis);
            let force = Vector::<D>::from_fn(|k, _| {
                let (k1, k2) = ((k + 1) % 3, (k + 2) % 3);
                j[k1] * b[k2] - j[k2] * b[k1]
            });
            *sum += force / parts.fluid.rho0[a];
        }
    }
}
