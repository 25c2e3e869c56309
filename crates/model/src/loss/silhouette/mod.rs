//! The silhouette loss (ours, off in the paper's presets): how far each keypoint's
//! projection lies from the subject's silhouette in every view that draws it. A keypoint
//! that the reconstruction leaves off the body (under the floor, in the air) is pulled back
//! to where the views see the subject; one on it feels nothing. The silhouettes it is measured
//! against (backgrounds and per-batch distance maps) are made in [`maps`].

pub mod maps;

use maps::SilhouetteMaps;
use tch::{Kind, Tensor};

/// Mean, over the keypoints drawn in a view with a silhouette, of the distance (normalized
/// image units) from the keypoint's projection to the nearest foreground pixel there:
/// bilinear in the distance map, so 0 inside the silhouette and growing by 1 per unit away
/// from it; a projection beyond the image adds its L1 distance to the image. `points_2d`
/// `[N, V, J, 2]`, `drawn` `[N, V, J]` bool. 0 when no keypoint counts.
pub fn silhouette_loss(points_2d: &Tensor, drawn: &Tensor, maps: &SilhouetteMaps) -> Tensor {
    let s = points_2d.size();
    let (n, v, j) = (s[0], s[1], s[2]);
    let d = maps.distances.size();
    let grid = points_2d.reshape([n * v, j, 1, 2]);
    let inside = grid.clamp(-1.0, 1.0);
    let sampled = maps
        .distances
        .reshape([n * v, 1, d[3], d[4]])
        .grid_sampler(&inside, 0, 1, false)
        .reshape([n, v, j]);
    let beyond = (&grid - &inside)
        .abs()
        .sum_dim_intlist(-1, false, Kind::Float)
        .reshape([n, v, j]);
    let weight = drawn
        .logical_and(&maps.found.unsqueeze(-1))
        .to_kind(Kind::Float);
    ((sampled + beyond) * &weight).sum(Kind::Float) / weight.sum(Kind::Float).clamp_min(1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One view of 8 x 8 pixels whose silhouette is the pixel column x = 6.
    fn column_at_six() -> SilhouetteMaps {
        let per_pixel: Vec<f32> = (0..64)
            .map(|p| ((p % 8) as f32 - 6.0).abs() * 2.0 / 8.0)
            .collect();
        SilhouetteMaps {
            distances: Tensor::from_slice(&per_pixel).view([1, 1, 1, 8, 8]),
            found: Tensor::from_slice(&[true]).view([1, 1]),
        }
    }

    /// Normalized coordinate of pixel centre `u` in an 8-pixel image.
    fn at(u: f64) -> f64 {
        geometry::pixel::pixel_to_normalized(u, 8)
    }

    #[test]
    fn the_distance_to_a_known_silhouette_and_its_gradient() {
        let maps = column_at_six();
        let points = Tensor::from_slice(&[at(2.0) as f32, at(3.0) as f32, at(6.0) as f32, 0.0])
            .view([1, 1, 2, 2])
            .set_requires_grad(true);
        let drawn = Tensor::from_slice(&[true, true]).view([1, 1, 2]);
        let loss = silhouette_loss(&points, &drawn, &maps);
        // 4 pixels away (1.0 normalized) and on the silhouette (0), averaged.
        assert!((loss.double_value(&[]) - 0.5).abs() < 1e-6);
        loss.backward();
        let grad = Vec::<f32>::try_from(points.grad().view([-1])).unwrap();
        // d loss / d x of the first point: -1 per normalized unit, halved by the mean; it
        // moves towards the silhouette (gradient descent raises x).
        assert!((grad[0] + 0.5).abs() < 1e-5, "{grad:?}");
        assert!(grad[1].abs() < 1e-6 && grad[3].abs() < 1e-6);
    }

    #[test]
    fn keypoints_not_drawn_or_views_without_a_silhouette_count_for_nothing() {
        let maps = column_at_six();
        let points = Tensor::from_slice(&[at(0.0) as f32, 0.0]).view([1, 1, 1, 2]);
        let hidden = Tensor::from_slice(&[false]).view([1, 1, 1]);
        assert_eq!(
            silhouette_loss(&points, &hidden, &maps).double_value(&[]),
            0.0
        );
        let empty = SilhouetteMaps {
            found: Tensor::from_slice(&[false]).view([1, 1]),
            ..maps
        };
        let drawn = Tensor::from_slice(&[true]).view([1, 1, 1]);
        assert_eq!(
            silhouette_loss(&points, &drawn, &empty).double_value(&[]),
            0.0
        );
    }

    #[test]
    fn beyond_the_image_the_distance_to_it_is_added() {
        let maps = column_at_six();
        let points = Tensor::from_slice(&[1.5f32, 0.0]).view([1, 1, 1, 2]);
        let drawn = Tensor::from_slice(&[true]).view([1, 1, 1]);
        // The border column x = 7 is one pixel (0.25) from the silhouette, plus 0.5 beyond.
        let loss = silhouette_loss(&points, &drawn, &maps).double_value(&[]);
        assert!((loss - 0.75).abs() < 1e-6, "{loss}");
    }
}
