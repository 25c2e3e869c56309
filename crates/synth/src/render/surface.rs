//! Appearance: procedural textures (value noise), shading of body parts, and the static
//! background (tiled floor, panelled walls, the lab around the arena) under fixed lighting.

use super::body::Primitive;
use super::primitives::V3;
use crate::arena::Arena;
use crate::skeleton::Texture;

/// Direction towards the key light (above, slightly to one side).
pub fn key_light() -> V3 {
    V3::new(0.25, 0.15, 1.0).normalize()
}

/// Integer lattice hash -> [0, 1).
fn hash3(x: i32, y: i32, z: i32) -> f32 {
    let mut h = (x as u32).wrapping_mul(0x8DA6_B343)
        ^ (y as u32).wrapping_mul(0xD816_3841)
        ^ (z as u32).wrapping_mul(0xCB1A_B31F);
    h = (h ^ (h >> 13)).wrapping_mul(0x5BD1_E995);
    h ^= h >> 15;
    (h & 0x00FF_FFFF) as f32 / 16_777_216.0
}

/// Smooth 3D value noise in [0, 1] with unit lattice spacing.
pub fn value_noise(p: V3) -> f32 {
    let (fx, fy, fz) = (p.x.floor(), p.y.floor(), p.z.floor());
    let (ix, iy, iz) = (fx as i32, fy as i32, fz as i32);
    let smooth = |t: f32| t * t * (3.0 - 2.0 * t);
    let (u, v, w) = (smooth(p.x - fx), smooth(p.y - fy), smooth(p.z - fz));
    let lerp = |a: f32, b: f32, t: f32| a + (b - a) * t;
    let corner = |dx: i32, dy: i32, dz: i32| hash3(ix + dx, iy + dy, iz + dz);
    let x00 = lerp(corner(0, 0, 0), corner(1, 0, 0), u);
    let x10 = lerp(corner(0, 1, 0), corner(1, 1, 0), u);
    let x01 = lerp(corner(0, 0, 1), corner(1, 0, 1), u);
    let x11 = lerp(corner(0, 1, 1), corner(1, 1, 1), u);
    lerp(lerp(x00, x10, v), lerp(x01, x11, v), w)
}

/// Shaded colour (0-255 per channel) of a body part at a surface point seen along `view`.
pub fn shade_part(part: &Primitive, point: &V3, normal: &V3, view: &V3) -> [f32; 3] {
    let local = part.tex_frame * (point - part.tex_origin) * part.tex_scale;
    let fur = 0.88 + 0.24 * value_noise(local * 2.5);
    let pattern = match part.texture {
        Texture::Plain => 1.0,
        Texture::Fur => fur,
        Texture::Stripes => fur * (0.8 + 0.2 * (local.x * 1.6).sin().signum().mul_add(0.5, 0.5)),
        Texture::Spots => {
            fur * (0.7 + 0.3 * super::primitives::smoothstep(0.55, 0.45, value_noise(local * 0.8)))
        }
    };
    let diffuse = normal.dot(&key_light()).max(0.0);
    let facing = (-normal.dot(view)).max(0.0);
    let light = 0.32 + 0.55 * diffuse + 0.25 * facing;
    part.colour
        .map(|c| (c * pattern * light * 255.0).min(255.0))
}

/// The static scene seen along one ray.
#[derive(Clone, Debug)]
pub struct Backdrop {
    half: f32,
    wall_height: f32,
    tile: f32,
    floor: [f32; 3],
    wall: [f32; 3],
}

/// What a background ray sees: its colour and, when it is the arena floor, the floor point.
pub struct BackgroundHit {
    /// Colour, 0-255 per channel, before shadows.
    pub colour: [f32; 3],
    /// The arena floor point hit, world units (`None` for walls, the lab floor outside
    /// the arena, and the dark beyond).
    pub floor_point: Option<V3>,
    /// The inner face of a wall, when that is what the ray hits.
    pub wall: Option<WallHit>,
}

/// A ray's hit on the inner face of a wall.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallHit {
    /// The point hit, world units.
    pub point: V3,
    /// The wall: 0 (+x), 1 (-x), 2 (+y), 3 (-y).
    pub wall: u8,
    /// The ray's direction after the mirror reflection in the wall.
    pub reflected: V3,
}

impl Backdrop {
    /// The floor and walls of `arena`.
    pub fn new(arena: &Arena) -> Backdrop {
        Backdrop {
            half: arena.half() as f32,
            wall_height: arena.wall_height as f32,
            tile: arena.floor_tile as f32,
            floor: arena.floor_colour.map(f32::from),
            wall: arena.wall_colour.map(f32::from),
        }
    }

