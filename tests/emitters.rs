//! Emissive shapes: the loader tells each area light what shape it is, and that shape (not a
//! guess from the vertices) picks its sampling technique.

use std::path::Path;

use strata::light::Light;
use strata::scene;

use crate::util;

/// `(is_rectangle, is_sphere)` of each area light of the floor scene (`tests/fixtures/floor.toml`,
/// whose floor does not emit) with these emissive shapes (material `light`).
fn techniques(shapes: &str) -> Vec<(bool, bool)> {
    let scene = util::floor_scene(shapes);
    scene
        .world
        .lights
        .lights
        .iter()
        .filter_map(|l| match l {
            Light::Area(a) => Some((a.is_rectangle(), a.is_sphere())),
            _ => None,
        })
        .collect()
}

const RECT: &str = "[[-0.2580, 1, -0.5031], [0.6080, 1, -0.0031], [0.2580, 1, 0.6031], [-0.6080, 1, 0.1031]]";

#[test]
fn quads_are_rectangles_only_when_they_stay_rectangles() {
    let quad = |extra: &str| {
        format!("[[shapes]]\ntype = \"quad\"\nmaterial = \"light\"\nvertices = {RECT}\n{extra}")
    };
    let cases = [
        ("", true),
        // A non-uniform scale of a rotated rectangle shears it.
        ("transform = { scale = [2, 1, 1] }", false),
        ("transform = { scale = 3, rotate = { axis = [1, 0, 0], degrees = 20 } }", true),
        // Rigid quaternion motion keeps right angles at every time; matrix interpolation not.
        (
            "motion = { keys = [{ translate = [0, 0, 0] }, { translate = [1, 0, 0], rotate = { axis = [0, 1, 0], degrees = 40 } }] }",
            true,
        ),
        (
            "motion = { interpolation = \"matrix\", keys = [{ translate = [0, 0, 0] }, { rotate = { axis = [0, 1, 0], degrees = 40 } }] }",
            false,
        ),
        ("motion = { keys = [{ scale = [1, 2, 1] }, { scale = 1 }] }", false),
        ("velocity = [0, 1, 0]", false),
    ];
    for (extra, rectangle) in cases {
        assert_eq!(techniques(&quad(extra)), vec![(rectangle, false)], "quad with `{extra}`");
    }
    let parallelogram =
        "[[shapes]]\ntype = \"quad\"\nmaterial = \"light\"\nvertices = [[-0.5, 1, -0.3], [0.5, 1.2, -0.3], [0.9, 1.4, 0.4], [-0.1, 1.2, 0.4]]";
    assert_eq!(techniques(parallelogram), vec![(false, false)]);
}

#[test]
fn analytic_spheres_use_their_cone_and_ellipsoid_lights_are_refused() {
    let sphere = |extra: &str| {
        format!("[[shapes]]\ntype = \"sphere\"\nmaterial = \"light\"\ncenter = [1, 1.8, 1.2]\nradius = 0.15\n{extra}")
    };
    // Moving and scaled analytic spheres stay spheres: sampled by their cone at the shading time.
    for extra in [
        "",
        "transform = { scale = 2, translate = [0, 1, 0] }",
        "motion = { keys = [{ translate = [0, 0, 0] }, { translate = [1, 0, 0] }] }",
        "motion = { keys = [{ scale = 1 }, { scale = 2, rotate = { axis = [0, 1, 0], degrees = 90 } }] }",
        "velocity = [0, 1, 0]",
    ] {
        assert_eq!(techniques(&sphere(extra)), vec![(false, true)], "sphere with `{extra}`");
    }
    // An emissive ellipsoid cannot be sampled as a sphere: an error naming the shape.
    let text = format!(
        "[camera]\nfrom = [0, 0, 5]\nto = [0, 0, 0]\nfov = 40\n[materials.light]\nalbedo = [0, 0, 0]\n\
         emission = [1, 1, 1]\n{}",
        sphere("transform = { scale = [1, 2, 1] }")
    );
    let Err(e) = scene::parse(&text, Path::new("emitters.toml"), Path::new(".")) else {
        panic!("ellipsoid light accepted")
    };
    assert!(e.to_string().contains("shapes[0]") && e.to_string().contains("icosphere"), "{e}");
}

#[test]
fn icospheres_use_their_cone_only_when_static_and_round() {
    let sphere = |extra: &str| {
        format!("[[shapes]]\ntype = \"icosphere\"\nmaterial = \"light\"\ncenter = [1, 1.8, 1.2]\nradius = 0.15\n{extra}")
    };
    let cases = [
        ("", true),
        ("transform = { scale = 2, translate = [0, 1, 0] }", true),
        ("transform = { scale = [1, 2, 1] }", false),
        ("motion = { keys = [{ translate = [0, 0, 0] }, { translate = [1, 0, 0] }] }", false),
        ("velocity = [0, 1, 0]", false),
    ];
    for (extra, cone) in cases {
        assert_eq!(techniques(&sphere(extra)), vec![(false, cone)], "sphere with `{extra}`");
    }
}

/// The `lights` example's emitters: the off-centre sphere (whose f32 vertex centroid missed the
/// old guess's 10⁻⁴ roundness tolerance) is sampled by its cone, and the open tube (whose
/// vertices all lie on one sphere, so the old guess took it for a sphere of radius 0.92) by
/// its triangles.
#[test]
fn the_lights_example_gets_the_technique_of_each_shape() {
    let scene = scene::load(&util::scene_path("lights")).unwrap();
    let by_name: Vec<(String, bool, bool)> = scene
        .world
        .lights
        .lights
        .iter()
        .filter_map(|l| match l {
            Light::Area(a) => {
                Some((scene.world.object_name(a.object).into_owned(), a.is_rectangle(), a.is_sphere()))
            }
            _ => None,
        })
        .collect();
    let expect = [
        ("quad light", true, false),
        ("sphere light", false, true),
        ("box light", false, false),
        ("line light", false, false),
    ];
    assert_eq!(by_name.len(), expect.len(), "{by_name:?}");
    for (name, rect, sphere) in expect {
        assert!(by_name.contains(&(name.to_string(), rect, sphere)), "{name}: {by_name:?}");
    }
}

#[test]
fn disks_tubes_and_meshes_are_sampled_by_their_triangles() {
    let shapes = r#"
        [[shapes]]
        type = "disk-mesh"
        material = "light"
        [[shapes]]
        type = "tube"
        material = "light"
        from = [-1, 0, 0]
        to = [1, 0, 0]
        [[shapes]]
        type = "box"
        material = "light"
    "#;
    assert_eq!(techniques(shapes), vec![(false, false); 3]);
}
