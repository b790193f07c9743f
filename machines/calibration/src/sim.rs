//! Simulation support: a Puma that is not perfectly accurate, three cameras
//! like the thesis's, the calibration point set, and the observations.
//!
//! The "true" arm differs from the nominal DH table in the way section 4.3.2
//! models it, so that the world-point models can be judged fairly:
//!
//! - [`LocalBiases`]: every one of the 24 joint angles and DH parameters
//!   carries a bias that varies smoothly over the workcell (gravity loading,
//!   gear eccentricity, warping: the thesis's "spatially correlated biases"),
//!   with the standard deviations of section 4.3.2
//!   ([`SimConfig::local_biases`]) and the correlation `exp(-l / lambda)`
//!   between tool positions `l` apart, `lambda` =
//!   [`SimConfig::deflection_coherence`] (0.5 m). This is the deflection of
//!   the tool tip; its covariance is what the correlated model assumes.
//! - A small constant error of every DH parameter
//!   ([`SimConfig::kinematic_errors`]), the residual of a kinematic
//!   calibration, correlated over the whole workcell.
//! - Optionally ([`SimConfig::deflection_rms`], default zero) an extra smooth
//!   Cartesian deflection that no model knows about, to see what happens when
//!   the robot is worse than its model.
//!
//! The controller and the calibration only know the nominal table.

use crate::bundle::Observation;
use crate::pinhole::{self, CameraVector};
use crate::robot::{KinematicSigmas, tip_covariance};
use crate::tip::ConeTool;
use kinematics::{DhParam, DhTable, Joints, Puma560};
use nalgebra::{
    Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector2, Vector3,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

/// A smooth random vector field `d(x) = sum_k a_k cos(w_k . x + phi_k)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Deflection {
    waves: Vec<(Vector3<f64>, f64, Vector3<f64>)>,
}

impl Deflection {
    /// No deflection.
    pub fn none() -> Self {
        Deflection { waves: Vec::new() }
    }

    /// A field with RMS magnitude `rms` (metres) and correlation
    /// `exp(-l^2 / (2 coherence^2))` between points `l` apart.
    pub fn random(rms: f64, coherence: f64, waves: usize, rng: &mut impl Rng) -> Self {
        let freq = Normal::new(0.0, 1.0 / coherence)
            .unwrap_or_else(|_| Normal::new(0.0, 1.0).expect("unit normal"));
        // E|d|^2 = waves * 3 s^2 / 2.
        let s = rms * (2.0 / (3.0 * waves.max(1) as f64)).sqrt();
        let amp =
            Normal::new(0.0, s).unwrap_or_else(|_| Normal::new(0.0, 0.0).expect("zero normal"));
        let waves = (0..waves)
            .map(|_| {
                let w = Vector3::from_fn(|_, _| freq.sample(rng));
                let phi = rng.random_range(0.0..std::f64::consts::TAU);
                let a = Vector3::from_fn(|_, _| amp.sample(rng));
                (w, phi, a)
            })
            .collect();
        Deflection { waves }
    }

    pub fn at(&self, x: &Vector3<f64>) -> Vector3<f64> {
        self.waves
            .iter()
            .map(|(w, phi, a)| a * (w.dot(x) + phi).cos())
            .sum()
    }
}

/// Position-dependent biases of the arm's 24 kinematic parameters: for
/// parameter `k`, a Gaussian random field `b_k(x)` over the tool position
/// with variance `s_k^2` and correlation `exp(-|x - x'| / lambda)`.
///
/// Drawn as random Fourier features: `b_k(x) = sqrt(2/M) sum_m a_mk cos(w_m .
/// x + phi_m)` with `a_mk ~ N(0, s_k^2)`, `phi_m` uniform and `w_m` from the
/// kernel's spectral density, which for `exp(-r/lambda)` in three dimensions
/// is the multivariate Cauchy: `w = g / (lambda |n|)` with `g ~ N(0, I3)`,
/// `n ~ N(0, 1)`. The field's covariance is the exponential kernel exactly in
/// expectation over draws.
#[derive(Clone, Debug, PartialEq)]
pub struct LocalBiases {
    /// `(w_m, phi_m, a_m)`, `a_m` indexed by [`DhParam::column`].
    waves: Vec<(Vector3<f64>, f64, Vec<f64>)>,
}

