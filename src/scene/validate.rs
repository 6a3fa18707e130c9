//! Scene validation: every value that can be checked without building particles, each error
//! naming the key, the value and what is allowed.

use super::*;
use crate::setup::in_range;

/// Most steps a fixed `time.dt` may take to `t_end` without `time.max_steps` (issue 18: absurd
/// runs are refused with the number).
pub const MAX_FIXED_STEPS: f64 = 1e9;

impl Scene {
    /// Checks every value that can be checked without building particles.
    pub fn validate(&self) -> Result<(), SceneError> {
        if self.dim != 2 && self.dim != 3 {
            return Err(SceneError::invalid("dim", self.dim, "must be 2 or 3"));
        }
        positive("dx", self.dx)?;
        in_range("h_over_dx", self.h_over_dx, 1.0, 3.0, " (1.2–1.5 is usual)")?;
        if let Some(skin) = self.neighbour_skin {
            in_range("neighbour_skin", skin, 0.0, 0.5, " (of the radius)")?;
        }
        if let Some(g) = &self.gravity {
            vector("gravity", g, self.dim)?;
        }
        let d = &self.domain;
        vector("domain.min", &d.min, self.dim)?;
        vector("domain.max", &d.max, self.dim)?;
        for k in 0..self.dim {
            if d.max[k] <= d.min[k] {
                return Err(SceneError::invalid(
                    format!("domain.max[{k}]"),
                    d.max[k],
                    format!("must exceed domain.min[{k}] = {}", d.min[k]),
                ));
            }
        }
        if let Some(p) = &d.periodic {
            if p.len() != self.dim {
                return Err(SceneError::invalid(
                    "domain.periodic",
                    p,
                    format!("must have {} entries (dim)", self.dim),
                ));
            }
            let support = 2.0 * self.h();
            for k in 0..self.dim {
                if p[k] && d.max[k] - d.min[k] < 3.0 * support {
                    return Err(SceneError::invalid(
                        format!("domain.periodic[{k}]"),
                        true,
                        format!(
                            "a periodic axis must be at least 3 kernel supports long ({:.4e} m); it is {:.4e} m",
                            3.0 * support,
                            d.max[k] - d.min[k]
                        ),
                    ));
                }
            }
        }
        let t = &self.time;
        positive("time.t_end", t.t_end)?;
        if let Some(dt) = t.dt {
            positive("time.dt", dt)?;
            // A fixed step that cannot reach t_end in any sane time is a typo, not a run:
            // refused unless time.max_steps bounds the run explicitly.
            let steps = (t.t_end / dt).ceil();
            if steps > MAX_FIXED_STEPS && t.max_steps.is_none() {
                return Err(SceneError::invalid(
                    "time.dt",
                    dt,
                    format!(
                        "gives {steps:.3e} steps to t_end = {:e} s, more than {MAX_FIXED_STEPS:.0e} \
                         (28 h even at 0.1 ms a step); raise time.dt, lower time.t_end, or set \
                         time.max_steps to run that many steps anyway",
                        t.t_end
                    ),
                ));
            }
        }
        if let Some(c) = t.cfl
            && !(c > 0.0 && c <= 1.0)
        {
            return Err(SceneError::invalid("time.cfl", c, "must be in (0, 1]"));
        }
        positive("time.output_interval", t.output_interval)?;
        if t.start_after_melted == Some(0) {
            return Err(SceneError::invalid(
                "time.start_after_melted",
                0,
                "must be ≥ 1 (leave it out to start at once)",
            ));
        }
        if t.start_after_melted.is_some() && self.thermal.is_none() {
            return Err(SceneError::invalid(
                "time.start_after_melted",
                t.start_after_melted,
                "counts molten particles: the scene needs a [thermal] table",
            ));
        }
        if let Some(c) = t.checkpoint_interval {
            positive("time.checkpoint_interval", c)?;
        }
        if t.max_steps == Some(0) {
            return Err(SceneError::invalid("time.max_steps", 0, "must be ≥ 1"));
        }
        if self.materials.is_empty() {
            return Err(SceneError::invalid(
                "materials",
                "[]",
                "at least one [[materials]] entry is needed",
            ));
        }
        for (i, m) in self.materials.iter().enumerate() {
            positive(&format!("materials[{i}].density"), m.density)?;
            if !(m.viscosity >= 0.0 && m.viscosity.is_finite()) {
                return Err(SceneError::invalid(
                    format!("materials[{i}].viscosity"),
                    m.viscosity,
                    "must be ≥ 0 and finite",
                ));
            }
            match (m.thermal_expansion, m.reference_temperature) {
                (None, None) => {}
                (Some(beta), Some(t0)) => {
                    if !beta.is_finite() {
                        return Err(SceneError::invalid(
                            format!("materials[{i}].thermal_expansion"),
                            beta,
                            "must be finite",
                        ));
                    }
                    positive(&format!("materials[{i}].reference_temperature"), t0)?;
                    if self.thermal.is_none() || self.fluid.is_none() {
                        return Err(SceneError::invalid(
                            format!("materials[{i}].thermal_expansion"),
                            beta,
                            "buoyancy needs [fluid] and [thermal] tables",
                        ));
                    }
                }
                _ => {
                    return Err(SceneError::invalid(
                        format!("materials[{i}].thermal_expansion"),
                        format!("{:?}", m.thermal_expansion),
                        "give thermal_expansion and reference_temperature together",
                    ));
                }
            }
            if self.materials[..i].iter().any(|o| o.name == m.name) {
                return Err(SceneError::invalid(
                    format!("materials[{i}].name"),
                    &m.name,
                    "material names must be unique",
                ));
            }
        }
        if !self.body_forces.is_empty() && self.fluid.is_none() {
            return Err(SceneError::invalid(
                "body_forces",
                self.body_forces.len(),
                "act on fluid particles: the scene needs a [fluid] table",
            ));
        }
        for (i, f) in self.body_forces.iter().enumerate() {
            vector(
                &format!("body_forces[{i}].acceleration"),
                &f.acceleration,
                self.dim,
            )?;
            for name in &f.bodies {
                if !self.bodies.iter().any(|b| &b.name == name) {
                    let names: Vec<&str> = self.bodies.iter().map(|b| b.name.as_str()).collect();
                    return Err(SceneError::invalid(
                        format!("body_forces[{i}].bodies"),
                        name,
                        format!("must name a body, one of {names:?}"),
                    ));
                }
            }
        }
        if self.bodies.is_empty() {
            return Err(SceneError::invalid(
                "bodies",
                "[]",
                "at least one [[bodies]] entry is needed",
            ));
        }
        for (i, b) in self.bodies.iter().enumerate() {
            let key = |s: &str| format!("bodies[{i}].{s}");
            if self.material_index(&b.material).is_none() {
                let names: Vec<&str> = self.materials.iter().map(|m| m.name.as_str()).collect();
                return Err(SceneError::invalid(
                    key("material"),
                    &b.material,
                    format!("must name a material, one of {names:?}"),
                ));
            }
            if self.bodies[..i].iter().any(|o| o.name == b.name) {
                return Err(SceneError::invalid(
                    key("name"),
                    &b.name,
                    "body names must be unique",
                ));
            }
            if let Some(v) = &b.velocity {
                vector(&key("velocity"), v, self.dim)?;
            }
            match (&b.motion, b.kind) {
                (Some(m), Kind::Driven) => {
                    vector(&key("motion.velocity"), &m.velocity, self.dim)?;
                    if let Some(s) = &m.surface_velocity {
                        vector(&key("motion.surface_velocity"), s, self.dim)?;
                    }
                    if let Some(r) = m.contact_radius.filter(|r| !(r.is_finite() && *r > 0.0)) {
                        return Err(SceneError::invalid(
                            key("motion.contact_radius"),
                            r,
                            "a contact radius is a positive length [m]",
                        ));
                    }
                    if b.velocity.is_some() {
                        return Err(SceneError::invalid(
                            key("velocity"),
                            b.velocity.as_ref(),
                            "a driven body moves at its motion.velocity; leave `velocity` out",
                        ));
                    }
                }
                (None, Kind::Driven) => {
                    return Err(SceneError::invalid(
                        key("motion"),
                        "absent",
                        "a driven body needs motion = { velocity = [...] } (and optionally surface_velocity)",
                    ));
                }
                (Some(_), kind) => {
                    return Err(SceneError::invalid(
                        key("motion"),
                        kind.name(),
                        "only bodies of kind `driven` have a prescribed motion",
                    ));
                }
                (None, _) => {}
            }
            if let Some(Flow::TaylorGreen { speed }) = b.flow {
                if !speed.is_finite() {
                    return Err(SceneError::invalid(
                        key("flow.speed"),
                        speed,
                        "must be finite",
                    ));
                }
                if self.dim != 2 || !matches!(b.shape, Shape::Box { .. }) {
                    return Err(SceneError::invalid(
                        key("flow"),
                        "taylor_green",
                        "the Taylor–Green flow needs a 2-D scene and a body of shape `box`",
                    ));
                }
            }
            self.validate_shape(&key("shape"), &b.shape)?;
            let excluded =
                (b.exclude.iter().enumerate()).map(|(j, e)| (format!("exclude[{j}]"), e));
            let within = (b.within.iter().enumerate()).map(|(j, w)| (format!("within[{j}]"), w));
            for (name, e) in excluded.chain(within) {
                let k = key(&name);
                if matches!(
                    e,
                    Shape::Container { .. } | Shape::Frame { .. } | Shape::Empty {}
                ) {
                    return Err(SceneError::invalid(
                        format!("{k}.type"),
                        match e {
                            Shape::Frame { .. } => "frame",
                            Shape::Empty {} => "empty",
                            _ => "container",
                        },
                        "an excluded or `within` shape is a box, ball, cylinder or half_ellipsoid",
                    ));
                }
                self.validate_shape(&k, e)?;
            }
        }
        for (i, r) in self.regions.iter().enumerate() {
            r.validate(i, &self.bodies)?;
            self.validate_shape(&format!("regions[{i}].shape"), &r.shape)?;
            if self.regions[..i].iter().any(|o| o.name == r.name) {
                return Err(SceneError::invalid(
                    format!("regions[{i}].name"),
                    &r.name,
                    "region names must be unique",
                ));
            }
        }
        let region_names = self.region_names();
        for (i, h) in self.heat_sources.iter().enumerate() {
            if self.thermal.is_none() {
                return Err(SceneError::invalid(
                    format!("heat_sources[{i}]"),
                    &h.name,
                    "a heat source needs a [thermal] table",
                ));
            }
            h.validate(i, &region_names, &self.materials)?;
            if self.heat_sources[..i].iter().any(|o| o.name == h.name) {
                return Err(SceneError::invalid(
                    format!("heat_sources[{i}].name"),
                    &h.name,
                    "heat source names must be unique",
                ));
            }
        }
        for (i, l) in self.pressure_loads.iter().enumerate() {
            l.validate(i, &region_names, &self.materials)?;
            self.check_pressure_load_scheme(i, l)?;
            if self.pressure_loads[..i].iter().any(|o| o.name == l.name) {
                return Err(SceneError::invalid(
                    format!("pressure_loads[{i}].name"),
                    &l.name,
                    "pressure load names must be unique",
                ));
            }
        }
        if let Some(l) = &self.lorentz {
            l.validate(&region_names, &self.materials, self.dim)?;
            if self.fluid.is_none() {
                return Err(SceneError::invalid(
                    "lorentz",
                    &l.region,
                    "the Lorentz force acts on fluid: the scene needs a [fluid] table",
                ));
            }
        }
        if let Some(d) = &self.droplets {
            d.validate(&self.bodies)?;
            if d.temperature.is_some() && self.thermal.is_none() {
                return Err(SceneError::invalid(
                    "droplets.temperature",
                    d.temperature,
                    "a droplet temperature needs a [thermal] table",
                ));
            }
            if self.fluid.is_none() {
                return Err(SceneError::invalid(
                    "droplets",
                    &d.wire,
                    "droplets are fluid particles: the scene needs a [fluid] table",
                ));
            }
        }
        if let Some(b) = &self.bead {
            b.validate(&self.bodies)?;
        }
        self.check_particle_budget()?;
        if let Some(f) = &self.fluid {
            f.validate()?;
        }
        if let Some(d) = &self.dem {
            d.validate(&self.setup())?;
            // The DEM step follows from the contact law (or dem.dt): one that is zero, that takes
            // more steps to t_end than a fixed time.dt may take, or more sub-steps in one fixed
            // scene step, is a typo, not a run.
            for m in d.material_steps(&self.setup()) {
                let steps = self.time.t_end / m.step;
                let per_step = self.time.dt.map_or(1.0, |dt| dt / m.step);
                let absurd = !(m.step > 0.0 && m.step.is_finite())
                    || (steps > MAX_FIXED_STEPS && self.time.max_steps.is_none())
                    || per_step > MAX_FIXED_STEPS;
                if absurd {
                    let (key, value) = match d.dt {
                        Some(dt) => ("dem.dt".to_string(), dt),
                        None => (format!("dem.materials[{}].stiffness", m.index), m.stiffness),
                    };
                    return Err(SceneError::invalid(
                        key,
                        value,
                        format!(
                            "gives a DEM step of {:.3e} s (contact time {:.3e} s): {steps:.3e} steps \
                             to t_end, {per_step:.3e} in one scene step, beyond {MAX_FIXED_STEPS:.0e}; \
                             lower the stiffness or raise dem.dt (time.max_steps allows many steps \
                             to t_end, not a zero step or that many sub-steps)",
                            m.step, m.contact_time
                        ),
                    ));
                }
            }
            let unresolved = self
                .fluid
                .as_ref()
                .is_some_and(|f| f.grains == crate::fluid::GrainCoupling::Unresolved);
            if unresolved && self.dim != 3 {
                return Err(SceneError::invalid(
                    "dem",
                    "2-D",
                    "the unresolved grain–fluid coupling (Stokes drag of spheres) is a 3-D model; a 2-D scene has both [dem] and [fluid] only with fluid.grains = \"resolved\"",
                ));
            }
            if self.thermal.is_some() && self.dim != 3 {
                return Err(SceneError::invalid(
                    "dem",
                    "[dem] with [thermal]",
                    "grain heat transfer (contact conductance 2 k a, Batchelor & O'Brien) is a 3-D model; a 2-D scene cannot have both",
                ));
            }
        }
        if let Some(t) = &self.thermal {
            t.validate(&self.setup())?;
            for (i, m) in t.materials.iter().enumerate() {
                let key = |s: &str| format!("thermal.materials[{i}].{s}");
                if m.melts_to == Some(crate::thermal::spec::MeltsTo::Fluid) && self.fluid.is_none()
                {
                    return Err(SceneError::invalid(
                        key("melts_to"),
                        "fluid",
                        "a melt can only become fluid in a scene with a [fluid] table",
                    ));
                }
                if m.solidifies_to == crate::thermal::spec::SolidifiesTo::Grain
                    && !self
                        .dem
                        .as_ref()
                        .is_some_and(|d| d.materials.iter().any(|g| g.material == m.material))
                {
                    return Err(SceneError::invalid(
                        key("solidifies_to"),
                        "grain",
                        "needs a [[dem.materials]] entry for the material",
                    ));
                }
            }
            if self.fluid.is_none() && self.time.dt.is_none() {
                return Err(SceneError::invalid(
                    "time.dt",
                    "absent",
                    "a thermal scene without [fluid] needs a fixed time.dt (the implicit solve has no stability limit to take it from)",
                ));
            }
        }
        Ok(())
    }
}

