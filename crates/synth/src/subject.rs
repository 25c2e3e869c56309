//! Subjects: per-session variations of one skeleton (body proportions, coat colour), drawn
//! reproducibly from the session's random stream.

use crate::skeleton::{Part, Skeleton, Texture};
use data::rng::Rng;

/// Coat colours a subject's fur-textured parts blend towards: agouti, grey, albino, black, fawn.
const COATS: [[f64; 3]; 5] = [
    [150.0, 112.0, 82.0],
    [128.0, 124.0, 120.0],
    [226.0, 218.0, 204.0],
    [62.0, 54.0, 50.0],
    [178.0, 134.0, 92.0],
];

fn luma(c: [u8; 3]) -> f64 {
    0.299 * c[0] as f64 + 0.587 * c[1] as f64 + 0.114 * c[2] as f64
}

/// One individual: scale factors per joint and its colours.
#[derive(Clone, Debug, PartialEq)]
pub struct Subject {
    /// The subject's name (`subject01`, ...), as `split.toml` lists it.
    pub name: String,
    /// Bone length factor per joint (applies to the joint's offset).
    pub length_scale: Vec<f64>,
    /// Body-part thickness factor per joint.
    pub radius_scale: Vec<f64>,
    /// Colour of every joint's body part.
    pub colours: Vec<[u8; 3]>,
}

impl Subject {
    /// The skeleton exactly as described (all factors 1).
    pub fn reference(skeleton: &Skeleton) -> Subject {
        Subject {
            name: "reference".to_string(),
            length_scale: vec![1.0; skeleton.len()],
            radius_scale: vec![1.0; skeleton.len()],
            colours: skeleton.joints.iter().map(|j| j.colour).collect(),
        }
    }

    /// A random individual: a global size factor and per-joint jitter, all within
    /// +-`variation.proportion`, and one coat tint for the whole body.
    pub fn draw(skeleton: &Skeleton, name: &str, rng: &mut Rng) -> Subject {
        let p = skeleton.variation.proportion;
        let clamp = |f: f64| f.clamp(1.0 - p, 1.0 + p);
        let global = 1.0 + rng.range(-0.6, 0.6) * p;
        let build = 1.0 + rng.range(-0.5, 0.5) * p;
        let length_scale = (0..skeleton.len())
            .map(|_| clamp(global * (1.0 + rng.range(-0.3, 0.3) * p)))
            .collect();
        let radius_scale = (0..skeleton.len())
            .map(|_| clamp(global * build * (1.0 + rng.range(-0.2, 0.2) * p)))
            .collect();
        let c = skeleton.variation.colour;
        let tint = [0, 1, 2].map(|_| 1.0 + rng.range(-0.4, 0.4) * c);
        let coat = COATS[rng.below(COATS.len())];
        let coat_weight = rng.range(0.5, 1.0) * (3.0 * c).min(1.0);
        let reference = luma(skeleton.joints[0].colour);
        let colours = skeleton
            .joints
            .iter()
            .map(|joint| {
                let base = joint.colour.map(f64::from);
                let coloured: [f64; 3] = if joint.texture == Texture::Fur {
                    let shade = luma(joint.colour) / reference.max(1.0);
                    std::array::from_fn(|k| base[k] + coat_weight * (coat[k] * shade - base[k]))
                } else {
                    std::array::from_fn(|k| base[k] * tint[k])
                };
                coloured.map(|v| v.round().clamp(0.0, 255.0) as u8)
            })
            .collect();
        Subject {
            name: name.to_string(),
            length_scale,
            radius_scale,
            colours,
        }
    }

    /// Thickness of joint `j`'s body part (its radius, or its smaller radius), world units.
    pub fn part_radius(&self, skeleton: &Skeleton, j: usize) -> f64 {
        let scale = self.radius_scale[j];
        match &skeleton.joints[j].part {
            Part::None => 0.0,
            Part::Capsule { radius } | Part::Sphere { radius } => radius * scale,
            Part::Ellipsoid { radii } => radii[0].min(radii[1]) * scale,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drawn_subjects_stay_within_the_variation_and_differ() {
        let skeleton = Skeleton::builtin_or_file("rodent").unwrap();
        let mut rng = Rng::new(3);
        let a = Subject::draw(&skeleton, "a", &mut rng);
        let b = Subject::draw(&skeleton, "b", &mut rng);
        let p = skeleton.variation.proportion + 1e-12;
        for s in [&a, &b] {
            assert!(s
                .length_scale
                .iter()
                .chain(&s.radius_scale)
                .all(|f| (f - 1.0).abs() <= p));
        }
        assert_ne!(a.length_scale, b.length_scale);
        assert_ne!(a.colours, b.colours);
    }
}
