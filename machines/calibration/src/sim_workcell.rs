//! The simulated workcell as a calibration session sees it: an arm that goes
//! to a point of the set at once, an operator who clicks the true tip with
//! [`ProcedureConfig::click_sigma`] of noise, cameras that render the cone
//! tool where the arm really is, and optionally covered cameras that see
//! nothing (for failure tests). The `rig calibrate` supervisor drives it.

use crate::procedure::{
    ProcedureConfig, VisitPoint, click_noise, simulated_clicks, simulated_visit_points,
};
use crate::sim::{SimScene, render_config, render_tool};
use image::GrayImage;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::Normal;

/// The simulated workcell of [`crate::sim`]: the arm moves at once,
/// the operator clicks the true tip with [`ProcedureConfig::click_sigma`] of
/// noise, the renderer draws the cone tool where the arm really is.
pub struct SimWorkcell {
    pub scene: SimScene,
    renderer: vision::render::Renderer,
    rng: ChaCha8Rng,
    noise: Normal<f64>,
    at: Option<usize>,
    /// Frames rendered, for distinct noise per frame.
    frames: u64,
    /// Cameras that see nothing (their images are blank, the operator cannot
    /// click): the failure tests' covered lens.
    pub blind: Vec<usize>,
}

impl SimWorkcell {
    pub fn new(scene: SimScene, config: &ProcedureConfig) -> Self {
        SimWorkcell {
            scene,
            renderer: vision::render::Renderer::new(render_config(config.seed)),
            rng: ChaCha8Rng::seed_from_u64(config.seed),
            noise: click_noise(config),
            at: None,
            frames: 0,
            blind: Vec::new(),
        }
    }

    /// The same workcell with camera `camera` covered.
    pub fn with_blind_camera(mut self, camera: usize) -> Self {
        self.blind.push(camera);
        self
    }
}

impl SimWorkcell {
    /// Every camera: `(name, width, height)`.
    pub fn cameras(&self) -> Vec<(String, u32, u32)> {
        self.scene
            .cameras
            .iter()
            .enumerate()
            .map(|(j, c)| (format!("cam{j}"), c.width, c.height))
            .collect()
    }

    /// The point set, as the controller reports it.
    pub fn visit_points(&self) -> Vec<VisitPoint> {
        simulated_visit_points(&self.scene)
    }

    /// Put the arm at point `point` (at once).
    pub fn move_to(&mut self, point: usize) -> Result<(), String> {
        if point >= self.scene.points.len() {
            return Err(format!(
                "no calibration point {point}: the set has {}",
                self.scene.points.len()
            ));
        }
        self.at = Some(point);
        Ok(())
    }

    /// The operator's clicks of the tip in every camera.
    pub fn click_tips(&mut self) -> Vec<Option<[f64; 2]>> {
        let Some(i) = self.at else {
            return vec![None; self.scene.cameras.len()];
        };
        let mut clicks = simulated_clicks(&self.scene, i, &self.noise, &mut self.rng);
        for &j in &self.blind {
            if let Some(c) = clicks.get_mut(j) {
                *c = None;
            }
        }
        clicks
    }

    /// Every camera's image of the tool where the arm is.
    pub fn capture(&mut self) -> Vec<Option<GrayImage>> {
        let Some(i) = self.at else {
            return vec![None; self.scene.cameras.len()];
        };
        self.frames += 1;
        let pose = self.scene.points[i].true_pose;
        let mut out = Vec::with_capacity(self.scene.cameras.len());
        for (j, cam) in self.scene.cameras.iter().enumerate() {
            let img = if self.blind.contains(&j) {
                GrayImage::new(cam.width, cam.height)
            } else {
                render_tool(
                    &mut self.renderer,
                    cam,
                    j,
                    &self.scene.tool,
                    &pose,
                    self.frames,
                )
            };
            out.push(Some(img));
        }
        out
    }
}
