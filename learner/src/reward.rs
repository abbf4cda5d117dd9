//! Reward composition for TRGAIL: `w_task·r_task + w_il·ψ(D)`, with ψ a
//! function of the discriminator's logit, clipped, and an IL-weight schedule.
//!
//! With `D = σ(l)` the probability that a pair came from the expert:
//! - `log D = −softplus(−l)`: the paper's reward, ≤ 0 (GAIL's "survival penalty" form);
//! - `−log(1 − D) = softplus(l)`: ≥ 0;
//! - the logit `l = log D − log(1 − D)`: the sum of the two (AIRL's form).
//!
//! All three are computed from the logit directly, so no `log(0)` occurs.

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// Which environment reward is the learner's `r_task`. Parses from and prints as `dense` or
/// `task` (the command line's and config files' spelling).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum RewardKind {
    /// The task's shaped reward (for training experts).
    Dense,
    /// The binary task-achievement reward (the paper's).
    #[default]
    Task,
}

impl RewardKind {
    /// The name in config files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            RewardKind::Dense => "dense",
            RewardKind::Task => "task",
        }
    }
}

impl FromStr for RewardKind {
    type Err = String;
    fn from_str(s: &str) -> Result<RewardKind, String> {
        [RewardKind::Dense, RewardKind::Task]
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| format!("unknown reward {s:?}: expected dense or task"))
    }
}

impl fmt::Display for RewardKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The imitation reward ψ as a function of the discriminator logit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Psi {
    /// `log D` (default, the paper's).
    #[default]
    LogD,
    /// `−log(1 − D)`.
    #[serde(rename = "neg-log-1m-d")]
    NegLog1mD,
    /// The logit.
    Logit,
}

/// `log(1 + e^x)` without overflow.
pub fn softplus(x: f64) -> f64 {
    if x > 0.0 {
        x + (-x).exp().ln_1p()
    } else {
        x.exp().ln_1p()
    }
}

impl Psi {
    /// ψ of one logit.
    pub fn of_logit(self, logit: f64) -> f64 {
        match self {
            Psi::LogD => -softplus(-logit),
            Psi::NegLog1mD => softplus(logit),
            Psi::Logit => logit,
        }
    }
}

impl Psi {
    /// The name in config files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Psi::LogD => "log-d",
            Psi::NegLog1mD => "neg-log-1m-d",
            Psi::Logit => "logit",
        }
    }
}

impl fmt::Display for Psi {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Psi {
    type Err = String;
    fn from_str(s: &str) -> Result<Psi, String> {
        match s {
            "log-d" | "logd" => Ok(Psi::LogD),
            "neg-log-1m-d" | "-log(1-d)" => Ok(Psi::NegLog1mD),
            "logit" => Ok(Psi::Logit),
            _ => Err(format!("unknown imitation reward {s:?}: expected log-d, neg-log-1m-d or logit")),
        }
    }
}

/// How the imitation weight `w_il` changes during a run.
///
/// In config files and JSON it is the command-line string: `"constant"`, `"linear:0.2"`,
/// `"adaptive"`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum IlSchedule {
    /// `w_il` throughout.
    #[default]
    Constant,
    /// From `w_il` at the start linearly to `end` at the end of the run.
    Linear {
        /// The weight at the end of the run.
        end: f64,
    },
    /// `w_il · (1 − success rate)`: imitation fades as the task is achieved
    /// (the paper's proposed future work).
    Adaptive,
}

impl IlSchedule {
    /// The imitation weight at `progress` (0..1 of the run) given the recent
    /// task success rate (0..1, share of episodes with score > 0).
    pub fn weight(&self, w_il: f64, progress: f64, success_rate: f64) -> f64 {
        let p = progress.clamp(0.0, 1.0);
        match *self {
            IlSchedule::Constant => w_il,
            IlSchedule::Linear { end } => w_il + (end - w_il) * p,
            IlSchedule::Adaptive => w_il * (1.0 - success_rate.clamp(0.0, 1.0)),
        }
    }
}

impl FromStr for IlSchedule {
    type Err = String;
    fn from_str(s: &str) -> Result<IlSchedule, String> {
        match s.split_once(':') {
            None if s == "constant" => Ok(IlSchedule::Constant),
            None if s == "adaptive" => Ok(IlSchedule::Adaptive),
            Some(("linear", end)) => end
                .parse::<f64>()
                .ok()
                .filter(|e| e.is_finite())
                .map(|end| IlSchedule::Linear { end })
                .ok_or_else(|| format!("linear:END needs a number, got {end:?}")),
            _ => Err(format!("unknown IL schedule {s:?}: expected constant, linear:END or adaptive")),
        }
    }
}

impl fmt::Display for IlSchedule {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            IlSchedule::Constant => f.write_str("constant"),
            IlSchedule::Linear { end } => write!(f, "linear:{end}"),
            IlSchedule::Adaptive => f.write_str("adaptive"),
        }
    }
}

impl Serialize for IlSchedule {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de> Deserialize<'de> for IlSchedule {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        s.parse().map_err(serde::de::Error::custom)
    }
}

