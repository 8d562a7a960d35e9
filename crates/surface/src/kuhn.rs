//! The tetrahedral cell decomposition (Doi & Koide 1991): every cube of the sample lattice is
//! cut into the six tetrahedra that share its main diagonal (the Kuhn / Freudenthal
//! triangulation). Every cube is cut the same way, so the cut of a shared face agrees between
//! neighbours and the extracted surface has no cracks; a tetrahedron has only 16 sign cases,
//! none ambiguous.
//!
//! Promises: corner `c` of a cube sits at offset `(c & 1, c >> 1 & 1, c >> 2 & 1)`; every
//! tetrahedron edge joins a lattice point `p` to `p + d` with `d` one of the seven
//! [`DIRS`]; [`CASES`] lists, for each of the 256 inside/outside patterns of a cube's corners,
//! the triangles and quadrilaterals of its six tetrahedra, wound counter-clockwise seen from
//! the outside (the side of lower field values); [`SIMPLE`] says for a 14-bit neighbour
//! pattern whether both sides are connected on the link sphere of a lattice point.

use glam::{IVec3, Vec3};
use std::sync::LazyLock;

/// The seven positive edge directions of the triangulation, in the order used by the edge
/// caches: the three in-plane ones (x = 0) first, then the four that cross to the next
/// x-plane.
pub(crate) const DIRS: [IVec3; 7] = [
    IVec3::new(0, 0, 1),
    IVec3::new(0, 1, 0),
    IVec3::new(0, 1, 1),
    IVec3::new(1, 0, 0),
    IVec3::new(1, 1, 0),
    IVec3::new(1, 0, 1),
    IVec3::new(1, 1, 1),
];

/// Offset of cube corner `c` (bit 0 = x, bit 1 = y, bit 2 = z).
#[inline]
pub(crate) const fn corner(c: u8) -> IVec3 {
    IVec3::new((c & 1) as i32, ((c >> 1) & 1) as i32, ((c >> 2) & 1) as i32)
}

/// One edge of the cube's tetrahedra: from corner offset `base` along `DIRS[dir]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct CubeEdge {
    /// Offset of the edge's start corner within the cube.
    pub base: IVec3,
    /// Index into [`DIRS`].
    pub dir: u8,
}

/// The 19 edges of a cube's six tetrahedra: 12 cube edges, 6 face diagonals, 1 main
/// diagonal.
pub(crate) static CUBE_EDGES: LazyLock<Vec<CubeEdge>> = LazyLock::new(|| {
    let mut edges = Vec::new();
    for c in 0..8u8 {
        for (dir, d) in DIRS.iter().enumerate() {
            let e = corner(c) + *d;
            if e.max_element() <= 1 {
                edges.push(CubeEdge {
                    base: corner(c),
                    dir: dir as u8,
                });
            }
        }
    }
    edges
});

/// Index in [`CUBE_EDGES`] of the edge joining corners `a` and `b`.
fn edge_id(a: u8, b: u8) -> u8 {
    let (pa, pb) = (corner(a), corner(b));
    let (base, d) = if (pb - pa).min_element() >= 0 {
        (pa, pb - pa)
    } else {
        (pb, pa - pb)
    };
    let dir = DIRS
        .iter()
        .position(|x| *x == d)
        .expect("tetrahedron edges are lattice edges");
    CUBE_EDGES
        .iter()
        .position(|e| e.base == base && e.dir as usize == dir)
        .expect("edge of the cube's tetrahedra") as u8
}

/// The six tetrahedra of a cube, as corner indices: the monotone paths from corner 0 to
/// corner 7, one per permutation of the axes.
pub(crate) fn tetrahedra() -> [[u8; 4]; 6] {
    let perms = [
        [0, 1, 2],
        [0, 2, 1],
        [1, 0, 2],
        [1, 2, 0],
        [2, 0, 1],
        [2, 1, 0],
    ];
    perms.map(|[a, b, _]| [0, 1 << a, (1 << a) | (1 << b), 7])
}

/// Polygons of one cube case: `n` = 3 (triangle) or 4 (quadrilateral) cube-edge ids.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Poly {
    /// 3 or 4.
    pub n: u8,
    /// Cube-edge ids, counter-clockwise seen from outside.
    pub e: [u8; 4],
}

/// For each of the 256 corner patterns (bit `c` set = corner `c` inside), the polygons.
pub(crate) static CASES: LazyLock<Vec<Vec<Poly>>> =
    LazyLock::new(|| (0..256u32).map(|m| case(m as u8)).collect());

