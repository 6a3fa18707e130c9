//! The step's pair cache (issue 14): the kernel terms r_ab, |r_ab|, W, W' and ∇W of every
//! neighbour entry, evaluated once per step, against their evaluation from the positions in every
//! pass (the reference path, `Pairs::geometry = None`).
//! - Every cached term equals the kernel evaluated directly on the minimum-image displacement, in
//!   2-D and 3-D with a periodic axis, bit for bit, in the rows the cache holds and in the others.
//! - Whole steps of a projection, a homogenising and a weakly compressible dam break, of fluid on
//!   resolved grains (melt_on_bed_3d) and of a melting block (fluid and heat) give the same fields
//!   with the cache as without it, bit for bit: the cache holds the very values every pass
//!   evaluated before. (Both paths run the same passes; that the passes themselves are unchanged
//!   was checked frame by frame against the binary before the cache, issue 14's note.)

use isph::kernel::{Kernel, KernelKind};
use isph::neighbours::{Domain, NeighbourList};
use isph::operators::{PairGeometry, PairTerm, Pairs};
use isph::particles::Vector;
use isph::scene::Scene;
use isph::sim::Simulation;
use std::path::Path;

fn scene(file: &str, overrides: &[&str]) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Scene::load(&path, &o).unwrap_or_else(|e| panic!("{file}: {e}"))
}

/// A jittered lattice of `side^D` points of spacing `dx` (a fixed linear congruential jitter of up
/// to ±0.4 dx), in a box periodic along x.
fn cloud<const D: usize>(side: usize, dx: f64) -> (Vec<Vector<D>>, Domain<D>) {
    let mut state: u64 = 0x2545_f491_4f6c_dd1d;
    let mut jitter = || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.8 * dx
    };
    let mut x = Vec::new();
    for m in 0..side.pow(D as u32) {
        let mut p = Vector::<D>::zeros();
        let mut r = m;
        for k in 0..D {
            p[k] = ((r % side) as f64 + 0.5) * dx + jitter();
            r /= side;
        }
        x.push(p);
    }
    let mut periodic = [false; D];
    periodic[0] = true;
    let domain = Domain {
        min: Vector::<D>::repeat(0.0),
        max: Vector::<D>::repeat(side as f64 * dx),
        periodic,
    };
    for p in &mut x {
        domain.wrap(p);
    }
    (x, domain)
}

fn cached_terms_match<const D: usize>(side: usize) {
    let dx = 0.01;
    let (x, domain) = cloud::<D>(side, dx);
    let kernel = Kernel::<D>::new(KernelKind::WendlandC2, 1.3 * dx);
    let nl = NeighbourList::build(&x, kernel.support(), &domain);
    let mut geometry = PairGeometry::default();
    // Two rows of three held, as the fluid's rows among others: the rest is evaluated directly.
    let held: Vec<bool> = (0..x.len()).map(|a| a % 3 != 1).collect();
    geometry.rebuild(&x, &nl, &kernel, &domain, &held);
    let held_entries: usize = (0..x.len())
        .filter(|&a| held[a])
        .map(|a| nl.of(a).len())
        .sum();
    assert_eq!(geometry.len(), held_entries);
    let pairs = Pairs {
        x: &x,
        nl: &nl,
        kernel: &kernel,
        domain: &domain,
        geometry: Some(&geometry),
    };
    let (mut visited, mut across) = (0, 0);
    for a in 0..x.len() {
        let mut k = 0;
        pairs.for_each_term(a, |b, t: &PairTerm<D>| {
            assert_eq!(b, nl.of(a)[k] as usize);
            k += 1;
            // Direct evaluation: the minimum image by hand, then the kernel's own functions.
            let mut d = x[a] - x[b];
            let l = domain.max[0] - domain.min[0];
            if d[0] > 0.5 * l {
                d[0] -= l;
            } else if d[0] < -0.5 * l {
                d[0] += l;
            }
            if (x[a][0] - x[b][0]).abs() > 0.5 * l {
                across += 1;
            }
            let r = d.norm();
            assert_eq!(t.r_ab, d, "r_ab of {a} {b}");
            assert_eq!(t.r, r);
            assert_eq!(t.w, kernel.w(r));
            assert_eq!(t.dw_dr, kernel.dw_dr(r));
            assert_eq!(t.grad, kernel.grad(&d, r));
            visited += 1;
        });
        assert_eq!(k, nl.of(a).len());
    }
    assert_eq!(visited, nl.entries());
    assert!(across > 0, "no pair crossed the periodic boundary");
}

#[test]
fn cached_terms_equal_the_direct_evaluation_2d() {
    cached_terms_match::<2>(40);
}

#[test]
fn cached_terms_equal_the_direct_evaluation_3d() {
    cached_terms_match::<3>(14);
}

/// Largest difference of positions, velocities, pressures, densities and temperatures between
/// two runs of the same scene, each over its own scale (max |field| of the reference, or 1).
fn largest_difference<const D: usize>(a: &Simulation<D>, b: &Simulation<D>) -> f64 {
    let (p, q) = (&a.particles, &b.particles);
    assert_eq!(p.len(), q.len());
    let vector = |u: &[Vector<D>], v: &[Vector<D>]| {
        let scale = u.iter().map(|x| x.norm()).fold(0.0, f64::max).max(1e-300);
        u.iter()
            .zip(v)
            .map(|(x, y)| (x - y).norm() / scale)
            .fold(0.0, f64::max)
    };
    let scalar = |u: &[f64], v: &[f64]| {
        let scale = u.iter().map(|x| x.abs()).fold(0.0, f64::max).max(1e-300);
        u.iter()
            .zip(v)
            .map(|(x, y)| (x - y).abs() / scale)
            .fold(0.0, f64::max)
    };
    [
        vector(&p.x, &q.x),
        vector(&p.v, &q.v),
        scalar(&p.p, &q.p),
        scalar(&p.rho, &q.rho),
        scalar(&p.thermal.temperature, &q.thermal.temperature),
    ]
    .into_iter()
    .fold(0.0, f64::max)
}

fn same_with_and_without_the_cache<const D: usize>(file: &str, overrides: &[&str], steps: usize) {
    let mut cached = Simulation::<D>::new(scene(file, overrides)).unwrap();
    let mut reference = Simulation::<D>::new(scene(file, overrides)).unwrap();
    reference.pair_cache = false;
    for _ in 0..steps {
        let dt = cached.next_dt();
        cached.advance(dt).expect("cached step");
        reference.advance(dt).expect("reference step");
    }
    let diff = largest_difference(&reference, &cached);
    println!("{file} {overrides:?}: {steps} steps, largest relative difference {diff:e}");
    assert!(diff == 0.0, "{file}: {diff}");
}

#[test]
fn projection_steps_are_the_same_with_the_cache() {
    same_with_and_without_the_cache::<2>("cases/dam_break_2d.toml", &[], 40);
}

#[test]
fn homogenise_and_wcsph_steps_are_the_same_with_the_cache() {
    same_with_and_without_the_cache::<2>(
        "cases/dam_break_2d.toml",
        &["fluid.scheme=\"homogenise\""],
        20,
    );
    same_with_and_without_the_cache::<2>(
        "cases/dam_break_2d.toml",
        &["fluid.scheme=\"wcsph\""],
        40,
    );
}

#[test]
fn fluid_grain_and_heat_steps_are_the_same_with_the_cache() {
    same_with_and_without_the_cache::<3>("cases/melt_on_bed_3d.toml", &[], 5);
    same_with_and_without_the_cache::<2>("cases/melting_block_2d.toml", &[], 10);
}
