//! `trgail log info`: channels, counts, time span, versions of an MCAP log.

use crate::cli::LogInfoArgs;

/// Prints the summary of a log (text, or JSON with `--json`).
pub fn run(args: &LogInfoArgs) -> anyhow::Result<()> {
    let li = crate::record::info(&args.file)?;
    for w in &li.warnings {
        eprintln!("warning: {w}");
    }
    if args.json {
        return super::print_json(&li.to_json());
    }
    println!("file:      {} ({} bytes){}", args.file.display(), li.bytes, if li.truncated { " TRUNCATED" } else { "" });
    if let Some(e) = &li.read_error {
        println!("read stop: {e}");
    }
    println!("messages:  {}  (errors {})", li.messages, li.errors);
    if let (Some(a), Some(b)) = (li.start_ns, li.end_ns) {
        println!("span:      {:.3} s ({a} .. {b} ns)", (b - a) as f64 / 1e9);
    }
    println!("protocol:  {:?}", li.protocol_versions);
    let pv: Vec<_> = li.policy_versions.iter().collect();
    match (pv.first(), pv.last()) {
        (Some(a), Some(b)) => println!("policy:    {} versions, {a} .. {b}", pv.len()),
        _ => println!("policy:    none"),
    }
    println!("{:<48} {:<28} {:<26} {:>8}", "topic", "schema", "encoding", "count");
    for (t, c) in &li.channels {
        println!("{:<48} {:<28} {:<26} {:>8}", t, c.schema, c.encoding, c.count);
    }
    Ok(())
}