impl LocalBiases {
    /// No biases.
    pub fn none() -> Self {
        LocalBiases { waves: Vec::new() }
    }

    /// A field for a `dof`-link arm with per-parameter sigmas `sigmas` and
    /// coherence length `coherence` (metres), from `waves` features.
    pub fn random(
        dof: usize,
        sigmas: &KinematicSigmas,
        coherence: f64,
        waves: usize,
        rng: &mut impl Rng,
    ) -> Self {
        let unit = Normal::new(0.0, 1.0).expect("unit normal");
        let scale = (2.0 / waves.max(1) as f64).sqrt();
        let lambda = if coherence > 0.0 { coherence } else { 1.0 };
        let waves = (0..waves)
            .map(|_| {
                let n: f64 = unit.sample(rng);
                let g = Vector3::from_fn(|_, _| unit.sample(rng));
                let w = g / (lambda * n.abs().max(1e-12));
                let phi = rng.random_range(0.0..std::f64::consts::TAU);
                let a = (0..4 * dof)
                    .map(|c| {
                        let which = DhParam::ALL[c % 4];
                        scale * sigmas.of(which) * unit.sample(rng)
                    })
                    .collect();
                (w, phi, a)
            })
            .collect();
        LocalBiases { waves }
    }

    /// The parameter biases at tool position `x`, indexed by [`DhParam::column`].
    pub fn at(&self, x: &Vector3<f64>, dof: usize) -> Vec<f64> {
        let mut out = vec![0.0; 4 * dof];
        for (w, phi, a) in &self.waves {
            let c = (w.dot(x) + phi).cos();
            for (o, ak) in out.iter_mut().zip(a) {
                *o += ak * c;
            }
        }
        out
    }

    /// `table` with the biases at `x` added.
    pub fn apply(&self, x: &Vector3<f64>, table: &DhTable) -> DhTable {
        let mut out = table.clone();
        let b = self.at(x, table.dof());
        for link in 0..table.dof() {
            for which in DhParam::ALL {
                *out.param_mut(link, which) += b[which.column(link)];
            }
        }
        out
    }
}

/// The simulated arm: what it really does, and what its controller believes.
#[derive(Clone, Debug)]
pub struct TruePuma {
    /// The model the controller and the calibration use.
    pub nominal: Puma560,
    /// The arm's real geometry.
    pub actual: DhTable,
    /// The position-dependent parameter biases.
    pub biases: LocalBiases,
    /// An extra Cartesian deflection no model knows about.
    pub deflection: Deflection,
}

impl TruePuma {
    /// Perturb every DH parameter of `nominal` by a draw from `sigmas` and add
    /// a deflection field.
    pub fn perturbed(
        nominal: Puma560,
        sigmas: &KinematicSigmas,
        deflection: Deflection,
        rng: &mut impl Rng,
    ) -> Self {
        let mut actual = nominal.table.clone();
        let unit = Normal::new(0.0, 1.0).expect("unit normal");
        for link in 0..actual.dof() {
            for which in DhParam::ALL {
                *actual.param_mut(link, which) += sigmas.of(which) * unit.sample(rng);
            }
        }
        TruePuma {
            nominal,
            actual,
            biases: LocalBiases::none(),
            deflection,
        }
    }

    /// The same arm with position-dependent parameter biases.
    pub fn with_local_biases(mut self, biases: LocalBiases) -> Self {
        self.biases = biases;
        self
    }

    /// Where the tool really is at joints `q`: the actual table with the
    /// biases at the (nominal) tool position, plus the extra deflection.
    pub fn true_tool_pose(&self, q: &Joints) -> Isometry3<f64> {
        let at = self.nominal.forward(q).translation.vector;
        let pose = self
            .biases
            .apply(&at, &self.actual)
            .forward(q.as_slice())
            .unwrap_or_else(|_| Isometry3::identity());
        let d = self.deflection.at(&pose.translation.vector);
        Isometry3::from_parts(
            Translation3::from(pose.translation.vector + d),
            pose.rotation,
        )
    }

    /// Where the controller believes it is (nominal forward kinematics).
    pub fn measured_tool_pose(&self, q: &Joints) -> Isometry3<f64> {
        self.nominal.forward(q)
    }
}

/// A simulated camera with its image size.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimCamera {
    pub params: CameraVector,
    pub width: u32,
    pub height: u32,
}

