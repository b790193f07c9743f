use super::*;
use crate::model::ObjectModel;
use nalgebra::Point2;

fn view() -> CameraView {
    let camera = Camera::look_at(
        &Point3::new(0.0, 0.0, 1.0),
        &Point3::origin(),
        &Vector3::y(),
        800.0,
        800.0,
        319.5,
        239.5,
    )
    .unwrap();
    CameraView {
        camera,
        width: 640,
        height: 480,
    }
}

fn clean() -> RenderConfig {
    RenderConfig {
        noise_sigma: 0.0,
        supersample: 1,
        ..RenderConfig::default()
    }
}

fn pixel(img: &GrayImage, p: Point2<f64>) -> u8 {
    img.get_pixel(p.x.round() as u32, p.y.round() as u32).0[0]
}

#[test]
fn faces_are_lambertian() {
    let v = view();
    let cube = SceneObject::new(
        Mesh::cuboid(Vector3::new(0.1, 0.1, 0.1), 0.8),
        Isometry3::identity(),
    );
    let cfg = clean();
    let img = Renderer::new(cfg).render(&v, 0, &[cube], 0);
    // The +z face faces the camera (which sits on +z).
    let n = Vector3::z();
    let l = cfg.lighting.towards_light.into_inner();
    let expected =
        255.0 * 0.8 * (cfg.lighting.ambient + cfg.lighting.diffuse * n.dot(&l).max(0.0) as f32);
    let centre = v.camera.project(&Point3::new(0.0, 0.0, 0.1)).unwrap();
    assert_eq!(pixel(&img, centre) as f32, expected.round());
    // Outside: background.
    assert_eq!(img.get_pixel(5, 5).0[0], cfg.background as u8);
}

#[test]
fn supersampled_edges_land_at_subpixel_positions() {
    let v = view();
    // A large plane whose right edge is at x = 0.05 m, z = 0: u = 319.5 + 40 = 359.5 + shift.
    for shift in [0.0, 0.25, 0.5, 0.75] {
        let edge_u = 359.5 + shift;
        let x_edge = (edge_u - 319.5) / 800.0;
        let model = ObjectModel::new(
            vec![
                Point3::new(-0.2, -0.2, 0.0),
                Point3::new(x_edge, -0.2, 0.0),
                Point3::new(x_edge, 0.2, 0.0),
                Point3::new(-0.2, 0.2, 0.0),
            ],
            vec![(vec![0, 1, 2, 3], None)],
            &[],
        )
        .unwrap();
        let cfg = RenderConfig {
            supersample: 4,
            background: 0.0,
            ..clean()
        };
        let lit = (255.0
            * (cfg.lighting.ambient + cfg.lighting.diffuse * cfg.lighting.towards_light.z as f32))
            .round();
        let img = Renderer::new(cfg).render(
            &v,
            0,
            &[SceneObject::new(
                Mesh::from_model(&model, 1.0),
                Isometry3::identity(),
            )],
            0,
        );
        // Sum of coverage along the row gives the edge position.
        let row = 240;
        let covered: f32 = (300..420)
            .map(|x| img.get_pixel(x, row).0[0] as f32 / lit)
            .sum();
        let measured_edge = 299.5 + covered;
        assert!(
            (measured_edge as f64 - edge_u).abs() < 0.15,
            "shift {shift}: {measured_edge} vs {edge_u}"
        );
    }
}

#[test]
fn rendering_is_seeded() {
    let v = view();
    let cfg = RenderConfig {
        clutter: 20,
        distractors: Distractors {
            count: 10,
            ..Distractors::default()
        },
        noise_sigma: 3.0,
        ..RenderConfig::default()
    };
    let cube = SceneObject::new(
        Mesh::cuboid(Vector3::new(0.1, 0.1, 0.1), 0.8),
        Isometry3::identity(),
    );
    let objs = [cube];
    let a = Renderer::new(cfg).render(&v, 0, &objs, 7);
    let b = Renderer::new(cfg).render(&v, 0, &objs, 7);
    let c = Renderer::new(cfg).render(&v, 0, &objs, 8);
    let other_seed = Renderer::new(RenderConfig { seed: 2, ..cfg }).render(&v, 0, &objs, 7);
    assert_eq!(a, b);
    assert_ne!(a, c);
    assert_ne!(a, other_seed);
}

