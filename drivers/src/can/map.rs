//! The rig's CAN frame map: identifiers, packing and scaling of every message,
//! in a classic-CAN layout and a CAN FD layout. `docs/CAN.md` documents the
//! same map for people; the tests below keep the two honest.
//!
//! One control cycle carries, after the controller's `SYNC`:
//! master readings (six leg extensions and the buttons), master actuator
//! commands, slave joint commands, slave joint feedback and the wrist wrench.
//! In the classic layout each six-value message is split over two frames
//! (`_A`: values 0-2, `_B`: values 3-5); in the FD layout each is one frame.
//!
//! Every value is quantised to a signed integer of a fixed scale; the most
//! negative integer is reserved for "no valid value". Encoding refuses a value
//! outside its field's valid range; decoding reports one (a corrupted or
//! misbehaving node) as [`DecodeError::OutOfRange`] so it can be counted.

use super::bits;
use super::frame::{CanFrame, FrameError};

/// Which frame layout a bus uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Layout {
    /// Classic CAN, 8-byte frames, 1 Mbit/s.
    Classic,
    /// CAN FD, one frame per message.
    Fd,
}

/// Standard identifiers. Lower is higher priority: the sync first, then the
/// commands, then the readings.
pub mod id {
    pub const SYNC: u32 = 0x010;
    pub const MASTER_CMD_A: u32 = 0x111;
    pub const MASTER_CMD_B: u32 = 0x112;
    pub const SLAVE_CMD_A: u32 = 0x121;
    pub const SLAVE_CMD_B: u32 = 0x122;
    pub const MASTER_A: u32 = 0x201;
    pub const MASTER_B: u32 = 0x202;
    pub const SLAVE_FB_A: u32 = 0x211;
    pub const SLAVE_FB_B: u32 = 0x212;
    pub const WRENCH_A: u32 = 0x301;
    pub const WRENCH_B: u32 = 0x302;
    pub const MASTER_CMD_FD: u32 = 0x118;
    pub const SLAVE_CMD_FD: u32 = 0x128;
    pub const MASTER_FD: u32 = 0x208;
    pub const SLAVE_FB_FD: u32 = 0x218;
    pub const WRENCH_FD: u32 = 0x308;
}

/// A quantised field: value = raw * scale, |value| <= valid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Field {
    pub name: &'static str,
    pub unit: &'static str,
    /// Bits in the classic layout (the FD layout uses 32).
    pub classic_bits: usize,
    /// Value of one count in the classic layout.
    pub classic_scale: f64,
    /// Value of one count in the FD layout.
    pub fd_scale: f64,
    /// Largest magnitude accepted (the physical range of the device).
    pub valid: f64,
}

pub const LEG: Field = Field {
    name: "master leg extension",
    unit: "m",
    classic_bits: 18,
    classic_scale: 1e-6,
    fd_scale: 1e-7,
    valid: 0.120,
};
pub const ACTUATOR_FORCE: Field = Field {
    name: "master actuator force",
    unit: "N",
    classic_bits: 16,
    classic_scale: 0.01,
    fd_scale: 1e-4,
    valid: 300.0,
};
pub const JOINT: Field = Field {
    name: "slave joint angle",
    unit: "rad",
    classic_bits: 21,
    classic_scale: 5e-6,
    fd_scale: 1e-7,
    valid: 5.0,
};
pub const FORCE: Field = Field {
    name: "wrist force",
    unit: "N",
    classic_bits: 16,
    classic_scale: 0.01,
    fd_scale: 1e-4,
    valid: 300.0,
};
pub const TORQUE: Field = Field {
    name: "wrist torque",
    unit: "N m",
    classic_bits: 16,
    classic_scale: 0.001,
    fd_scale: 1e-5,
    valid: 30.0,
};

/// The master's buttons.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Buttons {
    pub deadman: bool,
    pub trigger: bool,
    pub reindex: bool,
}

impl Buttons {
    fn bits(self) -> u32 {
        self.deadman as u32 | (self.trigger as u32) << 1 | (self.reindex as u32) << 2
    }

