//! VTK XML export for ParaView: one `.vtu` (unstructured grid of vertex cells) per frame and a `.pvd`
//! collection that ParaView opens as a time series.
//!
//! Arrays are written inline in VTK's `binary` format: base64 of a UInt64 byte count followed by the
//! little-endian values (`header_type="UInt64"`), uncompressed.

use super::frame::{FieldData, Frame};
use base64::Engine;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

fn encode(bytes: &[u8]) -> String {
    let mut buf = Vec::with_capacity(bytes.len() + 8);
    buf.extend_from_slice(&(bytes.len() as u64).to_le_bytes());
    buf.extend_from_slice(bytes);
    base64::engine::general_purpose::STANDARD.encode(&buf)
}

fn f64_bytes(v: impl Iterator<Item = f64>) -> Vec<u8> {
    v.flat_map(|x| x.to_le_bytes()).collect()
}

fn data_array(out: &mut String, vtk_type: &str, name: &str, components: usize, bytes: &[u8]) {
    let _ = writeln!(
        out,
        r#"        <DataArray type="{vtk_type}" Name="{name}" NumberOfComponents="{components}" format="binary">{}</DataArray>"#,
        encode(bytes)
    );
}

/// The `.vtu` document of one frame.
pub fn vtu(frame: &Frame) -> String {
    let n = frame.len();
    let get = |name: &str| frame.field(name);
    let mut out = String::with_capacity(64 + n * 120);
    out.push_str("<?xml version=\"1.0\"?>\n");
    out.push_str(
        "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n",
    );
    let _ = writeln!(
        out,
        "  <UnstructuredGrid>\n    <Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">"
    );
    out.push_str("      <Points>\n");
    let comp = |name: &str| -> Vec<f64> {
        get(name)
            .map(|f| (0..n).map(|i| f.get(i)).collect())
            .unwrap_or_else(|| vec![0.0; n])
    };
    let (x, y, z) = (comp("x"), comp("y"), comp("z"));
    data_array(
        &mut out,
        "Float64",
        "Points",
        3,
        &f64_bytes((0..n).flat_map(|i| [x[i], y[i], z[i]])),
    );
    out.push_str("      </Points>\n      <Cells>\n");
    let conn: Vec<u8> = (0..n as i64).flat_map(|i| i.to_le_bytes()).collect();
    let offs: Vec<u8> = (1..=n as i64).flat_map(|i| i.to_le_bytes()).collect();
    data_array(&mut out, "Int64", "connectivity", 1, &conn);
    data_array(&mut out, "Int64", "offsets", 1, &offs);
    data_array(&mut out, "UInt8", "types", 1, &vec![1u8; n]); // VTK_VERTEX
    out.push_str("      </Cells>\n      <PointData Scalars=\"pressure\" Vectors=\"velocity\">\n");
    let (vx, vy, vz) = (comp("vx"), comp("vy"), comp("vz"));
    data_array(
        &mut out,
        "Float64",
        "velocity",
        3,
        &f64_bytes((0..n).flat_map(|i| [vx[i], vy[i], vz[i]])),
    );
    for (name, data) in &frame.fields {
        if ["x", "y", "z", "vx", "vy", "vz"].contains(&name.as_str()) {
            continue;
        }
        match data {
            FieldData::F64(v) => {
                data_array(&mut out, "Float64", name, 1, &f64_bytes(v.iter().copied()))
            }
            FieldData::U8(v) => data_array(&mut out, "UInt8", name, 1, v),
            FieldData::U16(v) => {
                let b: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
                data_array(&mut out, "UInt16", name, 1, &b)
            }
        }
    }
    let ids: Vec<u8> = (0..n as i64).flat_map(|i| i.to_le_bytes()).collect();
    data_array(&mut out, "Int64", "id", 1, &ids);
    out.push_str("      </PointData>\n    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n");
    out
}

/// The `.pvd` collection for files `(time, file name)`.
pub fn pvd(entries: &[(f64, String)]) -> String {
    let mut out = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
    );
    for (t, file) in entries {
        let _ = writeln!(
            out,
            "    <DataSet timestep=\"{t:.9e}\" part=\"0\" file=\"{file}\"/>"
        );
    }
    out.push_str("  </Collection>\n</VTKFile>\n");
    out
}

/// A `.vtu` series being written: `DIR/<stem>_NNNNN.vtu` per frame, then `DIR/<stem>.pvd`.
pub struct VtkSeries {
    dir: PathBuf,
    stem: String,
    entries: Vec<(f64, String)>,
}

impl VtkSeries {
    /// Creates the directory.
    pub fn create(dir: &Path, stem: &str) -> std::io::Result<Self> {
        std::fs::create_dir_all(dir)?;
        Ok(VtkSeries {
            dir: dir.to_path_buf(),
            stem: stem.to_string(),
            entries: Vec::new(),
        })
    }

    /// Writes one frame's `.vtu`.
    pub fn add(&mut self, frame: &Frame) -> std::io::Result<()> {
        let name = format!("{}_{:05}.vtu", self.stem, self.entries.len());
        std::fs::write(self.dir.join(&name), vtu(frame))?;
        self.entries.push((frame.t, name));
        Ok(())
    }

    /// Writes the `.pvd` index; returns its path and the number of frames.
    pub fn finish(self) -> std::io::Result<(PathBuf, usize)> {
        let path = self.dir.join(format!("{}.pvd", self.stem));
        std::fs::write(&path, pvd(&self.entries))?;
        Ok((path, self.entries.len()))
    }
}
