//! The visual tracker supervisor and the offline `rig track` command. (Being built.)