impl Scene {
    /// Checks one shape's values; `key` is its key path (`bodies[2].shape`).
    fn validate_shape(&self, key: &str, shape: &Shape) -> Result<(), SceneError> {
        let key = |s: &str| format!("{key}.{s}");
        match shape {
            Shape::Box { min, max } | Shape::Container { min, max, .. } => {
                vector(&key("min"), min, self.dim)?;
                vector(&key("max"), max, self.dim)?;
                for k in 0..self.dim {
                    if max[k] <= min[k] {
                        return Err(SceneError::invalid(
                            key(&format!("max[{k}]")),
                            max[k],
                            format!("must exceed {}", key(&format!("min[{k}] = {}", min[k]))),
                        ));
                    }
                    if (max[k] - min[k]) / self.dx < 0.5 {
                        return Err(SceneError::invalid(
                            key(&format!("max[{k}]")),
                            max[k],
                            format!(
                                "the box is thinner than half a particle spacing (dx = {}) along axis {k}",
                                self.dx
                            ),
                        ));
                    }
                }
                if let Shape::Container { layers, .. } = shape
                    && !(1..=10).contains(layers)
                {
                    return Err(SceneError::invalid(
                        key("layers"),
                        layers,
                        "must be in 1..=10",
                    ));
                }
            }
            Shape::Ball { centre, radius } => {
                vector(&key("centre"), centre, self.dim)?;
                positive(&key("radius"), *radius)?;
            }
            Shape::Cylinder {
                base,
                axis,
                radius,
                length,
            } => {
                vector(&key("base"), base, self.dim)?;
                vector(&key("axis"), axis, self.dim)?;
                if axis.iter().all(|a| *a == 0.0) {
                    return Err(SceneError::invalid(key("axis"), axis, "must not be zero"));
                }
                positive(&key("radius"), *radius)?;
                positive(&key("length"), *length)?;
            }
            Shape::HalfEllipsoid {
                centre,
                semi_axes,
                up,
            } => {
                vector(&key("centre"), centre, self.dim)?;
                vector(&key("semi_axes"), semi_axes, self.dim)?;
                for (k, l) in semi_axes.iter().enumerate() {
                    positive(&key(&format!("semi_axes[{k}]")), *l)?;
                }
                if Face::parse(up, self.dim).is_none() {
                    return Err(SceneError::invalid(
                        key("up"),
                        up,
                        format!(
                            "must be one of x+, x-, y+, y-{}",
                            if self.dim == 3 { ", z+, z-" } else { "" }
                        ),
                    ));
                }
            }
            Shape::Empty {} => {}
            Shape::Frame { file, body, time } => {
                if file.is_empty() {
                    return Err(SceneError::invalid(
                        key("file"),
                        file,
                        "must name a run file",
                    ));
                }
                if body.is_empty() {
                    return Err(SceneError::invalid(
                        key("body"),
                        body,
                        "must name a body of that run",
                    ));
                }
                if let Some(t) = time
                    && !(t.is_finite() && *t >= 0.0)
                {
                    return Err(SceneError::invalid(
                        key("time"),
                        t,
                        "must be ≥ 0 and finite",
                    ));
                }
            }
        }
        Ok(())
    }
}

