//! Dense 3-D voxel grids and their placement in the world.
//!
//! Layout promise: a [`Grid3`] stores voxel `(i, j, k)` (x, y, z) at
//! `(i * ny + j) * nz + k`, i.e. C order with z fastest. This is exactly the layout of a
//! `.npy` array of shape `(nx, ny, nz)`, so grids are written and read without transposing.
//! A [`GridSpec`] places the grid in the world: voxel `(i, j, k)` has its centre at
//! `origin + h * (i + 0.5, j + 0.5, k + 0.5)` (docs/design.md section 2).

use glam::{IVec3, Vec3};
use serde::{Deserialize, Serialize};

/// Number of voxels along x, y and z.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Dims {
    /// Voxels along x (east).
    pub nx: usize,
    /// Voxels along y (up).
    pub ny: usize,
    /// Voxels along z (south).
    pub nz: usize,
}

impl Dims {
    /// Dims from the three counts.
    pub const fn new(nx: usize, ny: usize, nz: usize) -> Self {
        Self { nx, ny, nz }
    }

    /// Total number of voxels (saturating, so absurd sizes compare as huge instead of wrapping).
    pub fn len(&self) -> usize {
        self.nx.saturating_mul(self.ny).saturating_mul(self.nz)
    }

    /// True when any axis has no voxels.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Linear index of voxel `(i, j, k)` (z fastest).
    #[inline(always)]
    pub fn index(&self, i: usize, j: usize, k: usize) -> usize {
        debug_assert!(i < self.nx && j < self.ny && k < self.nz);
        (i * self.ny + j) * self.nz + k
    }

    /// Inverse of [`Dims::index`].
    #[inline]
    pub fn coords(&self, idx: usize) -> (usize, usize, usize) {
        let k = idx % self.nz;
        let j = (idx / self.nz) % self.ny;
        let i = idx / (self.nz * self.ny);
        (i, j, k)
    }

    /// True when signed coordinates lie inside the grid.
    #[inline]
    pub fn contains(&self, c: IVec3) -> bool {
        c.x >= 0
            && c.y >= 0
            && c.z >= 0
            && (c.x as usize) < self.nx
            && (c.y as usize) < self.ny
            && (c.z as usize) < self.nz
    }

    /// The dims as an array `[nx, ny, nz]` (the `.npy` shape).
    pub fn as_array(&self) -> [usize; 3] {
        [self.nx, self.ny, self.nz]
    }
}

/// A dense 3-D array, C order (z fastest), see the module documentation.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid3<T> {
    dims: Dims,
    data: Vec<T>,
}

impl<T: Clone> Grid3<T> {
    /// A grid filled with `value`.
    pub fn filled(dims: Dims, value: T) -> Self {
        Self {
            dims,
            data: vec![value; dims.len()],
        }
    }
}

impl<T: Clone + Default> Grid3<T> {
    /// A grid filled with `T::default()`.
    pub fn new(dims: Dims) -> Self {
        Self::filled(dims, T::default())
    }
}

impl<T> Grid3<T> {
    /// Wraps existing data; `None` when its length does not match `dims`.
    pub fn from_vec(dims: Dims, data: Vec<T>) -> Option<Self> {
        (data.len() == dims.len()).then_some(Self { dims, data })
    }

    /// The grid's dims.
    #[inline]
    pub fn dims(&self) -> Dims {
        self.dims
    }

    /// The voxels in C order.
    #[inline]
    pub fn as_slice(&self) -> &[T] {
        &self.data
    }

    /// The voxels in C order, mutable.
    #[inline]
    pub fn as_mut_slice(&mut self) -> &mut [T] {
        &mut self.data
    }

    /// Unwraps the voxel data.
    pub fn into_vec(self) -> Vec<T> {
        self.data
    }

    /// Voxel `(i, j, k)`.
    #[inline(always)]
    pub fn get(&self, i: usize, j: usize, k: usize) -> &T {
        &self.data[self.dims.index(i, j, k)]
    }

