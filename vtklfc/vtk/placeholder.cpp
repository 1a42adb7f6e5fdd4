// Replaced by the volume scene.