impl Scene {
    /// Pressure loads act on fluid only as the projection's Dirichlet surface value: with
    /// `homogenise` or `wcsph`, a load that may select fluid (materials of fluid bodies, or that
    /// melt into fluid; all materials when the list is empty) would silently do nothing to it.
    fn check_pressure_load_scheme(
        &self,
        i: usize,
        load: &crate::models::PressureLoadSpec,
    ) -> Result<(), SceneError> {
        let Some(fluid) = &self.fluid else {
            return Ok(());
        };
        if fluid.scheme == crate::fluid::SchemeKind::Ppe {
            return Ok(());
        }
        let can_be_fluid = |name: &str| {
            self.bodies
                .iter()
                .any(|b| b.kind == Kind::Fluid && b.material == name)
                || self.thermal.as_ref().is_some_and(|t| {
                    t.materials.iter().any(|m| {
                        m.material == name && m.melting_point.is_some() && t.melts_to_fluid(m, true)
                    })
                })
        };
        let selects_fluid = if load.materials.is_empty() {
            self.materials.iter().any(|m| can_be_fluid(&m.name))
        } else {
            load.materials.iter().any(|m| can_be_fluid(m))
        };
        if selects_fluid {
            return Err(SceneError::invalid(
                format!("pressure_loads[{i}].materials"),
                format!("{:?}", load.materials),
                format!(
                    "may select fluid, which feels a pressure load only through the projection's free-surface value: use fluid.scheme = \"ppe\", or list only grain materials (scheme {:?} does not take it)",
                    fluid.scheme
                ),
            ));
        }
        Ok(())
    }
}
