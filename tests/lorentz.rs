//! The Lorentz force (issue 16, G12) against independent references: Bessel functions and the
//! Kou & Sun (1985) integrals from mpmath (30 and 25 digits), the Gaussian surface current that
//! the model starts from, Ampère's law and ∇·j = 0 by quadratures and differences written here,
//! and the pinch pressure μ0 I²/(4π² R²) of a current-carrying liquid column.

use isph::models::{CurrentShape, Lorentz, LorentzSpec, MU_0, bessel_j, kou_sun};
use isph::particles::Kind;
use isph::scene::Scene;
use isph::sim::Simulation;
use std::f64::consts::PI;

const I: f64 = 250.0;
const SIGMA: f64 = 1.5e-3;
const C: f64 = 5e-3;

/// J₀ and J₁ on both sides of the switch to the asymptotic expansion (x = 25), against mpmath's
/// `besselj` at 30 digits, to 1e-13.
#[test]
#[allow(clippy::excessive_precision)]
fn bessel_functions_match_mpmath() {
    let table = [
        (0.5, 0.938_469_807_240_812_9, 0.242_268_457_674_873_89),
        (1.0, 0.765_197_686_557_966_55, 0.440_050_585_744_933_52),
        (10.0, -0.245_935_764_451_348_34, 0.043_472_746_168_861_437),
        (24.9, 0.083_245_968_353_015_49, -0.134_855_699_531_408_87),
        (25.1, 0.108_275_671_499_949_45, -0.114_634_784_134_422_57),
        (30.0, -0.086_367_983_581_040_211, -0.118_751_062_616_622_94),
        (100.0, 0.019_985_850_304_223_122, -0.077_145_352_014_112_158),
    ];
    for (x, j0, j1) in table {
        let (a, b) = (bessel_j(0, x), bessel_j(1, x));
        assert!((a - j0).abs() < 1e-13, "J0({x}) = {a} vs {j0}");
        assert!((b - j1).abs() < 1e-13, "J1({x}) = {b} vs {j1}");
    }
}

/// The integrals at three points against mpmath's `quad` of the same integrands (25 digits), to
/// 1e-9 of the peak current density (j) and 1e-8 relative (B); and at the surface j_z is the Gaussian I/(2πσ²) e^{−r²/2σ²} the model is built
/// on (the Hankel transform of the Gaussian), to 1e-9 of its peak.
#[test]
#[allow(clippy::excessive_precision)]
fn kou_sun_integrals_match_an_independent_quadrature() {
    let reference = [
        (
            1e-3,
            1e-3,
            7_053_378.082_174_93,
            2_581_522.770_916_92,
            0.004_779_482_888_828_27,
        ),
        (
            3e-3,
            2.5e-3,
            1_384_277.412_170_69,
            1_750_176.621_109_78,
            0.003_942_939_556_500_57,
        ),
        (
            8e-3,
            0.5e-3,
            18_594.482_635_602_5,
            1_054_722.266_784_36,
            0.005_585_836_513_765_43,
        ),
    ];
    for (r, z, jz, jr, b) in reference {
        let f = kou_sun(I, SIGMA, C, r, z, 2000);
        println!(
            "r {r} ζ {z}: j_z {:.6e} ({jz:.6e}), j_r {:.6e} ({jr:.6e}), B {:.6e} ({b:.6e})",
            f.j_z, f.j_r, f.b_theta
        );
        let peak = I / (2.0 * PI * SIGMA * SIGMA);
        assert!((f.j_z - jz).abs() < 1e-9 * peak, "j_z {} vs {jz}", f.j_z);
        assert!((f.j_r - jr).abs() < 1e-9 * peak, "j_r {} vs {jr}", f.j_r);
        assert!((f.b_theta / b - 1.0).abs() < 1e-8);
    }
    let peak = I / (2.0 * PI * SIGMA * SIGMA);
    for r in [0.0, SIGMA, 2.0 * SIGMA, 4.0 * SIGMA] {
        let f = kou_sun(I, SIGMA, C, r, 0.0, 2000);
        let exact = peak * (-r * r / (2.0 * SIGMA * SIGMA)).exp();
        assert!(
            (f.j_z - exact).abs() < 1e-9 * peak,
            "j_z({r}) {} vs {exact}",
            f.j_z
        );
    }
}

