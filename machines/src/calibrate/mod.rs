//! The calibration procedure supervisor and the `rig calibrate` command. (Being built.)
