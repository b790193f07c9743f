//! One-dimensional edge search along a cardinal direction (section 5.2.2,
//! Figure 5.2, and the incremental search of Figure 5.5a).
//!
//! From a projected control point `x` with unit edge normal `n̂`, the search
//! runs along the cardinal direction `d̂` (one of four or eight) nearest to
//! `n̂`, outwards from the start symmetrically, and takes the first
//! intensity-gradient peak it meets. The peak is located to a fraction of a
//! step by fitting a parabola through the gradient magnitudes at the peak and
//! its two neighbours. With the edge found at `q`, the measurement is the
//! perpendicular distance `m = n̂ · (q − x)`, which for a line parallel to the
//! projected edge equals `d n̂·d̂` of section 5.2.2.
//!
//! Pixel `(i, j)` (column, row) is centred on image coordinates `(i, j)`.

use nalgebra::{Point2, Vector2};

/// A borrowed 8-bit grayscale image, row-major.
#[derive(Clone, Copy, Debug)]
pub struct GrayView<'a> {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// `width * height` bytes, row after row.
    pub data: &'a [u8],
}

impl<'a> GrayView<'a> {
    /// A view of `data`; `None` if its length is not `width * height`.
    pub fn new(width: usize, height: usize, data: &'a [u8]) -> Option<Self> {
        (width.checked_mul(height)? == data.len()).then_some(Self {
            width,
            height,
            data,
        })
    }

    /// A view of a decoded image.
    pub fn of(image: &'a image::GrayImage) -> Self {
        Self {
            width: image.width() as usize,
            height: image.height() as usize,
            data: image.as_raw(),
        }
    }

    /// Views of a frame set, in the same order.
    pub fn all(images: &'a [image::GrayImage]) -> Vec<Self> {
        images.iter().map(Self::of).collect()
    }

    /// Intensity at integer pixel `(i, j)`, `None` outside the image.
    #[inline]
    pub fn get(&self, i: i64, j: i64) -> Option<f64> {
        if i < 0 || j < 0 || i as usize >= self.width || j as usize >= self.height {
            return None;
        }
        Some(self.data[j as usize * self.width + i as usize] as f64)
    }
}

/// Which search directions are allowed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Directions {
    /// Horizontal or vertical only.
    Four,
    /// Also the diagonals (N, NE, E, ...), as in the thesis.
    Eight,
}

/// Settings of the 1D search.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SearchConfig {
    /// Allowed directions.
    pub directions: Directions,
    /// Least gradient magnitude (grey levels per two steps) that counts as an edge.
    pub threshold: f64,
    /// Pixels averaged across the search line (1 or 3) to reduce noise.
    pub profile_width: usize,
    /// Least `|cos|` of the angle between the image gradient at a peak and
    /// the model edge's normal: in clutter a nearer edge of another
    /// orientation is passed over for the one the model predicts. 0: any
    /// orientation (the thesis).
    pub min_alignment: f64,
}

impl Default for SearchConfig {
    fn default() -> Self {
        Self {
            directions: Directions::Eight,
            threshold: 12.0,
            profile_width: 3,
            min_alignment: MIN_ALIGNMENT,
        }
    }
}

/// Default of [`SearchConfig::min_alignment`]: the gradient within about
/// 37° of the predicted normal (a Sobel direction on an anti-aliased edge is
/// good to a few degrees; frame-to-frame turns of the object are smaller).
pub const MIN_ALIGNMENT: f64 = 0.8;

/// The expected edge: where to start, which way is "across", and optionally
/// the contrast sign seen along `normal` last time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EdgeProbe {
    /// Projected control point, pixels.
    pub point: Point2<f64>,
    /// Unit normal of the projected model edge.
    pub normal: Vector2<f64>,
    /// Search half-length along the normal, pixels.
    pub radius: f64,
    /// Required sign of the intensity change along `normal` (+1, -1), or 0 for any.
    pub polarity: i8,
}

/// An edge found by [`search`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EdgeHit {
    /// Edge location, pixels.
    pub location: Point2<f64>,
    /// Perpendicular distance `n̂ · (q − x)`, pixels.
    pub distance: f64,
    /// Signed gradient along `normal` at the edge (grey levels per two pixels).
    pub contrast: f64,
}

/// The cardinal step nearest to `normal`, as integer pixel offsets.
pub fn cardinal_step(normal: &Vector2<f64>, directions: Directions) -> (i64, i64) {
    let (x, y) = (normal.x, normal.y);
    match directions {
        Directions::Four => {
            if x.abs() >= y.abs() {
                (x.signum() as i64, 0)
            } else {
                (0, y.signum() as i64)
            }
        }
        Directions::Eight => {
            // Octant of the angle, rounded to the nearest multiple of 45°.
            let octant = (y.atan2(x) / std::f64::consts::FRAC_PI_4).round() as i64;
            const STEPS: [(i64, i64); 8] = [
                (1, 0),
                (1, 1),
                (0, 1),
                (-1, 1),
                (-1, 0),
                (-1, -1),
                (0, -1),
                (1, -1),
            ];
            STEPS[octant.rem_euclid(8) as usize]
        }
    }
}

