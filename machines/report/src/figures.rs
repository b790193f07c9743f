//! Figures quoted in the docs, kept as the code computes them.
//!
//! Every table or number a README, a doc or a module's docs quotes lives in
//! a marked block: a line `<!-- figures:NAME -->`, the block's text, and a
//! line `<!-- /figures -->`. Whatever precedes the opening marker on its line
//! (nothing in Markdown, `//! ` or `/// ` in Rust docs) prefixes every line
//! of the block; it is taken off when read and put back when written, so a
//! block in a module's docs holds the same text as one in a README. In
//! Markdown and in rustdoc the markers are HTML comments: they do not show.
//!
//! A [`Figure`] names a block and the function that writes its text.
//! [`run`] finds every block under a folder and checks it against its
//! figure ([`Mode::Check`]: the stale ones are listed), or rewrites it
//! ([`Mode::Update`]). Figures compare as text, so a figure is checked to the
//! digits its generator prints. Each figure has a [`Cost`]: cheap ones are
//! always checked; slow ones (long studies) only when asked; measured ones
//! (timings, which no two runs repeat) are rewritten when asked and never
//! compared, their text saying which command measured them.
//!
//! ```
//! use report::figures::{Figure, blocks, replace};
//!
//! let doc = "intro\n<!-- figures:answer -->\nold\n<!-- /figures -->\n";
//! let figure = Figure::cheap("answer", "the answer", || Ok(format!("{}\n", 6 * 7)));
//! assert_eq!(blocks(doc).unwrap()[0].content, "old\n");
//! let new = replace(doc, "answer", &figure.generate().unwrap()).unwrap();
//! assert_eq!(new, "intro\n<!-- figures:answer -->\n42\n<!-- /figures -->\n");
//! ```

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::ops::Range;
use std::path::{Path, PathBuf};

const OPEN: &str = "<!-- figures:";
const OPEN_END: &str = "-->";
const CLOSE: &str = "<!-- /figures -->";

/// How expensive a figure is to regenerate, and whether it repeats.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cost {
    /// Deterministic and quick: always checked.
    Cheap,
    /// Deterministic but long (a study, a long simulation): checked and
    /// rewritten only with [`Options::slow`].
    Slow,
    /// A timing: rewritten only with [`Options::slow`], never compared.
    Measured,
}

type Generate = Box<dyn Fn() -> Result<String, String> + Send + Sync>;

/// A quoted figure: the block name, what computes it, and how.
pub struct Figure {
    /// The `NAME` of `<!-- figures:NAME -->`.
    pub name: &'static str,
    /// What produces it, for messages: a function or a command.
    pub source: String,
    pub cost: Cost,
    /// A measured figure's first line, which names its command.
    header: Option<String>,
    generate: Generate,
}

impl Figure {
    /// A figure that is quick to compute and the same on every run.
    pub fn cheap(
        name: &'static str,
        source: impl Into<String>,
        generate: impl Fn() -> Result<String, String> + Send + Sync + 'static,
    ) -> Figure {
        Figure {
            name,
            source: source.into(),
            cost: Cost::Cheap,
            header: None,
            generate: Box::new(generate),
        }
    }

    /// A deterministic figure too long to compute in every test run.
    pub fn slow(
        name: &'static str,
        source: impl Into<String>,
        generate: impl Fn() -> Result<String, String> + Send + Sync + 'static,
    ) -> Figure {
        Figure {
            cost: Cost::Slow,
            ..Figure::cheap(name, source, generate)
        }
    }

    /// A timing printed by `command` (a program and its arguments) run in
    /// `dir`: its standard output, in a text block after a line naming the
    /// command.
    pub fn measured(name: &'static str, dir: impl Into<PathBuf>, command: &[&str]) -> Figure {
        let dir = dir.into();
        let command: Vec<String> = command.iter().map(|s| s.to_string()).collect();
        let shown = command.join(" ");
        Figure {
            name,
            source: format!("`{shown}`"),
            cost: Cost::Measured,
            header: Some(measured_header(&shown)),
            generate: Box::new(move || {
                let (program, args) = command.split_first().ok_or("no command")?;
                let out = std::process::Command::new(program)
                    .args(args)
                    .current_dir(&dir)
                    .stderr(std::process::Stdio::inherit())
                    .output()
                    .map_err(|e| format!("cannot run `{shown}`: {e}"))?;
                if !out.status.success() {
                    return Err(format!("`{shown}` failed: {}", out.status));
                }
                let text = String::from_utf8_lossy(&out.stdout);
                Ok(measured_text(&shown, &text))
            }),
        }
    }

