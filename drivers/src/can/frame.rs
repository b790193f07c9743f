//! A CAN frame as the rest of the crate sees it: an 11-bit identifier and up to
//! 8 (classic) or 64 (CAN FD) data bytes. Backends convert to and from their own
//! frame types (socketcan's, the virtual bus's log lines).

use std::fmt;

/// Largest standard (11-bit) identifier.
pub const MAX_STANDARD_ID: u32 = 0x7FF;
/// Data bytes in a classic frame, at most.
pub const MAX_CLASSIC_LEN: usize = 8;
/// Data bytes in a CAN FD frame, at most.
pub const MAX_FD_LEN: usize = 64;
/// The data lengths a CAN FD frame can have (its DLC codes 0-15).
pub const FD_LENGTHS: [usize; 16] = [0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64];

/// Why a frame could not be built.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum FrameError {
    #[error("identifier {0:#x} is not a standard 11-bit identifier")]
    BadId(u32),
    #[error("{len} data bytes do not fit a {kind} frame (at most {max})")]
    TooLong {
        len: usize,
        kind: &'static str,
        max: usize,
    },
}

/// One CAN or CAN FD data frame with a standard identifier.
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct CanFrame {
    id: u32,
    len: u8,
    fd: bool,
    data: [u8; MAX_FD_LEN],
}

impl CanFrame {
    /// A classic frame (at most 8 bytes).
    pub fn classic(id: u32, data: &[u8]) -> Result<Self, FrameError> {
        Self::build(id, data, false)
    }

    /// A CAN FD frame; the data is padded with zeros to the next valid FD length.
    pub fn fd(id: u32, data: &[u8]) -> Result<Self, FrameError> {
        Self::build(id, data, true)
    }

    fn build(id: u32, data: &[u8], fd: bool) -> Result<Self, FrameError> {
        if id > MAX_STANDARD_ID {
            return Err(FrameError::BadId(id));
        }
        let (max, kind) = if fd {
            (MAX_FD_LEN, "CAN FD")
        } else {
            (MAX_CLASSIC_LEN, "classic CAN")
        };
        if data.len() > max {
            return Err(FrameError::TooLong {
                len: data.len(),
                kind,
                max,
            });
        }
        let len = if fd {
            fd_padded_len(data.len())
        } else {
            data.len()
        };
        let mut buf = [0u8; MAX_FD_LEN];
        buf[..data.len()].copy_from_slice(data);
        Ok(CanFrame {
            id,
            len: len as u8,
            fd,
            data: buf,
        })
    }

    pub fn id(&self) -> u32 {
        self.id
    }

    pub fn data(&self) -> &[u8] {
        &self.data[..self.len as usize]
    }

    pub fn len(&self) -> usize {
        self.len as usize
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    pub fn is_fd(&self) -> bool {
        self.fd
    }
}

/// The smallest valid CAN FD length holding `len` bytes (`len` <= 64).
pub fn fd_padded_len(len: usize) -> usize {
    FD_LENGTHS
        .iter()
        .copied()
        .find(|&l| l >= len)
        .unwrap_or(MAX_FD_LEN)
}

impl fmt::Debug for CanFrame {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:03X}{}", self.id, if self.fd { "##" } else { "#" })?;
        for b in self.data() {
            write!(f, "{b:02X}")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classic_frames_hold_at_most_eight_bytes() {
        assert!(CanFrame::classic(0x123, &[1; 8]).is_ok());
        assert_eq!(
            CanFrame::classic(0x123, &[1; 9]),
            Err(FrameError::TooLong {
                len: 9,
                kind: "classic CAN",
                max: 8
            })
        );
        assert_eq!(CanFrame::classic(0x800, &[]), Err(FrameError::BadId(0x800)));
    }

    #[test]
    fn fd_frames_are_padded_to_a_valid_length() {
        let f = CanFrame::fd(0x10, &[7; 26]).unwrap();
        assert_eq!(f.len(), 32);
        assert_eq!(&f.data()[..26], &[7; 26]);
        assert!(f.data()[26..].iter().all(|&b| b == 0));
        assert_eq!(fd_padded_len(0), 0);
        assert_eq!(fd_padded_len(9), 12);
        assert_eq!(fd_padded_len(64), 64);
    }
}
