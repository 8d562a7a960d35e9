//! The snow grid and its stability rules: where a parcel that has arrived finally rests.
//!
//! Snow is counted in parcels per voxel (`count`, 0 … m; fill fraction = count / m), so the
//! mass is exact integer bookkeeping. A voxel is *full* when it holds m parcels and *occupied*
//! when it is solid or full. A parcel that arrives at voxel c settles by these rules:
//!
//! 1. **Anchored**: c already holds snow (it was placed under one of these rules) — go to 3.
//! 2. **Supported** from below (the voxel below is occupied) — go to 3. Otherwise it may be
//!    **held sideways** (only where it first touched, or where it rolled over an edge): at
//!    least `k` of its 4 side neighbours *hold* (are solid, or full snow that is itself
//!    supported from below) and its overhang o ≤ o_max, where o = 1 + the least o of those
//!    neighbours (solid 0; snow supported from below inherits the o of what is under it).
//!    Hanging snow holds nothing, so a cap leans out at most one voxel per layer (45°) and
//!    never grows a thin sheet. Else the parcel drops straight down to the first support.
//! 3. **Repose**: with H the surface height (voxel units, fill counted from the voxel's
//!    bottom), the parcel stays if H_c + 1/m − H_n ≤ tan θ · d for each of the 8 neighbouring
//!    columns n at distance d (1 or √2). H_n is searched downward from the parcel's level to
//!    the base of its own snow stack; a neighbour with nothing that high is an *edge*, and
//!    the drop there is measured to the base, and the stack may stand max(tan θ · d, H_s)
//!    high (H_s the standing height of cohesive snow: a wet cushion ends in a wall at a
//!    plate's edge, dry snow in a bevel at the angle of repose). The same height bounds a
//!    **cut**: a neighbour whose surface is bare solid (ground or an object, no snow on it)
//!    beside a parcel still where it landed (no repose move yet), when the stack is backed
//!    (the column opposite that neighbour is within tan θ · d of the parcel's surface): the
//!    face of a deposit beside a bare patch, such as a roof's shadow in calm air, stands
//!    vertical up to H_s, the critical height of a vertical cut H = 4c/(ρg) (Terzaghi) that
//!    H_s stands for (`density` rule 5). Snow that slides (has moved) and a peak (nothing
//!    behind it) still rest at the angle of repose, so a poured cone keeps its flanks.
//!    Otherwise the parcel moves to one of the too-low neighbours (chosen at
//!    random weighted by the excess drop, from the parcel's seeded hash): onto its surface,
//!    or over an edge, where it may be held sideways (wet snow grows a cap, 冠雪) or falls.
//!
//! Moving only ever lowers the parcel's surface, so the process ends. Every voxel with snow
//! satisfies, when placed and forever after (snow is never removed): supported below, or held
//! by `k` side neighbours (solid, or full snow supported from below) with o ≤ o_max ([`stability_violations`] checks this).
//!
//! Neighbours include the columns across the domain's sides where the ground joins level
//! (`crate::tiling`), so snow at an edge column settles as it would inside.

use crate::density::SnowRules;
use crate::tiling::Tiling;
use snowscape_core::{Dims, Grid3, SolidGrid, rng};

/// Side neighbours (dx, dz).
pub(crate) const SIDES: [(i64, i64); 4] = [(1, 0), (-1, 0), (0, 1), (0, -1)];
/// The 8 neighbouring columns with their distances.
const RING: [(i64, i64, f32); 8] = [
    (1, 0, 1.0),
    (-1, 0, 1.0),
    (0, 1, 1.0),
    (0, -1, 1.0),
    (1, 1, std::f32::consts::SQRT_2),
    (1, -1, std::f32::consts::SQRT_2),
    (-1, 1, std::f32::consts::SQRT_2),
    (-1, -1, std::f32::consts::SQRT_2),
];

/// The most moves one parcel may make before it is put where it is.
const MAX_MOVES: u32 = 4096;

/// The stability rules in voxel units.
#[derive(Clone, Copy, Debug)]
pub(crate) struct VoxelRules {
    pub tan_theta: f32,
    pub k_lateral: u32,
    pub o_max: u32,
    /// Height (voxels) a stack may stand over an edge or in a cut face.
    pub stand: f32,
    pub m: u8,
}

impl VoxelRules {
    pub fn new(rules: &SnowRules, h: f32, m: u8) -> Self {
        VoxelRules {
            tan_theta: rules.tan_repose(),
            k_lateral: rules.lateral_support,
            o_max: rules.max_overhang_voxels(h),
            stand: rules.standing_height_m / h,
            m,
        }
    }
}

