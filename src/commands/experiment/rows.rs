//! The table's rows: an algorithm as the run config sets it, or one with a named change of
//! its settings. Two variants go beyond the paper's table: TRGAIL at the paper's own
//! weighting (`w_il` = 1, ψ = log D) and TRGAIL with the adaptive imitation schedule (the
//! paper's proposed future work).

use crate::config::Algo;
use serde::{Deserialize, Serialize};
use trgail_learner::{IlSchedule, Psi};

use crate::config::TrainConfig;

/// A named change of a run's settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Variant {
    /// The paper's weighting: `w_il` = 1 (with `w_task` 1), ψ = log D, constant.
    PaperWeighting,
    /// `w_il·(1 − task success rate)` (the `adaptive` schedule).
    Adaptive,
}

impl Variant {
    const ALL: [Variant; 2] = [Variant::PaperWeighting, Variant::Adaptive];

    /// The name in `--algos ALGO:NAME` and in file names.
    pub fn name(self) -> &'static str {
        match self {
            Variant::PaperWeighting => "paper-weighting",
            Variant::Adaptive => "adaptive",
        }
    }

    /// What the table's row label adds.
    fn label(self) -> &'static str {
        match self {
            Variant::PaperWeighting => "paper's weighting: w_il 1, ψ log D",
            Variant::Adaptive => "adaptive w_il",
        }
    }

    /// Applies the change to `cfg`.
    fn apply(self, cfg: &mut TrainConfig) {
        match self {
            Variant::PaperWeighting => {
                cfg.imitation.w_task = 1.0;
                cfg.imitation.w_il = 1.0;
                cfg.imitation.psi = Psi::LogD;
                cfg.imitation.schedule = IlSchedule::Constant;
            }
            Variant::Adaptive => cfg.imitation.schedule = IlSchedule::Adaptive,
        }
    }
}

/// One row of the table: `algo`, or `algo:variant`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Row {
    /// The algorithm.
    pub algo: Algo,
    /// Its settings' change, if any.
    pub variant: Option<Variant>,
}

impl Row {
    /// The algorithm as the config sets it.
    pub fn plain(algo: Algo) -> Row {
        Row { algo, variant: None }
    }

    /// File-name form: `bc-ppo`, `trgail-paper-weighting`.
    pub fn file_stem(&self) -> String {
        let algo = self.algo.name().replace('+', "-");
        match self.variant {
            Some(v) => format!("{algo}-{}", v.name()),
            None => algo,
        }
    }

    /// The table's row label: `trgail`, `trgail (adaptive w_il)`.
    pub fn label(&self) -> String {
        match self.variant {
            Some(v) => format!("{} ({})", self.algo, v.label()),
            None => self.algo.to_string(),
        }
    }

    /// `cfg` with this row's algorithm and change.
    pub fn apply(&self, cfg: &mut TrainConfig) {
        cfg.algo = self.algo;
        if let Some(v) = self.variant {
            v.apply(cfg);
        }
    }

    /// Table order: the algorithms' order, each followed by its variants.
    pub fn rank(&self) -> (usize, usize) {
        // Table order: the order of `Algo::ALL`.
        let algo = Algo::ALL.iter().position(|&a| a == self.algo).unwrap_or(usize::MAX);
        let variant = self.variant.map_or(0, |v| 1 + Variant::ALL.iter().position(|&w| w == v).unwrap_or(0));
        (algo, variant)
    }
}

impl std::fmt::Display for Row {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.variant {
            Some(v) => write!(f, "{}:{}", self.algo, v.name()),
            None => write!(f, "{}", self.algo),
        }
    }
}

impl std::str::FromStr for Row {
    type Err = String;

    /// `ALGO` or `trgail:paper-weighting` / `trgail:adaptive` (variants change the
    /// imitation reward, so they exist for trgail only).
    fn from_str(s: &str) -> Result<Row, String> {
        let (algo, variant) = match s.split_once(':') {
            Some((a, v)) => (a, Some(v)),
            None => (s, None),
        };
        let algo: Algo = algo.parse()?;
        let Some(v) = variant else { return Ok(Row::plain(algo)) };
        let names: Vec<&str> = Variant::ALL.iter().map(|v| v.name()).collect();
        let variant = Variant::ALL
            .into_iter()
            .find(|w| w.name() == v)
            .ok_or_else(|| format!("unknown variant {v:?} in {s:?}: expected {}", names.join(" or ")))?;
        if algo != Algo::Trgail {
            return Err(format!("{s:?}: the variants {} exist for trgail only", names.join(", ")));
        }
        Ok(Row { algo, variant: Some(variant) })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_parse_name_and_apply() {
        let paper: Row = "trgail:paper-weighting".parse().unwrap();
        assert_eq!(paper, Row { algo: Algo::Trgail, variant: Some(Variant::PaperWeighting) });
        assert_eq!(paper.to_string(), "trgail:paper-weighting");
        assert_eq!(paper.file_stem(), "trgail-paper-weighting");
        assert_eq!("bc+ppo".parse::<Row>().unwrap().file_stem(), "bc-ppo");
        let mut cfg = TrainConfig::default();
        paper.apply(&mut cfg);
        assert_eq!((cfg.imitation.w_il, cfg.imitation.psi), (1.0, Psi::LogD));
        let adaptive: Row = "trgail:adaptive".parse().unwrap();
        adaptive.apply(&mut cfg);
        assert_eq!(cfg.imitation.schedule, IlSchedule::Adaptive);
        assert!(Row::plain(Algo::Trgail).rank() < paper.rank() && paper.rank() < adaptive.rank());
        assert!(adaptive.rank() < Row::plain(Algo::Gail).rank());
        for (bad, why) in [("gail:adaptive", "trgail only"), ("trgail:fast", "unknown variant"), ("sac", "unknown algorithm")] {
            let e = bad.parse::<Row>().unwrap_err();
            assert!(e.contains(why), "{bad}: {e}");
        }
    }
}
