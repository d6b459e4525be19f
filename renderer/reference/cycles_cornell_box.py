"""The Cornell box of renderer/src/cornell_box.cpp, rendered by Blender's
Cycles (CPU) as the independent reference of the render tests and benchmarks.

    blender -b --factory-startup -noaudio -P cycles_cornell_box.py -- \
        --output reference.exr [--resolution 64] [--spp 1024] [--max-depth 8] \
        [--seed 0] [--threads 0]

The scene is the same data: Cornell's quadrilaterals in millimetres (Luisa's
coordinates: y up, the camera at (278, 273, -800) looking along +z), the RGB
albedos and the light's radiance (17, 12, 4) from its front face only, a
pinhole camera with Cornell's 35 mm lens and 25 mm film, a one-pixel box
filter. --max-depth counts surface interactions as Luisa's path tracer does
(1 is direct lighting, Cycles' max_bounces 0). Clamping, light thresholds,
denoising and the view transform are off: the EXR holds linear radiance.
"""

import argparse
import math
import sys

import bpy

WHITE = (0.725, 0.71, 0.68)
RED = (0.63, 0.065, 0.05)
GREEN = (0.14, 0.45, 0.091)
LIGHT_RADIANCE = (17.0, 12.0, 4.0)

# Each quadrilateral as Cornell gives it, with a point it faces.
ROOM_CENTRE = (278.0, 274.4, 279.6)
QUADS = [
    # floor, ceiling, back wall, green (x = 0) and red walls
    ([(552.8, 0, 0), (0, 0, 0), (0, 0, 559.2), (549.6, 0, 559.2)], "white", ROOM_CENTRE),
    ([(556, 548.8, 0), (556, 548.8, 559.2), (0, 548.8, 559.2), (0, 548.8, 0)], "white", ROOM_CENTRE),
    ([(549.6, 0, 559.2), (0, 0, 559.2), (0, 548.8, 559.2), (556, 548.8, 559.2)], "white", ROOM_CENTRE),
    ([(0, 0, 559.2), (0, 0, 0), (0, 548.8, 0), (0, 548.8, 559.2)], "green", ROOM_CENTRE),
    ([(552.8, 0, 0), (549.6, 0, 559.2), (556, 548.8, 559.2), (556, 548.8, 0)], "red", ROOM_CENTRE),
]
LIGHT = ([(343, 548.7, 227), (343, 548.7, 332), (213, 548.7, 332), (213, 548.7, 227)],
         (278.0, 0.0, 279.5))
SHORT_BLOCK = ((186.0, 82.5, 168.5), [
    [(130, 165, 65), (82, 165, 225), (240, 165, 272), (290, 165, 114)],
    [(290, 0, 114), (290, 165, 114), (240, 165, 272), (240, 0, 272)],
    [(130, 0, 65), (130, 165, 65), (290, 165, 114), (290, 0, 114)],
    [(82, 0, 225), (82, 165, 225), (130, 165, 65), (130, 0, 65)],
    [(240, 0, 272), (240, 165, 272), (82, 165, 225), (82, 0, 225)],
])
TALL_BLOCK = ((368.5, 165.0, 351.5), [
    [(423, 330, 247), (265, 330, 296), (314, 330, 456), (472, 330, 406)],
    [(423, 0, 247), (423, 330, 247), (472, 330, 406), (472, 0, 406)],
    [(472, 0, 406), (472, 330, 406), (314, 330, 456), (314, 0, 456)],
    [(314, 0, 456), (314, 330, 456), (265, 330, 296), (265, 0, 296)],
    [(265, 0, 296), (265, 330, 296), (423, 330, 247), (423, 0, 247)],
])


def sub(u, v):
    return tuple(a - b for a, b in zip(u, v))


def cross(u, v):
    return (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])


def dot(u, v):
    return sum(a * b for a, b in zip(u, v))


def oriented(quad, inside):
    """The quadrilateral wound so that its front face looks at `inside`."""
    a, b, c, d = quad
    if dot(cross(sub(b, a), sub(c, a)), sub(inside, a)) < 0:
        return [a, d, c, b]
    return [a, b, c, d]


def diffuse_material(name, albedo):
    material = bpy.data.materials.new(name)
    material.use_nodes = True
    nodes = material.node_tree.nodes
    nodes.clear()
    bsdf = nodes.new("ShaderNodeBsdfDiffuse")
    bsdf.inputs["Color"].default_value = (*albedo, 1.0)
    bsdf.inputs["Roughness"].default_value = 0.0  # Lambertian
    output = nodes.new("ShaderNodeOutputMaterial")
    material.node_tree.links.new(bsdf.outputs["BSDF"], output.inputs["Surface"])
    return material


