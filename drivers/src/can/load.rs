//! Bus load of the frame map, from worst-case frame lengths.
//!
//! Classic CAN, standard identifier, `s` data bytes, worst-case bit stuffing
//! and the 3-bit interframe space (Davis, Burns, Bril and Lukkien, "Controller
//! Area Network (CAN) schedulability analysis: refuted, revisited and revised",
//! 2007):
//!
//! ```text
//! bits(s) = 8s + 47 + floor((34 + 8s - 1) / 4)
//! ```
//!
//! CAN FD, standard identifier, bit-rate switching: the arbitration phase
//! (SOF, 11-bit identifier, RRS, IDE, FDF, res, BRS: 17 bits, worst case 4
//! stuff bits) and the tail (CRC delimiter, ACK, ACK delimiter, EOF, IFS: 13
//! bits) run at the nominal rate; the data phase (ESI, DLC, data, its dynamic
//! stuff bits, the 4-bit stuff count, a 17-bit CRC up to 16 data bytes or a
//! 21-bit CRC above, and the fixed stuff bits of the CRC field, one per four
//! bits plus one) runs at the data rate. Dynamic stuffing covers SOF to the end
//! of the data; its worst case `floor((22 + 8s - 1) / 4)` bits, less the
//! arbitration phase's 4, falls in the data phase.

use super::map::{Layout, Segment, cycle_frames, segment};

/// Bit rates of a bus.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BitRates {
    /// Arbitration (nominal) bit rate, bit/s.
    pub nominal: f64,
    /// Data-phase bit rate, bit/s (equal to `nominal` for classic CAN).
    pub data: f64,
}

impl BitRates {
    /// 1 Mbit/s classic CAN.
    pub const CLASSIC_1M: BitRates = BitRates {
        nominal: 1e6,
        data: 1e6,
    };
    /// CAN FD: 1 Mbit/s arbitration, 5 Mbit/s data.
    pub const FD_1M_5M: BitRates = BitRates {
        nominal: 1e6,
        data: 5e6,
    };
}

/// Worst-case length in bits of a classic frame with `s` data bytes.
pub fn classic_frame_bits(s: usize) -> usize {
    8 * s + 47 + (34 + 8 * s - 1) / 4
}

/// Worst-case bits of a CAN FD frame with `s` data bytes: (nominal-rate bits,
/// data-rate bits).
pub fn fd_frame_bits(s: usize) -> (usize, usize) {
    let dynamic_stuff = (22 + 8 * s - 1) / 4;
    let arbitration = 17 + 4;
    let crc: usize = if s <= 16 { 17 } else { 21 };
    let fixed_stuff = (4 + crc).div_ceil(4);
    let data = 1 + 4 + 8 * s + (dynamic_stuff - 4) + 4 + crc + fixed_stuff;
    (arbitration + 13, data)
}

/// Worst-case time on the bus of one frame, in seconds.
pub fn frame_time(s: usize, fd: bool, rates: BitRates) -> f64 {
    if fd {
        let (nominal, data) = fd_frame_bits(s);
        nominal as f64 / rates.nominal + data as f64 / rates.data
    } else {
        classic_frame_bits(s) as f64 / rates.nominal
    }
}

/// The bus time of one control cycle of `layout`, in seconds, worst case.
pub fn cycle_time(layout: Layout, rates: BitRates) -> f64 {
    cycle_frames(layout)
        .into_iter()
        .map(|(id, len)| {
            // The sync is a classic frame on either kind of bus.
            let fd = layout == Layout::Fd && id != super::map::id::SYNC;
            frame_time(len, fd, rates)
        })
        .sum()
}

/// The bus time of the part of a cycle on one side of a split bus (the sync
/// is on both).
pub fn segment_cycle_time(layout: Layout, rates: BitRates, side: Segment) -> f64 {
    cycle_frames(layout)
        .into_iter()
        .filter(|&(id, _)| {
            matches!(segment(id), Some(s) if s == side) || id == super::map::id::SYNC
        })
        .map(|(id, len)| {
            frame_time(
                len,
                layout == Layout::Fd && id != super::map::id::SYNC,
                rates,
            )
        })
        .sum()
}

/// Bus load (0..1, above 1 means it does not fit) at `rate_hz` cycles per second.
pub fn load(layout: Layout, rates: BitRates, rate_hz: f64) -> f64 {
    cycle_time(layout, rates) * rate_hz
}

/// The fastest cycle rate the map allows on one bus, in Hz (100% load).
pub fn max_rate(layout: Layout, rates: BitRates) -> f64 {
    1.0 / cycle_time(layout, rates)
}

/// The frame lengths docs/CAN.md quotes (its `can-frames` block): each kind
/// and size of frame in a cycle, worst case.
pub fn frames_table() -> String {
    let mut kinds: Vec<(bool, usize)> = [Layout::Classic, Layout::Fd]
        .into_iter()
        .flat_map(|layout| {
            cycle_frames(layout)
                .into_iter()
                .map(move |(id, len)| (layout == Layout::Fd && id != super::map::id::SYNC, len))
        })
        .collect();
    kinds.sort_unstable();
    kinds.dedup();
    let mut s = String::from(
        "| frame | data bytes | bits at the nominal rate | bits at the data rate | time at 1 / 5 Mbit/s |\n\
         | --- | --- | --- | --- | --- |\n",
    );
    for (fd, len) in kinds {
        let time_us = frame_time(len, fd, BitRates::FD_1M_5M) * 1e6;
        let (kind, nominal, data) = if fd {
            let (n, d) = fd_frame_bits(len);
            ("CAN FD", n, d.to_string())
        } else {
            ("classic", classic_frame_bits(len), "-".to_string())
        };
        s += &format!("| {kind} | {len} | {nominal} | {data} | {time_us:.1} µs |\n");
    }
    s
}

