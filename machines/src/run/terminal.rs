//! A run's progress on stderr: an indicatif bar on a terminal, a plain
//! line every few seconds of wall time otherwise (logs and pipes get no
//! carriage returns), nothing when quiet.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::time::{Duration, Instant};

/// How often the plain form writes a line.
pub const LINE_EVERY: Duration = Duration::from_secs(3);

/// Where the progress goes.
pub enum RunProgress {
    Bar(ProgressBar),
    Lines {
        len: u64,
        unit: &'static str,
        last: Option<Instant>,
        pos: u64,
        message: String,
    },
    Quiet,
}

impl RunProgress {
    /// Progress over `len` steps of `unit` (shown with the position): a bar
    /// when stderr is a terminal, lines otherwise.
    pub fn new(len: u64, unit: &'static str) -> Self {
        if std::io::stderr().is_terminal() {
            Self::bar(len, unit)
        } else {
            Self::lines(len, unit)
        }
    }

    /// The terminal form.
    pub fn bar(len: u64, unit: &'static str) -> Self {
        let bar = ProgressBar::new(len);
        let template = format!("{{bar:30}} {{pos}}/{{len}} {unit} {{msg}}");
        if let Ok(style) = ProgressStyle::with_template(&template) {
            bar.set_style(style);
        }
        RunProgress::Bar(bar)
    }

    /// The log form.
    pub fn lines(len: u64, unit: &'static str) -> Self {
        RunProgress::Lines {
            len,
            unit,
            last: None,
            pos: 0,
            message: String::new(),
        }
    }

    /// At `pos` of the run, with `message` (the supervisors' states, say).
    pub fn set(&mut self, pos: u64, message: impl FnOnce() -> String) {
        match self {
            RunProgress::Bar(bar) => {
                bar.set_position(pos);
                bar.set_message(message());
            }
            RunProgress::Lines {
                len,
                unit,
                last,
                pos: at,
                message: shown,
            } => {
                *at = pos;
                if last.is_none_or(|l| l.elapsed() >= LINE_EVERY) {
                    *last = Some(Instant::now());
                    *shown = message();
                    eprintln!("{}", line(pos, *len, unit, shown));
                }
            }
            RunProgress::Quiet => {}
        }
    }

    /// The run is over: the bar stays at its last position; the plain
    /// form writes its last line if it has not yet.
    pub fn finish(&mut self) {
        match self {
            RunProgress::Bar(bar) => bar.finish(),
            RunProgress::Lines {
                len,
                unit,
                pos,
                message,
                ..
            } => eprintln!("{}", line(*pos, *len, unit, message)),
            RunProgress::Quiet => {}
        }
    }
}

/// `  1200/4700 ms [ 25%] teleop Position-Force`.
fn line(pos: u64, len: u64, unit: &str, message: &str) -> String {
    let percent = 100.0 * pos as f64 / len.max(1) as f64;
    format!("  {pos}/{len} {unit} [{percent:3.0}%] {message}")
        .trim_end()
        .to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_says_where_the_run_is() {
        assert_eq!(
            line(1200, 4800, "ms", "teleop Idle"),
            "  1200/4800 ms [ 25%] teleop Idle"
        );
        assert_eq!(line(0, 0, "steps", ""), "  0/0 steps [  0%]");
    }

    #[test]
    fn the_plain_form_writes_at_most_one_line_per_interval() {
        let mut p = RunProgress::lines(100, "ms");
        let mut asked = 0;
        for pos in 0..50 {
            p.set(pos, || {
                asked += 1;
                String::new()
            });
        }
        // The first update writes; the next ones come within LINE_EVERY.
        assert_eq!(asked, 1);
    }
}