/// The two parts of a composed reward, kept apart for the metrics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RewardParts {
    /// `w_task · r_task`.
    pub task: f64,
    /// `w_il · clip(ψ(logit))`.
    pub il: f64,
}

impl RewardParts {
    /// The reward the learner optimizes.
    pub fn total(&self) -> f64 {
        self.task + self.il
    }
}

/// `w_task·r_task + w_il·clip(ψ(logit), lo, hi)`.
pub fn compose(r_task: f64, logit: f64, w_task: f64, w_il: f64, psi: Psi, (lo, hi): (f64, f64)) -> RewardParts {
    RewardParts {
        task: w_task * r_task,
        il: w_il * psi.of_logit(logit).clamp(lo, hi),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-9
    }

    #[test]
    fn psi_by_hand() {
        // l = 0: D = 0.5, log D = −ln 2, −log(1 − D) = ln 2.
        let ln2 = std::f64::consts::LN_2;
        assert!(close(Psi::LogD.of_logit(0.0), -ln2));
        assert!(close(Psi::NegLog1mD.of_logit(0.0), ln2));
        assert!(close(Psi::Logit.of_logit(0.0), 0.0));
        // l = 2: log σ(2) = −ln(1 + e^−2) = −0.126928011…, −log(1 − σ(2)) = ln(1 + e^2) = 2.126928011…
        assert!((Psi::LogD.of_logit(2.0) + 0.126_928_011_042_973).abs() < 1e-12);
        assert!((Psi::NegLog1mD.of_logit(2.0) - 2.126_928_011_042_973).abs() < 1e-12);
        // The logit is the sum of the other two: −0.1269 + 2.1269 = 2.
        assert!(close(Psi::LogD.of_logit(2.0) + Psi::NegLog1mD.of_logit(2.0), 2.0));
        // Far tails stay finite: log σ(−800) = −800, not −∞.
        assert!(close(Psi::LogD.of_logit(-800.0), -800.0));
        assert!(close(Psi::NegLog1mD.of_logit(800.0), 800.0));
    }

    #[test]
    fn composition_by_hand() {
        // 1·1 + 0.5·log σ(0) = 1 − 0.5 ln 2.
        let p = compose(1.0, 0.0, 1.0, 0.5, Psi::LogD, (-10.0, 10.0));
        assert!(close(p.task, 1.0) && close(p.il, -0.5 * std::f64::consts::LN_2));
        assert!(close(p.total(), 1.0 - 0.5 * std::f64::consts::LN_2));
        // Clipped: log σ(−100) = −100 → −10, times w_il 0.1 → −1; w_task 0 is GAIL.
        let gail = compose(1.0, -100.0, 0.0, 0.1, Psi::LogD, (-10.0, 10.0));
        assert!(close(gail.task, 0.0) && close(gail.il, -1.0));
        // w_il 0 is PPO on the task reward.
        assert!(close(compose(1.0, 3.0, 2.0, 0.0, Psi::Logit, (-10.0, 10.0)).total(), 2.0));
    }

    #[test]
    fn schedules_by_hand() {
        assert_eq!(IlSchedule::Constant.weight(0.8, 0.7, 0.9), 0.8);
        // 1.0 → 0.2 linearly: a quarter of the way is 1.0 − 0.8·0.25 = 0.8.
        let lin: IlSchedule = "linear:0.2".parse().unwrap();
        assert!(close(lin.weight(1.0, 0.25, 0.0), 0.8));
        assert!(close(lin.weight(1.0, 1.0, 0.0), 0.2));
        assert!(close(lin.weight(1.0, 2.0, 0.0), 0.2), "progress is clamped");
        // Adaptive: success 0.75 leaves a quarter of the weight.
        let ad: IlSchedule = "adaptive".parse().unwrap();
        assert!(close(ad.weight(0.4, 0.5, 0.75), 0.1));
        assert!(close(ad.weight(0.4, 0.5, 0.0), 0.4));
        assert!("linear:x".parse::<IlSchedule>().is_err());
        assert!("cosine".parse::<IlSchedule>().is_err());
        assert_eq!(lin.to_string(), "linear:0.2");
        assert_eq!("logit".parse::<Psi>(), Ok(Psi::Logit));
    }

    #[test]
    fn schedule_and_psi_serialize_as_their_flags() {
        let lin = IlSchedule::Linear { end: 0.25 };
        assert_eq!(serde_json::to_string(&lin).unwrap(), "\"linear:0.25\"");
        assert_eq!(serde_json::from_str::<IlSchedule>("\"adaptive\"").unwrap(), IlSchedule::Adaptive);
        assert!(serde_json::from_str::<IlSchedule>("\"linear:\"").is_err());
        for p in [Psi::LogD, Psi::NegLog1mD, Psi::Logit] {
            assert_eq!(p.to_string().parse::<Psi>(), Ok(p));
            assert_eq!(serde_json::to_string(&p).unwrap(), format!("\"{p}\""));
        }
    }
}
