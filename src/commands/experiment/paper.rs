//! The paper's numbers (TASKS.md §10).

use crate::config::Algo;
use trgail_actor::Task;

/// The trajectory counts of the paper's table, in column order.
pub(super) const PAPER_TRAJECTORIES: [usize; 4] = [1, 5, 10, 15];

/// The paper's table: episode score (mean of 100 episodes of the best policy; the Expert
/// row, `None`, is the demonstrators' own score) at 1 / 5 / 10 / 15 trajectories.
/// Copied from /work/shared/TASKS.md §10 ("Paper figures for reference"). The paper has
/// no PPO row there.
pub(super) const PAPER: [(Task, Option<Algo>, [f64; 4]); 15] = [
    (Task::Pusher, None, [72.0, 70.0, 69.7, 69.0]),
    (Task::Pusher, Some(Algo::Bc), [0.0, 1.4, 8.4, 34.0]),
    (Task::Pusher, Some(Algo::Gail), [61.0, 58.4, 55.3, 61.1]),
    (Task::Pusher, Some(Algo::BcPpo), [49.2, 74.6, 55.2, 69.3]),
    (Task::Pusher, Some(Algo::Trgail), [65.7, 72.2, 71.8, 72.4]),
    (Task::Striker, None, [43.0, 41.2, 46.2, 38.7]),
    (Task::Striker, Some(Algo::Bc), [0.0, 2.5, 7.6, 2.3]),
    (Task::Striker, Some(Algo::Gail), [15.0, 22.3, 40.1, 30.9]),
    (Task::Striker, Some(Algo::BcPpo), [31.2, 56.5, 56.1, 56.7]),
    (Task::Striker, Some(Algo::Trgail), [20.3, 72.6, 72.4, 67.8]),
    (Task::Thrower, None, [87.0, 87.0, 87.0, 87.0]),
    (Task::Thrower, Some(Algo::Bc), [0.1, 26.0, 45.2, 63.5]),
    (Task::Thrower, Some(Algo::Gail), [2.5, 57.2, 82.6, 86.1]),
    (Task::Thrower, Some(Algo::BcPpo), [67.4, 84.5, 84.9, 85.3]),
    (Task::Thrower, Some(Algo::Trgail), [76.0, 86.6, 86.0, 86.9]),
];

/// The paper's score of `algo` (`None`: the expert) on `task` with `trajectories`
/// demonstrations, where the paper reports one.
pub fn paper_score(task: &str, algo: Option<Algo>, trajectories: usize) -> Option<f64> {
    let col = PAPER_TRAJECTORIES.iter().position(|&k| k == trajectories)?;
    PAPER.iter().find(|(t, a, _)| t.name() == task && *a == algo).map(|(_, _, v)| v[col])
}
