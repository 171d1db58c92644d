//! Scene parser and OBJ loader: the input is a scene file, optionally followed by a NUL byte
//! and an OBJ mesh that the scene can reference as `mesh.obj`. Any panic is a bug.
#![no_main]

use std::path::PathBuf;
use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use strata::scene::{self, obj};

fn dir() -> &'static PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let d = std::env::temp_dir().join(format!("strata-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    })
}

fuzz_target!(|data: &[u8]| {
    let (scene_bytes, mesh) = match data.iter().position(|&b| b == 0) {
        Some(i) => (&data[..i], Some(&data[i + 1..])),
        None => (data, None),
    };
    let dir = dir();
    if let Some(m) = mesh {
        std::fs::write(dir.join("mesh.obj"), m).unwrap();
        let _ = obj::load_obj(&dir.join("mesh.obj"));
    }
    if let Ok(text) = std::str::from_utf8(scene_bytes) {
        let _ = scene::parse(text, &dir.join("scene.toml"), dir);
    }
});
