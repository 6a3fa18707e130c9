//! Each particle's state of matter as the frames carry it (`state`), and the other per-particle
//! fields the thermal module writes to frames.
//!
//! The state follows from the particle's kind, liquid fraction and whether it has been fully
//! molten before; with the body it belongs to it names what the welding papers draw (welding_scenes.md
//! G13): powder is a flux body's particle in [`PhaseState::Solid`], molten flux its
//! [`PhaseState::Molten`], slag its [`PhaseState::Resolidified`]; base metal and molten metal the
//! plate's solid and molten states.

use super::Thermal;
use crate::particles::{Kind, Particles};

/// A particle's state of matter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PhaseState {
    /// Never fully molten, no liquid in it (powder, base metal, walls).
    Solid = 0,
    /// Partly molten: 0 < f_l < 1, not (or no longer) fluid.
    Mushy = 1,
    /// A fluid particle, or f_l = 1 (base metal that melts in the thermal sense only).
    Molten = 2,
    /// Fully molten at some step and solid again, f_l = 0 (slag).
    Resolidified = 3,
}

impl PhaseState {
    /// Every state, in code order.
    pub const ALL: [PhaseState; 4] = [
        PhaseState::Solid,
        PhaseState::Mushy,
        PhaseState::Molten,
        PhaseState::Resolidified,
    ];

    /// The state of a particle of `kind` with liquid fraction `fl`, fully molten before or not.
    pub fn of(kind: Kind, fl: f64, molten_once: bool) -> Self {
        if kind == Kind::Fluid || fl >= 1.0 {
            PhaseState::Molten
        } else if fl > 0.0 {
            PhaseState::Mushy
        } else if molten_once {
            PhaseState::Resolidified
        } else {
            PhaseState::Solid
        }
    }

    /// The state a frame's `state` value stands for (None for NaN, a particle without thermal
    /// state, or a value no state has).
    pub fn from_code(code: f64) -> Option<Self> {
        Self::ALL.into_iter().find(|s| *s as u8 as f64 == code)
    }

    /// Its name in legends and tables.
    pub fn name(self) -> &'static str {
        match self {
            PhaseState::Solid => "solid",
            PhaseState::Mushy => "mushy",
            PhaseState::Molten => "molten",
            PhaseState::Resolidified => "re-solidified",
        }
    }
}

impl<const D: usize> Thermal<D> {
    /// The per-particle fields the thermal module writes to frames: `temperature`,
    /// `liquid_fraction`, `state` (the [`PhaseState`] code, NaN where inactive) and, with
    /// `molten_once`, the flag of what has been fully molten at some step (1; re-solidified slag
    /// among flux grains).
    pub fn frame_fields(&self, parts: &Particles<D>, molten_once: bool) -> Vec<(String, Vec<f64>)> {
        let fl = self.liquid_fraction(parts);
        let state = (0..parts.len())
            .map(|a| {
                if parts.thermal.active[a] {
                    PhaseState::of(parts.kind[a], fl[a], parts.thermal.molten_once[a]) as u8 as f64
                } else {
                    f64::NAN
                }
            })
            .collect();
        let mut fields = vec![
            ("temperature".to_string(), parts.thermal.temperature.clone()),
            ("liquid_fraction".to_string(), fl),
            ("state".to_string(), state),
        ];
        if molten_once {
            let molten = parts
                .thermal
                .molten_once
                .iter()
                .map(|&m| if m { 1.0 } else { 0.0 })
                .collect();
            fields.push(("molten_once".to_string(), molten));
        }
        fields
    }
}
