//! [`GoalCoverage`]: how much of the goal space the agent's held successful episodes cover,
//! so `success_share` can count them as demonstrations only as far as they span the task
//! (`disc.success_cells`).
//!
//! A policy that first succeeds on one corner of the goal square fills D's expert side with
//! throws at that corner, whatever the goal; D then pays it to repeat them and it stops
//! aiming (stop 40's runs locked onto the near-y column). Scaling the share by coverage keeps
//! a one-corner success set from outweighing the demonstrations, and lets a success set that
//! reaches every part of the goal square count in full.
//!
//! The goal square is the bounding box of the goal (two observation columns) over every
//! agent row seen, cut into `cells × cells` equal cells (an axis along which the goal never
//! moves, as Pusher's, is one cell). Coverage is the share of those cells that hold the goal
//! of at least one held successful episode. Episodes are held as the success replay holds
//! their rows: the oldest go once their rows would all have been overwritten.

use std::collections::{HashSet, VecDeque};

/// Most cells per axis.
pub const MAX_GOAL_CELLS: usize = 32;

/// Coverage of the goal square by the held successful episodes (see the module docs).
#[derive(Debug, Clone)]
pub struct GoalCoverage {
    cells: usize,
    goal: [usize; 2],
    capacity: usize,
    /// Smallest and largest goal value per axis over the agent rows seen.
    low: [f32; 2],
    high: [f32; 2],
    /// Held successful episodes: goal and rows, oldest first.
    held: VecDeque<([f32; 2], usize)>,
    held_rows: usize,
}

impl GoalCoverage {
    /// `cells` per axis (0 = off: [`Self::fraction`] is always 1), the observation columns
    /// of the goal's two coordinates, and the success replay's capacity in rows.
    pub fn new(cells: usize, goal: [usize; 2], capacity: usize) -> Self {
        Self {
            cells,
            goal,
            capacity,
            low: [f32::INFINITY; 2],
            high: [f32::NEG_INFINITY; 2],
            held: VecDeque::new(),
            held_rows: 0,
        }
    }

    /// Whether coverage scales the share.
    pub fn is_on(&self) -> bool {
        self.cells > 0
    }

    /// Widens the goal square by the goals of agent rows `obs` (row-major, `obs_dim` wide;
    /// already checked finite).
    pub fn observe(&mut self, obs: &[f32], obs_dim: usize) {
        if !self.is_on() || obs_dim == 0 {
            return;
        }
        for row in obs.chunks_exact(obs_dim) {
            if let Some(g) = self.goal_of(row) {
                for ((low, high), v) in self.low.iter_mut().zip(&mut self.high).zip(g) {
                    *low = low.min(v);
                    *high = high.max(v);
                }
            }
        }
    }

    /// Holds one successful episode of `rows` rows whose first observation is `first_obs`,
    /// and lets go of the oldest episodes whose rows the replay no longer holds.
    pub fn add_episode(&mut self, first_obs: &[f32], rows: usize) {
        let Some(g) = self.goal_of(first_obs).filter(|_| self.is_on() && rows > 0) else {
            return;
        };
        self.held.push_back((g, rows));
        self.held_rows += rows;
        while let Some(&(_, front)) = self.held.front() {
            if self.held_rows - front < self.capacity {
                break;
            }
            self.held.pop_front();
            self.held_rows -= front;
        }
    }

    /// Share of the goal square's cells that hold a held successful episode's goal, in
    /// `[0, 1]`; 1 when coverage is off.
    pub fn fraction(&self) -> f64 {
        if !self.is_on() {
            return 1.0;
        }
        let bins = [self.bins(0), self.bins(1)];
        let covered: HashSet<(usize, usize)> = self
            .held
            .iter()
            .map(|(g, _)| (self.bin(0, g[0], bins[0]), self.bin(1, g[1], bins[1])))
            .collect();
        covered.len() as f64 / (bins[0] * bins[1]) as f64
    }

    /// Successful episodes held.
    pub fn held_episodes(&self) -> usize {
        self.held.len()
    }

