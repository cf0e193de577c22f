"""Blender as the independent client of `bpmg synth --onto X.glb -o out.glb`.

    blender -b --factory-startup --python-exit-code 1 --python scripts/blender-character.py -- out.glb [render.png]

Imports the file, finds its armature and the one animation, and prints the hips' world path
(Blender's world: Z up, metres) on the first and last frames and the meshes' vertex counts; with
a second argument it renders the middle frame (Cycles on the CPU) from a camera beside the path,
for docs. Exits non-zero when there is no armature, no animation, or the hips do not travel.
"""

import sys

import bpy
import numpy
from mathutils import Vector

numpy.bool = bool  # Blender 3.4's glTF importer uses numpy.bool, which numpy >= 1.24 lacks.

args = sys.argv[sys.argv.index("--") + 1:]
path = args[0]
render = args[1] if len(args) > 1 else None

bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.gltf(filepath=path)
armatures = [o for o in bpy.data.objects if o.type == "ARMATURE"]
meshes = [o for o in bpy.data.objects if o.type == "MESH"]
if not armatures:
    sys.exit("no armature")
arm = armatures[0]
if arm.animation_data is None or arm.animation_data.action is None:
    sys.exit("no animation on the armature")
start, end = (int(f) for f in arm.animation_data.action.frame_range)
hips = next(b for b in arm.pose.bones if b.name.endswith("Hips"))


def hips_at(frame):
    bpy.context.scene.frame_set(frame)
    return arm.matrix_world @ hips.head


a, b = hips_at(start), hips_at(end)
travel = ((b.x - a.x) ** 2 + (b.y - a.y) ** 2) ** 0.5
print(f"armature {arm.name}: {len(arm.pose.bones)} bones, frames {start}..{end}")
print(f"meshes: {', '.join(f'{m.name} ({len(m.data.vertices)} vertices)' for m in meshes)}")
print(f"hips: {tuple(round(v, 3) for v in a)} -> {tuple(round(v, 3) for v in b)}, travelled {travel:.2f} m")
if travel < 0.5:
    sys.exit("the hips do not travel")

if render:
    scene = bpy.context.scene
    middle = (start + end) // 2
    scene.frame_set(middle)
    centre = arm.matrix_world @ hips.head
    bpy.ops.mesh.primitive_plane_add(size=40, location=(centre.x, centre.y, 0))
    bpy.ops.object.light_add(type="SUN", location=(0, 0, 10))
    bpy.context.object.data.energy = 4
    bpy.context.object.rotation_euler = (0.6, 0.2, 0.8)
    bpy.ops.object.camera_add(location=(centre.x + 3.8, centre.y - 3.8, 1.3))
    camera = bpy.context.object
    direction = centre - camera.location - Vector((0, 0, 0.15))
    camera.rotation_euler = direction.to_track_quat("-Z", "Y").to_euler()
    scene.camera = camera
    world = bpy.data.worlds.new("sky")
    world.color = (0.35, 0.38, 0.42)
    scene.world = world
    scene.render.engine = "CYCLES"
    scene.cycles.samples = 16
    scene.cycles.use_denoising = False
    scene.render.resolution_x, scene.render.resolution_y = 640, 400
    scene.render.filepath = render
    bpy.ops.render.render(write_still=True)
    print(f"rendered frame {middle} to {render}")
