//! The evaluation's report: the per-vehicle table (episodes, failed, clean, RC, IP, DS,
//! infractions by kind) over the episodes that ran, and the failures with their messages.

use std::io::Write;

use super::worker::PolicyResult;

/// Writes the table, then one line per failed episode.
pub fn write_table(out: &mut impl Write, results: &[PolicyResult]) -> std::io::Result<()> {
    writeln!(
        out,
        "| vehicle | episodes | failed | clean | RC | IP | DS | completed | infractions |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- |"
    )?;
    for (vehicle, all) in crate::table::by_vehicle(results, |r| &r.vehicle) {
        let ran: Vec<_> = all.iter().filter_map(|r| r.summary.as_ref()).collect();
        let mean = |f: fn(&crate::episode::EpisodeSummary) -> f64| {
            if ran.is_empty() {
                "-".to_owned()
            } else {
                format!(
                    "{:.1}",
                    ran.iter().map(|e| f(e)).sum::<f64>() / ran.len() as f64
                )
            }
        };
        let ip = if ran.is_empty() {
            "-".to_owned()
        } else {
            format!(
                "{:.3}",
                ran.iter().map(|e| e.scores.infraction_penalty).sum::<f64>() / ran.len() as f64
            )
        };
        let mut infractions =
            crate::table::infraction_counts(ran.iter().flat_map(|e| &e.infractions));
        // Driving outside the lane lowers IP without an infraction event (leaderboard).
        let outside: f64 = ran.iter().map(|e| e.scores.outside_lane_pct).sum::<f64>();
        if outside > 0.0 {
            infractions.push(format!("outside lane {:.1} %", outside / ran.len() as f64));
        }
        let infractions = if infractions.is_empty() {
            "-".to_owned()
        } else {
            infractions.join(", ")
        };
        writeln!(
            out,
            "| {vehicle} | {} | {} | {} | {} | {ip} | {} | {} | {infractions} |",
            all.len(),
            all.len() - ran.len(),
            ran.iter().filter(|e| e.scores.is_clean()).count(),
            mean(|e| e.scores.route_completion),
            mean(|e| e.scores.driving_score),
            ran.iter()
                .filter(|e| e.end == Some(mvdata_sim::infractions::EpisodeEnd::Completed))
                .count(),
        )?;
    }
    let failed: Vec<&PolicyResult> = results.iter().filter(|r| r.summary.is_none()).collect();
    let clean = results
        .iter()
        .filter_map(|r| r.summary.as_ref())
        .filter(|s| s.scores.is_clean())
        .count();
    writeln!(
        out,
        "\n{clean} of {} episodes clean, {} failed (RC, IP and DS are over the episodes that ran)",
        results.len(),
        failed.len()
    )?;
    for r in failed {
        writeln!(
            out,
            "failed: {}: {}",
            r.episode,
            r.error.as_deref().unwrap_or("")
        )?;
    }
    Ok(())
}
