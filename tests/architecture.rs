//! The library's import graph between top-level modules has no circle: every `crate::m` path in
//! code (comments and doc links do not count) is an arrow from the file's module to `m`, and a
//! depth-first search over those arrows must find no back edge. Also no source file grows past
//! the size the module contract allows.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("src is readable") {
        let path = entry.expect("directory entry").path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The top-level module a file of `src/` belongs to (`None` for the crate root and the binary).
fn module_of(src: &Path, file: &Path) -> Option<String> {
    let rel = file.strip_prefix(src).ok()?;
    let first = rel
        .components()
        .next()?
        .as_os_str()
        .to_string_lossy()
        .into_owned();
    let name = first.trim_end_matches(".rs").to_string();
    (!matches!(name.as_str(), "lib" | "main")).then_some(name)
}

/// Arrows module → module from `crate::name` paths outside comments.
fn import_graph() -> BTreeMap<String, BTreeSet<String>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for file in files {
        let Some(from) = module_of(&src, &file) else {
            continue;
        };
        let text = std::fs::read_to_string(&file).expect("source is readable");
        let targets = graph.entry(from.clone()).or_default();
        let code: String = text
            .lines()
            .map(|line| line.split("//").next().unwrap_or(""))
            .collect::<Vec<_>>()
            .join("\n");
        let mut rest = code.as_str();
        while let Some(i) = rest.find("crate::") {
            rest = &rest[i + "crate::".len()..];
            // `crate::{a::X, b}` (possibly over several lines) names several modules at once.
            let group = match rest.strip_prefix('{') {
                Some(inner) => inner.split('}').next().unwrap_or(""),
                None => rest,
            };
            for item in group.split(',') {
                let item = item.trim_start();
                let name: String = item
                    .chars()
                    .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                    .collect();
                // `crate::a_macro!` names a macro at the crate root, not a module.
                let is_macro = item[name.len()..].starts_with('!');
                if !name.is_empty() && name != from && !is_macro {
                    targets.insert(name);
                }
                if !rest.starts_with('{') {
                    break;
                }
            }
        }
    }
    graph
}

/// A circle in `graph`, if there is one, as the path of modules around it.
fn find_cycle(graph: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        node: &str,
        graph: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, u8>,
        path: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        state.insert(node.to_string(), 1);
        path.push(node.to_string());
        for next in graph.get(node).into_iter().flatten() {
            match state.get(next.as_str()).copied().unwrap_or(0) {
                1 => {
                    let start = path.iter().position(|p| p == next).unwrap_or(0);
                    let mut cycle = path[start..].to_vec();
                    cycle.push(next.clone());
                    return Some(cycle);
                }
                0 => {
                    if let Some(c) = visit(next, graph, state, path) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        path.pop();
        state.insert(node.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for node in graph.keys() {
        if state.get(node.as_str()).copied().unwrap_or(0) == 0 {
            let mut path = Vec::new();
            if let Some(c) = visit(node, graph, &mut state, &mut path) {
                return Some(c);
            }
        }
    }
    None
}

#[test]
fn the_module_graph_has_no_circle() {
    let graph = import_graph();
    for (from, to) in &graph {
        println!(
            "{from} -> {}",
            to.iter().cloned().collect::<Vec<_>>().join(" ")
        );
    }
    assert!(
        graph.contains_key("fluid") && graph["fluid"].contains("setup"),
        "the scan found the arrows (fluid imports setup)"
    );
    if let Some(cycle) = find_cycle(&graph) {
        panic!("import circle: {}", cycle.join(" -> "));
    }
}

#[test]
fn the_cycle_search_finds_a_planted_circle() {
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    graph.entry("a".into()).or_default().insert("b".into());
    graph.entry("b".into()).or_default().insert("c".into());
    graph.entry("c".into()).or_default().insert("a".into());
    graph.entry("d".into()).or_default().insert("a".into());
    assert_eq!(
        find_cycle(&graph),
        Some(vec!["a".into(), "b".into(), "c".into(), "a".into()])
    );
    graph.get_mut("c").map(|s| s.remove("a"));
    assert_eq!(find_cycle(&graph), None);
}

/// Longest source file the module contract allows: past this a file holds more than one concept.
const MAX_LINES: usize = 600;

#[test]
fn no_source_file_is_longer_than_the_contract_allows() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let long: Vec<String> = files
        .iter()
        .filter_map(|f| {
            let lines = std::fs::read_to_string(f).ok()?.lines().count();
            (lines > MAX_LINES).then(|| format!("{} ({lines} lines)", f.display()))
        })
        .collect();
    assert!(
        long.is_empty(),
        "files over {MAX_LINES} lines: {}",
        long.join(", ")
    );
}

/// Every module's per-particle state lives in `Particles` with one entry per particle, so that a
/// copy of the particles (the last good state, a checkpoint) carries all of it.
#[test]
fn module_state_lives_in_the_particles_one_entry_each() {
    use isph::scene::Scene;
    use isph::sim::Simulation;
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let grains_in_water = Scene::load(&root.join("cases/dem_settling_3d.toml"), &[]).unwrap();
    let mut sim = Simulation::<3>::new(grains_in_water).unwrap();
    sim.step_once().unwrap();
    let n = sim.particles.len();
    let p = &sim.particles;
    assert_eq!((p.fluid.rho0.len(), p.fluid.mu.len()), (n, n));
    assert_eq!(p.fluid.surface.len(), n);
    assert_eq!((p.dem.radius.len(), p.dem.inertia.len()), (n, n));
    assert_eq!(p.dem.omega.len(), n);
    assert!(
        p.thermal.temperature.is_empty(),
        "no [thermal], no thermal state"
    );
    let copy = sim.particles.clone();
    assert_eq!(copy.dem.omega, sim.particles.dem.omega);

    let melting = Scene::load(
        &root.join("cases/melting_block_2d.toml"),
        &["time.t_end=0.01".to_string()],
    )
    .unwrap();
    let mut sim = Simulation::<2>::new(melting).unwrap();
    sim.step_once().unwrap();
    let n = sim.particles.len();
    let t = &sim.particles.thermal;
    for len in [
        t.active.len(),
        t.fixed.len(),
        t.power.len(),
        t.enthalpy.len(),
        t.temperature.len(),
        t.molten_once.len(),
    ] {
        assert_eq!(len, n);
    }
    assert!(
        sim.particles.dem.radius.is_empty(),
        "no [dem], no DEM state"
    );
}