/// Ampère: 2π r B_θ(r, ζ) = μ0 ∫₀^r j_z(r′, ζ) 2π r′ dr′, the right-hand side by Simpson's rule
/// over 400 intervals of j_z, to 1e-6; and charge conservation (1/r) ∂(r j_r)/∂r + ∂j_z/∂ζ = 0 by
/// central differences (step 1 µm) to 1e-5 of j_z's peak over σ.
#[test]
fn the_current_satisfies_ampere_and_conservation() {
    for (r, z) in [(1e-3, 0.5e-3), (2.5e-3, 2e-3), (6e-3, 4e-3)] {
        let n = 400;
        let h = r / n as f64;
        let enclosed: f64 = (0..=n)
            .map(|k| {
                let w = if k == 0 || k == n {
                    1.0
                } else if k % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                let rr = k as f64 * h;
                w * kou_sun(I, SIGMA, C, rr, z, 2000).j_z * 2.0 * PI * rr
            })
            .sum::<f64>()
            * h
            / 3.0;
        let b = kou_sun(I, SIGMA, C, r, z, 2000).b_theta;
        let lhs = 2.0 * PI * r * b;
        let rhs = MU_0 * enclosed;
        println!("Ampère at r {r}, ζ {z}: 2πrB {lhs:.10e}, μ0 I_enc {rhs:.10e}");
        assert!((lhs / rhs - 1.0).abs() < 1e-6);
        let d = 1e-6;
        let flux = |rr: f64| rr * kou_sun(I, SIGMA, C, rr, z, 2000).j_r;
        let div = (flux(r + d) - flux(r - d)) / (2.0 * d) / r
            + (kou_sun(I, SIGMA, C, r, z + d, 2000).j_z - kou_sun(I, SIGMA, C, r, z - d, 2000).j_z)
                / (2.0 * d);
        let scale = I / (2.0 * PI * SIGMA * SIGMA) / SIGMA;
        assert!(div.abs() < 1e-5 * scale, "∇·j = {div} ({scale})");
    }
}

