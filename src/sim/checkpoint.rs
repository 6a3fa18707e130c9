//! Checkpoints: the whole state of a run after a step, written into its run file, from which
//! `isph run --restart` continues as if the run had never stopped — the frames of an interrupted
//! and restarted run are those of the uninterrupted one, bit for bit (`tests/restart.rs`).
//!
//! The state is every particle column (each module keeps its per-particle state there), the
//! loop's time, step and counters, the next frame's time, and what modules carry between steps
//! outside the particles: the DEM's springs and last accelerations, a scheme's first-step flag,
//! the droplet emitter's count, the weld bead's rise and the thermal steps since the last solve
//! (`thermal.interval`). Everything else is rebuilt from the scene, which the run file holds.

use super::{SimError, Simulation};
use crate::particles::Particles;
use crate::state::{StateError, StateReader, StateWriter};

/// Version of the checkpoint layout: a checkpoint of another layout is refused.
const FORMAT: u64 = 3;

impl<const D: usize> Simulation<D> {
    /// The state after the current step; `next_output` is the time of the next frame.
    pub fn checkpoint(&self, next_output: f64) -> Vec<u8> {
        let mut w = StateWriter::new();
        w.u64("format", FORMAT);
        w.u64("dim", D as u64);
        w.f64("t", self.t);
        w.u64("step", self.step);
        w.f64("next_output", next_output);
        w.u64("removed", self.removed as u64);
        w.f64s("motion_started", self.motion_started.into_iter());
        w.u64("appended", self.appended as u64);
        w.f64("appended_enthalpy", self.appended_enthalpy);
        self.particles.write_state(&mut w);
        if let Some(fluid) = &self.fluid {
            fluid.scheme.write_state(&mut w);
        }
        if let Some(dem) = &self.dem {
            dem.write_state(&mut w);
        }
        if let Some(emitter) = &self.emitter {
            w.u64("emitter.emitted", emitter.emitted as u64);
        }
        if let Some(bead) = &self.bead {
            bead.write_state(&mut w);
        }
        if let Some(thermal) = &self.thermal {
            thermal.write_state(&mut w);
        }
        w.into_bytes()
    }

    /// Puts the run (built from the same scene) into the state of `checkpoint`; returns the time
    /// of the next frame. Particles appended after the start (droplets) are appended again first,
    /// so every module grows its own arrays for them.
    pub fn restore(&mut self, checkpoint: &[u8]) -> Result<f64, SimError> {
        self.read_checkpoint(checkpoint)
            .map_err(|e| SimError::Checkpoint(e.0))
    }

    fn read_checkpoint(&mut self, bytes: &[u8]) -> Result<f64, StateError> {
        let mut r = StateReader::new(bytes);
        let format = r.u64("format")?;
        if format != FORMAT {
            return Err(StateError(format!(
                "layout {format}, this build reads layout {FORMAT}"
            )));
        }
        let dim = r.u64("dim")?;
        if dim != D as u64 {
            return Err(StateError(format!("a {dim}-D state for a {D}-D scene")));
        }
        let t = r.f64("t")?;
        let step = r.u64("step")?;
        let next_output = r.f64("next_output")?;
        let removed = r.u64("removed")?;
        let motion_started = r.f64s("motion_started")?.first().copied();
        let appended = r.u64("appended")?;
        let appended_enthalpy = r.f64("appended_enthalpy")?;
        let parts = Particles::<D>::read_state(&mut r)?;
        let n = self.particles.len();
        if parts.len() < n {
            return Err(StateError(format!(
                "{} particles, fewer than the scene's {n} at the start",
                parts.len()
            )));
        }
        if parts.len() > n {
            let mut tail = Particles::<D>::default();
            for i in n..parts.len() {
                tail.push(
                    parts.x[i],
                    parts.v[i],
                    parts.mass[i],
                    parts.rho[i],
                    parts.kind[i],
                    parts.material[i],
                    parts.body[i],
                );
            }
            self.append(&tail, None);
        }
        let mine = &self.particles;
        let same_modules = parts.fluid.rho0.is_empty() == mine.fluid.rho0.is_empty()
            && parts.dem.radius.is_empty() == mine.dem.radius.is_empty()
            && parts.thermal.enthalpy.is_empty() == mine.thermal.enthalpy.is_empty();
        if !parts.columns_agree() || parts.len() != mine.len() || !same_modules {
            return Err(StateError(
                "the particle columns do not fit the scene".into(),
            ));
        }
        let resolved_grains = mine.fluid.resolved_grains;
        self.particles = parts;
        self.particles.fluid.resolved_grains = resolved_grains;
        if let Some(fluid) = self.fluid.as_mut() {
            fluid.scheme.read_state(&mut r)?;
        }
        if let Some(dem) = self.dem.as_mut() {
            dem.read_state(&mut r)?;
        }
        if let Some(emitter) = self.emitter.as_mut() {
            emitter.emitted = r.u64("emitter.emitted")? as usize;
        }
        if let Some(bead) = self.bead.as_mut() {
            bead.read_state(&mut r)?;
        }
        if let Some(thermal) = self.thermal.as_mut() {
            thermal.read_state(&mut r)?;
        }
        if !r.at_end() {
            return Err(StateError("bytes left after the last column".into()));
        }
        self.t = t;
        self.step = step;
        self.removed = removed as usize;
        self.motion_started = motion_started;
        self.appended = appended as usize;
        self.appended_enthalpy = appended_enthalpy;
        Ok(next_output)
    }
}
