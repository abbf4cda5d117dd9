//! `metrics.csv`: created with its header for a new run; for a resumed run, appended to
//! (every earlier row kept), and its rows read back as the learning curve's first points.

use super::plot::CurvePoint;
use anyhow::Context;
use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::Path;

/// The columns of `metrics.csv`, in order.
pub const CSV_HEADER: &str = "version,env_steps,wall_s,env_steps_per_s,episodes,mean_score,mean_return,\
policy_loss,value_loss,entropy,approx_kl,clipfrac,explained_variance,learning_rate,update_s,\
lag_min,lag_mean,lag_max,stale_dropped,rejected,r_task,r_il,w_il,d_mean,success_rate,disc_version,bc_nll,bc_mse,\
psi_clip_frac,d_loss,d_acc_agent,d_acc_expert,d_agent,d_expert,d_lr,d_success_rows,d_success_coverage";

/// An open `metrics.csv` and the curve points of the rows it already held.
pub struct MetricsCsv {
    /// The writer, positioned after the last row.
    pub writer: BufWriter<File>,
    /// One point per earlier row that had episodes (empty for a new file).
    pub earlier: Vec<CurvePoint>,
}

impl MetricsCsv {
    /// Opens `path`: a new file with [`CSV_HEADER`], or with `append`, the existing file if
    /// it has that header (its rows become [`Self::earlier`]). An existing file with another
    /// header (an older version's) is kept as `<path>.old` and a new one started.
    pub fn open(path: &Path, append: bool) -> anyhow::Result<MetricsCsv> {
        if append && path.exists() {
            let text = std::fs::read_to_string(path).with_context(|| format!("read {}", path.display()))?;
            if text.lines().next() == Some(CSV_HEADER) {
                let earlier = curve_points(&text);
                let mut file = OpenOptions::new()
                    .append(true)
                    .open(path)
                    .with_context(|| format!("open {} to append", path.display()))?;
                if !text.ends_with('\n') {
                    // A row cut off by a crash: end it, so the next row starts on its own line.
                    writeln!(file)?;
                }
                tracing::info!(rows = text.lines().count() - 1, "appending to {}", path.display());
                return Ok(MetricsCsv { writer: BufWriter::new(file), earlier });
            }
            let old = path.with_extension("csv.old");
            std::fs::rename(path, &old).with_context(|| format!("move {} aside", path.display()))?;
            tracing::warn!("{} has other columns: kept as {}, starting a new one", path.display(), old.display());
        }
        let mut writer = BufWriter::new(File::create(path).with_context(|| format!("create {}", path.display()))?);
        writeln!(writer, "{CSV_HEADER}")?;
        writer.flush()?;
        Ok(MetricsCsv { writer, earlier: Vec::new() })
    }
}

/// The curve points of a `metrics.csv` text: rows with episodes and a numeric score.
/// Malformed rows (a line cut off by a crash) are skipped.
fn curve_points(text: &str) -> Vec<CurvePoint> {
    let cols: Vec<&str> = CSV_HEADER.split(',').collect();
    let at = |name: &str| cols.iter().position(|c| *c == name).expect("a column of CSV_HEADER");
    let (steps, eps, score, ret, d_agent, d_expert, d_batch) = (
        at("env_steps"),
        at("episodes"),
        at("mean_score"),
        at("mean_return"),
        at("d_agent"),
        at("d_expert"),
        at("d_mean"),
    );
    let num = |v: &[&str], i: usize| v.get(i).and_then(|s| s.parse::<f64>().ok()).unwrap_or(f64::NAN);
    text.lines()
        .skip(1)
        .filter_map(|line| {
            let v: Vec<&str> = line.split(',').collect();
            if v.len() != cols.len() || v[eps].parse::<u64>().ok()? == 0 || num(&v, score).is_nan() {
                return None;
            }
            Some(CurvePoint {
                env_steps: v[steps].parse().ok()?,
                score: num(&v, score),
                ret: num(&v, ret),
                d_agent: num(&v, d_agent),
                d_expert: num(&v, d_expert),
                d_batch: num(&v, d_batch),
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(version: u64, episodes: u64, score: &str) -> String {
        let mut v = vec!["0".to_string(); CSV_HEADER.split(',').count()];
        v[0] = version.to_string();
        v[1] = (version * 1000).to_string();
        v[4] = episodes.to_string();
        v[5] = score.to_string();
        v.join(",")
    }

    fn scratch(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("trgail-metrics-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn a_resumed_run_appends_and_reads_its_earlier_points() {
        let path = scratch("append").join("metrics.csv");
        let mut csv = MetricsCsv::open(&path, false).unwrap();
        assert!(csv.earlier.is_empty());
        writeln!(csv.writer, "{}", row(1, 4, "10.5")).unwrap();
        writeln!(csv.writer, "{}", row(2, 0, "NaN")).unwrap();
        write!(csv.writer, "{}", &row(3, 4, "12.0")[..5]).unwrap(); // cut off by a crash
        drop(csv);
        let mut csv = MetricsCsv::open(&path, true).unwrap();
        assert_eq!(csv.earlier.len(), 1, "only the row with episodes and a whole line");
        assert_eq!((csv.earlier[0].env_steps, csv.earlier[0].score), (1000, 10.5));
        writeln!(csv.writer, "{}", row(4, 2, "20.0")).unwrap();
        drop(csv);
        let text = std::fs::read_to_string(&path).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], CSV_HEADER);
        assert_eq!(lines.len(), 5, "header, three earlier lines, the new row: {text}");
        assert!(lines[4].starts_with("4,4000,"));
        // Without append the file starts over.
        let csv = MetricsCsv::open(&path, false).unwrap();
        drop(csv);
        assert_eq!(std::fs::read_to_string(&path).unwrap().lines().count(), 1);
    }

    #[test]
    fn a_file_with_other_columns_is_kept_aside() {
        let path = scratch("aside").join("metrics.csv");
        std::fs::write(&path, "version,env_steps\n1,100\n").unwrap();
        let csv = MetricsCsv::open(&path, true).unwrap();
        assert!(csv.earlier.is_empty());
        assert_eq!(std::fs::read_to_string(path.with_extension("csv.old")).unwrap(), "version,env_steps\n1,100\n");
    }
}
