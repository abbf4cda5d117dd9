//! Dense rewards (TASKS.md §7) and task achievement (§8/§10) as pure
//! functions of positions, so they are testable without a simulator.
//!
//! All positions are world-frame body origins in metres; `a` is the applied
//! (clipped) action.

/// Pusher/Striker success radius: object centre over the goal disc (its radius).
pub const DISC_RADIUS: f64 = 0.08;
/// Thrower success half-width: the box floor is a 0.15 m square.
pub const BOX_HALF_WIDTH: f64 = 0.075;
/// Striker: the hand counts as striking the ball closer than this.
pub const STRIKE_THRESHOLD: f64 = 0.1;
/// Thrower: the ball counts as landed once its centre is below this height.
pub const LANDING_HEIGHT: f64 = -0.25;
/// Thrower fallback (models without a `goal_floor` geom): the ball counts as
/// on the box floor when its centre is at or below this height. A ball resting
/// on the floor plate (top −0.322, ball radius 0.03) sits at −0.2904 under
/// MuJoCo 2.2.2's margin rule (−0.2884 under 4.x's); this allows ~2 mm above
/// either. Used only together with the xy square test, inside which the ball
/// cannot reach the table (whose resting height is 3 mm lower).
pub const FLOOR_REST_HEIGHT: f64 = -0.286;

/// Euclidean distance in 3-D.
pub fn dist3(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Euclidean distance of the xy parts.
pub fn dist_xy(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// Squared norm of the action.
pub fn ctrl_cost(a: &[f64]) -> f64 {
    a.iter().map(|x| x * x).sum()
}

/// Pusher: `−‖obj−goal‖ − 0.1‖a‖² − 0.5‖obj−hand‖` (3-D distances).
pub fn pusher(obj: [f64; 3], goal: [f64; 3], hand: [f64; 3], a: &[f64]) -> f64 {
    -dist3(obj, goal) - 0.1 * ctrl_cost(a) - 0.5 * dist3(obj, hand)
}

/// Per-episode memory of the Striker reward.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StrikerMemory {
    /// Smallest ball–goal distance so far this episode (∞ at reset).
    pub min_dist: f64,
    /// Hand position at the latest strike (a copy, not a live view), if struck.
    pub strike_pos: Option<[f64; 3]>,
}

impl Default for StrikerMemory {
    fn default() -> Self {
        StrikerMemory {
            min_dist: f64::INFINITY,
            strike_pos: None,
        }
    }
}

/// Striker: updates the memory, then `−3·min‖obj−goal‖ − 0.1‖a‖² + 0.5·near`,
/// where near is `−‖obj − strike_pos‖` once struck, else `−‖obj − hand‖`.
pub fn striker(mem: &mut StrikerMemory, obj: [f64; 3], goal: [f64; 3], hand: [f64; 3], a: &[f64]) -> f64 {
    mem.min_dist = mem.min_dist.min(dist3(obj, goal));
    if dist3(obj, hand) < STRIKE_THRESHOLD {
        mem.strike_pos = Some(hand);
    }
    let near = -dist3(obj, mem.strike_pos.unwrap_or(hand));
    -3.0 * mem.min_dist - 0.1 * ctrl_cost(a) + 0.5 * near
}

/// Per-episode memory of the Thrower reward: where the ball first came down.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ThrowerMemory {
    /// Ball position when its centre first went below [`LANDING_HEIGHT`] (a copy).
    pub landing: Option<[f64; 3]>,
}

/// Thrower: updates the memory, then `−‖p_xy − goal_xy‖ − 0.002‖a‖²` with
/// p the landing point once the ball came down, else the current ball.
pub fn thrower(mem: &mut ThrowerMemory, ball: [f64; 3], goal: [f64; 3], a: &[f64]) -> f64 {
    if mem.landing.is_none() && ball[2] < LANDING_HEIGHT {
        mem.landing = Some(ball);
    }
    -dist_xy(mem.landing.unwrap_or(ball), goal) - 0.002 * ctrl_cost(a)
}

/// Pusher/Striker achievement: object centre within the goal disc (xy).
pub fn on_disc(obj: [f64; 3], goal: [f64; 3]) -> bool {
    dist_xy(obj, goal) <= DISC_RADIUS
}

/// Thrower achievement: ball centre over the box floor square and resting on
/// the floor (`on_floor`: a ball–floor contact, or the height fallback).
pub fn in_box(ball: [f64; 3], goal: [f64; 3], on_floor: bool) -> bool {
    (ball[0] - goal[0]).abs().max((ball[1] - goal[1]).abs()) <= BOX_HALF_WIDTH && on_floor
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pusher_reward_by_hand() {
        // obj-goal = (0.3, 0.4, 0) -> 0.5; obj-hand = (0, 0, 0.2) -> 0.2; |a|^2 = 4.
        let r = pusher([0.3, 0.4, 0.0], [0.0; 3], [0.3, 0.4, 0.2], &[2.0, 0.0]);
        assert!((r - (-0.5 - 0.4 - 0.1)).abs() < 1e-12, "{r}");
    }

    #[test]
    fn striker_keeps_min_distance_and_strike_copy() {
        let mut m = StrikerMemory::default();
        let goal = [0.0; 3];
        // Hand 0.05 from the ball: a strike at the hand position.
        let r1 = striker(&mut m, [1.0, 0.0, 0.0], goal, [1.05, 0.0, 0.0], &[0.0]);
        assert_eq!(m.strike_pos, Some([1.05, 0.0, 0.0]));
        assert!((r1 - (-3.0 - 0.5 * 0.05)).abs() < 1e-12);
        // Ball moves away from the goal, hand far away: min distance stays 1,
        // near is measured to the stored strike position.
        let r2 = striker(&mut m, [2.0, 0.0, 0.0], goal, [5.0, 0.0, 0.0], &[1.0]);
        assert!((m.min_dist - 1.0).abs() < 1e-12);
        assert!((r2 - (-3.0 - 0.1 - 0.5 * 0.95)).abs() < 1e-12, "{r2}");
    }

    #[test]
    fn thrower_uses_first_landing_point() {
        let mut m = ThrowerMemory::default();
        let goal = [0.0, 0.0, -0.3];
        let r0 = thrower(&mut m, [0.3, 0.4, 0.2], goal, &[0.0]);
        assert!((r0 + 0.5).abs() < 1e-12);
        assert!(m.landing.is_none());
        thrower(&mut m, [0.6, 0.8, -0.26], goal, &[0.0]);
        // Rolls on after landing: the reward keeps the landing point.
        let r2 = thrower(&mut m, [0.0, 0.0, -0.29], goal, &[10.0]);
        assert!((r2 - (-1.0 - 0.2)).abs() < 1e-12, "{r2}");
    }

    #[test]
    fn achievement_thresholds() {
        let goal = [0.45, -0.05, -0.323];
        assert!(on_disc([0.45 + 0.079, -0.05, -0.275], goal));
        assert!(!on_disc([0.45 + 0.081, -0.05, -0.275], goal));
        let g = [0.5, 0.5, -0.328];
        assert!(in_box([0.5 + 0.07, 0.5 - 0.07, -0.288], g, true));
        assert!(!in_box([0.5 + 0.07, 0.5, -0.288], g, false));
        assert!(!in_box([0.5 + 0.08, 0.5, -0.288], g, true));
    }
}
