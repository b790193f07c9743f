//! The fault grammar of `--fault` and rig.toml's `[faults]` table.
//!
//! ```text
//! SPEC     = KIND [":" ARG {":" ARG}] ["@" TIME] ["+" TIME]
//! TIME     = NUMBER ["s" | "ms"]          (seconds when no unit)
//! ```
//!
//! `@` is when the fault starts (default 0 s), `+` how long it lasts
//! (default: to the end of the run). The kinds, and their arguments:
//!
//! | spec                      | fault                                                  |
//! |---------------------------|--------------------------------------------------------|
//! | `can-loss:RATE`           | the bus loses each frame with probability RATE         |
//! | `can-corrupt:HOW:RATE`    | each frame damaged with probability RATE; HOW is `length` or `values` |
//! | `silent:DEVICE:N`         | DEVICE (`master`, `slave`, `sensor`) sends nothing for N cycles |
//! | `sensor-stuck`            | the wrist sensor repeats its last wrench               |
//! | `sensor-spike:NEWTONS`    | NEWTONS added to the wrist sensor's z force            |
//! | `joint-limit:J`           | slave joint J (1-6) pushed past its upper limit        |
//! | `deadman-release`         | the master reads the deadman released                  |
//! | `camera-drop:CAM:RATE`    | camera CAM (1-3) drops that fraction of its frames (repeats its last) |
//! | `camera-black:CAM`        | camera CAM delivers black images                       |
//! | `peg-planted:MM`          | the cameras see the peg MM millimetres off its true place |
//! | `driver-panic`            | the controller's CAN driver panics once, in teleop's action |
//! | `mailbox-flood:N`         | the camera source posts N notices to the tracker at once |
//!
//! For example `can-loss:0.2@1.5s` (20 % loss from 1.5 s on),
//! `silent:slave:5@2s`, `sensor-spike:200@2s+10ms`. A bad spec is refused
//! with a message that names it.

use std::fmt;
use std::str::FromStr;

/// A device of the simulated rig.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Device {
    Master,
    Slave,
    Sensor,
}

/// How the bus damages a frame.
pub use drivers::faults::Corruption;

/// What goes wrong.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(rename_all = "kebab-case", tag = "kind")]
pub enum FaultKind {
    CanLoss {
        rate: f64,
    },
    CanCorrupt {
        how: Corruption,
        rate: f64,
    },
    Silent {
        device: Device,
        cycles: u32,
    },
    SensorStuck,
    SensorSpike {
        newtons: f64,
    },
    /// `joint` counts from 0 (the spec's J minus one).
    JointLimit {
        joint: usize,
    },
    DeadmanRelease,
    /// `camera` counts from 0 (the spec's CAM minus one).
    CameraDrop {
        camera: usize,
        rate: f64,
    },
    CameraBlack {
        camera: usize,
    },
    PegPlanted {
        mm: f64,
    },
    DriverPanic,
    MailboxFlood {
        events: u32,
    },
}

/// One fault: what, from when, for how long.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct FaultSpec {
    pub kind: FaultKind,
    /// Simulated time the fault starts (s).
    pub start_s: f64,
    /// How long it lasts (s); `None`: to the end of the run.
    pub duration_s: Option<f64>,
}

/// A spec that could not be read: the spec and why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SpecError {
    pub spec: String,
    pub message: String,
}

impl fmt::Display for SpecError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "fault `{}`: {}", self.spec, self.message)
    }
}

impl std::error::Error for SpecError {}

/// The kinds' names, for messages and `--help`.
pub const KINDS: &[&str] = &[
    "can-loss:RATE",
    "can-corrupt:length|values:RATE",
    "silent:master|slave|sensor:N",
    "sensor-stuck",
    "sensor-spike:NEWTONS",
    "joint-limit:J",
    "deadman-release",
    "camera-drop:CAM:RATE",
    "camera-black:CAM",
    "peg-planted:MM",
    "driver-panic",
    "mailbox-flood:N",
];

