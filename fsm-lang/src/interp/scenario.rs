//! Simulation scenarios written as `fsm sim` arguments:
//! `[--raise ACTION=EVENT]... [--next ACTION=EVENT]... EVENT...`.
//!
//! The `.sim` files beside the fixtures hold one scenario a line,
//! `name: ARGUMENTS`; blank lines and lines starting with `#` are skipped.
//! Names are matched as the dialog matches them (case-insensitive, `-`
//! equals `_`).

use super::Behaviour;
use crate::model::{ActionId, EventId, Machine, fold};

/// One named run: what the actions do and the external events to feed.
#[derive(Clone, Debug)]
pub struct Scenario {
    pub name: String,
    /// The arguments as written.
    pub args: String,
    pub behaviour: Behaviour,
    pub events: Vec<EventId>,
}

/// Resolve `fsm sim` arguments against `machine`; an unknown name is an error
/// naming it.
pub fn parse_args<S: AsRef<str>>(
    machine: &Machine,
    args: &[S],
) -> Result<(Behaviour, Vec<EventId>), String> {
    let mut behaviour = Behaviour::default();
    let mut events = Vec::new();
    let mut args = args.iter().map(AsRef::as_ref);
    while let Some(arg) = args.next() {
        let flag = match arg {
            "--raise" | "--next" => Some((arg, args.next())),
            _ => arg
                .strip_prefix("--raise=")
                .map(|v| ("--raise", Some(v)))
                .or_else(|| arg.strip_prefix("--next=").map(|v| ("--next", Some(v)))),
        };
        match flag {
            Some((flag, value)) => {
                let value = value.ok_or_else(|| format!("{flag} needs ACTION=EVENT"))?;
                let pair = action_event(machine, flag, value)?;
                if flag == "--raise" {
                    behaviour.raise.push(pair);
                } else {
                    behaviour.next.push(pair);
                }
            }
            None => events.push(event(machine, arg)?),
        }
    }
    Ok((behaviour, events))
}

/// Every scenario of a `.sim` text.
pub fn parse_scenarios(machine: &Machine, text: &str) -> Result<Vec<Scenario>, String> {
    let mut scenarios = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let (name, args) = line
            .split_once(':')
            .ok_or_else(|| format!("line {}: expected `name: arguments`", n + 1))?;
        let words: Vec<&str> = args.split_whitespace().collect();
        let (behaviour, events) =
            parse_args(machine, &words).map_err(|e| format!("line {}: {e}", n + 1))?;
        scenarios.push(Scenario {
            name: name.trim().to_string(),
            args: words.join(" "),
            behaviour,
            events,
        });
    }
    Ok(scenarios)
}

fn action_event(machine: &Machine, flag: &str, value: &str) -> Result<(ActionId, EventId), String> {
    let (action, ev) = value
        .split_once('=')
        .ok_or_else(|| format!("{flag} {value}: expected ACTION=EVENT"))?;
    let key = fold(action);
    let action = machine
        .actions
        .iter()
        .position(|a| a.name.key == key)
        .ok_or_else(|| format!("no action `{action}` in the dialog"))?;
    Ok((ActionId(action as u32), event(machine, ev)?))
}

fn event(machine: &Machine, name: &str) -> Result<EventId, String> {
    machine
        .find_event(name)
        .ok_or_else(|| format!("no event `{name}` in the dialog"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::interp::builder::Builder;

    fn machine() -> Machine {
        let mut b = Builder::new();
        b.state("S", None)
            .row("S", "Go-On", None, &["Do-It"])
            .row("S", "Fault", None, &[]);
        b.build()
    }

    #[test]
    fn arguments_resolve_with_name_folding() {
        let m = machine();
        let (b, events) = parse_args(
            &m,
            &[
                "--raise",
                "do_it=FAULT",
                "--next=Do-It=go_on",
                "Go-On",
                "fault",
            ],
        )
        .unwrap();
        assert_eq!(b.raise, [(ActionId(0), EventId(1))]);
        assert_eq!(b.next, [(ActionId(0), EventId(0))]);
        assert_eq!(events, [EventId(0), EventId(1)]);
    }

    #[test]
    fn unknown_names_are_errors() {
        let m = machine();
        let err = parse_args(&m, &["Nope"]).unwrap_err();
        assert!(err.contains("`Nope`"), "{err}");
        assert!(parse_args(&m, &["--raise", "Missing=Fault"]).is_err());
        assert!(parse_args(&m, &["--next"]).is_err());
        assert!(parse_args(&m, &["--next", "Do-It"]).is_err());
    }

    #[test]
    fn scenario_lines() {
        let m = machine();
        let text = "# comment\n\nfirst: Go-On\nsecond: --raise Do-It=Fault Go-On\n";
        let s = parse_scenarios(&m, text).unwrap();
        assert_eq!(s.len(), 2);
        assert_eq!(s[1].name, "second");
        assert_eq!(s[1].args, "--raise Do-It=Fault Go-On");
        assert!(parse_scenarios(&m, "no colon here").is_err());
        let err = parse_scenarios(&m, "x: Bad").unwrap_err();
        assert!(err.starts_with("line 1:"), "{err}");
    }
}
