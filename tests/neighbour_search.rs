//! The cell list finds exactly the pair set of a brute-force search: random and lattice sets,
//! 2-D and 3-D, particles exactly on cell faces and corners, pairs at exactly the radius, periodic
//! boxes and particles outside a closed box.

use isph::bench::jittered_lattice;
use isph::neighbours::{Domain, NeighbourList};
use nalgebra::SVector;
use std::collections::BTreeSet;

fn pairs(nl: &NeighbourList) -> BTreeSet<(u32, u32)> {
    let mut s = BTreeSet::new();
    for a in 0..nl.particles() {
        for &b in nl.of(a) {
            assert!(s.insert((a as u32, b)), "duplicate neighbour {b} of {a}");
        }
    }
    s
}

fn same_as_brute<const D: usize>(
    x: &[SVector<f64, D>],
    r: f64,
    dom: &Domain<D>,
    what: &str,
) -> usize {
    let cell = pairs(&NeighbourList::build(x, r, dom));
    let brute = pairs(&NeighbourList::brute_force(x, r, dom));
    assert_eq!(cell.len(), brute.len(), "{what}: pair counts differ");
    assert!(cell == brute, "{what}: pair sets differ");
    for &(a, b) in &cell {
        assert!(
            cell.contains(&(b, a)),
            "{what}: list not symmetric for ({a},{b})"
        );
    }
    cell.len()
}

fn random_points<const D: usize>(n: usize, lo: f64, hi: f64, seed: u64) -> Vec<SVector<f64, D>> {
    let mut s = seed | 1;
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n)
        .map(|_| SVector::<f64, D>::from_fn(|_, _| lo + (hi - lo) * next()))
        .collect()
}

fn unit_box<const D: usize>(len: f64, periodic: bool) -> Domain<D> {
    Domain {
        min: SVector::<f64, D>::zeros(),
        max: SVector::<f64, D>::from_element(len),
        periodic: [periodic; D],
    }
}

#[test]
fn random_sets_match_brute_force() {
    let n2 = same_as_brute(
        &random_points::<2>(3000, 0.0, 1.0, 7),
        0.05,
        &unit_box::<2>(1.0, false),
        "random 2-D",
    );
    let n3 = same_as_brute(
        &random_points::<3>(3000, 0.0, 1.0, 9),
        0.12,
        &unit_box::<3>(1.0, false),
        "random 3-D",
    );
    assert!(
        n2 > 10_000 && n3 > 10_000,
        "test sets too sparse: {n2} {n3}"
    );
}

#[test]
fn lattices_on_cell_faces_and_corners_match_brute_force() {
    // Spacing 0.25 with radius 0.5: cells are exactly 0.5 wide, so lattice points sit on cell faces
    // and corners, and many pairs are exactly at the radius (excluded by the strict `<`).
    let mut x2 = Vec::new();
    for i in 0..=16 {
        for j in 0..=16 {
            x2.push(SVector::<f64, 2>::new(i as f64 * 0.25, j as f64 * 0.25));
        }
    }
    same_as_brute(&x2, 0.5, &unit_box::<2>(4.0, false), "2-D lattice on faces");
    let mut x3 = Vec::new();
    for i in 0..=8 {
        for j in 0..=8 {
            for k in 0..=8 {
                x3.push(SVector::<f64, 3>::new(
                    i as f64 * 0.25,
                    j as f64 * 0.25,
                    k as f64 * 0.25,
                ));
            }
        }
    }
    same_as_brute(&x3, 0.5, &unit_box::<3>(2.0, false), "3-D lattice on faces");
    let (xj, dom) = jittered_lattice::<3>(4000, 0.3);
    same_as_brute(&xj, 2.6, &dom, "3-D jittered lattice");
}

#[test]
fn periodic_boxes_match_brute_force_minimum_image() {
    let x2 = random_points::<2>(2000, 0.0, 1.0, 11);
    let n = same_as_brute(&x2, 0.08, &unit_box::<2>(1.0, true), "periodic 2-D");
    assert!(n > 0);
    let x3 = random_points::<3>(2000, 0.0, 1.0, 13);
    same_as_brute(&x3, 0.15, &unit_box::<3>(1.0, true), "periodic 3-D");
    // A box only 3.2 radii long: every cell is a neighbour of every other along that axis.
    same_as_brute(&x2, 0.3, &unit_box::<2>(1.0, true), "periodic 2-D, 3 cells");
}

#[test]
fn particles_outside_a_closed_box_are_still_found() {
    // Particles that left the box go to the edge cells; pairs among them must not be lost.
    let x = random_points::<2>(1500, -0.5, 1.5, 17);
    same_as_brute(&x, 0.07, &unit_box::<2>(1.0, false), "outside the box");
}