    fn from_bits(b: u32) -> Self {
        Buttons {
            deadman: b & 1 != 0,
            trigger: b & 2 != 0,
            reindex: b & 4 != 0,
        }
    }
}

/// One application message of the map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Message {
    /// Starts a cycle (sent by the controller).
    Sync { cycle: u16 },
    /// Master leg extensions from mid-stroke (m) and buttons.
    MasterReading {
        legs: [f64; 6],
        buttons: Buttons,
        seq: u8,
    },
    /// Master actuator forces (N).
    MasterCommand { forces: [f64; 6] },
    /// Slave joint angle set-points (rad).
    SlaveCommand { joints: [f64; 6], enable: bool },
    /// Slave measured joint angles (rad).
    SlaveFeedback { joints: [f64; 6], fault: bool },
    /// Wrist force (N) and torque (N m).
    Wrench {
        force: [f64; 3],
        torque: [f64; 3],
        seq: u8,
        saturated: bool,
    },
}

/// Why a message could not be encoded.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum EncodeError {
    #[error("{field} {index} = {value} {unit} is outside +/-{valid} {unit}")]
    OutOfRange {
        field: &'static str,
        index: usize,
        value: f64,
        valid: f64,
        unit: &'static str,
    },
    #[error(transparent)]
    Frame(#[from] FrameError),
}

/// Why a received frame was not used. Each kind is counted by the link health.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum DecodeError {
    #[error("unknown identifier {0:#05x}")]
    UnknownId(u32),
    #[error("frame {id:#05x} has {len} bytes, expected {expected}")]
    WrongLength {
        id: u32,
        len: usize,
        expected: usize,
    },
    #[error("frame {id:#05x}: {field} {index} out of range ({raw} counts)")]
    OutOfRange {
        id: u32,
        field: &'static str,
        index: usize,
        raw: i64,
    },
    #[error("frame {id:#05x} uses the {got:?} layout on a {expected:?} bus")]
    WrongLayout {
        id: u32,
        got: Layout,
        expected: Layout,
    },
}

fn scale(field: &Field, layout: Layout) -> (f64, usize) {
    match layout {
        Layout::Classic => (field.classic_scale, field.classic_bits),
        Layout::Fd => (field.fd_scale, 32),
    }
}

/// Quantise `value`, refusing values outside the field's valid range.
pub fn quantise(
    field: &Field,
    layout: Layout,
    index: usize,
    value: f64,
) -> Result<i32, EncodeError> {
    let (scale, width) = scale(field, layout);
    let (lo, hi) = bits::signed_range(width);
    let raw = (value / scale).round();
    if !value.is_finite() || value.abs() > field.valid || raw <= lo as f64 || raw > hi as f64 {
        return Err(EncodeError::OutOfRange {
            field: field.name,
            index,
            value,
            valid: field.valid,
            unit: field.unit,
        });
    }
    Ok(raw as i32)
}

/// The value of `raw` counts, or `None` for the reserved or an out-of-range value.
pub fn dequantise(field: &Field, layout: Layout, raw: i32) -> Option<f64> {
    let (scale, width) = scale(field, layout);
    let (lo, _) = bits::signed_range(width);
    let value = raw as f64 * scale;
    // One count of slack so every encodable value decodes.
    (raw != lo && value.abs() <= field.valid + scale).then_some(value)
}

/// Up to two frames: what one message encodes to.
pub type Frames = Vec<CanFrame>;

/// Encode `msg` in `layout`.
pub fn encode(msg: &Message, layout: Layout) -> Result<Frames, EncodeError> {
    match layout {
        Layout::Classic => encode_classic(msg),
        Layout::Fd => encode_fd(msg),
    }
}

fn pack3(field: &Field, values: &[f64], first: usize, data: &mut [u8]) -> Result<(), EncodeError> {
    for (k, &v) in values.iter().enumerate() {
        let raw = quantise(field, Layout::Classic, first + k, v)?;
        bits::put_signed(data, k * field.classic_bits, field.classic_bits, raw);
    }
    Ok(())
}

