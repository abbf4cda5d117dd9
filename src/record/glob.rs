//! Topic globs for `replay` and `export`: `*` matches within one `/`
//! segment, `**` matches any number of segments (including none).

/// Whether `topic` matches `pattern`.
pub fn matches(pattern: &str, topic: &str) -> bool {
    let p: Vec<&str> = pattern.split('/').collect();
    let t: Vec<&str> = topic.split('/').collect();
    match_segments(&p, &t)
}

fn match_segments(p: &[&str], t: &[&str]) -> bool {
    match p.split_first() {
        None => t.is_empty(),
        Some((&"**", rest)) => (0..=t.len()).any(|i| match_segments(rest, &t[i..])),
        Some((seg, rest)) => match t.split_first() {
            Some((head, tail)) => match_segment(seg.as_bytes(), head.as_bytes()) && match_segments(rest, tail),
            None => false,
        },
    }
}

/// `*` within a segment matches any run of characters.
fn match_segment(p: &[u8], s: &[u8]) -> bool {
    match p.split_first() {
        None => s.is_empty(),
        Some((b'*', rest)) => (0..=s.len()).any(|i| match_segment(rest, &s[i..])),
        Some((c, rest)) => s.first() == Some(c) && match_segment(rest, &s[1..]),
    }
}

#[cfg(test)]
mod tests {
    use super::matches;

    #[test]
    fn globs() {
        assert!(matches("**", "trgail/r/rollout/a0"));
        assert!(matches("trgail/*/rollout/**", "trgail/r/rollout/a0"));
        assert!(!matches("trgail/*/rollout/**", "trgail/r/policy"));
        assert!(matches("trgail/r/rollout/a*", "trgail/r/rollout/a12"));
        assert!(!matches("trgail/r/rollout/a*", "trgail/r/rollout/b1"));
        assert!(matches("trgail/**/json", "trgail/r/episodes/a0/json"));
        assert!(!matches("trgail/*", "trgail/r/policy"));
    }
}
