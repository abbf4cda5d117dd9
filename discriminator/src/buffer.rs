//! [`Transitions`]: (obs, act) rows, optionally a ring buffer keeping only the most recent.

use rand::Rng;

/// Row-major (obs, act) pairs. With a capacity, the oldest rows are overwritten.
#[derive(Debug, Clone)]
pub struct Transitions {
    obs_dim: usize,
    act_dim: usize,
    obs: Vec<f32>,
    act: Vec<f32>,
    /// Most rows kept (`None`: unbounded).
    capacity: Option<usize>,
    /// Next row to overwrite once full.
    head: usize,
}

impl Transitions {
    /// An empty set; `capacity: Some(n)` keeps only the last `n` rows.
    pub fn new(obs_dim: usize, act_dim: usize, capacity: Option<usize>) -> Self {
        Self {
            obs_dim,
            act_dim,
            obs: Vec::new(),
            act: Vec::new(),
            capacity,
            head: 0,
        }
    }

    /// Rows held.
    pub fn len(&self) -> usize {
        self.obs.len() / self.obs_dim.max(1)
    }

    /// Whether no rows are held.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Appends whole rows (the caller checked the shapes).
    pub(crate) fn push(&mut self, obs: &[f32], act: &[f32]) {
        let (od, ad) = (self.obs_dim, self.act_dim);
        for (o, a) in obs.chunks_exact(od).zip(act.chunks_exact(ad)) {
            match self.capacity {
                Some(cap) if cap > 0 && self.len() >= cap => {
                    let h = self.head;
                    self.obs[h * od..(h + 1) * od].copy_from_slice(o);
                    self.act[h * ad..(h + 1) * ad].copy_from_slice(a);
                    self.head = (h + 1) % cap;
                }
                Some(0) => {}
                _ => {
                    self.obs.extend_from_slice(o);
                    self.act.extend_from_slice(a);
                }
            }
        }
    }

    /// `n` rows drawn uniformly with replacement, appended to `obs_out` and `act_out`.
    pub(crate) fn sample_into<R: Rng + ?Sized>(
        &self,
        n: usize,
        rng: &mut R,
        obs_out: &mut Vec<f32>,
        act_out: &mut Vec<f32>,
    ) {
        let len = self.len();
        if len == 0 {
            return;
        }
        let (od, ad) = (self.obs_dim, self.act_dim);
        for _ in 0..n {
            let i = rng.random_range(0..len);
            obs_out.extend_from_slice(&self.obs[i * od..(i + 1) * od]);
            act_out.extend_from_slice(&self.act[i * ad..(i + 1) * ad]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ring_keeps_the_most_recent_rows() {
        let mut t = Transitions::new(1, 1, Some(3));
        t.push(&[1.0, 2.0, 3.0, 4.0, 5.0], &[1.0, 2.0, 3.0, 4.0, 5.0]);
        assert_eq!(t.len(), 3);
        let mut kept = t.obs.clone();
        kept.sort_by(f32::total_cmp);
        assert_eq!(kept, vec![3.0, 4.0, 5.0]);
    }
}
