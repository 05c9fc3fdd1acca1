//! The quick start's render of `cornell` is a lit room with colour bleeding.

mod common;
use common::{cpu_render, mean_rgb};

#[test]
fn cornell_is_a_lit_room_with_colour_bleeding() {
    // The quick start's scene and size; fewer iterations than the default to keep the test short.
    let (scene, out) = cpu_render("cornell", 320, 280, 100_000, 8);
    let img = &out.image;
    assert!(img.is_finite(), "non-finite pixels");
    let lum = img.mean_luminance();
    assert!(lum > 0.05, "image is (nearly) black: mean luminance {lum}");
    let object = |name: &str| scene.objects.iter().position(|o| o.name == name).unwrap() as u32;
    let (back, floor) = (object("back"), object("floor"));
    // Back-wall and floor hitpoints by x: x = 556 is the red wall, x = 0 the green wall.
    let pick = |obj: u32, lo: f32, hi: f32| {
        let v: Vec<u32> = out
            .hitpoints
            .iter()
            .filter(|h| h.object() == obj && h.pos_r2[0] >= lo && h.pos_r2[0] < hi)
            .map(|h| h.pixel())
            .collect();
        mean_rgb(img, v.into_iter())
    };
    for obj in [back, floor] {
        let near_red = pick(obj, 500.0, 556.0);
        let centre = pick(obj, 250.0, 306.0);
        let near_green = pick(obj, 0.0, 56.0);
        let rg = |c: [f64; 3]| c[0] / c[1];
        println!(
            "object {obj}: r/g near red {:.3}, centre {:.3}, near green {:.3}",
            rg(near_red),
            rg(centre),
            rg(near_green)
        );
        assert!(
            rg(near_red) > 1.05 * rg(centre),
            "no red bleeding onto object {obj}"
        );
        assert!(
            rg(near_green) < rg(centre) / 1.05,
            "no green bleeding onto object {obj}"
        );
    }
    // The light is seen directly and is the brightest thing in the image.
    let light_px = (0..img.data.len())
        .max_by(|&a, &b| img.data[a][0].total_cmp(&img.data[b][0]))
        .unwrap();
    assert!(img.data[light_px][0] > 10.0, "light not visible");
}
