//! A synthetic camera: flat-shaded polyhedral scenes drawn through a
//! calibrated [`Camera`] into 8-bit grayscale images.
//!
//! * Faces are Lambertian: `albedo * (ambient + diffuse * max(0, n . l))`,
//!   one value per triangle, both sides lit (the side facing the camera).
//! * Hidden surfaces are removed with a z-buffer.
//! * Edges can be anti-aliased by supersampling (`supersample = k` renders
//!   at `k x k` samples per pixel and box-filters them), which matters for
//!   sub-pixel edge location.
//! * Background clutter (random rectangles), distractor edges (random line
//!   segments behind or in front of the scene), occluders (any object, which
//!   may be restricted to some cameras) and Gaussian sensor noise are all
//!   seeded: the same configuration, camera index and frame number always
//!   give the same image.

mod clutter;
pub mod mesh;
mod raster;

use crate::camera::Camera;
use image::GrayImage;
use nalgebra::{Isometry3, Point3, Unit, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

pub use mesh::{ConeTool, Mesh};

/// Larger supersampling factors are clamped to this.
pub const MAX_SUPERSAMPLE: u32 = 8;

/// One thing in the scene: a mesh placed by `world_from_object`.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneObject {
    pub mesh: Mesh,
    pub pose: Isometry3<f64>,
    /// Drawn only in these camera indices (`None`: in every camera). Lets an
    /// occluder block one camera without moving it into the others' views.
    pub cameras: Option<Vec<usize>>,
}

impl SceneObject {
    /// An object seen by every camera.
    pub fn new(mesh: Mesh, pose: Isometry3<f64>) -> SceneObject {
        SceneObject {
            mesh,
            pose,
            cameras: None,
        }
    }

    /// Whether camera `index` draws this object.
    pub fn seen_by(&self, index: usize) -> bool {
        self.cameras.as_ref().is_none_or(|c| c.contains(&index))
    }
}

/// A directional light plus ambient light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lighting {
    /// Direction towards the light, world frame.
    pub towards_light: Unit<Vector3<f64>>,
    pub ambient: f32,
    pub diffuse: f32,
}

impl Default for Lighting {
    fn default() -> Self {
        Lighting {
            towards_light: Unit::new_normalize(Vector3::new(0.3, -0.5, 1.0)),
            ambient: 0.35,
            diffuse: 0.65,
        }
    }
}

/// Random line segments: distractor edges.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Distractors {
    /// Number of segments.
    pub count: usize,
    /// Segment length range, pixels.
    pub min_length: f32,
    pub max_length: f32,
    /// Line width, pixels.
    pub width: f32,
    /// Gray levels (0..255) drawn with, chosen uniformly in this range.
    pub min_level: f32,
    pub max_level: f32,
    /// Drawn over the scene (true) or behind it, in the background (false).
    pub in_front: bool,
    /// Redrawn at new random places every frame (true) or fixed per camera.
    pub per_frame: bool,
}

impl Default for Distractors {
    fn default() -> Self {
        Distractors {
            count: 0,
            min_length: 20.0,
            max_length: 120.0,
            width: 2.0,
            min_level: 0.0,
            max_level: 255.0,
            in_front: false,
            per_frame: false,
        }
    }
}

/// Everything that is not the scene geometry.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderConfig {
    pub lighting: Lighting,
    /// Gray level of the empty background (0..255).
    pub background: f32,
    /// Number of random rectangles in the background.
    pub clutter: usize,
    /// Gray-level spread of the clutter around `background`.
    pub clutter_contrast: f32,
    pub distractors: Distractors,
    /// Standard deviation of additive Gaussian noise, gray levels.
    pub noise_sigma: f32,
    /// Samples per pixel along each axis (1 = no anti-aliasing, at most
    /// [`MAX_SUPERSAMPLE`]).
    pub supersample: u32,
    /// Nearest depth drawn, metres.
    pub near: f64,
    pub seed: u64,
}

impl Default for RenderConfig {
    fn default() -> Self {
        RenderConfig {
            lighting: Lighting::default(),
            background: 60.0,
            clutter: 0,
            clutter_contrast: 40.0,
            distractors: Distractors::default(),
            noise_sigma: 2.0,
            supersample: 2,
            near: 0.01,
            seed: 1,
        }
    }
}