fn encode_classic(msg: &Message) -> Result<Frames, EncodeError> {
    let mut a = [0u8; 8];
    let mut b = [0u8; 8];
    let frames = match *msg {
        Message::Sync { cycle } => vec![CanFrame::classic(id::SYNC, &cycle.to_le_bytes())?],
        Message::MasterReading { legs, buttons, seq } => {
            pack3(&LEG, &legs[..3], 0, &mut a)?;
            pack3(&LEG, &legs[3..], 3, &mut b)?;
            bits::put(&mut a, 54, 4, buttons.bits());
            bits::put(&mut a, 58, 6, seq as u32);
            bits::put(&mut b, 58, 6, seq as u32);
            vec![
                CanFrame::classic(id::MASTER_A, &a)?,
                CanFrame::classic(id::MASTER_B, &b)?,
            ]
        }
        Message::MasterCommand { forces } => {
            pack3(&ACTUATOR_FORCE, &forces[..3], 0, &mut a)?;
            pack3(&ACTUATOR_FORCE, &forces[3..], 3, &mut b)?;
            vec![
                CanFrame::classic(id::MASTER_CMD_A, &a[..6])?,
                CanFrame::classic(id::MASTER_CMD_B, &b[..6])?,
            ]
        }
        Message::SlaveCommand { joints, enable } => {
            pack3(&JOINT, &joints[..3], 0, &mut a)?;
            pack3(&JOINT, &joints[3..], 3, &mut b)?;
            bits::put(&mut a, 63, 1, enable as u32);
            bits::put(&mut b, 63, 1, enable as u32);
            vec![
                CanFrame::classic(id::SLAVE_CMD_A, &a)?,
                CanFrame::classic(id::SLAVE_CMD_B, &b)?,
            ]
        }
        Message::SlaveFeedback { joints, fault } => {
            pack3(&JOINT, &joints[..3], 0, &mut a)?;
            pack3(&JOINT, &joints[3..], 3, &mut b)?;
            bits::put(&mut a, 63, 1, fault as u32);
            bits::put(&mut b, 63, 1, fault as u32);
            vec![
                CanFrame::classic(id::SLAVE_FB_A, &a)?,
                CanFrame::classic(id::SLAVE_FB_B, &b)?,
            ]
        }
        Message::Wrench {
            force,
            torque,
            seq,
            saturated,
        } => {
            pack3(&FORCE, &force, 0, &mut a)?;
            pack3(&TORQUE, &torque, 0, &mut b)?;
            a[6] = seq;
            a[7] = saturated as u8;
            b[6] = seq;
            vec![
                CanFrame::classic(id::WRENCH_A, &a)?,
                CanFrame::classic(id::WRENCH_B, &b)?,
            ]
        }
    };
    Ok(frames)
}

fn pack_fd(
    field: &Field,
    values: &[f64],
    first: usize,
    data: &mut Vec<u8>,
) -> Result<(), EncodeError> {
    for (k, &v) in values.iter().enumerate() {
        data.extend_from_slice(&quantise(field, Layout::Fd, first + k, v)?.to_le_bytes());
    }
    Ok(())
}

fn encode_fd(msg: &Message) -> Result<Frames, EncodeError> {
    let mut d = Vec::with_capacity(32);
    let frame_id = match *msg {
        // The sync is the same short frame on both kinds of bus.
        Message::Sync { .. } => return encode_classic(msg),
        Message::MasterReading { legs, buttons, seq } => {
            pack_fd(&LEG, &legs, 0, &mut d)?;
            d.extend_from_slice(&[buttons.bits() as u8, seq]);
            id::MASTER_FD
        }
        Message::MasterCommand { forces } => {
            pack_fd(&ACTUATOR_FORCE, &forces, 0, &mut d)?;
            id::MASTER_CMD_FD
        }
        Message::SlaveCommand { joints, enable } => {
            pack_fd(&JOINT, &joints, 0, &mut d)?;
            d.push(enable as u8);
            id::SLAVE_CMD_FD
        }
        Message::SlaveFeedback { joints, fault } => {
            pack_fd(&JOINT, &joints, 0, &mut d)?;
            d.push(fault as u8);
            id::SLAVE_FB_FD
        }
        Message::Wrench {
            force,
            torque,
            seq,
            saturated,
        } => {
            pack_fd(&FORCE, &force, 0, &mut d)?;
            pack_fd(&TORQUE, &torque, 3, &mut d)?;
            d.extend_from_slice(&[seq, saturated as u8]);
            id::WRENCH_FD
        }
    };
    Ok(vec![CanFrame::fd(frame_id, &d)?])
}

