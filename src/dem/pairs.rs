//! Contact candidates and their forces: the pairs within reach of each grain (with their
//! tangential springs, kept across rebuilds), one evaluation per pair, and the sums per grain.

use super::Dem;
use super::contact::{self, PairLaw, V3};
use crate::operators::Pairs;
use crate::particles::{Kind, Particles, Vector};
use rayon::prelude::*;

/// What the contacts of one grain sum to: force, torque, the number of contacts and its largest
/// overlap over its diameter.
type GrainLoad = (V3, V3, usize, f64);

/// A contact candidate: grain i, partner j and the tangential spring as seen from i.
#[derive(Debug, Clone, Copy)]
pub(super) struct PairSlot {
    pub(super) i: u32,
    pub(super) j: u32,
    pub(super) spring: V3,
}

/// What one pair's contact exerts: force on i (−it on j), torques on i and j. Kept apart from the
/// pair's overlap (0: not touching), which every sum reads first: most candidates do not touch,
/// and their evaluation then writes and reads 8 bytes instead of 80 (the force pass of a loose
/// fill is bound by that traffic).
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct PairLoad {
    force: V3,
    torque_i: V3,
    torque_j: V3,
}

pub(super) fn to3<const D: usize>(v: &Vector<D>) -> V3 {
    V3::from_fn(|k, _| if k < D { v[k] } else { 0.0 })
}

pub(super) fn from3<const D: usize>(v: &V3) -> Vector<D> {
    Vector::<D>::from_fn(|k, _| v[k])
}

impl<const D: usize> Dem<D> {
    /// The law of a contact of grain `a` (radius `ra`) with partner `b`: a grain of radius `rb`
    /// (of a's material: a's law; of another: the pair's combined law), or a fixed particle
    /// (a's law with m* = m: dashpots × √2, R* = R_a).
    pub(super) fn contact_law(
        &self,
        a: usize,
        b: usize,
        ra: f64,
        b_is_grain: bool,
        rb: f64,
    ) -> PairLaw {
        let (mut law, _) = self.laws[a].expect("grains have a law");
        let (ma, mb) = (self.dem_material[a] as usize, self.dem_material[b] as usize);
        if b_is_grain && ma != mb {
            law = self.mixed_laws[ma * self.materials + mb];
        }
        if b_is_grain {
            law.reduced_radius = ra * rb / (ra + rb);
        } else {
            law.eta_n *= std::f64::consts::SQRT_2;
            law.eta_t *= std::f64::consts::SQRT_2;
            law.reduced_radius = ra;
        }
        law
    }

    /// Forces at the current state: new accelerations, angular accelerations and springs (advanced
    /// by `h`); returns the contact count and the largest overlap ratio of the `awake` ones among `grains`.
    /// Each pair with an awake partner is evaluated once; an awake grain sums the pairs it heads
    /// (+F) and those it is the partner of (−F). Pairs of two sleepers are not evaluated, and a
    /// sleeper's acceleration is left as it was.
    pub(super) fn evaluate(
        &mut self,
        grains: &[usize],
        awake: &[bool],
        parts: &Particles<D>,
        pairs: &Pairs<D>,
        h: f64,
    ) -> (usize, f64) {
        let mut slots = std::mem::take(&mut self.pair_slots);
        let mut overlap = std::mem::take(&mut self.pair_overlap);
        let mut load = std::mem::take(&mut self.pair_load);
        overlap.resize(slots.len(), 0.0);
        load.resize(slots.len(), PairLoad::default());
        let this = &*self;
        slots
            .par_iter_mut()
            .zip(overlap.par_iter_mut())
            .zip(load.par_iter_mut())
            .with_min_len(1024)
            .for_each(|((slot, overlap), load)| {
                let (i, j) = (slot.i as usize, slot.j as usize);
                if !awake[i] && !awake[j] {
                    // Two sleeping partners (or a sleeping grain and a wall): nothing to move,
                    // the spring kept as it is.
                    return;
                }
                *overlap = match this.pair_force(slot, parts, pairs, h) {
                    Some((depth, exerted)) => {
                        *load = exerted;
                        depth
                    }
                    None => 0.0,
                }
            });
        self.pair_slots = slots;
        let this = &*self;
        let loads: Vec<Option<GrainLoad>> = grains
            .par_iter()
            .with_min_len(512)
            .map(|&a| {
                if !awake[a] {
                    return None;
                }
                let (mut f, mut m, mut count, mut worst) = (V3::zeros(), V3::zeros(), 0, 0.0f64);
                for p in this.pair_start[a]..this.pair_start[a + 1] {
                    if overlap[p] > 0.0 {
                        f += load[p].force;
                        m += load[p].torque_i;
                        count += 1;
                        worst = worst.max(overlap[p] / (2.0 * parts.dem.radius[a]));
                    }
                }
                for &p in &this.reverse[this.reverse_start[a]..this.reverse_start[a + 1]] {
                    let p = p as usize;
                    if overlap[p] > 0.0 {
                        f -= load[p].force;
                        m += load[p].torque_j;
                        count += 1;
                        worst = worst.max(overlap[p] / (2.0 * parts.dem.radius[a]));
                    }
                }
                Some((f, m, count, worst))
            })
            .collect();
        self.pair_overlap = overlap;
        self.pair_load = load;
        let (mut contacts, mut max_overlap) = (0, 0.0f64);
        for (k, (&a, load)) in grains.iter().zip(loads).enumerate() {
            let Some((f, m, count, overlap)) = load else {
                continue;
            };
            let mass = parts.mass[a];
            let mut force = from3::<D>(&f) + self.external_force[a];
            if let Some(Some(l)) = self.external_loads.get(k) {
                force += l.force + (l.velocity - parts.v[a]) * l.beta;
            }
            self.acc[a] = force / mass + self.gravity;
            let mut alpha = m / parts.dem.inertia[a];
            if D == 2 {
                // Discs turn about z only.
                alpha.x = 0.0;
                alpha.y = 0.0;
            }
            self.alpha[a] = alpha;
            contacts += count;
            max_overlap = max_overlap.max(overlap);
        }
        (contacts, max_overlap)
    }

