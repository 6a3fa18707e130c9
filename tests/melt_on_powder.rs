//! Melt against powder at d ≈ Δx (issue 16, G8): a 3 mm molten-flux layer on a 5 mm bed of 0.5 mm
//! grains must not run into it by more than one grain diameter (the aim of welding_scenes.md, G8:
//! the flux-melting paper's melt pools on the powder). Today's coupling is unresolved, so the
//! melt falls through the bed.

use isph::particles::Kind;
use isph::scene::Scene;
use isph::sim::Simulation;

#[test]
#[ignore = "aim missed (issue 16, G8): the unresolved coupling lets the melt fall through the 5 mm \
            bed to the floor by t = 0.05 s (lowest melt particle 12.7 d into the bed at 0.1 s, i.e. \
            1.08 mm into the floor walls, 2 removed as lone escapers; aim < 1 d); needs grains as \
            moving boundary particles of the fluid"]
fn molten_flux_pools_on_a_powder_bed() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let scene = Scene::load(
        &root.join("cases/melt_on_bed_3d.toml"),
        &["time.t_end=0.1".to_string()],
    )
    .unwrap();
    let d = 0.0005;
    let mut sim = Simulation::<3>::new(scene).unwrap();
    while sim.t < 0.1 * (1.0 - 1e-12) {
        sim.step_once().unwrap();
    }
    let p = &sim.particles;
    let lowest = (0..p.len())
        .filter(|&a| p.kind[a] == Kind::Fluid)
        .map(|a| p.x[a][2])
        .fold(f64::INFINITY, f64::min);
    // The bed's top is at 5 mm; the lowest melt particle starts at 5 mm + Δx/2.
    let penetration = (0.005 + 0.5 * d - lowest) / d;
    println!(
        "melt on powder: lowest melt particle {:.2} mm, {penetration:.1} d into the bed",
        lowest * 1e3
    );
    assert!(penetration < 1.0, "{penetration} d");
}
