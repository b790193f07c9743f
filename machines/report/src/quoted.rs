//! A quoted figure compared with a fresh print within a tolerance: the
//! words equal, every number within a stated [`Tolerance`] (a figure
//! computed in floating point may move in its last digit between machines
//! or optimisation levels).
//!
//! The blocks themselves (markers, reading, rewriting) are
//! [`crate::figures`]'s; [`block`] reads one by name.

/// The text of the first block named `name` in `text`, `None` when there
/// is none (or the markers do not pair up).
pub fn block(text: &str, name: &str) -> Option<String> {
    crate::figures::blocks(text)
        .ok()?
        .into_iter()
        .find(|b| b.name == name)
        .map(|b| b.content)
}

/// How far a quoted number may be from the printed one: within `absolute`
/// or within `relative` times the printed value, whichever is larger.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerance {
    /// Absolute difference allowed.
    pub absolute: f64,
    /// Relative difference allowed.
    pub relative: f64,
}

impl Tolerance {
    /// Digits as printed: numbers must be equal.
    pub const EXACT: Tolerance = Tolerance {
        absolute: 0.0,
        relative: 0.0,
    };
}

/// Where a quoted block differs from a fresh print.
#[derive(Clone, Debug, PartialEq)]
pub struct Mismatch {
    /// Line of the block (1-based).
    pub line: usize,
    /// The quoted line.
    pub quoted: String,
    /// The printed line.
    pub printed: String,
    /// What differs.
    pub reason: String,
}

impl std::fmt::Display for Mismatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "line {}: {}\n  quoted:  {}\n  printed: {}",
            self.line, self.reason, self.quoted, self.printed
        )
    }
}

impl std::error::Error for Mismatch {}

/// A line split into its words and its numbers: `words[0] n[0] words[1]
/// n[1] ... words[k]`. A number is an optional sign, digits and an optional
/// fraction, not glued to a letter or an underscore (so `cam0` and `5_4`
/// are words).
fn split(line: &str) -> (Vec<&str>, Vec<f64>) {
    let b = line.as_bytes();
    let (mut words, mut numbers) = (Vec::new(), Vec::new());
    let (mut i, mut word_start) = (0, 0);
    let glued = |k: usize| b[k].is_ascii_alphabetic() || b[k] == b'_';
    while i < b.len() {
        let sign = (b[i] == b'-' || b[i] == b'+') as usize;
        let digits_at = i + sign;
        let starts = digits_at < b.len()
            && b[digits_at].is_ascii_digit()
            && (i == 0 || !(glued(i - 1) || b[i - 1].is_ascii_digit() || b[i - 1] == b'.'));
        if !starts {
            i += 1;
            continue;
        }
        let mut j = digits_at;
        while j < b.len() && b[j].is_ascii_digit() {
            j += 1;
        }
        if j + 1 < b.len() && b[j] == b'.' && b[j + 1].is_ascii_digit() {
            j += 1;
            while j < b.len() && b[j].is_ascii_digit() {
                j += 1;
            }
        }
        if j < b.len() && glued(j) {
            // `5mm` is a number, `5_4` or `2D` a word: only units after a space.
            i = j;
            continue;
        }
        if let Ok(v) = line[i..j].parse::<f64>() {
            words.push(&line[word_start..i]);
            numbers.push(v);
            word_start = j;
        }
        i = j;
    }
    words.push(&line[word_start..]);
    (words, numbers)
}

/// Check a quoted block against a fresh print: the same lines, the same
/// words (trailing spaces ignored), every number within `tolerance`. The
/// first difference is returned.
pub fn compare(quoted: &str, printed: &str, tolerance: Tolerance) -> Result<(), Mismatch> {
    let q: Vec<&str> = quoted.lines().map(str::trim_end).collect();
    let p: Vec<&str> = printed.lines().map(str::trim_end).collect();
    for k in 0..q.len().max(p.len()) {
        let (ql, pl) = (
            q.get(k).copied().unwrap_or(""),
            p.get(k).copied().unwrap_or(""),
        );
        let mismatch = |reason: String| Mismatch {
            line: k + 1,
            quoted: ql.to_string(),
            printed: pl.to_string(),
            reason,
        };
        if k >= q.len() || k >= p.len() {
            return Err(mismatch(format!(
                "the quoted block has {} lines, the print {}",
                q.len(),
                p.len()
            )));
        }
        let ((qw, qn), (pw, pn)) = (split(ql), split(pl));
        if qw != pw {
            return Err(mismatch("the words differ".into()));
        }
        for (a, b) in qn.iter().zip(&pn) {
            let allowed = tolerance.absolute.max(tolerance.relative * b.abs());
            if (a - b).abs() > allowed + 1e-12 {
                return Err(mismatch(format!(
                    "{a} quoted, {b} printed (tolerance {allowed})"
                )));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const DOC: &str = "# Title\n\nintro\n\n<!-- figures:t -->\n| a | 1.50 mm |\n| cam0 | -2 |\n<!-- /figures -->\n\nafter\n";

    #[test]
    fn the_block_is_found_by_name() {
        assert_eq!(
            block(DOC, "t").as_deref(),
            Some("| a | 1.50 mm |\n| cam0 | -2 |\n")
        );
        assert_eq!(block(DOC, "other"), None);
        assert_eq!(block("<!-- figures:t -->\nnever closed\n", "t"), None);
    }

    #[test]
    fn numbers_are_compared_within_the_tolerance_and_words_exactly() {
        let tol = Tolerance {
            absolute: 0.01,
            relative: 0.0,
        };
        assert!(compare("mean 0.074 mm, cam0\n", "mean 0.080 mm, cam0\n", tol).is_ok());
        let e = compare("mean 0.074 mm\n", "mean 0.090 mm\n", tol).unwrap_err();
        assert_eq!(e.line, 1);
        assert!(e.reason.contains("0.074 quoted"), "{e}");
        assert!(compare("mean 0.07 mm\n", "median 0.07 mm\n", tol).is_err());
        assert!(compare("a 1\n", "a 1\nb 2\n", tol).is_err());
        assert!(compare("x -3.5 y\n", "x -3.5 y  \n", Tolerance::EXACT).is_ok());
        assert!(compare("x -3.5\n", "x 3.5\n", Tolerance::EXACT).is_err());
        let rel = Tolerance {
            absolute: 0.0,
            relative: 0.1,
        };
        assert!(compare("18.0\n", "19.0\n", rel).is_ok());
        assert!(compare("0.5\n", "0.6\n", rel).is_err());
    }

    #[test]
    fn words_with_digits_are_words() {
        assert_eq!(split("cam0 5_4 2D x"), (vec!["cam0 5_4 2D x"], vec![]));
        assert_eq!(
            split("-1.5 mm, 3 Hz"),
            (vec!["", " mm, ", " Hz"], vec![-1.5, 3.0])
        );
        assert_eq!(split("1.2.3"), (vec!["", ".3"], vec![1.2]));
    }
}
