//! The Verlet list (issue 14): each step's exact neighbour list filtered from candidates within
//! the radius plus a skin, rebuilt once a particle has moved half the skin.
//! - Over a random walk (3-D with a periodic axis and particles wrapping through it; 2-D in a
//!   closed box that particles leave), the filtered list equals the brute-force pair search at
//!   every step, entry by entry, while the candidates are rebuilt only every few steps.
//! - Whole runs give bit-identical fields whatever the skin above 0 (a projection dam break; melt
//!   on resolved grains with the DEM), and the same fields to round-off with no skin (the list
//!   built at every step in cell order sums each particle's pairs in another order).

use isph::neighbours::{Domain, NeighbourList, VerletList};
use isph::particles::Vector;
use isph::scene::Scene;
use isph::sim::Simulation;
use std::path::Path;

/// xorshift64: reproducible random numbers in [0, 1).
struct Random(u64);

impl Random {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// `steps` random-walk steps of at most `step` per axis from random positions in `domain`; checks
/// the Verlet list against brute force at each and returns how often the candidates were built.
fn walk<const D: usize>(n: usize, radius: f64, step: f64, steps: usize, domain: &Domain<D>) -> u64 {
    let mut random = Random(0x9e37_79b9_7f4a_7c15);
    let len = domain.lengths();
    let mut x: Vec<Vector<D>> = (0..n)
        .map(|_| Vector::<D>::from_fn(|k, _| domain.min[k] + len[k] * random.next()))
        .collect();
    let mut verlet = VerletList::<D>::default();
    for s in 0..steps {
        let exact = verlet.exact(&x, radius, 0.2, domain);
        let brute = NeighbourList::brute_force(&x, radius, domain);
        assert_eq!(exact.entries(), brute.entries(), "step {s}: entry counts");
        for a in 0..n {
            assert_eq!(exact.of(a), brute.of(a), "step {s}: neighbours of {a}");
        }
        for p in &mut x {
            *p += Vector::<D>::from_fn(|_, _| step * (2.0 * random.next() - 1.0));
            domain.wrap(p);
        }
    }
    verlet.rebuilds()
}

#[test]
fn filtered_lists_equal_brute_force_through_a_random_walk() {
    // Radius 0.1 and skin 0.02: a particle moves up to 0.002 √D a step, so the candidates last
    // several steps and are rebuilt several times over 40 steps.
    let periodic = Domain::<3> {
        min: Vector::<3>::zeros(),
        max: Vector::<3>::repeat(1.0),
        periodic: [true, false, false],
    };
    let builds_3d = walk(3000, 0.1, 0.002, 40, &periodic);
    let closed = Domain::<2> {
        min: Vector::<2>::zeros(),
        max: Vector::<2>::repeat(1.0),
        periodic: [false; 2],
    };
    let builds_2d = walk(3000, 0.04, 0.001, 40, &closed);
    println!("candidate builds over 40 steps: 3-D {builds_3d}, 2-D {builds_2d}");
    for builds in [builds_3d, builds_2d] {
        assert!(
            (3..=20).contains(&builds),
            "candidates built {builds} times in 40 steps"
        );
    }
}

fn run<const D: usize>(file: &str, skin: f64, steps: usize) -> Simulation<D> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
    let scene = Scene::load(&path, &[format!("neighbour_skin={skin}")])
        .unwrap_or_else(|e| panic!("{file}: {e}"));
    let mut sim = Simulation::<D>::new(scene).unwrap();
    for _ in 0..steps {
        sim.step_once().expect("step");
    }
    sim
}

/// Largest difference of positions, velocities and pressures of two runs, over the first's scale.
fn largest_difference<const D: usize>(a: &Simulation<D>, b: &Simulation<D>) -> f64 {
    let (p, q) = (&a.particles, &b.particles);
    let scale = |u: &[Vector<D>]| u.iter().map(|x| x.norm()).fold(1e-300, f64::max);
    let vector = |u: &[Vector<D>], v: &[Vector<D>]| {
        u.iter()
            .zip(v)
            .map(|(x, y)| (x - y).norm() / scale(u))
            .fold(0.0, f64::max)
    };
    let p_scale = p.p.iter().map(|x| x.abs()).fold(1e-300, f64::max);
    let pressure = p.p.iter().zip(&q.p).map(|(x, y)| (x - y).abs() / p_scale);
    vector(&p.x, &q.x)
        .max(vector(&p.v, &q.v))
        .max(pressure.fold(0.0, f64::max))
}

#[test]
fn runs_are_the_same_whatever_the_skin() {
    let steps = 60;
    let thin = run::<2>("cases/dam_break_2d.toml", 0.1, steps);
    let thick = run::<2>("cases/dam_break_2d.toml", 0.4, steps);
    let none = run::<2>("cases/dam_break_2d.toml", 0.0, steps);
    println!(
        "dam break, {steps} steps: candidates built {} (skin 0.1) and {} (skin 0.4) times",
        thin.neighbour_builds(),
        thick.neighbour_builds()
    );
    assert!(thick.neighbour_builds() < steps as u64 / 2);
    assert_eq!(largest_difference(&thin, &thick), 0.0);
    // Another summation order: round-off, grown over 60 pressure solves, far below any physics.
    let roundoff = largest_difference(&thin, &none);
    println!("skin 0 against 0.1: largest relative difference {roundoff:e}");
    assert!(roundoff < 1e-12, "{roundoff}");
    let steps = 8;
    let thin = run::<3>("cases/melt_on_bed_3d.toml", 0.1, steps);
    let thick = run::<3>("cases/melt_on_bed_3d.toml", 0.4, steps);
    println!(
        "melt on grains, {steps} steps: candidates built {} and {} times",
        thin.neighbour_builds(),
        thick.neighbour_builds()
    );
    assert_eq!(largest_difference(&thin, &thick), 0.0);
}