    /// The block's text, as the docs should quote it.
    pub fn generate(&self) -> Result<String, String> {
        (self.generate)().map(|mut s| {
            if !s.ends_with('\n') {
                s.push('\n');
            }
            s
        })
    }
}

/// The first line of a measured block: the command that measured it.
fn measured_header(command: &str) -> String {
    format!(
        "Measured by `{command}` (a timing: `--update --slow` reruns it, `--check` does \
         not compare it):\n"
    )
}

/// The text of a measured block: the command, then what it printed.
fn measured_text(command: &str, printed: &str) -> String {
    format!(
        "{}\n```text\n{}\n```\n",
        measured_header(command),
        printed.trim_end()
    )
}

/// One marked block in a file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Block {
    pub name: String,
    /// The line of the opening marker, from 1.
    pub line: usize,
    /// What precedes the markers on their lines (`//! ` in Rust docs).
    pub prefix: String,
    /// The text between the markers, without the prefix.
    pub content: String,
    /// Byte range of the lines between the markers.
    range: Range<usize>,
}

/// A marker that does not pair up, or a block without a name.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("line {line}: {message}")]
pub struct MarkerError {
    pub line: usize,
    pub message: String,
}

/// A line's prefix, when the line is `PREFIX<marker>`: nothing, blanks, or
/// the start of a Rust comment. Elsewhere (inside a sentence, in code) a
/// marker is only text.
fn marker_prefix<'a>(line: &'a str, marker: &str) -> Option<&'a str> {
    let at = line.find(marker)?;
    let prefix = &line[..at];
    let rest = prefix.trim_start();
    let comment = rest.is_empty()
        || ["//!", "///", "//"]
            .iter()
            .any(|c| rest.strip_prefix(c).is_some_and(|r| r.trim().is_empty()));
    comment.then_some(prefix)
}

/// The opening marker's name, when `line` is one.
fn opening(line: &str) -> Option<(&str, &str)> {
    let prefix = marker_prefix(line, OPEN)?;
    let rest = line[prefix.len() + OPEN.len()..].trim_end();
    let name = rest.strip_suffix(OPEN_END)?.trim();
    Some((prefix, name))
}

/// Every marked block of `text`, in order.
pub fn blocks(text: &str) -> Result<Vec<Block>, MarkerError> {
    let mut out = Vec::new();
    let mut open: Option<(String, usize, String, usize)> = None;
    let mut offset = 0;
    for (i, line) in text.split_inclusive('\n').enumerate() {
        let n = i + 1;
        let bare = line.trim_end_matches(['\n', '\r']);
        let start = offset;
        offset += line.len();
        if let Some(prefix) = marker_prefix(bare, CLOSE).filter(|p| bare[p.len()..].trim() == CLOSE)
        {
            let Some((name, line, prefix_open, from)) = open.take() else {
                return Err(MarkerError {
                    line: n,
                    message: "`<!-- /figures -->` closes no block".into(),
                });
            };
            if prefix.trim_end() != prefix_open.trim_end() {
                return Err(MarkerError {
                    line: n,
                    message: format!(
                        "the block `{name}` (line {line}) closes with another prefix \
                         (`{prefix}` after `{prefix_open}`)"
                    ),
                });
            }
            let content = strip(&text[from..start], &prefix_open);
            out.push(Block {
                name,
                line,
                prefix: prefix_open,
                content,
                range: from..start,
            });
        } else if let Some((prefix, name)) = opening(bare) {
            if let Some((other, line, ..)) = &open {
                return Err(MarkerError {
                    line: n,
                    message: format!("a block opens inside the block `{other}` (line {line})"),
                });
            }
            if name.is_empty() || name.contains(char::is_whitespace) {
                return Err(MarkerError {
                    line: n,
                    message: format!("`{name}` is not a block name (one word)"),
                });
            }
            open = Some((name.to_string(), n, prefix.to_string(), offset));
        }
    }
    match open {
        Some((name, line, ..)) => Err(MarkerError {
            line,
            message: format!("the block `{name}` is never closed (`<!-- /figures -->`)"),
        }),
        None => Ok(out),
    }
}

/// The block's lines without their prefix.
fn strip(lines: &str, prefix: &str) -> String {
    lines
        .split_inclusive('\n')
        .map(|l| {
            l.strip_prefix(prefix)
                .or_else(|| l.strip_prefix(prefix.trim_end()))
                .unwrap_or(l)
        })
        .collect()
}

/// `content` with the prefix on every line (a blank line gets the prefix
/// without its trailing blanks).
fn prefixed(content: &str, prefix: &str) -> String {
    content
        .lines()
        .map(|l| {
            if l.is_empty() {
                format!("{}\n", prefix.trim_end())
            } else {
                format!("{prefix}{l}\n")
            }
        })
        .collect()
}