/// The cameras of the simulated rig.
pub const CAMERAS: usize = 3;

/// Longest fault start or duration accepted (s): a day of simulated time.
const MAX_TIME_S: f64 = 86_400.0;

impl FromStr for FaultSpec {
    type Err = SpecError;

    fn from_str(text: &str) -> Result<Self, SpecError> {
        parse(text)
    }
}

/// Read one spec.
pub fn parse(text: &str) -> Result<FaultSpec, SpecError> {
    let fail = |message: String| SpecError {
        spec: text.to_string(),
        message,
    };
    let spec = text.trim();
    let (head, duration) = match spec.split_once('+') {
        Some((h, d)) => (
            h,
            Some(time(d).map_err(|m| fail(format!("duration: {m}")))?),
        ),
        None => (spec, None),
    };
    let (body, start) = match head.split_once('@') {
        Some((b, t)) => (b, time(t).map_err(|m| fail(format!("start: {m}")))?),
        None => (head, 0.0),
    };
    let mut parts = body.split(':');
    let name = parts.next().unwrap_or_default().to_ascii_lowercase();
    let args: Vec<&str> = parts.collect();
    let kind = kind(&name, &args).map_err(fail)?;
    if duration == Some(0.0) {
        return Err(fail("the duration must be positive".into()));
    }
    Ok(FaultSpec {
        kind,
        start_s: start,
        duration_s: duration,
    })
}

fn kind(name: &str, args: &[&str]) -> Result<FaultKind, String> {
    let want = |n: usize, usage: &str| {
        if args.len() == n {
            Ok(())
        } else {
            Err(format!(
                "`{name}` takes {n} argument{} ({usage}), not {}",
                if n == 1 { "" } else { "s" },
                args.len()
            ))
        }
    };
    Ok(match name {
        "can-loss" => {
            want(1, "can-loss:RATE")?;
            FaultKind::CanLoss {
                rate: rate(args[0])?,
            }
        }
        "can-corrupt" => {
            want(2, "can-corrupt:length|values:RATE")?;
            let how = match args[0] {
                "length" => Corruption::BadLength,
                "values" => Corruption::BadValues,
                other => {
                    return Err(format!(
                        "corruption `{other}` is neither `length` nor `values`"
                    ));
                }
            };
            FaultKind::CanCorrupt {
                how,
                rate: rate(args[1])?,
            }
        }
        "silent" => {
            want(2, "silent:master|slave|sensor:N")?;
            let device = match args[0] {
                "master" => Device::Master,
                "slave" => Device::Slave,
                "sensor" => Device::Sensor,
                other => {
                    return Err(format!(
                        "device `{other}` is none of `master`, `slave`, `sensor`"
                    ));
                }
            };
            let cycles = count(args[1], "cycles")?;
            FaultKind::Silent { device, cycles }
        }
        "sensor-stuck" => {
            want(0, "sensor-stuck")?;
            FaultKind::SensorStuck
        }
        "sensor-spike" => {
            want(1, "sensor-spike:NEWTONS")?;
            let newtons = number(args[0])?;
            if newtons.abs() > 1e4 {
                return Err(format!("a spike of {newtons} N is beyond +/-10000 N"));
            }
            FaultKind::SensorSpike { newtons }
        }
        "joint-limit" => {
            want(1, "joint-limit:J")?;
            FaultKind::JointLimit {
                joint: index(args[0], "joint", 6)?,
            }
        }
        "deadman-release" => {
            want(0, "deadman-release")?;
            FaultKind::DeadmanRelease
        }
        "camera-drop" => {
            want(2, "camera-drop:CAM:RATE")?;
            FaultKind::CameraDrop {
                camera: index(args[0], "camera", CAMERAS)?,
                rate: rate(args[1])?,
            }
        }
        "camera-black" => {
            want(1, "camera-black:CAM")?;
            FaultKind::CameraBlack {
                camera: index(args[0], "camera", CAMERAS)?,
            }
        }
        "peg-planted" => {
            want(1, "peg-planted:MM")?;
            let mm = number(args[0])?;
            if !(0.0..=1000.0).contains(&mm) {
                return Err(format!("a planted offset of {mm} mm is outside 0-1000 mm"));
            }
            FaultKind::PegPlanted { mm }
        }
        "driver-panic" => {
            want(0, "driver-panic")?;
            FaultKind::DriverPanic
        }
        "mailbox-flood" => {
            want(1, "mailbox-flood:N")?;
            let events = count(args[0], "events")?;
            if events > 1_000_000 {
                return Err(format!("a flood of {events} events is beyond 1000000"));
            }
            FaultKind::MailboxFlood { events }
        }
        "" => return Err(format!("no fault kind; one of {}", KINDS.join(", "))),
        other => {
            return Err(format!(
                "unknown fault kind `{other}`; one of {}",
                KINDS.join(", ")
            ));
        }
    })
}

