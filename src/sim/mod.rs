//! The simulation: owns the particle state and the enabled physics modules, runs the time loop,
//! applies the stop rules and hands frames and diagnostics to observers (which write files and
//! show progress; the physics writes nothing itself).

mod checkpoint;
mod motion;
mod neighbours;
mod outcome;
mod record;
mod sources;
mod stop_rules;

pub use outcome::{Discard, Observer, RunOutcome, Status};
pub use record::StepRecord;

use crate::coupling::grain_fluid;
use crate::coupling::grain_heat::GrainHeat;
use crate::dem::Dem;
use crate::fluid::Fluid;
use crate::geometry;
use crate::kernel::Kernel;
use crate::models::{Forces, Loads};
use crate::neighbours::{Domain, NeighbourList, VerletList};
use crate::operators::{PairGeometry, Pairs};
use crate::output::{Frame, OutputError};
use crate::particles::{Particles, Vector};
use crate::scene::{Scene, SceneError};
use crate::thermal::Thermal;
use crate::timestep;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Why a run stopped early.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// Invalid scene.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// Output failed.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// A checkpoint does not fit the scene or does not read back, or a restart was refused.
    #[error("cannot restart: {0}")]
    Checkpoint(String),
    /// A particle quantity became NaN or infinite.
    #[error(
        "non-finite {field} at particle {particle} (position {position:?}) at t = {t:.6e} s, step {step}"
    )]
    NonFinite {
        /// Which quantity.
        field: &'static str,
        /// Particle id.
        particle: usize,
        /// Its last position.
        position: Vec<f64>,
        /// Simulated time.
        t: f64,
        /// Step.
        step: u64,
    },
    /// The fluid step failed (pressure solve, velocity bound).
    #[error("at t = {t:.6e} s: {source}")]
    Fluid {
        /// Simulated time at the start of the step.
        t: f64,
        /// What failed.
        source: crate::fluid::FluidError,
    },
    /// The thermal step failed.
    #[error("at t = {t:.6e} s: {source}")]
    Thermal {
        /// Simulated time at the start of the step.
        t: f64,
        /// What failed.
        #[source]
        source: crate::thermal::ThermalError,
    },
    /// The DEM step failed.
    #[error("at t = {t:.6e} s: {source}")]
    Dem {
        /// Simulated time at the start of the step.
        t: f64,
        /// What failed.
        #[source]
        source: crate::dem::DemError,
    },
    /// A particle left the domain.
    #[error(
        "particle {particle} left the domain at position {position:?} at t = {t:.6e} s, step {step}"
    )]
    LeftDomain {
        /// Particle id.
        particle: usize,
        /// Its position.
        position: Vec<f64>,
        /// Simulated time.
        t: f64,
        /// Step.
        step: u64,
    },
}

/// State and modules of one run in `D` dimensions.
pub struct Simulation<const D: usize> {
    /// The validated scene.
    pub scene: Scene,
    /// Particle state.
    pub particles: Particles<D>,
    /// Simulation box.
    pub domain: Domain<D>,
    /// Smoothing kernel.
    pub kernel: Kernel<D>,
    /// Neighbour list of the current step, shared by all modules.
    pub neighbours: NeighbourList,
    /// The positions and radius it was built from ([`Simulation::refresh_neighbours`]).
    list_built_from: (Vec<Vector<D>>, f64),
    /// The candidates it is filtered from.
    verlet: VerletList<D>,
    /// The kernel terms of its entries, for the fluid's passes (empty without a fluid).
    pair_geometry: PairGeometry<D>,
    /// Evaluate the kernel terms of the step's pairs once (the default), or in every pass: the
    /// reference evaluation the cache is tested against (`tests/pair_cache.rs`).
    pub pair_cache: bool,
    /// Simulated time [s].
    pub t: f64,
    /// Steps taken.
    pub step: u64,
    /// Fluid module, when the scene has a `[fluid]` table.
    pub fluid: Option<Fluid<D>>,
    /// Thermal module, when the scene has a `[thermal]` table.
    pub thermal: Option<Thermal<D>>,
    /// DEM module, when the scene has a `[dem]` table.
    pub dem: Option<Dem<D>>,
    /// Velocity scale of the scene [m/s] ([`timestep::reference_speed`]).
    pub reference_speed: f64,
    /// Lone fluid particles taken out after leaving the domain ([`Simulation::remove_lone_escapers`]).
    pub removed: usize,
    /// The step's loads (body forces, the DEM drag reaction) that the fluid's predictor reads.
    pub loads: Loads<D>,
    /// The scene's `[[body_forces]]` and the materials' buoyancy.
    body_forces: Forces<D>,
    /// When motion started [s]: 0 unless `time.start_after_melted` holds it (`None` while held).
    pub motion_started: Option<f64>,
    /// The scene's droplet emitter.
    pub emitter: Option<crate::models::Emitter>,
    /// The scene's weld-bead rule.
    pub bead: Option<crate::models::Bead<D>>,
    /// The scene's regions.
    pub regions: Vec<crate::models::Region<D>>,
    /// The scene's heat sources and pressure loads.
    heat_sources: Vec<crate::models::HeatSource>,
    pressure_loads: Vec<crate::models::PressureLoad>,
    lorentz: Option<crate::models::Lorentz>,
    /// Particles appended during the run ([`Simulation::append`]).
    pub appended: usize,
    /// Their enthalpy Σ m h when appended [J (per metre in 2-D)]: heat advected into the run.
    pub appended_enthalpy: f64,
}

