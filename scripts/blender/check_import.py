"""Imports a glTF binary scene with Blender's own importer and prints what Blender made of it.

Usage: target/bpy-venv/bin/python scripts/blender/check_import.py SCENE.glb

Run by the Python that has bpy (scripts/blender/setup.sh installs it). Starts from an empty
factory scene, imports SCENE.glb with bpy.ops.import_scene.gltf, and prints one JSON object on
the last line of stdout (after Blender's own log lines):

  {"blender": "5.0.1", "objects": [{"name", "type", "vertices", "bbox_min", "bbox_max",
    "materials": [{"name", "base_color"}]}, ...]}

for every object of the scene, sorted by name. bbox_min/bbox_max are world-space (Blender's
axes, +z up, metres) over the eight corners of obj.bound_box mapped by obj.matrix_world;
they and "vertices" are null for objects without geometry (empties). base_color is the
Principled BSDF's Base Color input (linear RGBA) when the material has one, else the
material's diffuse_color. Exits 1 with a message on stderr when the import fails.
"""

import json
import sys


def base_color(mat):
    """The linear RGBA base colour of a glTF-imported material."""
    if mat.node_tree is not None:
        for node in mat.node_tree.nodes:
            if node.type == "BSDF_PRINCIPLED":
                return [round(c, 6) for c in node.inputs["Base Color"].default_value]
    return [round(c, 6) for c in mat.diffuse_color]


def describe(obj):
    from mathutils import Vector

    entry = {"name": obj.name, "type": obj.type, "vertices": None, "bbox_min": None,
             "bbox_max": None, "materials": []}
    if obj.type == "MESH":
        corners = [obj.matrix_world @ Vector(c) for c in obj.bound_box]
        entry["vertices"] = len(obj.data.vertices)
        entry["bbox_min"] = [min(c[i] for c in corners) for i in range(3)]
        entry["bbox_max"] = [max(c[i] for c in corners) for i in range(3)]
        for slot in obj.material_slots:
            if slot.material is not None:
                entry["materials"].append(
                    {"name": slot.material.name, "base_color": base_color(slot.material)})
    return entry


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: check_import.py SCENE.glb")
    path = sys.argv[1]
    import bpy

    bpy.ops.wm.read_factory_settings(use_empty=True)
    try:
        result = bpy.ops.import_scene.gltf(filepath=path)
    except Exception as e:  # the importer raises on a file it cannot read
        sys.exit(f"check_import: Blender could not import {path}: {e}")
    if "FINISHED" not in result:
        sys.exit(f"check_import: Blender's glTF importer returned {result} for {path}")
    bpy.context.view_layer.update()  # matrix_world of fresh objects
    objects = sorted((describe(o) for o in bpy.context.scene.objects), key=lambda e: e["name"])
    print("SNOWSCAPE_JSON " + json.dumps({"blender": bpy.app.version_string, "objects": objects}))


if __name__ == "__main__":
    main()