fn number(text: &str) -> Result<f64, String> {
    let v: f64 = text
        .trim()
        .parse()
        .map_err(|_| format!("`{text}` is not a number"))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("`{text}` is not a finite number"))
    }
}

fn rate(text: &str) -> Result<f64, String> {
    let r = number(text)?;
    if (0.0..=1.0).contains(&r) {
        Ok(r)
    } else {
        Err(format!("a rate must be between 0 and 1, not {r}"))
    }
}

fn count(text: &str, what: &str) -> Result<u32, String> {
    match text.trim().parse::<u32>() {
        Ok(n) if n > 0 => Ok(n),
        _ => Err(format!(
            "{what} must be a whole number from 1, not `{text}`"
        )),
    }
}

/// A 1-based index up to `n`, returned from 0.
fn index(text: &str, what: &str, n: usize) -> Result<usize, String> {
    match text.trim().parse::<usize>() {
        Ok(i) if (1..=n).contains(&i) => Ok(i - 1),
        _ => Err(format!("{what} must be 1 to {n}, not `{text}`")),
    }
}

fn time(text: &str) -> Result<f64, String> {
    let t = text.trim();
    let (digits, scale) = if let Some(ms) = t.strip_suffix("ms") {
        (ms, 1e-3)
    } else if let Some(s) = t.strip_suffix('s') {
        (s, 1.0)
    } else {
        (t, 1.0)
    };
    let v = number(digits).map_err(|_| format!("`{text}` is not a time (1.5s, 200ms)"))? * scale;
    if (0.0..=MAX_TIME_S).contains(&v) {
        Ok(v)
    } else {
        Err(format!("{v} s is outside 0 to {MAX_TIME_S} s"))
    }
}

