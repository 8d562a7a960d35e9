//! Marching tetrahedra, checked as geometry: closed oriented manifolds on random fields,
//! vertices on the iso-level, Euler characteristic and volume of a sphere and a torus,
//! snapping that removes slivers without holes, determinism across thread counts, an open
//! floor.

use glam::Vec3;
use proptest::prelude::*;
use snowscape_core::{Dims, Grid3, GridSpec, TriMesh};
use snowscape_surface::*;

fn unit_spec(d: Dims) -> GridSpec {
    GridSpec {
        origin: Vec3::ZERO,
        voxel: 1.0,
        dims: d,
    }
}

/// Padded lattice value (voxel centres; zero outside the grid).
fn lattice(f: &Grid3<f32>, l: [i64; 3]) -> f32 {
    let d = f.dims();
    let (i, j, k) = (l[0] - 1, l[1] - 1, l[2] - 1);
    if i < 0 || j < 0 || k < 0 || i >= d.nx as i64 || j >= d.ny as i64 || k >= d.nz as i64 {
        0.0
    } else {
        *f.get(i as usize, j as usize, k as usize)
    }
}

/// The piecewise-linear interpolant over the cube's six tetrahedra (the field MT contours),
/// at world point `p` of a unit spec.
fn pl_value(f: &Grid3<f32>, p: Vec3) -> f64 {
    let d = f.dims();
    let n = [d.nx as i64 + 2, d.ny as i64 + 2, d.nz as i64 + 2];
    let l = [p.x as f64 + 0.5, p.y as f64 + 0.5, p.z as f64 + 0.5];
    let mut c = [0i64; 3];
    let mut fr = [0f64; 3];
    for a in 0..3 {
        c[a] = (l[a].floor() as i64).clamp(0, n[a] - 2);
        fr[a] = l[a] - c[a] as f64;
    }
    let mut ax = [0usize, 1, 2];
    ax.sort_by(|&a, &b| fr[b].partial_cmp(&fr[a]).unwrap());
    let w = [
        1.0 - fr[ax[0]],
        fr[ax[0]] - fr[ax[1]],
        fr[ax[1]] - fr[ax[2]],
        fr[ax[2]],
    ];
    let mut at = c;
    let mut v = w[0] * lattice(f, at) as f64;
    for s in 0..3 {
        at[ax[s]] += 1;
        v += w[s + 1] * lattice(f, at) as f64;
    }
    v
}

/// Is `p` a lattice point (a snapped vertex)?
fn at_lattice_point(p: Vec3) -> bool {
    (p + Vec3::splat(0.5))
        .to_array()
        .iter()
        .all(|x| (x - x.round()).abs() < 1e-5)
}

fn grid_strategy(max_x: usize, max_yz: usize) -> impl Strategy<Value = Grid3<f32>> {
    (1..=max_x, 1..=max_yz, 1..=max_yz).prop_flat_map(|(a, b, c)| {
        let d = Dims::new(a, b, c);
        prop::collection::vec(
            prop_oneof![3 => 0.0f32..1.0, 1 => Just(0.0f32), 1 => Just(1.0f32)],
            d.len(),
        )
        .prop_map(move |v| Grid3::from_vec(d, v).unwrap())
    })
}

fn check_closed(m: &TriMesh) -> MeshStats {
    let s = mesh_stats(m);
    assert!(s.is_closed_manifold(), "{s:?}");
    assert_eq!(s.degenerate_triangles - zero_area(m), 0, "repeated indices");
    assert_eq!(m.normals.len(), m.positions.len());
    for n in &m.normals {
        assert!((n.length() - 1.0).abs() < 1e-4);
    }
    if !m.is_empty() {
        assert!(
            s.volume > 0.0,
            "outward orientation gives positive volume: {s:?}"
        );
    }
    s
}

