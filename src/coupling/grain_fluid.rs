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
//!
//! **Resolved grains** (`fluid.grains = "resolved"`, for d ≈ Δx, welding_scenes.md G8): the fluid
//! sees each grain as a moving boundary particle standing for its cell of the packing
//! ([`update_cells`]; PPE rows like a wall's, its mean velocity over the step in the viscous term
//! and wall contact, [`crate::particles::Particles::bounds_fluid`]),
//! and the grain feels the pressure on its wetted side in the pairwise symmetric form
//! F_g = −Σ_f V_g V_f (p_g + p_f) ∇_g W_gf / f (Monaghan 1992, eq. 3.3, in volumes; f the lattice
//! gradient factor, so a grain in a linear pressure field feels −V_g ∇p), from the pressures of the
//! last step (none in the first). No drag: the fluid cannot pass through the cell, and
//! its viscous pull on the grains is not exchanged.
//!
//! For the pressure the grains are obstacles at rest where they are (walls at rest in ∇·u*,
//! Neumann rows ∂p/∂n = ρ0 g·n); a grain that moves into the fluid is answered through the
//! density-error term and wall contact. With its velocity in ∇·u* instead (kinematic coupling),
//! this staggered explicit coupling is unstable for grains that push more fluid than they weigh
//! (the added-mass instability of partitioned fluid–structure schemes): a neutrally buoyant
//! 6 × 6 cluster in water blew up within 8 steps, within 100 with the grain's mean velocity over
//! the step, and an implicit added mass (m + m_a) a = F + m_a aⁿ (Banks, Henshaw & Schwendeman
//! 2014) held it only at m_a = 3 ρ V_g, a tuned constant. The price: no added mass and no form
//! drag on grains moving through a melt; a monolithic solve (grain velocities as unknowns of
//! the projection, Gissler et al. 2019) is what would give them.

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

/// Sets the cell each resolved grain stands for in the fluid's sums: the part of its support the
/// fluid and the fixed boundaries leave, shared by the grains there by number,
/// V_g = (S − Σ_b V_b W_gb) / Σ_g' W_gg' (b over fluid, wall, solid and driven particles with
/// their rest volumes, g' over the grains, g itself included; S = Σ_lattice V W, so a grain
/// lattice gets Δx^D): the partition of unity Σ_b V_b W_ab = S that the summation density
/// assumes (Quinlan, Basa & Lastiwka 2006), solved for the grains. In a powder it is the
/// inverse number density: a settled bed holds 1.17 grains per d³ (packing fraction 0.61),
/// which a fixed d³ cell per grain read as fluid compressed by 17 %; next to the melt it is what
/// the melt leaves, whatever its spacing. A no-op without resolved grains.
pub fn update_cells<const D: usize>(parts: &mut Particles<D>, pairs: &Pairs<D>, lattice_sum: f64) {
    if !parts.fluid.resolved_grains {
        return;
    }
    let cells: Vec<f64> = (0..parts.len())
        .into_par_iter()
        .with_min_len(512)
        .map(|g| {
            if parts.kind[g] != Kind::Grain {
                return 0.0;
            }
            let (mut grains, mut taken) = (pairs.kernel.w(0.0), 0.0);
            pairs.for_each(g, |b, _, r| {
                if parts.kind[b] == Kind::Grain {
                    grains += pairs.kernel.w(r);
                } else if crate::fluid::in_fluid_problem(parts, b) {
                    taken += parts.mass[b] / parts.fluid.rho0[b] * pairs.kernel.w(r);
                }
            });
            (lattice_sum - taken).max(0.0) / grains
        })
        .collect();
    parts.fluid.grain_cell = cells;
}

/// The fluid's pressure on resolved grain `g` (module doc), or `None` without fluid neighbours:
/// F_g = −Σ_f V_g V_f (p_g + p_f) ∇_g W_gf / f, V_g its cell ([`update_cells`]),
/// V_f = m_f/ρ0_f, f the lattice gradient factor of `fluid`.
pub fn resolved_load_on<const D: usize>(
    g: usize,
    parts: &Particles<D>,
    pairs: &Pairs<D>,
    fluid: &FluidCore<D>,
) -> Option<ExternalLoad<D>> {
    let v_g = parts.fluid_mass(g) / parts.fluid.rho0[g];
    let mut sum = Vector::<D>::zeros();
    let mut wet = false;
    pairs.for_each(g, |f, r_gf, r| {
        if parts.kind[f] == Kind::Fluid && r > 0.0 {
            let v_f = parts.mass[f] / parts.fluid.rho0[f];
            sum += pairs.kernel.grad(&r_gf, r) * (v_f * (parts.p[g] + parts.p[f]));
            wet = true;
        }
    });
    wet.then(|| ExternalLoad {
        force: -sum * (v_g / fluid.gradient_factor),
        beta: 0.0,
        velocity: parts.v[g],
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
/// `loads` (which the fluid's predictor reads). Resolved grains take [`resolved_load_on`]; the
/// fluid feels them as its boundaries, through the cells set here first ([`update_cells`]).
/// Returns the DEM's diagnostics.
pub fn step<const D: usize>(
    dem: &mut Dem<D>,
    fluid: &FluidCore<D>,
    parts: &mut Particles<D>,
    pairs: &Pairs<D>,
    dt: f64,
    loads: &mut Loads<D>,
) -> Result<DemReport, DemError> {
    if parts.fluid.resolved_grains {
        // The cells of this step's positions, for the DEM's loads and the fluid step after it.
        update_cells(parts, pairs, fluid.lattice_sum);
        let external: Vec<Option<ExternalLoad<D>>> = (0..parts.len())
            .into_par_iter()
            .with_min_len(256)
            .map(|a| {
                if dem.moves(parts, a) {
                    resolved_load_on(a, parts, pairs, fluid)
                } else {
                    None
                }
            })
            .collect();
        return dem.step(parts, pairs, dt, Some(&external));
    }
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