impl fmt::Display for FaultSpec {
    /// The spec in canonical form (parses back to the same spec).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.kind {
            FaultKind::CanLoss { rate } => write!(f, "can-loss:{rate}")?,
            FaultKind::CanCorrupt { how, rate } => {
                let how = match how {
                    Corruption::BadLength => "length",
                    Corruption::BadValues => "values",
                };
                write!(f, "can-corrupt:{how}:{rate}")?
            }
            FaultKind::Silent { device, cycles } => {
                let d = match device {
                    Device::Master => "master",
                    Device::Slave => "slave",
                    Device::Sensor => "sensor",
                };
                write!(f, "silent:{d}:{cycles}")?
            }
            FaultKind::SensorStuck => write!(f, "sensor-stuck")?,
            FaultKind::SensorSpike { newtons } => write!(f, "sensor-spike:{newtons}")?,
            FaultKind::JointLimit { joint } => write!(f, "joint-limit:{}", joint + 1)?,
            FaultKind::DeadmanRelease => write!(f, "deadman-release")?,
            FaultKind::CameraDrop { camera, rate } => {
                write!(f, "camera-drop:{}:{rate}", camera + 1)?
            }
            FaultKind::CameraBlack { camera } => write!(f, "camera-black:{}", camera + 1)?,
            FaultKind::PegPlanted { mm } => write!(f, "peg-planted:{mm}")?,
            FaultKind::DriverPanic => write!(f, "driver-panic")?,
            FaultKind::MailboxFlood { events } => write!(f, "mailbox-flood:{events}")?,
        }
        write!(f, "@{}s", self.start_s)?;
        if let Some(d) = self.duration_s {
            write!(f, "+{d}s")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn the_documented_examples_parse() {
        let s = parse("can-loss:0.2@1.5s").unwrap();
        assert_eq!(s.kind, FaultKind::CanLoss { rate: 0.2 });
        assert_eq!((s.start_s, s.duration_s), (1.5, None));
        let s = parse("silent:slave:5@2s").unwrap();
        assert_eq!(
            s.kind,
            FaultKind::Silent {
                device: Device::Slave,
                cycles: 5
            }
        );
        let s = parse("sensor-spike:200@2s+10ms").unwrap();
        assert_eq!(s.kind, FaultKind::SensorSpike { newtons: 200.0 });
        assert!((s.duration_s.unwrap() - 0.01).abs() < 1e-12);
        assert_eq!(
            parse("joint-limit:3").unwrap().kind,
            FaultKind::JointLimit { joint: 2 }
        );
        assert_eq!(
            parse("can-corrupt:values:0.05@500ms").unwrap().kind,
            FaultKind::CanCorrupt {
                how: Corruption::BadValues,
                rate: 0.05
            }
        );
    }

    #[test]
    fn bad_specs_are_refused_naming_the_spec() {
        for (spec, says) in [
            ("can-loss:2", "between 0 and 1"),
            ("can-loss", "takes 1 argument"),
            ("warp-drive", "unknown fault kind `warp-drive`"),
            ("silent:arm:3", "device `arm`"),
            ("silent:slave:0", "whole number"),
            ("camera-black:4", "camera must be 1 to 3"),
            ("joint-limit:0", "joint must be 1 to 6"),
            ("can-corrupt:bits:0.1", "neither `length` nor `values`"),
            ("sensor-stuck@soon", "start"),
            ("sensor-stuck@1s+0s", "positive"),
            ("sensor-stuck@1e99", "outside"),
            ("can-loss:NaN", "not a finite number"),
            ("", "no fault kind"),
        ] {
            let e = parse(spec).unwrap_err().to_string();
            assert!(e.starts_with(&format!("fault `{spec}`: ")), "{e}");
            assert!(e.contains(says), "{spec}: {e}");
        }
    }

    proptest! {
        #[test]
        fn any_text_is_read_or_refused_without_panic(text in "\\PC{0,40}") {
            let _ = parse(&text);
        }

        #[test]
        fn canonical_specs_read_back(
            i in 0usize..12, rate in 0.0f64..=1.0, n in 1u32..1000,
            start in 0.0f64..100.0, dur in proptest::option::of(0.001f64..10.0),
        ) {
            let kind = [
                FaultKind::CanLoss { rate },
                FaultKind::CanCorrupt { how: Corruption::BadLength, rate },
                FaultKind::Silent { device: Device::Sensor, cycles: n },
                FaultKind::SensorStuck,
                FaultKind::SensorSpike { newtons: rate * 500.0 },
                FaultKind::JointLimit { joint: (n % 6) as usize },
                FaultKind::DeadmanRelease,
                FaultKind::CameraDrop { camera: (n % 3) as usize, rate },
                FaultKind::CameraBlack { camera: 1 },
                FaultKind::PegPlanted { mm: rate * 100.0 },
                FaultKind::DriverPanic,
                FaultKind::MailboxFlood { events: n },
            ][i];
            let spec = FaultSpec { kind, start_s: start, duration_s: dur };
            prop_assert_eq!(parse(&spec.to_string()).unwrap(), spec);
        }
    }
}
