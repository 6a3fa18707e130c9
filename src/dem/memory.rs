//! What the DEM carries from one step to the next beyond the particle columns, for checkpoints:
//! the contact candidates with their tangential springs, the accelerations of the last force
//! evaluation (the velocity-Verlet kick starts from them), the last step's mean drag, and which
//! particles are grains of the DEM.

use super::Dem;
use super::pairs::PairSlot;
use crate::state::{StateError, StateReader, StateWriter};

impl<const D: usize> Dem<D> {
    /// Writes the DEM's memory into a checkpoint.
    pub fn write_state(&self, w: &mut StateWriter) {
        w.u64s("dem.pair_start", self.pair_start.iter().map(|&s| s as u64));
        w.u64s("dem.pair_i", self.pair_slots.iter().map(|s| s.i as u64));
        w.u64s("dem.pair_j", self.pair_slots.iter().map(|s| s.j as u64));
        let springs: Vec<_> = self.pair_slots.iter().map(|s| s.spring).collect();
        w.vectors("dem.pair_spring", &springs);
        w.u64s("dem.grain_ids", self.grain_ids.iter().map(|&g| g as u64));
        w.vectors("dem.acceleration", &self.acc);
        w.vectors("dem.angular_acceleration", &self.alpha);
        w.flags("dem.primed", &[self.primed]);
        w.flags("dem.is_grain", &self.is_grain);
        w.vectors("dem.mean_drag", &self.mean_drag);
    }

    /// Reads what [`Dem::write_state`] wrote.
    pub fn read_state(&mut self, r: &mut StateReader) -> Result<(), StateError> {
        let index = |v: Vec<u64>| -> Result<Vec<usize>, StateError> {
            v.into_iter()
                .map(|x| usize::try_from(x).map_err(|_| StateError(format!("index {x}"))))
                .collect()
        };
        let start = index(r.u64s("dem.pair_start")?)?;
        let i = r.u64s("dem.pair_i")?;
        let j = r.u64s("dem.pair_j")?;
        let spring = r.vectors::<3>("dem.pair_spring")?;
        if i.len() != j.len() || i.len() != spring.len() {
            return Err(StateError("the DEM pair columns differ in length".into()));
        }
        let slot = |k: usize| -> Result<PairSlot, StateError> {
            let narrow = |x: u64| u32::try_from(x).map_err(|_| StateError(format!("pair {x}")));
            Ok(PairSlot {
                i: narrow(i[k])?,
                j: narrow(j[k])?,
                spring: spring[k],
            })
        };
        let slots: Vec<PairSlot> = (0..i.len()).map(slot).collect::<Result<_, _>>()?;
        // A checkpoint is input: every index must fit the run before it is used as one.
        let n = self.acc.len();
        let bad = |what: &str| {
            Err(StateError(format!(
                "{what} does not fit the run's {n} particles"
            )))
        };
        let monotone = start.windows(2).all(|w| w[0] <= w[1]);
        if !(start.is_empty() || (start.len() == n + 1 && monotone && start[n] == slots.len())) {
            return bad("dem.pair_start");
        }
        if slots.iter().any(|s| s.i as usize >= n || s.j as usize >= n) {
            return bad("a DEM pair");
        }
        let grain_ids = index(r.u64s("dem.grain_ids")?)?;
        if grain_ids.iter().any(|&g| g >= n) {
            return bad("dem.grain_ids");
        }
        let acc = r.vectors::<D>("dem.acceleration")?;
        let alpha = r.vectors::<3>("dem.angular_acceleration")?;
        let primed = r.flags("dem.primed")?.first().copied().unwrap_or(false);
        let is_grain = r.flags("dem.is_grain")?;
        if acc.len() != n
            || alpha.len() != self.alpha.len()
            || is_grain.len() != self.is_grain.len()
        {
            return bad("the DEM's per-particle columns");
        }
        self.pair_slots = slots;
        self.pair_start = start;
        self.grain_ids = grain_ids;
        self.acc = acc;
        self.alpha = alpha;
        self.primed = primed;
        // Whether a particle is a grain of the DEM was fixed when it was created (a droplet that
        // solidified into a grain kind stays out of it), so it is state too.
        self.is_grain = is_grain;
        self.mean_drag = r.vectors::<D>("dem.mean_drag")?;
        Ok(())
    }
}