/// A liquid column (ρ 7000, Δx = 0.5 mm) carrying 250 A uniformly in r < R = 5 mm, in a tube of
/// radius 7.5 mm, periodic along its axis, without gravity: j × B = −μ0 I² r/(2π² R⁴) r̂ is a
/// gradient, and the projection's pressure rises to the axis as p(0) − p(r) = μ0 I² r²/(4π² R⁴)
/// (the pinch: 79.6 Pa across the column). Fitted over r < 4.5 mm after the first step from rest:
/// within 3 % (the aim of welding_scenes.md, G12). The force jumps from μ0 I²/(2π² R³) to 0 across
/// the current's edge, which the lattice cuts as a staircase: the part of that jump that is no
/// discrete gradient accelerates the edge particles at 2.4 m/s² (about half the edge force), so
/// the column is not at rest over many steps; a Gaussian current (the arc's) has no edge.
#[test]
fn a_current_carrying_column_holds_the_pinch_pressure() {
    let text = r#"
dim = 3
dx = 0.0005
kernel = "wendland_c2"
h_over_dx = 1.3
[domain]
min = [-0.01, -0.01, 0.0]
max = [0.01, 0.01, 0.005]
periodic = [false, false, true]
[time]
t_end = 0.02
output_interval = 0.02
dt = 1e-3
[[materials]]
name = "steel"
density = 7000.0
viscosity = 0.006
[[bodies]]
name = "melt"
kind = "fluid"
material = "steel"
shape = { type = "cylinder", base = [0.0, 0.0, 0.0], axis = [0.0, 0.0, 1.0], radius = 0.0075, length = 0.005 }
[[bodies]]
name = "tube"
kind = "wall"
material = "steel"
shape = { type = "cylinder", base = [0.0, 0.0, 0.0], axis = [0.0, 0.0, 1.0], radius = 0.0092, length = 0.005 }
exclude = [{ type = "cylinder", base = [0.0, 0.0, -0.001], axis = [0.0, 0.0, 1.0], radius = 0.0077, length = 0.007 }]
[[regions]]
name = "arc"
shape = { type = "cylinder", base = [0.0, 0.0, 0.0], axis = [0.0, 0.0, 1.0], radius = 0.005, length = 0.005 }
[lorentz]
region = "arc"
surface = 0.005
current = 250.0
shape = { type = "column", radius = 0.005 }
[fluid]
scheme = "ppe"
solver = "cholesky"
free_surface = false
source = "divergence_free"
"#;
    let scene = Scene::parse(text, "pinch", &[]).unwrap();
    scene.validate().unwrap();
    let mut sim = Simulation::<3>::new(scene).unwrap();
    let record = sim.step_once().unwrap();
    assert!(record.dt > 0.0);
    let p = &sim.particles;
    // Least squares p = p0 − k r² over the melt.
    let (mut n, mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for a in (0..p.len()).filter(|&a| p.kind[a] == Kind::Fluid) {
        let r2 = p.x[a][0].powi(2) + p.x[a][1].powi(2);
        if r2 > 0.0045f64.powi(2) {
            continue;
        }
        n += 1.0;
        sx += r2;
        sy += p.p[a];
        sxx += r2 * r2;
        sxy += r2 * p.p[a];
    }
    let slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
    let r = 0.005f64;
    let across = -slope * r * r;
    let exact = MU_0 * I * I / (4.0 * PI * PI * r * r);
    let fastest = p.v.iter().map(|v| v.norm()).fold(0.0, f64::max);
    println!(
        "pinch: p(0) − p(R) {across:.2} Pa vs μ0 I²/(4π²R²) {exact:.2} Pa ({:+.2} %), fastest {fastest:.2e} m/s",
        100.0 * (across / exact - 1.0)
    );
    assert!((across / exact - 1.0).abs() < 0.03, "{across} Pa");
}

/// The run's table of the Gaussian current (spacing σ/20 × c/40, bilinear) against the direct
/// integrals between its nodes: within 1e-3 of the peak current density and of the largest field.
#[test]
fn the_tabulated_current_follows_the_integrals() {
    let spec = LorentzSpec {
        region: "arc".into(),
        surface: 0.0,
        current: I,
        shape: CurrentShape::Gaussian {
            sigma: SIGMA,
            thickness: C,
        },
        materials: vec![],
    };
    let lorentz = Lorentz::new(&spec, &["arc".to_string()], &[], 0.02);
    let peak = I / (2.0 * PI * SIGMA * SIGMA);
    let b_peak = (0..100)
        .map(|k| kou_sun(I, SIGMA, C, k as f64 * 1e-4, 0.0, 2000).b_theta)
        .fold(0.0, f64::max);
    let mut worst = (0.0f64, 0.0f64);
    for (r, z) in [
        (3.3e-4, 1.1e-4),
        (1.27e-3, 7.7e-4),
        (2.9e-3, 2.31e-3),
        (6.1e-3, 4.4e-3),
    ] {
        let (t, d) = (lorentz.field(r, z), kou_sun(I, SIGMA, C, r, z, 2000));
        worst.0 = worst
            .0
            .max((t.j_z - d.j_z).abs().max((t.j_r - d.j_r).abs()) / peak);
        worst.1 = worst.1.max((t.b_theta - d.b_theta).abs() / b_peak);
    }
    println!(
        "table vs integrals: j {:.2e} of the peak, B {:.2e} of the largest",
        worst.0, worst.1
    );
    assert!(worst.0 < 1e-3 && worst.1 < 1e-3, "{worst:?}");
}