fn zero_area(m: &TriMesh) -> usize {
    (0..m.len())
        .filter(|&t| {
            let [a, b, c] = m.corners(t);
            (b - a).cross(c - a).length_squared() == 0.0
        })
        .count()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    /// Random fields (several slabs along x): closed, oriented, vertices on the iso-level.
    #[test]
    fn random_fields_give_closed_oriented_surfaces_on_the_level(
        f in grid_strategy(20, 7), t in 0.15f32..0.85, snap in prop_oneof![Just(None), Just(Some(0.02f32)), Just(Some(0.3f32))],
    ) {
        let spec = unit_spec(f.dims());
        let m = marching_tetrahedra_with(&f, &spec, t, &TetraOptions { snap, ..Default::default() }).unwrap();
        check_closed(&m);
        // Every vertex on the level of the PL field; snapped ones within snap * |Δf| ≤ snap.
        for &p in &m.positions {
            let v = pl_value(&f, p);
            let err = (v - t as f64).abs();
            let ok = err <= 1e-5 || (snap.is_some() && at_lattice_point(p) && err <= snap.unwrap() as f64 + 1e-6);
            prop_assert!(ok, "vertex {p} has value {v}, threshold {t}, snap {snap:?}");
        }
        if snap.is_none() {
            prop_assert!(m.positions.iter().all(|&p| (pl_value(&f, p) - t as f64).abs() <= 1e-5));
        }
    }

    /// Fields with many values exactly at the threshold (vertices landing on lattice points).
    #[test]
    fn exact_hits_stay_closed(f in grid_strategy(12, 6), t in prop_oneof![Just(0.5f32), Just(0.25f32)]) {
        let f = f.map(|&v| (v * 4.0).round() / 4.0);
        let m = marching_tetrahedra(&f, &unit_spec(f.dims()), t).unwrap();
        check_closed(&m);
    }
}

fn sphere(n: usize, r: f32) -> Grid3<f32> {
    let c = n as f32 / 2.0;
    let mut g = Grid3::new(Dims::new(n, n, n));
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                let p = Vec3::new(i as f32 + 0.5, j as f32 + 0.5, k as f32 + 0.5) - Vec3::splat(c);
                *g.get_mut(i, j, k) = (p.length() <= r) as u8 as f32;
            }
        }
    }
    g
}

#[test]
fn voxel_sphere_radius_20_has_euler_2_and_its_volume() {
    let g = sphere(48, 20.0);
    let spec = unit_spec(g.dims());
    let analytic = 4.0 / 3.0 * std::f64::consts::PI * 20f64.powi(3);
    for passes in 0..=3 {
        let m = extract_surface(&g, &spec, passes, 0.5).unwrap();
        let s = check_closed(&m);
        assert_eq!(s.euler_characteristic, 2, "passes {passes}: {s:?}");
        let rel = s.volume / analytic - 1.0;
        // The blur moves the 0.5 level inward by about σ²/R (mean-curvature shrinkage;
        // σ² = 2/3 voxel² per pass): the unblurred and once-blurred spheres are within 1 %
        // of the analytic volume, and every pass within 1 % of the shrunk sphere.
        let r_blur = 20.0 - passes as f64 * (2.0 / 3.0) / 20.0;
        let rel_blur = s.volume / (4.0 / 3.0 * std::f64::consts::PI * r_blur.powi(3)) - 1.0;
        eprintln!(
            "sphere r=20, {passes} passes: {} triangles, volume {:+.3} % vs analytic, {:+.3} % vs shrunk",
            s.triangles,
            rel * 100.0,
            rel_blur * 100.0
        );
        if passes <= 1 {
            assert!(
                rel.abs() < 0.01,
                "passes {passes}: volume {} vs {analytic}",
                s.volume
            );
        }
        assert!(
            rel_blur.abs() < 0.01,
            "passes {passes}: volume {}",
            s.volume
        );
        // Normals point away from the centre (blocky without blur, close to radial with it).
        let c = Vec3::splat(24.0);
        let min_dot = m
            .positions
            .iter()
            .zip(&m.normals)
            .map(|(p, n)| n.dot((*p - c).normalize()))
            .fold(1.0f32, f32::min);
        eprintln!("  smallest cos(normal, radial) {min_dot:.3}");
        assert!(
            min_dot > if passes == 0 { 0.5 } else { 0.9 },
            "passes {passes}: {min_dot}"
        );
    }
}

