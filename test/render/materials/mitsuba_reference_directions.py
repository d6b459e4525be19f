"""What the Mitsuba reference generators of the BSDF tests share
(MicrofacetMitsubaReference.py, PrincipledMitsubaReference.py): the
directions they draw. Plain Python, no Mitsuba."""
import math


def normalize(v):
    n = math.sqrt(sum(c * c for c in v))
    return [c / n for c in v]


def uniform_sphere(rng):
    z = 1.0 - 2.0 * rng.random()
    phi = 2.0 * math.pi * rng.random()
    r = math.sqrt(max(0.0, 1.0 - z * z))
    return [r * math.cos(phi), r * math.sin(phi), z]


def refract(wi, eta):
    """wi refracted about the macro normal; eta = interior over exterior."""
    e = eta if wi[2] > 0 else 1.0 / eta
    cos_t2 = 1.0 - (1.0 - wi[2] ** 2) / (e * e)
    if cos_t2 <= 0:
        return None
    return normalize([-wi[0] / e, -wi[1] / e, -math.copysign(math.sqrt(cos_t2), wi[2])])