#[test]
fn noise_has_the_requested_spread() {
    let v = view();
    let cfg = RenderConfig {
        noise_sigma: 5.0,
        background: 100.0,
        ..clean()
    };
    let img = Renderer::new(cfg).render(&v, 0, &[], 0);
    let n = img.as_raw().len() as f64;
    let mean = img.as_raw().iter().map(|&x| x as f64).sum::<f64>() / n;
    let var = img
        .as_raw()
        .iter()
        .map(|&x| (x as f64 - mean).powi(2))
        .sum::<f64>()
        / n;
    assert!((mean - 100.0).abs() < 0.1, "{mean}");
    // Quantisation adds 1/12.
    assert!((var.sqrt() - 5.0).abs() < 0.2, "{}", var.sqrt());
}

#[test]
fn clutter_and_distractors_change_the_background_only_where_drawn() {
    let v = view();
    let plain = Renderer::new(clean()).render(&v, 0, &[], 0);
    let busy_cfg = RenderConfig {
        clutter: 30,
        distractors: Distractors {
            count: 30,
            ..Distractors::default()
        },
        ..clean()
    };
    let busy = Renderer::new(busy_cfg).render(&v, 0, &[], 0);
    let changed = plain
        .as_raw()
        .iter()
        .zip(busy.as_raw())
        .filter(|(a, b)| a != b)
        .count();
    assert!(
        changed > 1000 && changed < plain.as_raw().len(),
        "{changed}"
    );
    // Front distractors cross the objects too.
    let cube = SceneObject::new(
        Mesh::cuboid(Vector3::new(0.15, 0.15, 0.1), 0.8),
        Isometry3::identity(),
    );
    let front_cfg = RenderConfig {
        distractors: Distractors {
            count: 200,
            in_front: true,
            ..Distractors::default()
        },
        ..clean()
    };
    let with = Renderer::new(front_cfg).render(&v, 0, std::slice::from_ref(&cube), 0);
    let without = Renderer::new(clean()).render(&v, 0, &[cube], 0);
    let centre = v.camera.project(&Point3::new(0.0, 0.0, 0.1)).unwrap();
    let (cx, cy) = (centre.x as u32, centre.y as u32);
    let diff_on_cube = (cx - 100..cx + 100)
        .flat_map(|x| (cy - 100..cy + 100).map(move |y| (x, y)))
        .filter(|&(x, y)| with.get_pixel(x, y) != without.get_pixel(x, y))
        .count();
    assert!(diff_on_cube > 100, "{diff_on_cube}");
}

#[test]
fn occluders_can_be_limited_to_one_camera() {
    let v = view();
    let target = SceneObject::new(
        Mesh::cuboid(Vector3::new(0.05, 0.05, 0.05), 0.9),
        Isometry3::identity(),
    );
    let occluder = SceneObject {
        cameras: Some(vec![1]),
        ..SceneObject::new(
            Mesh::cuboid(Vector3::new(0.02, 0.02, 0.02), 0.1),
            Isometry3::translation(0.0, 0.0, 0.5),
        )
    };
    let objs = [target, occluder];
    let mut r = Renderer::new(clean());
    let imgs = r.render_all(&[v, v], &objs, 0);
    let centre = v.camera.project(&Point3::new(0.0, 0.0, 0.05)).unwrap();
    assert!(pixel(&imgs[0], centre) > 150);
    assert!(pixel(&imgs[1], centre) < 50);
}

#[test]
fn cone_tool_is_dark_on_a_light_background_with_its_apex_in_place() {
    let v = view();
    let tool = ConeTool::default();
    let apex = Point3::new(0.02, -0.01, 0.0);
    let axis = Vector3::new(1.0, 1.0, 0.0);
    let obj = SceneObject::new(tool.mesh(), ConeTool::pose(&apex, &axis));
    let cfg = RenderConfig {
        background: 200.0,
        ..clean()
    };
    let img = Renderer::new(cfg).render(&v, 0, &[obj], 0);
    let along = |d: f64| v.camera.project(&(apex + axis.normalize() * d)).unwrap();
    assert!(pixel(&img, along(0.01)) < 60, "inside the cone");
    assert!(pixel(&img, along(0.08)) < 60, "on the shaft");
    assert!(pixel(&img, along(-0.005)) > 190, "before the apex");
    let beside = v
        .camera
        .project(&(apex + Vector3::new(0.02, -0.02, 0.0)))
        .unwrap();
    assert!(pixel(&img, beside) > 190, "beside the cone");
}

#[test]
fn geometry_around_the_camera_does_not_break_rendering() {
    let v = view();
    // A big box enclosing the camera: every triangle crosses or is near the near plane.
    let room = SceneObject::new(
        Mesh::cuboid(Vector3::new(2.0, 2.0, 2.0), 0.5),
        Isometry3::identity(),
    );
    let img = Renderer::new(clean()).render(&v, 0, &[room], 0);
    assert_eq!(img.dimensions(), (640, 480));
    // The far wall fills the view.
    assert_ne!(img.get_pixel(320, 240).0[0], clean().background as u8);
}
