"""Imports an OpenVDB file with Blender's own importer and prints what Blender made of it.

Run by the venv's python of scripts/blender/setup.sh:
    target/bpy-venv/bin/python scripts/blender/check_volume.py out/lantern/snow.vdb
Prints one line `SNOWSCAPE_JSON {...}`: the volume object's grids (name, data type), the
grids' load error (empty when none), and its bounding box in Blender's world coordinates
(Blender does not turn volumes: they come in with the file's own axes).
"""

import json
import sys

import bpy


def main() -> None:
    path = sys.argv[-1]
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.object.volume_import(filepath=path)
    objects = [o for o in bpy.context.scene.objects if o.type == "VOLUME"]
    if len(objects) != 1:
        raise SystemExit(f"expected one volume object, found {len(objects)}")
    obj = objects[0]
    grids = obj.data.grids
    loaded = grids.load()
    box = [obj.matrix_world @ __import__("mathutils").Vector(c) for c in obj.bound_box]
    lo = [min(v[i] for v in box) for i in range(3)]
    hi = [max(v[i] for v in box) for i in range(3)]
    print(
        "SNOWSCAPE_JSON "
        + json.dumps(
            {
                "grids": [[g.name, g.data_type] for g in grids],
                "loaded": bool(loaded),
                "error": grids.error_message,
                "bbox": [lo, hi],
            }
        )
    )


if __name__ == "__main__":
    main()