def light_material():
    """Emission of the light's radiance from the front face only."""
    material = bpy.data.materials.new("light")
    material.use_nodes = True
    tree = material.node_tree
    tree.nodes.clear()
    emission = tree.nodes.new("ShaderNodeEmission")
    peak = max(LIGHT_RADIANCE)
    emission.inputs["Color"].default_value = (*(c / peak for c in LIGHT_RADIANCE), 1.0)
    # A strength of 1 emits radiance 1 (measured: a view filled by such a
    # plane renders to 1.0).
    emission.inputs["Strength"].default_value = peak
    black = tree.nodes.new("ShaderNodeBsdfDiffuse")
    black.inputs["Color"].default_value = (0, 0, 0, 1)
    geometry = tree.nodes.new("ShaderNodeNewGeometry")
    mix = tree.nodes.new("ShaderNodeMixShader")
    tree.links.new(geometry.outputs["Backfacing"], mix.inputs["Fac"])
    tree.links.new(emission.outputs["Emission"], mix.inputs[1])
    tree.links.new(black.outputs["BSDF"], mix.inputs[2])
    output = tree.nodes.new("ShaderNodeOutputMaterial")
    tree.links.new(mix.outputs["Shader"], output.inputs["Surface"])
    return material


def add_mesh(name, quads, material):
    vertices, faces = [], []
    for quad in quads:
        faces.append(tuple(range(len(vertices), len(vertices) + 4)))
        vertices.extend(quad)
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(vertices, [], faces)
    mesh.update()
    mesh.materials.append(material)
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)


def main():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    parser = argparse.ArgumentParser(prog="cycles_cornell_box.py")
    parser.add_argument("--output", required=True)
    parser.add_argument("--resolution", type=int, default=64)
    parser.add_argument("--spp", type=int, default=1024)
    parser.add_argument("--max-depth", type=int, default=8)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=0)
    args = parser.parse_args(argv)

    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    cycles = scene.cycles
    cycles.device = "CPU"
    cycles.samples = args.spp
    cycles.use_adaptive_sampling = False
    cycles.use_denoising = False
    cycles.seed = args.seed
    cycles.max_bounces = args.max_depth - 1
    cycles.diffuse_bounces = args.max_depth - 1
    cycles.glossy_bounces = args.max_depth - 1
    cycles.transmission_bounces = 0
    cycles.volume_bounces = 0
    cycles.transparent_max_bounces = 0
    cycles.sample_clamp_direct = 0.0
    cycles.sample_clamp_indirect = 0.0
    cycles.light_sampling_threshold = 0.0
    cycles.blur_glossy = 0.0
    cycles.caustics_reflective = True
    cycles.caustics_refractive = True
    cycles.pixel_filter_type = "BOX"
    cycles.filter_width = 1.0
    scene.render.threads_mode = "FIXED" if args.threads else "AUTO"
    if args.threads:
        scene.render.threads = args.threads
    scene.render.resolution_x = args.resolution
    scene.render.resolution_y = args.resolution
    scene.render.resolution_percentage = 100
    scene.render.film_transparent = False
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    scene.view_settings.exposure = 0.0
    scene.view_settings.gamma = 1.0
    world = bpy.data.worlds.new("black")
    world.use_nodes = True
    world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.0
    scene.world = world

    materials = {"white": diffuse_material("white", WHITE),
                 "red": diffuse_material("red", RED),
                 "green": diffuse_material("green", GREEN)}
    for i, (quad, colour, inside) in enumerate(QUADS):
        add_mesh(f"wall{i}", [oriented(quad, inside)], materials[colour])
    quad, inside = LIGHT
    add_mesh("light", [oriented(quad, inside)], light_material())
    for name, (centre, faces) in (("short", SHORT_BLOCK), ("tall", TALL_BLOCK)):
        quads = []
        for face in faces:
            mid = tuple((a + c) * 0.5 for a, c in zip(face[0], face[2]))
            away = tuple(2 * m - c for m, c in zip(mid, centre))
            quads.append(oriented(face, away))
        add_mesh(name, quads, materials["white"])

    camera_data = bpy.data.cameras.new("camera")
    camera_data.sensor_fit = "VERTICAL"
    camera_data.angle_y = 2.0 * math.atan(12.5 / 35.0)
    camera_data.clip_start = 1.0
    camera_data.clip_end = 10000.0
    camera = bpy.data.objects.new("camera", camera_data)
    # Blender's camera looks along its -z with +y up: turned half a circle
    # about y, it looks along +z with +y up, as Luisa's camera does.
    camera.location = (278.0, 273.0, -800.0)
    camera.rotation_euler = (0.0, math.pi, 0.0)
    scene.collection.objects.link(camera)
    scene.camera = camera

    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.render.image_settings.color_depth = "32"
    scene.render.image_settings.color_mode = "RGB"
    scene.render.filepath = args.output
    bpy.ops.render.render(write_still=True)


main()