/// Where a settled parcel went.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Settled {
    /// Into voxel `idx`; `first` when the voxel held no snow before.
    Into { idx: usize, first: bool },
    /// Fell out of the bottom of the domain.
    Escaped,
}

/// The snow being built: parcel counts, overhang distances and column tops.
pub(crate) struct SnowState<'a> {
    pub solid: &'a SolidGrid,
    pub dims: Dims,
    pub count: Vec<u8>,
    pub over: Vec<u8>,
    /// Per column (i·nz + k): one above the highest solid or snow voxel (0 = none).
    pub col_top: Vec<u16>,
    /// How the domain's sides join (neighbours across them).
    pub tiling: &'a Tiling,
    pub rules: VoxelRules,
    /// Parcels put where they were after [`MAX_MOVES`].
    pub forced: u64,
}

impl<'a> SnowState<'a> {
    pub fn new(solid: &'a SolidGrid, tiling: &'a Tiling, rules: VoxelRules) -> Self {
        let dims = solid.spec.dims;
        let mut col_top = vec![0u16; dims.nx * dims.nz];
        for i in 0..dims.nx {
            for k in 0..dims.nz {
                for j in (0..dims.ny).rev() {
                    if solid.is_solid(i, j, k) {
                        col_top[i * dims.nz + k] = (j + 1) as u16;
                        break;
                    }
                }
            }
        }
        SnowState {
            solid,
            dims,
            count: vec![0; dims.len()],
            over: vec![0; dims.len()],
            col_top,
            tiling,
            rules,
            forced: 0,
        }
    }

    #[inline(always)]
    fn idx(&self, i: usize, j: usize, k: usize) -> usize {
        self.dims.index(i, j, k)
    }

    #[inline(always)]
    fn is_solid_idx(&self, idx: usize) -> bool {
        self.solid.labels.as_slice()[idx] != SolidGrid::AIR
    }

    /// Solid or full snow.
    #[inline(always)]
    fn occupied(&self, idx: usize) -> bool {
        self.is_solid_idx(idx) || self.count[idx] >= self.rules.m
    }

    /// Solid or any snow.
    #[inline(always)]
    fn nonempty(&self, idx: usize) -> bool {
        self.is_solid_idx(idx) || self.count[idx] > 0
    }

    /// Overhang distance an occupied voxel passes on to snow held by it.
    #[inline(always)]
    fn over_of(&self, idx: usize) -> u32 {
        if self.is_solid_idx(idx) {
            0
        } else {
            self.over[idx] as u32
        }
    }

    /// Side neighbour column, across the domain's sides where they join.
    #[inline(always)]
    fn side(&self, i: usize, k: usize, dx: i64, dz: i64) -> Option<(usize, usize)> {
        self.tiling.side(i, k, dx, dz)
    }

    /// Can voxel (i, j, k) hold snow beside it? Solid can; snow only when full and itself
    /// supported from below (hanging snow holds nothing, so a cap leans out one voxel per
    /// layer, 45°, and never grows a thin sheet).
    #[inline]
    fn holds_sideways(&self, i: usize, j: usize, k: usize) -> bool {
        let q = self.idx(i, j, k);
        self.is_solid_idx(q)
            || (self.count[q] >= self.rules.m && j > 0 && self.occupied(self.idx(i, j - 1, k)))
    }

    /// The overhang a parcel at (i, j, k) would have if held sideways, or `None` when it
    /// is not held (fewer than k occupied side neighbours, or too far out).
    fn lateral_hold(&self, i: usize, j: usize, k: usize) -> Option<u32> {
        let mut n = 0;
        let mut o_min = u32::MAX;
        for (dx, dz) in SIDES {
            if let Some((a, b)) = self.side(i, k, dx, dz) {
                let q = self.idx(a, j, b);
                if self.holds_sideways(a, j, b) {
                    n += 1;
                    o_min = o_min.min(self.over_of(q));
                }
            }
        }
        let o = o_min.saturating_add(1);
        (n >= self.rules.k_lateral && o <= self.rules.o_max).then_some(o)
    }

    /// The lowest level of the unbroken snow stack under (i, j, k): j, or lower while the
    /// voxels beneath hold snow.
    fn stack_base(&self, i: usize, j: usize, k: usize) -> usize {
        let mut base = j;
        while base > 0 {
            let q = self.idx(i, base - 1, k);
            if self.is_solid_idx(q) || self.count[q] == 0 {
                break;
            }
            base -= 1;
        }
        base
    }

