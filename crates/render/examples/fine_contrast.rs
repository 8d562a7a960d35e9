//! Issue 14's measure of distant snow that reads as static noise, on a picture a run wrote:
//! the fine-scale contrast (standard deviation of grey − Gaussian(σ = 1.5 px)) of the far
//! rows (5 px below the camera's horizon, 12 % of the height) over that of the near rows (the
//! bottom 12 %), both over the left quarter.
//!
//! `cargo run --release -p snowscape-render --features bench --example fine_contrast -- \
//!   out/lantern/image.png [SCENE]` (SCENE, default `lantern`: a built-in name or a file, for
//! its camera; the picture's own size is used).

#[path = "../tests/common/contrast.rs"]
mod contrast;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let Some(path) = args.get(1) else {
        eprintln!("usage: fine_contrast IMAGE.png [SCENE]");
        std::process::exit(2);
    };
    let scene_arg = args.get(2).map_or("lantern", |s| s.as_str());
    let img = match image::open(path) {
        Ok(i) => i.to_rgb8(),
        Err(e) => {
            eprintln!("{path}: {e}");
            std::process::exit(2);
        }
    };
    let scene = match snowscape_scene::resolve(scene_arg) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{scene_arg}: {e}");
            std::process::exit(2);
        }
    };
    let (w, h) = (img.width() as usize, img.height() as usize);
    let mut camera = scene.camera;
    camera.width = w as u32;
    camera.height = h as u32;
    let horizon = contrast::horizon_row(&camera);
    let grey = contrast::grey(img.as_raw());
    let (far, near) = contrast::far_near(&grey, w, h, horizon);
    println!(
        "{path}: {w}x{h}, horizon at row {horizon:.1}; fine contrast far {far:.2}, near {near:.2} grey levels; far/near {:.2}",
        far / near
    );
}