impl<const D: usize> Simulation<D> {
    /// Builds particles and modules from a validated scene.
    pub fn new(scene: Scene) -> Result<Self, SimError> {
        let mut particles = geometry::build::<D>(&scene)?;
        let domain = geometry::domain::<D>(&scene);
        let kernel = Kernel::<D>::new(scene.kernel, scene.h());
        let speed = timestep::reference_speed(&scene, &particles);
        let fluid = scene
            .fluid
            .clone()
            .map(|spec| Fluid::new(spec, &scene.setup(), &mut particles, &kernel, speed));
        if let (Some(dt), Some(fluid)) = (scene.time.dt, &fluid)
            && !scene.time.allow_unstable
        {
            for l in timestep::limits(&scene, speed, fluid.sound_speed()) {
                if dt > l.dt {
                    return Err(SceneError::invalid(
                        "time.dt",
                        dt,
                        format!(
                            "exceeds the {} limit dt <= {:.4e} s ({}); set time.allow_unstable = true to run anyway",
                            l.name, l.dt, l.formula
                        ),
                    )
                    .into());
                }
            }
        }
        let body_names: Vec<&str> = scene.bodies.iter().map(|b| b.name.as_str()).collect();
        let gravity = scene.gravity();
        let body_forces = Forces::new(
            &scene.body_forces,
            &body_names,
            &scene.materials,
            Vector::<D>::from_fn(|k, _| gravity.get(k).copied().unwrap_or(0.0)),
        );
        let dem = match &scene.dem {
            Some(spec) => {
                let shared =
                    (scene.fluid.is_some() || scene.thermal.is_some()).then(|| kernel.support());
                Some(Dem::new(spec, &scene.setup(), &mut particles, shared)?)
            }
            None => None,
        };
        let mut thermal = scene.thermal.clone().map(|spec| {
            Thermal::new(
                spec,
                &scene.setup(),
                &mut particles,
                &kernel,
                scene.fluid.is_some(),
            )
        });
        if let (Some(th), Some(_), Some(spec)) = (&mut thermal, &dem, &scene.dem) {
            th.use_pair_paths(Box::new(GrainHeat::of(spec, &scene.setup())));
        }
        let droplet_emitter = scene
            .droplets
            .as_ref()
            .map(|d| crate::models::Emitter::new(d, &scene.bodies, &scene.materials));
        if let Some(emitter) = &droplet_emitter {
            emitter.check_wire(&particles, scene.dx)?;
        }
        let bead = scene
            .bead
            .as_ref()
            .map(|b| crate::models::Bead::new(b, &scene.bodies, &particles));
        let scene_start = scene.time.start_after_melted;
        let regions = scene
            .regions
            .iter()
            .map(|r| crate::models::Region::new(r, &scene.bodies))
            .collect();

        Ok(Simulation {
            particles,
            domain,
            kernel,
            neighbours: NeighbourList::default(),
            list_built_from: (Vec::new(), f64::NAN),
            verlet: VerletList::default(),
            pair_geometry: PairGeometry::default(),
            pair_cache: true,
            t: 0.0,
            step: 0,
            fluid,
            thermal,
            dem,
            reference_speed: speed,
            removed: 0,
            loads: Loads::default(),
            body_forces,
            motion_started: match scene_start {
                Some(_) => None,
                None => Some(0.0),
            },
            appended: 0,
            appended_enthalpy: 0.0,
            emitter: droplet_emitter,
            bead,
            regions,
            heat_sources: sources::heat_sources(&scene),
            pressure_loads: sources::pressure_loads(&scene),
            lorentz: sources::lorentz(&scene),
            scene,
        })
    }