    /// Rebuilds the contact candidates — per grain a, the grains b > a with a law and the walls
    /// and solids within 1.2 (R_a + R_b) in the step's neighbour list, sorted by b — carrying the
    /// springs of continuing contacts (a merge of the old and new sorted rows), and the reverse
    /// index of the pairs each grain is the partner of.
    pub(super) fn refresh_slots(
        &mut self,
        grains: &[usize],
        parts: &Particles<D>,
        pairs: &Pairs<D>,
    ) {
        let n = parts.len();
        let old_start = std::mem::take(&mut self.pair_start);
        let old = std::mem::take(&mut self.pair_slots);
        let rows: Vec<Vec<PairSlot>> = grains
            .par_iter()
            .with_min_len(256)
            .map(|&a| {
                let ra = parts.dem.radius[a];
                let mut row: Vec<PairSlot> = pairs
                    .nl
                    .of(a)
                    .iter()
                    .copied()
                    .filter(|&b| {
                        let b = b as usize;
                        let rb = parts.dem.radius[b];
                        let partner = (self.moves(parts, b) && b > a)
                            || (parts.kind[b].is_boundary() && rb > 0.0);
                        partner
                            && pairs.domain.displacement(&parts.x[a], &parts.x[b]).norm()
                                < 1.2 * (ra + rb)
                    })
                    .map(|b| PairSlot {
                        i: a as u32,
                        j: b,
                        spring: V3::zeros(),
                    })
                    .collect();
                row.sort_unstable_by_key(|s| s.j);
                if old_start.len() == n + 1 {
                    let previous = &old[old_start[a]..old_start[a + 1]];
                    let mut k = 0;
                    for slot in &mut row {
                        while k < previous.len() && previous[k].j < slot.j {
                            k += 1;
                        }
                        if k < previous.len() && previous[k].j == slot.j {
                            slot.spring = previous[k].spring;
                        }
                    }
                }
                row
            })
            .collect();
        let mut start = vec![0usize; n + 1];
        for (&a, row) in grains.iter().zip(&rows) {
            start[a + 1] = row.len();
        }
        for a in 0..n {
            start[a + 1] += start[a];
        }
        let mut slots = Vec::with_capacity(start[n]);
        for row in rows {
            slots.extend(row);
        }
        // Reverse index: for each grain, the pairs in which it is the partner j.
        let mut reverse_start = vec![0usize; n + 1];
        for s in &slots {
            if self.is_grain[s.j as usize] {
                reverse_start[s.j as usize + 1] += 1;
            }
        }
        for a in 0..n {
            reverse_start[a + 1] += reverse_start[a];
        }
        let mut fill = reverse_start.clone();
        let mut reverse = vec![0u32; reverse_start[n]];
        for (p, s) in slots.iter().enumerate() {
            let j = s.j as usize;
            if self.is_grain[j] {
                reverse[fill[j]] = p as u32;
                fill[j] += 1;
            }
        }
        self.pair_start = start;
        self.pair_slots = slots;
        self.reverse_start = reverse_start;
        self.reverse = reverse;
        self.grain_ids = grains.to_vec();
    }

    /// One pair's contact at the current state, its overlap and what it exerts (`None`: not
    /// touching); advances its spring by `h`.
    fn pair_force(
        &self,
        slot: &mut PairSlot,
        parts: &Particles<D>,
        pairs: &Pairs<D>,
        h: f64,
    ) -> Option<(f64, PairLoad)> {
        let (a, b) = (slot.i as usize, slot.j as usize);
        let (ra, rb) = (parts.dem.radius[a], parts.dem.radius[b]);
        let d = to3::<D>(&pairs.domain.displacement(&parts.x[b], &parts.x[a]));
        let dist2 = d.norm_squared();
        let reach = ra + rb;
        if dist2 >= reach * reach || dist2 == 0.0 {
            // Not touching: the contact (if any) ended, and its history with it.
            slot.spring = V3::zeros();
            return None;
        }
        let dist = dist2.sqrt();
        let overlap = reach - dist;
        let n = d / dist;
        // A grain melted into fluid since the candidates were built is no partner any more; one
        // that has solidified again (re-solidified slag, kind solid) is a fixed partner.
        let b_grain = self.moves(parts, b);
        if !b_grain && !parts.kind[b].is_boundary() {
            slot.spring = V3::zeros();
            return None;
        }
        let (wb, vb) = if b_grain {
            (parts.dem.omega[b], to3::<D>(&parts.v[b]))
        } else if parts.kind[b] == Kind::Driven {
            // A moving partner: its velocity plus its body's apparent surface velocity.
            let v = parts.v[b] + self.surface_velocity[parts.body[b] as usize];
            (V3::zeros(), to3::<D>(&v))
        } else {
            (V3::zeros(), V3::zeros())
        };
        let wa = parts.dem.omega[a];
        let rel_v = to3::<D>(&parts.v[a]) - vb + (ra * wa + rb * wb).cross(&n);
        let law = self.contact_law(a, b, ra, b_grain, rb);
        let r = contact::contact(&law, n, overlap, rel_v, slot.spring, h, ra, rb, wa - wb);
        slot.spring = r.spring;
        Some((
            overlap,
            PairLoad {
                force: r.force,
                torque_i: r.torque_i,
                torque_j: r.torque_j,
            },
        ))
    }
}
