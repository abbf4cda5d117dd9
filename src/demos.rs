//! Demonstration files: MCAP files of `ExpertBatch` messages, one message
//! per trajectory, on the channel `trgail/<run>/expert`, written and read
//! with the same log writer and reader as a recorded run (see
//! [`crate::logfmt`] for the channel conventions).

pub use crate::config::DemoSet;
use crate::logfmt::{message_encoding, schema_name};
use crate::record::{LogReader, LogWriter};
use anyhow::{bail, Context};
use std::path::Path;
use trgail_actor::Task;
use trgail_proto::{decode, encode, ExpertBatch, Message};

/// Writes `batches` to `path` (chunked, zstd).
pub fn write(path: &Path, run: &str, batches: &[ExpertBatch]) -> anyhow::Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("create {}", dir.display()))?;
    }
    let topic = trgail_proto::Keys::new(run)?.expert();
    let mut w = LogWriter::create(path)?;
    for b in batches {
        w.write_sample(&topic, &encode(b)?, b.header.time_ns)?;
    }
    w.finish()?;
    Ok(())
}

/// The demonstrations shipped with trgail (15 trajectories per task and set, see
/// `data/demos/`), embedded in the binary.
fn shipped(task: Task, set: DemoSet) -> &'static [u8] {
    match (task, set) {
        (Task::Pusher, DemoSet::Mean) => include_bytes!("../data/demos/pusher.mcap"),
        (Task::Striker, DemoSet::Mean) => include_bytes!("../data/demos/striker.mcap"),
        (Task::Thrower, DemoSet::Mean) => include_bytes!("../data/demos/thrower.mcap"),
        (Task::Pusher, DemoSet::Sampled) => include_bytes!("../data/demos/pusher-sampled.mcap"),
        (Task::Striker, DemoSet::Sampled) => include_bytes!("../data/demos/striker-sampled.mcap"),
        (Task::Thrower, DemoSet::Sampled) => include_bytes!("../data/demos/thrower-sampled.mcap"),
    }
}

/// The first `trajectories` demonstrations of `task`: from `path`, or the shipped `set`.
/// Refuses a file of another task and one with fewer trajectories than asked for.
pub fn load(path: Option<&Path>, set: DemoSet, task: Task, trajectories: usize) -> anyhow::Result<Vec<ExpertBatch>> {
    let (mut batches, name) = match path {
        Some(p) => (read(p)?, p.display().to_string()),
        None => {
            let name = format!("<shipped {} demos, {set} actions>", task.name());
            let reader = LogReader::from_bytes(Path::new(&name), shipped(task, set).to_vec())?;
            (read_from(&reader)?, name)
        }
    };
    if let Some(b) = batches.iter().find(|b| b.task != task.name()) {
        bail!("{name} holds {} demonstrations, the run's task is {}", b.task, task.name());
    }
    if trajectories == 0 || batches.len() < trajectories {
        bail!("{name} holds {} trajectories, {trajectories} were asked for (1..={})", batches.len(), batches.len());
    }
    batches.truncate(trajectories);
    Ok(batches)
}

/// Reads every `ExpertBatch` of a demonstrations file, in order. Refuses
/// damaged files, files of another protocol version, and files without
/// expert messages.
pub fn read(path: &Path) -> anyhow::Result<Vec<ExpertBatch>> {
    let reader = LogReader::open(path).with_context(|| format!("cannot read demonstrations {}", path.display()))?;
    read_from(&reader)
}

fn read_from(reader: &LogReader) -> anyhow::Result<Vec<ExpertBatch>> {
    let path = reader.path();
    let (mut out, mut failure) = (Vec::new(), None);
    let end = reader.scan(|m| {
        if failure.is_some() || m.schema != schema_name(ExpertBatch::NAME) {
            return;
        }
        if m.encoding != message_encoding() {
            failure = Some(format!(
                "demonstrations of another protocol version (encoding {:?}); this build reads {:?}",
                m.encoding,
                message_encoding()
            ));
            return;
        }
        match decode::<ExpertBatch>(m.data) {
            Ok(b) => out.push(b),
            Err(e) => failure = Some(format!("bad demonstration: {e}")),
        }
    });
    if let Some(f) = failure {
        bail!("{}: {f}", path.display());
    }
    if let Some(e) = end.error {
        bail!("corrupt MCAP file {}: {e}", path.display());
    }
    if out.is_empty() {
        bail!("{} holds no expert demonstrations", path.display());
    }
    Ok(out)
}
