//! The synthetic camera source: the renderer drawing a scene every frame.

use super::{FrameSet, FrameSource, SourceError};
use crate::render::{CameraView, Renderer, SceneObject};
use nalgebra::Isometry3;

/// Moves the scene for frame `seq`; returns `false` when the sequence ends.
pub type SceneUpdate = Box<dyn FnMut(u64, &mut [SceneObject]) -> bool + Send>;

/// Renders `objects` from every camera each frame, after `update` has posed
/// them for that frame. Frames for which `drop` is true are skipped (their
/// sequence numbers are used up), to exercise dropped-frame handling.
pub struct SyntheticSource {
    renderer: Renderer,
    views: Vec<CameraView>,
    objects: Vec<SceneObject>,
    update: SceneUpdate,
    drop: Option<Box<dyn FnMut(u64) -> bool + Send>>,
    frame_rate: f64,
    next: u64,
}

impl SyntheticSource {
    /// A source driven by a closure (see [`SceneUpdate`]). 25 frames a second.
    pub fn new(
        renderer: Renderer,
        views: Vec<CameraView>,
        objects: Vec<SceneObject>,
        update: impl FnMut(u64, &mut [SceneObject]) -> bool + Send + 'static,
    ) -> SyntheticSource {
        SyntheticSource {
            renderer,
            views,
            objects,
            update: Box::new(update),
            drop: None,
            frame_rate: 25.0,
            next: 0,
        }
    }

    /// A source that moves object `index` along `poses`, one per frame, and
    /// ends after the last.
    pub fn with_trajectory(
        renderer: Renderer,
        views: Vec<CameraView>,
        objects: Vec<SceneObject>,
        index: usize,
        poses: Vec<Isometry3<f64>>,
    ) -> SyntheticSource {
        SyntheticSource::new(renderer, views, objects, move |seq, objs| {
            match (poses.get(seq as usize), objs.get_mut(index)) {
                (Some(p), Some(o)) => {
                    o.pose = *p;
                    true
                }
                _ => false,
            }
        })
    }

    /// Frames per second (timestamps are `seq / frame_rate`).
    pub fn with_frame_rate(mut self, hz: f64) -> SyntheticSource {
        self.frame_rate = hz;
        self
    }

    /// Skip the frames for which `drop(seq)` is true.
    pub fn dropping(mut self, drop: impl FnMut(u64) -> bool + Send + 'static) -> SyntheticSource {
        self.drop = Some(Box::new(drop));
        self
    }

    /// The cameras.
    pub fn views(&self) -> &[CameraView] {
        &self.views
    }

    /// The scene as posed for the latest frame (ground truth for tests).
    pub fn objects(&self) -> &[SceneObject] {
        &self.objects
    }
}

impl FrameSource for SyntheticSource {
    fn next_frame(&mut self) -> Result<Option<FrameSet>, SourceError> {
        loop {
            let seq = self.next;
            self.next += 1;
            if !(self.update)(seq, &mut self.objects) {
                return Ok(None);
            }
            if self.drop.as_mut().is_some_and(|d| d(seq)) {
                continue;
            }
            let images = self.renderer.render_all(&self.views, &self.objects, seq);
            return Ok(Some(FrameSet {
                seq,
                timestamp: seq as f64 / self.frame_rate,
                images,
            }));
        }
    }

    fn camera_count(&self) -> usize {
        self.views.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Camera;
    use crate::render::{Mesh, RenderConfig};
    use crate::source::{Gap, Monitored};
    use nalgebra::{Point3, Vector3};

    fn views() -> Vec<CameraView> {
        [Point3::new(1.0, 0.0, 0.3), Point3::new(0.0, 1.0, 0.3)]
            .iter()
            .map(|eye| CameraView {
                camera: Camera::look_at(
                    eye,
                    &Point3::origin(),
                    &Vector3::z(),
                    300.0,
                    300.0,
                    80.0,
                    60.0,
                )
                .unwrap(),
                width: 160,
                height: 120,
            })
            .collect()
    }

    fn cube() -> SceneObject {
        SceneObject::new(
            Mesh::cuboid(Vector3::new(0.05, 0.05, 0.05), 0.9),
            Isometry3::identity(),
        )
    }

    #[test]
    fn trajectory_source_renders_each_pose_then_ends() {
        let poses: Vec<_> = (0..3)
            .map(|i| Isometry3::translation(0.0, 0.0, 0.02 * i as f64))
            .collect();
        let mut src = SyntheticSource::with_trajectory(
            Renderer::new(RenderConfig::default()),
            views(),
            vec![cube()],
            0,
            poses.clone(),
        );
        assert_eq!(src.camera_count(), 2);
        let mut frames = Vec::new();
        while let Some(f) = src.next_frame().unwrap() {
            assert_eq!(src.objects()[0].pose, poses[f.seq as usize]);
            frames.push(f);
        }
        assert_eq!(frames.len(), 3);
        assert_eq!(frames[2].seq, 2);
        assert!((frames[1].timestamp - 0.04).abs() < 1e-12);
        assert_eq!(frames[0].images.len(), 2);
        assert_eq!(frames[0].images[0].dimensions(), (160, 120));
        assert_ne!(frames[0].images[0], frames[2].images[0], "the cube moved");
        assert!(src.next_frame().unwrap().is_none());
    }

    #[test]
    fn dropped_frames_are_detected_by_sequence() {
        let src = SyntheticSource::new(
            Renderer::new(RenderConfig::default()),
            views(),
            vec![cube()],
            |seq, _| seq < 10,
        )
        .dropping(|seq| seq == 3 || seq == 4 || seq == 8);
        let mut m = Monitored::new(src);
        let mut gaps = Vec::new();
        while let Some(f) = m.next_frame().unwrap() {
            gaps.push((f.seq, m.last_gap));
        }
        assert_eq!(gaps.len(), 7);
        assert!(gaps.contains(&(5, Gap::Dropped(2))));
        assert!(gaps.contains(&(9, Gap::Dropped(1))));
        assert_eq!(m.monitor.dropped, 3);
    }
}
