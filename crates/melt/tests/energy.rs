//! Melt equals the energy absorbed: closed-form cases and the full account.

use crate::common::{World, sun};
use snowscape_melt::physics::{C_ICE, L_F};
use snowscape_melt::{Forcing, MeltParams};

/// Open level snow at 0 °C under a constant net flux `Q` melts `Q·A·t / L_f` (within 2 %).
#[test]
fn level_snow_at_zero_melts_at_the_energy_balance_rate() {
    let w = World::level([6, 14, 6], 0.01, 10);
    let (q, hours) = (100.0, 5.0);
    let p = MeltParams {
        hours,
        ..Default::default()
    };
    let m = w.melt(&p, sun(180.0, 40.0), 0.0, Forcing::Constant(q));
    let area = 0.06 * 0.06;
    let expected = q * area * hours as f64 * 3600.0 / L_F;
    let r = &m.report;
    assert!(
        (r.meltwater_kg - expected).abs() < 0.02 * expected,
        "melted {} kg, expected {expected} kg",
        r.meltwater_kg
    );
    assert!(r.refrozen_kg == 0.0, "no cold snow, no refreezing: {r:?}");
    assert!((r.ice_before_kg - r.ice_after_kg - r.meltwater_kg).abs() < 1e-9);
}

/// Snow at −5 °C first takes up its cold content `c_i·ρ·ΔT` per volume; a single layer starts
/// melting when the energy says so, and a deeper pack melts the energy beyond its cold content
/// (each within 2 %).
#[test]
fn cold_snow_warms_before_it_melts() {
    let (rho, dt_c, h, q) = (200.0f64, 5.0f64, 0.01f64, 10.0f64);
    let w = World::level([4, 6, 4], h as f32, 1);
    let t0 = C_ICE * rho * dt_c * h / q; // seconds to warm the layer to 0 °C: 2100 s
    let run = |seconds: f64| {
        let p = MeltParams {
            hours: (seconds / 3600.0) as f32,
            step: 30.0,
            ground_flux: 0.0,
            ..Default::default()
        };
        w.melt(&p, sun(180.0, 40.0), -dt_c as f32, Forcing::Constant(q))
            .report
    };
    assert_eq!(
        run(0.95 * t0).meltwater_kg,
        0.0,
        "nothing melts before t0 = {t0} s"
    );
    let r = run(3.0 * t0);
    let area = 0.04 * 0.04;
    let expected = q * area * 2.0 * t0 / L_F;
    assert!(
        (r.meltwater_kg - expected).abs() < 0.02 * expected,
        "melted {} kg, expected {expected}",
        r.meltwater_kg
    );

    // A 6 cm pack at −5 °C for 8 h: refreezing and conduction warm the depth.
    let w = World::level([4, 10, 4], h as f32, 6);
    let p = MeltParams {
        hours: 8.0,
        step: 300.0,
        ..Default::default()
    };
    let q = 100.0;
    let r = w
        .melt(&p, sun(180.0, 40.0), -dt_c as f32, Forcing::Constant(q))
        .report;
    let cold = C_ICE * rho * dt_c * area * 0.06;
    let expected = (q * area * 8.0 * 3600.0 - cold) / L_F;
    let net = r.ice_before_kg - r.ice_after_kg;
    assert!(
        (net - expected).abs() < 0.02 * expected,
        "net melt {net} kg, expected {expected} (cold content {cold} J)"
    );
}

/// The whole account closes: energy absorbed = sensible-heat change + latent heat melted −
/// refrozen + heat passed into the ground (1 %), ice before = ice after + drained + held
/// (1e-6), fill stays in 0..1 and never grows (nothing falls here).
#[test]
fn energy_and_mass_close_under_the_weather() {
    let mut w = World::level([24, 30, 24], 0.02, 6);
    // A block casting a shadow, with snow on its top.
    w.object(0, |p| {
        p.x > 0.18 && p.x < 0.3 && p.z > 0.18 && p.z < 0.3 && p.y < 0.3
    });
    for i in 0..24 {
        for k in 0..24 {
            let c = w.solid.spec.center(i, 15, k);
            if c.x > 0.18 && c.x < 0.3 && c.z > 0.18 && c.z < 0.3 {
                for j in 15..18 {
                    *w.snow.get_mut(i, j, k) = 1.0;
                }
            }
        }
    }
    let p = MeltParams {
        hours: 6.0,
        air_temperature: 4.0,
        ..Default::default()
    };
    let m = w.melt(&p, sun(170.0, 35.0), -4.0, Forcing::Weather);
    let r = &m.report;
    let budget =
        r.sensible_heat_change_j + r.latent_melt_j - r.latent_refreeze_j + r.passed_to_ground_j;
    assert!(r.meltwater_kg > 0.0 && r.refrozen_kg > 0.0, "{r:?}");
    assert!(
        (r.energy_absorbed_j - budget).abs() < 0.01 * r.energy_absorbed_j.abs(),
        "absorbed {} J, accounted {budget} J",
        r.energy_absorbed_j
    );
    let mass = r.ice_after_kg + r.drained_kg + r.water_held_kg;
    assert!(
        (r.ice_before_kg - mass).abs() < 1e-6 * r.ice_before_kg,
        "ice before {} kg, after + drained + held {mass} kg",
        r.ice_before_kg
    );
    for (a, b) in m.state.fill.as_slice().iter().zip(w.snow.as_slice()) {
        assert!((0.0..=1.0).contains(a), "fill {a}");
        assert!(*a <= *b + 1e-6, "fill grew from {b} to {a}");
    }
    assert_eq!(r.fallen_kg, 0.0);
}

/// The same files, bit for bit, on one thread and on two.
#[test]
fn one_and_two_threads_agree() {
    let mut w = World::level([20, 24, 20], 0.02, 5);
    w.object(0, |p| (p - glam::Vec3::new(0.2, 0.15, 0.2)).length() < 0.08);
    let p = MeltParams {
        hours: 2.0,
        heat: vec![],
        ..Default::default()
    };
    let run = |threads| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            w.melt_with(
                &p,
                sun(150.0, 30.0),
                -2.0,
                Forcing::Weather,
                180.0,
                vec![snowscape_melt::WarmObject {
                    label: 2,
                    temperature: 60.0,
                    emissivity: 0.9,
                }],
            )
        })
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a.state, b.state);
    let (mut ra, mut rb) = (a.report, b.report);
    for r in [&mut ra, &mut rb] {
        r.seconds = 0.0;
        r.surface_seconds = 0.0;
        r.view_seconds = 0.0;
        r.energy_seconds = 0.0;
        r.conduction_seconds = 0.0;
        r.water_seconds = 0.0;
    }
    assert_eq!(ra, rb);
}