/// Search the image for the edge nearest `probe.point` along the cardinal
/// direction nearest `probe.normal`. `None` when no gradient peak above the
/// threshold (and of the required polarity) lies within the radius; the
/// parts of the search line outside the image are not searched.
pub fn search(image: &GrayView<'_>, probe: &EdgeProbe, config: &SearchConfig) -> Option<EdgeHit> {
    let (dx, dy) = cardinal_step(&probe.normal, config.directions);
    let step_len = ((dx * dx + dy * dy) as f64).sqrt();
    let along = Vector2::new(dx as f64, dy as f64) / step_len;
    let cos = probe.normal.dot(&along);
    if cos.abs() < 1e-6 {
        return None;
    }
    // Steps along d̂ needed to cover the radius measured along n̂.
    let reach = (probe.radius / (cos.abs() * step_len)).ceil() as i64 + 1;
    let ci = probe.point.x.round() as i64;
    let cj = probe.point.y.round() as i64;
    // Offsets across the search line for profile averaging.
    let (px, py) = (-dy, dx);
    let half = (config.profile_width.max(1) / 2) as i64;
    let len = (2 * reach + 1) as usize;
    // Long enough for a 40 px window along a diagonal; longer windows are refused.
    let mut profile = [f64::NAN; 128];
    if len > profile.len() {
        return None;
    }
    // Sample `s` steps from the start, averaged across the line; NaN
    // outside the image, where no gradient peak can form.
    let width = (2 * half + 1) as f64;
    let sample = |s: i64| -> f64 {
        let mut acc = 0.0;
        for w in -half..=half {
            acc += image
                .get(ci + s * dx + w * px, cj + s * dy + w * py)
                .unwrap_or(f64::NAN);
        }
        acc / width
    };
    // The profile is filled outwards as the search needs it: most edges
    // lie within a pixel or two of the start.
    let mut filled = 0i64;
    // Central-difference gradient; grad(k) belongs to profile index k + 1.
    let glen = len - 2;
    let grad = |p: &[f64; 128], k: usize| p[k + 2] - p[k];
    let sign = cos.signum();
    // The 2D gradient at the peak's pixel against the model edge's normal.
    let aligned = |k: usize| -> bool {
        if config.min_alignment <= 0.0 {
            return true;
        }
        let s = k as i64 + 1 - reach;
        sobel(image, ci + s * dx, cj + s * dy).is_some_and(|g| {
            let norm = g.norm();
            norm > 0.0 && g.dot(&probe.normal).abs() >= config.min_alignment * norm
        })
    };
    let is_peak = |p: &[f64; 128], k: usize| -> bool {
        if k == 0 || k + 1 >= glen {
            return false;
        }
        let g = grad(p, k).abs();
        if g.is_nan() || g < config.threshold {
            return false;
        }
        let (before, after) = (grad(p, k - 1).abs(), grad(p, k + 1).abs());
        if before.is_nan() || after.is_nan() {
            return false;
        }
        if probe.polarity != 0 && (grad(p, k) * sign).signum() as i8 != probe.polarity {
            return false;
        }
        g >= before && g > after && aligned(k)
    };
    // Outwards from the start: offsets 0, +1, -1, +2, -2, ...
    let centre = reach as usize - 1; // gradient index of profile index `reach`
    let max_steps = reach - 1;
    for r in 0..=max_steps {
        // Gradient indices centre ± r read samples up to r + 2 steps out.
        let need = (r + 2).min(reach);
        while filled <= need {
            profile[(reach + filled) as usize] = sample(filled);
            profile[(reach - filled) as usize] = sample(-filled);
            filled += 1;
        }
        for s in if r == 0 { [0, 0] } else { [r, -r] } {
            let k = centre as i64 + s;
            if k < 0 || k as usize >= glen {
                continue;
            }
            let k = k as usize;
            if !is_peak(&profile, k) {
                continue;
            }
            let (gm, g0, gp) = (
                grad(&profile, k - 1).abs(),
                grad(&profile, k).abs(),
                grad(&profile, k + 1).abs(),
            );
            let denom = gm - 2.0 * g0 + gp;
            let frac = if denom.abs() > 1e-12 {
                (0.5 * (gm - gp) / denom).clamp(-0.5, 0.5)
            } else {
                0.0
            };
            let offset = (k as f64 + 1.0 - reach as f64 + frac) * step_len;
            let location = Point2::new(ci as f64, cj as f64) + along * offset;
            let distance = probe.normal.dot(&(location - probe.point));
            if distance.abs() > probe.radius {
                continue;
            }
            return Some(EdgeHit {
                location,
                distance,
                contrast: grad(&profile, k) * sign,
            });
        }
    }
    None
}

