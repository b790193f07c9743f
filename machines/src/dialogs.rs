//! The rig's dialogs as compiled into this binary, in one table: the same
//! files `machine!` turned into the supervisors. The soak replays traces
//! through them, the viewer draws them, and each host of several announces
//! their hashes (with the CAN frame map's), so that two hosts built from
//! different dialogs refuse each other.

/// (process, path relative to the workspace root, contents).
pub const DIALOGS: &[(&str, &str, &[u8])] = &[
    (
        "calibrate",
        "machines/fsm/calibrate.fsm",
        include_bytes!("../fsm/calibrate.fsm"),
    ),
    (
        "grabber",
        "machines/fsm/grabber.fsm",
        include_bytes!("../fsm/grabber.fsm"),
    ),
    (
        "operator",
        "machines/fsm/operator.fsm",
        include_bytes!("../fsm/operator.fsm"),
    ),
    (
        "teleop",
        "machines/fsm/teleop.fsm",
        include_bytes!("../fsm/teleop.fsm"),
    ),
    (
        "tracker",
        "machines/fsm/tracker.fsm",
        include_bytes!("../fsm/tracker.fsm"),
    ),
    (
        "view",
        "machines/fsm/view.fsm",
        include_bytes!("../fsm/view.fsm"),
    ),
    (
        "world",
        "machines/fsm/world.fsm",
        include_bytes!("../fsm/world.fsm"),
    ),
];

/// The CAN frame map compiled into the drivers (path, contents).
pub const CAN_MAP: (&str, &[u8]) = (
    "drivers/src/can/map.rs",
    include_bytes!("../../drivers/src/can/map.rs"),
);

/// The dialog of `process`: its file name (without the folder) and text.
pub fn of(process: &str) -> Option<(&'static str, &'static [u8])> {
    DIALOGS
        .iter()
        .find(|(p, _, _)| *p == process)
        .map(|(_, path, text)| (path.rsplit('/').next().unwrap_or(path), *text))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_process_of_the_wiring_has_its_dialog_here() {
        for node in crate::wiring::NODES {
            if let crate::wiring::Kind::Process { dialog } = node.kind {
                assert_eq!(of(node.name).map(|d| d.0), Some(dialog), "{}", node.name);
            }
        }
    }

    #[test]
    fn the_table_holds_the_files_every_host_must_agree_on() {
        let mut files: Vec<&str> = DIALOGS.iter().map(|d| d.1).collect();
        files.push(CAN_MAP.0);
        files.sort_unstable();
        let mut announced = hosts::RIG_FILES.to_vec();
        announced.sort_unstable();
        assert_eq!(files, announced);
    }
}
