//! Indexed triangle meshes: the currency between geometry, surface extraction, export and
//! rendering. Positions are in world coordinates (metres); triangles wind counter-clockwise
//! seen from outside (right-hand rule gives the outward normal).

use crate::Aabb;
use glam::Vec3;

/// An indexed triangle mesh with optional per-vertex normals.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriMesh {
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Per-vertex unit normals: empty, or one per position.
    pub normals: Vec<Vec3>,
    /// Triangles as indices into `positions`, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
}

impl TriMesh {
    /// Number of triangles.
    pub fn len(&self) -> usize {
        self.triangles.len()
    }

    /// True when the mesh has no triangles.
    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty()
    }

    /// The three corner positions of triangle `t`.
    #[inline]
    pub fn corners(&self, t: usize) -> [Vec3; 3] {
        let [a, b, c] = self.triangles[t];
        [
            self.positions[a as usize],
            self.positions[b as usize],
            self.positions[c as usize],
        ]
    }

    /// Bounding box of all vertices.
    pub fn bounds(&self) -> Aabb {
        Aabb::from_points(self.positions.iter().copied())
    }

    /// Total surface area, m².
    pub fn area(&self) -> f64 {
        (0..self.len())
            .map(|t| {
                let [a, b, c] = self.corners(t);
                0.5 * (b - a).cross(c - a).length() as f64
            })
            .sum()
    }

    /// Signed enclosed volume by the divergence theorem (positive for a closed, outward
    /// oriented mesh), m³.
    pub fn signed_volume(&self) -> f64 {
        (0..self.len())
            .map(|t| {
                let [a, b, c] = self.corners(t).map(|p| p.as_dvec3());
                a.dot(b.cross(c)) / 6.0
            })
            .sum()
    }

    /// Appends another mesh (indices are offset).
    pub fn append(&mut self, other: &TriMesh) {
        let base = self.positions.len() as u32;
        let had_normals = !self.normals.is_empty() || self.positions.is_empty();
        self.positions.extend_from_slice(&other.positions);
        if had_normals && other.normals.len() == other.positions.len() {
            self.normals.extend_from_slice(&other.normals);
        } else {
            self.normals.clear();
        }
        self.triangles
            .extend(other.triangles.iter().map(|t| t.map(|i| i + base)));
    }

    /// Area-weighted vertex normals from the faces (replaces `normals`).
    pub fn compute_normals(&mut self) {
        let mut n = vec![Vec3::ZERO; self.positions.len()];
        for t in 0..self.len() {
            let [a, b, c] = self.corners(t);
            let f = (b - a).cross(c - a);
            for &i in &self.triangles[t] {
                n[i as usize] += f;
            }
        }
        self.normals = n.into_iter().map(|v| v.normalize_or(Vec3::Y)).collect();
    }

    /// The mesh with every position mapped by `f` (normals mapped by `g`).
    pub fn transformed(&self, f: impl Fn(Vec3) -> Vec3, g: impl Fn(Vec3) -> Vec3) -> TriMesh {
        TriMesh {
            positions: self.positions.iter().map(|&p| f(p)).collect(),
            normals: self
                .normals
                .iter()
                .map(|&n| g(n).normalize_or(Vec3::Y))
                .collect(),
            triangles: self.triangles.clone(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tetra() -> TriMesh {
        TriMesh {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z],
            normals: vec![],
            triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
        }
    }

    #[test]
    fn volume_of_unit_tetrahedron() {
        assert!((tetra().signed_volume() - 1.0 / 6.0).abs() < 1e-9);
    }
}
