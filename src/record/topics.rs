//! Topic selection for `replay` and `export`: zenoh key expressions, the same syntax the
//! roles subscribe with. `*` matches one `/`-separated segment, `**` any number of segments
//! (none included), `$*` any run of characters within a segment (`rollout/actor-$*`).

use zenoh::key_expr::{KeyExpr, OwnedKeyExpr};

/// A parsed `--topics` selection.
#[derive(Debug, Clone)]
pub struct TopicFilter(OwnedKeyExpr);

impl TopicFilter {
    /// Parses a key expression; an invalid one is an error that says how to write it.
    pub fn parse(selection: &str) -> anyhow::Result<TopicFilter> {
        let ke = OwnedKeyExpr::autocanonize(selection.to_string()).map_err(|e| {
            anyhow::anyhow!(
                "--topics {selection:?} is not a zenoh key expression ({e}): use '*' for one \
                 segment, '**' for any number, '$*' within a segment (e.g. 'trgail/*/rollout/**')"
            )
        })?;
        Ok(TopicFilter(ke))
    }

    /// Whether the log topic `topic` is selected (a topic that is not a key expression
    /// never is).
    pub fn matches(&self, topic: &str) -> bool {
        KeyExpr::try_from(topic).is_ok_and(|t| self.0.includes(&t))
    }
}

#[cfg(test)]
mod tests {
    use super::TopicFilter;

    fn m(pattern: &str, topic: &str) -> bool {
        TopicFilter::parse(pattern).unwrap().matches(topic)
    }

    #[test]
    fn key_expressions_select_topics() {
        assert!(m("**", "trgail/r/rollout/a0"));
        assert!(m("trgail/*/rollout/**", "trgail/r/rollout/a0"));
        assert!(!m("trgail/*/rollout/**", "trgail/r/policy"));
        assert!(m("trgail/r/rollout/a$*", "trgail/r/rollout/a12"));
        assert!(!m("trgail/r/rollout/a$*", "trgail/r/rollout/b1"));
        assert!(m("trgail/**/json", "trgail/r/episodes/a0/json"));
        assert!(!m("trgail/*", "trgail/r/policy"));
        assert!(!m("**", "not a // key"));
        let err = TopicFilter::parse("trgail/r/a*").unwrap_err();
        assert!(format!("{err:#}").contains("'$*' within a segment"), "{err:#}");
    }
}
