//! Sleeping grains ([`SleepSpec`], welding_scenes.md G15): a bed that nothing disturbs is not
//! integrated. Most of a flux bed lies at rest far from the wire for the whole run, yet each
//! of its grains costs its contacts' forces at every DEM sub-step.
//!
//! A sleeping grain keeps its position, has no velocity and is a fixed partner of the grains
//! that touch it (it wakes when a grain or a moving driven particle comes close): their contacts with it are evaluated as with a wall, its own contacts with
//! other sleeping grains and walls are not (their springs are kept as they are). A grain that
//! wakes starts from rest with its contacts' forces evaluated afresh.

use super::{Dem, SleepSpec};
use crate::operators::Pairs;
use crate::particles::{Kind, Particles, Vector};
use rayon::prelude::*;

impl<const D: usize> Dem<D> {
    /// Grain `a` sleeps.
    #[inline]
    pub(super) fn asleep(&self, parts: &Particles<D>, a: usize) -> bool {
        self.sleep.is_some_and(|s| parts.dem.calm[a] >= s.steps)
    }

    /// Per driven body that moves (its own velocity or a surface velocity), the box around its
    /// particles grown by the sleep distance on every side (periodic images are not considered);
    /// none without sleep. Found once per step: the DEM puts the driven particles back where they
    /// started, so the boxes hold both when grains wake and when they settle.
    pub(super) fn disturbed_boxes(&self, parts: &Particles<D>) -> Vec<(Vector<D>, Vector<D>)> {
        let Some(sleep) = self.sleep else {
            return Vec::new();
        };
        let distance = sleep.distance;
        let mut boxes: Vec<Option<(Vector<D>, Vector<D>)>> =
            vec![None; self.surface_velocity.len()];
        for a in 0..parts.len() {
            let body = parts.body[a] as usize;
            if parts.kind[a] != Kind::Driven || !self.driven_moves(parts, a) {
                continue;
            }
            let x = parts.x[a];
            let b = boxes[body].get_or_insert((x, x));
            b.0 = b.0.inf(&x);
            b.1 = b.1.sup(&x);
        }
        boxes
            .into_iter()
            .flatten()
            .map(|(lo, hi)| (lo.add_scalar(-distance), hi.add_scalar(distance)))
            .collect()
    }

    /// Grain `a` is disturbed by something other than the grains that touch it: a fluid
    /// particle in its neighbour list, an external force, or a moving driven body within the
    /// sleep distance (`boxes`).
    fn disturbed(
        &self,
        parts: &Particles<D>,
        pairs: &Pairs<D>,
        boxes: &[(Vector<D>, Vector<D>)],
        a: usize,
    ) -> bool {
        let x = parts.x[a];
        self.external_force[a] != Vector::<D>::zeros()
            || boxes
                .iter()
                .any(|(lo, hi)| (0..D).all(|k| x[k] >= lo[k] && x[k] <= hi[k]))
            || pairs
                .nl
                .of(a)
                .iter()
                .any(|&b| parts.kind[b as usize] == Kind::Fluid)
    }

    /// Wakes the sleeping grains among `grains` that are disturbed, or that a moving partner
    /// comes close to ([`Dem::touched_by_a_moving_partner`]); returns how many woke. A particle
    /// that is no grain of the DEM now (a grain that melted) counts no calm steps: frozen again, it
    /// starts awake.
    pub(super) fn wake(
        &self,
        parts: &mut Particles<D>,
        pairs: &Pairs<D>,
        grains: &[usize],
        boxes: &[(Vector<D>, Vector<D>)],
    ) -> usize {
        let Some(sleep) = self.sleep else {
            return 0;
        };
        for a in 0..parts.len() {
            if !self.moves(parts, a) {
                parts.dem.calm[a] = 0;
            }
        }
        let parts_ref = &*parts;
        let woken: Vec<usize> = grains
            .par_iter()
            .with_min_len(512)
            .copied()
            .filter(|&a| {
                self.asleep(parts_ref, a)
                    && (self.disturbed(parts_ref, pairs, boxes, a)
                        || self.touched_by_a_moving_partner(parts_ref, pairs, &sleep, a))
            })
            .collect();
        for &a in &woken {
            parts.dem.calm[a] = 0;
        }
        woken.len()
    }

    /// A grain faster than the sleep speed, or a moving driven particle that grains touch, is
    /// within 1.2 (R_a + R_b) of grain `a` (the contact candidates' shell: a partner is caught
    /// there before it touches, so a sleeper is not struck while it is a fixed partner).
    fn touched_by_a_moving_partner(
        &self,
        parts: &Particles<D>,
        pairs: &Pairs<D>,
        sleep: &SleepSpec,
        a: usize,
    ) -> bool {
        let ra = parts.dem.radius[a];
        pairs.nl.of(a).iter().any(|&b| {
            let b = b as usize;
            let moving = if parts.kind[b] == Kind::Driven {
                parts.dem.radius[b] > 0.0 && self.driven_moves(parts, b)
            } else {
                self.moves(parts, b) && !self.asleep(parts, b) && parts.v[b].norm() > sleep.speed
            };
            moving
                && pairs.domain.displacement(&parts.x[a], &parts.x[b]).norm()
                    < 1.2 * (ra + parts.dem.radius[b])
        })
    }

    /// Driven particle `a` moves: its own velocity or its body's surface velocity.
    fn driven_moves(&self, parts: &Particles<D>, a: usize) -> bool {
        parts.v[a] != Vector::<D>::zeros()
            || self
                .surface_velocity
                .get(parts.body[a] as usize)
                .is_some_and(|v| *v != Vector::<D>::zeros())
    }

    /// After a step: each awake grain among `grains` that is calm (slower than the sleep speed,
    /// its rim too, and not disturbed) counts one more calm step, any other starts again from 0;
    /// one calm for `sleep.steps` steps sleeps, at rest. Returns the number of sleeping grains.
    pub(super) fn settle(
        &self,
        parts: &mut Particles<D>,
        pairs: &Pairs<D>,
        grains: &[usize],
        boxes: &[(Vector<D>, Vector<D>)],
    ) -> usize {
        let Some(sleep) = self.sleep else {
            return 0;
        };
        let parts_ref = &*parts;
        let calm: Vec<(usize, bool)> = grains
            .par_iter()
            .with_min_len(512)
            .copied()
            .filter(|&a| !self.asleep(parts_ref, a))
            .map(|a| {
                let rim = parts_ref.dem.omega[a].norm() * parts_ref.dem.radius[a];
                let still = parts_ref.v[a].norm() < sleep.speed && rim < sleep.speed;
                (a, still && !self.disturbed(parts_ref, pairs, boxes, a))
            })
            .collect();
        for (a, still) in calm {
            let c = &mut parts.dem.calm[a];
            *c = if still { *c + 1 } else { 0 };
            if *c >= sleep.steps {
                parts.v[a] = Vector::<D>::zeros();
                parts.dem.omega[a] = Vector::<3>::zeros();
            }
        }
        grains.iter().filter(|&&a| self.asleep(parts, a)).count()
    }
}
