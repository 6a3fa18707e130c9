//! Time-step limits (methods.md §2.7): the step is the smallest of them, and a fixed step beyond
//! one is an error unless the scene sets `time.allow_unstable`.

use crate::particles::{Kind, Particles};
use crate::scene::Scene;

/// One stability limit on the time step.
#[derive(Debug, Clone, PartialEq)]
pub struct Limit {
    /// Short name: `acoustic`, `cfl`, `viscous`, `capillary`, `body_force`.
    pub name: &'static str,
    /// Largest stable step [s].
    pub dt: f64,
    /// How it is computed, for messages.
    pub formula: String,
}

/// Default CFL number when the scene gives none.
pub const DEFAULT_CFL: f64 = 0.2;

/// Reference velocity for the CFL limit before the flow has developed: the larger of the fastest
/// initial particle, the free-fall speed √(2 g H) over the fluid's height H (g the magnitudes
/// of gravity and the `[[body_forces]]` added) and, with surface tension, the capillary speed.
pub fn reference_speed<const D: usize>(scene: &Scene, parts: &Particles<D>) -> f64 {
    // Gravity and the body forces, each as strong as it may be in any direction.
    let norm = |v: &[f64]| v.iter().map(|c| c * c).sum::<f64>().sqrt();
    let g = norm(&scene.gravity())
        + scene
            .body_forces
            .iter()
            .map(|f| norm(&f.acceleration))
            .sum::<f64>();
    let height = crate::geometry::fluid_height(parts) + scene.dx;
    let v0 = (0..parts.len())
        .filter(|&i| parts.kind[i] == Kind::Fluid)
        .map(|i| parts.v[i].norm())
        .fold(0.0, f64::max);
    // Droplets enter at their emitter's speed (a scene of droplets alone has no fluid at first).
    let emitted = scene.droplets.as_ref().map_or(0.0, |d| d.speed);
    // Surface tension moves a body of size H at the capillary speed √(γ / (ρ H)), at which the
    // Weber number ρ U² H / γ is 1.
    let capillary = match (
        scene.fluid.as_ref().and_then(|f| f.surface_tension),
        lightest_density(scene),
    ) {
        (Some(t), Some(rho)) => (t.coefficient / (rho * height)).sqrt(),
        _ => 0.0,
    };
    v0.max(emitted)
        .max((2.0 * g * height).sqrt())
        .max(capillary)
}

/// The limits for velocity scale `u_max` (fluid scenes only; empty when nothing limits the step);
/// `sound_speed` is that of a compressible pressure scheme (its acoustic limit).
pub fn limits(scene: &Scene, u_max: f64, sound_speed: Option<f64>) -> Vec<Limit> {
    let h = scene.h();
    let cfl = scene.time.cfl.unwrap_or(DEFAULT_CFL);
    let mut out = Vec::new();
    if let Some(c0) = sound_speed {
        // Acoustic Courant: dt ≤ C h / (c0 + u_max) (Monaghan 1992, eq. 4.12; methods.md §2.7).
        out.push(Limit {
            name: "acoustic",
            dt: cfl * h / (c0 + u_max),
            formula: format!(
                "{cfl} h / (c0 + u_max) with h = {h:.4e} m, c0 = {c0:.4e} m/s, u_max = {u_max:.4e} m/s"
            ),
        });
    }
    if u_max > 0.0 {
        // Courant: dt ≤ C h / u_max (Monaghan 1992; methods.md §2.7).
        out.push(Limit {
            name: "cfl",
            dt: cfl * h / u_max,
            formula: format!("{cfl} h / u_max with h = {h:.4e} m, u_max = {u_max:.4e} m/s"),
        });
    }
    let nu = scene
        .materials
        .iter()
        .map(|m| m.viscosity / m.density)
        .fold(0.0, f64::max);
    if nu > 0.0 {
        // Viscous diffusion: dt ≤ 0.125 h² / ν (Morris et al. 1997, eq. 23).
        out.push(Limit {
            name: "viscous",
            dt: 0.125 * h * h / nu,
            formula: format!("0.125 h² / ν with ν = {nu:.4e} m²/s"),
        });
    }
    if let (Some(tension), Some(rho)) = (
        scene.fluid.as_ref().and_then(|f| f.surface_tension),
        lightest_density(scene),
    ) {
        let gamma = tension.coefficient;
        out.push(Limit {
            name: "capillary",
            dt: crate::fluid::capillary::capillary_time_step(rho, h, gamma),
            formula: format!("0.25 √(ρ h³ / (2π γ)) with ρ = {rho:.4e} kg/m³, γ = {gamma:.4e} N/m"),
        });
    }
    let g: f64 = scene.gravity().iter().map(|c| c * c).sum::<f64>().sqrt();
    if g > 0.0 {
        // Body force: dt ≤ 0.25 √(h / |f|) (Monaghan 1992, eq. 4.12).
        out.push(Limit {
            name: "body_force",
            dt: 0.25 * (h / g).sqrt(),
            formula: format!("0.25 √(h / |g|) with |g| = {g:.4} m/s²"),
        });
    }
    out
}

/// The density of the scene's lightest material (any may be, or melt into, the fluid; walls and
/// grains included, which only makes the limit safer); None without materials.
fn lightest_density(scene: &Scene) -> Option<f64> {
    scene.materials.iter().map(|m| m.density).reduce(f64::min)
}

/// The most restrictive limit.
pub fn tightest(limits: &[Limit]) -> Option<&Limit> {
    limits.iter().min_by(|a, b| a.dt.total_cmp(&b.dt))
}
