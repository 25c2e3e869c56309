//! The 3D skeleton turning: each frame's keypoints and skeleton seen orthographically from a
//! viewpoint circling the subject (one turn every few seconds, a little above it), centred on
//! the keypoints' mean, over a floor grid fixed in the world (so that the subject's travel
//! shows as the grid sliding under it). "Up" is the cameras' mean up direction, which is the
//! world's vertical for a rig of upright cameras, whatever the calibration's axes.

use super::marks::{draw_edge, draw_keypoint, Mark};
use draw::{segment, Ink};
use geometry::nalgebra::Vector3;
use geometry::Camera;
use image::{Rgb, RgbImage};
use pose::PoseSequence;

/// Background of the 3D view.
pub const BACKGROUND: [u8; 3] = [28, 28, 34];
/// Colour of the floor grid.
const GRID: [u8; 3] = [110, 110, 125];
/// Elevation of the viewpoint above the floor plane, radians.
const ELEVATION: f64 = 0.35;

/// The world's up direction seen by `cameras`: the mean of their image-up axes (OpenCV
/// cameras look along +z with +y down the image, so image-up is `-R^T e_y`), normalized;
/// `+z` when there is no camera or the axes cancel out.
///
/// ```
/// use geometry::nalgebra::{Matrix3, Vector3};
/// // A camera looking along world +y with the image's down along world -z.
/// let camera = geometry::Camera {
///     name: "c".into(),
///     size: [64, 64],
///     k: Matrix3::identity(),
///     distortion: geometry::Distortion::Pinhole([0.0; 5]),
///     r: Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0),
///     t: Vector3::zeros(),
/// };
/// let up = report::label::turn::up_direction(&[camera]);
/// assert!((up - Vector3::z()).norm() < 1e-12);
/// ```
pub fn up_direction(cameras: &[Camera]) -> Vector3<f64> {
    let sum: Vector3<f64> = cameras
        .iter()
        .map(|c| -c.r.transpose() * Vector3::y())
        .sum();
    if sum.norm() > 1e-9 {
        sum.normalize()
    } else {
        Vector3::z()
    }
}

/// The mean of the finite points of `pose`.
pub fn centre_of(pose: &[[f64; 3]]) -> Option<Vector3<f64>> {
    let finite: Vec<Vector3<f64>> = pose
        .iter()
        .filter(|p| p.iter().all(|c| c.is_finite()))
        .map(|p| Vector3::from(*p))
        .collect();
    (!finite.is_empty()).then(|| finite.iter().sum::<Vector3<f64>>() / finite.len() as f64)
}

/// The `q` quantile (0 to 1) of `values` (sorted in place), `None` when empty.
fn quantile(values: &mut [f64], q: f64) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    values.sort_by(f64::total_cmp);
    let i = ((values.len() - 1) as f64 * q).round() as usize;
    Some(values[i])
}

/// A "nice" grid spacing (1, 2 or 5 times a power of ten) near `length`.
fn nice(length: f64) -> f64 {
    let power = 10f64.powf(length.log10().floor());
    let m = length / power;
    power
        * if m < 1.5 {
            1.0
        } else if m < 3.5 {
            2.0
        } else if m < 7.5 {
            5.0
        } else {
            10.0
        }
}

/// How one session's skeleton is shown turning.
#[derive(Clone, Debug)]
pub struct Turntable {
    /// Side of the square picture, pixels (even).
    pub size: u32,
    up: Vector3<f64>,
    e1: Vector3<f64>,
    e2: Vector3<f64>,
    /// Pixels per world unit.
    scale: f64,
    /// Height of the floor along `up`.
    floor: f64,
    /// Floor grid spacing, world units.
    spacing: f64,
    /// Half-width of the floor grid drawn around the subject, world units.
    reach: f64,
    /// Frames of video per full turn.
    frames_per_turn: f64,
    /// Centre used for frames without a finite keypoint.
    fallback: Vector3<f64>,
}

