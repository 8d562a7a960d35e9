//! Mesh checks: counts, watertightness, orientation, Euler characteristic, volume and area.
//!
//! Promises: [`mesh_stats`] reads any [`TriMesh`] (indices out of range are counted, never
//! followed). A closed, consistently oriented 2-manifold has `boundary_edges`,
//! `non_manifold_edges`, `misoriented_edges` and `non_manifold_vertices` all 0; then
//! `euler_characteristic` is 2 per sphere-like piece, 0 per torus, and `volume` is the
//! enclosed volume (positive when outward oriented).

use snowscape_core::TriMesh;
use std::collections::HashMap;

/// Figures of a triangle mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshStats {
    /// Vertices used by at least one triangle.
    pub vertices: usize,
    /// Triangles.
    pub triangles: usize,
    /// Distinct undirected edges.
    pub edges: usize,
    /// Edges with exactly one triangle (holes).
    pub boundary_edges: usize,
    /// Edges with three or more triangles.
    pub non_manifold_edges: usize,
    /// Two-triangle edges walked the same way by both (inconsistent orientation).
    pub misoriented_edges: usize,
    /// Vertices whose triangles do not form one fan (pinch points).
    pub non_manifold_vertices: usize,
    /// Triangles with a repeated or out-of-range index, or zero area.
    pub degenerate_triangles: usize,
    /// V − E + F.
    pub euler_characteristic: i64,
    /// Signed enclosed volume, m³ (divergence theorem).
    pub volume: f64,
    /// Surface area, m².
    pub area: f64,
}

impl MeshStats {
    /// True for a closed, consistently oriented 2-manifold.
    pub fn is_closed_manifold(&self) -> bool {
        self.boundary_edges == 0
            && self.non_manifold_edges == 0
            && self.misoriented_edges == 0
            && self.non_manifold_vertices == 0
    }
}

/// Computes [`MeshStats`] (hash maps over edges; meant for tests and checks, not hot paths).
pub fn mesh_stats(mesh: &TriMesh) -> MeshStats {
    let nv = mesh.positions.len();
    let mut used = vec![false; nv];
    // Undirected edge -> (triangles, sum of +1 for a<b walks and -1 for b<a walks).
    let mut edges: HashMap<(u32, u32), (u32, i32)> = HashMap::new();
    // Per vertex: the opposite edges of its triangles (its link).
    let mut link: Vec<(u32, u32, u32)> = Vec::new();
    let (mut degenerate, mut volume, mut area) = (0usize, 0.0f64, 0.0f64);
    let mut valid = 0usize;
    for t in &mesh.triangles {
        let [a, b, c] = *t;
        if t.iter().any(|&x| x as usize >= nv) || a == b || b == c || a == c {
            degenerate += 1;
            continue;
        }
        valid += 1;
        let [pa, pb, pc] = t.map(|x| mesh.positions[x as usize].as_dvec3());
        let cr = (pb - pa).cross(pc - pa);
        if cr.length_squared() == 0.0 {
            degenerate += 1;
        }
        area += 0.5 * cr.length();
        volume += pa.dot(pb.cross(pc)) / 6.0;
        for (u, v, w) in [(a, b, c), (b, c, a), (c, a, b)] {
            used[u as usize] = true;
            let e = edges.entry((u.min(v), u.max(v))).or_insert((0, 0));
            e.0 += 1;
            e.1 += if u < v { 1 } else { -1 };
            link.push((u, v, w));
        }
    }
    let (mut boundary, mut non_manifold, mut misoriented) = (0, 0, 0);
    for &(n, s) in edges.values() {
        match n {
            1 => boundary += 1,
            2 if s != 0 => misoriented += 1,
            2 => {}
            _ => non_manifold += 1,
        }
    }
    // A vertex is manifold when its link edges (v -> w of each triangle (u, v, w)) chain
    // into one cycle: every link vertex appears once as a start and once as an end, and
    // following the chain from one start visits them all.
    link.sort_unstable();
    let mut non_manifold_vertices = 0;
    let mut i = 0;
    while i < link.len() {
        let u = link[i].0;
        let mut j = i;
        while j < link.len() && link[j].0 == u {
            j += 1;
        }
        let fan = &link[i..j];
        let mut next: HashMap<u32, u32> = HashMap::new();
        let mut ok = true;
        for &(_, v, w) in fan {
            if next.insert(v, w).is_some() {
                ok = false;
            }
        }
        if ok {
            let start = fan[0].1;
            let (mut at, mut steps) = (start, 0);
            loop {
                match next.get(&at) {
                    Some(&w) => {
                        at = w;
                        steps += 1;
                    }
                    None => {
                        ok = false;
                        break;
                    }
                }
                if at == start || steps > fan.len() {
                    break;
                }
            }
            ok &= at == start && steps == fan.len();
        }
        if !ok {
            non_manifold_vertices += 1;
        }
        i = j;
    }
    let vertices = used.iter().filter(|&&u| u).count();
    MeshStats {
        vertices,
        triangles: mesh.triangles.len(),
        edges: edges.len(),
        boundary_edges: boundary,
        non_manifold_edges: non_manifold,
        misoriented_edges: misoriented,
        non_manifold_vertices,
        degenerate_triangles: degenerate,
        euler_characteristic: vertices as i64 - edges.len() as i64 + valid as i64,
        volume,
        area,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn tetra() -> TriMesh {
        TriMesh {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z],
            normals: vec![],
            triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
        }
    }

    #[test]
    fn tetrahedron_is_a_closed_sphere() {
        let s = mesh_stats(&tetra());
        assert!(s.is_closed_manifold(), "{s:?}");
        assert_eq!(s.euler_characteristic, 2);
        assert!((s.volume - 1.0 / 6.0).abs() < 1e-12);
    }

    #[test]
    fn detects_holes_flips_and_pinches() {
        let mut m = tetra();
        m.triangles.pop();
        assert_eq!(mesh_stats(&m).boundary_edges, 3);
        let mut m = tetra();
        m.triangles[0] = [0, 1, 2];
        assert!(mesh_stats(&m).misoriented_edges > 0);
        // Two tetrahedra sharing one vertex: edges fine, the shared vertex is a pinch.
        let mut m = tetra();
        let t2 = tetra().transformed(|p| -p, |n| n);
        let mut t2 = t2;
        for t in &mut t2.triangles {
            t.swap(1, 2);
        }
        m.append(&t2);
        // Merge vertex 4 (the second origin) into vertex 0.
        for t in &mut m.triangles {
            for x in t.iter_mut() {
                if *x == 4 {
                    *x = 0;
                }
            }
        }
        let s = mesh_stats(&m);
        assert_eq!(
            (s.boundary_edges, s.non_manifold_edges, s.misoriented_edges),
            (0, 0, 0)
        );
        assert_eq!(s.non_manifold_vertices, 1);
    }
}