    /// Traces the ray `origin + t * direction` against the floor and the inner faces of the
    /// walls (walls are seen from inside only, like clear acrylic from outside).
    pub fn trace(&self, origin: &V3, direction: &V3) -> BackgroundHit {
        let mut best = f32::INFINITY;
        let mut wall_hit = None;
        for (axis, sign) in [(0usize, 1.0f32), (0, -1.0), (1, 1.0), (1, -1.0)] {
            if direction[axis] * sign <= 0.0 {
                continue;
            }
            let t = (sign * self.half - origin[axis]) / direction[axis];
            let p = origin + direction * t;
            let other = 1 - axis;
            if t > 0.0
                && t < best
                && p[other].abs() <= self.half
                && p.z >= 0.0
                && p.z <= self.wall_height
            {
                best = t;
                wall_hit = Some((p, axis, sign));
            }
        }
        if direction.z < 0.0 {
            let t = -origin.z / direction.z;
            if t > 0.0 && t < best {
                let p = origin + direction * t;
                let inside = p.x.abs() <= self.half && p.y.abs() <= self.half;
                return BackgroundHit {
                    colour: if inside {
                        self.floor_colour(&p)
                    } else {
                        self.lab_floor_colour(&p)
                    },
                    floor_point: inside.then_some(p),
                    wall: None,
                };
            }
        }
        let colour = match wall_hit {
            Some((p, axis, sign)) => self.wall_colour(&p, axis, sign),
            None => {
                let g = 40.0 + 25.0 * direction.z.clamp(-1.0, 1.0);
                [g, g + 2.0, g + 8.0]
            }
        };
        BackgroundHit {
            colour,
            floor_point: None,
            wall: wall_hit.map(|(point, axis, sign)| {
                let mut reflected = *direction;
                reflected[axis] = -reflected[axis];
                WallHit {
                    point,
                    wall: (2 * axis + usize::from(sign < 0.0)) as u8,
                    reflected,
                }
            }),
        }
    }

    /// `point` mirrored in wall `wall` (see [`WallHit::wall`]).
    pub fn mirror(&self, wall: u8, point: &V3) -> V3 {
        let axis = usize::from(wall / 2);
        let plane = if wall.is_multiple_of(2) {
            self.half
        } else {
            -self.half
        };
        let mut mirrored = *point;
        mirrored[axis] = 2.0 * plane - point[axis];
        mirrored
    }

    fn floor_colour(&self, p: &V3) -> [f32; 3] {
        let (u, v) = (p.x / self.tile, p.y / self.tile);
        let (fu, fv) = (u - u.floor(), v - v.floor());
        let grout = fu.min(1.0 - fu).min(fv.min(1.0 - fv));
        let seam = 0.72 + 0.28 * super::primitives::smoothstep(0.0, 0.04, grout);
        let tile_tone = 0.9 + 0.2 * hash3(u.floor() as i32, v.floor() as i32, 7);
        let grain = 0.92 + 0.16 * value_noise(V3::new(u * 4.0, v * 4.0, 0.5));
        let stains = 0.9 + 0.2 * value_noise(V3::new(u * 0.7, v * 0.7, 3.5));
        let r2 = (p.x * p.x + p.y * p.y) / (self.half * self.half);
        let spot = 1.05 - 0.2 * r2.min(2.0);
        let k = seam * tile_tone * grain * stains * spot;
        self.floor.map(|c| (c * k).min(255.0))
    }

    fn lab_floor_colour(&self, p: &V3) -> [f32; 3] {
        let n = value_noise(V3::new(p.x / self.tile * 0.5, p.y / self.tile * 0.5, 9.0));
        let g = 52.0 + 16.0 * n;
        [g, g, g + 4.0]
    }

    fn wall_colour(&self, p: &V3, axis: usize, sign: f32) -> [f32; 3] {
        let along = if axis == 0 { p.y } else { p.x };
        let panel = along / (2.0 * self.tile);
        let edge = (panel - panel.floor()).min(1.0 - (panel - panel.floor()));
        let seam = 0.8 + 0.2 * super::primitives::smoothstep(0.0, 0.03, edge);
        let height = p.z / self.wall_height;
        let band = if (0.45..0.55).contains(&height) {
            0.8
        } else {
            1.0
        };
        let shade = 0.75 + 0.25 * height;
        let grain =
            0.93 + 0.14 * value_noise(V3::new(along / self.tile * 3.0, p.z / self.tile * 3.0, 1.5));
        let wall_index = (axis * 2 + usize::from(sign > 0.0)) as f32;
        let tint = [1.0 - 0.04 * wall_index, 1.0, 0.96 + 0.03 * wall_index];
        let k = seam * band * shade * grain;
        [0, 1, 2].map(|c| (self.wall[c] * k * tint[c]).min(255.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn value_noise_is_smooth_and_in_range() {
        let mut previous = value_noise(V3::new(0.0, 0.3, 0.7));
        for i in 1..1000 {
            let v = value_noise(V3::new(i as f32 * 0.01, 0.3, 0.7));
            assert!((0.0..=1.0).contains(&v));
            assert!((v - previous).abs() < 0.05, "jump at {i}");
            previous = v;
        }
    }

    #[test]
    fn rays_find_floor_walls_and_sky() {
        let skeleton = crate::skeleton::Skeleton::builtin_or_file("rodent").unwrap();
        let arena = Arena::from_defaults(&skeleton.scene, None);
        let backdrop = Backdrop::new(&arena);
        let eye = V3::new(0.0, 0.0, 800.0);
        let down = backdrop.trace(&eye, &V3::new(0.1, 0.0, -1.0).normalize());
        assert!((down.floor_point.unwrap() - V3::new(80.0, 0.0, 0.0)).norm() < 1e-2);
        // From outside, the near wall is transparent and the far wall's inner face is seen.
        let outside = V3::new(900.0, 0.0, 100.0);
        let across = backdrop.trace(&outside, &V3::new(-1.0, 0.0, 0.0));
        assert!(across.floor_point.is_none());
        assert!(
            across.colour[0] > 100.0,
            "far wall is light: {:?}",
            across.colour
        );
        let up = backdrop.trace(&eye, &V3::new(0.0, 0.0, 1.0));
        assert!(up.colour[0] < 80.0);
    }
}
