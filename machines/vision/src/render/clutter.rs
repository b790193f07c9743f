//! Background clutter and distractor edges, drawn into float gray buffers.

use super::Distractors;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// `count` random axis-aligned rectangles of levels `base +- contrast`.
pub(crate) fn rectangles(
    buf: &mut [f32],
    w: usize,
    h: usize,
    count: usize,
    base: f32,
    contrast: f32,
    rng: &mut ChaCha8Rng,
) {
    if w == 0 || h == 0 {
        return;
    }
    for _ in 0..count {
        let rw = rng.random_range(w / 40 + 1..=w / 6 + 1);
        let rh = rng.random_range(h / 40 + 1..=h / 6 + 1);
        let x0 = rng.random_range(0..w);
        let y0 = rng.random_range(0..h);
        let level = (base + rng.random_range(-1.0f32..=1.0) * contrast).clamp(0.0, 255.0);
        for y in y0..(y0 + rh).min(h) {
            buf[y * w + x0..y * w + (x0 + rw).min(w)].fill(level);
        }
    }
}

/// Random anti-aliased line segments; lengths and widths scaled by `scale`.
pub(crate) fn lines(
    buf: &mut [f32],
    w: usize,
    h: usize,
    scale: f32,
    d: &Distractors,
    rng: &mut ChaCha8Rng,
) {
    if w == 0 || h == 0 || d.count == 0 {
        return;
    }
    for _ in 0..d.count {
        let x0 = rng.random_range(0.0..w as f32);
        let y0 = rng.random_range(0.0..h as f32);
        let len = scale
            * rng.random_range(d.min_length.min(d.max_length)..=d.max_length.max(d.min_length));
        let angle = rng.random_range(0.0..std::f32::consts::PI);
        let level = rng.random_range(d.min_level.min(d.max_level)..=d.max_level.max(d.min_level));
        let (x1, y1) = (x0 + len * angle.cos(), y0 + len * angle.sin());
        segment(buf, w, h, (x0, y0), (x1, y1), 0.5 * d.width * scale, level);
    }
}

/// Blend a segment of half-width `r` (with a one-pixel soft edge).
pub(crate) fn segment(
    buf: &mut [f32],
    w: usize,
    h: usize,
    a: (f32, f32),
    b: (f32, f32),
    r: f32,
    level: f32,
) {
    let pad = r + 1.0;
    let xmin = (a.0.min(b.0) - pad).floor().max(0.0) as usize;
    let xmax = ((a.0.max(b.0) + pad).ceil() as isize).min(w as isize - 1);
    let ymin = (a.1.min(b.1) - pad).floor().max(0.0) as usize;
    let ymax = ((a.1.max(b.1) + pad).ceil() as isize).min(h as isize - 1);
    if xmax < 0 || ymax < 0 {
        return;
    }
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let l2 = (dx * dx + dy * dy).max(1e-12);
    for y in ymin..=ymax as usize {
        for x in xmin..=xmax as usize {
            let (px, py) = (x as f32 - a.0, y as f32 - a.1);
            let t = ((px * dx + py * dy) / l2).clamp(0.0, 1.0);
            let (ex, ey) = (px - t * dx, py - t * dy);
            let dist = (ex * ex + ey * ey).sqrt();
            let cover = (r + 0.5 - dist).clamp(0.0, 1.0);
            if cover > 0.0 {
                let v = &mut buf[y * w + x];
                *v += (level - *v) * cover;
            }
        }
    }
}