/// Sobel gradient `(∂/∂x, ∂/∂y)` at pixel `(i, j)`; `None` within one
/// pixel of the border.
fn sobel(image: &GrayView<'_>, i: i64, j: i64) -> Option<Vector2<f64>> {
    if i < 1 || j < 1 || i + 1 >= image.width as i64 || j + 1 >= image.height as i64 {
        return None;
    }
    let w = image.width;
    let at = |di: i64, dj: i64| image.data[(j + dj) as usize * w + (i + di) as usize] as f64;
    let gx = at(1, -1) + 2.0 * at(1, 0) + at(1, 1) - at(-1, -1) - 2.0 * at(-1, 0) - at(-1, 1);
    let gy = at(-1, 1) + 2.0 * at(0, 1) + at(1, 1) - at(-1, -1) - 2.0 * at(0, -1) - at(1, -1);
    Some(Vector2::new(gx, gy))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// A vertical step edge at x = `edge` with linear ramp over one pixel
    /// (area sampling), dark on the left.
    fn step_image(width: usize, height: usize, edge: f64) -> Vec<u8> {
        let mut data = vec![0u8; width * height];
        for j in 0..height {
            for i in 0..width {
                let cover = ((i as f64 + 0.5) - edge).clamp(0.0, 1.0);
                data[j * width + i] = (40.0 + 160.0 * cover).round() as u8;
            }
        }
        data
    }

    #[test]
    fn cardinal_directions() {
        let n = |a: f64| Vector2::new(a.to_radians().cos(), a.to_radians().sin());
        assert_eq!(cardinal_step(&n(10.0), Directions::Eight), (1, 0));
        assert_eq!(cardinal_step(&n(40.0), Directions::Eight), (1, 1));
        assert_eq!(cardinal_step(&n(40.0), Directions::Four), (1, 0));
        assert_eq!(cardinal_step(&n(-100.0), Directions::Eight), (0, -1));
        assert_eq!(cardinal_step(&n(180.0), Directions::Eight), (-1, 0));
    }

    #[test]
    fn finds_subpixel_step_edge() {
        for edge in [30.0, 30.25, 30.5, 30.8] {
            let data = step_image(64, 16, edge);
            let img = GrayView::new(64, 16, &data).unwrap();
            let probe = EdgeProbe {
                point: Point2::new(26.3, 8.0),
                normal: Vector2::new(1.0, 0.0),
                radius: 10.0,
                polarity: 0,
            };
            let hit = search(&img, &probe, &SearchConfig::default()).unwrap();
            assert_relative_eq!(hit.location.x, edge, epsilon = 0.1);
            assert_relative_eq!(hit.distance, edge - 26.3, epsilon = 0.1);
            assert!(hit.contrast > 0.0);
        }
    }

    #[test]
    fn diagonal_search_projects_onto_normal() {
        let data = step_image(64, 64, 32.0);
        let img = GrayView::new(64, 64, &data).unwrap();
        // Normal 30° off the x axis: search runs along a diagonal.
        let normal = Vector2::new(30f64.to_radians().cos(), 30f64.to_radians().sin());
        let probe = EdgeProbe {
            point: Point2::new(28.0, 30.0),
            normal,
            radius: 12.0,
            polarity: 0,
        };
        let hit = search(&img, &probe, &SearchConfig::default()).unwrap();
        assert_relative_eq!(hit.location.x, 32.0, epsilon = 0.15);
        // True perpendicular offset along n̂ of a vertical line 4 px away is 4 cos 30°
        // only for an edge parallel to the model line; here the hit lies on it.
        assert_relative_eq!(
            hit.distance,
            normal.dot(&(hit.location - probe.point)),
            epsilon = 1e-12
        );
    }

    #[test]
    fn nearest_edge_wins_and_polarity_filters() {
        // Dark-bright-dark bar: rising edge at 20, falling edge at 28.
        let (w, h) = (64, 9);
        let mut data = vec![40u8; w * h];
        for j in 0..h {
            for i in 20..28 {
                data[j * w + i] = 200;
            }
        }
        let img = GrayView::new(w, h, &data).unwrap();
        let mut probe = EdgeProbe {
            point: Point2::new(25.0, 4.0),
            normal: Vector2::new(1.0, 0.0),
            radius: 10.0,
            polarity: 0,
        };
        let hit = search(&img, &probe, &SearchConfig::default()).unwrap();
        assert_relative_eq!(hit.location.x, 27.5, epsilon = 0.1);
        probe.polarity = 1;
        let hit = search(&img, &probe, &SearchConfig::default()).unwrap();
        assert_relative_eq!(hit.location.x, 19.5, epsilon = 0.1);
        probe.radius = 3.0;
        assert!(search(&img, &probe, &SearchConfig::default()).is_none());
    }

    /// Two rising edges on the search line: a diagonal one 1 px from the
    /// start, the vertical one the model predicts 5 px away. Polarity
    /// cannot tell them apart; the gradient's orientation can.
    #[test]
    fn an_edge_of_another_orientation_is_passed_over() {
        let (w, h) = (64usize, 32usize);
        let mut data = vec![0u8; w * h];
        for j in 0..h {
            for i in 0..w {
                let mut level = 40.0;
                for sj in 0..4 {
                    for si in 0..4 {
                        let x = i as f64 - 0.375 + 0.25 * si as f64;
                        let y = j as f64 - 0.375 + 0.25 * sj as f64;
                        // Vertical edge at x = 30; diagonal x + y = 42.
                        level += (100.0 * (x > 30.0) as u8 as f64
                            + 60.0 * (x + y > 42.0) as u8 as f64)
                            / 16.0;
                    }
                }
                data[j * w + i] = level.round() as u8;
            }
        }
        let img = GrayView::new(w, h, &data).unwrap();
        let probe = EdgeProbe {
            point: Point2::new(25.0, 16.0),
            normal: Vector2::new(1.0, 0.0),
            radius: 10.0,
            polarity: 1,
        };
        let any = SearchConfig {
            min_alignment: 0.0,
            ..SearchConfig::default()
        };
        let nearest = search(&img, &probe, &any).unwrap();
        assert_relative_eq!(nearest.location.x, 26.0, epsilon = 0.6);
        let hit = search(&img, &probe, &SearchConfig::default()).unwrap();
        assert_relative_eq!(hit.location.x, 30.0, epsilon = 0.2);
        // The diagonal one is taken when the model predicts its orientation.
        let diagonal = EdgeProbe {
            normal: Vector2::new(1.0, 1.0).normalize(),
            ..probe
        };
        let hit = search(&img, &diagonal, &SearchConfig::default()).unwrap();
        assert!(
            (hit.location.x + hit.location.y - 42.0).abs() < 0.5,
            "{hit:?}"
        );
    }

    #[test]
    fn border_and_flat_images_give_none() {
        let data = vec![100u8; 32 * 32];
        let img = GrayView::new(32, 32, &data).unwrap();
        let probe = EdgeProbe {
            point: Point2::new(16.0, 16.0),
            normal: Vector2::new(0.0, 1.0),
            radius: 5.0,
            polarity: 0,
        };
        assert!(search(&img, &probe, &SearchConfig::default()).is_none());
        let probe = EdgeProbe {
            point: Point2::new(-40.0, 16.0),
            ..probe
        };
        assert!(search(&img, &probe, &SearchConfig::default()).is_none());
        assert!(GrayView::new(3, 3, &data).is_none());
    }
}

