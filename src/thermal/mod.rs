//! Implicit heat conduction with latent heat over SPH particles (methods.md §4).
//!
//! Energy equation per particle, in enthalpy form (Cleary & Monaghan 1999, eq. 8; Monaghan, Huppert
//! & Worster 2005):
//!
//! m_a dh_a/dt = F_a(T) = Σ_b G_ab (T_b − T_a) + boundary and source terms,
//! G_ab = 2 V_a V_b k̄_ab (−F_ab) / λ,   k̄_ab = 2 k_a k_b / (k_a + k_b) (harmonic mean),
//!
//! with F_ab = r_ab·∇W_ab / (r² + η²) the Brookshaw factor and λ its lattice moment
//! ([`crate::operators::lattice_laplacian_moment`]), which makes the operator exact for quadratic
//! fields on the initial lattice. G is symmetric, so pairs exchange heat antisymmetrically and the
//! interior conserves energy to round-off.
//!
//! Time: the θ-method, m_a (h^{n+1} − h^n)/Δt = θ F_a(T^{n+1}) + (1 − θ) F_a(Tⁿ) (θ = 1: backward
//! Euler, monotone for any Δt). The unknown is T; h(T) is linearised around the current iterate,
//! h ≈ h^k + C_a (T − T^k) with C_a = dh/dT (c_s, c_l, or a plateau capacity that pins a melting
//! particle to T_m), which gives a symmetric positive-definite system (the mass term m C/Δt on the
//! diagonal, strictly diagonally dominant) solved by the `solvers` crate. After each solve
//! h^{k+1} = h^k + C_a (T* − T^k) and T^{k+1} = T(h^{k+1}) (the source-update iteration of Voller &
//! Swaminathan 1991): a particle holds at T_m while it takes up its latent heat, then goes on.
//! Radiation εσ(T⁴ − T∞⁴) is linearised around T^k in the same iteration, and k(T) is re-evaluated
//! at each iterate. The iteration stops when the largest energy residual, as a temperature
//! |R_a| Δt / (m_a c_a) less the round-off floor of the pair sums (64 ε T_a Σ_b G_ab Δt/(m_a c_a)),
//! is below `nonlinear_tolerance`.
//!
//! Boundaries:
//! - a face `temperature` of a `box` body is imposed by antisymmetric mirror ghosts across the face
//!   plane: each particle b of the body near the plane has a ghost at its mirror image with
//!   T* = 2 T_w − T_b (and, at an edge of two such faces, a doubly mirrored ghost with T** = T_b).
//!   On a lattice whose faces lie half a spacing beyond the outer particles, the mirrors fall on
//!   lattice sites, the discrete operator is the full-lattice one applied to the odd extension, and
//!   the scheme keeps its second order up to the wall (fixed-temperature wall particles would put
//!   the boundary O(Δx) off and cost an order). The ghost pairs are symmetric (reflection is an
//!   isometry), so A stays symmetric; |off-diagonals| never exceed the diagonal, so it stays SPD.
//!   Two faces on the same axis do not see each other's ghosts: a body must be thicker than two
//!   kernel supports along an axis with two fixed faces.
//! - `flux`, `convection` and `emissivity` act on a body's *exposed* particles: those with no
//!   particle within the kernel support inside the cone of half-angle atan ½ around the face's
//!   outward normal; each has the face area V_a^{(D−1)/D}.
//! - a `fixed` body is a reservoir: its particles keep their initial temperature and exchange heat
//!   through G_ab.
//!
//! Grains (a scene with `[dem]`): a grain and a grain, wall or solid particle exchange heat through
//! their contact spot and the gas lens between them ([`crate::coupling::grain_heat`]); an
//! unresolved grain in a fluid (molten slag) at h = Nu k_f / d, Nu = 2 (a sphere in a still
//! liquid; Ranz & Marshall 1952 at Re → 0), H = 2π d k_f shared among its fluid neighbours with
//! weights V_f W_gf / Σ V_f W_gf; a resolved grain and a fluid particle, and any other pair, as
//! SPH particles. Grains take no mirror ghosts. States of a phase-change material: powder (solid, `conductivity`), melt (f_l > 0,
//! `liquid_conductivity`; with `[fluid]` a fully molten grain becomes a fluid particle) and, once a
//! particle has been fully molten, re-solidified material (`resolidified_conductivity`).
//!
//! Energy balance per step: ΔE = Σ m_a (h^{n+1} − h^n) against the heat Q that crossed the
//! boundaries (ghosts, reservoirs, faces) and the volume sources in the step, with the same θ
//! weighting; the interior pair sums cancel. The relative imbalance |ΔE − Q| / max(|ΔE|, |Q|, M/2),
//! M = Σ_a |m_a Δh_a| the heat moved between particles (so that a body that only redistributes its
//! heat reads its round-off, not 100 %), is in the diagnostics.