impl Turntable {
    /// The view of `poses` (a session's keypoints) with `up`: a `size`-pixel square, one
    /// turn every `frames_per_turn` frames. The scale holds the subject's 95th-percentile
    /// spread about its centre in a third of the picture for the whole session; the floor lies
    /// under the lowest 2 % of keypoints.
    pub fn new(
        poses: &PoseSequence,
        up: Vector3<f64>,
        size: u32,
        frames_per_turn: f64,
    ) -> Turntable {
        let up = up.normalize();
        let helper = if up.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let e1 = (helper - up * helper.dot(&up)).normalize();
        let e2 = up.cross(&e1);
        let mut spreads = Vec::with_capacity(poses.num_frames());
        let mut heights = Vec::new();
        let mut centres = Vec::new();
        for t in 0..poses.num_frames() {
            let pose = poses.pose(t);
            let Some(centre) = centre_of(pose) else {
                continue;
            };
            centres.push(centre);
            let finite = pose.iter().filter(|p| p.iter().all(|c| c.is_finite()));
            let mut spread = 0.0f64;
            for p in finite {
                let p = Vector3::from(*p);
                spread = spread.max((p - centre).norm());
                heights.push(p.dot(&up));
            }
            spreads.push(spread);
        }
        let extent = quantile(&mut spreads, 0.95)
            .filter(|e| *e > 0.0 && e.is_finite())
            .unwrap_or(1.0);
        let floor = quantile(&mut heights, 0.02).unwrap_or(0.0) - 0.1 * extent;
        let fallback = if centres.is_empty() {
            Vector3::zeros()
        } else {
            let axis = |a: usize| {
                let mut values: Vec<f64> = centres.iter().map(|c| c[a]).collect();
                quantile(&mut values, 0.5).unwrap_or(0.0)
            };
            Vector3::new(axis(0), axis(1), axis(2))
        };
        let size = size.max(16).div_ceil(2) * 2;
        Turntable {
            size,
            up,
            e1,
            e2,
            scale: size as f64 / (6.0 * extent),
            floor,
            spacing: nice(extent / 2.0),
            reach: 2.5 * extent,
            frames_per_turn: frames_per_turn.max(1.0),
            fallback,
        }
    }

    /// The viewing direction (from the subject towards the viewer), the screen's right and
    /// up at frame `index`.
    fn axes(&self, index: usize) -> [Vector3<f64>; 3] {
        let angle = std::f64::consts::TAU * index as f64 / self.frames_per_turn;
        let (sin, cos) = angle.sin_cos();
        let ground = self.e1 * cos + self.e2 * sin;
        let towards = ground * ELEVATION.cos() + self.up * ELEVATION.sin();
        let right = self.e2 * cos - self.e1 * sin;
        let screen_up = towards.cross(&right);
        [towards, right, screen_up]
    }