    /// The current state as an output frame.
    pub fn frame(&self) -> Frame {
        Frame::from_particles(&self.particles, self.t, self.step, self.module_fields())
    }

    /// The per-particle fields the modules add to a frame (surface flags, temperature …).
    fn module_fields(&self) -> Vec<(String, Vec<f64>)> {
        let mut extra = Vec::new();
        if let Some(fluid) = &self.fluid {
            extra.extend(fluid.frame_fields(&self.particles));
        }
        if let Some(thermal) = &self.thermal {
            // With grains, the flux that has been molten slag at some step is told apart.
            extra.extend(thermal.frame_fields(&self.particles, self.dem.is_some()));
        }
        extra
    }

    /// The step the next iteration will take: the scene's fixed dt, or the tightest stability
    /// limit, or (with no physics that moves anything) the output interval.
    pub fn next_dt(&self) -> f64 {
        // The CFL speed is never below the scene's reference speed (free fall over the fluid height,
        // or the fastest initial particle): still water has u_max → 0, but a disturbance travels at
        // that speed (the incompressible analogue of WCSPH's fixed sound speed).
        let u_max = if self.fluid.is_some() {
            Fluid::max_speed(&self.particles).max(self.reference_speed)
        } else {
            0.0
        };
        let sound_speed = self.fluid.as_ref().and_then(|f| f.sound_speed());
        let limits = timestep::limits(&self.scene, u_max, sound_speed);
        let dem_alone = self.fluid.is_none().then_some(self.dem.as_ref()).flatten();
        let dt = match (self.scene.time.dt, timestep::tightest(&limits)) {
            (Some(dt), _) => dt,
            // DEM without fluid: a few DEM steps per neighbour list, short enough for the
            // list's skin; the fluid's limits do not apply.
            (None, _) if dem_alone.is_some() => dem_alone
                .map(|d| d.step_limit(&self.particles))
                .unwrap_or(0.0),
            (None, Some(l)) if !self.scene.enabled_physics().is_empty() => l.dt,
            _ => self.scene.time.output_interval,
        };
        // The steps left to t_end share the remaining time evenly, so the last one is never a sliver:
        // a projection's pressure scales with 1/Δt (and its density term with 1/Δt²), and a step of
        // 1e-9 s would report a pressure spike of 1e3 ρgH.
        let remaining = self.scene.time.t_end - self.t;
        let dt = if remaining > 0.0 && dt > 0.0 {
            // (A remainder below 1e-6 of a step is absorbed, not taken as a step of its own.)
            remaining / (remaining / dt - 1e-6).ceil().max(1.0)
        } else {
            dt
        };
        dt.max(f64::MIN_POSITIVE)
    }

    /// Takes one step of the length [`Simulation::next_dt`] chooses.
    pub fn step_once(&mut self) -> Result<StepRecord, SimError> {
        let dt = self.next_dt();
        self.advance(dt)
    }

    /// The step's loads before any module runs: zero, plus the scene's body forces.
    fn body_loads(&mut self) {
        self.loads.reset(self.particles.len());
        self.body_forces.apply(&self.particles, &mut self.loads);
    }

