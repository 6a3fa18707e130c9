//! Material model of the enthalpy formulation: specific enthalpy ↔ temperature, liquid fraction,
//! conductivity and heat capacity per phase (Monaghan, Huppert & Worster 2005; methods.md §4.3).
//!
//! Reference h = 0 at T = 0 K. Melting at T_m with latent heat L:
//! h(T) = c_s T below T_m, h ∈ [h_s, h_l] = [c_s T_m, c_s T_m + L] on the plateau, h_l + c_l (T − T_m)
//! above. The plateau is given the width [`PLATEAU_WIDTH`] (1 mK): T = T_m + δ (h − h_s)/L on it, so
//! that T(h) is continuous and strictly increasing and its derivative, which the implicit step
//! linearises with, is the one of the map itself (with a strictly isothermal plateau the iteration
//! cycles at the ends of the plateau with a residual floor of a few µK). Without latent heat there
//! is no plateau: T(h) runs on from T_m continuously.

/// A conductivity: constant, or piecewise linear in temperature through `(T, k)` points (held
/// constant beyond the first and last point).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(untagged)]
pub enum Conductivity {
    /// k [W/(m·K)].
    Constant(f64),
    /// `[[T, k], …]`, T ascending [K, W/(m·K)].
    Table(Vec<[f64; 2]>),
}

impl Conductivity {
    /// k at temperature `t`.
    pub fn at(&self, t: f64) -> f64 {
        match self {
            Conductivity::Constant(k) => *k,
            Conductivity::Table(pts) => crate::setup::piecewise_linear(pts, t),
        }
    }

    /// Checks positivity and ascending temperatures; `Err` says what is wrong.
    pub fn check(&self) -> Result<(), String> {
        match self {
            Conductivity::Constant(k) if *k > 0.0 && k.is_finite() => Ok(()),
            Conductivity::Constant(_) => Err("must be > 0 and finite".into()),
            Conductivity::Table(pts) => {
                if pts.is_empty() {
                    return Err("a table needs at least one [T, k] point".into());
                }
                if pts
                    .iter()
                    .any(|p| !(p[1] > 0.0 && p[1].is_finite() && p[0].is_finite()))
                {
                    return Err("every k must be > 0 and every T finite".into());
                }
                if pts.windows(2).any(|w| w[1][0] <= w[0][0]) {
                    return Err("temperatures must be strictly ascending".into());
                }
                Ok(())
            }
        }
    }
}

/// The thermal properties of one material, resolved from the scene.
#[derive(Debug, Clone, PartialEq)]
pub struct Phase {
    /// Solid (or only) conductivity.
    pub k_solid: Conductivity,
    /// Liquid conductivity.
    pub k_liquid: Conductivity,
    /// Conductivity once solid again after melting (re-solidified slag); `None`: the solid's.
    pub k_resolidified: Option<Conductivity>,
    /// Solid specific heat c_s [J/(kg·K)].
    pub c_solid: f64,
    /// Liquid specific heat c_l [J/(kg·K)].
    pub c_liquid: f64,
    /// Melting point T_m [K]; `None`: no phase change.
    pub melting_point: Option<f64>,
    /// Latent heat L [J/kg].
    pub latent_heat: f64,
}

/// Width δ [K] of the melting plateau: a melting particle stays within δ of T_m while it takes up
/// its latent heat (apparent capacity L / δ on the plateau).
pub const PLATEAU_WIDTH: f64 = 1e-3;

/// The plateau's width for h_s and h_l: [`PLATEAU_WIDTH`], or none without latent heat, where T(h)
/// must run on continuously from T_m (a step of δ at h_s left the Newton loop cycling across it,
/// 0.14 K off after 50 iterations: `tests/phase_rules.rs`).
fn plateau_width(hs: f64, hl: f64) -> f64 {
    if hl > hs { PLATEAU_WIDTH } else { 0.0 }
}

impl Phase {
    /// h_s = c_s T_m and h_l = h_s + L, or `None` without phase change.
    pub fn plateau(&self) -> Option<(f64, f64)> {
        self.melting_point.map(|tm| {
            let hs = self.c_solid * tm;
            (hs, hs + self.latent_heat)
        })
    }

    /// Specific enthalpy at temperature `t` in the phase that temperature implies; at exactly T_m
    /// `liquid_fraction` picks the point on the plateau.
    pub fn enthalpy(&self, t: f64, liquid_fraction: f64) -> f64 {
        match (self.melting_point, self.plateau()) {
            (Some(tm), Some((hs, hl))) => {
                let width = plateau_width(hs, hl);
                if t < tm {
                    self.c_solid * t
                } else if t > tm + width {
                    hl + self.c_liquid * (t - tm - width).max(0.0)
                } else if t == tm {
                    hs + liquid_fraction.clamp(0.0, 1.0) * (hl - hs)
                } else {
                    hs + (t - tm) / PLATEAU_WIDTH * (hl - hs)
                }
            }
            _ => self.c_solid * t,
        }
    }

