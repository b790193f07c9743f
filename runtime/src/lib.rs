//! The event runtime the supervisors run on.
//!
//! [`machine`] is the contract generated machines implement; it needs no `std`.
//! Everything else (processes, mailboxes, timers, clocks, boards, tracing) needs
//! the `std` feature, on by default.
#![cfg_attr(not(feature = "std"), no_std)]

pub mod machine;