/// `text` with every block named `name` holding `content`.
pub fn replace(text: &str, name: &str, content: &str) -> Result<String, MarkerError> {
    let mut out = String::with_capacity(text.len() + content.len());
    let mut at = 0;
    for b in blocks(text)?.into_iter().filter(|b| b.name == name) {
        out += &text[at..b.range.start];
        out += &prefixed(content, &b.prefix);
        at = b.range.end;
    }
    out += &text[at..];
    Ok(out)
}

/// Check or rewrite.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    Check,
    Update,
}

/// What [`run`] does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Options {
    pub mode: Mode,
    /// Also the [`Cost::Slow`] figures, and with [`Mode::Update`] the
    /// [`Cost::Measured`] ones.
    pub slow: bool,
}

/// A block that is not what its figure computes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Stale {
    pub file: PathBuf,
    pub line: usize,
    pub name: String,
    pub quoted: String,
    pub computed: String,
    /// Rewritten by this run.
    pub rewritten: bool,
}

/// What a run found and did.
#[derive(Debug, Default)]
pub struct Outcome {
    /// Blocks compared (or rewritten) and found current, by file and name.
    pub current: Vec<(PathBuf, String)>,
    /// Blocks that differ (with [`Mode::Update`]: the ones rewritten).
    pub stale: Vec<Stale>,
    /// Blocks left alone: slow or measured, and not asked for.
    pub skipped: Vec<(PathBuf, String, Cost)>,
}

impl Outcome {
    /// A readable account: one line per stale block with the first line
    /// that differs, then the counts.
    pub fn summary(&self) -> String {
        let mut s = String::new();
        for st in &self.stale {
            let (q, c) = first_difference(&st.quoted, &st.computed);
            let verb = if st.rewritten { "updated" } else { "stale" };
            let _ = writeln!(
                s,
                "{}:{}: `{}` {verb}\n    quoted:   {q}\n    computed: {c}",
                st.file.display(),
                st.line,
                st.name,
            );
        }
        let rewritten = self.stale.iter().filter(|s| s.rewritten).count();
        let _ = writeln!(
            s,
            "{} current, {} updated, {} stale, {} not regenerated (slow or measured; --slow)",
            self.current.len(),
            rewritten,
            self.stale.len() - rewritten,
            self.skipped.len()
        );
        s
    }
}

/// The first line where `a` and `b` differ.
fn first_difference<'a>(a: &'a str, b: &'a str) -> (&'a str, &'a str) {
    let mut la = a.lines();
    let mut lb = b.lines();
    loop {
        match (la.next(), lb.next()) {
            (Some(x), Some(y)) if x == y => continue,
            (x, y) => return (x.unwrap_or("(end)"), y.unwrap_or("(end)")),
        }
    }
}

/// Why a run could not be made.
#[derive(Debug, thiserror::Error)]
pub enum FiguresError {
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{}:{}", path.display(), source)]
    Marker { path: PathBuf, source: MarkerError },
    #[error("{}:{line}: no figure is named `{name}` (known: {known})", path.display())]
    Unknown {
        path: PathBuf,
        line: usize,
        name: String,
        known: String,
    },
    #[error("figure `{name}` ({by}) is quoted nowhere under {}", root.display())]
    Unquoted {
        name: String,
        by: String,
        root: PathBuf,
    },
    #[error("figure `{name}` is registered twice")]
    Duplicate { name: String },
    #[error("figure `{name}` ({by}): {message}")]
    Generate {
        name: String,
        by: String,
        message: String,
    },
}

/// Folders never searched for blocks: builds, fuzzing corpora, dotfiles.
fn skipped_dir(name: &str) -> bool {
    name.starts_with('.') || matches!(name, "target" | "corpus" | "artifacts" | "node_modules")
}

/// Every Markdown and Rust file under `root` (sorted), where blocks live.
pub fn doc_files(root: &Path) -> Result<Vec<PathBuf>, FiguresError> {
    let mut out = Vec::new();
    let mut dirs = vec![root.to_path_buf()];
    while let Some(dir) = dirs.pop() {
        let entries = std::fs::read_dir(&dir).map_err(|source| FiguresError::Io {
            path: dir.clone(),
            source,
        })?;
        for entry in entries {
            let entry = entry.map_err(|source| FiguresError::Io {
                path: dir.clone(),
                source,
            })?;
            let path = entry.path();
            let name = entry.file_name().to_string_lossy().into_owned();
            let Ok(kind) = entry.file_type() else {
                continue;
            };
            if kind.is_dir() {
                if !skipped_dir(&name) {
                    dirs.push(path);
                }
            } else if kind.is_file() && (name.ends_with(".md") || name.ends_with(".rs")) {
                out.push(path);
            }
        }
    }
    out.sort();
    Ok(out)
}

