//! A 3-D cellular (Worley) field: the Voronoi cells of one site per lattice cell, found
//! exactly, with the distance to the cell's boundary.
//!
//! Sites: lattice cell `c ∈ ℤ³` (unit cells) holds one site at `c + ½ + a·(u − ½)`, with
//! `u ∈ [0, 1)³` from a hash of `(key, c)` and jitter `a ∈ [0, 1]` (0 = a regular lattice,
//! 1 = anywhere in the cell). Everything is a pure function of position and key: no tables,
//! no state, so the field has no seams anywhere in space (it repeats every 2^21 cells).
//!
//! Exactness: the search starts with the 3³ cells around the query and widens (5³, 7³) only
//! when a site outside the searched block could still be nearer, or could bound the cell more
//! tightly. A site outside a block of radius `r` lies at least
//! `d_out = (distance from q to the block's faces) + (1 − a)/2` away; the nearest site is
//! exact when `F1 ≤ d_out`, and the boundary distance when `d_edge ≤ (d_out − F1)/2` (the
//! bisector of a site at distance `d` is at least `(d − F1)/2` away). So the result does not
//! depend on which block was searched, and there are no lattice-aligned seams.

use glam::DVec3;
use snowscape_core::rng::mix64;

/// Lattice cells per period of the field along each axis (2^21): cell coordinates are packed
/// into 21 bits each and hashed once, so the field repeats every 2^21 cells (about 1 km for
/// 0.5 mm grains, 100 m for the finest 0.05 mm), far beyond any scene.
pub(crate) const PERIOD_CELLS: i64 = 1 << 21;

/// Hash of lattice cell `c` under `key` (one mix of the packed coordinates).
#[inline(always)]
pub(crate) fn cell_hash(key: u64, c: [i64; 3]) -> u64 {
    const M: u64 = (PERIOD_CELLS - 1) as u64;
    let packed = (c[0] as u64 & M) | ((c[1] as u64 & M) << 21) | ((c[2] as u64 & M) << 42);
    mix64(key ^ packed)
}

/// Site of lattice cell `c`, in lattice units.
#[inline(always)]
pub(crate) fn site(key: u64, c: [i64; 3], jitter: f64) -> (DVec3, u64) {
    const S: f64 = 1.0 / (1u64 << 21) as f64;
    let h = cell_hash(key, c);
    let u = DVec3::new(
        (h & 0x1F_FFFF) as f64,
        ((h >> 21) & 0x1F_FFFF) as f64,
        ((h >> 42) & 0x1F_FFFF) as f64,
    ) * S;
    let base = DVec3::new(c[0] as f64, c[1] as f64, c[2] as f64);
    (base + 0.5 + jitter * (u - 0.5), h)
}

/// The Voronoi cell containing a query point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Nearest {
    /// Site of the cell, lattice units.
    pub site: DVec3,
    /// Hash of the site's lattice cell (its identity).
    pub hash: u64,
    /// Distance from the query to the site (F1), lattice units.
    pub f1: f64,
    /// Distance from the query to the cell's boundary, lattice units.
    pub d_edge: f64,
}