/// Settings of the simulated calibration experiment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SimConfig {
    pub seed: u64,
    /// Calibration points (the thesis used 80, 27 of them a 10 cm cube).
    pub points: usize,
    /// Points of the tight cube (3 x 3 x 3 = 27, the last ones visited).
    pub cube_points: usize,
    pub cube_size: f64,
    /// RMS of the extra, unmodelled Cartesian deflection, metres (default 0).
    pub deflection_rms: f64,
    /// Coherence length of the local biases (and of the extra deflection), metres.
    pub deflection_coherence: f64,
    /// Sigmas of the position-dependent parameter biases (section 4.3.2's).
    pub local_biases: KinematicSigmas,
    /// Sigmas of the constant DH parameter errors of the true arm.
    pub kinematic_errors: KinematicSigmas,
    /// Image noise for synthetic observations, pixels.
    pub image_sigma: f64,
    /// Flange to tool-apex distance, metres.
    pub tool_offset: f64,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            seed: 4,
            points: 80,
            cube_points: 27,
            cube_size: 0.1,
            deflection_rms: 0.0,
            deflection_coherence: 0.5,
            local_biases: KinematicSigmas::default(),
            kinematic_errors: KinematicSigmas::default().scaled(0.1),
            image_sigma: 0.1,
            tool_offset: 0.15,
        }
    }
}

/// One visited calibration point.
#[derive(Clone, Debug, PartialEq)]
pub struct SimPoint {
    pub joints: Joints,
    /// Where the robot says the apex is (nominal kinematics).
    pub measured: Vector3<f64>,
    /// Where it really is.
    pub truth: Vector3<f64>,
    /// The robot's covariance block for `measured`.
    pub covariance: Matrix3<f64>,
    /// Tool poses, believed and true (apex at the tool origin).
    pub measured_pose: Isometry3<f64>,
    pub true_pose: Isometry3<f64>,
}

/// The whole simulated workcell.
#[derive(Clone, Debug)]
pub struct SimScene {
    pub config: SimConfig,
    pub cameras: Vec<SimCamera>,
    pub robot: TruePuma,
    pub tool: ConeTool,
    pub points: Vec<SimPoint>,
}

/// The thesis's Table 4.1 Tsai-tile intrinsics, used as the simulated truth.
pub const THESIS_INTRINSICS: [[f64; 4]; 3] = [
    [3153.0, 3117.0, 438.0, 398.0],
    [2784.0, 2757.0, 414.0, 378.0],
    [3234.0, 3189.0, 388.0, 385.0],
];

/// The centre of the calibration volume, world (robot base) frame.
pub const WORK_CENTRE: [f64; 3] = [0.45, 0.15, -0.25];

fn thesis_cameras() -> Vec<SimCamera> {
    let centre = Point3::from(WORK_CENTRE);
    // (azimuth, elevation, distance): three views around the front of the arm.
    let placements = [(-35f64, 30f64, 3.0), (10.0, 40.0, 2.7), (60.0, 25.0, 3.1)];
    placements
        .iter()
        .zip(THESIS_INTRINSICS)
        .map(|(&(az, el, dist), k)| {
            let (az, el) = (az.to_radians(), el.to_radians());
            let eye =
                centre + Vector3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin()) * dist;
            let cam = vision::Camera::look_at(&eye, &centre, &Vector3::z(), k[0], k[1], k[2], k[3])
                .expect("fixed, non-degenerate placement");
            SimCamera {
                params: cam.params(),
                width: 768,
                height: 576,
            }
        })
        .collect()
}

/// The flange -> apex transform: the apex `offset` along the flange z axis,
/// the cone's axis pointing back at the flange.
pub fn tool_transform(offset: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(0.0, 0.0, offset),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
    )
}

/// Target positions: a spread over the volume, then the tight cube.
fn targets(config: &SimConfig, rng: &mut impl Rng) -> Vec<Vector3<f64>> {
    let c = Vector3::from(WORK_CENTRE);
    let cube = config.cube_points.min(27).min(config.points);
    let spread = config.points - cube;
    let mut out: Vec<Vector3<f64>> = (0..spread)
        .map(|_| {
            c + Vector3::new(
                rng.random_range(-0.2..0.2),
                rng.random_range(-0.22..0.22),
                rng.random_range(-0.15..0.15),
            )
        })
        .collect();
    let h = config.cube_size / 2.0;
    out.extend((0..cube).map(|k| {
        let idx = |d: usize| ((k / 3usize.pow(d as u32)) % 3) as f64 - 1.0;
        c + Vector3::new(idx(0), idx(1), idx(2)) * h
    }));
    out
}