/// Check or rewrite every block in the Markdown and Rust files under
/// `root` against `figures`. A block naming no figure, a figure quoted
/// nowhere, a marker that does not pair up, and a generator that fails are
/// errors; stale blocks are the [`Outcome`]'s (with [`Mode::Update`], they
/// are rewritten).
pub fn run(figures: &[Figure], root: &Path, options: Options) -> Result<Outcome, FiguresError> {
    let mut by_name: BTreeMap<&str, &Figure> = BTreeMap::new();
    for f in figures {
        if by_name.insert(f.name, f).is_some() {
            return Err(FiguresError::Duplicate {
                name: f.name.into(),
            });
        }
    }
    let known = by_name.keys().copied().collect::<Vec<_>>().join(", ");
    let mut computed: BTreeMap<&str, String> = BTreeMap::new();
    let mut quoted: BTreeMap<&str, usize> = BTreeMap::new();
    let mut outcome = Outcome::default();
    for path in doc_files(root)? {
        let text = std::fs::read_to_string(&path).map_err(|source| FiguresError::Io {
            path: path.clone(),
            source,
        })?;
        let found = blocks(&text).map_err(|source| FiguresError::Marker {
            path: path.clone(),
            source,
        })?;
        let mut updated = text.clone();
        let rel = path.strip_prefix(root).unwrap_or(&path).to_path_buf();
        for b in found {
            let Some(&figure) = by_name.get(b.name.as_str()) else {
                return Err(FiguresError::Unknown {
                    path: rel,
                    line: b.line,
                    name: b.name,
                    known,
                });
            };
            *quoted.entry(figure.name).or_default() += 1;
            let wanted = match figure.cost {
                Cost::Cheap => true,
                Cost::Slow => options.slow,
                Cost::Measured => options.slow && options.mode == Mode::Update,
            };
            if !wanted {
                // A timing is not compared, but it must say what measured it.
                if let Some(header) = &figure.header
                    && !b.content.starts_with(header.as_str())
                {
                    outcome.stale.push(Stale {
                        file: rel.clone(),
                        line: b.line,
                        name: b.name,
                        quoted: b.content,
                        computed: header.clone(),
                        rewritten: false,
                    });
                } else {
                    outcome.skipped.push((rel.clone(), b.name, figure.cost));
                }
                continue;
            }
            if !computed.contains_key(figure.name) {
                let text = figure
                    .generate()
                    .map_err(|message| FiguresError::Generate {
                        name: figure.name.into(),
                        by: figure.source.clone(),
                        message,
                    })?;
                computed.insert(figure.name, text);
            }
            let want = &computed[figure.name];
            if *want == b.content {
                outcome.current.push((rel.clone(), b.name));
            } else {
                if options.mode == Mode::Update {
                    updated = replace(&updated, &b.name, want).map_err(|source| {
                        FiguresError::Marker {
                            path: rel.clone(),
                            source,
                        }
                    })?;
                }
                outcome.stale.push(Stale {
                    file: rel.clone(),
                    line: b.line,
                    name: b.name,
                    quoted: b.content,
                    computed: want.clone(),
                    rewritten: options.mode == Mode::Update,
                });
            }
        }
        if updated != text {
            std::fs::write(&path, &updated).map_err(|source| FiguresError::Io {
                path: path.clone(),
                source,
            })?;
        }
    }
    if let Some(f) = figures.iter().find(|f| !quoted.contains_key(f.name)) {
        return Err(FiguresError::Unquoted {
            name: f.name.into(),
            by: f.source.clone(),
            root: root.to_path_buf(),
        });
    }
    Ok(outcome)
}

/// The figures command's arguments: `--check` (the default) or `--update`,
/// and `--slow`.
pub fn parse_args(args: impl IntoIterator<Item = String>) -> Result<Options, String> {
    let mut options = Options {
        mode: Mode::Check,
        slow: false,
    };
    for a in args {
        match a.as_str() {
            "--check" => options.mode = Mode::Check,
            "--update" => options.mode = Mode::Update,
            "--slow" => options.slow = true,
            other => {
                return Err(format!(
                    "unknown argument `{other}`; usage: figures [--check | --update] [--slow]"
                ));
            }
        }
    }
    Ok(options)
}

#[cfg(test)]
mod tests;