/// Nearest site and distance to its Voronoi boundary at `q` (lattice units).
pub(crate) fn nearest(key: u64, q: DVec3, jitter: f64) -> Nearest {
    let c0 = q.floor();
    let ci = [c0.x as i64, c0.y as i64, c0.z as i64];
    let margin = 0.5 * (1.0 - jitter);
    let mut best = Nearest {
        site: q,
        hash: 0,
        f1: f64::INFINITY,
        d_edge: 0.0,
    };
    let mut sites: Vec<(DVec3, u64, f64)> = Vec::new();
    let mut small = [(DVec3::ZERO, 0u64, 0f64); 27];
    for r in 1i64..=3 {
        // Sites of the block of radius r, with squared distances.
        let list: &mut [(DVec3, u64, f64)] = if r == 1 {
            let mut i = 0;
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        let (s, h) = site(
                            key,
                            [
                                ci[0].wrapping_add(dx),
                                ci[1].wrapping_add(dy),
                                ci[2].wrapping_add(dz),
                            ],
                            jitter,
                        );
                        small[i] = (s, h, s.distance_squared(q));
                        i += 1;
                    }
                }
            }
            &mut small
        } else {
            sites.clear();
            for dx in -r..=r {
                for dy in -r..=r {
                    for dz in -r..=r {
                        let (s, h) = site(
                            key,
                            [
                                ci[0].wrapping_add(dx),
                                ci[1].wrapping_add(dy),
                                ci[2].wrapping_add(dz),
                            ],
                            jitter,
                        );
                        sites.push((s, h, s.distance_squared(q)));
                    }
                }
            }
            &mut sites
        };
        // F1 and F2. Ties (measure zero) go to the lowest hash so the choice is order-free.
        let (mut i1, mut i2) = (0, usize::MAX);
        for (i, e) in list.iter().enumerate().skip(1) {
            let b = &list[i1];
            if e.2 < b.2 || (e.2 == b.2 && e.1 < b.1) {
                i2 = i1;
                i1 = i;
            } else if i2 == usize::MAX || e.2 < list[i2].2 {
                i2 = i;
            }
        }
        let (s1, h1, d2_1) = list[i1];
        let f1 = d2_1.sqrt();
        // Distance to the boundary: nearest bisector plane, (d_j² − F1²) / (2 |s_j − s_1|).
        // Start from the second-nearest site's bisector (usually the nearest one); after
        // that only sites with d_j < F1 + 2 d_edge can have a nearer bisector.
        let bisector = |sj: DVec3, d2_j: f64| {
            let sep = sj.distance(s1);
            if sep > 0.0 {
                (d2_j - d2_1) / (2.0 * sep)
            } else {
                f64::INFINITY
            }
        };
        let mut d_edge = bisector(list[i2].0, list[i2].2);
        for (i, &(sj, _, d2_j)) in list.iter().enumerate() {
            let lb = f1 + 2.0 * d_edge;
            if i == i1 || i == i2 || d2_j >= lb * lb {
                continue;
            }
            d_edge = d_edge.min(bisector(sj, d2_j));
        }
        best = Nearest {
            site: s1,
            hash: h1,
            f1,
            d_edge: d_edge.max(0.0),
        };
        // Is the answer certain? Distance from q to the faces of the searched block.
        let rf = r as f64;
        let to_face = (0..3)
            .map(|a| {
                let (qa, ca) = (q[a], c0[a]);
                (qa - (ca - rf)).min((ca + rf + 1.0) - qa)
            })
            .fold(f64::INFINITY, f64::min);
        let d_out = to_face + margin;
        if f1 <= d_out && best.d_edge <= 0.5 * (d_out - f1) {
            return best;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Brute force over a wide block agrees with the adaptive search, including points just
    /// either side of lattice faces (where a fixed 3³ search would seam).
    #[test]
    fn adaptive_search_is_exact() {
        let key = 99;
        for jitter in [0.0, 0.8, 1.0] {
            let mut rng = snowscape_core::rng::stream(5, "test", (jitter * 10.0) as u64);
            for t in 0..3000 {
                let mut q = DVec3::new(
                    rand::RngExt::random::<f64>(&mut rng) * 40.0 - 20.0,
                    rand::RngExt::random::<f64>(&mut rng) * 40.0 - 20.0,
                    rand::RngExt::random::<f64>(&mut rng) * 40.0 - 20.0,
                );
                if t % 3 == 0 {
                    q.x = q.x.round() + if t % 2 == 0 { 1e-9 } else { -1e-9 };
                }
                let got = nearest(key, q, jitter);
                let c = q.floor();
                let mut all = Vec::new();
                for dx in -4..=4i64 {
                    for dy in -4..=4i64 {
                        for dz in -4..=4i64 {
                            all.push(site(
                                key,
                                [c.x as i64 + dx, c.y as i64 + dy, c.z as i64 + dz],
                                jitter,
                            ));
                        }
                    }
                }
                let (s1, h1) = *all
                    .iter()
                    .min_by(|a, b| a.0.distance_squared(q).total_cmp(&b.0.distance_squared(q)))
                    .unwrap();
                assert_eq!(got.hash, h1, "jitter {jitter} q {q:?}");
                let f1 = s1.distance(q);
                let d_edge = all
                    .iter()
                    .filter(|s| s.1 != h1)
                    .map(|s| (s.0.distance_squared(q) - f1 * f1) / (2.0 * s.0.distance(s1)))
                    .fold(f64::INFINITY, f64::min);
                assert!((got.f1 - f1).abs() < 1e-12);
                assert!(
                    (got.d_edge - d_edge).abs() < 1e-9,
                    "d_edge {} vs {d_edge}",
                    got.d_edge
                );
            }
        }
    }
}
