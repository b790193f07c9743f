//! Flat-shaded triangle rasterisation with a z-buffer.
//!
//! Triangles are clipped against the near plane in camera coordinates, then
//! filled with edge functions at pixel centres; the buffer stores `1/z`,
//! which is affine in screen space, so depth interpolation is exact.

use nalgebra::Point3;

/// Colour and inverse-depth buffers of one (possibly supersampled) image.
pub(crate) struct Target {
    pub width: usize,
    pub height: usize,
    pub color: Vec<f32>,
    pub inv_depth: Vec<f32>,
}

impl Target {
    pub fn new(width: usize, height: usize) -> Target {
        Target {
            width,
            height,
            color: vec![0.0; width * height],
            inv_depth: vec![0.0; width * height],
        }
    }

    /// Reset depth; colour is set by the caller (background).
    pub fn clear_depth(&mut self) {
        self.inv_depth.fill(0.0);
    }
}

/// Screen mapping: camera point to target coordinates (pixel centres at
/// integers), with the supersampling factor folded in.
#[derive(Clone, Copy)]
pub(crate) struct Screen {
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
    pub near: f64,
}

impl Screen {
    fn project(&self, p: &Point3<f64>) -> [f64; 3] {
        let iz = 1.0 / p.z;
        [
            self.fx * p.x * iz + self.cx,
            self.fy * p.y * iz + self.cy,
            iz,
        ]
    }
}

/// Clip a camera-space triangle to `z >= near`; up to 4 vertices.
fn clip_near(tri: &[Point3<f64>; 3], near: f64, out: &mut Vec<Point3<f64>>) {
    out.clear();
    for i in 0..3 {
        let a = tri[i];
        let b = tri[(i + 1) % 3];
        let (ina, inb) = (a.z >= near, b.z >= near);
        if ina {
            out.push(a);
        }
        if ina != inb {
            let s = (near - a.z) / (b.z - a.z);
            out.push(a + (b - a) * s);
        }
    }
}

/// Fill a camera-space triangle with a constant colour.
pub(crate) fn draw_triangle(
    target: &mut Target,
    screen: &Screen,
    tri: &[Point3<f64>; 3],
    value: f32,
    scratch: &mut Vec<Point3<f64>>,
) {
    if tri.iter().all(|p| p.z >= screen.near) {
        let p = [
            screen.project(&tri[0]),
            screen.project(&tri[1]),
            screen.project(&tri[2]),
        ];
        fill(target, &p, value);
        return;
    }
    clip_near(tri, screen.near, scratch);
    if scratch.len() < 3 {
        return;
    }
    let first = screen.project(&scratch[0]);
    for k in 1..scratch.len() - 1 {
        let p = [
            first,
            screen.project(&scratch[k]),
            screen.project(&scratch[k + 1]),
        ];
        fill(target, &p, value);
    }
}

