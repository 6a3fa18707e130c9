//! The weld bead of the flux-melting scene, by the paper's own shortcut (Komen et al. 2017, l.49:
//! "the formation of the weld bead whose height is about 1.0 mm starts automatically after the
//! heat source passed"; the paper models neither the wire's melting nor droplet transfer, so the
//! deposited metal has no source of its own).
//!
//! The bead is a driven body of base metal: the plate's footprint columns along the weld line,
//! carved out of the plate with `exclude` (the whole thickness, so that a column keeps its lattice
//! alignment and its conduction to the plate beside it when it has risen by whole spacings; only
//! the plate's underside opens). A particle of it starts to rise once the carrier (the wire) is
//! `lag` past it along the carrier's horizontal travel, and rises by `height` at a constant speed
//! over `duration`, then stops. While it rises it is a moving partner of the grains and a moving
//! boundary of the melt, which it pushes up; in the thermal step it is an ordinary particle of its
//! material, carrying its temperature with it.

use crate::particles::{Kind, Particles, Vector};
use crate::setup::{Body, SceneError, body_of_kind, positive};
use crate::state::{StateError, StateReader, StateWriter};
use serde::{Deserialize, Serialize};

/// The `[bead]` table of a scene.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BeadSpec {
    /// The driven body that rises (its `motion.velocity` is zero; the bead rule moves it).
    pub body: String,
    /// The driven body carrying the heat source (the wire); its horizontal velocity is the travel.
    pub carrier: String,
    /// How far a bead particle rises [m] (about 1.0e-3 in the paper).
    pub height: f64,
    /// Distance behind the carrier's axis, along the travel, at which a particle starts to rise
    /// [m] (e.g. the arc space's half-length, 4.3e-3, so the bead forms behind the pool).
    pub lag: f64,
    /// Time a particle takes to rise by `height` [s].
    pub duration: f64,
}

impl BeadSpec {
    /// Checks values and names against the scene's bodies.
    pub fn validate(&self, bodies: &[Body]) -> Result<(), SceneError> {
        let body = body_of_kind(bodies, "bead.body", &self.body, Kind::Driven)?;
        let carrier = body_of_kind(bodies, "bead.carrier", &self.carrier, Kind::Driven)?;
        if body == carrier {
            return Err(SceneError::invalid(
                "bead.carrier",
                &self.carrier,
                "must be another body than bead.body",
            ));
        }
        if let Some(m) = &bodies[body].motion
            && m.velocity.iter().any(|&v| v != 0.0)
        {
            return Err(SceneError::invalid(
                "bead.body",
                &self.body,
                "the bead rule moves this body: its motion.velocity must be zero",
            ));
        }
        let travel = bodies[carrier]
            .motion
            .as_ref()
            .map_or(0.0, |m| horizontal_norm(&m.velocity));
        if travel == 0.0 {
            return Err(SceneError::invalid(
                "bead.carrier",
                &self.carrier,
                "must travel: its motion.velocity has no horizontal component",
            ));
        }
        positive("bead.height", self.height)?;
        positive("bead.duration", self.duration)?;
        if !(self.lag >= 0.0 && self.lag.is_finite()) {
            return Err(SceneError::invalid(
                "bead.lag",
                self.lag,
                "must be ≥ 0 and finite",
            ));
        }
        Ok(())
    }
}

/// Length of the components of `v` but the last (vertical) one.
fn horizontal_norm(v: &[f64]) -> f64 {
    v[..v.len().saturating_sub(1)]
        .iter()
        .map(|c| c * c)
        .sum::<f64>()
        .sqrt()
}

/// The bead rule during a run.
#[derive(Debug, Clone)]
pub struct Bead<const D: usize> {
    spec: BeadSpec,
    carrier: u16,
    /// Unit horizontal travel direction of the carrier.
    travel: Vector<D>,
    /// The bead body's particles.
    members: Vec<usize>,
    /// How far each member has risen [m].
    risen: Vec<f64>,
}

impl<const D: usize> Bead<D> {
    /// The rule of a validated `[bead]` table over the particles at set-up.
    pub fn new(spec: &BeadSpec, bodies: &[Body], parts: &Particles<D>) -> Self {
        let body = bodies.iter().position(|b| b.name == spec.body).unwrap_or(0);
        let carrier = bodies
            .iter()
            .position(|b| b.name == spec.carrier)
            .unwrap_or(0);
        let velocity = bodies[carrier]
            .motion
            .as_ref()
            .map_or(Vector::<D>::zeros(), |m| m.velocity_vector::<D>());
        let mut travel = velocity;
        travel[D - 1] = 0.0;
        let travel = travel.try_normalize(0.0).unwrap_or_else(Vector::<D>::zeros);
        let members: Vec<usize> = (0..parts.len())
            .filter(|&i| parts.body[i] as usize == body && parts.kind[i] == Kind::Driven)
            .collect();
        Bead {
            spec: spec.clone(),
            carrier: carrier as u16,
            travel,
            risen: vec![0.0; members.len()],
            members,
        }
    }

    /// Gives each bead particle its velocity for a step of `dt`: up at height/duration once the
    /// carrier's mean position is `lag` past it along the travel, until it has risen by `height`
    /// (the last step only by what is left), zero otherwise.
    pub fn set_velocities(&mut self, parts: &mut Particles<D>, dt: f64) {
        let (sum, n) = (0..parts.len())
            .filter(|&i| parts.body[i] == self.carrier && parts.kind[i] == Kind::Driven)
            .fold((Vector::<D>::zeros(), 0usize), |(s, n), i| {
                (s + parts.x[i], n + 1)
            });
        if n == 0 {
            return;
        }
        let axis = sum / n as f64;
        let rate = self.spec.height / self.spec.duration;
        for (k, &i) in self.members.iter().enumerate() {
            let behind = (axis - parts.x[i]).dot(&self.travel);
            let left = self.spec.height - self.risen[k];
            let rise = if behind >= self.spec.lag {
                (rate * dt).min(left)
            } else {
                0.0
            };
            self.risen[k] = if rise == left {
                self.spec.height
            } else {
                self.risen[k] + rise
            };
            parts.v[i] = Vector::<D>::from_fn(|c, _| if c == D - 1 { rise / dt } else { 0.0 });
        }
    }

    /// Writes how far each member has risen into a checkpoint.
    pub fn write_state(&self, w: &mut StateWriter) {
        w.f64s("bead.risen", self.risen.iter().copied());
    }

    /// Reads what [`Bead::write_state`] wrote.
    pub fn read_state(&mut self, r: &mut StateReader) -> Result<(), StateError> {
        self.risen = StateReader::sized("bead.risen", r.f64s("bead.risen")?, self.members.len())?;
        Ok(())
    }

    /// Bead particles whose rise has begun, and those that have risen the full height.
    pub fn counts(&self) -> (usize, usize) {
        let started = self.risen.iter().filter(|&&r| r > 0.0).count();
        let complete = self
            .risen
            .iter()
            .filter(|&&r| r >= self.spec.height)
            .count();
        (started, complete)
    }
}
