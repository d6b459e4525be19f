#!/usr/bin/env python3
"""Mitsuba 3's principled and principledthin evaluated at fixed direction
pairs, and their directional albedos: the reference PrincipledTest.cpp
compares our BSDFs with (PrincipledMitsubaReference.inc, checked in so that
the test needs no Mitsuba).

    DRJIT_LIBLLVM_PATH=/usr/lib/llvm-19/lib/libLLVM.so.1 \\
      build/mitsuba-venv/bin/python test/render/materials/PrincipledMitsubaReference.py \\
      > test/render/materials/PrincipledMitsubaReference.inc

(build/mitsuba-venv: scripts/mitsuba-venv.sh, PyPI mitsuba 3.9.1.) The
llvm_ad_rgb variant, whose masked lobes are what PrincipledTest expects
(its scalar variant skips the sheen where the diffuse weight is 0). Each
configuration is a scene-file fragment both renderers read; each pair gives
eval (f |cos theta_o|, rgb) and pdf in radiance and importance transport;
each albedo is the mean sample weight (radiance transport) over 2^20
samples with its standard error.
"""
import math
import random

import drjit as dr
import mitsuba as mi

mi.set_variant("llvm_ad_rgb")

CONFIGS = [
    '<bsdf type="principled"/>',
    '<bsdf type="principled"><rgb name="base_color" value="0.9, 0.5, 0.2"/><float name="roughness" value="0.3"/>'
    '<float name="metallic" value="0.7"/><float name="spec_tint" value="0.4"/></bsdf>',
    '<bsdf type="principled"><rgb name="base_color" value="0.8, 0.8, 0.9"/><float name="roughness" value="0.15"/>'
    '<float name="spec_trans" value="0.8"/><float name="eta" value="1.5"/></bsdf>',
    '<bsdf type="principled"><rgb name="base_color" value="0.3, 0.6, 0.5"/><float name="roughness" value="0.6"/>'
    '<float name="sheen" value="0.8"/><float name="sheen_tint" value="0.5"/><float name="clearcoat" value="0.9"/>'
    '<float name="clearcoat_gloss" value="0.7"/><float name="flatness" value="0.6"/></bsdf>',
    '<bsdf type="principled"><rgb name="base_color" value="1, 1, 1"/><float name="roughness" value="0.4"/>'
    '<float name="anisotropic" value="0.8"/><float name="metallic" value="0.3"/><float name="spec_trans" value="0.4"/>'
    '<float name="specular" value="0.6"/><float name="spec_tint" value="0.4"/><float name="sheen" value="0.3"/>'
    '<float name="sheen_tint" value="0.2"/><float name="clearcoat" value="0.6"/><float name="clearcoat_gloss" value="0.3"/></bsdf>',
    '<bsdf type="principled"><rgb name="base_color" value="0.7, 0.2, 0.2"/><float name="roughness" value="1"/>'
    '<float name="spec_trans" value="1"/><float name="sheen" value="0.5"/><float name="eta" value="3"/>'
    '<float name="main_specular_sampling_rate" value="0.5"/><float name="diffuse_reflectance_sampling_rate" value="2"/></bsdf>',
    '<bsdf type="principledthin"/>',
    '<bsdf type="principledthin"><rgb name="base_color" value="0.7, 0.1, 0.1"/><float name="roughness" value="0.15"/>'
    '<float name="spec_trans" value="0.8"/><float name="diff_trans" value="0.3"/><float name="eta" value="1.33"/></bsdf>',
    '<bsdf type="principledthin"><rgb name="base_color" value="0.2, 0.5, 0.9"/><float name="roughness" value="0.5"/>'
    '<float name="anisotropic" value="0.6"/><float name="spec_trans" value="0.5"/><float name="spec_tint" value="0.7"/>'
    '<float name="sheen" value="0.6"/><float name="sheen_tint" value="0.4"/><float name="flatness" value="0.5"/>'
    '<float name="diff_trans" value="1.2"/></bsdf>',
    '<bsdf type="principledthin"><rgb name="base_color" value="0.9, 0.9, 0.6"/><float name="roughness" value="0.05"/>'
    '<float name="spec_trans" value="1"/><float name="eta" value="1.9"/>'
    '<float name="specular_transmittance_sampling_rate" value="3"/></bsdf>',
]
PAIRS = 48
ALBEDO_COSINES = [1.0, 0.5, 0.1, -0.6]
ALBEDO_SAMPLES = 1 << 20