    /// Temperature of specific enthalpy `h` (methods.md §4.3).
    pub fn temperature(&self, h: f64) -> f64 {
        match (self.melting_point, self.plateau()) {
            (Some(tm), Some((hs, hl))) => {
                if h < hs {
                    h / self.c_solid
                } else if h <= hl && hl > hs {
                    tm + PLATEAU_WIDTH * (h - hs) / (hl - hs)
                } else {
                    tm + plateau_width(hs, hl) + (h - hl).max(0.0) / self.c_liquid
                }
            }
            _ => h / self.c_solid,
        }
    }

    /// Liquid fraction f_l = clamp((h − h_s)/L, 0, 1); 0 without phase change.
    pub fn liquid_fraction(&self, h: f64) -> f64 {
        match self.plateau() {
            Some((hs, hl)) if hl > hs => ((h - hs) / (hl - hs)).clamp(0.0, 1.0),
            Some((hs, _)) if h > hs => 1.0,
            _ => 0.0,
        }
    }

    /// dh/dT at `h`, with which h is linearised: c_s, c_l, or L / [`PLATEAU_WIDTH`] on the plateau.
    pub fn capacity(&self, h: f64) -> f64 {
        match self.plateau() {
            Some((hs, hl)) => {
                if h < hs {
                    self.c_solid
                } else if h < hl {
                    self.latent_heat / PLATEAU_WIDTH
                } else {
                    self.c_liquid
                }
            }
            None => self.c_solid,
        }
    }

    /// Sensible heat capacity of the phase at `h` (for temperature-equivalent residuals).
    pub fn sensible_capacity(&self, h: f64) -> f64 {
        if self.liquid_fraction(h) >= 1.0 {
            self.c_liquid
        } else {
            self.c_solid
        }
    }

    /// Conductivity at temperature `t` and liquid fraction `fl`: k = f_l k_l + (1 − f_l) k_s
    /// (methods.md §4.3).
    pub fn conductivity(&self, t: f64, fl: f64) -> f64 {
        self.conductivity_of(t, fl, false)
    }

    /// The same for a particle that has (`molten_once`) or has not been fully molten before: its
    /// solid part is then re-solidified material (flux → molten slag → re-solidified slag).
    pub fn conductivity_of(&self, t: f64, fl: f64, molten_once: bool) -> f64 {
        let solid = match (&self.k_resolidified, molten_once) {
            (Some(k), true) => k,
            _ => &self.k_solid,
        };
        if fl <= 0.0 {
            solid.at(t)
        } else if fl >= 1.0 {
            self.k_liquid.at(t)
        } else {
            fl * self.k_liquid.at(t) + (1.0 - fl) * solid.at(t)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn steel() -> Phase {
        Phase {
            k_solid: Conductivity::Table(vec![[300.0, 30.0], [1800.0, 73.0]]),
            k_liquid: Conductivity::Constant(40.0),
            k_resolidified: None,
            c_solid: 500.0,
            c_liquid: 800.0,
            melting_point: Some(1800.0),
            latent_heat: 2.7e5,
        }
    }

    /// h(T) and T(h) are inverse to round-off on each branch and f_l runs 0 → 1 over the plateau.
    #[test]
    fn enthalpy_and_temperature_are_inverse() {
        let m = steel();
        for t in [300.0, 1000.0, 1799.9, 1800.0005, 1800.1, 2500.0] {
            let h = m.enthalpy(t, 0.0);
            assert!((m.temperature(h) - t).abs() < 1e-9 * t, "T = {t}");
        }
        let (hs, hl) = m.plateau().unwrap();
        assert_eq!(hl - hs, 2.7e5);
        assert!((m.temperature(0.5 * (hs + hl)) - 1800.0 - 0.5 * PLATEAU_WIDTH).abs() < 1e-9);
        assert!((m.liquid_fraction(hs + 0.25 * 2.7e5) - 0.25).abs() < 1e-12);
        assert_eq!(m.liquid_fraction(hs - 1.0), 0.0);
        assert_eq!(m.liquid_fraction(hl + 1.0), 1.0);
    }

    /// The table interpolates linearly and holds its end values (30 → 73 W/(m·K) over 300–1800 K).
    #[test]
    fn conductivity_table_interpolates() {
        let m = steel();
        assert_eq!(m.k_solid.at(100.0), 30.0);
        assert!((m.k_solid.at(1050.0) - 51.5).abs() < 1e-12);
        assert_eq!(m.k_solid.at(2000.0), 73.0);
        assert!((m.conductivity(1800.0, 0.5) - 56.5).abs() < 1e-12);
        assert!(
            Conductivity::Table(vec![[1.0, 1.0], [1.0, 2.0]])
                .check()
                .is_err()
        );
    }
}