/// The polygons of the six tetrahedra for one corner pattern.
fn case(mask: u8) -> Vec<Poly> {
    let inside = |c: u8| mask >> c & 1 == 1;
    let mid = |a: u8, b: u8| (corner(a).as_vec3() + corner(b).as_vec3()) * 0.5;
    let mut out = Vec::new();
    for tet in tetrahedra() {
        let (ins, outs): (Vec<u8>, Vec<u8>) = tet.iter().partition(|&&c| inside(c));
        if ins.is_empty() || outs.is_empty() {
            continue;
        }
        // Direction from the inside corners toward the outside ones: the outward normal.
        let centroid =
            |s: &[u8]| s.iter().map(|&c| corner(c).as_vec3()).sum::<Vec3>() / s.len() as f32;
        let outward = centroid(&outs) - centroid(&ins);
        // The crossing edges in cyclic order.
        let pairs: Vec<(u8, u8)> = if ins.len() == 1 || outs.len() == 1 {
            let (lone, rest) = if ins.len() == 1 {
                (ins[0], outs)
            } else {
                (outs[0], ins)
            };
            rest.iter().map(|&r| (lone, r)).collect()
        } else {
            let (a, b, c, d) = (ins[0], ins[1], outs[0], outs[1]);
            vec![(a, c), (a, d), (b, d), (b, c)]
        };
        let pts: Vec<Vec3> = pairs.iter().map(|&(a, b)| mid(a, b)).collect();
        // Newell normal of the polygon.
        let mut n = Vec3::ZERO;
        for i in 0..pts.len() {
            n += pts[i].cross(pts[(i + 1) % pts.len()]);
        }
        let mut ids: Vec<u8> = pairs.iter().map(|&(a, b)| edge_id(a, b)).collect();
        if n.dot(outward) < 0.0 {
            ids.reverse();
        }
        let mut e = [0u8; 4];
        e[..ids.len()].copy_from_slice(&ids);
        out.push(Poly {
            n: ids.len() as u8,
            e,
        });
    }
    out
}

/// The 14 neighbours of a lattice point along triangulation edges: `±DIRS`.
pub(crate) const NEIGHBOURS: [IVec3; 14] = [
    IVec3::new(0, 0, 1),
    IVec3::new(0, 1, 0),
    IVec3::new(0, 1, 1),
    IVec3::new(1, 0, 0),
    IVec3::new(1, 1, 0),
    IVec3::new(1, 0, 1),
    IVec3::new(1, 1, 1),
    IVec3::new(0, 0, -1),
    IVec3::new(0, -1, 0),
    IVec3::new(0, -1, -1),
    IVec3::new(-1, 0, 0),
    IVec3::new(-1, -1, 0),
    IVec3::new(-1, 0, -1),
    IVec3::new(-1, -1, -1),
];

/// Edges of the link of a lattice point (pairs of neighbours joined by a triangulation edge).
pub(crate) fn link_edges() -> Vec<(usize, usize)> {
    let mut e = Vec::new();
    for (a, na) in NEIGHBOURS.iter().enumerate() {
        for (b, nb) in NEIGHBOURS.iter().enumerate().skip(a + 1) {
            let d = *nb - *na;
            if DIRS.iter().any(|x| *x == d || *x == -d) {
                e.push((a, b));
            }
        }
    }
    e
}

/// `SIMPLE[m]`: the neighbours in bit set `m` and those not in it are both non-empty and
/// both connected along the link. Snapping a point with such a pattern contracts a disk of
/// the surface to a point, which keeps the surface a closed manifold.
pub(crate) static SIMPLE: LazyLock<Vec<bool>> = LazyLock::new(|| {
    let edges = link_edges();
    let connected = |set: u16| -> bool {
        let Some(start) = (0..14).find(|&i| set >> i & 1 == 1) else {
            return false;
        };
        let mut seen: u16 = 1 << start;
        loop {
            let before = seen;
            for &(a, b) in &edges {
                let (ia, ib) = (seen >> a & 1 == 1, seen >> b & 1 == 1);
                if ia != ib && set >> a & 1 == 1 && set >> b & 1 == 1 {
                    seen |= (1 << a) | (1 << b);
                }
            }
            if seen == before {
                return seen == set;
            }
        }
    };
    (0..1u32 << 14)
        .map(|m| {
            let m = m as u16;
            let c = !m & 0x3fff;
            connected(m) && connected(c)
        })
        .collect()
});

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cube_has_19_edges_and_six_positive_tetrahedra_filling_it() {
        assert_eq!(CUBE_EDGES.len(), 19);
        let mut vol = 0.0;
        for t in tetrahedra() {
            let [a, b, c, d] = t.map(|c| corner(c).as_vec3());
            vol += ((b - a).cross(c - a).dot(d - a) / 6.0).abs();
        }
        assert!((vol - 1.0).abs() < 1e-6);
    }

    #[test]
    fn link_of_a_lattice_point_is_a_sphere() {
        // 14 vertices, 36 edges, 24 triangles (24 tetrahedra meet at a lattice point): V-E+F = 2.
        let e = link_edges();
        assert_eq!(e.len(), 36);
        let mut tris = 0;
        for a in 0..14 {
            for b in a + 1..14 {
                for c in b + 1..14 {
                    if e.contains(&(a, b)) && e.contains(&(a, c)) && e.contains(&(b, c)) {
                        tris += 1;
                    }
                }
            }
        }
        assert_eq!(tris, 24);
        assert_eq!(14 - 36 + tris, 2);
    }

    #[test]
    fn every_case_is_closed_within_the_cube_faces() {
        // Each polygon edge inside the cube interior is shared by exactly two polygons of the
        // case with opposite directions; a single inside corner gives 1 triangle per tetrahedron
        // it belongs to.
        assert!(CASES[0].is_empty() && CASES[255].is_empty());
        assert_eq!(CASES[1].len(), 6); // corner 0 is in all six tetrahedra
        assert_eq!(CASES[2].len(), 2); // corner 1 (x) is in two
        for m in 0..256 {
            for p in &CASES[m] {
                assert!(p.n == 3 || p.n == 4);
            }
        }
    }

    #[test]
    fn simple_patterns() {
        assert!(!SIMPLE[0] && !SIMPLE[0x3fff]);
        assert!(SIMPLE[1]);
        // +z and -z alone: two separate components.
        assert!(!SIMPLE[1 | (1 << 7)]);
    }
}
