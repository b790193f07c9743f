//! A candump log written by the project converts cleanly with can-utils'
//! `log2asc`. CI installs can-utils (`.ci/install-deps`); elsewhere the test
//! skips with a note when `log2asc` is missing.

use drivers::can::candump::{format_log, parse_log};
use drivers::can::map::{Buttons, Layout, Message, encode};
use drivers::can::{CanBus, VirtualBus};
use std::process::Command;

/// Ten cycles of the full frame map on a logged virtual bus.
fn logged_run(layout: Layout) -> String {
    let bus = VirtualBus::new(1);
    bus.start_log("vcan0");
    let mut controller = bus.attach();
    let mut devices = bus.attach();
    for cycle in 0..10u16 {
        bus.advance_to(cycle as f64 * 1e-3);
        let c = cycle as f64 * 1e-3;
        let outgoing = [
            Message::Sync { cycle },
            Message::MasterCommand { forces: [c; 6] },
            Message::SlaveCommand {
                joints: [0.1 + c; 6],
                enable: true,
            },
        ];
        let incoming = [
            Message::MasterReading {
                legs: [0.01; 6],
                buttons: Buttons {
                    deadman: true,
                    ..Buttons::default()
                },
                seq: cycle as u8,
            },
            Message::SlaveFeedback {
                joints: [0.1; 6],
                fault: false,
            },
            Message::Wrench {
                force: [1.0, -2.0, 3.0],
                torque: [0.1, 0.0, -0.1],
                seq: cycle as u8,
                saturated: false,
            },
        ];
        for m in &outgoing {
            for f in encode(m, layout).unwrap() {
                controller.send(&f).unwrap();
            }
        }
        for m in &incoming {
            for f in encode(m, layout).unwrap() {
                devices.send(&f).unwrap();
            }
        }
    }
    format_log(&bus.take_log())
}

#[test]
fn logs_parse_back_and_convert_with_log2asc() {
    for layout in [Layout::Classic, Layout::Fd] {
        let text = logged_run(layout);
        let entries = parse_log(&text).unwrap();
        let per_cycle = match layout {
            Layout::Classic => 11,
            Layout::Fd => 6,
        };
        assert_eq!(entries.len(), 10 * per_cycle);

        let dir = std::env::temp_dir().join(format!("candump-{}-{layout:?}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let log = dir.join("run.log");
        std::fs::write(&log, &text).unwrap();
        let out = match Command::new("log2asc")
            .arg("-I")
            .arg(&log)
            .arg("vcan0")
            .output()
        {
            Ok(out) => out,
            Err(e) => {
                // CI must run this check: fail loudly there.
                assert!(
                    std::env::var_os("CI").is_none(),
                    "log2asc not available in CI: {e}"
                );
                eprintln!("note: log2asc not installed ({e}); skipping the can-utils check");
                return;
            }
        };
        assert!(
            out.status.success(),
            "log2asc failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let asc = String::from_utf8_lossy(&out.stdout);
        // One ASC line per frame, after the header.
        let frame_lines = asc.lines().filter(|l| l.contains(" Rx ")).count();
        assert_eq!(frame_lines, entries.len(), "{asc}");
        if layout == Layout::Fd {
            assert!(asc.contains("CANFD"), "{asc}");
        }
    }
}
