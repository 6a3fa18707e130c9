//! The `[fluid]` table: the pressure scheme and its options, the free surface, shifting. Options
//! that belong to one scheme are checked by that scheme ([`super::scheme::validate_options`]).

pub use crate::linalg::SolverKind;
use crate::setup::SceneError;
use serde::{Deserialize, Serialize};

/// Pressure scheme.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum SchemeKind {
    /// ISPH projection with a sparse pressure Poisson equation.
    #[default]
    Ppe,
    /// Explicit density-homogenising pressure iteration (matrix-free).
    Homogenise,
    /// Weakly compressible SPH (Tait equation of state, δ-SPH).
    Wcsph,
}

impl SchemeKind {
    /// Every scheme, in the order studies run them.
    pub const ALL: [SchemeKind; 3] = [SchemeKind::Ppe, SchemeKind::Homogenise, SchemeKind::Wcsph];

    /// The scheme called `name` (as in scene files).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    /// Name as written in scene files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            SchemeKind::Ppe => "ppe",
            SchemeKind::Homogenise => "homogenise",
            SchemeKind::Wcsph => "wcsph",
        }
    }
}

/// Source term of the pressure Poisson equation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum SourceKind {
    /// ∇²p = (ρ0/Δt) ∇·u* (Cummins & Rudman 1999): α = 0.
    DivergenceFree,
    /// (ρ0 − ρ*)/Δt² with ρ* = ρ − Δt ρ0 ∇·u* (Shao & Lo 2003, linearised): α = 1.
    DensityInvariant,
    /// (ρ0/Δt) ∇·u* + α (ρ0 − ρ)/Δt² (Asai et al. 2012), α from `alpha`.
    #[default]
    Mixed,
}

/// Discrete pressure gradient of the corrector.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum GradientKind {
    /// Kernel-corrected difference form (Bonet & Lok 1999), exact for linear fields: still water
    /// stays still, at walls and at the free surface.
    #[default]
    Corrected,
    /// Symmetric, momentum-conserving form (Monaghan 1992), repulsive under positive pressure; on a
    /// square lattice under hydrostatic compression its zeroth-order term drives a slow pairing mode.
    Symmetric,
}

/// Velocity scale of the particle shift.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ShiftingVelocity {
    /// The particle's own speed |u_a| (Lind et al. 2012).
    #[default]
    Particle,
    /// The largest fluid speed (Xu et al. 2009).
    Max,
}

/// How the fluid meets grains.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum GrainCoupling {
    /// Grains smaller than the spacing: the fluid does not see their volume; they feel buoyancy
    /// and drag, the fluid the drag's reaction ([`crate::coupling::grain_fluid`]).
    #[default]
    Unresolved,
    /// Grains about the spacing (d ≈ Δx): moving boundary particles of the fluid, each standing
    /// for its share of the space the packing fills, with PPE rows like walls and the fluid's
    /// pressure force on them.
    Resolved,
}

fn default_tolerance() -> f64 {
    1e-8
}
fn default_density_tolerance() -> f64 {
    1e-4
}
fn default_relaxation() -> f64 {
    0.65
}
fn default_density_diffusion() -> f64 {
    0.1
}
fn default_alpha() -> f64 {
    0.02
}
fn default_true() -> bool {
    true
}
fn default_shifting_coefficient() -> f64 {
    2.0
}