#[cfg(test)]
mod proptests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// A straight anti-aliased step edge at any angle and sub-pixel
        /// offset is found within 0.3 px along the normal (the parabola fit is
        /// biased by up to about a quarter pixel on diagonal searches, whose
        /// samples are √2 px apart).
        #[test]
        fn straight_edges_are_located(angle in 0.0f64..std::f64::consts::TAU, offset in -6.0f64..6.0) {
            let (w, h) = (64usize, 64usize);
            let normal = Vector2::new(angle.cos(), angle.sin());
            let centre = Point2::new(32.0, 32.0);
            let edge_at = centre + normal * offset;
            // 4x4 supersampled coverage of the half-plane beyond the edge.
            let mut data = vec![0u8; w * h];
            for j in 0..h {
                for i in 0..w {
                    let mut cover = 0.0;
                    for sj in 0..4 {
                        for si in 0..4 {
                            let p = Point2::new(i as f64 - 0.375 + 0.25 * si as f64, j as f64 - 0.375 + 0.25 * sj as f64);
                            if normal.dot(&(p - edge_at)) > 0.0 {
                                cover += 1.0 / 16.0;
                            }
                        }
                    }
                    data[j * w + i] = (50.0 + 150.0 * cover) as u8;
                }
            }
            let img = GrayView::new(w, h, &data).unwrap();
            let probe = EdgeProbe { point: centre, normal, radius: 10.0, polarity: 1 };
            let hit = search(&img, &probe, &SearchConfig::default()).unwrap();
            prop_assert!((hit.distance - offset).abs() < 0.3, "distance {} offset {}", hit.distance, offset);
        }
    }
}
