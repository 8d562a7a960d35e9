//! Probe: a snow fence of height H in a steady wind, drifted for a number of hours.
use snowscape_core::NoProgress;
use snowscape_snowfall::accumulate;
use snowscape_snowfall::testbed::snow_fence;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let hours: f32 = a.get(1).map(|s| s.parse().unwrap()).unwrap_or(20.0);
    let phi: f32 = a.get(2).map(|s| s.parse().unwrap()).unwrap_or(0.5);
    let wind: f32 = a.get(3).map(|s| s.parse().unwrap()).unwrap_or(10.0);
    let (hf, h, g, x_f) = (1.2f32, 0.1f32, 0.2f32, 18.0f32);
    let air: f32 = std::env::var("AIR")
        .ok()
        .map(|s| s.parse().unwrap())
        .unwrap_or(6.0);
    let (solid, mut p) = snow_fence(x_f, 40.0, air, phi, wind);
    p.drift.after = hours;
    let t = std::time::Instant::now();
    let acc = accumulate(&solid, &p, 7, &NoProgress).unwrap();
    println!("{:.1?} {:?}", t.elapsed(), acc.report.drift);
    let r = &acc.report;
    println!(
        "launched {} settled {} escaped {}",
        r.parcels_launched, r.parcels_settled, r.parcels_escaped
    );
    let d = solid.spec.dims;
    let j0 = (g / h).round() as usize;
    let depth = |i: usize| -> f32 {
        (0..d.nz)
            .map(|k| (j0..d.ny).map(|j| *acc.snow.get(i, j, k)).sum::<f32>())
            .sum::<f32>()
            * h
            / d.nz as f32
    };
    let mut line = String::new();
    for i in (0..d.nx).step_by(6) {
        let x = (i as f32 + 0.5) * h - x_f;
        line += &format!(" {:.0}:{:.2}", x / hf, depth(i) / hf);
    }
    println!("depth/H by x/H: {line}");
}
