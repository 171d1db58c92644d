//! Choosing one glTF animation by name (`animation` on the `gltf` shape, camera and lights,
//! `--animation` for a whole-file render), and animated `KHR_lights_punctual` nodes, which take
//! their pose at the middle of the frame window, on files the tests write. Positions are the
//! LINEAR curves evaluated by hand.

use std::path::Path;

use glam::Vec3;
use strata::light::Light;
use strata::scene::gltf::{load_gltf_at, load_gltf_lights_at, GltfLight};
use strata::scene::gltf_animation::Window;
use strata::scene::{self, LoadedScene};

use crate::gltf::{chain, Doc};

/// A LINEAR translation channel of `node` from `a` at 0 s to `b` at 1 s, as (sampler,
/// channel) JSON with its accessors added to `d`.
fn slide(d: &mut Doc, node: usize, a: [f32; 3], b: [f32; 3]) -> (String, String) {
    let tb: Vec<u8> = [0.0f32, 1.0].iter().flat_map(|x| x.to_le_bytes()).collect();
    let input = d.accessor(&tb, 2, "SCALAR", 5126);
    let vb: Vec<u8> = a.iter().chain(&b).flat_map(|x| x.to_le_bytes()).collect();
    let output = d.accessor(&vb, 2, "VEC3", 5126);
    (
        format!(r#"{{"input":{input},"output":{output},"interpolation":"LINEAR"}}"#),
        format!(r#"{{"sampler":0,"target":{{"node":{node},"path":"translation"}}}}"#),
    )
}

/// `two.gltf` in `dir`: node 0 a small quad, node 1 a point light (intensity 683 cd, so
/// 1 W/sr) at (0, 2, 0) under node 2; animation "left" slides the quad from x = 0 to x = −4
/// over 1 s, "right" from 0 to +4, and the unnamed third moves the light's parent from the
/// origin to (4, 0, 0). "left" and "right" both animate node 0's translation, so only one of
/// them can play.
fn write_two(dir: &Path) -> std::path::PathBuf {
    let mut d = Doc::default();
    let p = d.vec3(&[[-0.1, -0.1, 0.0], [0.1, -0.1, 0.0], [0.1, 0.1, 0.0], [-0.1, 0.1, 0.0]]);
    let i = d.u16s(&[0, 1, 2, 0, 2, 3]);
    let (ls, lc) = slide(&mut d, 0, [0.0; 3], [-4.0, 0.0, 0.0]);
    let (rs, rc) = slide(&mut d, 0, [0.0; 3], [4.0, 0.0, 0.0]);
    let (ps, pc) = slide(&mut d, 2, [0.0; 3], [4.0, 0.0, 0.0]);
    let rest = format!(
        r#""meshes":[{{"primitives":[{{"attributes":{{"POSITION":{p}}},"indices":{i}}}]}}],
          "nodes":[{{"mesh":0}},{{"translation":[0,2,0],"extensions":{{"KHR_lights_punctual":{{"light":0}}}}}},{{"children":[1]}}],
          "scenes":[{{"nodes":[0,2]}}],"scene":0,
          "extensionsUsed":["KHR_lights_punctual"],
          "extensions":{{"KHR_lights_punctual":{{"lights":[{{"type":"point","intensity":683}}]}}}},
          "animations":[{{"name":"left","samplers":[{ls}],"channels":[{lc}]}},
                        {{"name":"right","samplers":[{rs}],"channels":[{rc}]}},
                        {{"samplers":[{ps}],"channels":[{pc}]}}]"#
    );
    let path = dir.join("two.gltf");
    std::fs::write(&path, d.gltf(&rest)).unwrap();
    path
}

/// A still window at `t` seconds playing `animation`.
fn still(t: f64, animation: Option<&str>) -> Window {
    Window { start: t, length: 0.0, animation: None }.with_animation(animation)
}

/// The quad's centre x as loaded (baked, the window being still).
fn quad_x(path: &Path, window: &Window) -> Result<f32, String> {
    let g = load_gltf_at(path, false, window, &strata::geometry::TimeRange::FULL).map_err(|e| chain(&e))?;
    let (lo, hi) = g.mesh.bounds();
    Ok((lo.x + hi.x) / 2.0)
}

#[test]
fn one_animation_plays_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let path = write_two(dir.path());
    // At 0.5 s: "left" puts the quad at x = −2, "right" at +2; by index the same.
    for (name, want) in [("left", -2.0f32), ("right", 2.0), ("animations[1]", 2.0), ("animations[2]", 0.0)] {
        let x = quad_x(&path, &still(0.5, Some(name))).unwrap();
        assert!((x - want).abs() < 1e-6, "{name}: x {x}, want {want}");
    }
    // All at once, the two channels on node 0's translation clash (the error says which).
    let e = quad_x(&path, &still(0.5, None)).unwrap_err();
    assert!(e.contains("animations[1].channels[0].target") && e.contains("already"), "{e}");
    // An unknown name: one line listing the file's animations.
    let e = quad_x(&path, &still(0.5, Some("walk"))).unwrap_err();
    assert!(
        e.contains(r#"animations: no animation "walk"; the file has "left", "right", animations[2]"#),
        "{e}"
    );
    assert!(!e.contains('\n'), "{e}");
    // The `animation` key of a TOML gltf shape, and its error naming the scene's shape.
    let toml = |shape: &str| -> Result<LoadedScene, String> {
        let text = format!(
            "[camera]\nfrom = [0, 0, 5]\nto = [0, 0, 0]\nfov = 40\n[materials.m]\nalbedo = 0.5\n\
             [[shapes]]\ntype = \"gltf\"\nfile = \"two.gltf\"\nmaterial = \"m\"\nshutter_seconds = 0\n{shape}"
        );
        scene::parse(&text, &dir.path().join("scene.toml"), dir.path()).map_err(|e| chain(&e))
    };
    let s = toml("time = 0.25\nanimation = \"right\"").unwrap();
    let (lo, hi) = s.world.geometry.object_bounds(0);
    assert!(((lo.x + hi.x) / 2.0 - 1.0).abs() < 1e-5, "right at 0.25 s: x 1, box {lo} {hi}");
    let e = toml("animation = \"walk\"").err().unwrap();
    assert!(e.contains("shapes[0].file") && e.contains("no animation \"walk\""), "{e}");
}

/// The light's parent slides from the origin to (4, 0, 0) over 1 s (the third animation), so
/// the light is at (4s, 2, 0) at s seconds: at the window's middle.
#[test]
fn an_animated_light_takes_its_pose_at_the_middle_of_the_window() {
    let dir = tempfile::tempdir().unwrap();
    let path = write_two(dir.path());
    let position = |lights: Vec<GltfLight>| match lights.as_slice() {
        [GltfLight::Point { position, .. }] => *position,
        other => panic!("{other:?}"),
    };
    // Window [0.25, 0.75] s: middle 0.5 s, x = 2. ("left" alone: the parent never moves.)
    let w = Window { start: 0.25, length: 0.5, animation: None }.with_animation(Some("animations[2]"));
    let p = position(load_gltf_lights_at(&path, &w).unwrap());
    assert!((p - Vec3::new(2.0, 2.0, 0.0)).length() < 1e-6, "{p}");
    let w = Window { start: 0.25, length: 0.5, animation: None }.with_animation(Some("left"));
    let p = position(load_gltf_lights_at(&path, &w).unwrap());
    assert!((p - Vec3::new(0.0, 2.0, 0.0)).length() < 1e-6, "{p}");
    // Through a TOML scene's `[[lights]] type = "gltf"` window keys.
    let text = "[camera]\nfrom = [0, 0, 5]\nto = [0, 0, 0]\nfov = 40\n[materials.m]\nalbedo = 0.5\n\
                [[shapes]]\ntype = \"gltf\"\nfile = \"two.gltf\"\nmaterial = \"m\"\nanimation = \"left\"\n\
                [[lights]]\ntype = \"gltf\"\nfile = \"two.gltf\"\ntime = 0.5\nshutter_seconds = 0.25\nanimation = \"animations[2]\"\n";
    let s = scene::parse(text, &dir.path().join("scene.toml"), dir.path()).map_err(|e| chain(&e)).unwrap();
    let lights: Vec<Vec3> = s
        .world
        .lights
        .lights
        .iter()
        .filter_map(|l| match l {
            Light::Point(p) => Some(p.position),
            _ => None,
        })
        .collect();
    // Middle of [0.5, 0.75] s: 0.625 s, x = 2.5.
    assert_eq!(lights.len(), 1);
    assert!((lights[0] - Vec3::new(2.5, 2.0, 0.0)).length() < 1e-6, "{}", lights[0]);
    // The whole file as a scene (`strata render two.gltf --time 0.1 --animation animations[2]`):
    // the light's window is the shape's, middle 0.1 + 1/96 s.
    let window = scene::gltf_scene::FrameWindow {
        time: Some(0.1),
        animation: Some("animations[2]".into()),
        ..Default::default()
    };
    let s = scene::gltf_scene::load_at(&path, &window).map_err(|e| chain(&e)).unwrap();
    let x = s.world.lights.lights.iter().find_map(|l| match l {
        Light::Point(p) => Some(p.position.x as f64),
        _ => None,
    });
    let want = 4.0 * (0.1 + 0.5 / 24.0 / 2.0);
    assert!((x.unwrap() - want).abs() < 1e-5, "x {x:?}, want {want}");
}
