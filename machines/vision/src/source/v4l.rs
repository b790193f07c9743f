//! Video4Linux capture (cargo feature `v4l`; building it needs libclang).
//!
//! Two layouts, as in section 5.4.5 of the thesis:
//!
//! * [`V4lLayout::Devices`]: one monochrome camera per device
//!   (`/dev/video0`, `/dev/video1`, ...), formats `GREY` or `Y16 `;
//! * [`V4lLayout::RgbPlanes`]: three monochrome cameras wired into the R, G
//!   and B inputs of one colour frame grabber, formats `RGB3`, `BGR3`,
//!   `RGB4`/`BGR4`; the planes become cameras 0, 1, 2.
//!
//! Buffers are memory-mapped (`MmapStream`). A frame set takes the next
//! buffer of every device; its sequence number and timestamp are the first
//! device's (the driver's counter, so frames the driver dropped show up as
//! gaps for [`super::SequenceMonitor`]).

use super::pixels::{self, ChannelOrder};
use super::{FrameSet, FrameSource, SourceError};
use std::path::PathBuf;
use v4l::buffer::Type;
use v4l::io::mmap::Stream as MmapStream;
use v4l::io::traits::CaptureStream;
use v4l::video::Capture;
use v4l::{Device, Format, FourCC};

/// How cameras map onto devices.
#[derive(Clone, Debug, PartialEq)]
pub enum V4lLayout {
    /// One monochrome camera per device.
    Devices(Vec<PathBuf>),
    /// Three monochrome cameras in the colour planes of one device.
    RgbPlanes(PathBuf),
}

/// Capture settings.
#[derive(Clone, Debug, PartialEq)]
pub struct V4lConfig {
    pub layout: V4lLayout,
    pub width: u32,
    pub height: u32,
    /// Mapped buffers per device.
    pub buffers: u32,
}

/// The pixel formats understood.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Pixels {
    Grey,
    Y16,
    Packed { bpp: usize, order: ChannelOrder },
}

impl Pixels {
    fn from_fourcc(f: &FourCC) -> Option<Pixels> {
        match &f.repr {
            b"GREY" => Some(Pixels::Grey),
            b"Y16 " => Some(Pixels::Y16),
            b"RGB3" => Some(Pixels::Packed {
                bpp: 3,
                order: ChannelOrder::Rgb,
            }),
            b"BGR3" => Some(Pixels::Packed {
                bpp: 3,
                order: ChannelOrder::Bgr,
            }),
            b"RGB4" | b"XBGR" | b"ABGR" => Some(Pixels::Packed {
                bpp: 4,
                order: ChannelOrder::Rgb,
            }),
            b"BGR4" | b"XRGB" | b"ARGB" => Some(Pixels::Packed {
                bpp: 4,
                order: ChannelOrder::Bgr,
            }),
            _ => None,
        }
    }
}

struct Capturing {
    name: String,
    format: Format,
    pixels: Pixels,
    // Declared before the device so it is unmapped and stopped first.
    stream: MmapStream<'static>,
    _device: Device,
}

/// Frame sets from Video4Linux devices.
pub struct V4lSource {
    devices: Vec<Capturing>,
    planes: bool,
}

fn device_error(name: &str, message: impl std::fmt::Display) -> SourceError {
    SourceError::Device {
        device: name.to_string(),
        message: message.to_string(),
    }
}

fn open(path: &PathBuf, config: &V4lConfig, wanted: &[&[u8; 4]]) -> Result<Capturing, SourceError> {
    let name = path.display().to_string();
    let device =
        Device::with_path(path).map_err(|e| device_error(&name, format!("cannot open: {e}")))?;
    let mut chosen = None;
    for fourcc in wanted {
        let request = Format::new(config.width, config.height, FourCC::new(fourcc));
        // Drivers adjust what they cannot do; keep the first acceptable answer.
        if let Ok(got) = device.set_format(&request)
            && Pixels::from_fourcc(&got.fourcc).is_some_and(|p| wanted_matches(p, wanted))
        {
            chosen = Some(got);
            break;
        }
    }
    let format = match chosen {
        Some(f) => f,
        None => {
            let current = device.format().map_err(|e| device_error(&name, e))?;
            return Err(device_error(
                &name,
                format!(
                    "unsupported pixel format {} (want one of {})",
                    current.fourcc,
                    names(wanted)
                ),
            ));
        }
    };
    let pixels = Pixels::from_fourcc(&format.fourcc)
        .ok_or_else(|| device_error(&name, "unsupported format"))?;
    let stream = MmapStream::with_buffers(&device, Type::VideoCapture, config.buffers.max(2))
        .map_err(|e| device_error(&name, format!("cannot map buffers: {e}")))?;
    Ok(Capturing {
        name,
        format,
        pixels,
        stream,
        _device: device,
    })
}