/// What one frame carries: a whole message (FD, sync) or one half (classic).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Decoded {
    Whole(Message),
    /// Values `3 * half .. 3 * half + 3` of a six-value message.
    Half(Half),
}

/// One classic frame of a two-frame message.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Half {
    pub kind: Kind,
    /// 0 for the `_A` frame, 1 for `_B`.
    pub half: u8,
    pub values: [f64; 3],
    /// Buttons (master, `_A` only), enable or fault bit, saturation bit.
    pub flags: u32,
    /// Sequence number, where the message has one.
    pub seq: u8,
}

/// The six-value messages.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Kind {
    MasterReading,
    MasterCommand,
    SlaveCommand,
    SlaveFeedback,
    Wrench,
}

impl Kind {
    pub const ALL: [Kind; 5] = [
        Kind::MasterReading,
        Kind::MasterCommand,
        Kind::SlaveCommand,
        Kind::SlaveFeedback,
        Kind::Wrench,
    ];

    /// The kind of a message (`None` for the sync).
    pub fn of(msg: &Message) -> Option<Kind> {
        Some(match msg {
            Message::Sync { .. } => return None,
            Message::MasterReading { .. } => Kind::MasterReading,
            Message::MasterCommand { .. } => Kind::MasterCommand,
            Message::SlaveCommand { .. } => Kind::SlaveCommand,
            Message::SlaveFeedback { .. } => Kind::SlaveFeedback,
            Message::Wrench { .. } => Kind::Wrench,
        })
    }
}

fn check_len(frame: &CanFrame, expected: usize) -> Result<(), DecodeError> {
    if frame.len() != expected {
        return Err(DecodeError::WrongLength {
            id: frame.id(),
            len: frame.len(),
            expected,
        });
    }
    Ok(())
}

fn field_at(
    frame: &CanFrame,
    field: &Field,
    layout: Layout,
    index: usize,
    raw: i32,
) -> Result<f64, DecodeError> {
    dequantise(field, layout, raw).ok_or(DecodeError::OutOfRange {
        id: frame.id(),
        field: field.name,
        index,
        raw: raw as i64,
    })
}

fn unpack3(frame: &CanFrame, field: &Field, first: usize) -> Result<[f64; 3], DecodeError> {
    let mut out = [0.0; 3];
    for (k, o) in out.iter_mut().enumerate() {
        let raw = bits::get_signed(frame.data(), k * field.classic_bits, field.classic_bits);
        *o = field_at(frame, field, Layout::Classic, first + k, raw)?;
    }
    Ok(out)
}

fn unpack_fd<const N: usize>(
    frame: &CanFrame,
    field: &Field,
    at: usize,
    first: usize,
) -> Result<[f64; N], DecodeError> {
    let mut out = [0.0; N];
    for (k, o) in out.iter_mut().enumerate() {
        let b = &frame.data()[at + 4 * k..at + 4 * k + 4];
        let raw = i32::from_le_bytes([b[0], b[1], b[2], b[3]]);
        *o = field_at(frame, field, Layout::Fd, first + k, raw)?;
    }
    Ok(out)
}

