//! Particle state as a structure of arrays, one code for 2-D and 3-D (const generic `D`).
//!
//! A particle's *kind* says which physics moves it; it is data on the particle and may change during a
//! run (melting, solidification), so all particles live in one set and each module iterates over the
//! kinds it owns.

use crate::state::{StateError, StateReader, StateWriter};
use nalgebra::SVector;
use serde::{Deserialize, Serialize};

/// What moves a particle (DESIGN.md, "Particle kinds and phase change").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[repr(u8)]
pub enum Kind {
    /// Moved by the pressure scheme (water, molten metal, molten flux).
    Fluid = 0,
    /// Fixed or prescribed; takes part in the pressure solve as a wall (base metal below melting).
    Solid = 1,
    /// Fixed boundary and dummy layers (tank walls).
    Wall = 2,
    /// Moved by DEM (flux powder).
    Grain = 3,
    /// Moved by a prescribed velocity (welding wire).
    Driven = 4,
    /// Taken out of the run: a lone fluid particle (spray) that left the domain. It keeps its id,
    /// has no mass and takes part in nothing; never written in a scene.
    #[serde(skip)]
    Removed = 5,
}

impl Kind {
    /// All kinds, in code order.
    pub const ALL: [Kind; 6] = [
        Kind::Fluid,
        Kind::Solid,
        Kind::Wall,
        Kind::Grain,
        Kind::Driven,
        Kind::Removed,
    ];

    /// Name as written in scene files.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Fluid => "fluid",
            Kind::Solid => "solid",
            Kind::Wall => "wall",
            Kind::Grain => "grain",
            Kind::Driven => "driven",
            Kind::Removed => "removed",
        }
    }

    /// True for kinds that no physics moves (walls, solids, and driven bodies, which move only
    /// by their prescribed motion): boundaries to the fluid and fixed-mass partners to grains.
    pub fn is_boundary(self) -> bool {
        matches!(self, Kind::Wall | Kind::Solid | Kind::Driven)
    }
}

/// Vector type of a `D`-dimensional particle quantity.
pub type Vector<const D: usize> = SVector<f64, D>;

/// The fluid module's per-particle state (empty without `[fluid]`).
#[derive(Debug, Clone, Default)]
pub struct FluidColumns {
    /// Rest density ρ0 of the particle's material [kg/m³].
    pub rho0: Vec<f64>,
    /// Dynamic viscosity μ of the particle's material [Pa s].
    pub mu: Vec<f64>,
    /// Free-surface flag of the last step.
    pub surface: Vec<bool>,
    /// Grains are moving boundary particles of the fluid (`fluid.grains = "resolved"`).
    pub resolved_grains: bool,
    /// Per particle, the volume of the cell a resolved grain stands for in the fluid's sums [m^D]
    /// (`crate::coupling::grain_fluid::update_cells`, at the start of each coupled DEM step;
    /// derived from the positions, not state). Empty without resolved grains.
    pub grain_cell: Vec<f64>,
}

/// The DEM's per-particle state (empty without `[dem]`).
#[derive(Debug, Clone, Default)]
pub struct DemColumns {
    /// Contact radius [m]: d/2 for grains, Δx/2 for walls, solids and driven bodies, 0 for the rest.
    pub radius: Vec<f64>,
    /// Moment of inertia of a grain [kg m²].
    pub inertia: Vec<f64>,
    /// Angular velocity [rad/s] (three components in 2-D too: discs turn about z).
    pub omega: Vec<SVector<f64, 3>>,
    /// Consecutive scene steps a grain has been calm ([`crate::dem::SleepSpec`]): at
    /// `sleep.steps` it sleeps until something wakes it (0 for every particle without sleep).
    pub calm: Vec<u32>,
}

/// The thermal module's per-particle state (empty without `[thermal]`).
#[derive(Debug, Clone, Default)]
pub struct ThermalColumns {
    /// The particle is in the thermal system (its material has a thermal entry).
    pub active: Vec<bool>,
    /// Reservoir particle (fixed temperature).
    pub fixed: Vec<bool>,
    /// Volumetric heat source [W/m³].
    pub power: Vec<f64>,
    /// Specific enthalpy [J/kg] (NaN where inactive).
    pub enthalpy: Vec<f64>,
    /// Temperature [K] (NaN where inactive).
    pub temperature: Vec<f64>,
    /// Fully molten (f_l = 1) at some step: solid again, it is re-solidified slag.
    pub molten_once: Vec<bool>,
}