    fn goal_of(&self, row: &[f32]) -> Option<[f32; 2]> {
        Some([*row.get(self.goal[0])?, *row.get(self.goal[1])?])
    }

    /// Cells along `axis`: one where the goal has not moved (or nothing was seen).
    fn bins(&self, axis: usize) -> usize {
        let span = self.high[axis] - self.low[axis];
        if span.is_finite() && span > 1e-6 {
            self.cells
        } else {
            1
        }
    }

    /// The cell along `axis` of goal value `v` (values outside the square go to the edge).
    fn bin(&self, axis: usize, v: f32, bins: usize) -> usize {
        if bins == 1 {
            return 0;
        }
        let t = (v - self.low[axis]) / (self.high[axis] - self.low[axis]);
        ((t * bins as f32).floor().max(0.0) as usize).min(bins - 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rows of width 3 whose goal (columns 1 and 2) is each of `goals`.
    fn rows(goals: &[[f32; 2]]) -> Vec<f32> {
        goals.iter().flat_map(|g| [0.0, g[0], g[1]]).collect()
    }

    #[test]
    fn coverage_counts_the_cells_of_the_goal_square_the_successes_reach() {
        let mut c = GoalCoverage::new(3, [1, 2], 1000);
        assert_eq!(c.fraction(), 0.0);
        c.observe(&rows(&[[0.0, 0.0], [0.9, 0.6], [0.5, 0.2]]), 3);
        // Two successes in the same corner cell, one in the middle: 2 of 9 cells.
        c.add_episode(&rows(&[[0.05, 0.05]]), 100);
        c.add_episode(&rows(&[[0.1, 0.1]]), 100);
        assert_eq!(c.fraction(), 1.0 / 9.0);
        c.add_episode(&rows(&[[0.45, 0.3]]), 100);
        assert_eq!(c.fraction(), 2.0 / 9.0);
        // The far corner and a goal beyond the square (clamped into the edge cell).
        c.add_episode(&rows(&[[0.9, 0.6]]), 100);
        c.add_episode(&rows(&[[5.0, -1.0]]), 100);
        assert_eq!((c.fraction(), c.held_episodes()), (4.0 / 9.0, 5));
    }

    #[test]
    fn a_goal_that_never_moves_is_one_cell_and_off_is_always_full() {
        let mut c = GoalCoverage::new(4, [1, 2], 1000);
        c.observe(&rows(&[[0.45, -0.05], [0.45, -0.05]]), 3);
        c.add_episode(&rows(&[[0.45, -0.05]]), 100);
        assert_eq!(c.fraction(), 1.0);
        let mut off = GoalCoverage::new(0, [1, 2], 1000);
        off.observe(&rows(&[[0.0, 0.0], [1.0, 1.0]]), 3);
        off.add_episode(&rows(&[[0.0, 0.0]]), 100);
        assert_eq!((off.fraction(), off.held_episodes()), (1.0, 0));
    }

    #[test]
    fn episodes_go_with_their_rows_from_the_replay() {
        // Only one axis moves: 2 cells. A replay of 250 rows keeps the newest episodes that
        // still have a row in it: the first of three 100-row episodes is still partly there.
        let mut c = GoalCoverage::new(2, [1, 2], 250);
        c.observe(&rows(&[[0.0, 0.0], [1.0, 0.0]]), 3);
        c.add_episode(&rows(&[[0.1, 0.0]]), 100);
        c.add_episode(&rows(&[[0.9, 0.0]]), 100);
        c.add_episode(&rows(&[[0.9, 0.0]]), 100);
        assert_eq!((c.held_episodes(), c.fraction()), (3, 1.0));
        c.add_episode(&rows(&[[0.9, 0.0]]), 100);
        assert_eq!((c.held_episodes(), c.fraction()), (3, 0.5));
        // A short row (no goal columns) is ignored.
        c.add_episode(&[0.0], 100);
        assert_eq!(c.held_episodes(), 3);
    }
}