/// Decode one received frame.
pub fn decode(frame: &CanFrame) -> Result<Decoded, DecodeError> {
    let d = frame.data();
    let classic_half =
        |kind: Kind, half: u8, field: &Field, len: usize| -> Result<Decoded, DecodeError> {
            check_len(frame, len)?;
            if frame.is_fd() {
                return Err(DecodeError::WrongLayout {
                    id: frame.id(),
                    got: Layout::Fd,
                    expected: Layout::Classic,
                });
            }
            let values = unpack3(frame, field, 3 * half as usize)?;
            let (flags, seq) = match kind {
                Kind::MasterReading => (bits::get(d, 54, 4), bits::get(d, 58, 6) as u8),
                Kind::SlaveCommand | Kind::SlaveFeedback => (bits::get(d, 63, 1), 0),
                Kind::Wrench => (d[7] as u32, d[6]),
                Kind::MasterCommand => (0, 0),
            };
            Ok(Decoded::Half(Half {
                kind,
                half,
                values,
                flags,
                seq,
            }))
        };
    match frame.id() {
        id::SYNC => {
            check_len(frame, 2)?;
            Ok(Decoded::Whole(Message::Sync {
                cycle: u16::from_le_bytes([d[0], d[1]]),
            }))
        }
        id::MASTER_A => classic_half(Kind::MasterReading, 0, &LEG, 8),
        id::MASTER_B => classic_half(Kind::MasterReading, 1, &LEG, 8),
        id::MASTER_CMD_A => classic_half(Kind::MasterCommand, 0, &ACTUATOR_FORCE, 6),
        id::MASTER_CMD_B => classic_half(Kind::MasterCommand, 1, &ACTUATOR_FORCE, 6),
        id::SLAVE_CMD_A => classic_half(Kind::SlaveCommand, 0, &JOINT, 8),
        id::SLAVE_CMD_B => classic_half(Kind::SlaveCommand, 1, &JOINT, 8),
        id::SLAVE_FB_A => classic_half(Kind::SlaveFeedback, 0, &JOINT, 8),
        id::SLAVE_FB_B => classic_half(Kind::SlaveFeedback, 1, &JOINT, 8),
        id::WRENCH_A => classic_half(Kind::Wrench, 0, &FORCE, 8),
        id::WRENCH_B => classic_half(Kind::Wrench, 1, &TORQUE, 8),
        fd_id @ (id::MASTER_FD
        | id::MASTER_CMD_FD
        | id::SLAVE_CMD_FD
        | id::SLAVE_FB_FD
        | id::WRENCH_FD) => {
            if !frame.is_fd() {
                return Err(DecodeError::WrongLayout {
                    id: fd_id,
                    got: Layout::Classic,
                    expected: Layout::Fd,
                });
            }
            let msg = match fd_id {
                id::MASTER_FD => {
                    check_len(frame, 32)?;
                    Message::MasterReading {
                        legs: unpack_fd(frame, &LEG, 0, 0)?,
                        buttons: Buttons::from_bits(d[24] as u32),
                        seq: d[25],
                    }
                }
                id::MASTER_CMD_FD => {
                    check_len(frame, 24)?;
                    Message::MasterCommand {
                        forces: unpack_fd(frame, &ACTUATOR_FORCE, 0, 0)?,
                    }
                }
                id::SLAVE_CMD_FD => {
                    check_len(frame, 32)?;
                    Message::SlaveCommand {
                        joints: unpack_fd(frame, &JOINT, 0, 0)?,
                        enable: d[24] & 1 != 0,
                    }
                }
                id::SLAVE_FB_FD => {
                    check_len(frame, 32)?;
                    Message::SlaveFeedback {
                        joints: unpack_fd(frame, &JOINT, 0, 0)?,
                        fault: d[24] & 1 != 0,
                    }
                }
                _ => {
                    check_len(frame, 32)?;
                    Message::Wrench {
                        force: unpack_fd(frame, &FORCE, 0, 0)?,
                        torque: unpack_fd(frame, &TORQUE, 12, 3)?,
                        seq: d[24],
                        saturated: d[25] & 1 != 0,
                    }
                }
            };
            Ok(Decoded::Whole(msg))
        }
        other => Err(DecodeError::UnknownId(other)),
    }
}