fn in_image(cam: &SimCamera, x: &Vector3<f64>, margin: f64) -> bool {
    pinhole::project(&cam.params, x).is_some_and(|u| {
        u.x > margin
            && u.y > margin
            && u.x < cam.width as f64 - margin
            && u.y < cam.height as f64 - margin
    })
}

impl SimScene {
    /// The thesis-like workcell: three cameras, a Puma with errors, the
    /// calibration points the arm can reach and every camera sees.
    pub fn thesis(config: SimConfig) -> SimScene {
        let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
        let mut nominal = Puma560::nominal();
        nominal.table.tool = tool_transform(config.tool_offset);
        let deflection = Deflection::random(
            config.deflection_rms,
            config.deflection_coherence,
            24,
            &mut rng,
        );
        let dof = nominal.table.dof();
        let robot = TruePuma::perturbed(nominal, &config.kinematic_errors, deflection, &mut rng)
            .with_local_biases(LocalBiases::random(
                dof,
                &config.local_biases,
                config.deflection_coherence,
                256,
                &mut rng,
            ));
        let cameras = thesis_cameras();
        let tool = ConeTool::default();
        let mut points = Vec::new();
        let mut reference = Joints::new(0.0, -0.6, 0.3, 0.0, 0.8, 0.0);
        let sigmas = KinematicSigmas::default();
        let mut tries = 0;
        let mut wanted = targets(&config, &mut rng);
        let mut extra = ChaCha8Rng::seed_from_u64(config.seed ^ 0xA5A5);
        while let Some(target) = (!wanted.is_empty()).then(|| wanted.remove(0)) {
            tries += 1;
            if tries > 10 * config.points {
                break;
            }
            // Axis (apex -> base) mostly up, tilted up to ~15 degrees.
            let tilt = Vector3::new(
                extra.random_range(-0.25..0.25),
                extra.random_range(-0.25..0.25),
                1.0,
            );
            let rot = Rotation3::rotation_between(&Vector3::z(), &tilt)
                .unwrap_or_else(Rotation3::identity);
            let pose = Isometry3::from_parts(
                Translation3::from(target),
                UnitQuaternion::from_rotation_matrix(&rot),
            );
            let ok = robot
                .nominal
                .inverse_nearest(&pose, &reference)
                .ok()
                .and_then(|q| {
                    let measured_pose = robot.measured_tool_pose(&q);
                    let true_pose = robot.true_tool_pose(&q);
                    let measured = measured_pose.translation.vector;
                    let visible = cameras.iter().all(|c| in_image(c, &measured, 60.0));
                    let covariance = tip_covariance(&robot.nominal.table, q.as_slice(), &sigmas)?;
                    visible.then_some(SimPoint {
                        joints: q,
                        measured,
                        truth: true_pose.translation.vector,
                        covariance,
                        measured_pose,
                        true_pose,
                    })
                });
            match ok {
                Some(p) => {
                    reference = p.joints;
                    points.push(p);
                }
                None if points.len() + wanted.len() < config.points => {
                    // Replace an unreachable or unseen spread target.
                    let c = Vector3::from(WORK_CENTRE);
                    wanted.insert(
                        0,
                        c + Vector3::new(
                            extra.random_range(-0.15..0.15),
                            extra.random_range(-0.15..0.15),
                            extra.random_range(-0.1..0.1),
                        ),
                    );
                }
                None => {}
            }
        }
        SimScene {
            config,
            cameras,
            robot,
            tool,
            points,
        }
    }

    /// The true camera parameter vectors.
    pub fn true_cameras(&self) -> Vec<CameraVector> {
        self.cameras.iter().map(|c| c.params).collect()
    }

