//! One-dimensional edge search (section 4.5.1).
//!
//! The image is sampled (bilinearly, one-pixel steps) along the search line,
//! convolved with a Gaussian of standard deviation 3 px, differentiated by
//! central differences; the most significant peak of the derivative's
//! magnitude is refined by fitting a parabola through it and its two
//! neighbours.

use image::GrayImage;
use nalgebra::Vector2;

/// The thesis's smoothing scale, pixels.
pub const EDGE_SIGMA: f64 = 3.0;

/// Bilinear sample with `(0, 0)` the centre of the top-left pixel; `None`
/// outside the image.
pub fn sample(img: &GrayImage, p: &Vector2<f64>) -> Option<f64> {
    let (w, h) = (img.width() as f64, img.height() as f64);
    if !(p.x >= 0.0 && p.y >= 0.0 && p.x <= w - 1.0 && p.y <= h - 1.0) {
        return None;
    }
    let (x0, y0) = (p.x.floor(), p.y.floor());
    let (fx, fy) = (p.x - x0, p.y - y0);
    let (x0, y0) = (x0 as u32, y0 as u32);
    let x1 = (x0 + 1).min(img.width() - 1);
    let y1 = (y0 + 1).min(img.height() - 1);
    let g = |x: u32, y: u32| img.get_pixel(x, y).0[0] as f64;
    Some(
        g(x0, y0) * (1.0 - fx) * (1.0 - fy)
            + g(x1, y0) * fx * (1.0 - fy)
            + g(x0, y1) * (1.0 - fx) * fy
            + g(x1, y1) * fx * fy,
    )
}

fn gaussian_kernel(sigma: f64) -> Vec<f64> {
    let r = (3.0 * sigma).ceil() as i64;
    let mut k: Vec<f64> = (-r..=r)
        .map(|i| (-(i as f64).powi(2) / (2.0 * sigma * sigma)).exp())
        .collect();
    let s: f64 = k.iter().sum();
    k.iter_mut().for_each(|v| *v /= s);
    k
}

/// How far [`search`] finds an edge pushed away from a nearby edge of the
/// opposite sign `separation` pixels away (a dark stripe on a light
/// background, such as the cone near its apex): the smoothing blends the two,
/// and the derivative peak moves outwards (for a continuous Gaussian the peak
/// `x` solves `x exp(-x^2/2s^2) = (x + s) exp(-(x + s)^2/2s^2)`; the sampled
/// pipeline adds a little). Measured by running the search itself on an
/// ideal, pixel-integrated stripe, averaged over four sub-pixel phases. Zero
/// beyond `8 sigma`.
pub fn stripe_bias(separation: f64, sigma: f64) -> f64 {
    let s = separation.abs();
    if !(sigma > 0.0 && s.is_finite()) || s > 8.0 * sigma {
        return 0.0;
    }
    let kernel = gaussian_kernel(sigma);
    let r = (kernel.len() / 2) as i64;
    let l = 2;
    let pad = l + r + 1;
    let phases = [-0.375, -0.125, 0.125, 0.375];
    let mut sum = 0.0;
    for phase in phases {
        // The edge under test at `phase`, the stripe on [phase - s, phase].
        let raw: Vec<f64> = (-pad..=pad)
            .map(|k| {
                let x = k as f64;
                let cover = ((x + 0.5).min(phase) - (x - 0.5).max(phase - s)).clamp(0.0, 1.0);
                1.0 - cover
            })
            .collect();
        match peak(&raw, &kernel, l) {
            Some(e) => sum += e.offset - phase,
            None => return 0.0,
        }
    }
    (sum / phases.len() as f64).max(0.0)
}

/// An edge found along a search line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Edge {
    /// Signed offset from the search centre along `normal`, pixels.
    pub offset: f64,
    /// Derivative magnitude at the peak (grey levels per pixel).
    pub strength: f64,
}

/// Search for the strongest edge within `half_length` pixels of `centre`
/// along the unit `normal`. `None` if the line leaves the image or no
/// derivative peak stands out of the flat signal.
pub fn search(
    img: &GrayImage,
    centre: &Vector2<f64>,
    normal: &Vector2<f64>,
    half_length: f64,
    sigma: f64,
) -> Option<Edge> {
    let kernel = gaussian_kernel(sigma);
    let r = (kernel.len() / 2) as i64;
    let l = half_length.ceil().max(1.0) as i64;
    // Samples at offsets -(l + r + 1) ..= (l + r + 1).
    let pad = l + r + 1;
    let raw: Vec<f64> = (-pad..=pad)
        .map(|s| sample(img, &(centre + normal * s as f64)))
        .collect::<Option<Vec<f64>>>()?;
    peak(&raw, &kernel, l)
}