/// The field of the first value a frame of identifier `id` carries (every
/// value frame starts with one, at bit 0), or `None` for the sync and
/// unknown identifiers.
pub fn first_field(id: u32) -> Option<&'static Field> {
    Some(match id {
        id::MASTER_A | id::MASTER_B | id::MASTER_FD => &LEG,
        id::MASTER_CMD_A | id::MASTER_CMD_B | id::MASTER_CMD_FD => &ACTUATOR_FORCE,
        id::SLAVE_CMD_A
        | id::SLAVE_CMD_B
        | id::SLAVE_CMD_FD
        | id::SLAVE_FB_A
        | id::SLAVE_FB_B
        | id::SLAVE_FB_FD => &JOINT,
        id::WRENCH_A | id::WRENCH_FD => &FORCE,
        id::WRENCH_B => &TORQUE,
        _ => return None,
    })
}

/// Join the two halves of a classic message (`a` is `_A`, `b` is `_B`).
/// `None` when they do not belong together (sequence numbers differ).
pub fn join(a: &Half, b: &Half) -> Option<Message> {
    if a.kind != b.kind || a.half != 0 || b.half != 1 || a.seq != b.seq {
        return None;
    }
    let six = |x: [f64; 3], y: [f64; 3]| [x[0], x[1], x[2], y[0], y[1], y[2]];
    Some(match a.kind {
        Kind::MasterReading => Message::MasterReading {
            legs: six(a.values, b.values),
            buttons: Buttons::from_bits(a.flags),
            seq: a.seq,
        },
        Kind::MasterCommand => Message::MasterCommand {
            forces: six(a.values, b.values),
        },
        Kind::SlaveCommand => Message::SlaveCommand {
            joints: six(a.values, b.values),
            enable: a.flags & 1 != 0,
        },
        Kind::SlaveFeedback => Message::SlaveFeedback {
            joints: six(a.values, b.values),
            fault: a.flags & 1 != 0,
        },
        Kind::Wrench => Message::Wrench {
            force: a.values,
            torque: b.values,
            seq: a.seq,
            saturated: a.flags & 1 != 0,
        },
    })
}

/// Which side of the rig a frame belongs to, for a rig that puts the master and
/// the slave (with its wrist sensor) on separate buses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Segment {
    Master,
    Slave,
}

/// The side of frame `id`; `None` for the sync (on every bus) and unknown ids.
pub fn segment(frame_id: u32) -> Option<Segment> {
    match frame_id {
        id::MASTER_CMD_A
        | id::MASTER_CMD_B
        | id::MASTER_A
        | id::MASTER_B
        | id::MASTER_CMD_FD
        | id::MASTER_FD => Some(Segment::Master),
        id::SLAVE_CMD_A
        | id::SLAVE_CMD_B
        | id::SLAVE_FB_A
        | id::SLAVE_FB_B
        | id::WRENCH_A
        | id::WRENCH_B
        | id::SLAVE_CMD_FD
        | id::SLAVE_FB_FD
        | id::WRENCH_FD => Some(Segment::Slave),
        _ => None,
    }
}

