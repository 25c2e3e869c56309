//! The shapes touch exactly the expected pixels: sharp discs and segments the pixels whose
//! centres they hold, smooth ones blend over a one-pixel rim, stepped segments trace one
//! pixel per step; nothing is drawn off the image or from points that are not finite.

use draw::{disc, grid, ring, segment, side_by_side, Ink, Layout};
use image::{Rgb, RgbImage};

const BLACK: Rgb<u8> = Rgb([0, 0, 0]);

fn changed(image: &RgbImage) -> Vec<(u32, u32)> {
    image
        .enumerate_pixels()
        .filter(|(_, _, p)| **p != BLACK)
        .map(|(x, y, _)| (x, y))
        .collect()
}

#[test]
fn disc_of_radius_one_sets_the_pixel_and_its_four_neighbours() {
    let mut image = RgbImage::new(20, 20);
    disc(&mut image, [7.0, 11.0], 1.0, Ink::sharp([255, 0, 0]));
    assert_eq!(
        changed(&image),
        vec![(7, 10), (6, 11), (7, 11), (8, 11), (7, 12)]
    );
    assert_eq!(*image.get_pixel(7, 11), Rgb([255, 0, 0]));
}

#[test]
fn disc_between_pixel_centres_covers_the_four_nearest() {
    let mut image = RgbImage::new(10, 10);
    disc(&mut image, [3.5, 4.5], 0.75, Ink::sharp([1, 2, 3]));
    assert_eq!(changed(&image), vec![(3, 4), (4, 4), (3, 5), (4, 5)]);
}

#[test]
fn points_outside_or_not_finite_draw_nothing_and_edges_clip() {
    let mut image = RgbImage::new(8, 8);
    disc(&mut image, [-5.0, 3.0], 1.0, Ink::sharp([9, 9, 9]));
    disc(&mut image, [f64::NAN, 3.0], 1.0, Ink::sharp([9, 9, 9]));
    assert!(changed(&image).is_empty());
    disc(&mut image, [0.0, 0.0], 1.0, Ink::sharp([9, 9, 9]));
    assert_eq!(changed(&image), vec![(0, 0), (1, 0), (0, 1)]);
}

#[test]
fn horizontal_segment_of_width_one_fills_one_row() {
    let mut image = RgbImage::new(12, 6);
    segment(
        &mut image,
        [2.0, 3.0],
        [9.0, 3.0],
        1.0,
        Ink::sharp([0, 255, 0]),
    );
    let expected: Vec<(u32, u32)> = (2..=9).map(|x| (x, 3)).collect();
    assert_eq!(changed(&image), expected);
}

#[test]
fn a_sharp_ring_keeps_its_inside_empty() {
    let mut image = RgbImage::new(12, 12);
    ring(&mut image, [5.0, 5.0], 3.0, 1.0, Ink::sharp([255; 3]));
    assert_eq!(image.get_pixel(5, 5), &BLACK);
    assert_eq!(image.get_pixel(5, 2).0, [255; 3], "distance 3: on the ring");
    assert_eq!(image.get_pixel(5, 3), &BLACK, "distance 2: inside it");
    assert_eq!(image.get_pixel(5, 1), &BLACK, "distance 4: outside it");
}

#[test]
fn stepped_lines_and_discs_touch_the_expected_pixels() {
    let mut image = RgbImage::new(8, 8);
    let white = [255; 3];
    segment(&mut image, [1.0, 1.0], [5.0, 1.0], 1.0, Ink::stepped(white));
    assert!((1..=5).all(|x| image.get_pixel(x, 1).0 == white));
    assert_eq!(image.get_pixel(6, 1), &BLACK);
    disc(&mut image, [4.0, 5.0], 1.0, Ink::stepped(white));
    assert_eq!(image.get_pixel(4, 6).0, white);
    assert_eq!(image.get_pixel(5, 6), &BLACK);
    // Off the image: nothing drawn, no panic.
    segment(
        &mut image,
        [-50.0, -50.0],
        [-40.0, f64::NAN],
        2.0,
        Ink::stepped(white),
    );
}

