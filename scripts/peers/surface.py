#!/usr/bin/env python3
"""Peer timings for the snow surface (issue 3): scipy's uniform_filter(size=3) applied 3 times
(the 3x3x3 box blur, zero outside like ours: mode='constant') and scikit-image's
marching_cubes on the blurred grid, both on the 256^3 field that
`cargo bench -p snowscape-surface --bench surface` writes to target/surface_bench_field.npy.

Usage: python3 scripts/peers/surface.py [FIELD.npy] [--repeat N]
Prints seconds (best of N) and the triangle count; ratio = peer / ours is for BENCHMARKS.md.
"""
import sys
import time

import numpy as np
from scipy import ndimage
from skimage import measure


def best(f, repeat):
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    repeat = 3
    if "--repeat" in sys.argv:
        repeat = int(sys.argv[sys.argv.index("--repeat") + 1])
        args = [a for a in args if a != str(repeat)]
    path = args[0] if args else "target/surface_bench_field.npy"
    field = np.load(path).astype(np.float32, copy=False)
    print(f"field {path}: shape {field.shape}, dtype {field.dtype}, mean {field.mean():.4f}")

    def blur3():
        g = field
        for _ in range(3):
            g = ndimage.uniform_filter(g, size=3, mode="constant", cval=0.0)
        return g

    t_blur, blurred = best(blur3, repeat)
    print(f"scipy.ndimage.uniform_filter(size=3) x3: {t_blur:.3f} s")

    # Pad with one layer of zeros, as our mesher does, so the surface is closed too.
    padded = np.pad(blurred, 1)

    def mc():
        return measure.marching_cubes(padded, level=0.5)

    t_mc, (verts, faces, _, _) = best(mc, repeat)
    print(f"skimage.measure.marching_cubes(level=0.5): {t_mc:.3f} s, {len(verts)} vertices, {len(faces)} triangles")


if __name__ == "__main__":
    main()
