#!/usr/bin/env python3
"""Compare our render with the Mitsuba 3 reference (issue 14, item 4): exposure-matched
luminance error over snow pixels, and snow in shadow. A benchmark, not a CI test.

Inputs: our linear picture (`snowscape run/render ... --exr` writes image.exr: linear RGB
float32 after exposure, before the tone curve), the reference (scripts/peers/reference/
lantern_200x150.exr, made by scripts/peers/mitsuba_snow.py: linear RGB float32, no exposure)
and its masks folder (snow_mask.png, shadow_mask.png: 0/255, same size).

What it prints (luminance: Rec. 709, as crates/render/src/sky.rs `luminance`):
  - the exposure scale s: one least-squares scale on linear luminance over snow pixels,
    s = argmin sum (s L_ours - L_ref)^2 = sum L_ours L_ref / sum L_ours^2 (1 / our exposure
    would mean that our absolute level agrees);
  - over snow pixels: the median and the mean of |s L_ours - L_ref| / L_ref, and the median
    signed difference (positive: ours brighter);
  - over snow in shadow: mean(s L_ours) / mean(L_ref) (the shadow ratio) and the median
    per-pixel |s L_ours - L_ref| / L_ref; the same for sunlit snow (snow, not shadow);
  - the snow figures again over 3x3 pixel means (our 1/f-noise texture and the reference's
    sampling noise averaged out; the reference's snow has the noise's mean density, so it has
    no texture), and the per-channel ratio of mean colours;
  - whether that meets issue 14's done-when: median over snow <= 5 %, shadow within 15 %
    (|ratio - 1| <= 0.15).
It writes a side-by-side PNG: ours exposure-matched | reference | difference. The first two are
tone-mapped the same way, by our own tone curve (crates/render/src/tonemap.rs: linear up to
0.8, then an exponential shoulder to white, per channel, then sRGB), after the same display
exposure (--display-exposure, default our 1.15) on the reference's scale. The difference panel
shows the signed relative luminance difference (s L_ours - L_ref) / L_ref on snow pixels, blue
(ours darker) through white (equal) to red (ours brighter), full colour at +-25 %
(--diff-range); pixels outside the snow mask are the reference's luminance, dimmed grey;
shadow pixels are outlined in green.

Usage:
  compare_reference.py --ours OUT/image.exr --ref scripts/peers/reference/lantern_200x150.exr \
      --masks scripts/peers/reference [--out side_by_side.png] [--json numbers.json] \
      [--snow OUT/snow.npy] [--meta REF.json] [--display-exposure 1.15] [--diff-range 0.25] \
      [--scale 3]
Without --ours it prints this note and exits 0 (scripts/bench.sh calls every peer without
arguments).
"""
import argparse
import json
import os
import sys

import numpy as np


def parse_args():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--ours", help="our image.exr (linear RGB float32)")
    p.add_argument("--ref", help="the reference EXR")
    p.add_argument("--masks", help="folder with snow_mask.png and shadow_mask.png")
    p.add_argument("--out", default="side_by_side.png", help="side-by-side PNG to write")
    p.add_argument("--json", help="also write the numbers as JSON")
    p.add_argument("--snow", help="the run's snow.npy: warn when it is not the reference's "
                   "(compared with --meta's snow_sha256)")
    p.add_argument("--meta", help="the reference's JSON (default: the --ref path with .json)")
    p.add_argument("--display-exposure", type=float, default=1.15)
    p.add_argument("--diff-range", type=float, default=0.25)
    p.add_argument("--scale", type=int, default=3, help="pixel upscaling of the PNG's panels")
    return p.parse_args()


def read_exr(path):
    import mitsuba as mi

    mi.set_variant("scalar_rgb")
    a = np.array(mi.Bitmap(path), dtype=np.float32)
    return a[..., :3]


def read_mask(path):
    from PIL import Image

    return np.array(Image.open(path).convert("L")) > 127


def luminance(c):
    return 0.2126 * c[..., 0] + 0.7152 * c[..., 1] + 0.0722 * c[..., 2]


