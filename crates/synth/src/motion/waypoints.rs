//! Where walks go: waypoints touring every cell of a grid over the roaming square.

use data::rng::Rng;

/// Waypoints: every cell of a grid over the roaming square once per tour, tours ordered
/// greedily (nearest next cell) so the agent sweeps the arena without long crossings.
pub(super) struct WaypointTour {
    grid: usize,
    roam: f64,
    pending: Vec<usize>,
}

impl WaypointTour {
    pub(super) fn new(grid: usize, roam: f64) -> WaypointTour {
        WaypointTour {
            grid,
            roam,
            pending: Vec::new(),
        }
    }

    pub(super) fn cells(&self) -> usize {
        self.grid * self.grid
    }

    fn cell_centre(&self, cell: usize) -> [f64; 2] {
        let side = self.roam / self.grid as f64;
        let centre = |i: usize| -self.roam / 2.0 + (i as f64 + 0.5) * side;
        [centre(cell % self.grid), centre(cell / self.grid)]
    }

    pub(super) fn random_point_in_cell(&self, cell: usize, rng: &mut Rng) -> [f64; 2] {
        let spread = self.roam / self.grid as f64 / 6.0;
        let [x, y] = self.cell_centre(cell);
        [
            x + rng.range(-spread, spread),
            y + rng.range(-spread, spread),
        ]
    }

    pub(super) fn next(&mut self, from: [f64; 2], rng: &mut Rng) -> [f64; 2] {
        if self.pending.is_empty() {
            self.pending = (0..self.cells()).collect();
            rng.shuffle(&mut self.pending);
        }
        let distance = |cell: usize| {
            let c = self.cell_centre(cell);
            (c[0] - from[0]).powi(2) + (c[1] - from[1]).powi(2)
        };
        // Nearest pending cell, skipping the one the agent stands in; ties keep shuffled order.
        let side = self.roam / self.grid as f64;
        let candidates: Vec<usize> = (0..self.pending.len())
            .filter(|&i| {
                self.pending.len() == 1 || distance(self.pending[i]) > (0.5 * side).powi(2)
            })
            .collect();
        let pick = candidates
            .iter()
            .copied()
            .min_by(|&a, &b| distance(self.pending[a]).total_cmp(&distance(self.pending[b])))
            .unwrap_or(0);
        let cell = self.pending.swap_remove(pick);
        self.random_point_in_cell(cell, rng)
    }
}