pub mod analytic;
pub mod enthalpy;
pub mod paths;
pub mod phase_state;
mod report;
pub mod spec;
mod state;
mod terms;

pub use phase_state::PhaseState;
pub use report::ThermalReport;
pub use spec::ThermalSpec;

use crate::kernel::Kernel;
use crate::operators::{self, Pairs};
use crate::particles::{Kind, Particles, ThermalColumns};
use crate::setup::{Setup, Shape};
use enthalpy::Phase;
use isph_solvers::LinearSolver;
use paths::PairPaths;
use rayon::prelude::*;
use spec::Face;
use sprs::CsMat;
use state::{initial_state, molten_at_start};
use std::time::Instant;
use terms::{FaceLoad, Plane, Surface, Term};

pub use crate::models::STEFAN_BOLTZMANN;

/// Why a thermal step failed.
#[derive(Debug, thiserror::Error)]
pub enum ThermalError {
    /// The linear solve failed.
    #[error("thermal solve failed at nonlinear iteration {iteration}: {source}")]
    Solver {
        /// Nonlinear iteration (1-based).
        iteration: usize,
        /// Solver error.
        #[source]
        source: isph_solvers::SolveError,
    },
}

/// The thermal module: the enthalpy step of the particles that have thermal properties (their
/// state is [`crate::particles::ThermalColumns`]).
pub struct Thermal<const D: usize> {
    spec: ThermalSpec,
    /// Phase model per scene material (None: no thermal properties).
    phases: Vec<Option<Phase>>,
    planes: Vec<Plane>,
    surfaces: Vec<Surface>,
    solver: Box<dyn LinearSolver>,
    /// The Jacobian's storage, kept between assemblies.
    assembly: crate::linalg::CsrAssembly,
    laplacian_factor: f64,
    /// Per scene material: a fully molten particle becomes fluid ([`spec::MeltsTo`]).
    melts_to_fluid: Vec<bool>,
    /// Per scene material: the kind a melt takes when solid again ([`spec::SolidifiesTo`]).
    solidifies_to: Vec<Kind>,
    /// Heat paths another model supplies for some pairs (the grain contacts of
    /// [`crate::coupling::grain_heat`] when the scene has `[dem]`).
    pair_paths: Option<Box<dyn PairPaths<D>>>,
    dx: f64,
    /// Scene steps and time since the last solve ([`Thermal::due`]).
    pending: (usize, f64),
}

/// The nonlinear residuals R_a of one iterate, the heat rates (total, across the boundaries), the
/// largest residual as a temperature [K], and the conductivities of that iterate.
type Residual = (Vec<f64>, Vec<(f64, f64)>, f64, Vec<f64>);

/// Heat that crossed the boundaries of one step, split by sign [J (per metre in 2-D)].
#[derive(Debug, Clone, Copy, Default)]
struct Heat {
    gained: f64,
    lost: f64,
}