def tone(x):
    """crates/render/src/tonemap.rs `filmic` (knee 0.8), then the sRGB transfer."""
    x = np.nan_to_num(np.maximum(x, 0.0), nan=0.0, posinf=1e6)
    k, r = 0.8, 0.2
    y = np.where(x <= k, x, np.minimum(k + r * (1 - np.exp(-(x - k) / r)), 1.0))
    return np.where(y <= 0.0031308, 12.92 * y, 1.055 * np.power(y, 1 / 2.4) - 0.055)


def stats(ours_l, ref_l, mask):
    rel = np.abs(ours_l - ref_l) / np.maximum(ref_l, 1e-9)
    signed = (ours_l - ref_l) / np.maximum(ref_l, 1e-9)
    if not mask.any():
        return {"pixels": 0}
    return {"pixels": int(mask.sum()), "median_rel": float(np.median(rel[mask])),
            "mean_rel": float(rel[mask].mean()), "median_signed": float(np.median(signed[mask])),
            "ratio_of_means": float(ours_l[mask].mean() / max(ref_l[mask].mean(), 1e-12))}


def side_by_side(path, ours_m, ref, snow, shadow, exposure, diff_range, scale):
    from PIL import Image, ImageDraw

    a = tone(exposure * ours_m)
    b = tone(exposure * ref)
    lo, lr = luminance(ours_m), luminance(ref)
    d = np.clip((lo - lr) / np.maximum(lr, 1e-9) / diff_range, -1, 1)
    # Blue (ours darker) - white - red (ours brighter).
    c = np.ones(d.shape + (3,))
    c[..., 0] = np.where(d < 0, 1 + d, 1)
    c[..., 1] = 1 - np.abs(d)
    c[..., 2] = np.where(d > 0, 1 - d, 1)
    grey = 0.35 * tone(exposure * lr)[..., None] * np.ones(3)
    c = np.where(snow[..., None], c, grey)
    # Shadow pixels outlined: the mask's edge in green.
    edge = shadow & ~(np.roll(shadow, 1, 0) & np.roll(shadow, -1, 0) & np.roll(shadow, 1, 1)
                      & np.roll(shadow, -1, 1))
    c[edge] = [0.1, 0.8, 0.1]
    h, w = d.shape
    label_h = 16
    canvas = Image.new("RGB", (3 * w * scale + 2 * 4, h * scale + label_h), (255, 255, 255))
    for n, (img, name) in enumerate([(a, "ours, exposure-matched"), (b, "Mitsuba reference"),
                                     (c, f"difference, +-{100 * diff_range:.0f} % (red: ours brighter)")]):
        im = Image.fromarray((np.clip(img, 0, 1) * 255 + 0.5).astype(np.uint8))
        im = im.resize((w * scale, h * scale), Image.NEAREST)
        x = n * (w * scale + 4)
        canvas.paste(im, (x, label_h))
        ImageDraw.Draw(canvas).text((x + 2, 2), name, fill=(0, 0, 0))
    canvas.save(path)