/// Fill a screen triangle (x, y, 1/z) of either winding.
fn fill(target: &mut Target, p: &[[f64; 3]; 3], value: f32) {
    let area =
        (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[1][1] - p[0][1]) * (p[2][0] - p[0][0]);
    if area.abs() < 1e-12 || !area.is_finite() {
        return;
    }
    let (w, h) = (target.width as f64, target.height as f64);
    let min_x = p
        .iter()
        .map(|v| v[0])
        .fold(f64::INFINITY, f64::min)
        .ceil()
        .max(0.0);
    let max_x = p
        .iter()
        .map(|v| v[0])
        .fold(f64::NEG_INFINITY, f64::max)
        .floor()
        .min(w - 1.0);
    let min_y = p
        .iter()
        .map(|v| v[1])
        .fold(f64::INFINITY, f64::min)
        .ceil()
        .max(0.0);
    let max_y = p
        .iter()
        .map(|v| v[1])
        .fold(f64::NEG_INFINITY, f64::max)
        .floor()
        .min(h - 1.0);
    if min_x > max_x || min_y > max_y {
        return;
    }
    let inv_area = 1.0 / area;
    // Edge function e_i(x, y) = A_i x + B_i y + C_i, positive inside for
    // area > 0; multiplying by inv_area makes them barycentrics of vertex i.
    let edge = |a: &[f64; 3], b: &[f64; 3]| {
        let ea = (a[1] - b[1]) * inv_area;
        let eb = (b[0] - a[0]) * inv_area;
        let ec = (a[0] * b[1] - a[1] * b[0]) * inv_area;
        (ea, eb, ec)
    };
    let e0 = edge(&p[1], &p[2]);
    let e1 = edge(&p[2], &p[0]);
    let e2 = edge(&p[0], &p[1]);
    let (z0, z1, z2) = (p[0][2], p[1][2], p[2][2]);
    // Inverse depth as an affine function of (x, y).
    let za = e0.0 * z0 + e1.0 * z1 + e2.0 * z2;
    let zb = e0.1 * z0 + e1.1 * z1 + e2.1 * z2;
    let zc = e0.2 * z0 + e1.2 * z1 + e2.2 * z2;
    let width = target.width;
    for y in min_y as usize..=max_y as usize {
        let yf = y as f64;
        let r0 = e0.1 * yf + e0.2;
        let r1 = e1.1 * yf + e1.2;
        let r2 = e2.1 * yf + e2.2;
        // Span of x where all three barycentrics are >= 0.
        let mut lo = min_x;
        let mut hi = max_x;
        for (a, r) in [(e0.0, r0), (e1.0, r1), (e2.0, r2)] {
            if a > 0.0 {
                lo = lo.max((-r / a).ceil());
            } else if a < 0.0 {
                hi = hi.min((-r / a).floor());
            } else if r < 0.0 {
                hi = lo - 1.0;
            }
        }
        if lo > hi {
            continue;
        }
        let row = y * width;
        let zr = zb * yf + zc;
        for x in lo as usize..=hi as usize {
            let iz = (za * x as f64 + zr) as f32;
            let i = row + x;
            if iz > target.inv_depth[i] {
                target.inv_depth[i] = iz;
                target.color[i] = value;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn screen() -> Screen {
        Screen {
            fx: 100.0,
            fy: 100.0,
            cx: 50.0,
            cy: 50.0,
            near: 0.01,
        }
    }

    fn coverage(t: &Target, value: f32) -> usize {
        t.color.iter().filter(|&&c| c == value).count()
    }

    #[test]
    fn square_of_two_triangles_covers_its_area_once() {
        let mut t = Target::new(100, 100);
        let mut s = Vec::new();
        let q = [
            Point3::new(-0.2, -0.2, 1.0),
            Point3::new(0.2, -0.2, 1.0),
            Point3::new(0.2, 0.2, 1.0),
            Point3::new(-0.2, 0.2, 1.0),
        ];
        draw_triangle(&mut t, &screen(), &[q[0], q[1], q[2]], 1.0, &mut s);
        draw_triangle(&mut t, &screen(), &[q[0], q[3], q[2]], 1.0, &mut s);
        // 40 x 40 pixels spanning [30, 70]: centres 30..=70 -> 41^2 with closed edges.
        let n = coverage(&t, 1.0);
        assert!((1600..=1681).contains(&n), "{n}");
    }

    #[test]
    fn nearer_triangle_wins_regardless_of_order() {
        for order in [0, 1] {
            let mut t = Target::new(100, 100);
            let mut s = Vec::new();
            let near = [
                Point3::new(-0.1, -0.1, 1.0),
                Point3::new(0.1, -0.1, 1.0),
                Point3::new(0.0, 0.1, 1.0),
            ];
            let far = [
                Point3::new(-0.5, -0.5, 2.0),
                Point3::new(0.5, -0.5, 2.0),
                Point3::new(0.0, 0.5, 2.0),
            ];
            if order == 0 {
                draw_triangle(&mut t, &screen(), &near, 1.0, &mut s);
                draw_triangle(&mut t, &screen(), &far, 2.0, &mut s);
            } else {
                draw_triangle(&mut t, &screen(), &far, 2.0, &mut s);
                draw_triangle(&mut t, &screen(), &near, 1.0, &mut s);
            }
            assert_eq!(t.color[50 * 100 + 50], 1.0);
            assert!((t.inv_depth[50 * 100 + 50] - 1.0).abs() < 1e-6);
        }
    }

    #[test]
    fn triangles_crossing_the_near_plane_are_clipped() {
        let mut t = Target::new(100, 100);
        let mut s = Vec::new();
        let tri = [
            Point3::new(-0.1, 0.0, -1.0),
            Point3::new(0.1, 0.0, -1.0),
            Point3::new(0.0, 0.1, 1.0),
        ];
        draw_triangle(&mut t, &screen(), &tri, 1.0, &mut s);
        assert!(t.inv_depth.iter().all(|z| z.is_finite() && *z >= 0.0));
        let behind = [
            Point3::new(-0.1, 0.0, -1.0),
            Point3::new(0.1, 0.0, -1.0),
            Point3::new(0.0, 0.1, -1.0),
        ];
        let mut t2 = Target::new(100, 100);
        draw_triangle(&mut t2, &screen(), &behind, 1.0, &mut s);
        assert_eq!(coverage(&t2, 1.0), 0);
    }
}
