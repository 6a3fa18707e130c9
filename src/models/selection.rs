//! Which particles a model acts on (issue 16): the particles inside a region, on its surface
//! shell, or exposed to the outside within it, narrowed to some materials. Heat sources and
//! pressure loads share it.

use super::{Region, exposed};
use crate::operators::Pairs;
use crate::particles::{Particles, Vector};
use crate::setup::{Material, SceneError};
use serde::{Deserialize, Serialize};

/// Which particles a model acts on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Selection {
    /// Inside the region.
    Inside,
    /// On the region's one-spacing surface shell (outside it, inside it grown by Δx).
    Shell,
    /// Exposed to the outside ([`super::exposed`]), within the region grown by Δx on every side.
    Exposed,
    /// Below an isotherm's temperature, touching a particle at or above it (heat sources only).
    Isotherm,
}

/// A model's selection during a run: what, in which region, of which materials.
#[derive(Debug, Clone)]
pub struct Selector {
    select: Selection,
    /// Index of the region in the run's regions.
    region: Option<usize>,
    /// Per scene material: selected.
    on_material: Vec<bool>,
}

impl Selector {
    /// The selector of an entry's `select`, `region` and `materials` for a scene whose regions
    /// and materials are named so.
    pub fn new(
        select: Selection,
        region: Option<&String>,
        materials: &[String],
        region_names: &[String],
        scene_materials: &[Material],
    ) -> Self {
        Selector {
            select,
            region: region.and_then(|r| region_names.iter().position(|n| n == r)),
            on_material: scene_materials
                .iter()
                .map(|m| materials.is_empty() || materials.contains(&m.name))
                .collect(),
        }
    }

    /// Checks an entry's selection against the scene: a region for every selection but
    /// `isotherm` (which takes none, and only where `isotherm_allowed`), and known materials.
    /// `key` names the entry, e.g. `heat_sources[0]`.
    pub fn validate(
        key: &str,
        select: Selection,
        region: Option<&String>,
        materials: &[String],
        region_names: &[String],
        scene_materials: &[Material],
        isotherm_allowed: bool,
    ) -> Result<(), SceneError> {
        let k = |s: &str| format!("{key}.{s}");
        match (region, select) {
            (_, Selection::Isotherm) if !isotherm_allowed => {
                return Err(SceneError::invalid(
                    k("select"),
                    "isotherm",
                    "must be inside, shell or exposed",
                ));
            }
            (None, Selection::Isotherm) => {}
            (Some(r), Selection::Isotherm) => {
                return Err(SceneError::invalid(
                    k("region"),
                    r,
                    "an isotherm selection takes no region",
                ));
            }
            (None, _) => {
                return Err(SceneError::invalid(
                    k("region"),
                    "none",
                    "inside, shell and exposed need a region",
                ));
            }
            (Some(r), _) if !region_names.contains(r) => {
                return Err(SceneError::invalid(
                    k("region"),
                    r,
                    "must name a [[regions]] entry",
                ));
            }
            _ => {}
        }
        for m in materials {
            if !scene_materials.iter().any(|x| &x.name == m) {
                return Err(SceneError::invalid(
                    k("materials"),
                    m,
                    "must name a [[materials]] entry",
                ));
            }
        }
        Ok(())
    }

    /// The kind of selection.
    pub fn selection(&self) -> Selection {
        self.select
    }

    /// The selector's region with its offset among the run's `regions`.
    pub fn region<'a, const D: usize>(
        &self,
        regions: &'a [(&'a Region<D>, Vector<D>)],
    ) -> Option<&'a (&'a Region<D>, Vector<D>)> {
        self.region.and_then(|r| regions.get(r))
    }

    /// Whether particle `a` is of a selected material.
    pub fn takes<const D: usize>(&self, parts: &Particles<D>, a: usize) -> bool {
        self.on_material
            .get(parts.material[a] as usize)
            .copied()
            .unwrap_or(false)
    }

    /// The particles of the selected materials inside, on the shell of or exposed within the
    /// region (empty for `isotherm`, which its model selects itself), in order.
    pub fn select<const D: usize>(
        &self,
        parts: &Particles<D>,
        pairs: &Pairs<D>,
        regions: &[(&Region<D>, Vector<D>)],
        dx: f64,
    ) -> Vec<usize> {
        let ids = match (self.select, self.region(regions)) {
            (Selection::Inside, Some((reg, off))) => reg.inside(parts, off, dx),
            (Selection::Shell, Some((reg, off))) => reg.shell(parts, off, dx, dx),
            (Selection::Exposed, Some((reg, off))) => {
                let near = reg.within(parts, off, dx, dx);
                exposed(parts, pairs, dx)
                    .into_iter()
                    .filter(|&a| near[a])
                    .collect()
            }
            _ => Vec::new(),
        };
        ids.into_iter().filter(|&a| self.takes(parts, a)).collect()
    }
}

/// Checks the name of a region or model entry (letters, digits and _; it keys the diagnostics);
/// `key` names the entry, e.g. `regions[0]`.
pub(super) fn check_name(key: &str, name: &str) -> Result<(), SceneError> {
    if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
        return Err(SceneError::invalid(
            format!("{key}.name"),
            name,
            "must be a non-empty name of letters, digits and _",
        ));
    }
    Ok(())
}
