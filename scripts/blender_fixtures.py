#!/usr/bin/env python3
"""Writes tests/data/blender/: a small Blender scene exported by Blender's own glTF exporter,
the exporter-side numbers the tests compare Strata's import with, and a Cycles render of the
exported file for tests/gltf_blender.rs.

Run with the Python of a venv holding the `bpy` wheel from PyPI (never a runtime or CI
dependency; `make blender-fixtures` makes the venv under target/ and runs this):

    python3.11 -m venv target/bpy-venv
    target/bpy-venv/bin/pip install bpy==5.0.1
    target/bpy-venv/bin/python scripts/blender_fixtures.py [OUT_DIR]

Outputs (OUT_DIR defaults to tests/data/blender):
- scene.glb: exported by `bpy.ops.export_scene.gltf` (GLB, +Y up, the exporter's defaults
  otherwise: animations sampled at every frame, lighting mode "Standard"). Objects:
  `Textured` (a 2 x 2 quad showing a 256 x 256 image of four coloured quadrants: a V flip or a
  mirror swaps them), `Metal` (metallic 1, roughness 0.25), `Rough` (metallic 0, roughness
  0.9), `Emitter` (emission strength 4), `Spinner` (turns 90 degrees about Blender's +Z over
  frames 0..24, LINEAR), `Slider` (moves +1 along Blender's +X over frames 0..24, LINEAR),
  `Morph` (one shape key raising its top, value 0 at frame 0, 1 at frame 24), `Skinned` (a
  column under a two-bone armature whose upper bone bends 45 degrees by frame 24), a point
  light, a spot light and a camera (35 mm lens, 36 mm sensor, 128 x 96).
- truth.json: Blender's own numbers, computed from Blender's data and evaluated depsgraph,
  not from the file: per mesh object its glTF material name, triangles after triangulation,
  the vertices the exporter writes (distinct (vertex, corner normal, uv) triples), the
  world matrix and world-space vertex bounds at frames 0, 6, 12, 24 (Blender's Z-up
  coordinates); the camera's pose, field of view (from Blender's projection matrix) and
  the pixel each object's origin projects to (`bpy_extras.object_utils.world_to_camera_view`);
  each light's pose, power, colour and cone; the projected pixels of the centres of the
  textured quad's four quadrants with the colour Blender shows there.
- cycles-albedo.exr: the exported scene.glb imported into a fresh Blender scene and rendered
  with Cycles on the CPU at frame 0, every material replaced by an Emission shader of
  strength 1 fed by the material's own base colour (factor and texture as the importer
  built them), no lights, a black world: the image is the first-hit base colour, averaged
  over each pixel by a 1-pixel box filter (1024 samples, no adaptive sampling, no denoising,
  view transform Standard, linear float EXR): what Strata's `albedo` AOV is for `pbr`
  materials.
- point-only.glb: scene.glb without the spot light, and cycles-direct.exr: it imported the same
  way and rendered with every material a white Diffuse BSDF (roughness 0: Lambert) lit by the
  point light alone (radius 0, no soft falloff), direct light only (max bounces 0), light
  threshold 0, otherwise as cycles-albedo.exr: what Strata's `direct` integrator gives the file
  with a white `diffuse` material.

Deterministic up to the exporter's and Cycles' own behaviour (Cycles' seed is fixed)."""
import json
import math
import os
import sys

import bpy  # first: it makes bmesh, mathutils and bpy_extras importable
import bmesh  # noqa: E402
from bpy_extras.object_utils import world_to_camera_view
from mathutils import Vector

OUT = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", "tests", "data", "blender"))
W, H = 128, 96
FPS = 24
FRAMES = [0, 6, 12, 24]
CYCLES_SPP = 1024
# The textured quad's image quadrants as seen in Blender (image top-left, top-right,
# bottom-left, bottom-right), sRGB byte values 0 or 255 so their decoding is exact.
# 256 texels across: a texel is a tenth of a pixel in the render, so the one-texel band where
# bilinear filtering blends two quadrants (or, through REPEAT, the opposite edge) covers a tenth
# of a pixel. Cycles filters 8-bit sRGB textures before decoding them, Strata decodes the texels
# first: with an 8 x 8 image the blended bands were three pixels wide and differed by up to 0.29 (red/green midpoint: linear 0.5 + 0.5 against 0.26 + 0.19).
TEXELS = 256
QUADRANTS = {"top_left": (1, 0, 0), "top_right": (0, 1, 0), "bottom_left": (0, 0, 1), "bottom_right": (1, 1, 1)}