/// A camera of the rig with its image size.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraView {
    pub camera: Camera,
    pub width: u32,
    pub height: u32,
}

/// Draws scenes; keeps per-camera backgrounds and buffers between frames.
#[derive(Debug)]
pub struct Renderer {
    config: RenderConfig,
    cache: Vec<Option<CameraCache>>,
}

struct CameraCache {
    width: u32,
    height: u32,
    /// Supersampled background colour (clutter and background distractors).
    background: Vec<f32>,
    target: raster::Target,
}

impl std::fmt::Debug for CameraCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "CameraCache({}x{})", self.width, self.height)
    }
}

/// A seed mixing the configuration seed with a camera and frame number.
fn mix(seed: u64, a: u64, b: u64) -> u64 {
    let mut x =
        seed ^ a.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ b.wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
    x ^= x >> 31;
    x = x.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x ^ (x >> 29)
}

impl Renderer {
    pub fn new(config: RenderConfig) -> Renderer {
        Renderer {
            config,
            cache: Vec::new(),
        }
    }

    pub fn config(&self) -> &RenderConfig {
        &self.config
    }

    fn cache_for(&mut self, index: usize, width: u32, height: u32) -> &mut CameraCache {
        if self.cache.len() <= index {
            self.cache.resize_with(index + 1, || None);
        }
        let config = self.config;
        let slot = &mut self.cache[index];
        if slot
            .as_ref()
            .is_some_and(|c| c.width != width || c.height != height)
        {
            *slot = None;
        }
        slot.get_or_insert_with(|| {
            let s = config.supersample.clamp(1, MAX_SUPERSAMPLE) as usize;
            let (w, h) = (width as usize * s, height as usize * s);
            let mut rng = ChaCha8Rng::seed_from_u64(mix(config.seed, index as u64 + 1, u64::MAX));
            let mut background = vec![config.background; w * h];
            clutter::rectangles(
                &mut background,
                w,
                h,
                config.clutter,
                config.background,
                config.clutter_contrast,
                &mut rng,
            );
            let d = &config.distractors;
            if !d.in_front && !d.per_frame {
                clutter::lines(&mut background, w, h, s as f32, d, &mut rng);
            }
            CameraCache {
                width,
                height,
                background,
                target: raster::Target::new(w, h),
            }
        })
    }

    /// Render `objects` as seen by camera `index` of the rig, for frame `frame`.
    pub fn render(
        &mut self,
        view: &CameraView,
        index: usize,
        objects: &[SceneObject],
        frame: u64,
    ) -> GrayImage {
        let config = self.config;
        let s = config.supersample.clamp(1, MAX_SUPERSAMPLE);
        if view.width == 0 || view.height == 0 {
            return GrayImage::new(view.width, view.height);
        }
        let cache = self.cache_for(index, view.width, view.height);
        let target = &mut cache.target;
        target.color.copy_from_slice(&cache.background);
        target.clear_depth();
        let cam = &view.camera;
        let sf = s as f64;
        // Target pixel centres are integers: x_t = (u + 0.5) s - 0.5.
        let screen = raster::Screen {
            fx: cam.fx * sf,
            fy: cam.fy * sf,
            cx: (cam.u0 + 0.5) * sf - 0.5,
            cy: (cam.v0 + 0.5) * sf - 0.5,
            near: config.near,
        };
        let camera_from_world = cam.pose();
        let centre = cam.center();
        let light = config.lighting.towards_light.into_inner();
        let mut scratch = Vec::with_capacity(4);
        let mut corners = Vec::new();
        for obj in objects.iter().filter(|o| obj_seen(o, index)) {
            let camera_from_object = camera_from_world * obj.pose;
            corners.clear();
            corners.extend(obj.mesh.vertices.iter().map(|p| camera_from_object * p));
            for (t, &albedo) in obj.mesh.triangles.iter().zip(&obj.mesh.albedo) {
                let Some(tri) = triangle(&corners, t) else {
                    continue;
                };
                // Shade with the world normal of the side facing the camera.
                let (a, b, c) = (
                    obj.mesh.vertices[t[0] as usize],
                    obj.mesh.vertices[t[1] as usize],
                    obj.mesh.vertices[t[2] as usize],
                );
                let Some(n) = (b - a).cross(&(c - a)).try_normalize(0.0) else {
                    continue;
                };
                let mut n = obj.pose.rotation * n;
                let at = obj.pose * a;
                if n.dot(&(centre - at)) < 0.0 {
                    n = -n;
                }
                let lambert = n.dot(&light).max(0.0) as f32;
                let value =
                    255.0 * albedo * (config.lighting.ambient + config.lighting.diffuse * lambert);
                raster::draw_triangle(target, &screen, &tri, value, &mut scratch);
            }
        }
        let mut rng = ChaCha8Rng::seed_from_u64(mix(config.seed, index as u64 + 1, frame));
        let d = config.distractors;
        let mut out = downsample(
            &target.color,
            view.width as usize,
            view.height as usize,
            s as usize,
        );
        if d.count > 0 && (d.in_front || d.per_frame) {
            clutter::lines(
                &mut out,
                view.width as usize,
                view.height as usize,
                1.0,
                &d,
                &mut rng,
            );
        }
        to_image(&out, view.width, view.height, config.noise_sigma, &mut rng)
    }