    /// Is the stack at (i, j, k) backed on the side away from neighbour `(dx, dz)`: does
    /// the opposite column have a surface (snow or solid, searched down from level j to
    /// `base` − 1) at least `min_h` high? A face with snow behind it, not a peak.
    fn backed(
        &self,
        i: usize,
        j: usize,
        k: usize,
        (dx, dz): (i64, i64),
        min_h: f32,
        base: usize,
    ) -> bool {
        let Some((a, b)) = self.side(i, k, -dx, -dz) else {
            return false;
        };
        let m = self.rules.m as f32;
        for y in (base.saturating_sub(1)..=j).rev() {
            let q = self.idx(a, y, b);
            if self.is_solid_idx(q) {
                return y as f32 + 1.0 >= min_h;
            }
            let cnt = self.count[q];
            if cnt > 0 {
                return y as f32 + cnt as f32 / m >= min_h;
            }
        }
        false
    }

    /// Drops from (i, j, k) to the first voxel that holds snow or is supported below;
    /// `None` when it falls out of the bottom.
    fn drop_down(&self, i: usize, mut j: usize, k: usize) -> Option<usize> {
        loop {
            if self.count[self.idx(i, j, k)] > 0 {
                return Some(j);
            }
            if j == 0 {
                return None;
            }
            if self.occupied(self.idx(i, j - 1, k)) {
                return Some(j);
            }
            j -= 1;
        }
    }

    /// Settles parcel `p` that arrived at voxel `start` (free or holding some snow).
    pub fn settle(&mut self, start: usize, p: u64, seed: u64) -> Settled {
        let m = self.rules.m as f32;
        let (mut i, mut j, mut k) = self.dims.coords(start);
        // A full voxel takes no more: start on top of it.
        while self.occupied(self.idx(i, j, k)) {
            if j + 1 >= self.dims.ny {
                return Settled::Escaped;
            }
            j += 1;
        }
        // May the parcel be held sideways where it is now (first touch, or over an edge)?
        let mut may_hang = true;
        // Still where it landed (no repose move yet): it may stand in a cut face.
        let mut fresh = true;
        let mut moves = 0u32;
        loop {
            let c = self.idx(i, j, k);
            // Rules 1 and 2: anchored, supported, held, or drop.
            let mut hang: Option<u32> = None;
            if self.count[c] == 0 {
                let supported = j > 0 && self.occupied(self.idx(i, j - 1, k));
                if !supported {
                    hang = if may_hang {
                        self.lateral_hold(i, j, k)
                    } else {
                        None
                    };
                    if hang.is_none() {
                        match self.drop_down(i, j, k) {
                            Some(y) => {
                                j = y;
                                may_hang = false;
                                continue;
                            }
                            None => return Settled::Escaped,
                        }
                    }
                }
            }
            moves += 1;
            if moves > MAX_MOVES {
                self.forced += 1;
                return self.deposit(i, j, k, hang);
            }
            // Rule 3: repose. Base of this column's snow stack.
            // The stack's base, found only when needed (most parcels never need it: their
            // neighbours have snow at level j or j − 1).
            let mut base_found: Option<usize> = None;
            let mut base_of = |this: &Self| -> usize {
                *base_found.get_or_insert_with(|| this.stack_base(i, j, k))
            };
            let h_c = j as f32 + (self.count[c] as f32 + 1.0) / m;
            let mut cand: [(usize, usize, f32, bool, f32); 8] = [(0, 0, 0.0, false, 0.0); 8];
            let mut n_cand = 0;
            let mut total = 0.0f32;
            for (dx, dz, d) in RING {
                let Some((a, b)) = self.side(i, k, dx, dz) else {
                    continue;
                };
                // Surface of the neighbour column, searched down from level j to the level
                // of what supports this stack (base − 1); nothing there makes it an edge.
                let mut h_n = None;
                let mut bare = false;
                let mut y = j as i64;
                // Levels j and j − 1 are never below base − 1.
                while y >= 0 && (y + 1 >= j as i64 || y >= base_of(self) as i64 - 1) {
                    let q = self.idx(a, y as usize, b);
                    if self.is_solid_idx(q) {
                        h_n = Some(y as f32 + 1.0);
                        bare = true;
                        break;
                    }
                    let cnt = self.count[q];
                    if cnt > 0 {
                        h_n = Some(y as f32 + cnt as f32 / m);
                        break;
                    }
                    y -= 1;
                }
                let (h, edge) = match h_n {
                    Some(h) => (h, false),
                    None => (base_of(self) as f32, true),
                };
                // At an edge cohesive snow may stand in a vertical wall up to `stand`; so
                // may the face of a fresh deposit beside bare ground (a cut: module notes, rule 3).
                let repose = self.rules.tan_theta * d;
                let mut limit = if edge {
                    repose.max(self.rules.stand)
                } else {
                    repose
                };
                if bare
                    && fresh
                    && h_c - h > limit
                    && self.backed(i, j, k, (dx, dz), h_c - repose, base_of(self))
                {
                    limit = repose.max(self.rules.stand);
                }
                let excess = h_c - h - limit;
                if excess > 1e-6 {
                    cand[n_cand] = (a, b, h, edge, excess);
                    n_cand += 1;
                    total += excess;
                }
            }
            if n_cand == 0 {
                return self.deposit(i, j, k, hang);
            }
            // Move to a too-low neighbour, chosen with probability ∝ its excess drop.
            let u = rng::hash01(
                seed,
                "settle",
                p.wrapping_mul(8192).wrapping_add(moves as u64),
            ) as f32
                * total;
            let mut acc = 0.0;
            let mut pick = n_cand - 1;
            for (n, cd) in cand[..n_cand].iter().enumerate() {
                acc += cd.4;
                if u < acc {
                    pick = n;
                    break;
                }
            }
            let (a, b, h, edge, _) = cand[pick];
            fresh = false;
            if !edge {
                // Onto the neighbour's surface (into its partial voxel, or onto its top).
                let y = h.floor();
                let y = if h > y { y as usize } else { h as usize };
                (i, j, k) = (a, y, b);
                may_hang = false;
                continue;
            }
            // Over an edge: held sideways at the highest level that holds, else fall.
            let mut held = None;
            let base = base_of(self);
            for y in (base..=j).rev() {
                if !self.nonempty(self.idx(a, y, b)) && self.lateral_hold(a, y, b).is_some() {
                    held = Some(y);
                    break;
                }
            }
            match held {
                Some(y) => {
                    (i, j, k) = (a, y, b);
                    may_hang = true;
                }
                None => match self.drop_down(a, base, b) {
                    Some(y) => {
                        (i, j, k) = (a, y, b);
                        may_hang = false;
                    }
                    None => return Settled::Escaped,
                },
            }
        }
    }

