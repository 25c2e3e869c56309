//! The static scene: a square arena (or room) centred on the world origin, floor at z = 0,
//! z up, with textured floor and walls under fixed lighting.

use crate::skeleton::SceneDefaults;

/// Arena geometry and appearance.
#[derive(Clone, Debug, PartialEq)]
pub struct Arena {
    /// Side of the square floor, world units; walls stand on its edges.
    pub side: f64,
    /// Height of the walls, world units.
    pub wall_height: f64,
    /// Side of the square the agent roams, world units.
    pub roam: f64,
    /// Side of a floor tile (tiles alternate in brightness), world units.
    pub floor_tile: f64,
    /// RGB colour of the floor.
    pub floor_colour: [u8; 3],
    /// RGB colour of the walls.
    pub wall_colour: [u8; 3],
}

impl Arena {
    /// The skeleton's default scene, optionally with another arena side (everything scales).
    pub fn from_defaults(defaults: &SceneDefaults, side: Option<f64>) -> Arena {
        let scale = side.map_or(1.0, |s| s / defaults.arena);
        Arena {
            side: defaults.arena * scale,
            wall_height: defaults.wall_height * scale,
            roam: defaults.roam * defaults.arena * scale,
            floor_tile: defaults.floor_tile * scale,
            floor_colour: defaults.floor_colour,
            wall_colour: defaults.wall_colour,
        }
    }

    /// Half the side: walls stand at x, y = +-half.
    pub fn half(&self) -> f64 {
        self.side / 2.0
    }
}