    /// Render every camera of a rig.
    pub fn render_all(
        &mut self,
        views: &[CameraView],
        objects: &[SceneObject],
        frame: u64,
    ) -> Vec<GrayImage> {
        views
            .iter()
            .enumerate()
            .map(|(i, v)| self.render(v, i, objects, frame))
            .collect()
    }
}

fn obj_seen(o: &SceneObject, index: usize) -> bool {
    o.seen_by(index)
}

fn triangle(corners: &[Point3<f64>], t: &[u32; 3]) -> Option<[Point3<f64>; 3]> {
    Some([
        *corners.get(t[0] as usize)?,
        *corners.get(t[1] as usize)?,
        *corners.get(t[2] as usize)?,
    ])
}

/// Box-filter `s x s` blocks.
fn downsample(color: &[f32], w: usize, h: usize, s: usize) -> Vec<f32> {
    if s == 1 {
        return color.to_vec();
    }
    let ws = w * s;
    let norm = 1.0 / (s * s) as f32;
    let mut out = vec![0.0f32; w * h];
    for (o, block) in out.chunks_exact_mut(w).zip(color.chunks_exact(ws * s)) {
        for row in block.chunks_exact(ws) {
            if s == 2 {
                for (v, pair) in o.iter_mut().zip(row.chunks_exact(2)) {
                    *v += pair[0] + pair[1];
                }
            } else {
                for (v, cell) in o.iter_mut().zip(row.chunks_exact(s)) {
                    *v += cell.iter().sum::<f32>();
                }
            }
        }
        o.iter_mut().for_each(|v| *v *= norm);
    }
    out
}

/// Add noise and quantise. The Gaussian is approximated by a sum of four
/// uniforms (Irwin-Hall), which is plenty for sensor noise and cheap.
fn to_image(values: &[f32], w: u32, h: u32, sigma: f32, rng: &mut ChaCha8Rng) -> GrayImage {
    let mut data = Vec::with_capacity(values.len());
    if sigma > 0.0 {
        // Var of a sum of 4 U(0,1) is 1/3.
        let k = sigma * 3f32.sqrt() / 65535.0;
        for &v in values {
            let r: u64 = rng.random();
            let sum = (r & 0xFFFF) + ((r >> 16) & 0xFFFF) + ((r >> 32) & 0xFFFF) + (r >> 48);
            let noise = (sum as f32 - 2.0 * 65535.0) * k;
            data.push((v + noise).round().clamp(0.0, 255.0) as u8);
        }
    } else {
        data.extend(values.iter().map(|v| v.round().clamp(0.0, 255.0) as u8));
    }
    // Sizes match by construction; an empty image if they ever do not.
    GrayImage::from_raw(w, h, data).unwrap_or_else(|| GrayImage::new(w, h))
}

#[cfg(test)]
mod tests;
