//! Heat conduction inside the snow: conservation, and the analytic solution of a slab heated
//! at its surface.

use snowscape_core::{Dims, Grid3};
use snowscape_melt::conduct::{Links, conduct};
use snowscape_melt::physics::{C_ICE, conductivity};
use snowscape_melt::state::Cells;

/// Conduction alone keeps the heat content to 1e-6 relative (it moves heat, never makes it).
#[test]
fn conduction_conserves_heat() {
    let d = Dims::new(12, 10, 9);
    let mut fill = Grid3::new(d);
    for (v, f) in fill.as_mut_slice().iter_mut().enumerate() {
        // A ragged blob with partial fills.
        *f = [0.0, 1.0, 0.4, 1.0, 0.8][(v * 7919) % 5];
    }
    let mut cells = Cells::new(&fill, 0.01, 250.0, -3.0, 5e-4);
    for c in 0..cells.len() {
        let t = -(((c * 37) % 20) as f64); // −19..0 °C
        cells.heat[c] = C_ICE * cells.ice[c] * t;
    }
    let before = cells.heat_j();
    let links = Links::new(&cells);
    let steps = conduct(&mut cells, &links, 6.0 * 3600.0);
    assert!(steps > 10);
    let after = cells.heat_j();
    assert!(
        ((after - before) / before).abs() < 1e-6,
        "heat {before} J became {after} J"
    );
    // And it spread: the coldest cell warmed.
    let coldest = (0..cells.len())
        .map(|c| cells.temperature(c))
        .fold(0.0, f64::min);
    assert!(coldest > -19.0, "{coldest}");
}

/// A semi-infinite slab at T_i with a constant flux q into its surface from t = 0 (a step in
/// the surface flux) follows Carslaw & Jaeger (1959, §2.9):
/// `T − T_i = (2q/k)·√(κt/π)·exp(−x²/4κt) − (q x / k)·erfc(x / 2√(κt))`.
/// Within 1 % of the surface's temperature rise, at every depth, after one hour.
#[test]
fn slab_heated_at_its_surface_matches_the_analytic_solution() {
    let (n, h, rho, t_i, q) = (240usize, 0.001f64, 200.0f64, -10.0f64, 20.0f64);
    let mut fill = Grid3::new(Dims::new(1, n, 1));
    fill.as_mut_slice().iter_mut().for_each(|f| *f = 1.0);
    let mut cells = Cells::new(&fill, h, rho, t_i, 5e-4);
    let links = Links::new(&cells);
    let top = cells.snow_at(0, n - 1, 0).unwrap();
    let (t_end, dt) = (3600.0, 5.0);
    let mut t = 0.0;
    while t < t_end - 1e-9 {
        // Half the step's flux, the conduction, the other half (Strang splitting).
        cells.heat[top] += 0.5 * q * dt / h;
        conduct(&mut cells, &links, dt);
        cells.heat[top] += 0.5 * q * dt / h;
        t += dt;
    }
    let k = conductivity(rho);
    let kappa = k / (rho * C_ICE);
    let s = (kappa * t_end).sqrt();
    let analytic = |x: f64| {
        2.0 * q / k * s / std::f64::consts::PI.sqrt() * (-x * x / (4.0 * s * s)).exp()
            - q * x / k * erfc(x / (2.0 * s))
    };
    let rise = analytic(0.0);
    let mut worst = 0.0f64;
    for j in 0..n {
        let x = (n - 1 - j) as f64 * h + 0.5 * h;
        let c = cells.snow_at(0, j, 0).unwrap();
        let num = cells.temperature(c) - t_i;
        worst = worst.max((num - analytic(x)).abs());
    }
    assert!(
        rise > 2.0 && rise < 10.0,
        "surface rise {rise} K stays below melting"
    );
    assert!(
        worst < 0.01 * rise,
        "worst error {worst} K against a rise of {rise} K"
    );
}

/// erfc by the Abramowitz & Stegun 7.1.26 rational approximation (|error| < 1.5e-7).
fn erfc(x: f64) -> f64 {
    let t = 1.0 / (1.0 + 0.327_591_1 * x.abs());
    let y = t
        * (0.254_829_592
            + t * (-0.284_496_736
                + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
    let e = y * (-x * x).exp();
    if x >= 0.0 { e } else { 2.0 - e }
}