fn wanted_matches(p: Pixels, wanted: &[&[u8; 4]]) -> bool {
    wanted
        .iter()
        .filter_map(|f| Pixels::from_fourcc(&FourCC::new(f)))
        .any(|w| std::mem::discriminant(&w) == std::mem::discriminant(&p))
}

fn names(wanted: &[&[u8; 4]]) -> String {
    wanted
        .iter()
        .map(|f| String::from_utf8_lossy(&f[..]).trim().to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

impl V4lSource {
    /// Open the devices and start streaming.
    pub fn open(config: &V4lConfig) -> Result<V4lSource, SourceError> {
        match &config.layout {
            V4lLayout::Devices(paths) => {
                if paths.is_empty() {
                    return Err(device_error("(none)", "no devices given"));
                }
                let devices = paths
                    .iter()
                    .map(|p| open(p, config, &[b"GREY", b"Y16 "]))
                    .collect::<Result<Vec<_>, _>>()?;
                Ok(V4lSource {
                    devices,
                    planes: false,
                })
            }
            V4lLayout::RgbPlanes(path) => {
                let dev = open(
                    path,
                    config,
                    &[b"RGB3", b"BGR3", b"RGB4", b"BGR4", b"XRGB", b"XBGR"],
                )?;
                Ok(V4lSource {
                    devices: vec![dev],
                    planes: true,
                })
            }
        }
    }
}

impl FrameSource for V4lSource {
    fn next_frame(&mut self) -> Result<Option<FrameSet>, SourceError> {
        let mut images = Vec::with_capacity(self.camera_count());
        let mut first = None;
        for d in &mut self.devices {
            let (w, h, stride) = (d.format.width, d.format.height, d.format.stride as usize);
            let (data, meta) = d
                .stream
                .next()
                .map_err(|e| device_error(&d.name, format!("capture failed: {e}")))?;
            let used = (meta.bytesused as usize).min(data.len());
            let data = if used > 0 { &data[..used] } else { data };
            let bad = |e: pixels::PixelError| device_error(&d.name, e);
            match d.pixels {
                Pixels::Grey => images.push(pixels::gray8(data, w, h, stride).map_err(bad)?),
                Pixels::Y16 => images.push(pixels::gray16le(data, w, h, stride).map_err(bad)?),
                Pixels::Packed { bpp, order } => images
                    .extend(pixels::split_planes(data, w, h, stride, bpp, order).map_err(bad)?),
            }
            if first.is_none() {
                let t = meta.timestamp.sec as f64 + meta.timestamp.usec as f64 * 1e-6;
                first = Some((meta.sequence as u64, t));
            }
        }
        let (seq, timestamp) = first.unwrap_or((0, 0.0));
        Ok(Some(FrameSet {
            seq,
            timestamp,
            images,
        }))
    }

    fn camera_count(&self) -> usize {
        if self.planes { 3 } else { self.devices.len() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_formats_map_to_unpackers() {
        assert_eq!(
            Pixels::from_fourcc(&FourCC::new(b"GREY")),
            Some(Pixels::Grey)
        );
        assert_eq!(
            Pixels::from_fourcc(&FourCC::new(b"Y16 ")),
            Some(Pixels::Y16)
        );
        assert_eq!(
            Pixels::from_fourcc(&FourCC::new(b"BGR3")),
            Some(Pixels::Packed {
                bpp: 3,
                order: ChannelOrder::Bgr
            })
        );
        assert_eq!(Pixels::from_fourcc(&FourCC::new(b"MJPG")), None);
        assert!(wanted_matches(Pixels::Y16, &[b"GREY", b"Y16 "]));
        assert!(!wanted_matches(Pixels::Grey, &[b"RGB3"]));
        assert_eq!(names(&[b"GREY", b"Y16 "]), "GREY, Y16");
    }

    #[test]
    fn a_missing_device_is_a_clear_error() {
        let config = V4lConfig {
            layout: V4lLayout::Devices(vec![PathBuf::from("/dev/no-such-video")]),
            width: 640,
            height: 480,
            buffers: 4,
        };
        let e = V4lSource::open(&config)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(
            e.contains("/dev/no-such-video") && e.contains("cannot open"),
            "{e}"
        );
    }
}