def normalize(v):
    n = math.sqrt(sum(c * c for c in v))
    return [c / n for c in v]


def uniform_sphere(rng):
    z = 1.0 - 2.0 * rng.random()
    phi = 2.0 * math.pi * rng.random()
    r = math.sqrt(max(0.0, 1.0 - z * z))
    return [r * math.cos(phi), r * math.sin(phi), z]


def refract(wi, eta):
    e = eta if wi[2] > 0 else 1.0 / eta
    cos_t2 = 1.0 - (1.0 - wi[2] ** 2) / (e * e)
    if cos_t2 <= 0:
        return None
    return normalize([-wi[0] / e, -wi[1] / e, -math.copysign(math.sqrt(cos_t2), wi[2])])


def direction(cos_theta, phi=0.7):
    s = math.sqrt(max(0.0, 1.0 - cos_theta * cos_theta))
    return [s * math.cos(phi), s * math.sin(phi), cos_theta]


def evaluate(bsdf, wi, wo, mode):
    si = dr.zeros(mi.SurfaceInteraction3f)
    si.wi = mi.Vector3f(*wi)
    ctx = mi.BSDFContext(mode)
    f = bsdf.eval(ctx, si, mi.Vector3f(*wo))
    pdf = bsdf.pdf(ctx, si, mi.Vector3f(*wo))
    return [f[0][0], f[1][0], f[2][0]], pdf[0]


def albedo(bsdf, wi):
    n = ALBEDO_SAMPLES
    sampler = mi.load_dict({"type": "independent"})
    sampler.seed(7, n)
    si = dr.zeros(mi.SurfaceInteraction3f, n)
    si.wi = mi.Vector3f(*wi)
    ctx = mi.BSDFContext(mi.TransportMode.Radiance)
    _, weight = bsdf.sample(ctx, si, sampler.next_1d(), sampler.next_2d())
    out = []
    for c in range(3):
        w = weight[c]
        mean = dr.mean(w)[0]
        var = dr.mean(w * w)[0] - mean * mean
        out += [mean, math.sqrt(max(var, 0.0) / n)]
    return out


def main():
    rng = random.Random(23)
    print("// Generated by PrincipledMitsubaReference.py (Mitsuba %s, llvm_ad_rgb): do not edit." % mi.__version__)
    print("// {config, wi, wo, f and pdf in radiance transport, f and pdf in importance transport}")
    print("constexpr const char *mitsuba_configs[] = {")
    for c in CONFIGS:
        print('    R"(%s)",' % c)
    print("};")
    print("constexpr MitsubaValue mitsuba_values[] = {")
    for index, xml in enumerate(CONFIGS):
        bsdf = mi.load_string(xml.replace("<bsdf ", '<bsdf version="3.0.0" ', 1))
        for k in range(PAIRS):
            wi = uniform_sphere(rng)
            kind = k % 3
            if kind == 0:
                wo = uniform_sphere(rng)
            else:
                base = [-wi[0], -wi[1], wi[2]]
                if kind == 2:
                    base = refract(wi, 1.5) or base
                    if "principledthin" in xml:
                        base = [-wi[0], -wi[1], -wi[2]]
                spread = 0.02 + 0.3 * rng.random()
                wo = normalize([b + spread * rng.gauss(0.0, 1.0) for b in base])
            values = []
            for mode in (mi.TransportMode.Radiance, mi.TransportMode.Importance):
                f, pdf = evaluate(bsdf, wi, wo, mode)
                values.append("{%.9g, %.9g, %.9g}, %.9g" % (f[0], f[1], f[2], pdf))
            print("    {%d, {%.9g, %.9g, %.9g}, {%.9g, %.9g, %.9g}, %s, %s}," %
                  (index, *wi, *wo, values[0], values[1]))
    print("};")
    print("// {config, cos theta_i (phi 0.7), albedo mean and standard error per channel}")
    print("constexpr MitsubaAlbedo mitsuba_albedos[] = {")
    for index, xml in enumerate(CONFIGS):
        bsdf = mi.load_string(xml.replace("<bsdf ", '<bsdf version="3.0.0" ', 1))
        for c in ALBEDO_COSINES:
            a = albedo(bsdf, direction(c))
            print("    {%d, %g, {%.9g, %.9g, %.9g}, {%.9g, %.9g, %.9g}}," %
                  (index, c, a[0], a[2], a[4], a[1], a[3], a[5]))
    print("};")


if __name__ == "__main__":
    main()
