//! Mechanical coupling of grains and an SPH fluid (3-D), both ways, in the unresolved form of
//! CFD–DEM and SPH–DEM (Anderson & Jackson 1967; Robinson, Ramaioli & Luding 2014, Int. J.
//! Numer. Meth. Fluids 76, 1009): the fluid does not see the grains' volume, the grains feel the
//! fluid through interpolated fields.
//!
//! On grain g, from the fluid particles f within the kernel support, at the start of the scene
//! step (held for its DEM sub-steps, methods.md §5.2):
//! - pressure (buoyancy) F_p = −V_g ∇p(x_g), V_g = π d³/6, with the renormalised SPH gradient
//!   ∇p = L⁻¹ Σ_f V_f (p_f − p̃) ∇W_gf, L = Σ_f V_f ∇W_gf ⊗ (x_f − x_g) (Bonet & Lok 1999; exact for
//!   a linear p over any set of neighbours), p̃ the Shepard mean of p;
//! - drag F_d = β (ũ − v_g) with the Shepard means ũ, μ̃, ρ̃ of the fluid's velocity, viscosity and
//!   density, β = 3π μ̃ d (1 + 0.15 Re^0.687) φ (Stokes with the Schiller & Naumann 1933 correction,
//!   Re = ρ̃ |ũ − v_g| d / μ̃ at the step start), φ = min(1, Σ_f V_f W_gf / Σ_lattice) the part of
//!   the grain's support that holds fluid. The drag acts on the grain's velocity of each sub-step;
//!   the sub-step is kept below m/(2β) (explicit drag is stable below 2m/β).
//!
//! On the fluid: the reaction of the drag, −F̄_d (its mean over the sub-steps, so the momentum the
//! grains took is exactly the momentum the fluid loses), shared among the same fluid particles
//! with weights V_f W_gf / Σ V_f W_gf, as a body force in the fluid's predictor. The pressure force
//! has no reaction: a fluid that fills the grain's volume carries ρ V_g g more weight than the real
//! one, which is what the buoyancy without reaction gives back (total weight on the walls = fluid
//! + grains; Zhou et al. 2010, J. Fluid Mech. 661, 482, "model B").
//!
//! Limits: no volume fraction in the fluid equations (a dense bed is as permeable as the drag of
//! single spheres makes it, no Ergun/Di Felice hindrance), grains smaller than or as large as the
//! spacing; a grain with less than 30 % of its support in fluid feels nothing.

use crate::dem::{Dem, DemError, DemReport, ExternalLoad};
use crate::fluid::FluidCore;
use crate::models::Loads;
use crate::operators::Pairs;
use crate::particles::{Kind, Particles, Vector};
use rayon::prelude::*;

/// Fluid load on one grain for the scene step.
#[derive(Debug, Clone, Copy)]
pub struct FluidLoad<const D: usize> {
    /// What the grain feels: the pressure force −V_g ∇p [N], the drag coefficient β [kg/s] and
    /// the Shepard fluid velocity ũ [m/s].
    pub load: ExternalLoad<D>,
    /// Σ_f V_f W_gf over the fluid neighbours (the Shepard denominator, reused to spread the
    /// reaction).
    pub support_sum: f64,
}

/// The fluid fields the coupling reads: rest density and viscosity per particle.
pub struct FluidFields<'a> {
    /// ρ0 per particle [kg/m³].
    pub rho0: &'a [f64],
    /// μ per particle [Pa s].
    pub mu: &'a [f64],
    /// Σ_b V_b W_ab on the full lattice (the support of an interior particle).
    pub lattice_sum: f64,
}