    /// Synthetic observations: the true tip projected by the true cameras
    /// plus Gaussian noise of `sigma` pixels.
    pub fn synthetic_observations(&self, sigma: f64, seed: u64) -> Vec<Observation> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let noise = Normal::new(0.0, sigma.max(0.0))
            .unwrap_or_else(|_| Normal::new(0.0, 0.0).expect("zero normal"));
        let mut out = Vec::new();
        for (i, p) in self.points.iter().enumerate() {
            for (j, c) in self.cameras.iter().enumerate() {
                if let Some(u) = pinhole::project(&c.params, &p.truth) {
                    let u = u + Vector2::new(noise.sample(&mut rng), noise.sample(&mut rng));
                    out.push(Observation {
                        camera: j,
                        point: i,
                        pixel: [u.x, u.y],
                    });
                }
            }
        }
        out
    }

    pub fn measured_points(&self) -> Vec<Vector3<f64>> {
        self.points.iter().map(|p| p.measured).collect()
    }

    pub fn point_covariances(&self) -> Vec<Matrix3<f64>> {
        self.points.iter().map(|p| p.covariance).collect()
    }
}

/// The renderer settings for calibration images: the thesis's black tool on
/// a light background, 2 grey levels of noise, 4x4 supersampling.
pub fn render_config(seed: u64) -> vision::render::RenderConfig {
    vision::render::RenderConfig {
        background: 200.0,
        noise_sigma: 2.0,
        supersample: 4,
        seed,
        ..vision::render::RenderConfig::default()
    }
}

/// An image of the tool at `world_from_tool` seen by `camera`.
pub fn render_tool(
    renderer: &mut vision::render::Renderer,
    camera: &SimCamera,
    index: usize,
    tool: &ConeTool,
    world_from_tool: &Isometry3<f64>,
    frame: u64,
) -> image::GrayImage {
    let view = vision::render::CameraView {
        camera: pinhole::camera(&camera.params),
        width: camera.width,
        height: camera.height,
    };
    let object = vision::render::SceneObject::new(tool.mesh(), *world_from_tool);
    renderer.render(&view, index, &[object], frame)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world_model::{WorldPointModel, information, world_covariance};
    use nalgebra::DVector;

    #[test]
    fn local_biases_have_the_sigmas_and_the_exponential_correlation() {
        let sigmas = KinematicSigmas::default();
        let lambda = 0.5;
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let x = Vector3::new(0.4, 0.1, -0.2);
        let dir = Vector3::new(1.0, 2.0, -2.0) / 3.0;
        let lags = [0.0, 0.25, 0.5, 1.0];
        let mut sums = [0.0; 4];
        let mut count = 0.0;
        for _ in 0..300 {
            let f = LocalBiases::random(6, &sigmas, lambda, 64, &mut rng);
            let b0 = f.at(&x, 6);
            for (k, l) in lags.iter().enumerate() {
                let bl = f.at(&(x + dir * *l), 6);
                for c in 0..24 {
                    let s = sigmas.of(DhParam::ALL[c % 4]);
                    sums[k] += b0[c] * bl[c] / (s * s);
                }
            }
            count += 24.0;
        }
        for (k, l) in lags.iter().enumerate() {
            let r = sums[k] / count;
            let want = (-l / lambda).exp();
            assert!((r - want).abs() < 0.08, "lag {l}: {r} vs {want}");
        }
        assert_eq!(LocalBiases::none().at(&x, 6), vec![0.0; 24]);
    }

    #[test]
    fn the_simulated_robot_error_is_about_what_the_correlated_model_says() {
        // e^T S^-1 e / 3n is ~1 when the error is drawn from S; the field's
        // cross-covariances are J_i C J_j^T rather than the model's
        // A_i A_j R(l), so allow a factor of ~2 either way.
        let scene = SimScene::thesis(SimConfig {
            points: 30,
            cube_points: 8,
            ..SimConfig::default()
        });
        let world = scene.measured_points();
        let e = DVector::from_iterator(
            3 * world.len(),
            scene
                .points
                .iter()
                .flat_map(|p| [0, 1, 2].map(|k| p.truth[k] - p.measured[k])),
        );
        let s = world_covariance(
            &world,
            &scene.point_covariances(),
            WorldPointModel::correlated(),
        )
        .unwrap();
        let chi = e.dot(&(information(&s).unwrap() * &e)) / e.len() as f64;
        assert!(chi > 0.3 && chi < 3.0, "chi2/dof {chi}");
        let rms = (e.norm_squared() / world.len() as f64).sqrt();
        assert!(rms > 0.1e-3 && rms < 2e-3, "robot error {rms} m");
    }
}