#[test]
fn torus_has_euler_0() {
    let (n, big_r, r) = (44usize, 14.0f32, 5.0f32);
    let c = n as f32 / 2.0;
    let mut g = Grid3::new(Dims::new(n, n / 2, n));
    for i in 0..n {
        for j in 0..n / 2 {
            for k in 0..n {
                let p = Vec3::new(
                    i as f32 + 0.5 - c,
                    j as f32 + 0.5 - n as f32 / 4.0,
                    k as f32 + 0.5 - c,
                );
                let q = (Vec3::new(p.x, 0.0, p.z).length() - big_r, p.y);
                *g.get_mut(i, j, k) = ((q.0 * q.0 + q.1 * q.1).sqrt() <= r) as u8 as f32;
            }
        }
    }
    let analytic = 2.0 * std::f64::consts::PI.powi(2) * big_r as f64 * (r as f64).powi(2);
    let voxels: f64 = g.as_slice().iter().map(|&v| v as f64).sum();
    for passes in 0..=3 {
        let m = extract_surface(&g, &unit_spec(g.dims()), passes, 0.5).unwrap();
        let s = check_closed(&m);
        assert_eq!(s.euler_characteristic, 0, "{s:?}");
        let (ra, rv) = (s.volume / analytic - 1.0, s.volume / voxels - 1.0);
        eprintln!(
            "torus, {passes} passes: volume {:+.2} % vs analytic, {:+.2} % vs voxel count",
            ra * 100.0,
            rv * 100.0
        );
        // A thin tube (r = 5 voxels) shrinks under the blur at the 0.5 level.
        assert!(
            rv.abs() < 0.01 + 0.04 * passes as f64,
            "{} vs {voxels}",
            s.volume
        );
    }
}

#[test]
fn full_grid_closes_at_the_domain_boundary_and_sits_in_world_coordinates() {
    let d = Dims::new(3, 4, 5);
    let g = Grid3::filled(d, 1.0f32);
    let spec = GridSpec {
        origin: Vec3::new(1.0, -2.0, 3.0),
        voxel: 0.1,
        dims: d,
    };
    let m = marching_tetrahedra(&g, &spec, 0.5).unwrap();
    let s = check_closed(&m);
    assert_eq!(s.euler_characteristic, 2);
    // The surface lies half-way between the outer voxel centres and the zero padding:
    // exactly on the domain box.
    let b = m.bounds();
    assert!((b.min - spec.origin).abs().max_element() < 1e-5, "{b:?}");
    assert!(
        (b.max - (spec.origin + spec.size())).abs().max_element() < 1e-5,
        "{b:?}"
    );
    // Faces are exact; the box's edges and corners are bevelled by the tetrahedra.
    assert!(
        s.volume < 0.3 * 0.4 * 0.5 && s.volume > 0.9 * 0.3 * 0.4 * 0.5,
        "{s:?}"
    );
}

/// A noisy mound on a full bottom layer: with the floor open, the cap under the grid is gone,
/// the surface is open only along the floor, and everything above the bottom layers is the
/// closed surface's.
#[test]
fn open_bottom_drops_the_floor_cap_only() {
    let d = Dims::new(14, 9, 11);
    let mut g = noisy(d, 7);
    for v in g.as_mut_slice().iter_mut() {
        *v *= 0.8;
    }
    for i in 0..d.nx {
        for k in 0..d.nz {
            for j in 0..2 {
                *g.get_mut(i, j, k) = 1.0;
            }
        }
    }
    blur_box3(&mut g, 1);
    let spec = unit_spec(d);
    let closed = marching_tetrahedra(&g, &spec, 0.5).unwrap();
    let open = marching_tetrahedra_with(
        &g,
        &spec,
        0.5,
        &TetraOptions {
            open_bottom: true,
            ..Default::default()
        },
    )
    .unwrap();
    // The floor cap: level triangles below the first voxel centres (y = 0.5).
    let floor = |m: &TriMesh| {
        (0..m.len())
            .filter(|&t| {
                let [a, b, c] = m.corners(t);
                let n = (b - a).cross(c - a).normalize_or_zero();
                [a, b, c].iter().all(|p| p.y < 0.5) && n.y.abs() > 0.9
            })
            .count()
    };
    assert!(floor(&closed) > 100, "a floor cap: {}", floor(&closed));
    assert_eq!(floor(&open), 0, "no floor cap");
    // Edges used once lie on the floor of the lattice (y = -0.5); all others twice.
    let mut uses = std::collections::HashMap::new();
    for t in &open.triangles {
        for e in 0..3 {
            let (a, b) = (t[e].min(t[(e + 1) % 3]), t[e].max(t[(e + 1) % 3]));
            *uses.entry((a, b)).or_insert(0) += 1;
        }
    }
    for (&(a, b), &n) in &uses {
        let on_floor = [a, b].iter().all(|&v| open.positions[v as usize].y < -0.49);
        assert!(
            n == 2 || (n == 1 && on_floor),
            "edge {a}-{b} used {n} times"
        );
    }
    // Above the two bottom layers the two surfaces are the same triangles.
    let high = |m: &TriMesh| {
        let mut v: Vec<[[i64; 3]; 3]> = (0..m.len())
            .filter(|&t| m.corners(t).iter().all(|p| p.y > 2.5))
            .map(|t| {
                m.corners(t)
                    .map(|p| (p * 1e4).round().as_i64vec3().to_array())
            })
            .collect();
        v.sort();
        v
    };
    assert!(!high(&open).is_empty());
    assert_eq!(high(&open), high(&closed));
}

