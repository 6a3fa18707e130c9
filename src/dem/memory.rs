//! What the DEM carries from one step to the next beyond the particle columns, for checkpoints:
//! the contact candidates with their tangential springs, the accelerations of the last force
//! evaluation (the velocity-Verlet kick starts from them) and the last step's mean drag.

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
        self.pair_slots = (0..i.len()).map(slot).collect::<Result<_, _>>()?;
        self.pair_start = start;
        self.grain_ids = index(r.u64s("dem.grain_ids")?)?;
        self.acc = r.vectors::<D>("dem.acceleration")?;
        self.alpha = r.vectors::<3>("dem.angular_acceleration")?;
        self.primed = r.flags("dem.primed")?.first().copied().unwrap_or(false);
        self.mean_drag = r.vectors::<D>("dem.mean_drag")?;
        Ok(())
    }
}