    /// One time step: neighbour search once, then every enabled module in order.
    pub fn advance(&mut self, dt: f64) -> Result<StepRecord, SimError> {
        let t0 = Instant::now();
        self.refresh_neighbours();
        // Before a start trigger fires only heat flows: no grain, fluid or driven body moves.
        let moving = self.motion_started.is_some();
        // The fluid visits the pairs a dozen times a step; the DEM and the thermal step once or
        // twice, for which building the cache would cost more than it saves.
        let cached = self.pair_cache && self.fluid.is_some() && moving;
        if cached {
            let held = self.fluid_rows();
            self.pair_geometry.rebuild(
                &self.particles.x,
                &self.neighbours,
                &self.kernel,
                &self.domain,
                &held,
            );
        }
        let t_nb = t0.elapsed().as_secs_f64();
        let mut record = StepRecord {
            step: self.step + 1,
            t: self.t + dt,
            dt,
            particles: self.particles.len(),
            neighbour_entries: self.neighbours.entries(),
            neighbour_builds: self.verlet.rebuilds(),
            wall_neighbours_s: t_nb,
            ..StepRecord::default()
        };
        self.body_loads();
        // The pairs hold the start-of-step positions, which the fluid step itself moves; the
        // thermal step uses them too (heat flows over the step's neighbour geometry).
        let x0 = self.particles.x.clone();
        let pairs = Pairs {
            x: &x0,
            nl: &self.neighbours,
            kernel: &self.kernel,
            domain: &self.domain,
            geometry: cached.then_some(&self.pair_geometry),
        };
        if let Some(bead) = self.bead.as_mut().filter(|_| moving) {
            bead.set_velocities(&mut self.particles, dt);
            let (started, complete) = bead.counts();
            record.bead_started = Some(started);
            record.bead_complete = Some(complete);
        }
        sources::apply_force_models(
            &self.pressure_loads,
            self.lorentz.as_ref(),
            &self.particles,
            &pairs,
            &self.regions,
            self.motion_started.map_or(0.0, |s| self.t - s),
            self.scene.dx,
            &mut self.loads,
            self.dem.as_mut(),
            &mut record,
        );
        if let Some(dem) = self.dem.as_mut().filter(|_| moving) {
            let report = match &self.fluid {
                // Two-way coupling: the grains' drag reaction is a load on the fluid.
                Some(fluid) => grain_fluid::step(
                    dem,
                    &fluid.core,
                    &mut self.particles,
                    &pairs,
                    dt,
                    &mut self.loads,
                ),
                None => dem.step(&mut self.particles, &pairs, dt, None),
            }
            .map_err(|source| SimError::Dem { t: self.t, source })?;
            record.dem = Some(report);
        }
        if let Some(fluid) = self.fluid.as_mut().filter(|_| moving) {
            let report = fluid.step(&mut self.particles, &pairs, &self.loads, dt);
            record.fluid = Some(report.map_err(|source| SimError::Fluid { t: self.t, source })?);
        }
        let ends_run = self.run_ends(record.t, record.step);
        if let Some(thermal) = &mut self.thermal
            && let Some(dt_heat) = thermal.due(dt, ends_run)
        {
            let input = sources::SourceInput {
                parts: &self.particles,
                pairs: &pairs,
                regions: &self.regions,
                moving: self.motion_started.map_or(0.0, |s| self.t - s),
                thermal,
                dx: self.scene.dx,
            };
            sources::apply_heat_sources(&self.heat_sources, &input, &mut self.loads, &mut record);
            let report = thermal
                .step(&mut self.particles, &pairs, &self.loads.heat, dt_heat)
                .map_err(|source| SimError::Thermal { t: self.t, source })?;
            record.thermal = Some(report);
        }
        if moving {
            self.move_driven(dt);
        }
        for x in &mut self.particles.x {
            self.domain.wrap(x);
        }
        self.t += dt;
        self.step += 1;
        if let Some(n) = self.scene.time.start_after_melted {
            let molten = record.thermal.as_ref().map_or(0, |r| r.thermal_molten_once);
            if !moving && molten >= n {
                self.start_motion();
            }
            record.motion_held = Some(self.motion_started.is_none());
        }
        if let (Some(start), Some(emitter)) = (self.motion_started, &mut self.emitter)
            && emitter.due(self.t, start)
        {
            let droplet = emitter.detach(&mut self.particles, self.scene.dx);
            let temperature = emitter.temperature();
            self.append(&droplet, temperature);
        }
        self.count_regions(&mut record);
        self.record_driven(&mut record);
        if self.appended > 0 {
            record.appended_particles = Some(self.appended);
            record.appended_enthalpy = Some(self.appended_enthalpy);
        }
        let removed = self.remove_lone_escapers();
        self.removed += removed;
        if self.removed > 0 {
            record.removed_particles = Some(self.removed);
        }
        self.check_state()?;
        record.wall_step_s = t0.elapsed().as_secs_f64();
        Ok(record)
    }