impl<const D: usize> Thermal<D> {
    /// Builds the module from a validated scene's setup and fills the particles' thermal state;
    /// `with_fluid`: the scene has a fluid for fully molten particles to become (`change_kind`).
    pub fn new(
        spec: ThermalSpec,
        setup: &Setup,
        parts: &mut Particles<D>,
        kernel: &Kernel<D>,
        with_fluid: bool,
    ) -> Self {
        let phases: Vec<Option<Phase>> = (0..setup.materials.len())
            .map(|m| spec.material(setup.materials, m).map(|t| t.phase()))
            .collect();
        let n = parts.len();
        let mut active = vec![false; n];
        let mut fixed = vec![false; n];
        let mut power = vec![0.0; n];
        let mut h = vec![f64::NAN; n];
        let mut temperature = vec![f64::NAN; n];
        for a in 0..n {
            if let Some(state) = initial_state(&spec, &phases, setup, parts, a, None) {
                active[a] = true;
                (fixed[a], power[a], h[a], temperature[a]) = state;
            }
        }
        let body_of = |name: &str| {
            setup
                .bodies
                .iter()
                .position(|b| b.name == name)
                .unwrap_or(0)
        };
        let mut planes = Vec::new();
        let mut surfaces = Vec::new();
        for c in &spec.boundaries {
            let bi = body_of(&c.body);
            for f in &c.faces {
                let Some(face) = Face::parse(f, D) else {
                    continue;
                };
                match (c.temperature, &setup.bodies[bi].shape) {
                    (Some(t), Shape::Box { min, max }) => planes.push(Plane {
                        body: bi as u16,
                        axis: face.axis,
                        at: if face.side < 0 {
                            min[face.axis]
                        } else {
                            max[face.axis]
                        },
                        side: face.side as f64,
                        temperature: t,
                    }),
                    _ => surfaces.push(Surface {
                        body: bi as u16,
                        face,
                        flux: c.flux,
                        convection: c.convection,
                        emissivity: c.emissivity,
                    }),
                }
            }
        }
        let solver = spec
            .solver
            .build(spec.tolerance, spec.max_iterations.unwrap_or(10_000));
        let molten_once = (0..n)
            .map(|a| {
                active[a]
                    && molten_at_start(phases[parts.material[a] as usize].as_ref(), fixed[a], h[a])
            })
            .collect();
        parts.thermal = ThermalColumns {
            active,
            fixed,
            power,
            enthalpy: h,
            temperature,
            molten_once,
        };
        Thermal {
            melts_to_fluid: (0..setup.materials.len())
                .map(|m| {
                    spec.material(setup.materials, m)
                        .is_some_and(|t| spec.melts_to_fluid(t, with_fluid))
                })
                .collect(),
            solidifies_to: (0..setup.materials.len())
                .map(|m| {
                    spec.material(setup.materials, m)
                        .map_or(Kind::Solid, |t| t.solidifies_to.kind())
                })
                .collect(),
            spec,
            phases,
            planes,
            surfaces,
            solver,
            assembly: crate::linalg::CsrAssembly::default(),
            laplacian_factor: operators::lattice_laplacian_moment(kernel, setup.dx),
            dx: setup.dx,
            pair_paths: None,
            pending: (0, 0.0),
        }
    }

    /// Lets `paths` set the conduction of the pairs it claims ([`PairPaths`]).
    pub fn use_pair_paths(&mut self, paths: Box<dyn PairPaths<D>>) {
        self.pair_paths = Some(paths);
    }

    /// The phase model of particle `a` (active particles only).
    fn phase(&self, parts: &Particles<D>, a: usize) -> &Phase {
        self.phases[parts.material[a] as usize]
            .as_ref()
            .expect("active particles have a phase")
    }

    /// Liquid fraction per particle (NaN where inactive).
    pub fn liquid_fraction(&self, parts: &Particles<D>) -> Vec<f64> {
        (0..parts.len())
            .map(|a| {
                if parts.thermal.active[a] {
                    self.phase(parts, a)
                        .liquid_fraction(parts.thermal.enthalpy[a])
                } else {
                    f64::NAN
                }
            })
            .collect()
    }

    /// Stored enthalpy Σ m_a h_a of the non-reservoir particles [J (per metre in 2-D)].
    pub fn stored_energy(&self, parts: &Particles<D>) -> f64 {
        (0..parts.len())
            .filter(|&a| parts.thermal.active[a] && !parts.thermal.fixed[a])
            .map(|a| parts.mass[a] * parts.thermal.enthalpy[a])
            .sum()
    }

    /// The solver's label, e.g. `cholesky`.
    pub fn solver_name(&self) -> String {
        self.solver.name()
    }