def main():
    args = parse_args()
    if not args.ours:
        print("compare_reference.py needs --ours/--ref/--masks (see its docstring; "
              "scripts/peers/reference/regenerate.sh shows the command); nothing to do here.")
        return 0
    meta_path = args.meta or os.path.splitext(args.ref)[0] + ".json"
    if args.snow and os.path.exists(meta_path):
        import hashlib

        want = json.load(open(meta_path)).get("snow_sha256")
        have = hashlib.sha256(open(args.snow, "rb").read()).hexdigest()
        if want and want != have:
            print(f"WARNING: {args.snow} is not the snow the reference was rendered with "
                  f"({meta_path}); the accumulation changed, so regenerate the reference "
                  f"(scripts/peers/reference/regenerate.sh)")
    ours, ref = read_exr(args.ours), read_exr(args.ref)
    if ours.shape != ref.shape:
        raise SystemExit(f"sizes differ: ours {ours.shape[1]}x{ours.shape[0]}, "
                         f"reference {ref.shape[1]}x{ref.shape[0]}")
    snow = read_mask(os.path.join(args.masks, "snow_mask.png"))
    shadow = read_mask(os.path.join(args.masks, "shadow_mask.png")) & snow
    lit = snow & ~shadow
    lo, lr = luminance(ours), luminance(ref)
    s = float((lo[snow] * lr[snow]).sum() / (lo[snow] ** 2).sum())
    ours_m = s * ours
    lm = s * lo
    res = {"scale": s, "snow": stats(lm, lr, snow), "shadow": stats(lm, lr, shadow),
           "sunlit": stats(lm, lr, lit)}
    # Colour: the mean RGB over snow, ours exposure-matched over the reference's, per channel.
    res["snow_rgb_ratio"] = (ours_m[snow].mean(axis=0) / ref[snow].mean(axis=0)).tolist()
    if shadow.any():
        res["shadow_rgb_ratio"] = (ours_m[shadow].mean(axis=0) / ref[shadow].mean(axis=0)).tolist()
    sn, sh, li = res["snow"], res["shadow"], res["sunlit"]
    print(f"exposure scale s = {s:.4f} (least squares on luminance over {sn['pixels']} snow pixels; "
          f"1/s = {1 / s:.3f}, our default exposure is 1.15)")
    print(f"snow:   median |s L_ours - L_ref| / L_ref = {100 * sn['median_rel']:.2f} %, mean "
          f"{100 * sn['mean_rel']:.2f} %, median signed {100 * sn['median_signed']:+.2f} %")
    if sh["pixels"]:
        print(f"shadow: {sh['pixels']} pixels, mean(s L_ours) / mean(L_ref) = {sh['ratio_of_means']:.3f}, "
              f"median per-pixel {100 * sh['median_rel']:.2f} % (signed {100 * sh['median_signed']:+.2f} %)")
    print(f"sunlit: {li['pixels']} pixels, ratio of means {li['ratio_of_means']:.3f}, median "
          f"per-pixel {100 * li['median_rel']:.2f} % (signed {100 * li['median_signed']:+.2f} %)")
    # The same over 3x3 pixel means (snow pixels whose 3x3 neighbourhood is all snow): our
    # 1/f-noise texture (the reference's snow has the noise's mean density, no texture) and
    # the reference's own sampling noise average out; what is left is shading at larger scale.
    box = lambda a: sum(np.roll(np.roll(a, di, 0), dk, 1) for di in (-1, 0, 1) for dk in (-1, 0, 1)) / 9
    core = snow & (box(snow.astype(float)) > 0.999)
    core[[0, -1], :] = False
    core[:, [0, -1]] = False
    res["snow_3x3"] = stats(box(lm), box(lr), core)
    print(f"snow, 3x3 means ({res['snow_3x3']['pixels']} pixels; our texture and the reference's "
          f"noise averaged out): median {100 * res['snow_3x3']['median_rel']:.2f} %, mean "
          f"{100 * res['snow_3x3']['mean_rel']:.2f} %")
    print("colour, ours / reference per channel (R, G, B): snow "
          + ", ".join(f"{v:.3f}" for v in res["snow_rgb_ratio"])
          + ("; shadow " + ", ".join(f"{v:.3f}" for v in res["shadow_rgb_ratio"]) if shadow.any() else ""))
    ok_snow = sn["median_rel"] <= 0.05
    ok_shadow = bool(sh["pixels"]) and abs(sh["ratio_of_means"] - 1) <= 0.15
    res["meets"] = {"snow_median_le_5pct": ok_snow, "shadow_within_15pct": ok_shadow}
    print(f"done-when (issue 14): median over snow <= 5 %: {'yes' if ok_snow else 'no'}; "
          f"snow in shadow within 15 %: {'yes' if ok_shadow else 'no'}")
    side_by_side(args.out, ours_m, ref, snow, shadow, args.display_exposure, args.diff_range, args.scale)
    print(f"wrote {args.out} (ours exposure-matched | reference | difference; our tone curve, "
          f"display exposure {args.display_exposure:g})")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(res, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
