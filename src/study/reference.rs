//! Reference data files: CSV with `#` comment lines naming the source, a header line, then numbers.

use std::path::Path;

/// A two-column reference series.
#[derive(Debug, Clone)]
pub struct Reference {
    /// File name (for labels).
    pub name: String,
    /// Source, from the first comment line.
    pub source: String,
    /// (x, y) points.
    pub points: Vec<(f64, f64)>,
}

/// Reads the first two numeric columns of a reference CSV.
pub fn read(path: &Path) -> Result<Reference, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut source = String::new();
    let mut points = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        if let Some(c) = line.strip_prefix('#') {
            if source.is_empty() {
                source = c.trim().to_string();
            }
            continue;
        }
        let cols: Vec<&str> = line.split(',').collect();
        match (
            cols.first().map(|c| c.trim().parse::<f64>()),
            cols.get(1).map(|c| c.trim().parse::<f64>()),
        ) {
            (Some(Ok(x)), Some(Ok(y))) => points.push((x, y)),
            _ if points.is_empty() => {} // header line
            _ => {
                return Err(format!(
                    "{}: line {}: expected two numbers, got {line:?}",
                    path.display(),
                    i + 1
                ));
            }
        }
    }
    if points.is_empty() {
        return Err(format!("{}: no data rows", path.display()));
    }
    Ok(Reference {
        name: path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default(),
        source,
        points,
    })
}

/// Linear interpolation of the series `s` (sorted by x) at `x`; `None` outside its range.
pub fn interpolate(s: &[(f64, f64)], x: f64) -> Option<f64> {
    let i = s.partition_point(|p| p.0 < x);
    if i == 0 {
        return (s.first()?.0 == x).then(|| s[0].1);
    }
    if i == s.len() {
        return None;
    }
    let (a, b) = (s[i - 1], s[i]);
    Some(a.1 + (b.1 - a.1) * (x - a.0) / (b.0 - a.0))
}

/// Root-mean-square difference between `sim` (interpolated) and the reference points with x ≤ `x_max`
/// that lie inside the simulated range; also returns how many points were compared.
pub fn rms_difference(sim: &[(f64, f64)], reference: &[(f64, f64)], x_max: f64) -> (f64, usize) {
    let d: Vec<f64> = reference
        .iter()
        .filter(|p| p.0 <= x_max)
        .filter_map(|p| interpolate(sim, p.0).map(|y| y - p.1))
        .collect();
    if d.is_empty() {
        return (f64::NAN, 0);
    }
    (
        (d.iter().map(|e| e * e).sum::<f64>() / d.len() as f64).sqrt(),
        d.len(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolation_and_rms_by_hand() {
        let s = [(0.0, 0.0), (1.0, 2.0), (2.0, 2.0)];
        assert_eq!(interpolate(&s, 0.5), Some(1.0));
        assert_eq!(interpolate(&s, 2.0), Some(2.0));
        assert_eq!(interpolate(&s, 2.5), None);
        // Differences 1 − 1 = 0 and 2 − 4 = −2 → rms √2; the point at x = 3 is beyond x_max.
        let (r, n) = rms_difference(&s, &[(0.5, 1.0), (1.5, 4.0), (3.0, 9.0)], 2.0);
        assert_eq!(n, 2);
        assert!((r - 2f64.sqrt()).abs() < 1e-15);
    }
}
