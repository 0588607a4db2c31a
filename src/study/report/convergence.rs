//! The observed orders of convergence: runs grouped by everything but the spacing, each
//! metric, the wall and the CPU time fitted against dp.

use super::format::fmt_metric;
use crate::study::spec::{Row, Study, SPACING_KEY};
use runup_diagnostics::metrics;
use std::collections::BTreeMap;

/// The observed convergence of one group of runs that differ only in the spacing.
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    /// The other knobs' values (knob → value), shared by the group.
    pub group: BTreeMap<String, String>,
    /// Short label of the group.
    pub label: String,
    /// Metric name.
    pub metric: String,
    /// (dp, error) points, by decreasing dp.
    pub points: Vec<(f64, f64)>,
    /// (dp, wall s) points, same order.
    pub wall: Vec<(f64, f64)>,
    /// err ≈ C·dpᵖ (None with fewer than 3 spacings).
    pub order: Option<metrics::OrderFit>,
    /// wall ≈ C·dp^(−q): `order` of the wall time is −q.
    pub cost: Option<metrics::OrderFit>,
    /// The same for the CPU time (less sensitive to other jobs on the machine).
    pub cpu_cost: Option<metrics::OrderFit>,
}

/// Groups the rows that differ only in the spacing and fits each metric against dp.
pub fn convergence(study: &Study, rows: &[Row]) -> Vec<Fit> {
    let mut groups: Vec<(BTreeMap<String, String>, Vec<&Row>)> = Vec::new();
    for r in rows {
        let key: BTreeMap<String, String> = r
            .spec
            .knobs
            .iter()
            .filter(|(k, _)| k.as_str() != SPACING_KEY)
            .map(|(k, v)| (k.clone(), v.clone()))
            .collect();
        match groups.iter_mut().find(|g| g.0 == key) {
            Some(g) => g.1.push(r),
            None => groups.push((key, vec![r])),
        }
    }
    let first = groups.first().map(|g| g.0.clone()).unwrap_or_default();
    let mut fits = Vec::new();
    for (key, mut members) in groups {
        members.sort_by(|a, b| b.dp.total_cmp(&a.dp));
        members.dedup_by(|a, b| a.dp == b.dp);
        if members.len() < 2 {
            continue;
        }
        let differs: Vec<String> = key
            .iter()
            .filter(|(k, v)| first.get(*k) != Some(*v))
            .map(|(k, v)| {
                format!(
                    "{}={}",
                    k.rsplit('.').next().unwrap_or(k),
                    v.trim_matches('"')
                )
            })
            .collect();
        let label = if differs.is_empty() {
            "base".to_string()
        } else {
            differs.join(" ")
        };
        let wall: Vec<(f64, f64)> = members.iter().map(|r| (r.dp, r.wall_s)).collect();
        let cpu: Vec<(f64, f64)> = members.iter().map(|r| (r.dp, r.cpu_s)).collect();
        // Self-convergence: each coarser run's series against the finest run's.
        let finest = members.last().expect("two or more");
        if !finest.series.is_empty() {
            let coarser = &members[..members.len() - 1];
            let points: Vec<(f64, f64)> = coarser
                .iter()
                .map(|r| {
                    (
                        r.dp,
                        metrics::rms_relative_error(&r.series, &finest.series).unwrap_or(f64::NAN),
                    )
                })
                .collect();
            let w: Vec<(f64, f64)> = coarser.iter().map(|r| (r.dp, r.wall_s)).collect();
            let c: Vec<(f64, f64)> = coarser.iter().map(|r| (r.dp, r.cpu_s)).collect();
            let enough = coarser.len() >= 3;
            fits.push(Fit {
                group: key.clone(),
                label: label.clone(),
                metric: format!(
                    "{} series vs finest (dp = {})",
                    study.reference.metric_names()[0],
                    fmt_metric(finest.dp)
                ),
                order: if enough {
                    metrics::convergence_order(&points)
                } else {
                    None
                },
                cost: if enough {
                    metrics::convergence_order(&w)
                } else {
                    None
                },
                cpu_cost: if enough {
                    metrics::convergence_order(&c)
                } else {
                    None
                },
                points,
                wall: w,
            });
        }
        for (m, name) in study.reference.metric_names().iter().enumerate() {
            // A metric in seconds is a value (e.g. the period), not an error: no order.
            if name.ends_with("_s") {
                continue;
            }
            let points: Vec<(f64, f64)> =
                members.iter().map(|r| (r.dp, r.metrics[m].abs())).collect();
            let enough = members.len() >= 3;
            fits.push(Fit {
                group: key.clone(),
                label: label.clone(),
                metric: name.to_string(),
                order: if enough {
                    metrics::convergence_order(&points)
                } else {
                    None
                },
                cost: if enough {
                    metrics::convergence_order(&wall)
                } else {
                    None
                },
                cpu_cost: if enough {
                    metrics::convergence_order(&cpu)
                } else {
                    None
                },
                points,
                wall: wall.clone(),
            });
        }
    }
    fits
}
