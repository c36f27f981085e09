use illum::film::{encode_png, Compression};
use illum::render::{raster_scene, render_raster};
use illum::{render_with, RenderOptions, Scene};
use std::time::Instant;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mut scene = Scene::load(std::path::Path::new(&args[1])).unwrap();
    if args.len() > 3 {
        scene.image.width = args[2].parse().unwrap();
        scene.image.height = args[3].parse().unwrap();
    }
    let t = Instant::now();
    let derived = raster_scene(&scene);
    eprintln!("derive {:?}", t.elapsed());
    let t = Instant::now();
    let r = render_raster(&scene, &RenderOptions::default()).unwrap();
    eprintln!("raster {:?}", t.elapsed());
    let t = Instant::now();
    let c = render_with(&derived, &RenderOptions::default()).unwrap();
    eprintln!("raycast derived {:?}", t.elapsed());
    std::fs::write(
        "/tmp/r_raster.png",
        encode_png(&r, scene.image.encoding, Compression::Fast).unwrap(),
    )
    .unwrap();
    std::fs::write(
        "/tmp/r_ray.png",
        encode_png(&c, scene.image.encoding, Compression::Fast).unwrap(),
    )
    .unwrap();
    let (a, b) = (
        r.to_rgb8(scene.image.encoding),
        c.to_rgb8(scene.image.encoding),
    );
    let mut diff = 0;
    let mut big = 0;
    let mut maxd = 0;
    let mut img = vec![0u8; a.len()];
    for i in 0..a.len() {
        let d = (a[i] as i32 - b[i] as i32).abs();
        if d > 0 {
            diff += 1;
        }
        if d > 1 {
            big += 1;
            img[i] = 255;
        }
        maxd = maxd.max(d);
    }
    let f = illum::Film {
        width: r.width,
        height: r.height,
        pixels: img
            .chunks(3)
            .map(|c| glam::Vec3A::new(c[0] as f32 / 255., c[1] as f32 / 255., c[2] as f32 / 255.))
            .collect(),
    };
    std::fs::write(
        "/tmp/r_diff.png",
        encode_png(&f, illum::Encoding::Linear, Compression::Fast).unwrap(),
    )
    .unwrap();
    eprintln!(
        "channels differing {diff}, >1: {big}, max {maxd} of {}",
        a.len()
    );
}
