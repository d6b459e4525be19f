"""Renders a scene file of the renderer with Blender's Cycles (CPU): the
independent reference of the render tests and benchmarks.

    blender -b --factory-startup -noaudio -P cycles_reference.py -- \
        --scene renderer/scenes/cornell-box.xml [-D name=value]... \
        --output reference.exr [--spp 1024] [--seed 0] [--threads 0]

It reads the same scene data the renderer reads: the Mitsuba XML file (the
subset the bundled scenes use: <default> and $name parameters, a perspective
sensor with fov, fov_axis and a lookat, an hdrfilm with a box filter, a path
integrator's max_depth, diffuse and conductor BSDFs by id, obj shapes and
area emitters with constant RGB values) and the OBJ meshes it names, and
refuses what it does not understand. Mitsuba's max_depth counts path
vertices (2 is direct lighting); Cycles' max_bounces is max_depth - 2. Area
emitters emit from their front face only. Clamping, light thresholds,
denoising and the view transform are off: the EXR holds linear radiance.
"""

import argparse
import math
import os
import re
import sys
import xml.etree.ElementTree as ET

import bpy


def fail(message):
    raise SystemExit("cycles_reference.py: " + message)


class SceneFile:
    """The parts of a Mitsuba scene file the bundled scenes use."""

    def __init__(self, path, defines):
        self.directory = os.path.dirname(os.path.abspath(path))
        self.root = ET.parse(path).getroot()
        self.parameters = dict(defines)
        for d in self.root.iter("default"):
            self.parameters.setdefault(d.get("name"), d.get("value"))
        self.ids = {e.get("id"): e for e in self.root.iter() if e.get("id") and e.tag != "ref"}

    def value(self, element):
        text = element.get("value")
        return re.sub(r"\$([A-Za-z_][A-Za-z0-9_]*)", lambda m: self.parameters[m.group(1)], text)

    def numbers(self, element, attribute="value"):
        text = element.get(attribute)
        text = re.sub(r"\$([A-Za-z_][A-Za-z0-9_]*)", lambda m: self.parameters[m.group(1)], text)
        return [float(x) for x in re.split(r"[,\s]+", text.strip())]

    def prop(self, element, tag, name, default=None):
        for child in element:
            if child.tag == tag and child.get("name") == name:
                return self.value(child)
        return default

    def rgb(self, element, name, default):
        for child in element:
            if child.tag == "rgb" and child.get("name") == name:
                v = self.numbers(child)
                return tuple(v * 3 if len(v) == 1 else v)
            if child.get("name") == name:
                fail("%s '%s' is not a constant <rgb>" % (child.tag, name))
        return default

    def reference(self, element, tag):
        for child in element:
            if child.tag == tag:
                return child
            if child.tag == "ref":
                name = re.sub(r"\$([A-Za-z_][A-Za-z0-9_]*)", lambda m: self.parameters[m.group(1)],
                              child.get("id"))
                target = self.ids[name]
                if target.tag == tag:
                    return target
        return None


def load_obj(path):
    vertices, faces = [], []
    with open(path) as f:
        for line in f:
            fields = line.split()
            if not fields or fields[0].startswith("#"):
                continue
            if fields[0] == "v":
                vertices.append(tuple(float(x) for x in fields[1:4]))
            elif fields[0] == "f":
                faces.append(tuple(int(x.split("/")[0]) - 1 for x in fields[1:]))
    return vertices, faces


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


def mirror_material(name, reflectance):
    material = bpy.data.materials.new(name)
    material.use_nodes = True
    nodes = material.node_tree.nodes
    nodes.clear()
    bsdf = nodes.new("ShaderNodeBsdfGlossy")
    bsdf.distribution = "SHARP"
    bsdf.inputs["Color"].default_value = (*reflectance, 1.0)
    output = nodes.new("ShaderNodeOutputMaterial")
    material.node_tree.links.new(bsdf.outputs["BSDF"], output.inputs["Surface"])
    return material


def emissive_material(name, radiance, surface):
    """`radiance` from the front face, `surface` (a material's shader) elsewhere."""
    material = bpy.data.materials.new(name)
    material.use_nodes = True
    tree = material.node_tree
    tree.nodes.clear()
    emission = tree.nodes.new("ShaderNodeEmission")
    peak = max(max(radiance), 1e-6)
    emission.inputs["Color"].default_value = (*(c / peak for c in radiance), 1.0)
    # A strength of 1 emits radiance 1 (measured: a view filled by such a
    # plane renders to 1.0).
    emission.inputs["Strength"].default_value = peak
    black = tree.nodes.new("ShaderNodeBsdfDiffuse")
    black.inputs["Color"].default_value = (*surface, 1)
    add = tree.nodes.new("ShaderNodeAddShader")
    tree.links.new(emission.outputs["Emission"], add.inputs[0])
    tree.links.new(black.outputs["BSDF"], add.inputs[1])
    geometry = tree.nodes.new("ShaderNodeNewGeometry")
    mix = tree.nodes.new("ShaderNodeMixShader")
    tree.links.new(geometry.outputs["Backfacing"], mix.inputs["Fac"])
    tree.links.new(add.outputs["Shader"], mix.inputs[1])
    tree.links.new(black.outputs["BSDF"], mix.inputs[2])
    output = tree.nodes.new("ShaderNodeOutputMaterial")
    tree.links.new(mix.outputs["Shader"], output.inputs["Surface"])
    return material