    /// Voxel `(i, j, k)`, mutable.
    #[inline(always)]
    pub fn get_mut(&mut self, i: usize, j: usize, k: usize) -> &mut T {
        let idx = self.dims.index(i, j, k);
        &mut self.data[idx]
    }

    /// Voxel at signed coordinates, `None` outside the grid.
    #[inline]
    pub fn get_checked(&self, c: IVec3) -> Option<&T> {
        self.dims
            .contains(c)
            .then(|| &self.data[self.dims.index(c.x as usize, c.y as usize, c.z as usize)])
    }

    /// Applies `f` to every voxel, giving a new grid of the same dims.
    pub fn map<U>(&self, f: impl FnMut(&T) -> U) -> Grid3<U> {
        Grid3 {
            dims: self.dims,
            data: self.data.iter().map(f).collect(),
        }
    }
}

/// Where a grid sits in the world: its origin (the min corner), cubic voxel edge `h`, dims.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct GridSpec {
    /// World position of the grid's min corner, metres.
    pub origin: Vec3,
    /// Voxel edge length `h`, metres.
    pub voxel: f32,
    /// Voxel counts.
    pub dims: Dims,
}

impl GridSpec {
    /// The spec for a domain box `origin .. origin + size` cut into voxels of edge `h`:
    /// dims = `ceil(size / h)` per axis (docs/design.md section 2).
    pub fn from_domain(origin: Vec3, size: Vec3, h: f32) -> Self {
        let n = |s: f32| ((s / h) - 1e-4).ceil().max(1.0) as usize;
        Self {
            origin,
            voxel: h,
            dims: Dims::new(n(size.x), n(size.y), n(size.z)),
        }
    }

    /// World position of the centre of voxel `(i, j, k)`.
    #[inline]
    pub fn center(&self, i: usize, j: usize, k: usize) -> Vec3 {
        self.origin + self.voxel * Vec3::new(i as f32 + 0.5, j as f32 + 0.5, k as f32 + 0.5)
    }

    /// Continuous voxel coordinates of a world point (voxel `(i, j, k)` spans `i..i+1`).
    #[inline]
    pub fn to_voxel(&self, p: Vec3) -> Vec3 {
        (p - self.origin) / self.voxel
    }

    /// The voxel containing a world point (may lie outside the grid).
    #[inline]
    pub fn voxel_of(&self, p: Vec3) -> IVec3 {
        self.to_voxel(p).floor().as_ivec3()
    }

    /// World extent of the whole grid.
    pub fn size(&self) -> Vec3 {
        self.voxel
            * Vec3::new(
                self.dims.nx as f32,
                self.dims.ny as f32,
                self.dims.nz as f32,
            )
    }

    /// World bounding box of the whole grid.
    pub fn bounds(&self) -> crate::Aabb {
        crate::Aabb::new(self.origin, self.origin + self.size())
    }

    /// Volume of one voxel, m³.
    pub fn voxel_volume(&self) -> f64 {
        (self.voxel as f64).powi(3)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn index_is_c_order_z_fastest() {
        let d = Dims::new(3, 4, 5);
        assert_eq!(d.index(0, 0, 1), 1);
        assert_eq!(d.index(0, 1, 0), 5);
        assert_eq!(d.index(1, 0, 0), 20);
        for idx in 0..d.len() {
            let (i, j, k) = d.coords(idx);
            assert_eq!(d.index(i, j, k), idx);
        }
    }

    #[test]
    fn domain_dims_are_ceil_of_size_over_h() {
        let s = GridSpec::from_domain(Vec3::new(-1.0, 0.0, -1.0), Vec3::new(2.0, 1.6, 2.0), 0.01);
        assert_eq!(s.dims, Dims::new(200, 160, 200));
        let s = GridSpec::from_domain(Vec3::ZERO, Vec3::new(1.05, 1.0, 1.0), 0.1);
        assert_eq!(s.dims.nx, 11);
        let c = s.center(0, 0, 0);
        assert!((c - Vec3::splat(0.05)).length() < 1e-6);
        assert_eq!(s.voxel_of(c), IVec3::ZERO);
    }
}
