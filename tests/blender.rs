//! Blender imports `scene.glb` (being written: see issue 15).