/// The fluid's load on grain `g` of diameter `d`, or `None` when less than 30 % of its support
/// holds fluid.
pub fn load_on<const D: usize>(
    g: usize,
    d: f64,
    parts: &Particles<D>,
    pairs: &Pairs<D>,
    fluid: &FluidFields,
) -> Option<FluidLoad<D>> {
    let kernel = pairs.kernel;
    let (mut wsum, mut p_mean, mut mu_mean, mut rho_mean) = (0.0, 0.0, 0.0, 0.0);
    let mut u_mean = Vector::<D>::zeros();
    pairs.for_each(g, |f, _, r| {
        if parts.kind[f] != Kind::Fluid {
            return;
        }
        let vw = parts.mass[f] / fluid.rho0[f] * kernel.w(r);
        wsum += vw;
        p_mean += vw * parts.p[f];
        mu_mean += vw * fluid.mu[f];
        rho_mean += vw * fluid.rho0[f];
        u_mean += parts.v[f] * vw;
    });
    let fraction = wsum / fluid.lattice_sum;
    if fraction < 0.3 {
        return None;
    }
    let (p_mean, mu, rho, u) = (
        p_mean / wsum,
        mu_mean / wsum,
        rho_mean / wsum,
        u_mean / wsum,
    );
    let fluid_volume =
        |f: usize| (parts.kind[f] == Kind::Fluid).then(|| parts.mass[f] / fluid.rho0[f]);
    let mut grad = Vector::<D>::zeros();
    pairs.for_each(g, |f, r_gf, r| {
        if let Some(vf) = fluid_volume(f) {
            grad += kernel.grad(&r_gf, r) * (vf * (parts.p[f] - p_mean));
        }
    });
    // Corrected for the cut support around the grain (C = L⁻ᵀ); uncorrected where L is singular.
    let l = crate::operators::gradient_moment(pairs, g, fluid_volume);
    let grad = l
        .transpose()
        .try_inverse()
        .map(|c| c * grad)
        .unwrap_or(grad);
    let volume = std::f64::consts::PI * d * d * d / 6.0;
    let slip = (u - parts.v[g]).norm();
    let re = if mu > 0.0 { rho * slip * d / mu } else { 0.0 };
    let beta =
        3.0 * std::f64::consts::PI * mu * d * (1.0 + 0.15 * re.powf(0.687)) * fraction.min(1.0);
    Some(FluidLoad {
        load: ExternalLoad {
            force: -grad * volume,
            beta,
            velocity: u,
        },
        support_sum: wsum,
    })
}

/// Spreads the reaction −`drag` of grain `g` over the fluid neighbours its `load` was read from,
/// as accelerations (weights V_f W_gf / Σ V_f W_gf, so the fluid takes exactly −drag).
pub fn spread_reaction<const D: usize>(
    g: usize,
    drag: Vector<D>,
    load: &FluidLoad<D>,
    parts: &Particles<D>,
    pairs: &Pairs<D>,
    fluid: &FluidFields,
    acceleration: &mut [Vector<D>],
) {
    let kernel = pairs.kernel;
    pairs.for_each(g, |f, _, r| {
        if parts.kind[f] == Kind::Fluid {
            let share = parts.mass[f] / fluid.rho0[f] * kernel.w(r) / load.support_sum;
            acceleration[f] -= drag * (share / parts.mass[f]);
        }
    });
}

/// One DEM step of grains in a fluid, both ways: the fluid's load on every grain the DEM moves
/// (read at the start of the step, [`load_on`]), the DEM's sub-steps under it, and the reaction
/// of the mean drag each grain took spread over its fluid neighbours as an acceleration in
/// `loads` (which the fluid's predictor reads). Returns the DEM's diagnostics.
pub fn step<const D: usize>(
    dem: &mut Dem<D>,
    fluid: &FluidCore<D>,
    parts: &mut Particles<D>,
    pairs: &Pairs<D>,
    dt: f64,
    loads: &mut Loads<D>,
) -> Result<DemReport, DemError> {
    let fields = FluidFields {
        rho0: &parts.fluid.rho0,
        mu: &parts.fluid.mu,
        lattice_sum: fluid.lattice_sum,
    };
    let on_grains: Vec<Option<FluidLoad<D>>> = (0..parts.len())
        .into_par_iter()
        .with_min_len(256)
        .map(|a| {
            if dem.moves(parts, a) {
                load_on(a, 2.0 * parts.dem.radius[a], parts, pairs, &fields)
            } else {
                None
            }
        })
        .collect();
    let external: Vec<Option<ExternalLoad<D>>> =
        on_grains.iter().map(|l| l.map(|l| l.load)).collect();
    let report = dem.step(parts, pairs, dt, Some(&external))?;
    let fields = FluidFields {
        rho0: &parts.fluid.rho0,
        mu: &parts.fluid.mu,
        lattice_sum: fluid.lattice_sum,
    };
    let mut reaction = vec![Vector::<D>::zeros(); parts.len()];
    for (g, drag) in dem.drag_reactions() {
        if let Some(load) = &on_grains[g] {
            spread_reaction(g, drag, load, parts, pairs, &fields, &mut reaction);
        }
    }
    loads.add_acceleration(&reaction);
    Ok(report)
}