/// Particle arrays. Index `i` is the particle id for the whole run (particles are never reordered).
/// The physics modules keep their per-particle state here too ([`FluidColumns`], [`DemColumns`],
/// [`ThermalColumns`], filled when a module is set up), so that a copy, an appended particle or a
/// checkpoint covers every module in one place.
#[derive(Debug, Clone, Default)]
pub struct Particles<const D: usize> {
    /// Positions [m].
    pub x: Vec<Vector<D>>,
    /// Velocities [m/s].
    pub v: Vec<Vector<D>>,
    /// Masses [kg].
    pub mass: Vec<f64>,
    /// Densities [kg/m³].
    pub rho: Vec<f64>,
    /// Pressures [Pa].
    pub p: Vec<f64>,
    /// Kind per particle.
    pub kind: Vec<Kind>,
    /// Index into the scene's materials.
    pub material: Vec<u16>,
    /// Index into the scene's bodies (the body that created the particle).
    pub body: Vec<u16>,
    /// The fluid module's state.
    pub fluid: FluidColumns,
    /// The DEM's state.
    pub dem: DemColumns,
    /// The thermal module's state.
    pub thermal: ThermalColumns,
}

/// Bytes of the core arrays per particle in `dim` dimensions: position and velocity, mass,
/// density and pressure, kind (1), material and body (2 each).
pub fn bytes_in(dim: usize) -> usize {
    2 * dim * 8 + 3 * 8 + 1 + 2 + 2
}

impl<const D: usize> Particles<D> {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// True when there are no particles.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Particle `a` bounds the fluid: a wall, solid or driven body, or a grain when grains are
    /// resolved ([`FluidColumns::resolved_grains`]).
    #[inline]
    pub fn bounds_fluid(&self, a: usize) -> bool {
        self.kind[a].is_boundary() || self.is_resolved_grain(a)
    }

    /// Particle `a` is a fluid boundary that moves: a driven body (its velocity enters the fluid's
    /// ∇·u*, viscosity and wall contact) or a resolved grain (viscosity and wall contact only: for
    /// the pressure it is at rest, [`crate::coupling::grain_fluid`]).
    #[inline]
    pub fn moving_boundary(&self, a: usize) -> bool {
        self.kind[a] == Kind::Driven || self.is_resolved_grain(a)
    }

    #[inline]
    fn is_resolved_grain(&self, a: usize) -> bool {
        self.fluid.resolved_grains && self.kind[a] == Kind::Grain
    }

    /// The mass particle `a` has in the fluid's sums: its own, but for a resolved grain the mass
    /// of the cell it stands for, ρ0 V_cell ([`FluidColumns::grain_cell`]: its share of the space
    /// the packing fills, so that a powder of any packing fraction reads as ρ0, whatever the
    /// sphere inside holds; d^D for a grain appended since the last update).
    #[inline]
    pub fn fluid_mass(&self, a: usize) -> f64 {
        if self.is_resolved_grain(a) {
            let cell = self.fluid.grain_cell.get(a).copied();
            self.fluid.rho0[a] * cell.unwrap_or_else(|| (2.0 * self.dem.radius[a]).powi(D as i32))
        } else {
            self.mass[a]
        }
    }

    /// Appends one particle at rest with pressure zero.
    #[allow(clippy::too_many_arguments)]
    pub fn push(
        &mut self,
        x: Vector<D>,
        v: Vector<D>,
        mass: f64,
        rho: f64,
        kind: Kind,
        material: u16,
        body: u16,
    ) {
        self.x.push(x);
        self.v.push(v);
        self.mass.push(mass);
        self.rho.push(rho);
        self.p.push(0.0);
        self.kind.push(kind);
        self.material.push(material);
        self.body.push(body);
    }

    /// True when every module column that is filled has one entry per particle (a module that
    /// is not set up leaves its columns empty).
    pub fn columns_agree(&self) -> bool {
        let n = self.len();
        let core = [
            self.v.len(),
            self.mass.len(),
            self.rho.len(),
            self.p.len(),
            self.kind.len(),
            self.material.len(),
            self.body.len(),
        ];
        let modules = [
            self.fluid.rho0.len(),
            self.fluid.mu.len(),
            self.fluid.surface.len(),
            self.dem.radius.len(),
            self.dem.inertia.len(),
            self.dem.omega.len(),
            self.dem.calm.len(),
            self.thermal.active.len(),
            self.thermal.fixed.len(),
            self.thermal.power.len(),
            self.thermal.enthalpy.len(),
            self.thermal.temperature.len(),
            self.thermal.molten_once.len(),
        ];
        core.iter().all(|&l| l == n) && modules.iter().all(|&l| l == 0 || l == n)
    }

    /// Volume m/ρ of particle `i` [m^D].
    #[inline]
    pub fn volume(&self, i: usize) -> f64 {
        self.mass[i] / self.rho[i]
    }

