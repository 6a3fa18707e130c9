//! A particle frame as named fields: what the MCAP writer packs as a `foxglove.PointCloud` and the
//! VTK exporter writes as point data.

use crate::particles::{Particles, Vector};

/// One per-particle array of a frame.
#[derive(Debug, Clone, PartialEq)]
pub enum FieldData {
    /// 64-bit floats.
    F64(Vec<f64>),
    /// Unsigned bytes (particle kind).
    U8(Vec<u8>),
    /// Unsigned 16-bit integers (body, material).
    U16(Vec<u16>),
}

impl FieldData {
    /// Number of values.
    pub fn len(&self) -> usize {
        match self {
            FieldData::F64(v) => v.len(),
            FieldData::U8(v) => v.len(),
            FieldData::U16(v) => v.len(),
        }
    }

    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Bytes per value.
    pub fn width(&self) -> usize {
        match self {
            FieldData::F64(_) => 8,
            FieldData::U8(_) => 1,
            FieldData::U16(_) => 2,
        }
    }

    /// foxglove.NumericType code (UINT8 = 1, UINT16 = 3, FLOAT64 = 8).
    pub fn foxglove_type(&self) -> u8 {
        match self {
            FieldData::F64(_) => 8,
            FieldData::U8(_) => 1,
            FieldData::U16(_) => 3,
        }
    }

    /// Value `i` as f64.
    pub fn get(&self, i: usize) -> f64 {
        match self {
            FieldData::F64(v) => v[i],
            FieldData::U8(v) => v[i] as f64,
            FieldData::U16(v) => v[i] as f64,
        }
    }
}

/// A snapshot of the particles at one time.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Simulated time [s].
    pub t: f64,
    /// Step number.
    pub step: u64,
    /// Named per-particle fields; always starts with `x`, `y`, `z`.
    pub fields: Vec<(String, FieldData)>,
}

impl Frame {
    /// The standard fields of a particle set: position (z = 0 in 2-D), velocity, pressure, density,
    /// kind, body, plus `extra` fields from the enabled physics (temperature …).
    pub fn from_particles<const D: usize>(
        parts: &Particles<D>,
        t: f64,
        step: u64,
        extra: Vec<(String, Vec<f64>)>,
    ) -> Frame {
        let comp = |v: &[Vector<D>], k: usize| -> Vec<f64> {
            v.iter().map(|x| if k < D { x[k] } else { 0.0 }).collect()
        };
        let mut fields = vec![
            ("x".to_string(), FieldData::F64(comp(&parts.x, 0))),
            ("y".to_string(), FieldData::F64(comp(&parts.x, 1))),
            ("z".to_string(), FieldData::F64(comp(&parts.x, 2))),
            ("vx".to_string(), FieldData::F64(comp(&parts.v, 0))),
            ("vy".to_string(), FieldData::F64(comp(&parts.v, 1))),
            ("vz".to_string(), FieldData::F64(comp(&parts.v, 2))),
            ("pressure".to_string(), FieldData::F64(parts.p.clone())),
            ("density".to_string(), FieldData::F64(parts.rho.clone())),
        ];
        for (name, data) in extra {
            fields.push((name, FieldData::F64(data)));
        }
        fields.push((
            "kind".to_string(),
            FieldData::U8(parts.kind.iter().map(|k| *k as u8).collect()),
        ));
        fields.push(("body".to_string(), FieldData::U16(parts.body.clone())));
        Frame { t, step, fields }
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.fields.first().map(|f| f.1.len()).unwrap_or(0)
    }

    /// True when the frame holds no particle.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The field called `name`.
    pub fn field(&self, name: &str) -> Option<&FieldData> {
        self.fields.iter().find(|f| f.0 == name).map(|f| &f.1)
    }

    /// True when `other` holds the same time, step and fields bit for bit (a NaN, the
    /// temperature of a particle without one, equals itself; `==` would say it does not).
    pub fn same_bits(&self, other: &Frame) -> bool {
        self.t.to_bits() == other.t.to_bits()
            && self.step == other.step
            && self.fields.len() == other.fields.len()
            && self
                .fields
                .iter()
                .zip(&other.fields)
                .all(|((na, fa), (nb, fb))| {
                    na == nb
                        && match (fa, fb) {
                            (FieldData::F64(x), FieldData::F64(y)) => {
                                x.len() == y.len()
                                    && x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits())
                            }
                            _ => fa == fb,
                        }
                })
    }
}
