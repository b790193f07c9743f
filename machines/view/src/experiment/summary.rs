//! The experiment's results as text: the summary a run prints, and the
//! figure the module docs quote (checked and renewed by the figures command,
//! `machines::figures`).

use super::{Condition, ExperimentConfig, ExperimentResult, FTest, run};
use std::fmt::Write as _;

/// `mean +- sd`, with `(done/trials)` when some trials hit the limit.
fn cell(c: &Condition) -> String {
    let mut s = if c.completed > 0 {
        format!("{:.1} +- {:.1}", c.mean_s, c.sd_s)
    } else {
        "-".to_string()
    };
    if c.completed < c.trials {
        let _ = write!(s, " ({}/{})", c.completed, c.trials);
    }
    s
}

/// A p-value to two significant digits (`< 0.0001` below that).
fn p_value(p: f64) -> String {
    if p < 1e-4 {
        "< 0.0001".to_string()
    } else {
        format!("= {}", float_sig(p, 2))
    }
}

fn float_sig(x: f64, digits: i32) -> String {
    let decimals = (digits - 1 - x.abs().log10().floor() as i32).max(0) as usize;
    format!("{x:.decimals$}")
}

fn f_line(name: &str, t: &FTest) -> String {
    format!(
        "  {name:<12} F({}, {}) = {:.1}, p {}",
        t.df_effect,
        t.df_error,
        t.f,
        p_value(t.p)
    )
}

impl ExperimentResult {
    /// Completion times by condition (rows: noise, columns: bandwidth), the
    /// high-noise penalty, the repeated-measures ANOVA and the completion test.
    pub fn summary_text(&self) -> String {
        let mut noises: Vec<f64> = self.conditions.iter().map(|c| c.noise_m).collect();
        noises.dedup();
        let mut bandwidths: Vec<f64> = self.conditions.iter().map(|c| c.bandwidth_hz).collect();
        bandwidths.sort_by(f64::total_cmp);
        bandwidths.dedup();
        let mut out = format!("{:<9}", "sigma");
        for (k, b) in bandwidths.iter().enumerate() {
            let head = if k == 0 {
                format!("B = {b} Hz")
            } else {
                format!("{b} Hz")
            };
            let _ = write!(out, "{head:<20}");
        }
        out = out.trim_end().to_string() + "\n";
        for &n in &noises {
            let mut line = format!("{:<9}", format!("{} mm", n * 1e3));
            for &b in &bandwidths {
                let c = self
                    .conditions
                    .iter()
                    .find(|c| c.noise_m == n && c.bandwidth_hz == b);
                let _ = write!(line, "{:<20}", c.map_or("".into(), cell));
            }
            out += line.trim_end();
            out += "\n";
        }
        if let Some(p) = &self.penalty {
            let _ = writeln!(
                out,
                "high noise at the widest bandwidth: {:.1} x the matched bandwidth, \
                 {:.1} x low noise (Welch t = {:.1})",
                p.ratio_to_matched, p.ratio_to_low_noise, p.welch_t
            );
        }
        match &self.anova {
            Some(a) => {
                let who: Vec<String> = a.subjects.iter().map(usize::to_string).collect();
                let _ = writeln!(
                    out,
                    "repeated-measures ANOVA of the times, subjects who completed every \
                     condition ({} of {}: {}):",
                    a.subjects.len(),
                    self.subjects(),
                    who.join(" ")
                );
                for line in [
                    f_line("noise", &a.noise),
                    f_line("bandwidth", &a.bandwidth),
                    f_line("interaction", &a.interaction),
                ] {
                    out += &line;
                    out += "\n";
                }
            }
            None => out += "repeated-measures ANOVA: too few subjects completed every condition\n",
        }
        let done = self.trials.iter().filter(|t| t.completed).count();
        let _ = write!(out, "completed {done} of {} trials", self.trials.len());
        match &self.completion {
            Some(q) => {
                let _ = writeln!(
                    out,
                    "; Cochran's Q({}) = {:.1}, p {}",
                    q.df,
                    q.statistic,
                    p_value(q.p)
                );
            }
            None => out += "\n",
        }
        out
    }

    fn subjects(&self) -> usize {
        self.trials.iter().map(|t| t.subject + 1).max().unwrap_or(0)
    }
}

/// What the module docs quote (the figure `experiment-6-3`): the default
/// experiment's summary, then the penalty ratio for other seeds and for
/// other confidence thresholds.
pub fn documented_results() -> String {
    let base = ExperimentConfig::default();
    let mut out = run(&base).summary_text();
    // The ratio of the means of the completed trials; how many of the
    // high-noise, wide-bandwidth trials completed says how much it rests on.
    let ratio = |config: &ExperimentConfig| {
        let r = run(config);
        let ratio = r.penalty.map_or(f64::NAN, |p| p.ratio_to_matched);
        let hi = config
            .noises_m
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        let wide = config
            .bandwidths_hz
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        let done = r
            .conditions
            .iter()
            .find(|c| c.noise_m == hi && c.bandwidth_hz == wide)
            .map_or(0, |c| c.completed);
        if ratio.is_finite() {
            format!("{ratio:.1} ({done}/{} completed)", config.subjects)
        } else {
            format!("- ({done}/{} completed)", config.subjects)
        }
    };
    let seeds: Vec<String> = [2, 3]
        .iter()
        .map(|&seed| {
            format!(
                "seed {seed}: {}",
                ratio(&ExperimentConfig {
                    seed,
                    ..base.clone()
                })
            )
        })
        .collect();
    let _ = writeln!(
        out,
        "penalty ratio to the matched bandwidth, other seeds: {}",
        seeds.join(", ")
    );
    let confidences: Vec<String> = [1.5, 2.5]
        .iter()
        .map(|&z| {
            let mut c = base.clone();
            c.operator.confidence = z;
            format!("{z} standard errors: {}", ratio(&c))
        })
        .collect();
    let _ = writeln!(
        out,
        "penalty ratio, operator confidence {} (default {})",
        confidences.join(", "),
        base.operator.confidence
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn p_values_keep_two_digits() {
        assert_eq!(p_value(0.04978), "= 0.050");
        assert_eq!(p_value(0.1769), "= 0.18");
        assert_eq!(p_value(0.00043), "= 0.00043");
        assert_eq!(p_value(2e-7), "< 0.0001");
    }
}