def material(name, base, metallic=0.0, roughness=0.5, emission=None, strength=0.0, image=None):
    m = bpy.data.materials.new(name)
    m.use_nodes = True
    bsdf = next(n for n in m.node_tree.nodes if n.type == "BSDF_PRINCIPLED")
    bsdf.inputs["Base Color"].default_value = (*base, 1.0)
    bsdf.inputs["Metallic"].default_value = metallic
    bsdf.inputs["Roughness"].default_value = roughness
    if emission is not None:
        bsdf.inputs["Emission Color"].default_value = (*emission, 1.0)
        bsdf.inputs["Emission Strength"].default_value = strength
    if image is not None:
        tex = m.node_tree.nodes.new("ShaderNodeTexImage")
        tex.image = image
        tex.interpolation = "Linear"
        m.node_tree.links.new(tex.outputs["Color"], bsdf.inputs["Base Color"])
    return m


def mesh_object(name, build, mat, location, rotation=(0, 0, 0)):
    me = bpy.data.meshes.new(name)
    bm = bmesh.new()
    bm.loops.layers.uv.new("UVMap")  # calc_uvs fills it; the column keeps (0, 0)
    build(bm)
    bm.to_mesh(me)
    bm.free()
    ob = bpy.data.objects.new(name, me)
    bpy.context.scene.collection.objects.link(ob)
    ob.location = location
    ob.rotation_euler = rotation
    me.materials.append(mat)
    return ob