    /// Number of particles of each kind, indexed by `Kind as usize`.
    pub fn count_by_kind(&self) -> [usize; 6] {
        let mut c = [0; 6];
        for k in &self.kind {
            c[*k as usize] += 1;
        }
        c
    }

    /// Bytes held by the core arrays (for memory estimates): [`bytes_in`] for `D` dimensions.
    pub fn bytes_per_particle() -> usize {
        bytes_in(D)
    }

    /// Kinetic energy Σ ½ m |v|² of the particles of `kind` [J (per metre in 2-D)].
    pub fn kinetic_energy(&self, kind: Kind) -> f64 {
        (0..self.len())
            .filter(|&i| self.kind[i] == kind)
            .map(|i| 0.5 * self.mass[i] * self.v[i].norm_squared())
            .sum()
    }
}

impl<const D: usize> Particles<D> {
    /// Writes every column, the modules' included, into a checkpoint.
    pub fn write_state(&self, w: &mut StateWriter) {
        w.vectors("x", &self.x);
        w.vectors("v", &self.v);
        w.f64s("mass", self.mass.iter().copied());
        w.f64s("rho", self.rho.iter().copied());
        w.f64s("p", self.p.iter().copied());
        w.u8s("kind", self.kind.iter().map(|&k| k as u8));
        w.u16s("material", self.material.iter().copied());
        w.u16s("body", self.body.iter().copied());
        let f = &self.fluid;
        w.f64s("fluid.rho0", f.rho0.iter().copied());
        w.f64s("fluid.mu", f.mu.iter().copied());
        w.flags("fluid.surface", &f.surface);
        let d = &self.dem;
        w.f64s("dem.radius", d.radius.iter().copied());
        w.f64s("dem.inertia", d.inertia.iter().copied());
        w.vectors("dem.omega", &d.omega);
        w.u64s("dem.calm", d.calm.iter().map(|&c| c as u64));
        let t = &self.thermal;
        w.flags("thermal.active", &t.active);
        w.flags("thermal.fixed", &t.fixed);
        w.f64s("thermal.power", t.power.iter().copied());
        w.f64s("thermal.enthalpy", t.enthalpy.iter().copied());
        w.f64s("thermal.temperature", t.temperature.iter().copied());
        w.flags("thermal.molten_once", &t.molten_once);
    }

    /// Reads the columns [`Particles::write_state`] wrote; every column must have an entry per
    /// particle, or none (a module the scene does not use).
    pub fn read_state(r: &mut StateReader) -> Result<Self, StateError> {
        let x = r.vectors::<D>("x")?;
        let n = x.len();
        let mut p = Particles {
            x,
            v: StateReader::sized("v", r.vectors::<D>("v")?, n)?,
            mass: StateReader::sized("mass", r.f64s("mass")?, n)?,
            rho: StateReader::sized("rho", r.f64s("rho")?, n)?,
            p: StateReader::sized("p", r.f64s("p")?, n)?,
            ..Particles::default()
        };
        p.kind = StateReader::sized("kind", r.u8s("kind")?, n)?
            .into_iter()
            .map(|k| {
                Kind::ALL
                    .get(k as usize)
                    .copied()
                    .ok_or_else(|| StateError(format!("kind {k} is not a particle kind")))
            })
            .collect::<Result<_, _>>()?;
        p.material = StateReader::sized("material", r.u16s("material")?, n)?;
        p.body = StateReader::sized("body", r.u16s("body")?, n)?;
        p.fluid = FluidColumns {
            rho0: r.f64s("fluid.rho0")?,
            mu: r.f64s("fluid.mu")?,
            surface: r.flags("fluid.surface")?,
            // A scene setting, not state: the simulation restoring the file sets it.
            resolved_grains: false,
            grain_cell: Vec::new(),
        };
        p.dem = DemColumns {
            radius: r.f64s("dem.radius")?,
            inertia: r.f64s("dem.inertia")?,
            omega: r.vectors::<3>("dem.omega")?,
            calm: r
                .u64s("dem.calm")?
                .into_iter()
                .map(|c| u32::try_from(c).unwrap_or(u32::MAX))
                .collect(),
        };
        p.thermal = ThermalColumns {
            active: r.flags("thermal.active")?,
            fixed: r.flags("thermal.fixed")?,
            power: r.f64s("thermal.power")?,
            enthalpy: r.f64s("thermal.enthalpy")?,
            temperature: r.f64s("thermal.temperature")?,
            molten_once: r.flags("thermal.molten_once")?,
        };
        if !p.columns_agree() {
            return Err(StateError(
                "a module column's length differs from the particle count".into(),
            ));
        }
        Ok(p)
    }
}