#[test]
fn a_wide_stepped_line_sets_the_four_pixels_around_each_step() {
    let mut image = RgbImage::new(8, 8);
    segment(
        &mut image,
        [1.5, 2.5],
        [3.5, 2.5],
        2.0,
        Ink::stepped([7; 3]),
    );
    let expected: Vec<(u32, u32)> = [2, 3]
        .into_iter()
        .flat_map(|y| (1..=4).map(move |x| (x, y)))
        .collect();
    assert_eq!(changed(&image), expected);
}

#[test]
fn an_opaque_smooth_disc_sets_its_centre_and_leaves_far_pixels() {
    let mut image = RgbImage::from_pixel(20, 20, Rgb([10, 20, 30]));
    disc(&mut image, [7.0, 11.0], 3.0, Ink::smooth([255, 0, 0], 1.0));
    assert_eq!(image.get_pixel(7, 11).0, [255, 0, 0]);
    assert_eq!(image.get_pixel(7, 13).0, [255, 0, 0], "within the radius");
    assert_eq!(
        image.get_pixel(7, 14).0,
        [133, 10, 15],
        "on the rim: half covered"
    );
    assert_eq!(image.get_pixel(7, 16).0, [10, 20, 30], "beyond the rim");
    let rim = image.get_pixel(10, 12).0; // distance 3.16: partly covered
    assert!(rim[0] > 10 && rim[0] < 255, "{rim:?}");
}

#[test]
fn a_faded_smooth_disc_blends_with_the_frame() {
    let mut image = RgbImage::from_pixel(9, 9, Rgb([0, 0, 200]));
    disc(
        &mut image,
        [4.0, 4.0],
        2.0,
        Ink::smooth([200, 100, 0], 0.25),
    );
    assert_eq!(image.get_pixel(4, 4).0, [50, 25, 150]);
}

#[test]
fn smooth_shapes_off_the_image_or_not_finite_draw_nothing() {
    let blank = RgbImage::new(8, 8);
    let mut image = blank.clone();
    let ink = Ink::smooth([255; 3], 1.0);
    disc(&mut image, [-20.0, 3.0], 2.0, ink);
    disc(&mut image, [f64::NAN, 3.0], 2.0, ink);
    segment(&mut image, [0.0, 0.0], [f64::INFINITY, 3.0], 2.0, ink);
    disc(&mut image, [4.0, 4.0], 2.0, Ink::smooth([255; 3], 0.0));
    assert_eq!(image, blank);
}

#[test]
fn panels_sit_side_by_side_with_their_gaps_and_border() {
    let a = RgbImage::from_pixel(3, 2, Rgb([1; 3]));
    let b = RgbImage::from_pixel(2, 4, Rgb([2; 3]));
    let layout = Layout {
        gap: 1,
        border: 2,
        background: [9; 3],
    };
    let sheet = side_by_side(&[a.clone(), b.clone()], &layout);
    assert_eq!(sheet.dimensions(), (2 + 3 + 1 + 2 + 2, 2 + 4 + 2));
    assert_eq!(sheet.get_pixel(2, 2).0, [1; 3]);
    assert_eq!(sheet.get_pixel(2, 4).0, [9; 3], "below the shorter panel");
    assert_eq!(sheet.get_pixel(5, 2).0, [9; 3], "the gap");
    assert_eq!(sheet.get_pixel(6, 5).0, [2; 3]);
    let two_rows = grid(&[vec![a.clone()], vec![b]], &layout);
    assert_eq!(two_rows.dimensions(), (2 + 3 + 2, 2 + 2 + 1 + 4 + 2));
    assert_eq!(two_rows.get_pixel(2, 5).0, [2; 3]);
    assert_eq!(side_by_side(&[], &layout).dimensions(), (4, 4));
}
