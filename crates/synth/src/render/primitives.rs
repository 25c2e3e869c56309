//! Ray-primitive geometry of the renderer (f32): spheres, capsules and ellipsoids, their
//! nearest hits, surface normals, bounds, and soft occlusion of a shadow ray.

use nalgebra::{Matrix3, Vector3};

/// A point or direction of the renderer (f32, world units).
pub type V3 = Vector3<f32>;

/// A body-part solid in world coordinates.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A ball.
    Sphere {
        /// Centre, world units.
        centre: V3,
        /// Radius, world units.
        radius: f32,
    },
    /// The points within `radius` of the segment from `a` to `b`.
    Capsule {
        /// One end of the axis, world units.
        a: V3,
        /// The other end of the axis, world units.
        b: V3,
        /// Radius, world units.
        radius: f32,
    },
    /// An ellipsoid: the image of the unit ball under `to_unit`'s inverse, moved to `centre`.
    Ellipsoid {
        /// Centre, world units.
        centre: V3,
        /// Maps `p - centre` into the unit sphere's space.
        to_unit: Matrix3<f32>,
        /// `to_unit^T to_unit`, which maps `p - centre` to the (unnormalized) surface normal.
        normal_map: Matrix3<f32>,
        /// Half the side of its axis-aligned bounding box, per axis, world units.
        extent: V3,
    },
}

impl Shape {
    /// The ellipsoid centred on `centre` with semi-axes `radii` along the columns of `axes`
    /// (orthonormal).
    pub fn ellipsoid(centre: V3, axes: &Matrix3<f32>, radii: V3) -> Shape {
        let to_unit = Matrix3::from_diagonal(&radii.map(|r| 1.0 / r)) * axes.transpose();
        let scaled = axes * Matrix3::from_diagonal(&radii);
        let extent = V3::from_fn(|i, _| scaled.row(i).norm());
        Shape::Ellipsoid {
            centre,
            to_unit,
            normal_map: to_unit.transpose() * to_unit,
            extent,
        }
    }

    /// Distance along the unit ray `origin + t * direction` to the first hit with t > 0.
    pub fn intersect(&self, origin: &V3, direction: &V3) -> Option<f32> {
        match self {
            Shape::Sphere { centre, radius } => sphere_hit(&(origin - centre), direction, *radius),
            Shape::Capsule { a, b, radius } => capsule_hit(origin, direction, a, b, *radius),
            Shape::Ellipsoid {
                centre, to_unit, ..
            } => {
                let o = to_unit * (origin - centre);
                let d = to_unit * direction;
                let (qa, qb, qc) = (d.dot(&d), o.dot(&d), o.dot(&o) - 1.0);
                let h = qb * qb - qa * qc;
                if h < 0.0 {
                    return None;
                }
                let t = (-qb - h.sqrt()) / qa;
                (t > 0.0).then_some(t)
            }
        }
    }

    /// Outward unit normal at a surface point.
    pub fn normal(&self, point: &V3) -> V3 {
        match self {
            Shape::Sphere { centre, .. } => (point - centre).normalize(),
            Shape::Capsule { a, b, .. } => {
                let ba = b - a;
                let pa = point - a;
                let h = (pa.dot(&ba) / ba.dot(&ba)).clamp(0.0, 1.0);
                (pa - ba * h).normalize()
            }
            Shape::Ellipsoid {
                centre, normal_map, ..
            } => (normal_map * (point - centre)).normalize(),
        }
    }

    /// Axis-aligned bounds (min, max).
    pub fn bounds(&self) -> (V3, V3) {
        match self {
            Shape::Sphere { centre, radius } => {
                (centre.add_scalar(-radius), centre.add_scalar(*radius))
            }
            Shape::Capsule { a, b, radius } => {
                (a.inf(b).add_scalar(-radius), a.sup(b).add_scalar(*radius))
            }
            Shape::Ellipsoid { centre, extent, .. } => (centre - extent, centre + extent),
        }
    }

    /// How much the solid blocks the ray `origin + s * direction` (s > 0): 1 when the ray passes
    /// through its core, fading to 0 at 1.5 times its size (soft shadows).
    pub fn occlusion(&self, origin: &V3, direction: &V3) -> f32 {
        let relative = match self {
            Shape::Sphere { centre, radius } => {
                ray_point_distance(origin, direction, centre) / radius
            }
            Shape::Capsule { a, b, radius } => {
                ray_segment_distance(origin, direction, a, b) / radius
            }
            Shape::Ellipsoid {
                centre, to_unit, ..
            } => {
                let o = to_unit * (origin - centre);
                let d = to_unit * direction;
                ray_point_distance(&o, &d, &V3::zeros())
            }
        };
        smoothstep(1.5, 0.6, relative)
    }
}

fn sphere_hit(oc: &V3, direction: &V3, radius: f32) -> Option<f32> {
    let b = oc.dot(direction);
    let h = b * b - (oc.dot(oc) - radius * radius);
    if h < 0.0 {
        return None;
    }
    let t = -b - h.sqrt();
    (t > 0.0).then_some(t)
}