/// Every frame identifier of a layout's cycle, in bus priority order, with its
/// data length: what `docs/CAN.md` tabulates and the bus-load figures use.
pub fn cycle_frames(layout: Layout) -> Vec<(u32, usize)> {
    match layout {
        Layout::Classic => vec![
            (id::SYNC, 2),
            (id::MASTER_CMD_A, 6),
            (id::MASTER_CMD_B, 6),
            (id::SLAVE_CMD_A, 8),
            (id::SLAVE_CMD_B, 8),
            (id::MASTER_A, 8),
            (id::MASTER_B, 8),
            (id::SLAVE_FB_A, 8),
            (id::SLAVE_FB_B, 8),
            (id::WRENCH_A, 8),
            (id::WRENCH_B, 8),
        ],
        Layout::Fd => vec![
            (id::SYNC, 2),
            (id::MASTER_CMD_FD, 24),
            (id::SLAVE_CMD_FD, 32),
            (id::MASTER_FD, 32),
            (id::SLAVE_FB_FD, 32),
            (id::WRENCH_FD, 32),
        ],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn decode_all(frames: &[CanFrame]) -> Message {
        match frames {
            [one] => match decode(one).unwrap() {
                Decoded::Whole(m) => m,
                Decoded::Half(h) => panic!("half without its pair: {h:?}"),
            },
            [a, b] => match (decode(a).unwrap(), decode(b).unwrap()) {
                (Decoded::Half(a), Decoded::Half(b)) => join(&a, &b).expect("halves join"),
                other => panic!("{other:?}"),
            },
            _ => panic!("{} frames", frames.len()),
        }
    }

    fn close(a: &Message, b: &Message, layout: Layout) -> bool {
        let tol = |f: &Field| match layout {
            Layout::Classic => f.classic_scale / 2.0 + 1e-12,
            Layout::Fd => f.fd_scale / 2.0 + 1e-12,
        };
        let near =
            |x: &[f64], y: &[f64], f: &Field| x.iter().zip(y).all(|(p, q)| (p - q).abs() <= tol(f));
        match (a, b) {
            (Message::Sync { cycle: x }, Message::Sync { cycle: y }) => x == y,
            (
                Message::MasterReading { legs, buttons, seq },
                Message::MasterReading {
                    legs: l2,
                    buttons: b2,
                    seq: s2,
                },
            ) => near(legs, l2, &LEG) && buttons == b2 && (seq & 0x3F) == (s2 & 0x3F),
            (Message::MasterCommand { forces }, Message::MasterCommand { forces: f2 }) => {
                near(forces, f2, &ACTUATOR_FORCE)
            }
            (
                Message::SlaveCommand { joints, enable },
                Message::SlaveCommand {
                    joints: j2,
                    enable: e2,
                },
            ) => near(joints, j2, &JOINT) && enable == e2,
            (
                Message::SlaveFeedback { joints, fault },
                Message::SlaveFeedback {
                    joints: j2,
                    fault: f2,
                },
            ) => near(joints, j2, &JOINT) && fault == f2,
            (
                Message::Wrench {
                    force,
                    torque,
                    seq,
                    saturated,
                },
                Message::Wrench {
                    force: f2,
                    torque: t2,
                    seq: s2,
                    saturated: sat2,
                },
            ) => {
                near(force, f2, &FORCE)
                    && near(torque, t2, &TORQUE)
                    && seq == s2
                    && saturated == sat2
            }
            _ => false,
        }
    }

    fn within(field: &'static Field) -> impl Strategy<Value = [f64; 6]> {
        proptest::array::uniform6(-field.valid..=field.valid)
    }

    fn message() -> impl Strategy<Value = Message> {
        let buttons = (any::<bool>(), any::<bool>(), any::<bool>()).prop_map(
            |(deadman, trigger, reindex)| Buttons {
                deadman,
                trigger,
                reindex,
            },
        );
        prop_oneof![
            any::<u16>().prop_map(|cycle| Message::Sync { cycle }),
            (within(&LEG), buttons, 0u8..64)
                .prop_map(|(legs, buttons, seq)| Message::MasterReading { legs, buttons, seq }),
            within(&ACTUATOR_FORCE).prop_map(|forces| Message::MasterCommand { forces }),
            (within(&JOINT), any::<bool>())
                .prop_map(|(joints, enable)| Message::SlaveCommand { joints, enable }),
            (within(&JOINT), any::<bool>())
                .prop_map(|(joints, fault)| Message::SlaveFeedback { joints, fault }),
            (within(&FORCE), within(&TORQUE), any::<u8>(), any::<bool>()).prop_map(
                |(f, t, seq, saturated)| {
                    Message::Wrench {
                        force: [f[0], f[1], f[2]],
                        torque: [t[0], t[1], t[2]],
                        seq,
                        saturated,
                    }
                }
            ),
        ]
    }

    proptest! {
        #[test]
        fn every_message_round_trips_in_both_layouts(msg in message()) {
            for layout in [Layout::Classic, Layout::Fd] {
                let frames = encode(&msg, layout).unwrap();
                for f in &frames {
                    prop_assert_eq!(f.is_fd(), layout == Layout::Fd && !matches!(msg, Message::Sync { .. }));
                }
                let back = decode_all(&frames);
                prop_assert!(close(&msg, &back, layout), "{:?} -> {:?} ({:?})", msg, back, layout);
            }
        }

        #[test]
        fn arbitrary_frames_never_panic(id in 0u32..0x800, data in proptest::collection::vec(any::<u8>(), 0..=64), fd in any::<bool>()) {
            let frame = if fd { CanFrame::fd(id, &data) } else { CanFrame::classic(id, &data[..data.len().min(8)]) };
            let _ = decode(&frame.unwrap());
        }
    }

    #[test]
    fn out_of_range_values_are_refused_on_encode() {
        let err = encode(
            &Message::SlaveCommand {
                joints: [0.0, 0.0, 6.0, 0.0, 0.0, 0.0],
                enable: true,
            },
            Layout::Classic,
        )
        .unwrap_err();
        assert!(
            matches!(err, EncodeError::OutOfRange { index: 2, .. }),
            "{err}"
        );
        let nan = encode(
            &Message::MasterCommand {
                forces: [f64::NAN; 6],
            },
            Layout::Fd,
        );
        assert!(nan.is_err());
    }

    #[test]
    fn malformed_frames_are_reported() {
        let short = CanFrame::classic(id::SLAVE_FB_A, &[0; 5]).unwrap();
        assert_eq!(
            decode(&short),
            Err(DecodeError::WrongLength {
                id: id::SLAVE_FB_A,
                len: 5,
                expected: 8
            })
        );
        let unknown = CanFrame::classic(0x555, &[]).unwrap();
        assert_eq!(decode(&unknown), Err(DecodeError::UnknownId(0x555)));
        // The reserved most-negative count is "no valid value".
        let mut d = [0u8; 8];
        bits::put_signed(&mut d, 0, 16, i16::MIN as i32);
        let invalid = CanFrame::classic(id::WRENCH_A, &d).unwrap();
        assert!(matches!(
            decode(&invalid),
            Err(DecodeError::OutOfRange { index: 0, .. })
        ));
        // A joint beyond the physical range.
        let mut d = [0u8; 8];
        bits::put_signed(&mut d, 21, 21, 1_040_000);
        let wild = CanFrame::classic(id::SLAVE_CMD_A, &d).unwrap();
        assert!(matches!(
            decode(&wild),
            Err(DecodeError::OutOfRange { index: 1, .. })
        ));
        // An FD frame where a classic one belongs.
        let fd = CanFrame::fd(id::SLAVE_FB_A, &[0; 8]).unwrap();
        assert!(matches!(decode(&fd), Err(DecodeError::WrongLayout { .. })));
    }

    #[test]
    fn halves_with_different_sequence_numbers_do_not_join() {
        let msg = Message::Wrench {
            force: [1.0, 2.0, 3.0],
            torque: [0.1, 0.2, 0.3],
            seq: 7,
            saturated: false,
        };
        let frames = encode(&msg, Layout::Classic).unwrap();
        let Decoded::Half(a) = decode(&frames[0]).unwrap() else {
            panic!()
        };
        let Decoded::Half(mut b) = decode(&frames[1]).unwrap() else {
            panic!()
        };
        assert!(join(&a, &b).is_some());
        b.seq = 8;
        assert!(join(&a, &b).is_none());
    }

    #[test]
    fn the_cycle_table_matches_the_encoder() {
        let samples = [
            Message::Sync { cycle: 1 },
            Message::MasterCommand { forces: [0.0; 6] },
            Message::SlaveCommand {
                joints: [0.0; 6],
                enable: true,
            },
            Message::MasterReading {
                legs: [0.0; 6],
                buttons: Buttons::default(),
                seq: 0,
            },
            Message::SlaveFeedback {
                joints: [0.0; 6],
                fault: false,
            },
            Message::Wrench {
                force: [0.0; 3],
                torque: [0.0; 3],
                seq: 0,
                saturated: false,
            },
        ];
        for layout in [Layout::Classic, Layout::Fd] {
            let encoded: Vec<(u32, usize)> = samples
                .iter()
                .flat_map(|m| encode(m, layout).unwrap())
                .map(|f| (f.id(), f.len()))
                .collect();
            assert_eq!(encoded, cycle_frames(layout), "{layout:?}");
        }
    }
}