#[test]
fn single_voxel_is_an_octahedron_like_closed_blob_around_its_centre() {
    let d = Dims::new(1, 1, 1);
    let g = Grid3::filled(d, 1.0f32);
    let spec = GridSpec {
        origin: Vec3::new(0.0, 0.0, 0.0),
        voxel: 2.0,
        dims: d,
    };
    let m = marching_tetrahedra(&g, &spec, 0.5).unwrap();
    let s = check_closed(&m);
    assert_eq!(s.euler_characteristic, 2);
    // 14 neighbours on the lattice edges, each vertex half-way: 14 vertices.
    assert_eq!(s.vertices, 14);
    for p in &m.positions {
        // Half-way along edges of length h, h√2 or h√3 from the centre.
        let r = p.distance(Vec3::ONE);
        assert!(
            [1.0, 2f32.sqrt(), 3f32.sqrt()]
                .iter()
                .any(|x| (r - x).abs() < 1e-5),
            "{r}"
        );
    }
}

#[test]
fn empty_field_gives_empty_mesh() {
    let g = Grid3::new(Dims::new(4, 4, 4));
    assert!(
        marching_tetrahedra(&g, &unit_spec(g.dims()), 0.5)
            .unwrap()
            .is_empty()
    );
    let g: Grid3<f32> = Grid3::new(Dims::new(0, 4, 4));
    assert!(
        marching_tetrahedra(&g, &unit_spec(g.dims()), 0.5)
            .unwrap()
            .is_empty()
    );
}

#[test]
fn bad_inputs_are_errors_not_panics() {
    let g = Grid3::filled(Dims::new(2, 2, 2), 1.0f32);
    let spec = unit_spec(g.dims());
    assert!(matches!(
        marching_tetrahedra(&g, &spec, f32::NAN),
        Err(SurfaceError::Threshold(_))
    ));
    let bad = GridSpec {
        dims: Dims::new(2, 2, 3),
        ..spec
    };
    assert!(matches!(
        marching_tetrahedra(&g, &bad, 0.5),
        Err(SurfaceError::DimsMismatch { .. })
    ));
    let bad = GridSpec { voxel: 0.0, ..spec };
    assert!(matches!(
        marching_tetrahedra(&g, &bad, 0.5),
        Err(SurfaceError::Voxel(_))
    ));
    let o = TetraOptions {
        snap: Some(0.7),
        ..Default::default()
    };
    assert!(matches!(
        marching_tetrahedra_with(&g, &spec, 0.5, &o),
        Err(SurfaceError::Snap(_))
    ));
    // NaN and infinite voxels count as empty; a negative threshold still closes.
    let g = Grid3::from_vec(Dims::new(2, 1, 1), vec![f32::NAN, f32::INFINITY]).unwrap();
    assert!(
        marching_tetrahedra(&g, &unit_spec(g.dims()), 0.5)
            .unwrap()
            .is_empty()
    );
    // (The enclosed region is then the outside, so the signed volume is negative.)
    let g = Grid3::filled(Dims::new(3, 3, 3), -1.0f32);
    let s = mesh_stats(&marching_tetrahedra(&g, &unit_spec(g.dims()), -0.5).unwrap());
    assert!(s.is_closed_manifold() && s.volume < 0.0, "{s:?}");
}

