//! Faults injected into the simulated rig's drivers and devices: what a
//! broken cable, a bad node or a failing sensor does to the frames and the
//! readings, applied where the real fault would be (the bus, a device node),
//! never in the supervisors that must react to it.
//!
//! - [`Corruption`]: how the virtual bus damages a frame (set with a rate in
//!   [`crate::can::Faults`]);
//! - [`NodeFaults`]: what the simulated devices' bus nodes do wrong
//!   ([`crate::can::SimCanDevices::faults`]): a stuck or spiking wrist
//!   sensor, the deadman read as released, a slave joint pushed past its
//!   limit. (A panicking driver is the controller's: `machines`' faults.)
//!
//! Device silence is [`crate::sim::SimFaults`]; loss, delay and jitter are
//! [`crate::can::Faults`].

use crate::can::bits;
use crate::can::frame::{CanFrame, FD_LENGTHS};
use crate::can::map::first_field;

/// How a corrupted frame is damaged.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Corruption {
    /// One byte short (classic) or the next shorter FD length: the
    /// receiver's length check refuses it.
    #[default]
    BadLength,
    /// The first value reads its field's reserved "no valid value" code
    /// (the most negative count), as a misbehaving node sends; the
    /// receiver's range check refuses it. A frame with no value (the sync)
    /// is cut short instead.
    BadValues,
}

impl Corruption {
    /// `frame` damaged this way.
    pub fn apply(self, frame: &CanFrame) -> CanFrame {
        let data = frame.data();
        let damaged = match self {
            Corruption::BadLength if frame.is_fd() => {
                let shorter = FD_LENGTHS
                    .iter()
                    .copied()
                    .rev()
                    .find(|&l| l < data.len())
                    .unwrap_or(0);
                CanFrame::fd(frame.id(), &data[..shorter])
            }
            Corruption::BadLength => {
                CanFrame::classic(frame.id(), &data[..data.len().saturating_sub(1)])
            }
            Corruption::BadValues => {
                let Some(field) = first_field(frame.id()) else {
                    return Corruption::BadLength.apply(frame);
                };
                let mut bytes = data.to_vec();
                if frame.is_fd() {
                    if bytes.len() >= 4 {
                        bytes[..4].copy_from_slice(&i32::MIN.to_le_bytes());
                    }
                    CanFrame::fd(frame.id(), &bytes)
                } else {
                    let width = field.classic_bits;
                    if bytes.len() * 8 >= width {
                        bits::put_signed(&mut bytes, 0, width, bits::signed_range(width).0);
                    }
                    CanFrame::classic(frame.id(), &bytes)
                }
            }
        };
        // A shorter payload of the same identifier always builds.
        damaged.unwrap_or(*frame)
    }
}

/// What the simulated devices' nodes do wrong. The default is nothing.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct NodeFaults {
    /// The wrist sensor repeats the wrench it read when it stuck (its
    /// sequence counter still runs, so it does not look silent).
    pub sensor_stuck: bool,
    /// Added to the wrist sensor's force along its z axis (N; 0: none).
    pub sensor_spike_n: f64,
    /// The master reports the deadman released, whatever the hand does.
    pub deadman_released: bool,
    /// The slave reports this joint just past its upper limit (the arm at
    /// its stop, as its limit switch or encoder would say).
    pub joint_past_limit: Option<usize>,
}

/// How far past its limit [`NodeFaults::joint_past_limit`] pushes a joint (rad).
pub const PAST_LIMIT_RAD: f64 = 0.01;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::can::map::{Layout, Message, decode, encode};

    fn device_frames(layout: Layout) -> Vec<CanFrame> {
        let msgs = [
            Message::MasterCommand { forces: [1.0; 6] },
            Message::SlaveCommand {
                joints: [0.1; 6],
                enable: true,
            },
            Message::MasterReading {
                legs: [0.01; 6],
                buttons: Default::default(),
                seq: 3,
            },
            Message::SlaveFeedback {
                joints: [0.1, 0.6, -2.6, 0.0, -0.5, 0.0],
                fault: false,
            },
            Message::Wrench {
                force: [1.0, -2.0, 3.0],
                torque: [0.1, 0.0, -0.1],
                seq: 9,
                saturated: false,
            },
        ];
        msgs.iter()
            .flat_map(|m| encode(m, layout).unwrap())
            .collect()
    }

    #[test]
    fn every_corrupted_device_frame_is_refused_by_the_receiver() {
        for layout in [Layout::Classic, Layout::Fd] {
            for corruption in [Corruption::BadLength, Corruption::BadValues] {
                let sync = encode(&Message::Sync { cycle: 7 }, layout).unwrap();
                for frame in device_frames(layout).into_iter().chain(sync) {
                    assert!(decode(&frame).is_ok());
                    let bad = corruption.apply(&frame);
                    assert_eq!(bad.id(), frame.id());
                    assert!(
                        decode(&bad).is_err(),
                        "{layout:?} {corruption:?} {frame:?} -> {bad:?} decoded"
                    );
                }
            }
        }
    }
}