def quadrant_image():
    n = TEXELS
    img = bpy.data.images.new("quadrants", n, n, alpha=False)
    px = []
    for row in range(n):  # Blender's rows run from the bottom
        for col in range(n):
            key = ("top_" if row >= n // 2 else "bottom_") + ("left" if col < n // 2 else "right")
            px += [*QUADRANTS[key], 1.0]
    img.pixels = px
    path = os.path.join(bpy.app.tempdir, "quadrants.png")
    img.filepath_raw = path
    img.file_format = "PNG"
    img.save()
    img.reload()
    return img


def set_linear(id_block):
    """Every keyframe of `id_block`'s action LINEAR (Blender 5's layered actions too)."""
    act = id_block.animation_data.action
    curves = []
    if hasattr(act, "layers") and act.layers:
        for layer in act.layers:
            for strip in layer.strips:
                for bag in strip.channelbags:
                    curves += list(bag.fcurves)
    else:
        curves = list(act.fcurves)
    for fc in curves:
        for k in fc.keyframe_points:
            k.interpolation = "LINEAR"


def build_scene():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.fps = FPS
    scene.render.fps_base = 1.0
    scene.frame_start, scene.frame_end = 0, 24
    scene.render.resolution_x, scene.render.resolution_y = W, H
    scene.render.resolution_percentage = 100

    img = quadrant_image()
    tex = mesh_object(
        "Textured",
        lambda bm: bmesh.ops.create_grid(bm, x_segments=1, y_segments=1, size=1.0, calc_uvs=True),
        material("TexturedMat", (1, 1, 1), roughness=0.8, image=img),
        (-2.4, 0.0, 1.6),
        (math.pi / 2, 0, 0),
    )
    mesh_object(
        "Metal",
        lambda bm: bmesh.ops.create_uvsphere(bm, u_segments=16, v_segments=8, radius=0.8, calc_uvs=True),
        material("MetalMat", (0.9, 0.6, 0.2), metallic=1.0, roughness=0.25),
        (0.0, 0.6, 1.0),
    )
    mesh_object(
        "Rough",
        lambda bm: bmesh.ops.create_cube(bm, size=1.2, calc_uvs=True),
        material("RoughMat", (0.2, 0.3, 0.8), roughness=0.9),
        (2.6, 0.0, 0.6),
        (0, 0, math.radians(30)),
    )
    mesh_object(
        "Emitter",
        lambda bm: bmesh.ops.create_cube(bm, size=0.5, calc_uvs=True),
        material("EmitterMat", (0.8, 0.8, 0.8), emission=(1.0, 0.7, 0.3), strength=4.0),
        (0.0, 1.2, 2.7),
    )
    spinner = mesh_object(
        "Spinner",
        lambda bm: bmesh.ops.create_cube(bm, size=0.8, calc_uvs=True),
        material("SpinnerMat", (0.8, 0.2, 0.2), roughness=0.6),
        (-1.2, -2.0, 0.4),
    )
    slider = mesh_object(
        "Slider",
        lambda bm: bmesh.ops.create_cube(bm, size=0.5, calc_uvs=True),
        material("SliderMat", (0.2, 0.8, 0.2), roughness=0.6),
        (0.8, -2.0, 0.25),
    )
    spinner.rotation_euler = (0, 0, 0)
    spinner.keyframe_insert("rotation_euler", frame=0)
    spinner.rotation_euler = (0, 0, math.pi / 2)
    spinner.keyframe_insert("rotation_euler", frame=24)
    set_linear(spinner)
    slider.keyframe_insert("location", frame=0)
    slider.location.x += 1.0
    slider.keyframe_insert("location", frame=24)
    set_linear(slider)

    # Morph: a cube whose shape key "Up" raises its top face by 0.6.
    morph = mesh_object(
        "Morph",
        lambda bm: bmesh.ops.create_cube(bm, size=0.8, calc_uvs=True),
        material("MorphMat", (0.7, 0.5, 0.9), roughness=0.7),
        (-4.3, 1.0, 0.4),
    )
    morph.shape_key_add(name="Basis")
    up = morph.shape_key_add(name="Up")
    for i, v in enumerate(morph.data.vertices):
        if v.co.z > 0:
            up.data[i].co = v.co + Vector((0, 0, 0.6))
    up.value = 0.0
    up.keyframe_insert("value", frame=0)
    up.value = 1.0
    up.keyframe_insert("value", frame=24)
    up.value = 0.0
    set_linear(morph.data.shape_keys)

    # Skinned: a 0.3 x 0.3 x 2 column of 4 segments under a two-bone armature.
    def column(bm):
        prev = None
        rings = []
        for k in range(5):
            z = 0.5 * k
            ring = [bm.verts.new((x, y, z)) for x, y in ((-0.15, -0.15), (0.15, -0.15), (0.15, 0.15), (-0.15, 0.15))]
            rings.append(ring)
        for a, b in zip(rings, rings[1:]):
            for i in range(4):
                j = (i + 1) % 4
                bm.faces.new((a[i], a[j], b[j], b[i]))
        bm.faces.new(list(reversed(rings[0])))
        bm.faces.new(rings[-1])

    skinned = mesh_object("Skinned", column, material("SkinnedMat", (0.9, 0.9, 0.3), roughness=0.7), (0, 0, 0))
    arm_data = bpy.data.armatures.new("Rig")
    rig = bpy.data.objects.new("Rig", arm_data)
    scene.collection.objects.link(rig)
    rig.location = (3.6, 2.4, 0.0)
    bpy.context.view_layer.objects.active = rig
    bpy.ops.object.mode_set(mode="EDIT")
    lower = arm_data.edit_bones.new("Lower")
    lower.head, lower.tail = (0, 0, 0), (0, 0, 1)
    upper = arm_data.edit_bones.new("Upper")
    upper.head, upper.tail = (0, 0, 1), (0, 0, 2)
    upper.parent = lower
    bpy.ops.object.mode_set(mode="OBJECT")
    skinned.parent = rig
    mod = skinned.modifiers.new("Armature", "ARMATURE")
    mod.object = rig
    g_lo, g_up = skinned.vertex_groups.new(name="Lower"), skinned.vertex_groups.new(name="Upper")
    for v in skinned.data.vertices:
        w = min(max((v.co.z - 0.5) / 1.0, 0.0), 1.0)
        if w < 1:
            g_lo.add([v.index], 1 - w, "REPLACE")
        if w > 0:
            g_up.add([v.index], w, "REPLACE")
    pb = rig.pose.bones["Upper"]
    pb.rotation_mode = "XYZ"
    pb.rotation_euler = (0, 0, 0)
    pb.keyframe_insert("rotation_euler", frame=0)
    pb.rotation_euler = (math.radians(45), 0, 0)
    pb.keyframe_insert("rotation_euler", frame=24)
    set_linear(rig)

    # Lights (radius 0: the glTF point light) and the camera.
    def light(name, kind, energy, color, location, target, **extra):
        d = bpy.data.lights.new(name, kind)
        d.energy, d.color = energy, color
        d.shadow_soft_size = 0.0
        for k, v in extra.items():
            setattr(d, k, v)
        ob = bpy.data.objects.new(name, d)
        scene.collection.objects.link(ob)
        ob.location = location
        ob.rotation_euler = (Vector(target) - Vector(location)).to_track_quat("-Z", "Y").to_euler()
        return ob

    light("Point", "POINT", 500.0, (1.0, 0.8, 0.6), (2.0, -2.5, 4.0), (0, 0, 0))
    light("Spot", "SPOT", 800.0, (0.6, 0.8, 1.0), (-2.0, -3.0, 5.0), (-1.0, 0.0, 0.5),
          spot_size=math.radians(60), spot_blend=0.3)
    cam_data = bpy.data.cameras.new("Camera")
    cam_data.lens, cam_data.sensor_width, cam_data.sensor_fit = 35.0, 36.0, "AUTO"
    cam_data.clip_start, cam_data.clip_end = 0.1, 100.0
    cam = bpy.data.objects.new("Camera", cam_data)
    scene.collection.objects.link(cam)
    cam.location = (0.4, -10.0, 3.6)
    cam.rotation_euler = (Vector((0.0, 0.0, 1.0)) - cam.location).to_track_quat("-Z", "Y").to_euler()
    scene.camera = cam
    return scene, tex


def vec(v):
    return [float(x) for x in v]


def matrix(m):
    return [[float(m[i][j]) for j in range(4)] for i in range(4)]


def truths(scene, tex):
    out = {"fps": FPS, "frames": FRAMES, "resolution": [W, H], "objects": {}, "lights": {}, "camera": {}}
    dg = bpy.context.evaluated_depsgraph_get()
    cam = scene.camera
    for ob in sorted(scene.objects, key=lambda o: o.name):
        if ob.type != "MESH":
            continue
        rec = {"material": ob.data.materials[0].name, "frames": {}}
        for f in FRAMES:
            scene.frame_set(f)
            dg = bpy.context.evaluated_depsgraph_get()
            ev = ob.evaluated_get(dg)
            me = ev.to_mesh()
            me.calc_loop_triangles()
            mw = ev.matrix_world.copy()
            world = [mw @ v.co for v in me.vertices]
            lo = [min(p[i] for p in world) for i in range(3)]
            hi = [max(p[i] for p in world) for i in range(3)]
            fr = {"matrix_world": matrix(mw), "bounds_min": vec(lo), "bounds_max": vec(hi)}
            if f == 0:
                uv = me.uv_layers.active.data if me.uv_layers.active else None
                corners = set()
                for t in me.loop_triangles:
                    for li, vi, n in zip(t.loops, t.vertices, t.split_normals):
                        key = (vi, tuple(round(x, 6) for x in n))
                        if uv is not None:
                            key += tuple(round(x, 6) for x in uv[li].uv)
                        corners.add(key)
                rec["triangles"] = len(me.loop_triangles)
                rec["exported_vertices"] = len(corners)
                rec["blender_vertices"] = len(me.vertices)
                p = world_to_camera_view(scene, cam, mw.translation)
                rec["origin_world"] = vec(mw.translation)
                rec["origin_pixel"] = [p.x * W, (1.0 - p.y) * H]
            rec["frames"][str(f)] = fr
            ev.to_mesh_clear()
        out["objects"][ob.name] = rec
    scene.frame_set(0)
    # The textured quad's quadrant centres: local (±0.5, ±0.5, 0) of the 2 x 2 grid (local +y
    # is the image's top: uv v runs along local y).
    q = {}
    for key, (x, y) in {"top_left": (-0.5, 0.5), "top_right": (0.5, 0.5), "bottom_left": (-0.5, -0.5),
                        "bottom_right": (0.5, -0.5)}.items():
        wpt = tex.matrix_world @ Vector((x, y, 0.0))
        p = world_to_camera_view(scene, cam, wpt)
        q[key] = {"world": vec(wpt), "pixel": [p.x * W, (1.0 - p.y) * H], "srgb": list(QUADRANTS[key])}
    out["textured_quadrants"] = q
    for ob in scene.objects:
        if ob.type != "LIGHT":
            continue
        d = ob.data
        rec = {"type": d.type, "location": vec(ob.matrix_world.translation),
               "direction": vec((ob.matrix_world.to_3x3() @ Vector((0, 0, -1))).normalized()),
               "energy_w": d.energy, "color": vec(d.color)}
        if d.type == "SPOT":
            rec["spot_size"] = d.spot_size
            rec["spot_blend"] = d.spot_blend
        out["lights"][ob.name] = rec
    mw = cam.matrix_world
    proj = cam.calc_matrix_camera(bpy.context.evaluated_depsgraph_get(), x=W, y=H)
    out["camera"] = {
        "location": vec(mw.translation),
        "forward": vec((mw.to_3x3() @ Vector((0, 0, -1))).normalized()),
        "up": vec((mw.to_3x3() @ Vector((0, 1, 0))).normalized()),
        "yfov": 2.0 * math.atan(1.0 / proj[1][1]),
        "xfov": 2.0 * math.atan(1.0 / proj[0][0]),
        "lens_mm": cam.data.lens,
        "sensor_width_mm": cam.data.sensor_width,
    }
    return out


def export(path):
    bpy.context.scene.frame_set(0)
    bpy.ops.export_scene.gltf(
        filepath=path,
        export_format="GLB",
        export_yup=True,
        export_apply=False,
        export_cameras=True,
        export_lights=True,
        export_animations=True,
        export_morph=True,
        export_skins=True,
    )


def render_cycles(glb, exr, direct=False):
    """The exported file imported into a fresh scene and rendered: base colour as emission,
    no lights; or (`direct`) every material a white Diffuse BSDF lit by the file's lights
    alone, direct light only (no bounces)."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    bpy.ops.import_scene.gltf(filepath=glb)
    scene.render.fps, scene.render.fps_base = FPS, 1.0
    for ob in list(scene.objects):
        if ob.type == "LIGHT" and not direct:
            bpy.data.objects.remove(ob)
    for light in bpy.data.lights:
        light.shadow_soft_size = 0.0
        if hasattr(light, "use_soft_falloff"):
            light.use_soft_falloff = False
    scene.camera = next(o for o in scene.objects if o.type == "CAMERA")
    for m in bpy.data.materials:
        nt = m.node_tree
        bsdf = next(n for n in nt.nodes if n.type == "BSDF_PRINCIPLED")
        out = next(n for n in nt.nodes if n.type == "OUTPUT_MATERIAL")
        if direct:
            d = nt.nodes.new("ShaderNodeBsdfDiffuse")
            d.inputs["Color"].default_value = (1.0, 1.0, 1.0, 1.0)
            d.inputs["Roughness"].default_value = 0.0
            nt.links.new(d.outputs["BSDF"], out.inputs["Surface"])
            continue
        em = nt.nodes.new("ShaderNodeEmission")
        em.inputs["Strength"].default_value = 1.0
        base = bsdf.inputs["Base Color"]
        if base.is_linked:
            nt.links.new(base.links[0].from_socket, em.inputs["Color"])
        else:
            em.inputs["Color"].default_value = base.default_value
        nt.links.new(em.outputs["Emission"], out.inputs["Surface"])
    world = bpy.data.worlds.new("black")
    world.use_nodes = True
    world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.0
    scene.world = world
    r = scene.render
    r.engine = "CYCLES"
    r.resolution_x, r.resolution_y, r.resolution_percentage = W, H, 100
    r.film_transparent = False
    r.use_motion_blur = False
    c = scene.cycles
    c.device = "CPU"
    c.samples = CYCLES_SPP
    c.use_adaptive_sampling = False
    c.use_denoising = False
    c.seed = 0
    c.pixel_filter_type = "BOX"
    c.filter_width = 1.0
    c.max_bounces = 0
    c.light_sampling_threshold = 0.0
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    scene.view_settings.exposure = 0.0
    scene.view_settings.gamma = 1.0
    s = r.image_settings
    s.file_format = "OPEN_EXR"
    s.color_mode = "RGB"
    s.color_depth = "32"
    s.exr_codec = "ZIP"
    scene.frame_set(0)
    r.filepath = exr
    bpy.ops.render.render(write_still=True)


def main():
    os.makedirs(OUT, exist_ok=True)
    glb = os.path.join(OUT, "scene.glb")
    scene, tex = build_scene()
    t = truths(scene, tex)
    export(glb)
    # The same scene without the spot, for the direct-light comparison: Cycles smooths a spot's
    # edge by its own rule, not glTF's inner/outer cone falloff, so only the point light is
    # compared.
    bpy.data.objects.remove(bpy.data.objects["Spot"])
    export(os.path.join(OUT, "point-only.glb"))
    t["exporter"] = {"blender": bpy.app.version_string, "options": "GLB, export_yup, defaults otherwise"}
    with open(os.path.join(OUT, "truth.json"), "w") as f:
        json.dump(t, f, indent=1, sort_keys=True)
        f.write("\n")
    render_cycles(glb, os.path.join(OUT, "cycles-albedo.exr"))
    render_cycles(os.path.join(OUT, "point-only.glb"), os.path.join(OUT, "cycles-direct.exr"), direct=True)


main()
