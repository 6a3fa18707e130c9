//! The droplet emitter of the weld-pool scene (Komen et al. 2018, l.63): every period the wire
//! particles within `layers` layers of the tip become droplet particles — fluid at `speed`
//! straight down and at `temperature`, joining the droplet body — and the wire, fed downwards by
//! its driven motion, gets those layers back on top, so its particle count and its length stay
//! constant.

use crate::particles::{Kind, Particles, Vector};
use crate::setup::{Body, Material, SceneError, body_of_kind, positive};
use serde::{Deserialize, Serialize};

/// The `[droplets]` table of a scene.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DropletSpec {
    /// The driven body (the wire) whose tip detaches.
    pub wire: String,
    /// Time between detachments [s] (0.015 in the paper); the first one a period after motion
    /// starts.
    pub period: f64,
    /// Layers of wire particles per droplet (3 in the paper: 27 particles of a 3 × 3 wire).
    pub layers: usize,
    /// Speed of the droplet straight down (against the last axis) [m/s] (1.5 in the paper).
    pub speed: f64,
    /// Temperature of the droplet [K] (2500 in the paper; needs `[thermal]`). Without it a
    /// droplet takes its body's thermal initial state.
    #[serde(default)]
    pub temperature: Option<f64>,
    /// The body the droplets join: of kind `fluid`, usually `shape = { type = "empty" }`; its
    /// material is the droplets'.
    pub body: String,
}

impl DropletSpec {
    /// Checks values and names against the scene's bodies and materials.
    pub fn validate(&self, bodies: &[Body]) -> Result<(), SceneError> {
        body_of_kind(bodies, "droplets.wire", &self.wire, Kind::Driven)?;
        positive("droplets.period", self.period)?;
        if let Some(t) = self.temperature {
            positive("droplets.temperature", t)?;
        }
        match bodies.iter().find(|b| b.name == self.body) {
            Some(b) if b.kind == Kind::Fluid => {}
            Some(b) => {
                return Err(SceneError::invalid(
                    "droplets.body",
                    &self.body,
                    format!(
                        "must name a body of kind `fluid`; it is `{}`",
                        b.kind.name()
                    ),
                ));
            }
            None => {
                return Err(SceneError::invalid(
                    "droplets.body",
                    &self.body,
                    "must name a body (e.g. one with shape = { type = \"empty\" })",
                ));
            }
        }
        if self.layers == 0 {
            return Err(SceneError::invalid("droplets.layers", 0, "must be ≥ 1"));
        }
        if !(self.speed >= 0.0 && self.speed.is_finite()) {
            return Err(SceneError::invalid(
                "droplets.speed",
                self.speed,
                "must be ≥ 0 and finite",
            ));
        }
        Ok(())
    }
}

/// The emitter's state during a run.
#[derive(Debug, Clone)]
pub struct Emitter {
    spec: DropletSpec,
    wire: u16,
    body: u16,
    material: u16,
    density: f64,
    /// Droplets emitted so far.
    pub emitted: usize,
}

impl Emitter {
    /// The emitter of a validated scene's `[droplets]` table.
    pub fn new(spec: &DropletSpec, bodies: &[Body], materials: &[Material]) -> Self {
        let wire = bodies.iter().position(|b| b.name == spec.wire).unwrap_or(0);
        let body = bodies.iter().position(|b| b.name == spec.body).unwrap_or(0);
        let material = materials
            .iter()
            .position(|m| m.name == bodies[body].material)
            .unwrap_or(0);
        Emitter {
            spec: spec.clone(),
            wire: wire as u16,
            body: body as u16,
            material: material as u16,
            density: materials[material].density,
            emitted: 0,
        }
    }

    /// The droplet temperature [K], if given.
    pub fn temperature(&self) -> Option<f64> {
        self.spec.temperature
    }

    /// True when the next droplet is due at time `t`, motion having started at `start`.
    pub fn due(&self, t: f64, start: f64) -> bool {
        t - start >= (self.emitted + 1) as f64 * self.spec.period * (1.0 - 1e-9)
    }

    /// Refuses a wire that has no more layers than a droplet takes (it would shed itself whole).
    pub fn check_wire<const D: usize>(
        &self,
        parts: &Particles<D>,
        dx: f64,
    ) -> Result<(), SceneError> {
        let heights = (0..parts.len())
            .filter(|&i| parts.body[i] == self.wire && parts.kind[i] == Kind::Driven)
            .map(|i| parts.x[i][D - 1]);
        let (lo, hi) = heights.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), z| {
            (a.min(z), b.max(z))
        });
        let layers = if hi >= lo {
            ((hi - lo) / dx).round() as usize + 1
        } else {
            0
        };
        if layers <= self.spec.layers {
            return Err(SceneError::invalid(
                "droplets.layers",
                self.spec.layers,
                format!("must be fewer than the wire's {layers} layers"),
            ));
        }
        Ok(())
    }

    /// Detaches the wire's tip: returns the droplet particles (at the tip particles' positions,
    /// moving down at the droplet speed, of the droplet body and its material, mass ρ Δx^D) and
    /// moves the tip particles on top of the wire, one wire length up, with the rest of their
    /// state (the papers' wire is adiabatic; a conducting wire's hot tip goes up with them).
    /// Layers are the wire particles' heights along the last axis in steps of Δx.
    pub fn detach<const D: usize>(&mut self, parts: &mut Particles<D>, dx: f64) -> Particles<D> {
        let wire: Vec<usize> = (0..parts.len())
            .filter(|&i| parts.body[i] == self.wire && parts.kind[i] == Kind::Driven)
            .collect();
        let mut droplet = Particles::<D>::default();
        let Some((lo, hi)) = wire.iter().fold(None, |acc: Option<(f64, f64)>, &i| {
            let z = parts.x[i][D - 1];
            Some(acc.map_or((z, z), |(a, b)| (a.min(z), b.max(z))))
        }) else {
            return droplet;
        };
        let length = ((hi - lo) / dx).round() + 1.0;
        let tip_below = lo + (self.spec.layers as f64 - 0.5) * dx;
        let velocity = Vector::<D>::from_fn(|k, _| if k == D - 1 { -self.spec.speed } else { 0.0 });
        let mass = self.density * dx.powi(D as i32);
        for &i in &wire {
            if parts.x[i][D - 1] < tip_below {
                droplet.push(
                    parts.x[i],
                    velocity,
                    mass,
                    self.density,
                    Kind::Fluid,
                    self.material,
                    self.body,
                );
                parts.x[i][D - 1] += length * dx;
            }
        }
        self.emitted += 1;
        droplet
    }
}
