//! Linear stability of one time step about a state at rest: the Jacobian of the step map
//! (positions and velocities of the fluid particles → the same after one step of fixed Δt), built
//! by central differences, and its eigenvalues. A modulus above 1 is a mode that grows from
//! round-off. A consistent scheme's growth per unit time, ln|λ|/Δt, vanishes as Δt → 0; a growth
//! factor per *step* that stays fixed as Δt shrinks is a term of the step that acts once per step
//! (the time-step analogue of a one-step consistency check). 2-D scenes.

use super::StudyError;
use crate::particles::Kind;
use crate::scene::Scene;
use crate::sim::Simulation;
use faer::Mat;
use faer::linalg::solvers::Eigen;

/// The linearised step of a scene's initial state.
pub struct StepJacobian {
    /// Jacobian, 4 unknowns per fluid particle (x, y in units of Δx; vx, vy in Δx/Δt), in the
    /// order of [`Self::fluid`].
    pub matrix: Mat<f64>,
    /// The step length [s].
    pub dt: f64,
    /// The fluid particles, in the order of the unknowns.
    pub fluid: Vec<usize>,
    /// Height of each fluid particle at rest [m].
    pub heights: Vec<f64>,
}

/// One eigenvalue of the step map.
#[derive(Debug, Clone, Copy)]
pub struct Mode {
    /// Real and imaginary part.
    pub re: f64,
    pub im: f64,
    /// Column of its eigenvector in [`Eigenpairs::vectors`].
    pub column: usize,
}

impl Mode {
    /// |λ|.
    pub fn modulus(&self) -> f64 {
        self.re.hypot(self.im)
    }
    /// Growth per unit time ln|λ|/Δt [1/s].
    pub fn rate(&self, dt: f64) -> f64 {
        self.modulus().ln() / dt
    }
}

/// Eigenvalues (largest modulus first) and eigenvectors of a step Jacobian.
pub struct Eigenpairs {
    /// The eigenvalues, largest modulus first.
    pub modes: Vec<Mode>,
    /// The eigenvectors, one column each (complex: (re, im)).
    pub vectors: Vec<Vec<(f64, f64)>>,
}

/// Relative size of the central-difference perturbation, in Δx and Δx/Δt.
const PERTURBATION: f64 = 1e-6;

/// The Jacobian of one step of the scene's time step (its `time.dt` when set, else the step the
/// CFL rule gives at t = 0) about its initial state.
pub fn step_jacobian(scene: &Scene) -> Result<StepJacobian, StudyError> {
    if scene.dim != 2 {
        return Err(StudyError::Study(format!(
            "the step Jacobian takes 2-D scenes (dim = {})",
            scene.dim
        )));
    }
    let probe = Simulation::<2>::new(scene.clone())?;
    let dt = probe.next_dt();
    let dx = scene.dx;
    let fluid: Vec<usize> = (0..probe.particles.len())
        .filter(|&i| probe.particles.kind[i] == Kind::Fluid)
        .collect();
    let n = 4 * fluid.len();
    let state = |sim: &Simulation<2>| -> Vec<f64> {
        let mut z = Vec::with_capacity(n);
        for &i in &fluid {
            z.push(sim.particles.x[i][0] / dx);
            z.push(sim.particles.x[i][1] / dx);
            z.push(sim.particles.v[i][0] * dt / dx);
            z.push(sim.particles.v[i][1] * dt / dx);
        }
        z
    };
    let step_from = |j: usize, eps: f64| -> Result<Vec<f64>, StudyError> {
        let mut sim = Simulation::<2>::new(scene.clone())?;
        let i = fluid[j / 4];
        match j % 4 {
            0 => sim.particles.x[i][0] += eps * dx,
            1 => sim.particles.x[i][1] += eps * dx,
            2 => sim.particles.v[i][0] += eps * dx / dt,
            _ => sim.particles.v[i][1] += eps * dx / dt,
        }
        sim.advance(dt)?;
        Ok(state(&sim))
    };
    let mut matrix = Mat::<f64>::zeros(n, n);
    for j in 0..n {
        let plus = step_from(j, PERTURBATION)?;
        let minus = step_from(j, -PERTURBATION)?;
        for k in 0..n {
            matrix[(k, j)] = (plus[k] - minus[k]) / (2.0 * PERTURBATION);
        }
    }
    let heights = fluid.iter().map(|&i| probe.particles.x[i][1]).collect();
    Ok(StepJacobian {
        matrix,
        dt,
        fluid,
        heights,
    })
}

impl StepJacobian {
    /// Its eigenvalues and eigenvectors.
    pub fn eigenpairs(&self) -> Result<Eigenpairs, StudyError> {
        let eig = Eigen::new_from_real(self.matrix.as_ref())
            .map_err(|e| StudyError::Study(format!("eigenvalues of the step Jacobian: {e:?}")))?;
        let s = eig.S();
        let u = eig.U();
        let n = self.matrix.nrows();
        let mut modes: Vec<Mode> = (0..n)
            .map(|k| Mode {
                re: s[k].re,
                im: s[k].im,
                column: k,
            })
            .collect();
        modes.sort_by(|a, b| b.modulus().total_cmp(&a.modulus()));
        let vectors = (0..n)
            .map(|k| (0..n).map(|i| (u[(i, k)].re, u[(i, k)].im)).collect())
            .collect();
        Ok(Eigenpairs { modes, vectors })
    }
}
