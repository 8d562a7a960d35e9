//! Drifting snow and the solved mean wind: the flow separates behind a wall and reattaches
//! further downstream behind a taller one; drifting keeps the snow's mass exactly; below the
//! threshold it changes nothing, bit for bit.

use snowscape_core::{Dims, GridSpec, NoProgress, SolidGrid, Vec3};
use snowscape_snowfall::flow::{FlowBoundary, FlowCells, solve_mean_flow};
use snowscape_snowfall::testbed::snow_fence;
use snowscape_snowfall::{SnowfallParams, accumulate};

/// Distance behind a solid wall `cells` cells high (cells of 0.1 m, open sides, 5 m/s)
/// where the near-ground flow turns forward again, metres; and the least near-ground speed
/// in the bubble (negative: reverse flow).
fn reattachment(cells: usize) -> (f32, f32) {
    let cell = 0.1;
    let d = Dims::new(20 * cells, 6 * cells, 2);
    let spec = GridSpec {
        origin: Vec3::ZERO,
        voxel: cell,
        dims: d,
    };
    let x_wall = 4 * cells;
    let mut solid = vec![false; d.len()];
    for j in 0..cells {
        for k in 0..d.nz {
            solid[d.index(x_wall, j, k)] = true;
        }
    }
    let cells_ = FlowCells {
        spec,
        loss: vec![0.0; d.len()],
        solid,
    };
    let bc = FlowBoundary {
        wind: Vec3::new(5.0, 0.0, 0.0),
        z0: 1e-3,
        ground_y: 0.0,
        open: true,
    };
    let f = solve_mean_flow(&cells_, &bc, None, 3000, 1e-3);
    assert!(f.divergence < 1e-4, "divergence {}", f.divergence);
    let u = |i: usize| f.velocity[d.index(i, 0, 0)].x;
    let least = (x_wall + 1..d.nx).map(u).fold(f32::INFINITY, f32::min);
    let back = (x_wall + 2..d.nx)
        .find(|&i| u(i) > 0.0 && u(i - 1) <= 0.0)
        .expect("the flow reattaches inside the domain");
    ((back - x_wall) as f32 * cell, least)
}

#[test]
fn flow_reverses_behind_a_wall_and_reattaches_further_behind_a_taller_one() {
    // Surface-mounted 2-D walls and fences reattach some 5–17 heights downstream, the
    // distance depending on the boundary layer and the blockage (Good & Joubert 1968;
    // Castro 1979; Tabler 1980 gives 10–15 H for solid snow fences). The domain here is
    // only 6 H deep under a closed lid, which shortens the bubble: the bound is 3–20 H.
    let (x_low, u_low) = reattachment(4);
    let (x_high, u_high) = reattachment(8);
    eprintln!("reattachment: 0.4 m wall {x_low} m, 0.8 m wall {x_high} m");
    for (x, u, h) in [(x_low, u_low, 0.4), (x_high, u_high, 0.8)] {
        assert!(
            u < -0.1,
            "reverse flow behind the {h} m wall: least {u} m/s"
        );
        assert!(
            (3.0..=20.0).contains(&(x / h)),
            "reattachment {x} m behind the {h} m wall: {} H",
            x / h
        );
    }
    assert!(
        x_high > 1.5 * x_low,
        "{x_high} m behind 0.8 m, {x_low} m behind 0.4 m"
    );
}

/// A porous fence 1.2 m high (`testbed::snow_fence`: 6 m of fetch, 12 H of lee, 4 m of
/// air) across a 10 m/s wind over 0.1 m of dry snow, drifted for `hours`.
fn fence(hours: f32, threshold: f32, enabled: bool) -> (SolidGrid, SnowfallParams) {
    let (solid, mut p) = snow_fence(6.0, 12.0, 4.0, 0.5, 10.0);
    p.drift.enabled = enabled;
    p.drift.after = hours;
    p.drift.threshold = threshold;
    (solid, p)
}

#[test]
fn drifting_keeps_the_snow_exactly_and_moves_it() {
    let (solid, p) = fence(6.0, 0.0, true);
    let acc = accumulate(&solid, &p, 7, &NoProgress).unwrap();
    let r = &acc.report;
    let dr = r.drift.as_ref().expect("drifting ran");
    assert!(
        dr.parcels_eroded > 100 && dr.parcels_deposited > 100,
        "{dr:?}"
    );
    assert!(dr.parcels_in > 0 && dr.parcels_out > 0, "{dr:?}");
    // Fallen + blown in = on the ground + escaped + blown out, as integers.
    assert_eq!(
        r.parcels_launched + dr.parcels_in,
        r.parcels_settled + r.parcels_escaped + dr.parcels_out,
        "{r:?}"
    );
    // And the grid holds what the accounts say.
    let m = r.parcels_per_voxel as f64;
    let in_grid: f64 = acc.snow.as_slice().iter().map(|&f| f as f64 * m).sum();
    assert_eq!(in_grid.round() as u64, r.parcels_settled);
}

#[test]
fn below_the_threshold_nothing_drifts() {
    // u* over this snow stays under 0.7 m/s: a threshold of 1 m/s leaves the snowfall's
    // cover as it is, bit for bit, although the wind is solved and every step looked at.
    let (solid, on) = fence(3.0, 1.0, true);
    let (_, off) = fence(3.0, 1.0, false);
    let a = accumulate(&solid, &on, 7, &NoProgress).unwrap();
    let b = accumulate(&solid, &off, 7, &NoProgress).unwrap();
    let dr = a.report.drift.as_ref().expect("drifting looked");
    assert!(dr.wind_solves >= 1 && dr.max_u_star_m_s > 0.3, "{dr:?}");
    assert!(dr.max_u_star_m_s < 1.0, "{dr:?}");
    assert_eq!(dr.parcels_eroded + dr.parcels_deposited, 0, "{dr:?}");
    assert!(b.report.drift.is_none());
    assert_eq!(a.snow, b.snow);
}
