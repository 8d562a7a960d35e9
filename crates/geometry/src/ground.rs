//! The ground surface: height, normal and a triangle sheet for rendering.
//!
//! Promise: [`Ground::height_at`] is the surface height (−∞ for no ground), continuous;
//! height fields are bilinear between samples and clamped (constant) beyond their edges.
//! [`Ground::normal_at`] is the unit upward normal of that surface.

use crate::{Ground, HeightField};
use glam::{Vec2, Vec3};
use snowscape_core::{Aabb, TriMesh};

impl HeightField {
    /// Continuous sample coordinates of world `(x, z)`, clamped to the grid.
    fn coords(&self, x: f32, z: f32) -> Vec2 {
        let sx = (self.nx.max(2) - 1) as f32 / self.size.x;
        let sz = (self.nz.max(2) - 1) as f32 / self.size.y;
        Vec2::new(
            ((x - self.origin.x) * sx).clamp(0.0, (self.nx.max(1) - 1) as f32),
            ((z - self.origin.y) * sz).clamp(0.0, (self.nz.max(1) - 1) as f32),
        )
    }

    fn sample(&self, ix: usize, iz: usize) -> f32 {
        self.heights.get(iz * self.nx + ix).copied().unwrap_or(0.0)
    }

    /// Bilinear height at world `(x, z)`, clamped at the edges.
    pub fn height_at(&self, x: f32, z: f32) -> f32 {
        if self.nx == 0 || self.nz == 0 {
            return 0.0;
        }
        let c = self.coords(x, z);
        let (ix, iz) = (
            (c.x as usize).min(self.nx.saturating_sub(2)),
            (c.y as usize).min(self.nz.saturating_sub(2)),
        );
        let (fx, fz) = (c.x - ix as f32, c.y - iz as f32);
        let (ix1, iz1) = ((ix + 1).min(self.nx - 1), (iz + 1).min(self.nz - 1));
        let h0 = self.sample(ix, iz) * (1.0 - fx) + self.sample(ix1, iz) * fx;
        let h1 = self.sample(ix, iz1) * (1.0 - fx) + self.sample(ix1, iz1) * fx;
        h0 * (1.0 - fz) + h1 * fz
    }
}

impl Ground {
    /// Surface height at world `(x, z)`; `-∞` when there is no ground.
    pub fn height_at(&self, x: f32, z: f32) -> f32 {
        match self {
            Ground::None => f32::NEG_INFINITY,
            Ground::Plane { height, slope } => height + slope.x * x + slope.y * z,
            Ground::HeightField(h) => h.height_at(x, z),
        }
    }

    /// Unit upward normal at world `(x, z)` (central differences for height fields).
    pub fn normal_at(&self, x: f32, z: f32) -> Vec3 {
        match self {
            Ground::None => Vec3::Y,
            Ground::Plane { slope, .. } => Vec3::new(-slope.x, 1.0, -slope.y).normalize(),
            Ground::HeightField(h) => {
                let dx = 0.5 * h.size.x / (h.nx.max(2) - 1) as f32;
                let dz = 0.5 * h.size.y / (h.nz.max(2) - 1) as f32;
                let gx = (h.height_at(x + dx, z) - h.height_at(x - dx, z)) / (2.0 * dx);
                let gz = (h.height_at(x, z + dz) - h.height_at(x, z - dz)) / (2.0 * dz);
                Vec3::new(-gx, 1.0, -gz).normalize_or(Vec3::Y)
            }
        }
    }

    /// True when world point `p` lies below the ground surface.
    #[inline]
    pub fn below(&self, p: Vec3) -> bool {
        p.y < self.height_at(p.x, p.z)
    }

    /// A sheet of triangles over the xz extent of `bounds` with spacing about `step`, facing
    /// up (counter-clockwise seen from +y), with vertex normals; empty for no ground.
    pub fn tessellate(&self, bounds: Aabb, step: f32) -> TriMesh {
        let mut mesh = TriMesh::default();
        if matches!(self, Ground::None) || bounds.is_empty() || step.is_nan() || step <= 0.0 {
            return mesh;
        }
        let size = bounds.size();
        let nx = ((size.x / step).ceil() as usize).clamp(1, 4096);
        let nz = ((size.z / step).ceil() as usize).clamp(1, 4096);
        for iz in 0..=nz {
            for ix in 0..=nx {
                let x = bounds.min.x + size.x * ix as f32 / nx as f32;
                let z = bounds.min.z + size.z * iz as f32 / nz as f32;
                mesh.positions.push(Vec3::new(x, self.height_at(x, z), z));
                mesh.normals.push(self.normal_at(x, z));
            }
        }
        let id = |ix: usize, iz: usize| (iz * (nx + 1) + ix) as u32;
        for iz in 0..nz {
            for ix in 0..nx {
                // (x, z), (x, z+1), (x+1, z) winds counter-clockwise seen from +y.
                mesh.triangles
                    .push([id(ix, iz), id(ix, iz + 1), id(ix + 1, iz)]);
                mesh.triangles
                    .push([id(ix + 1, iz), id(ix, iz + 1), id(ix + 1, iz + 1)]);
            }
        }
        mesh
    }
}