def main():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    parser = argparse.ArgumentParser(prog="cycles_reference.py")
    parser.add_argument("--scene", required=True)
    parser.add_argument("-D", action="append", default=[])
    parser.add_argument("--output", required=True)
    parser.add_argument("--spp", type=int, default=1024)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=0)
    args = parser.parse_args(argv)
    scene_file = SceneFile(args.scene, [d.split("=", 1) for d in args.D])
    root = scene_file.root

    sensor = root.find("sensor")
    if sensor is None or sensor.get("type") != "perspective":
        fail("the scene needs a perspective sensor")
    film = sensor.find("film")
    width = int(scene_file.prop(film, "integer", "width", "768"))
    height = int(scene_file.prop(film, "integer", "height", "576"))
    rfilter = film.find("rfilter")
    if rfilter is None or rfilter.get("type") != "box":
        fail("only the box filter is modelled")
    fov = float(scene_file.prop(sensor, "float", "fov"))
    fov_axis = scene_file.prop(sensor, "string", "fov_axis", "x")
    lookat = sensor.find("transform").find("lookat")
    origin = scene_file.numbers(lookat, "origin")
    target = scene_file.numbers(lookat, "target")
    up = scene_file.numbers(lookat, "up")
    integrator = root.find("integrator")
    if integrator is None or integrator.get("type") != "path":
        fail("only the path integrator is modelled")
    max_depth = int(scene_file.prop(integrator, "integer", "max_depth", "-1"))
    if max_depth < 2:
        fail("max_depth must be at least 2 (Cycles cannot render only what the camera sees)")

    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    cycles = scene.cycles
    cycles.device = "CPU"
    cycles.samples = args.spp
    cycles.use_adaptive_sampling = False
    cycles.use_denoising = False
    cycles.seed = args.seed
    bounces = max_depth - 2
    cycles.max_bounces = bounces
    cycles.diffuse_bounces = bounces
    cycles.glossy_bounces = bounces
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
    scene.render.resolution_x = width
    scene.render.resolution_y = height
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

    for index, shape in enumerate(root.findall("shape")):
        if shape.get("type") != "obj":
            fail("only obj shapes are modelled")
        vertices, faces = load_obj(os.path.join(scene_file.directory,
                                                scene_file.prop(shape, "string", "filename")))
        bsdf = scene_file.reference(shape, "bsdf")
        emitter = shape.find("emitter")
        if bsdf is None:
            albedo, kind = (0.5, 0.5, 0.5), "diffuse"
        elif bsdf.get("type") == "diffuse":
            albedo, kind = scene_file.rgb(bsdf, "reflectance", (0.5, 0.5, 0.5)), "diffuse"
        elif bsdf.get("type") == "conductor":
            albedo, kind = scene_file.rgb(bsdf, "specular_reflectance", (1, 1, 1)), "mirror"
        else:
            fail("bsdf type %s is not modelled" % bsdf.get("type"))
        name = "shape%d" % index
        if emitter is not None:
            if kind != "diffuse":
                fail("emitters are modelled on diffuse shapes only")
            material = emissive_material(name, scene_file.rgb(emitter, "radiance", (1, 1, 1)), albedo)
        elif kind == "mirror":
            material = mirror_material(name, albedo)
        else:
            material = diffuse_material(name, albedo)
        mesh = bpy.data.meshes.new(name)
        mesh.from_pydata(vertices, [], faces)
        mesh.update()
        mesh.materials.append(material)
        obj = bpy.data.objects.new(name, mesh)
        bpy.context.scene.collection.objects.link(obj)

    # Mitsuba's camera frame: x = left = normalize(cross(up, dir)), y = up,
    # z = dir; Blender's camera looks along its -z with +x to the right.
    d = [t - o for t, o in zip(target, origin)]
    n = math.sqrt(sum(x * x for x in d))
    d = [x / n for x in d]
    left = [up[1] * d[2] - up[2] * d[1], up[2] * d[0] - up[0] * d[2], up[0] * d[1] - up[1] * d[0]]
    n = math.sqrt(sum(x * x for x in left))
    left = [x / n for x in left]
    new_up = [d[1] * left[2] - d[2] * left[1], d[2] * left[0] - d[0] * left[2],
              d[0] * left[1] - d[1] * left[0]]
    camera_data = bpy.data.cameras.new("camera")
    aspect = width / height
    if fov_axis == "smaller":
        fov_axis = "y" if aspect > 1 else "x"
    elif fov_axis == "larger":
        fov_axis = "x" if aspect > 1 else "y"
    if fov_axis not in ("x", "y"):
        fail("fov_axis %s is not modelled" % fov_axis)
    camera_data.sensor_fit = "HORIZONTAL" if fov_axis == "x" else "VERTICAL"
    if fov_axis == "x":
        camera_data.angle_x = math.radians(fov)
    else:
        camera_data.angle_y = math.radians(fov)
    camera_data.clip_start = float(scene_file.prop(sensor, "float", "near_clip", "0.01"))
    camera_data.clip_end = float(scene_file.prop(sensor, "float", "far_clip", "10000"))
    camera = bpy.data.objects.new("camera", camera_data)
    import mathutils
    camera.matrix_world = mathutils.Matrix((
        (-left[0], new_up[0], -d[0], origin[0]),
        (-left[1], new_up[1], -d[1], origin[1]),
        (-left[2], new_up[2], -d[2], origin[2]),
        (0, 0, 0, 1)))
    scene.collection.objects.link(camera)
    scene.camera = camera

    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.render.image_settings.color_depth = "32"
    scene.render.image_settings.color_mode = "RGB"
    scene.render.filepath = args.output
    bpy.ops.render.render(write_still=True)


main()
