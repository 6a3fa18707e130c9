//! Thermal state that changes outside the heat equation: the state particles start with (at
//! set-up and when appended), the kind changes of melting and solidification, and the count of
//! scene steps towards the next solve (`thermal.interval`).

use super::{Phase, Thermal, ThermalSpec};
use crate::particles::{Kind, Particles, Vector};
use crate::setup::Setup;
use crate::state::{StateError, StateReader, StateWriter};

/// The thermal state particle `a` starts with, if its material has thermal properties: reservoir
/// flag, volume source, enthalpy and temperature — from its body's `[[thermal.bodies]]` entry, or
/// at `temperature` (fully liquid at T_m; then neither a reservoir nor heated) when given.
pub(super) fn initial_state<const D: usize>(
    spec: &ThermalSpec,
    phases: &[Option<Phase>],
    setup: &Setup,
    parts: &Particles<D>,
    a: usize,
    temperature: Option<f64>,
) -> Option<(bool, f64, f64, f64)> {
    let phase = phases[parts.material[a] as usize].as_ref()?;
    let body = &setup.bodies[parts.body[a] as usize];
    let tb = spec.bodies.iter().find(|b| b.body == body.name);
    let (t0, fl) = match temperature {
        Some(t) => (t, 1.0),
        None => (
            tb.and_then(|b| b.initial)
                .unwrap_or(spec.initial.unwrap_or(spec.ambient)),
            tb.map(|b| b.liquid_fraction).unwrap_or(0.0),
        ),
    };
    let h = phase.enthalpy(t0, fl);
    // A particle given its own temperature (an emitted droplet) is neither a reservoir nor heated.
    let own = temperature.is_some();
    Some((
        !own && tb.is_some_and(|b| b.fixed),
        if own {
            0.0
        } else {
            tb.map(|b| b.power).unwrap_or(0.0)
        },
        h,
        phase.temperature(h),
    ))
}

/// Whether a particle with enthalpy `h` of `phase` (None: no thermal state) starts fully molten:
/// it then counts as molten once from the start, as [`Thermal::update_kinds`] would mark it, so
/// a pool or a droplet that starts liquid and freezes is re-solidified, not powder.
pub(super) fn molten_at_start(phase: Option<&Phase>, fixed: bool, h: f64) -> bool {
    phase.is_some_and(|ph| !fixed && ph.melting_point.is_some() && ph.liquid_fraction(h) >= 1.0)
}

impl<const D: usize> Thermal<D> {
    /// Gives particles appended since the last call their thermal state
    /// ([`crate::sim::Simulation::append`]): their body's, or `temperature` [K] for all of them
    /// (a droplet emitted at 2500 K). Returns the enthalpy they bring, Σ m h [J (per metre in
    /// 2-D)], which enters the run's energy account as advected in.
    pub fn grow(&self, setup: &Setup, parts: &mut Particles<D>, temperature: Option<f64>) -> f64 {
        let from = parts.thermal.active.len();
        let mut brought = 0.0;
        for a in from..parts.len() {
            let state = initial_state(&self.spec, &self.phases, setup, parts, a, temperature);
            let th = &mut parts.thermal;
            th.active.push(state.is_some());
            let (fixed, power, h, t) = state.unwrap_or((false, 0.0, f64::NAN, f64::NAN));
            th.fixed.push(fixed);
            th.power.push(power);
            th.enthalpy.push(h);
            th.temperature.push(t);
            let phase = self.phases[parts.material[a] as usize].as_ref();
            th.molten_once
                .push(state.is_some() && molten_at_start(phase, fixed, h));
            if state.is_some() {
                brought += parts.mass[a] * h;
            }
        }
        brought
    }

    /// Marks the fully molten particles, and where their material melts to fluid changes kinds:
    /// solid or grain (flux) → fluid (molten slag) at f_l = 1, fluid → the material's
    /// `solidifies_to` at f_l = 0 (a solid at rest: re-solidified slag; or a grain again).
    pub(super) fn update_kinds(&mut self, parts: &mut Particles<D>) -> (usize, usize) {
        let (mut melted, mut solidified) = (0, 0);
        for a in 0..parts.len() {
            if !parts.thermal.active[a] || parts.thermal.fixed[a] {
                continue;
            }
            let ph = self.phase(parts, a);
            if ph.melting_point.is_none() {
                continue;
            }
            let fl = ph.liquid_fraction(parts.thermal.enthalpy[a]);
            if fl >= 1.0 {
                parts.thermal.molten_once[a] = true;
            }
            let material = parts.material[a] as usize;
            if !self.melts_to_fluid[material] {
                continue;
            }
            match parts.kind[a] {
                Kind::Solid | Kind::Grain if fl >= 1.0 => {
                    parts.kind[a] = Kind::Fluid;
                    melted += 1;
                }
                Kind::Fluid if fl <= 0.0 => {
                    let kind = self.solidifies_to[material];
                    parts.kind[a] = kind;
                    if kind == Kind::Solid {
                        parts.v[a] = Vector::<D>::zeros();
                    }
                    solidified += 1;
                }
                _ => {}
            }
        }
        (melted, solidified)
    }
}

impl<const D: usize> Thermal<D> {
    /// The conductivity of active particle `a` in its current state [W/(m·K)] (0 if inactive).
    pub fn conductivity_now(&self, parts: &Particles<D>, a: usize) -> f64 {
        if !parts.thermal.active.get(a).copied().unwrap_or(false) {
            return 0.0;
        }
        let ph = self.phase(parts, a);
        ph.conductivity_of(
            parts.thermal.temperature[a],
            ph.liquid_fraction(parts.thermal.enthalpy[a]),
            parts.thermal.molten_once[a],
        )
    }
}

impl<const D: usize> Thermal<D> {
    /// Counts a scene step of length `dt` towards the next solve: the time since the last solve
    /// when this step is due (every `thermal.interval`-th step, and the step that ends the run,
    /// `ends_run`, so that the run's end state holds all its heat), `None` otherwise.
    pub fn due(&mut self, dt: f64, ends_run: bool) -> Option<f64> {
        let (steps, time) = self.pending;
        let (steps, time) = (steps + 1, time + dt);
        if steps >= self.spec.interval || ends_run {
            self.pending = (0, 0.0);
            Some(time)
        } else {
            self.pending = (steps, time);
            None
        }
    }

    /// The steps and time counted since the last solve (a checkpoint's part of the module).
    pub fn write_state(&self, w: &mut StateWriter) {
        w.u64("thermal.pending_steps", self.pending.0 as u64);
        w.f64("thermal.pending_time", self.pending.1);
    }

    /// Reads what [`Thermal::write_state`] wrote.
    pub fn read_state(&mut self, r: &mut StateReader) -> Result<(), StateError> {
        self.pending = (
            r.u64("thermal.pending_steps")? as usize,
            r.f64("thermal.pending_time")?,
        );
        Ok(())
    }
}
