//! What the loader returns: the [`World`] a scene file describes and the
//! [`RenderSettings`] it asks for, kept apart so either can change without the other.

use crate::light::LightSelection;
use crate::render::RenderSettings;
use crate::world::World;

/// A loaded scene file: the world and the render settings.
#[derive(Clone, Debug)]
pub struct LoadedScene {
    pub world: World,
    pub settings: RenderSettings,
    /// One line per thing of the scene's files that was read past (e.g. a glTF file's skins),
    /// for the user to see.
    pub warnings: Vec<String>,
}

impl LoadedScene {
    /// Chooses lights by `selection` from now on (the command line's `--light-selection`).
    pub fn set_light_selection(&mut self, selection: LightSelection) {
        let lights = std::mem::take(&mut self.world.lights);
        self.world.lights = lights.reselect(&self.world.geometry, selection);
    }

    /// Changes the film size, resizing the camera with it.
    pub fn set_resolution(&mut self, width: u32, height: u32) {
        self.settings.film.width = width;
        self.settings.film.height = height;
        self.world.camera = self.world.camera.resized(width, height);
    }
}