    /// Conductivity of every active particle at temperatures `t`, in the state (liquid fraction,
    /// molten once) the particles start the step in. Within the step it follows T only: a jump at
    /// the melting point (κ × 3 for a molten flux without latent heat, a step in h) taken at each
    /// Newton iterate kept the loop cycling between the two states (tests/phase_rules.rs).
    fn conductivities(&self, parts: &Particles<D>, t: &[f64]) -> Vec<f64> {
        let h = &parts.thermal.enthalpy;
        (0..parts.len())
            .map(|a| {
                if parts.thermal.active[a] {
                    let ph = self.phase(parts, a);
                    ph.conductivity_of(t[a], ph.liquid_fraction(h[a]), parts.thermal.molten_once[a])
                } else {
                    0.0
                }
            })
            .collect()
    }

    /// Heat rate into particle `a` at temperatures `t` with conductivities `k`: (total, the part
    /// across the boundaries and from sources).
    fn heat_rate(
        &self,
        a: usize,
        terms: &[Term],
        load: &FaceLoad,
        t: &[f64],
        k: &[f64],
        source: f64,
    ) -> (f64, f64) {
        let (mut total, mut boundary) = (0.0, 0.0);
        for term in terms {
            let b = term.b as usize;
            let g = term.conductance(k[a], k[b]);
            let q = g * (term.sigma * t[b] + term.c - t[a]);
            total += q;
            if term.boundary {
                boundary += q;
            }
        }
        let faces = load.rate(t[a]) + source;
        (total + faces, boundary + faces)
    }