/// A noisy blob: blurred random 0/1 voxels inside a ball.
fn noisy(d: Dims, seed: u32) -> Grid3<f32> {
    let mut x = seed;
    let c = Vec3::new(d.nx as f32, d.ny as f32, d.nz as f32) / 2.0;
    let mut g = Grid3::new(d);
    for i in 0..d.nx {
        for j in 0..d.ny {
            for k in 0..d.nz {
                x = x.wrapping_mul(1664525).wrapping_add(1013904223);
                let p = Vec3::new(i as f32, j as f32, k as f32) + Vec3::splat(0.5) - c;
                let r = (p / c).length();
                *g.get_mut(i, j, k) = ((x >> 8) as f32 / 16777216.0 > r * r) as u8 as f32;
            }
        }
    }
    g
}

#[test]
fn snapping_removes_slivers_without_holes() {
    // Values near the level moved a hair above/below it (same side) put vertices next to
    // lattice points.
    let mut f = noisy(Dims::new(30, 20, 20), 9);
    blur_box3(&mut f, 1);
    let t = 0.4;
    let mut x = 77u32;
    for v in f.as_mut_slice() {
        x = x.wrapping_mul(1664525).wrapping_add(1013904223);
        if (*v - t).abs() < 0.1 && x >> 29 == 0 {
            *v = t + if *v > t { 1e-6 } else { -1e-6 };
        }
    }
    let spec = unit_spec(f.dims());
    let raw = marching_tetrahedra_with(
        &f,
        &spec,
        t,
        &TetraOptions {
            snap: None,
            ..Default::default()
        },
    )
    .unwrap();
    let snapped = marching_tetrahedra(&f, &spec, t).unwrap();
    let (sr, ss) = (check_closed(&raw), check_closed(&snapped));
    let tiny = |m: &TriMesh| {
        (0..m.len())
            .filter(|&i| {
                let [a, b, c] = m.corners(i);
                (b - a).cross(c - a).length() < 1e-4
            })
            .count()
    };
    eprintln!(
        "raw {} tris, {} tiny; snapped {} tris, {} tiny",
        sr.triangles,
        tiny(&raw),
        ss.triangles,
        tiny(&snapped)
    );
    assert!(tiny(&raw) > 100);
    // Only an independent set of points is snapped (no two neighbours), which keeps the proof
    // of manifoldness local; in clusters of near-level points some slivers remain.
    assert!(
        tiny(&snapped) * 10 < tiny(&raw) * 6,
        "{} vs {}",
        tiny(&snapped),
        tiny(&raw)
    );
    assert!(ss.triangles < sr.triangles);
    assert_eq!(
        ss.euler_characteristic, sr.euler_characteristic,
        "snapping keeps the topology"
    );
    assert!((ss.volume - sr.volume).abs() < 1e-3 * sr.volume);
}

#[test]
fn exact_hits_of_a_blurred_binary_field_are_merged() {
    // One pass of the box filter gives values k/27; 9/27 = 1/3 exactly puts vertices on
    // lattice points (zero-area triangles) unless they are snapped.
    let mut f = noisy(Dims::new(30, 20, 20), 5);
    blur_box3(&mut f, 1);
    let t = 9.0f32 / 27.0;
    let spec = unit_spec(f.dims());
    let raw = marching_tetrahedra_with(
        &f,
        &spec,
        t,
        &TetraOptions {
            snap: None,
            ..Default::default()
        },
    )
    .unwrap();
    let snapped = marching_tetrahedra(&f, &spec, t).unwrap();
    let (sr, ss) = (check_closed(&raw), check_closed(&snapped));
    eprintln!(
        "exact hits: raw {} tris, {} zero-area; snapped {} tris, {} zero-area",
        sr.triangles,
        zero_area(&raw),
        ss.triangles,
        zero_area(&snapped)
    );
    assert!(zero_area(&raw) > 100);
    assert!(zero_area(&snapped) * 10 < zero_area(&raw) * 6);
    assert_eq!(ss.euler_characteristic, sr.euler_characteristic);
}

#[test]
fn same_mesh_for_any_thread_count() {
    let mut f = noisy(Dims::new(37, 21, 18), 3);
    blur_box3(&mut f, 2);
    let spec = unit_spec(f.dims());
    let run = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
            .install(|| {
                let mut g = f.clone();
                blur_box3(&mut g, 1);
                (g, marching_tetrahedra(&f, &spec, 0.45).unwrap())
            })
    };
    let (g1, m1) = run(1);
    let (g3, m3) = run(3);
    assert_eq!(g1, g3);
    assert_eq!(m1, m3);
    assert!(m1.len() > 1000);
}