    /// Runs to `t_end` (or `max_steps`), or until `stop` is set. The observer receives the initial
    /// frame, a frame per output interval and the final state; a stop rule ends the run with
    /// [`Status::Failed`] after the last good frame has been handed over. An observer that keeps
    /// checkpoints gets one every `time.checkpoint_interval` of wall time and one when the run
    /// completes or is interrupted (before its closing frame).
    pub fn run(
        &mut self,
        observer: &mut dyn Observer,
        stop: &AtomicBool,
    ) -> Result<RunOutcome, SimError> {
        self.run_from(observer, stop, None)
    }

    /// Continues a run restored from a checkpoint ([`Simulation::restore`]) whose next frame is
    /// due at `next_output` and whose last frame was of step `last_frame_step`: as
    /// [`Simulation::run`], without the initial frame.
    pub fn resume(
        &mut self,
        observer: &mut dyn Observer,
        stop: &AtomicBool,
        next_output: f64,
        last_frame_step: u64,
    ) -> Result<RunOutcome, SimError> {
        self.run_from(observer, stop, Some((next_output, last_frame_step)))
    }

    fn run_from(
        &mut self,
        observer: &mut dyn Observer,
        stop: &AtomicBool,
        resumed_at: Option<(f64, u64)>,
    ) -> Result<RunOutcome, SimError> {
        let start = Instant::now();
        let t_end = self.scene.time.t_end;
        let interval = self.scene.time.output_interval;
        let checkpoint_every = (self.scene.time.checkpoint_interval)
            .unwrap_or(crate::scene::TimeSpec::DEFAULT_CHECKPOINT_INTERVAL);
        let mut last_checkpoint = Instant::now();
        let mut frames = 0u64;
        let mut next_output = match resumed_at {
            Some((next, _)) => next,
            None => {
                observer.frame(&self.frame())?;
                frames += 1;
                interval
            }
        };
        let mut last_frame_step = resumed_at.map_or(self.step, |(_, step)| step);
        // The last state that passed the checks. The modules keep their per-particle state in the
        // particles, so this one copy restores all of it (positions of step n − 1 never meet
        // temperatures of the failed step n), and the frame fields are derived from it.
        let mut last_good = self.particles.clone();
        let (mut last_t, mut last_step) = (self.t, self.step);
        let status = loop {
            if stop.load(Ordering::Relaxed) {
                break Status::Interrupted;
            }
            if self.run_ends(self.t, self.step) {
                break Status::Completed;
            }
            let dt = self.next_dt();
            match self.advance(dt) {
                Ok(record) => {
                    observer.step(self.t, &record)?;
                    observer.progress(self.t, dt, t_end, self.step);
                }
                Err(SimError::Output(e)) => return Err(SimError::Output(e)),
                Err(e) => {
                    // Hand over the last state that passed the checks, unless it is already out.
                    self.particles = last_good;
                    (self.t, self.step) = (last_t, last_step);
                    if last_step != last_frame_step {
                        observer.frame(&self.frame())?;
                        frames += 1;
                    }
                    break Status::Failed(e.to_string());
                }
            }
            if self.t >= next_output * (1.0 - 1e-9) {
                observer.frame(&self.frame())?;
                frames += 1;
                last_frame_step = self.step;
                while next_output <= self.t * (1.0 + 1e-9) {
                    next_output += interval;
                }
            }
            last_good.clone_from(&self.particles);
            (last_t, last_step) = (self.t, self.step);
            if observer.keeps_checkpoints()
                && last_checkpoint.elapsed().as_secs_f64() >= checkpoint_every
            {
                observer.checkpoint(self.t, self.step, &self.checkpoint(next_output))?;
                last_checkpoint = Instant::now();
            }
        };
        if matches!(status, Status::Completed | Status::Interrupted) && observer.keeps_checkpoints()
        {
            observer.checkpoint(self.t, self.step, &self.checkpoint(next_output))?;
        }
        if matches!(status, Status::Completed | Status::Interrupted) && last_frame_step != self.step
        {
            observer.frame(&self.frame())?;
            frames += 1;
        }
        Ok(RunOutcome {
            status,
            steps: self.step,
            t: self.t,
            wall_s: start.elapsed().as_secs_f64(),
            frames,
            removed: self.removed,
        })
    }
}