/// The `[fluid]` table.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FluidSpec {
    /// Pressure scheme.
    #[serde(default)]
    pub scheme: SchemeKind,
    /// PPE solver.
    #[serde(default)]
    pub solver: SolverKind,
    /// Relative residual tolerance of the iterative PPE solvers.
    #[serde(default = "default_tolerance")]
    pub tolerance: f64,
    /// Iteration cap of the pressure solve: PCG (default 10000) or the homogenising loop (default 100).
    #[serde(default)]
    pub max_iterations: Option<usize>,
    /// `homogenise`: the loop stops when the mean density error of the predicted state is below this
    /// (default 1e-4: at the 1e-3 of graphics codes still water stirs at 0.3 √(gH) within 0.5 s,
    /// because each step may leave that much compression, i.e. a velocity error of 1e-3 Δx/Δt).
    #[serde(default = "default_density_tolerance")]
    pub density_tolerance: f64,
    /// `homogenise`: … and the largest is below this (default 10 × `density_tolerance`).
    #[serde(default)]
    pub density_tolerance_max: Option<f64>,
    /// `homogenise`: relaxation ω of the pressure update as a fraction of the relaxed Jacobi
    /// iteration's stability limit on the ideal lattice, in (0, 1) (default 0.65: ω = 0.5 in 2-D).
    #[serde(default = "default_relaxation")]
    pub relaxation: f64,
    /// `wcsph`: speed of sound c0 [m/s] (default 10 × the scene's reference speed, Mach 0.1).
    #[serde(default)]
    pub sound_speed: Option<f64>,
    /// `wcsph`: δ of the δ-SPH density diffusion (Molteni & Colagrossi 2009), in [0, 1].
    #[serde(default = "default_density_diffusion")]
    pub density_diffusion: f64,
    /// PPE source term.
    #[serde(default)]
    pub source: SourceKind,
    /// Weight α of the density-error term for `source = "mixed"`, in [0, 1].
    #[serde(default = "default_alpha")]
    pub alpha: f64,
    /// Detect a free surface (p = 0 there). Off for flows that fill a closed or periodic box, where
    /// a strongly stretched lattice (the stagnation points of a vortex) can pass for a surface.
    #[serde(default = "default_true")]
    pub free_surface: bool,
    /// Free surface where ∇·r falls below this fraction of its interior value (default 0.75 in 2-D,
    /// 0.8 in 3-D: Lee et al. 2008's 1.5 and 2.4).
    #[serde(default)]
    pub free_surface_threshold: Option<f64>,
    /// Pressure gradient of the corrector.
    #[serde(default)]
    pub pressure_gradient: GradientKind,
    /// Artificial viscosity coefficient α (Monaghan 1992), in [0, 1]; 0 turns it off. The velocity
    /// scale is the reference speed (`ppe`, `homogenise`; default 0) or the sound speed (`wcsph`;
    /// default 0.02).
    #[serde(default)]
    pub artificial_viscosity: Option<f64>,
    /// Fickian particle shifting (Lind et al. 2012).
    #[serde(default = "default_true")]
    pub shifting: bool,
    /// Shifting coefficient A in δr = −A h |u| Δt ∇C, in [0, 10].
    #[serde(default = "default_shifting_coefficient")]
    pub shifting_coefficient: f64,
    /// Velocity in the shift's scale A h u Δt: `particle` (|u_a|, Lind et al. 2012) or `max` (the
    /// largest fluid speed, as Xu et al. 2009): a stagnation point of a vortex flow has |u_a| → 0
    /// but stretches the lattice fastest.
    #[serde(default)]
    pub shifting_velocity: ShiftingVelocity,
    /// Stop the run when a fluid speed exceeds this [m/s] (default 20 × the reference speed).
    #[serde(default)]
    pub velocity_bound: Option<f64>,
    /// How grains meet the fluid: `unresolved` (default) or `resolved`.
    #[serde(default)]
    pub grains: GrainCoupling,
    /// Surface tension on the free surface (`ppe` only): `{ coefficient = γ }` [N/m]
    /// ([`super::capillary`]).
    #[serde(default)]
    pub surface_tension: Option<super::capillary::SurfaceTensionSpec>,
}

impl FluidSpec {
    /// Checks every value of the table: the options all schemes share here, each scheme's own in
    /// that scheme (so a scene can be compared under every scheme, its options stay valid for all).
    pub fn validate(&self) -> Result<(), SceneError> {
        if self.max_iterations == Some(0) {
            return Err(SceneError::invalid(
                "fluid.max_iterations",
                0,
                "must be ≥ 1",
            ));
        }
        if let Some(a) = self.artificial_viscosity
            && !(0.0..=1.0).contains(&a)
        {
            return Err(SceneError::invalid(
                "fluid.artificial_viscosity",
                a,
                "must be in [0, 1]",
            ));
        }
        if let Some(t) = self.free_surface_threshold
            && !(t > 0.0 && t < 1.0)
        {
            return Err(SceneError::invalid(
                "fluid.free_surface_threshold",
                t,
                "must be in (0, 1)",
            ));
        }
        if !(0.0..=10.0).contains(&self.shifting_coefficient) {
            return Err(SceneError::invalid(
                "fluid.shifting_coefficient",
                self.shifting_coefficient,
                "must be in [0, 10]",
            ));
        }
        if let Some(v) = self.velocity_bound
            && !(v > 0.0 && v.is_finite())
        {
            return Err(SceneError::invalid(
                "fluid.velocity_bound",
                v,
                "must be > 0 and finite",
            ));
        }
        if let Some(st) = self.surface_tension {
            if !(st.coefficient > 0.0 && st.coefficient.is_finite()) {
                return Err(SceneError::invalid(
                    "fluid.surface_tension.coefficient",
                    st.coefficient,
                    "must be > 0 and finite",
                ));
            }
            // The explicit schemes have no Dirichlet surface to carry the Young–Laplace pressure.
            if self.scheme != SchemeKind::Ppe {
                return Err(SceneError::invalid(
                    "fluid.surface_tension",
                    self.scheme.name(),
                    "acts through the projection's free-surface condition: needs scheme = \"ppe\"",
                ));
            }
            if !self.free_surface {
                return Err(SceneError::invalid(
                    "fluid.surface_tension",
                    "free_surface = false",
                    "needs the free surface",
                ));
            }
        }
        super::scheme::validate_options(self)
    }
}
