//! Times `NoiseTexture::generate(N, β)` R times and prints the best and median wall time and
//! the CPU time per call (so a busy machine can be recognised: CPU ≈ threads × wall when
//! the cores were free).
//!
//! `RAYON_NUM_THREADS=2 cargo run --release -p snowscape-texture --example noise_timing -- [N] [BETA] [R]`

use snowscape_texture::NoiseTexture;
use std::time::Instant;

/// User + system CPU seconds of this process so far, from /proc (Linux); 0 elsewhere.
fn cpu_seconds() -> f64 {
    let Ok(s) = std::fs::read_to_string("/proc/self/stat") else {
        return 0.0;
    };
    let Some(rest) = s.rsplit(')').next() else {
        return 0.0;
    };
    let f: Vec<&str> = rest.split_whitespace().collect();
    let tick = 100.0; // USER_HZ on Linux
    let ut: f64 = f.get(11).and_then(|v| v.parse().ok()).unwrap_or(0.0);
    let st: f64 = f.get(12).and_then(|v| v.parse().ok()).unwrap_or(0.0);
    (ut + st) / tick
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a: Vec<String> = std::env::args().collect();
    let n: usize = a.get(1).map(|s| s.parse()).transpose()?.unwrap_or(128);
    let beta: f32 = a.get(2).map(|s| s.parse()).transpose()?.unwrap_or(1.0);
    let reps: usize = a.get(3).map(|s| s.parse()).transpose()?.unwrap_or(30);
    let _ = NoiseTexture::generate(n, beta, 0)?; // warm up
    let mut t = Vec::with_capacity(reps);
    let c0 = cpu_seconds();
    for r in 0..reps {
        let s = Instant::now();
        let tex = NoiseTexture::generate(n, beta, r as u64)?;
        t.push(s.elapsed().as_secs_f64());
        std::hint::black_box(tex.data()[0]);
    }
    let cpu = (cpu_seconds() - c0) / reps as f64;
    t.sort_by(f64::total_cmp);
    println!(
        "generate {n}^3 beta {beta}: best {:.2} ms, median {:.2} ms, cpu {:.2} ms/call, threads {}",
        t[0] * 1e3,
        t[reps / 2] * 1e3,
        cpu * 1e3,
        rayon::current_num_threads()
    );
    Ok(())
}