/// The strongest derivative peak within `l` samples of the middle of `raw`
/// (which holds `l + r + 1` samples either side, `r` the kernel's radius).
fn peak(raw: &[f64], kernel: &[f64], l: i64) -> Option<Edge> {
    let r = (kernel.len() / 2) as i64;
    let smooth: Vec<f64> = (r as usize..raw.len() - r as usize)
        .map(|c| {
            kernel
                .iter()
                .enumerate()
                .map(|(k, w)| w * raw[c + k - r as usize])
                .sum()
        })
        .collect();
    // smooth[m] is at offset m - (l + 1); the derivative at offsets -l..=l.
    let deriv: Vec<f64> = (1..smooth.len() - 1)
        .map(|m| 0.5 * (smooth[m + 1] - smooth[m - 1]))
        .collect();
    let (best, peak) = deriv
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))?;
    let strength = peak.abs();
    if strength < 1e-6 {
        return None;
    }
    let mut offset = best as f64 - l as f64;
    if best > 0 && best + 1 < deriv.len() {
        let (ym, y0, yp) = (deriv[best - 1].abs(), strength, deriv[best + 1].abs());
        let denom = ym - 2.0 * y0 + yp;
        if denom < 0.0 {
            offset += (0.5 * (ym - yp) / denom).clamp(-0.5, 0.5);
        }
    }
    Some(Edge { offset, strength })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stripe_bias_matches_a_search_on_a_rendered_stripe() {
        // A dark stripe 6 px wide: the search finds the edge pushed outwards
        // by stripe_bias(6, 3).
        let (w, x0) = (6.0, 40.0);
        let img = GrayImage::from_fn(100, 8, |x, _| {
            let xc = x as f64;
            // Area-sampled stripe [x0, x0 + w) on a light background.
            let cover = ((xc + 0.5).min(x0 + w) - (xc - 0.5).max(x0)).clamp(0.0, 1.0);
            image::Luma([(200.0 - 180.0 * cover).round() as u8])
        });
        let bias = stripe_bias(w, EDGE_SIGMA);
        assert!(bias > 0.1 && bias < 1.0, "{bias}");
        // The left edge is at x = x0 (pixel centres at integers); search it
        // from 0.3 px to its left.
        let e = search(
            &img,
            &Vector2::new(x0 - 0.3, 4.0),
            &Vector2::new(1.0, 0.0),
            2.0,
            EDGE_SIGMA,
        )
        .unwrap();
        let found = x0 - 0.3 + e.offset;
        assert!(
            (found - (x0 - bias)).abs() < 0.06,
            "found {found}, expected {}",
            x0 - bias
        );
        assert!(stripe_bias(100.0, EDGE_SIGMA) == 0.0);
        assert!(stripe_bias(30.0, EDGE_SIGMA) < 1e-3);
    }
    use image::Luma;

    /// A vertical step at x = edge (sub-pixel, area-sampled).
    fn step(edge: f64) -> GrayImage {
        GrayImage::from_fn(64, 16, |x, _| {
            let lo = x as f64 - 0.5;
            let cover = ((edge - lo).clamp(0.0, 1.0)) as f32;
            Luma([(30.0 * cover + 200.0 * (1.0 - cover)).round() as u8])
        })
    }

    #[test]
    fn finds_a_sub_pixel_step() {
        for edge in [30.0, 30.25, 30.5, 31.8] {
            let img = step(edge);
            let e = search(
                &img,
                &Vector2::new(28.0, 8.0),
                &Vector2::new(1.0, 0.0),
                10.0,
                EDGE_SIGMA,
            )
            .unwrap();
            // Pixel x covers [x - 0.5, x + 0.5]: the step is at `edge` in the
            // same (pixel-centre) coordinates the search uses.
            let found = 28.0 + e.offset;
            assert!((found - edge).abs() < 0.05, "edge {edge}: found {found}");
        }
    }

    #[test]
    fn flat_image_has_no_edge_and_outside_is_none() {
        let img = GrayImage::from_pixel(32, 32, Luma([100]));
        assert!(
            search(
                &img,
                &Vector2::new(16.0, 16.0),
                &Vector2::new(1.0, 0.0),
                4.0,
                3.0
            )
            .is_none()
        );
        assert!(
            search(
                &img,
                &Vector2::new(2.0, 16.0),
                &Vector2::new(1.0, 0.0),
                4.0,
                3.0
            )
            .is_none()
        );
    }
}