    /// One implicit step of length `dt` over the step's pairs with the heat sources' loads `heat`
    /// (per particle, or empty); updates enthalpy, temperature and, where melting changes them,
    /// particle kinds. Returns the step's diagnostics.
    pub fn step(
        &mut self,
        parts: &mut Particles<D>,
        pairs: &Pairs<D>,
        heat: &[crate::models::HeatLoad],
        dt: f64,
    ) -> Result<ThermalReport, ThermalError> {
        let t_start = Instant::now();
        let n = parts.len();
        let theta = self.spec.theta;
        // Rest volumes m/ρ0 for fluid particles, as the fluid's own operators use: the summation
        // density of a free-surface row is cut (0.6–0.8 ρ0), and m/ρ made its pairs conduct up to
        // (ρ0/ρ)² ≈ 2× faster than the same particles as a solid.
        let volume: Vec<f64> = (0..n)
            .map(|a| match parts.fluid.rho0.get(a) {
                Some(rho0) if parts.kind[a] == Kind::Fluid => parts.mass[a] / rho0,
                _ => parts.volume(a),
            })
            .collect();
        let (terms, loads) = self.terms(parts, pairs, &volume, heat);
        let unknowns: Vec<usize> = (0..n)
            .filter(|&a| parts.thermal.active[a] && !parts.thermal.fixed[a])
            .collect();
        let mut slot = vec![usize::MAX; n];
        for (i, &a) in unknowns.iter().enumerate() {
            slot[a] = i;
        }
        let h_old = parts.thermal.enthalpy.clone();
        let t_old = parts.thermal.temperature.clone();
        let k_old = self.conductivities(parts, &t_old);
        // (1 − θ) F(Tⁿ): heat rate at the old state, total and across the boundaries.
        let old_rate: Vec<(f64, f64)> = (0..n)
            .into_par_iter()
            .with_min_len(256)
            .map(|a| {
                if slot[a] == usize::MAX {
                    (0.0, 0.0)
                } else {
                    self.heat_rate(
                        a,
                        &terms[a],
                        &loads[a],
                        &t_old,
                        &k_old,
                        parts.thermal.power[a] * volume[a],
                    )
                }
            })
            .collect();
        let t_terms = t_start.elapsed().as_secs_f64();
        // The solver is taken out for the loop (the residual closure borrows `self`) and put back.
        let mut solver =
            std::mem::replace(&mut self.solver, Box::new(isph_solvers::Cholesky::new()));
        let mut assembly = std::mem::take(&mut self.assembly);
        let (mut h, mut t) = (h_old.clone(), t_old.clone());
        // Nonlinear residual R_a = m (h − hⁿ)/Δt − θ F(T) − (1 − θ) F(Tⁿ), with the heat rates at
        // (h, T) and the largest residual as a temperature [K].
        // Returns the residuals, the heat rates, the largest residual and the conductivities at
        // T (in the step start's state), which the next iteration's Jacobian uses.
        let residual = |h: &[f64], t: &[f64]| -> Residual {
            let k = self.conductivities(parts, t);
            let rows: Vec<(f64, (f64, f64), f64)> = unknowns
                .par_iter()
                .with_min_len(256)
                .map(|&a| {
                    let source = parts.thermal.power[a] * volume[a];
                    let rate = self.heat_rate(a, &terms[a], &loads[a], t, &k, source);
                    let r = parts.mass[a] * (h[a] - h_old[a]) / dt
                        - theta * rate.0
                        - (1.0 - theta) * old_rate[a].0;
                    // As a temperature, |R_a| Δt / (m c), less the round-off floor of the pair sums,
                    // 2 ε T_a Σ_b G_ab Δt / (m c): T itself is known to ε T, and G multiplies that
                    // (it grows with the mesh Fourier number α Δt/Δx²: 1.2e-6 K measured at k = 1e8
                    // on a 2-mm lattice, where the formula gives 1.4e-6).
                    let c = self.phase(parts, a).sensible_capacity(h[a]);
                    let pair_sum: f64 = terms[a]
                        .iter()
                        .map(|term| term.conductance(k[a], k[term.b as usize]))
                        .sum();
                    let scale = dt / (parts.mass[a] * c);
                    let floor = 2.0 * f64::EPSILON * t[a].abs() * pair_sum * scale;
                    (r, rate, (r.abs() * scale - floor).max(0.0))
                })
                .collect();
            // The per-particle measure cannot see a coherent error below the floor (a radiating
            // body's linearisation error is spread over all its particles); the mean residual
            // |Σ R_a| / Σ m_a c_a/Δt, where round-off averages out, can.
            let capacity: f64 = unknowns
                .iter()
                .map(|&a| parts.mass[a] * self.phase(parts, a).sensible_capacity(h[a]) / dt)
                .sum();
            let mean =
                rows.iter().map(|r| r.0).sum::<f64>().abs() / capacity.max(f64::MIN_POSITIVE);
            let worst = rows.iter().map(|r| r.2).fold(mean, f64::max);
            let (r, rate): (Vec<f64>, Vec<(f64, f64)>) =
                rows.into_iter().map(|r| (r.0, r.1)).unzip();
            (r, rate, worst, k)
        };
        let (mut r, mut rates, mut residual_t, mut k) = residual(&h, &t);
        let mut failure = None;
        let mut d = vec![0.0; unknowns.len()];
        let (mut t_assemble, mut t_solve) = (0.0, 0.0);
        let mut linear_iterations = 0usize;
        let mut iterations = 0;
        let mut last_stats = isph_solvers::SolveStats::default();
        while iterations < self.spec.nonlinear_iterations
            && (iterations == 0 || residual_t > self.spec.nonlinear_tolerance)
        {
            iterations += 1;
            let ta = Instant::now();
            let a_mat = self.assemble(
                parts,
                &unknowns,
                &slot,
                &terms,
                &loads,
                (&h, &t, &k),
                dt,
                &mut assembly,
            );
            // Newton in increment form, A d = −R: the right-hand side is the residual itself, so
            // round-off scales with the correction, not with m C T / Δt (C = L/δ on the plateau
            // would amplify it 10⁵-fold).
            let rhs: Vec<f64> = r.iter().map(|v| -v).collect();
            t_assemble += ta.elapsed().as_secs_f64();
            let ts = Instant::now();
            d.iter_mut().for_each(|v| *v = 0.0);
            let stats = match solver.solve(&a_mat, &rhs, &mut d) {
                Ok(s) => s,
                Err(source) => {
                    failure = Some(ThermalError::Solver {
                        iteration: iterations,
                        source,
                    });
                    break;
                }
            };
            t_solve += ts.elapsed().as_secs_f64();
            assembly.recycle(a_mat);
            linear_iterations += stats.iterations;
            last_stats = stats;
            // Source update: h^{k+1} = h^k + C d, T^{k+1} = T(h^{k+1}).
            for (i, &a) in unknowns.iter().enumerate() {
                let ph = self.phase(parts, a);
                h[a] += ph.capacity(h[a]) * d[i];
                t[a] = ph.temperature(h[a]);
            }
            (r, rates, residual_t, k) = residual(&h, &t);
        }
        self.solver = solver;
        self.assembly = assembly;
        if let Some(e) = failure {
            return Err(e);
        }
        let mut new_rate = vec![(0.0, 0.0); n];
        for (i, &a) in unknowns.iter().enumerate() {
            new_rate[a] = rates[i];
        }
        let converged = residual_t <= self.spec.nonlinear_tolerance;
        // Energy balance: ΔE against the heat across the boundaries and from sources.
        let (mut stored, mut moved) = (0.0, 0.0);
        let mut heat = Heat::default();
        for &a in &unknowns {
            let change = parts.mass[a] * (h[a] - h_old[a]);
            stored += change;
            moved += change.abs();
            let q = dt * (theta * new_rate[a].1 + (1.0 - theta) * old_rate[a].1);
            if q >= 0.0 {
                heat.gained += q;
            } else {
                heat.lost -= q;
            }
        }
        let net = heat.gained - heat.lost;
        // Relative to the heat moved as well: a body that only redistributes its heat has
        // ΔE = Q = 0 but for round-off, which would otherwise read as a 100 % imbalance.
        let scale = stored
            .abs()
            .max(net.abs())
            .max(0.5 * moved)
            .max(f64::MIN_POSITIVE);
        let imbalance = (stored - net) / scale;
        parts.thermal.enthalpy = h;
        parts.thermal.temperature = t;
        let (melted, solidified) = self.update_kinds(parts);
        let (t_min, t_max) = unknowns
            .iter()
            .map(|&a| parts.thermal.temperature[a])
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            });
        let fl = self.liquid_fraction(parts);
        let liquid: f64 = unknowns.iter().map(|&a| fl[a] * volume[a]).sum();
        Ok(ThermalReport {
            thermal_solver: self.solver.name(),
            thermal_unknowns: unknowns.len(),
            thermal_nonlinear_iterations: iterations,
            thermal_converged: converged,
            thermal_residual_K: residual_t,
            thermal_linear_iterations: linear_iterations,
            thermal_linear_residual: last_stats.residual,
            thermal_reused_symbolic: last_stats.reused_symbolic,
            thermal_reused_factor: last_stats.reused_factor,
            thermal_heat_in: heat.gained,
            thermal_heat_out: heat.lost,
            thermal_stored_change: stored,
            thermal_energy_balance: imbalance,
            thermal_t_min: t_min,
            thermal_t_max: t_max,
            thermal_liquid_volume: liquid,
            thermal_melted: melted,
            thermal_molten_once: parts.thermal.molten_once.iter().filter(|&&m| m).count(),
            thermal_solidified: solidified,
            wall_thermal_terms_s: t_terms,
            wall_thermal_assemble_s: t_assemble,
            wall_thermal_solve_s: t_solve,
            wall_thermal_s: t_start.elapsed().as_secs_f64(),
        })
    }

    /// The Jacobian of one nonlinear iteration (rows: the unknown particles), symmetric positive
    /// definite: m C/Δt + θ Σ G on the diagonal, −θ σ G off it, plus the linearised face terms;
    /// `(h, t, k)` the iterate's enthalpy, temperature and conductivity.
    #[allow(clippy::too_many_arguments)]
    fn assemble(
        &self,
        parts: &Particles<D>,
        unknowns: &[usize],
        slot: &[usize],
        terms: &[Vec<Term>],
        loads: &[FaceLoad],
        (h, t, k): (&[f64], &[f64], &[f64]),
        dt: f64,
        assembly: &mut crate::linalg::CsrAssembly,
    ) -> CsMat<f64> {
        let theta = self.spec.theta;
        let rows = assembly.rows(unknowns.len(), |i, entries| {
            let a = unknowns[i];
            let c = self.phase(parts, a).capacity(h[a]);
            let mut diag = parts.mass[a] / dt * c;
            for term in &terms[a] {
                let b = term.b as usize;
                let g = theta * term.conductance(k[a], k[b]);
                diag += g;
                if b == a {
                    diag -= g * term.sigma;
                } else if slot[b] != usize::MAX {
                    entries.push((slot[b], -g * term.sigma));
                }
            }
            let load = &loads[a];
            // d/dT of −[hA(T∞ − T) + εσA(T∞⁴ − T⁴)] at T_k: radiation linearised about T_k.
            diag += theta * (load.convection + 4.0 * load.radiation * t[a].powi(3));
            entries.push((slot[a], diag));
            0.0
        });
        rows.into_matrix().0
    }
}