    /// The floor of column (i, k) for drifting: the first level j from the bottom that is
    /// neither solid (other than a screen, `screen(label)`) nor full snow; its parcels are
    /// the bed's partial top. Snow resting on a screen or hanging beside an edge is above
    /// the floor (the saltating snow passes under a fence's bottom gap and through it).
    pub fn floor(&self, i: usize, k: usize, screen: &dyn Fn(u16) -> bool) -> usize {
        let mut j = 0;
        while j < self.dims.ny {
            let q = self.idx(i, j, k);
            let l = *self.solid.labels.get(i, j, k);
            let wall = l != SolidGrid::AIR && !screen(l);
            if !(wall || (l == SolidGrid::AIR && self.count[q] >= self.rules.m)) {
                break;
            }
            j += 1;
        }
        j
    }

    /// Takes one parcel off the top of column (i, k)'s floor (the partial voxel at `floor`,
    /// else the full snow voxel under it) for the wind, when that keeps every rule: the
    /// voxel is snow, and no hanging snow beside it holds onto it. Returns the voxel.
    pub fn erode(&mut self, i: usize, k: usize, floor: usize) -> Option<usize> {
        let j = if floor < self.dims.ny && self.count[self.idx(i, floor, k)] > 0 {
            floor
        } else if floor > 0 {
            floor - 1
        } else {
            return None;
        };
        let c = self.idx(i, j, k);
        if self.is_solid_idx(c) || self.count[c] == 0 {
            return None;
        }
        // Above it only air (or nothing) within the column, so nothing rests on it.
        if j + 1 < self.dims.ny && self.count[self.idx(i, j + 1, k)] > 0 {
            return None;
        }
        // A full voxel holds hanging snow beside it: keep it while any hangs there.
        if self.count[c] >= self.rules.m {
            for (dx, dz) in SIDES {
                if let Some((a, b)) = self.side(i, k, dx, dz) {
                    let q = self.idx(a, j, b);
                    let below_occupied = j > 0 && self.occupied(self.idx(a, j - 1, b));
                    if !self.is_solid_idx(q) && self.count[q] > 0 && !below_occupied {
                        return None;
                    }
                }
            }
        }
        self.count[c] -= 1;
        if self.count[c] == 0 {
            self.over[c] = 0;
            let col = i * self.dims.nz + k;
            if self.col_top[col] as usize == j + 1 {
                let mut t = j;
                while t > 0 && !self.nonempty(self.idx(i, t - 1, k)) {
                    t -= 1;
                }
                self.col_top[col] = t as u16;
            }
        }
        Some(c)
    }