/// The bus load docs/CAN.md quotes (its `can-load` block): each layout's
/// cycle on one bus or split, the load at 1 kHz and the fastest loop.
pub fn load_table() -> String {
    let classic = BitRates::CLASSIC_1M;
    let fd = BitRates::FD_1M_5M;
    let one = cycle_time(Layout::Classic, classic);
    let master = segment_cycle_time(Layout::Classic, classic, Segment::Master);
    let slave = segment_cycle_time(Layout::Classic, classic, Segment::Slave);
    let fd_one = cycle_time(Layout::Fd, fd);
    // Classic CAN runs every bit at the nominal rate.
    let bits = |t: f64| (t * classic.nominal).round();
    let pct = |t: f64| 100.0 * t * 1000.0;
    let row = |layout: &str, bus: &str, time: String, t: f64, bold: bool| {
        let hz = (1.0 / t).floor();
        let hz = if bold {
            format!("**{hz} Hz**")
        } else {
            format!("{hz} Hz")
        };
        format!("| {layout} | {bus} | {time} | {:.1} % | {hz} |\n", pct(t))
    };
    let mut s = String::from(
        "| layout | bus | bits (or time) per cycle | load at 1 kHz | fastest loop |\n\
         | --- | --- | --- | --- | --- |\n",
    );
    s += &row(
        "classic, 1 Mbit/s",
        "one bus for everything",
        format!("{} bits = {:.3} ms", bits(one), one * 1e3),
        one,
        true,
    );
    s += &row(
        "classic, 1 Mbit/s",
        "master bus (sync, master command and readings)",
        format!("{} bits", bits(master)),
        master,
        false,
    );
    s += &row(
        "classic, 1 Mbit/s",
        "slave bus (sync, slave command, feedback, wrench)",
        format!("{} bits", bits(slave)),
        slave,
        false,
    );
    s += &row(
        "CAN FD, 1 / 5 Mbit/s",
        "one bus for everything",
        format!("{:.3} ms", fd_one * 1e3),
        fd_one,
        true,
    );
    let fits = |t: f64| {
        if t * 1000.0 <= 1.0 {
            "fits"
        } else {
            "does **not** fit"
        }
    };
    s += &format!(
        "\nSo at 1 kHz the full map {} one classic 1 Mbit/s bus; split onto two classic \
         buses, the master's side {} ({:.0} % load) and the slave's side {} ({:.0} %); \
         on CAN FD it {} one bus ({:.0} %).\n",
        fits(one),
        fits(master),
        pct(master),
        fits(slave),
        pct(slave),
        fits(fd_one),
        pct(fd_one),
    );
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classic_frame_lengths_match_the_published_worst_case() {
        // 8 data bytes: 135 bits; no data: 55 bits (Davis et al. 2007, Table).
        assert_eq!(classic_frame_bits(8), 135);
        assert_eq!(classic_frame_bits(0), 55);
        assert_eq!(classic_frame_bits(2), 75);
    }

    #[test]
    fn fd_frames_are_shorter_in_time_than_their_classic_split() {
        let two_classic = 2.0 * frame_time(8, false, BitRates::CLASSIC_1M);
        let one_fd = frame_time(32, true, BitRates::FD_1M_5M);
        assert!(one_fd < two_classic, "{one_fd} vs {two_classic}");
    }

    /// The figures docs/CAN.md states.
    #[test]
    fn bus_load_figures() {
        let classic = cycle_time(Layout::Classic, BitRates::CLASSIC_1M);
        let fd = cycle_time(Layout::Fd, BitRates::FD_1M_5M);
        let classic_bits: usize = cycle_frames(Layout::Classic)
            .iter()
            .map(|&(_, s)| classic_frame_bits(s))
            .sum();
        assert_eq!(classic_bits, 1385);
        assert!((classic - 1.385e-3).abs() < 1e-12);
        assert!((load(Layout::Classic, BitRates::CLASSIC_1M, 1000.0) - 1.385).abs() < 1e-9);
        assert_eq!(
            max_rate(Layout::Classic, BitRates::CLASSIC_1M).floor(),
            722.0
        );
        assert!((fd - 0.587e-3).abs() < 1e-9, "{fd}");
        assert_eq!(max_rate(Layout::Fd, BitRates::FD_1M_5M).floor(), 1703.0);
        // Classic on two buses: the master's and the slave's side.
        let master = segment_cycle_time(Layout::Classic, BitRates::CLASSIC_1M, Segment::Master);
        let slave = segment_cycle_time(Layout::Classic, BitRates::CLASSIC_1M, Segment::Slave);
        assert!((master - 575e-6).abs() < 1e-12, "{master}");
        assert!((slave - 885e-6).abs() < 1e-12, "{slave}");
        println!(
            "classic {:.3} ms/cycle (max {:.0} Hz), FD {:.4} ms/cycle (max {:.0} Hz, {:.1}% at 1 kHz)",
            classic * 1e3,
            1.0 / classic,
            fd * 1e3,
            1.0 / fd,
            100.0 * fd * 1000.0
        );
    }
}
