//! Unpacking raw capture buffers into gray images (used by the `v4l` backend,
//! kept free of it so it is tested in every build).
//!
//! Buffers are row-major with `stride` bytes per row (`stride >= width *
//! bytes per pixel`). The thesis's frame grabber captured three monochrome
//! cameras into the R, G and B planes of one colour image; [`split_planes`]
//! undoes that.

use image::GrayImage;

/// Why a buffer could not be unpacked.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum PixelError {
    #[error("buffer of {len} bytes is too short for {width}x{height} with stride {stride}")]
    TooShort {
        len: usize,
        width: u32,
        height: u32,
        stride: usize,
    },
    #[error("stride {stride} is smaller than a row of {row} bytes")]
    BadStride { stride: usize, row: usize },
}

fn check(
    data: &[u8],
    width: u32,
    height: u32,
    stride: usize,
    bpp: usize,
) -> Result<(), PixelError> {
    let row = width as usize * bpp;
    if stride < row {
        return Err(PixelError::BadStride { stride, row });
    }
    let needed = if height == 0 {
        0
    } else {
        stride * (height as usize - 1) + row
    };
    if data.len() < needed {
        return Err(PixelError::TooShort {
            len: data.len(),
            width,
            height,
            stride,
        });
    }
    Ok(())
}

/// 8-bit gray (`GREY`).
pub fn gray8(data: &[u8], width: u32, height: u32, stride: usize) -> Result<GrayImage, PixelError> {
    check(data, width, height, stride, 1)?;
    let w = width as usize;
    let mut out = Vec::with_capacity(w * height as usize);
    for y in 0..height as usize {
        out.extend_from_slice(&data[y * stride..y * stride + w]);
    }
    Ok(GrayImage::from_raw(width, height, out).unwrap_or_default())
}

/// 16-bit little-endian gray (`Y16 `), keeping the most significant byte.
pub fn gray16le(
    data: &[u8],
    width: u32,
    height: u32,
    stride: usize,
) -> Result<GrayImage, PixelError> {
    check(data, width, height, stride, 2)?;
    let w = width as usize;
    let mut out = Vec::with_capacity(w * height as usize);
    for y in 0..height as usize {
        let row = &data[y * stride..y * stride + 2 * w];
        out.extend(row.chunks_exact(2).map(|p| p[1]));
    }
    Ok(GrayImage::from_raw(width, height, out).unwrap_or_default())
}

/// Byte order of a packed colour format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ChannelOrder {
    /// `RGB3`: R, G, B.
    Rgb,
    /// `BGR3`: B, G, R.
    Bgr,
}

/// The three colour planes of a packed colour buffer as three gray images,
/// in R, G, B order, `bpp` bytes per pixel (3 packed, 4 with padding).
pub fn split_planes(
    data: &[u8],
    width: u32,
    height: u32,
    stride: usize,
    bpp: usize,
    order: ChannelOrder,
) -> Result<[GrayImage; 3], PixelError> {
    check(data, width, height, stride, bpp.max(3))?;
    let n = width as usize * height as usize;
    let mut planes = [
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
    ];
    let (ri, bi) = match order {
        ChannelOrder::Rgb => (0, 2),
        ChannelOrder::Bgr => (2, 0),
    };
    for y in 0..height as usize {
        let row = &data[y * stride..y * stride + width as usize * bpp.max(3)];
        for p in row.chunks_exact(bpp.max(3)) {
            planes[0].push(p[ri]);
            planes[1].push(p[1]);
            planes[2].push(p[bi]);
        }
    }
    let [r, g, b] = planes;
    let image = |v: Vec<u8>| GrayImage::from_raw(width, height, v).unwrap_or_default();
    Ok([image(r), image(g), image(b)])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gray8_honours_the_stride() {
        let data = [1, 2, 9, 3, 4, 9];
        let img = gray8(&data, 2, 2, 3).unwrap();
        assert_eq!(img.as_raw(), &vec![1, 2, 3, 4]);
    }

    #[test]
    fn gray16_keeps_the_high_byte() {
        let data = [0x34, 0x12, 0xFF, 0xAB];
        assert_eq!(
            gray16le(&data, 2, 1, 4).unwrap().as_raw(),
            &vec![0x12, 0xAB]
        );
    }

    #[test]
    fn planes_split_in_rgb_order() {
        // Two pixels: (R, G, B) = (1, 2, 3) and (4, 5, 6), stored BGR.
        let data = [3, 2, 1, 6, 5, 4];
        let [r, g, b] = split_planes(&data, 2, 1, 6, 3, ChannelOrder::Bgr).unwrap();
        assert_eq!(
            (r.as_raw().clone(), g.as_raw().clone(), b.as_raw().clone()),
            (vec![1, 4], vec![2, 5], vec![3, 6])
        );
        let padded = [1, 2, 3, 0, 4, 5, 6, 0];
        let [r, _, b] = split_planes(&padded, 2, 1, 8, 4, ChannelOrder::Rgb).unwrap();
        assert_eq!(
            (r.as_raw().clone(), b.as_raw().clone()),
            (vec![1, 4], vec![3, 6])
        );
    }

    #[test]
    fn short_buffers_are_errors() {
        assert!(matches!(
            gray8(&[0; 5], 2, 3, 2),
            Err(PixelError::TooShort { .. })
        ));
        assert!(matches!(
            gray16le(&[0; 8], 4, 1, 4),
            Err(PixelError::BadStride { .. })
        ));
        assert!(split_planes(&[0; 5], 2, 1, 6, 3, ChannelOrder::Rgb).is_err());
    }
}
