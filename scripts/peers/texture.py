#!/usr/bin/env python3
"""Peer timing for the 1/f-noise texture (issue 3, item 2): the same construction as
`NoiseTexture::generate(128, beta=1)` in numpy, end to end:

1. half-spectrum of shape (n, n, n/2+1): amplitude |k|^(-beta/2) at signed integer
   frequencies, uniformly random phases, zero mean term, Hermitian planes k_z = 0 and n/2;
2. inverse real 3-D FFT (np.fft.irfftn);
3. normalisation to 0..1 by min/max.

Also times scipy.fft.irfftn with workers=2 (the same 2 cores our benchmark uses) and the
transform alone. Usage: python3 scripts/peers/texture.py [N] [--beta B] [--repeat R]
Prints best-of-R seconds per variant; ratio = peer / ours is for BENCHMARKS.md.
"""
import sys
import time

import numpy as np

try:
    import scipy.fft as sfft
except ImportError:  # scipy is optional
    sfft = None


def spectrum(n, beta, rng, dtype=np.complex64):
    kx = np.fft.fftfreq(n, 1.0 / n).astype(np.float32)
    kz = np.fft.rfftfreq(n, 1.0 / n).astype(np.float32)
    k2 = kx[:, None, None] ** 2 + kx[None, :, None] ** 2 + kz[None, None, :] ** 2
    k2[0, 0, 0] = 1.0
    amp = k2 ** np.float32(-beta / 4.0)
    amp[0, 0, 0] = 0.0
    phase = rng.random(amp.shape, dtype=np.float32) * np.float32(2.0 * np.pi)
    f = (amp * np.exp(1j * phase)).astype(dtype, copy=False)
    # Hermitian planes: F(-kx, -ky, kz) = conj F(kx, ky, kz) for kz = 0 and kz = n/2.
    planes = [0] + ([n // 2] if n % 2 == 0 else [])
    mirror = (-np.arange(n)) % n
    for p in planes:
        plane = f[:, :, p]
        conj_m = np.conj(plane[mirror][:, mirror])
        idx = np.arange(n * n).reshape(n, n)
        keep = idx <= idx[mirror][:, mirror]
        plane = np.where(keep, plane, conj_m)
        self_m = idx == idx[mirror][:, mirror]
        plane = np.where(self_m, np.abs(plane) * np.sign(plane.real + (plane.real == 0)), plane)
        f[:, :, p] = plane
    return f


def normalise(x):
    lo, hi = x.min(), x.max()
    return (x - lo) / (hi - lo)


def best(fn, repeat):
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main():
    args = [a for a in sys.argv[1:]]
    beta, repeat = 1.0, 10
    if "--beta" in args:
        i = args.index("--beta")
        beta = float(args[i + 1])
        del args[i : i + 2]
    if "--repeat" in args:
        i = args.index("--repeat")
        repeat = int(args[i + 1])
        del args[i : i + 2]
    n = int(args[0]) if args else 128
    rng = np.random.default_rng(7)
    print(f"1/f noise {n}^3, beta {beta}, numpy {np.__version__}, best of {repeat}")

    def numpy_end_to_end():
        f = spectrum(n, beta, rng)
        return normalise(np.fft.irfftn(f, s=(n, n, n), axes=(0, 1, 2)))

    t, out = best(numpy_end_to_end, repeat)
    assert out.shape == (n, n, n) and out.min() == 0.0 and out.max() == 1.0
    print(f"numpy end to end (spectrum + irfftn + normalise): {t * 1e3:.1f} ms  (dtype {out.dtype})")

    f = spectrum(n, beta, rng)
    t, _ = best(lambda: np.fft.irfftn(f, s=(n, n, n), axes=(0, 1, 2)), repeat)
    print(f"numpy irfftn alone: {t * 1e3:.1f} ms")
    t, _ = best(lambda: spectrum(n, beta, rng), repeat)
    print(f"numpy spectrum fill alone: {t * 1e3:.1f} ms")

    if sfft is not None:
        def scipy_end_to_end():
            g = spectrum(n, beta, rng)
            return normalise(sfft.irfftn(g, s=(n, n, n), axes=(0, 1, 2), workers=2))

        t, _ = best(scipy_end_to_end, repeat)
        print(f"scipy.fft end to end, workers=2: {t * 1e3:.1f} ms")
        t, _ = best(lambda: sfft.irfftn(f, s=(n, n, n), axes=(0, 1, 2), workers=2), repeat)
        print(f"scipy.fft irfftn alone, workers=2: {t * 1e3:.1f} ms")


if __name__ == "__main__":
    main()
