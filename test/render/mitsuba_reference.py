#!/usr/bin/env python3
"""Renders a reference image of a scene with Mitsuba 3 (PyPI `mitsuba`), for
the renderer's Z-test harness (test/render/SceneZTest.cpp):

    mitsuba_reference.py SCENE OUT.exr --spp N [--batches K] [-D name=value]...

writes OUT.exr with channels R, G, B (the mean of N samples per pixel) and
variance.R, variance.G, variance.B (the variance of one sample), estimated
from K independent batches of N / K samples (seeds 0 .. K-1): the per-pixel
variance of the batch means times N / K. Uses the llvm_ad_rgb variant where
DRJIT_LIBLLVM_PATH lets it load, else scalar_rgb.
"""
import argparse
import os
import sys

import numpy as np
import mitsuba as mi


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("scene")
    parser.add_argument("output")
    parser.add_argument("--spp", type=int, required=True)
    parser.add_argument("--batches", type=int, default=16)
    parser.add_argument("-D", action="append", default=[])
    args = parser.parse_args()

    variant = "scalar_rgb"
    if os.environ.get("DRJIT_LIBLLVM_PATH") and "llvm_ad_rgb" in mi.variants():
        variant = "llvm_ad_rgb"
    try:
        mi.set_variant(variant)
    except Exception:
        variant = "scalar_rgb"
        mi.set_variant(variant)
    params = dict(d.split("=", 1) for d in args.D)
    scene = mi.load_file(args.scene, **params)
    spp = max(1, args.spp // args.batches)
    images = []
    for seed in range(args.batches):
        image = np.array(mi.render(scene, spp=spp, seed=seed), dtype=np.float64)
        images.append(image[..., :3])
    stack = np.stack(images)
    mean = stack.mean(axis=0)
    variance = stack.var(axis=0, ddof=1) * spp
    data = np.concatenate([mean, variance], axis=2).astype(np.float32)
    bitmap = mi.Bitmap(data, mi.Bitmap.PixelFormat.MultiChannel,
                       channel_names=["R", "G", "B", "variance.R", "variance.G", "variance.B"])
    bitmap.write(args.output)
    print("mitsuba %s (%s): %d x %d samples per pixel -> %s" %
          (mi.__version__, variant, args.batches, spp, args.output))


if __name__ == "__main__":
    sys.exit(main())
