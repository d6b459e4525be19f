#!/usr/bin/env python3
"""Writes the Cornell box's meshes (this folder's .obj files) from the
Cornell Program of Computer Graphics' "Cornell Box Data"
(http://www.graphics.cornell.edu/online/box/data.html), in millimetres.

Cornell lists each wall and block face as a quadrilateral; each becomes two
triangles wound so that its front (counter-clockwise) face points into the
room, or out of its block. The light is Cornell's 130 x 105 opening in the
ceiling, 0.1 mm below it so that the two do not coincide, facing down.
These are the triangles of the first-light renderer's compiled-in box.

    python3 renderer/scenes/cornell-box/make_meshes.py
"""
import os

ROOM = (278.0, 274.4, 279.6)


def sub(a, b):
    return tuple(x - y for x, y in zip(a, b))


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def dot(a, b):
    return sum(x * y for x, y in zip(a, b))


def quad(a, b, c, d, inside):
    """Triangles (a, b, c), (a, c, d), facing the point `inside`."""
    if dot(cross(sub(b, a), sub(c, a)), sub(inside, a)) < 0:
        b, d = d, b
    return [(a, b, c), (a, c, d)]


def block(faces, centre):
    tris = []
    for a, b, c, d in faces:
        mid = tuple((x + y) * 0.5 for x, y in zip(a, c))
        away = tuple(2 * m - k for m, k in zip(mid, centre))
        tris += quad(a, b, c, d, away)
    return tris


MESHES = {
    "floor": quad((552.8, 0, 0), (0, 0, 0), (0, 0, 559.2), (549.6, 0, 559.2), ROOM),
    "ceiling": quad((556, 548.8, 0), (556, 548.8, 559.2), (0, 548.8, 559.2), (0, 548.8, 0), ROOM),
    "back": quad((549.6, 0, 559.2), (0, 0, 559.2), (0, 548.8, 559.2), (556, 548.8, 559.2), ROOM),
    "green-wall": quad((0, 0, 559.2), (0, 0, 0), (0, 548.8, 0), (0, 548.8, 559.2), ROOM),
    "red-wall": quad((552.8, 0, 0), (549.6, 0, 559.2), (556, 548.8, 559.2), (556, 548.8, 0), ROOM),
    "light": quad((343, 548.7, 227), (343, 548.7, 332), (213, 548.7, 332), (213, 548.7, 227),
                  (278, 0, 279.5)),
    "short-block": block([
        ((130, 165, 65), (82, 165, 225), (240, 165, 272), (290, 165, 114)),
        ((290, 0, 114), (290, 165, 114), (240, 165, 272), (240, 0, 272)),
        ((130, 0, 65), (130, 165, 65), (290, 165, 114), (290, 0, 114)),
        ((82, 0, 225), (82, 165, 225), (130, 165, 65), (130, 0, 65)),
        ((240, 0, 272), (240, 165, 272), (82, 165, 225), (82, 0, 225)),
    ], (186, 82.5, 168.5)),
    "tall-block": block([
        ((423, 330, 247), (265, 330, 296), (314, 330, 456), (472, 330, 406)),
        ((423, 0, 247), (423, 330, 247), (472, 330, 406), (472, 0, 406)),
        ((472, 0, 406), (472, 330, 406), (314, 330, 456), (314, 0, 456)),
        ((314, 0, 456), (314, 330, 456), (265, 330, 296), (265, 0, 296)),
        ((265, 0, 296), (265, 330, 296), (423, 330, 247), (423, 0, 247)),
    ], (368.5, 165, 351.5)),
}

here = os.path.dirname(os.path.abspath(__file__))
for name, tris in MESHES.items():
    with open(os.path.join(here, name + ".obj"), "w") as f:
        f.write("# Cornell box: %s (written by make_meshes.py from Cornell's data, in mm)\n" % name)
        for t in tris:
            for v in t:
                f.write("v %g %g %g\n" % v)
        for i in range(len(tris)):
            f.write("f %d %d %d\n" % (3 * i + 1, 3 * i + 2, 3 * i + 3))