    /// Parcels in voxel (i, j, k) (0 for solid).
    pub fn parcels(&self, i: usize, j: usize, k: usize) -> u8 {
        self.count[self.idx(i, j, k)]
    }

    /// Puts one parcel into (i, j, k); `hang` is its overhang when held sideways.
    fn deposit(&mut self, i: usize, j: usize, k: usize, hang: Option<u32>) -> Settled {
        let c = self.idx(i, j, k);
        let first = self.count[c] == 0;
        if first {
            self.over[c] = match hang {
                Some(o) => o.min(255) as u8,
                None if j > 0 => self.over_of(self.idx(i, j - 1, k)).min(255) as u8,
                None => 0,
            };
            let top = &mut self.col_top[i * self.dims.nz + k];
            *top = (*top).max((j + 1) as u16);
        }
        self.count[c] += 1;
        Settled::Into { idx: c, first }
    }

    /// The fill fraction grid.
    pub fn fill(&self) -> Grid3<f32> {
        let inv = 1.0 / self.rules.m as f32;
        let data = self.count.iter().map(|&c| c as f32 * inv).collect();
        Grid3::from_vec(self.dims, data).unwrap_or_else(|| Grid3::new(self.dims))
    }
}

/// Counts snow voxels that break the stability rules: snow inside a solid, or snow that is
/// neither supported from below (solid or full snow) nor held by at least `k` side
/// neighbours (solid, or full snow supported from below) within the overhang limit. `snow`
/// is a fill-fraction grid (full = 1).
pub fn stability_violations(solid: &SolidGrid, snow: &Grid3<f32>, rules: &SnowRules) -> usize {
    let d = solid.spec.dims;
    if snow.dims() != d {
        return d.len();
    }
    let h = solid.spec.voxel;
    let tiling = Tiling::new(solid);
    let k_lat = rules.lateral_support;
    let o_max = rules.max_overhang_voxels(h);
    let full = |i: usize, j: usize, k: usize| *snow.get(i, j, k) >= 1.0 - 1e-4;
    let occ = |i: usize, j: usize, k: usize| solid.is_solid(i, j, k) || full(i, j, k);
    // Overhang distances: solid 0; snow supported from below inherits from below; hanging
    // snow is 1 + the least of the side neighbours that hold it (solid, or full snow that is
    // itself supported from below).
    let mut over = vec![0u32; d.len()];
    let mut bad = 0;
    let holds = |i: usize, j: usize, k: usize| {
        solid.is_solid(i, j, k) || (full(i, j, k) && j > 0 && occ(i, j - 1, k))
    };
    for (j, pass) in (0..d.ny).flat_map(|j| [(j, 0), (j, 1)]) {
        // Pass 0 of a layer: solid and supported voxels; pass 1: hanging ones.
        for i in 0..d.nx {
            for k in 0..d.nz {
                let c = d.index(i, j, k);
                let supported = j > 0 && occ(i, j - 1, k);
                if solid.is_solid(i, j, k) {
                    bad += (pass == 0 && *snow.get(i, j, k) > 0.0) as usize;
                    continue;
                }
                if *snow.get(i, j, k) <= 0.0 || supported != (pass == 0) {
                    if supported && pass == 0 {
                        over[c] = over[d.index(i, j - 1, k)];
                    }
                    continue;
                }
                if supported {
                    over[c] = over[d.index(i, j - 1, k)];
                    continue;
                }
                let mut n = 0;
                let mut o_min = u32::MAX;
                for (dx, dz) in SIDES {
                    let Some((a, b)) = tiling.side(i, k, dx, dz) else {
                        continue;
                    };
                    if holds(a, j, b) {
                        n += 1;
                        o_min = o_min.min(over[d.index(a, j, b)]);
                    }
                }
                over[c] = o_min.saturating_add(1);
                if n < k_lat || over[c] > o_max {
                    bad += 1;
                }
            }
        }
    }
    bad
}
