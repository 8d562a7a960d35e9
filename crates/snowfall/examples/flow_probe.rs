//! Probe: the solved mean flow behind a wall or fence (prints profiles).
use snowscape_core::{Dims, GridSpec, Vec3};
use snowscape_snowfall::flow::{FlowBoundary, FlowCells, screen_loss, solve_mean_flow};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let hc: usize = args.get(1).map(|s| s.parse().unwrap()).unwrap_or(5);
    let phi: f32 = args.get(2).map(|s| s.parse().unwrap()).unwrap_or(0.0);
    let open = args.get(3).map(|s| s == "open").unwrap_or(false);
    let cell = 0.1;
    let tall: usize = std::env::var("TALL")
        .ok()
        .map(|s| s.parse().unwrap())
        .unwrap_or(6);
    let (nx, ny, nz) = (240, tall * hc, 2);
    let spec = GridSpec {
        origin: Vec3::ZERO,
        voxel: cell,
        dims: Dims::new(nx, ny, nz),
    };
    let d = spec.dims;
    let x_wall = 60;
    let mut solid = vec![false; d.len()];
    let mut loss = vec![0.0; d.len()];
    for j in 0..hc {
        for k in 0..nz {
            if phi == 0.0 {
                solid[d.index(x_wall, j, k)] = true;
            } else {
                loss[d.index(x_wall, j, k)] = screen_loss(phi);
            }
        }
    }
    let cells = FlowCells { spec, solid, loss };
    let bc = FlowBoundary {
        wind: Vec3::new(5.0, 0.0, 0.0),
        z0: 1e-3,
        ground_y: 0.0,
        open,
    };
    let t = std::time::Instant::now();
    let f = solve_mean_flow(&cells, &bc, None, 3000, 1e-3);
    println!(
        "steps {} change {:.2e} div {:.2e} in {:.2?}",
        f.steps,
        f.change,
        f.divergence,
        t.elapsed()
    );
    let h = hc as f32 * cell;
    let mut reattach = None;
    let mut line = String::new();
    for i in x_wall + 1..nx {
        let u = f.velocity[d.index(i, 0, 0)].x;
        if reattach.is_none()
            && i > x_wall + 2
            && u > 0.0
            && f.velocity[d.index(i - 1, 0, 0)].x <= 0.0
        {
            reattach = Some(i);
        }
        if (i - x_wall) % 5 == 0 {
            line += &format!(" {:.0}H:{:.2}", (i - x_wall) as f32 * cell / h, u);
        }
    }
    println!("near-ground u behind: {line}");
    let mut up = String::new();
    for i in (0..x_wall).step_by(5) {
        up += &format!(" {:.2}", f.velocity[d.index(i, 0, 0)].x);
    }
    println!("near-ground u upwind: {up}");
    println!(
        "reattach at {:?} H",
        reattach.map(|i| (i - x_wall) as f32 * cell / h)
    );
    let mut prof = String::new();
    for j in 0..ny {
        prof += &format!(" {:.2}", f.velocity[d.index(20, j, 0)].x);
    }
    println!("upwind profile: {prof}");
}
