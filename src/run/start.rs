//! The one place every role is started: a method of [`RunContext`] per role, each taking the
//! role's zenoh arguments (and what only that role needs) and returning the started role,
//! ready for [`Role::run`](super::Role::run) or [`spawn`](super::spawn).

use super::actor::{ActorPlacement, ActorRole};
use super::context::RunContext;
use super::discriminator::DiscRole;
use super::expert_stream::ExpertStream;
use super::learner::LearnerRole;
use super::recorder::RecorderRole;
use crate::transport::ZenohArgs;
use std::path::Path;

impl RunContext {
    /// The learner, resumed from the checkpoint directory `resume` if given; `progress`
    /// draws a progress bar instead of log lines.
    pub fn learner(&self, zenoh: &ZenohArgs, resume: Option<&Path>, progress: bool) -> anyhow::Result<LearnerRole> {
        LearnerRole::start(self, zenoh, resume, progress)
    }

    /// The discriminator, resumed from the discriminator checkpoint `resume` if given.
    pub fn discriminator(&self, zenoh: &ZenohArgs, resume: Option<&Path>) -> anyhow::Result<DiscRole> {
        DiscRole::start(self, zenoh, resume)
    }

    /// The expert stream of the run's demonstrations.
    pub fn expert_stream(&self, zenoh: &ZenohArgs) -> anyhow::Result<ExpertStream> {
        ExpertStream::start(self, zenoh)
    }

    /// One actor, placed by `placement` (its id, seed index, backpressure).
    pub fn actor(&self, zenoh: &ZenohArgs, placement: ActorPlacement) -> anyhow::Result<ActorRole> {
        ActorRole::start(self, zenoh, placement)
    }

    /// A recorder of the run's traffic into the MCAP file `out`.
    pub fn recorder(&self, zenoh: &ZenohArgs, out: &Path) -> anyhow::Result<RecorderRole> {
        RecorderRole::start(zenoh, out, Some(&self.cfg))
    }
}
