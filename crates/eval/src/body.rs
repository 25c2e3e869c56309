//! The body length that errors are expressed against ("% of body length"): the body's extent.

/// How [`body_extent`] defines the body length, for reports.
pub const BODY_LENGTH_DEFINITION: &str = "median over the train split's complete ground-truth \
frames of the largest distance between two joints of the frame";

/// The largest distance between two joints of one pose, `[J]`.
pub fn max_pairwise_distance(pose: &[[f64; 3]]) -> f64 {
    let mut largest: f64 = 0.0;
    for (i, a) in pose.iter().enumerate() {
        for b in &pose[i + 1..] {
            let d2 = (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2);
            largest = largest.max(d2);
        }
    }
    largest.sqrt()
}

/// Median over frames of [`max_pairwise_distance`]; `poses` `[N * J]` row-major, finite.
/// `None` when there is no frame. The median of an even count is the mean of the middle two.
pub fn body_extent(poses: &[[f64; 3]], joints: usize) -> Option<f64> {
    let mut extents: Vec<f64> = poses
        .chunks_exact(joints.max(1))
        .map(max_pairwise_distance)
        .collect();
    let n = extents.len();
    if n == 0 {
        return None;
    }
    extents.sort_by(f64::total_cmp);
    Some(if n % 2 == 1 {
        extents[n / 2]
    } else {
        0.5 * (extents[n / 2 - 1] + extents[n / 2])
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extent_of_known_poses() {
        let tall = [[0.0, 0.0, 0.0], [0.0, 0.0, 2.0], [1.0, 0.0, 1.0]];
        assert_eq!(max_pairwise_distance(&tall), 2.0);
        let box_diagonal = [[0.0; 3], [1.0, 2.0, 2.0]];
        assert_eq!(max_pairwise_distance(&box_diagonal), 3.0);
        let two_joint = [box_diagonal, [[0.0; 3], [0.0, 0.0, 10.0]]].concat();
        assert_eq!(body_extent(&two_joint, 2), Some(6.5));
        let odd: Vec<[f64; 3]> = [[[0.0; 3], [1.0, 0.0, 0.0]]; 3].concat();
        assert_eq!(body_extent(&odd, 2), Some(1.0));
        assert_eq!(body_extent(&[], 3), None);
    }
}
