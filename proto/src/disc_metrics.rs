//! [`DiscMetrics`]: what the discriminator service reports about its training.

use serde::{Deserialize, Serialize};

/// One report of the discriminator service, sent as JSON on
/// `trgail/<run>/metrics/discriminator` ([`Keys::metrics`](crate::Keys::metrics)) every time it
/// publishes a snapshot. The loss, accuracies and mean D values are means over the training
/// steps since the previous report (a report always follows at least one step, so they are
/// finite whenever training is).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct DiscMetrics {
    /// Discriminator version (training steps in total, including those before a resume).
    pub version: u64,
    /// Training steps taken by this run.
    pub train_steps: u64,
    /// Mean training loss (BCE − entropy bonus + gradient penalty).
    pub loss: f64,
    /// Mean fraction of expert rows with D > 0.5.
    pub acc_expert: f64,
    /// Mean fraction of agent rows with D < 0.5.
    pub acc_agent: f64,
    /// Mean D on expert rows.
    pub d_expert: f64,
    /// Mean D on agent rows.
    pub d_agent: f64,
    /// Expert rows held.
    pub expert_rows: u64,
    /// Agent rows held in the replay buffer.
    pub agent_rows: u64,
    /// Rows of the agent's successful episodes on the expert side (`success_share`; 0 while
    /// it is off, and in reports written before it was recorded).
    #[serde(default)]
    pub success_rows: u64,
    /// Share of the goal square's cells that the held successful episodes reach
    /// (`success_cells`; 1 while coverage is off, 0 in reports written before it was
    /// recorded). The success share is scaled by it.
    #[serde(default)]
    pub success_coverage: f64,
    /// Agent transitions received by this run (including those the replay has dropped).
    pub agent_samples_seen: u64,
    /// Inputs rejected by this run, over all sources.
    pub rejected: u64,
    /// Seconds since the service started.
    pub wall_s: f64,
    /// Training steps per second since the service started.
    pub steps_per_s: f64,
    /// The learning rate of the latest training step (annealed runs lower it over the run;
    /// 0 in reports written before it was recorded).
    #[serde(default)]
    pub lr: f64,
}

/// The role name under which the discriminator reports (`metrics/<role>`).
pub const DISC_METRICS_ROLE: &str = "discriminator";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roundtrips_through_json() {
        let m = DiscMetrics {
            version: 40,
            train_steps: 8,
            loss: 0.69,
            acc_expert: 0.5,
            acc_agent: 0.25,
            d_expert: 0.51,
            d_agent: 0.49,
            expert_rows: 1000,
            agent_rows: 4096,
            success_rows: 300,
            success_coverage: 0.25,
            agent_samples_seen: 8192,
            rejected: 2,
            wall_s: 1.5,
            steps_per_s: 5.3,
            lr: 3e-4,
        };
        let json = serde_json::to_string(&m).unwrap();
        assert!(json.contains("\"acc_agent\":0.25"), "{json}");
        assert_eq!(serde_json::from_str::<DiscMetrics>(&json).unwrap(), m);
        assert!(crate::Keys::new("r")
            .unwrap()
            .metrics(DISC_METRICS_ROLE)
            .is_ok());
    }
}