/// Ray-capsule intersection (Inigo Quilez's closed form: cylinder body, then the caps).
fn capsule_hit(origin: &V3, direction: &V3, a: &V3, b: &V3, radius: f32) -> Option<f32> {
    let ba = b - a;
    let oa = origin - a;
    let baba = ba.dot(&ba);
    let bard = ba.dot(direction);
    let baoa = ba.dot(&oa);
    let qa = baba - bard * bard;
    if qa > 1e-6 * baba {
        let qb = baba * direction.dot(&oa) - baoa * bard;
        let qc = baba * oa.dot(&oa) - baoa * baoa - radius * radius * baba;
        let h = qb * qb - qa * qc;
        if h < 0.0 {
            return None;
        }
        let t = (-qb - h.sqrt()) / qa;
        let y = baoa + t * bard;
        if y > 0.0 && y < baba {
            return (t > 0.0).then_some(t);
        }
        let cap = if y <= 0.0 { oa } else { origin - b };
        return sphere_hit(&cap, direction, radius);
    }
    // Ray along the axis: the nearer cap is hit first.
    let first = sphere_hit(&oa, direction, radius);
    let second = sphere_hit(&(origin - b), direction, radius);
    match (first, second) {
        (Some(x), Some(y)) => Some(x.min(y)),
        (x, y) => x.or(y),
    }
}

fn ray_point_distance(origin: &V3, direction: &V3, point: &V3) -> f32 {
    let d2 = direction.dot(direction);
    let s = ((point - origin).dot(direction) / d2).max(0.0);
    (origin + direction * s - point).norm()
}

/// Distance between the ray (s >= 0) and the segment ab.
fn ray_segment_distance(origin: &V3, direction: &V3, a: &V3, b: &V3) -> f32 {
    let u = b - a;
    let w = origin - a;
    let (uu, ud, dd) = (u.dot(&u), u.dot(direction), direction.dot(direction));
    let (uw, dw) = (u.dot(&w), direction.dot(&w));
    let denominator = uu * dd - ud * ud;
    let mut h = if denominator > 1e-9 * uu * dd {
        ((uw * dd - ud * dw) / denominator).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let s = ((a + u * h - origin).dot(direction) / dd).max(0.0);
    h = ((origin + direction * s - a).dot(&u) / uu).clamp(0.0, 1.0);
    (origin + direction * s - (a + u * h)).norm()
}

/// Hermite step from `edge0` (0) to `edge1` (1); edges may be in either order.
pub fn smoothstep(edge0: f32, edge1: f32, x: f32) -> f32 {
    let t = ((x - edge0) / (edge1 - edge0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f32, y: f32, z: f32) -> V3 {
        V3::new(x, y, z)
    }

    #[test]
    fn capsule_hits_body_and_caps_at_known_distances() {
        let capsule = Shape::Capsule {
            a: v(0.0, 0.0, 0.0),
            b: v(10.0, 0.0, 0.0),
            radius: 2.0,
        };
        let down = v(0.0, 0.0, -1.0);
        assert!((capsule.intersect(&v(5.0, 0.0, 10.0), &down).unwrap() - 8.0).abs() < 1e-4);
        assert!(
            (capsule.intersect(&v(-1.0, 0.0, 10.0), &down).unwrap() - (10.0 - 3f32.sqrt())).abs()
                < 1e-3
        );
        assert!(capsule.intersect(&v(13.0, 0.0, 10.0), &down).is_none());
        let along = v(1.0, 0.0, 0.0);
        assert!((capsule.intersect(&v(-20.0, 0.0, 0.0), &along).unwrap() - 18.0).abs() < 1e-4);
        let n = capsule.normal(&v(5.0, 0.0, 2.0));
        assert!((n - v(0.0, 0.0, 1.0)).norm() < 1e-6);
    }

    #[test]
    fn ellipsoid_hit_and_normal_match_its_radii() {
        let to_unit = Matrix3::from_diagonal(&v(1.0 / 4.0, 1.0 / 2.0, 1.0));
        let ellipsoid = Shape::Ellipsoid {
            centre: v(1.0, 1.0, 1.0),
            to_unit,
            normal_map: to_unit.transpose() * to_unit,
            extent: v(4.0, 2.0, 1.0),
        };
        let t = ellipsoid
            .intersect(&v(-9.0, 1.0, 1.0), &v(1.0, 0.0, 0.0))
            .unwrap();
        assert!((t - 6.0).abs() < 1e-4);
        assert!((ellipsoid.normal(&v(1.0, 3.0, 1.0)) - v(0.0, 1.0, 0.0)).norm() < 1e-6);
        assert!(ellipsoid
            .intersect(&v(-9.0, 3.5, 1.0), &v(1.0, 0.0, 0.0))
            .is_none());
    }

    #[test]
    fn occlusion_is_full_through_the_core_and_zero_far_away() {
        let capsule = Shape::Capsule {
            a: v(0.0, 0.0, 5.0),
            b: v(10.0, 0.0, 5.0),
            radius: 2.0,
        };
        let up = v(0.0, 0.0, 1.0);
        assert_eq!(capsule.occlusion(&v(5.0, 0.0, 0.0), &up), 1.0);
        assert_eq!(capsule.occlusion(&v(5.0, 10.0, 0.0), &up), 0.0);
        assert_eq!(
            capsule.occlusion(&v(5.0, 0.0, 10.0), &up),
            0.0,
            "behind the ray's origin"
        );
        let sphere = Shape::Sphere {
            centre: v(0.0, 0.0, 5.0),
            radius: 1.0,
        };
        assert!(
            sphere.occlusion(&v(1.0, 0.0, 0.0), &up) > 0.0
                && sphere.occlusion(&v(1.0, 0.0, 0.0), &up) < 1.0
        );
    }
}
