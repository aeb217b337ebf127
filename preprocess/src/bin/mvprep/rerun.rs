//! `mvprep rerun`: an episode or samples of a dataset in Rerun.

use std::process::ExitCode;

use anyhow::Result;

use mvdata_preprocess::cli::RerunArgs;

/// `A` or `A..B` as (first, count).
pub fn parse_sample_range(text: &str) -> Result<(usize, usize)> {
    let bad = || anyhow::anyhow!("--sample {text:?}: expected K or A..B with A < B");
    match text.split_once("..") {
        None => Ok((text.parse().map_err(|_| bad())?, 1)),
        Some((a, b)) => {
            let (a, b): (usize, usize) =
                (a.parse().map_err(|_| bad())?, b.parse().map_err(|_| bad())?);
            if a < b { Ok((a, b - a)) } else { Err(bad()) }
        }
    }
}

#[cfg(feature = "rerun")]
pub fn run(a: RerunArgs) -> Result<ExitCode> {
    use mvdata_preprocess::inspect::{self, SampleRange, Sink};
    use std::path::PathBuf;
    let is_dataset = a.input.is_dir();
    let sink = if a.spawn {
        Sink::Spawn
    } else {
        let default = || {
            let stem = a
                .input
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            if is_dataset {
                PathBuf::from(format!(
                    "{stem}-{}-{}.rrd",
                    a.split,
                    a.sample.replace("..", "-")
                ))
            } else {
                PathBuf::from(format!("{stem}.rrd"))
            }
        };
        Sink::File(a.out.clone().unwrap_or_else(default))
    };
    if is_dataset {
        let (first, count) = parse_sample_range(&a.sample)?;
        let range = SampleRange {
            split: a.split.clone(),
            first,
            count,
        };
        let n = inspect::log_samples(&a.input, &range, &sink)?;
        eprintln!("{n} sample(s) of {} / {}", a.input.display(), a.split);
    } else {
        let r = inspect::log_episode(&a.input, &sink)?;
        eprintln!(
            "{}: {} steps, {} frames, {} infraction(s)",
            a.input.display(),
            r.steps,
            r.frames,
            r.infractions
        );
    }
    if let Sink::File(path) = &sink {
        println!("{}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}

#[cfg(not(feature = "rerun"))]
pub fn run(a: RerunArgs) -> Result<ExitCode> {
    parse_sample_range(&a.sample)?;
    anyhow::bail!(
        "this mvprep was built without Rerun support: build it with `cargo build --release -p mvdata-preprocess --features rerun` (scripts/run.sh does)"
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_sample_ranges() {
        assert_eq!(parse_sample_range("7").unwrap(), (7, 1));
        assert_eq!(parse_sample_range("3..10").unwrap(), (3, 7));
        for bad in ["", "x", "5..5", "6..2", "1..", "-1"] {
            assert!(parse_sample_range(bad).is_err(), "{bad:?}");
        }
    }
}
