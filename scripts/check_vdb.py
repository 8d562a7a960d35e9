#!/usr/bin/python3
"""Read an OpenVDB file with the OpenVDB library itself and print what it holds as JSON.

An independent reader for the writer in crates/io/src/vdb.rs (its read-back test runs this
script). It needs Debian's python3-openvdb, whose module works only with Debian's own
Python, so run it as `/usr/bin/python3 scripts/check_vdb.py FILE`.

    check_vdb.py FILE [--at I,J,K ...] [--stdin] [--active]

Prints one JSON object: {"library_version", "file_metadata", "metadata_only", "grids"}.
"metadata_only" is each grid's name and metadata from a read of the metadata alone (the
grid offsets, as Blender lists a file's grids). "grids" has one entry per grid in the order
the library lists them (by name), each with its name, class, value type, background,
half-float flag, voxel size, transform type, metadata, active voxel count, leaf count,
active bounding box (inclusive index coordinates, null when empty), and, for the probe points (those given with --at, plus
a JSON array of [i, j, k] read from stdin with --stdin), the world position of the index
point (voxel centre), the value, its 32-bit pattern and whether the voxel is active. With
--active it also lists every active voxel as [i, j, k, value, bits] (tiles, which a file
from our writer never has, appear with their count). Exit status 2 when the module is
missing (with a line saying so on stderr); any other error is a Python traceback.
"""

import json
import struct
import sys


def load_module():
    try:
        import pyopenvdb as vdb  # OpenVDB <= 11 (Debian's 10.0.1)
        return vdb
    except ImportError:
        pass
    try:
        import openvdb as vdb  # OpenVDB >= 12 renamed the module
        return vdb
    except ImportError:
        return None


def bits(value):
    return struct.unpack("<I", struct.pack("<f", value))[0]


def plain(value):
    """Metadata values as JSON: tuples to lists, anything else unknown to a string."""
    if isinstance(value, (bool, int, float, str)) or value is None:
        return value
    if isinstance(value, (tuple, list)):
        return [plain(v) for v in value]
    return str(value)


def parse_args(argv):
    path, points, active = None, [], False
    read_stdin = False
    it = iter(argv)
    for arg in it:
        if arg == "--at":
            text = next(it, None)
            if text is None:
                raise SystemExit("--at needs I,J,K")
            points.append([int(c) for c in text.split(",")])
        elif arg == "--stdin":
            read_stdin = True
        elif arg == "--active":
            active = True
        elif path is None:
            path = arg
        else:
            raise SystemExit(f"unexpected argument {arg!r}")
    if path is None:
        raise SystemExit(__doc__)
    if read_stdin:
        points.extend([int(c) for c in p] for p in json.load(sys.stdin))
    for p in points:
        if len(p) != 3:
            raise SystemExit(f"a point needs three coordinates, not {p}")
    return path, points, active


def describe(grid, points, active):
    xf = grid.transform
    bbox = None
    if grid.activeVoxelCount() > 0:
        lo, hi = grid.evalActiveVoxelBoundingBox()
        bbox = [list(lo), list(hi)]
    acc = grid.getConstAccessor()
    probes = []
    for p in points:
        ijk = tuple(p)
        value = acc.getValue(ijk)
        probes.append({
            "ijk": p,
            "world": list(xf.indexToWorld(ijk)),
            "value": value,
            "bits": bits(value),
            "active": bool(acc.isValueOn(ijk)),
        })
    out = {
        "name": grid.name,
        "class": str(grid.gridClass),
        "value_type": grid.valueTypeName,
        "background": grid.background,
        "save_float_as_half": bool(grid.saveFloatAsHalf),
        "voxel_size": list(xf.voxelSize()),
        "transform_type": xf.typeName,
        "transform_is_linear": bool(xf.isLinear),
        "metadata": {k: plain(v) for k, v in sorted(grid.metadata.items())},
        "active_voxel_count": grid.activeVoxelCount(),
        "leaf_count": grid.leafCount(),
        "active_bbox": bbox,
        "probes": probes,
    }
    if active:
        voxels = []
        for item in grid.iterOnValues():
            v = item["value"]
            if item["count"] == 1:
                voxels.append(list(item["min"]) + [v, bits(v)])
            else:
                voxels.append({"tile_min": list(item["min"]), "tile_max": list(item["max"]),
                               "value": v, "bits": bits(v), "count": item["count"]})
        out["active_voxels"] = voxels
    return out


def main():
    path, points, active = parse_args(sys.argv[1:])
    vdb = load_module()
    if vdb is None:
        print(f"{sys.executable} has no pyopenvdb or openvdb module; "
              "install Debian's python3-openvdb", file=sys.stderr)
        sys.exit(2)
    grids, file_meta = vdb.readAll(path)
    # The metadata-only read (grid offsets, no trees) that Blender uses to list the grids.
    listed = vdb.readAllGridMetadata(path)
    result = {
        "library_version": list(vdb.LIBRARY_VERSION),
        "file_metadata": {k: plain(v) for k, v in sorted(file_meta.items())},
        "metadata_only": [{"name": g.name, "metadata": {k: plain(v) for k, v in
                                                        sorted(g.metadata.items())}}
                          for g in listed],
        "grids": [describe(g, points, active) for g in grids],
    }
    json.dump(result, sys.stdout)
    sys.stdout.write("\n")


if __name__ == "__main__":
    main()