    /// Picture `index` of the video: `pose` (`[K]` world points, NaN where missing) drawn
    /// as `marks` say (their `at` is ignored: it is computed here) with the skeleton's
    /// `edges` (weights in [0, 1]) in `edge_colour`, keypoints as discs of `radius` pixels.
    pub fn render(
        &self,
        index: usize,
        pose: &[[f64; 3]],
        marks: &[Mark],
        edges: &[([usize; 2], f64)],
        radius: f64,
        edge_colour: [u8; 3],
    ) -> RgbImage {
        let mut image = RgbImage::from_pixel(self.size, self.size, Rgb(BACKGROUND));
        let [towards, right, screen_up] = self.axes(index);
        let centre = centre_of(pose).unwrap_or(self.fallback);
        let half = self.size as f64 / 2.0;
        let screen = |p: Vector3<f64>| {
            let d = p - centre;
            (
                [
                    half + self.scale * d.dot(&right) - 0.5,
                    half - self.scale * d.dot(&screen_up) - 0.5,
                ],
                d.dot(&towards),
            )
        };
        // The floor grid, fixed in the world, around the subject.
        let base = self.up * self.floor;
        let (ca, cb) = (centre.dot(&self.e1), centre.dot(&self.e2));
        for (along, across, c_along, c_across) in
            [(self.e1, self.e2, ca, cb), (self.e2, self.e1, cb, ca)]
        {
            let first = ((c_along - self.reach) / self.spacing).ceil() as i64;
            let last = ((c_along + self.reach) / self.spacing).floor() as i64;
            for k in first..=last {
                let a = k as f64 * self.spacing;
                let ends = [c_across - self.reach, c_across + self.reach]
                    .map(|b| screen(base + along * a + across * b).0);
                segment(&mut image, ends[0], ends[1], 1.2, Ink::smooth(GRID, 0.55));
            }
        }
        // Edges and keypoints, farthest first.
        enum Item {
            Edge(usize, usize, f64),
            Point(usize),
        }
        let projected: Vec<Option<([f64; 2], f64)>> = pose
            .iter()
            .map(|p| {
                p.iter()
                    .all(|c| c.is_finite())
                    .then(|| screen(Vector3::from(*p)))
            })
            .collect();
        let mut items: Vec<(f64, Item)> = Vec::new();
        for &([a, b], weight) in edges {
            if let (Some(Some(pa)), Some(Some(pb))) = (projected.get(a), projected.get(b)) {
                items.push((0.5 * (pa.1 + pb.1), Item::Edge(a, b, weight)));
            }
        }
        for (k, p) in projected.iter().enumerate() {
            if let Some((_, depth)) = p {
                items.push((*depth + 1e-9, Item::Point(k)));
            }
        }
        items.sort_by(|x, y| x.0.total_cmp(&y.0));
        let opacity = |k: usize| marks.get(k).map_or(1.0, |m| m.opacity);
        for (_, item) in items {
            match item {
                Item::Edge(a, b, weight) => {
                    let (Some((pa, _)), Some((pb, _))) = (projected[a], projected[b]) else {
                        continue;
                    };
                    let ink = Ink::smooth(edge_colour, opacity(a).min(opacity(b)));
                    draw_edge(&mut image, [pa, pb], weight, radius, ink);
                }
                Item::Point(k) => {
                    let Some((at, _)) = projected[k] else {
                        continue;
                    };
                    let colour = marks.get(k).map_or([255; 3], |m| m.colour);
                    draw_keypoint(&mut image, at, radius, Ink::smooth(colour, opacity(k)));
                }
            }
        }
        image
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn poses(points: Vec<[f64; 3]>, joints: usize) -> PoseSequence {
        let frames = points.len() / joints;
        PoseSequence::new(
            PoseSequence::keypoint_names(joints),
            (0..frames).collect(),
            points,
        )
        .unwrap()
    }

    #[test]
    fn the_keypoints_mean_is_at_the_centre_and_the_view_turns() {
        // Three keypoints on a line along world y, z up: seen from +x first (the line across
        // the picture, its middle at the centre), from +y a quarter turn later (the line
        // along the view, its +y end in front).
        let sequence = poses(
            vec![[0.0, 0.0, 100.0], [0.0, 50.0, 100.0], [0.0, -50.0, 100.0]],
            3,
        );
        let table = Turntable::new(&sequence, Vector3::z(), 200, 40.0);
        let colours = [[255, 0, 0], [0, 255, 0], [0, 0, 255]];
        let marks: Vec<Mark> = colours
            .iter()
            .map(|&colour| Mark {
                at: None,
                colour,
                opacity: 1.0,
            })
            .collect();
        let pose = sequence.pose(0);
        let first = table.render(0, pose, &marks, &[], 4.0, [255, 255, 0]);
        assert_eq!(
            first.get_pixel(99, 99).0,
            colours[0],
            "the mean at the centre"
        );
        let quarter = table.render(10, pose, &marks, &[], 4.0, [255, 255, 0]);
        // Seen from +y and from above (the elevation), the +y end is the nearer: lower in
        // the picture than the middle, the -y end higher, both on the vertical centre line.
        let rows = |colour: [u8; 3]| {
            let rows: Vec<f64> = quarter
                .enumerate_pixels()
                .filter(|(_, _, p)| p.0 == colour)
                .map(|(x, y, _)| {
                    assert!((95..=104).contains(&x), "on the centre line: {x}");
                    y as f64
                })
                .collect();
            rows.iter().sum::<f64>() / rows.len().max(1) as f64
        };
        assert!(rows(colours[1]) > 104.0, "the +y end in front, lower");
        assert!(rows(colours[2]) < 95.0, "the -y end behind, higher");
        let (mut left, mut right) = (0, 0);
        for (x, _, p) in first.enumerate_pixels() {
            if p.0 == colours[1] {
                if x < 100 {
                    left += 1
                } else {
                    right += 1
                }
            }
        }
        assert!(
            right > 0 && left == 0,
            "+y on the viewer's right when seen from +x"
        );
    }

    #[test]
    fn up_comes_from_the_cameras_and_the_grid_spacing_is_round() {
        assert_eq!(up_direction(&[]), Vector3::z());
        assert_eq!(nice(0.37), 0.5);
        assert_eq!(nice(120.0), 100.0);
        assert_eq!(nice(260.0), 200.0);
    }
}
