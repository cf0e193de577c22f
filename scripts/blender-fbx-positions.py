"""Blender as the independent FBX reader: world joint positions of every frame of an FBX take.

    blender -b --factory-startup --python-exit-code 1 --python scripts/blender-fbx-positions.py -- IN.fbx OUT.json

Imports the file with Blender's own FBX importer (default options), then for every frame of the
armature's action writes each pose bone's head in world space, turned from Blender's world (Z up,
metres) to the crate's (Y up: x, z, -y), metres, rounded to 0.1 mm. The JSON holds `frames` (the
frame numbers, Blender's), `fps` and `joints`: bone name -> one [x, y, z] per frame.

`crates/bpmg-core/tests/data/walking-fbx-blender.json` was made by this script from
`../shared/mocap/mixamo/Walking.fbx` with Blender 3.4.1; `tests/fbx.rs` compares the crate's
reading with it.
"""

import json
import sys

import bpy

args = sys.argv[sys.argv.index("--") + 1:]
src, out = args[0], args[1]

bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.fbx(filepath=src)
armatures = [o for o in bpy.data.objects if o.type == "ARMATURE"]
if not armatures:
    sys.exit("no armature")
arm = armatures[0]
if arm.animation_data is None or arm.animation_data.action is None:
    sys.exit("no animation on the armature")
start, end = (int(round(f)) for f in arm.animation_data.action.frame_range)
scene = bpy.context.scene
joints = {b.name: [] for b in arm.pose.bones}
frames = list(range(start, end + 1))
for frame in frames:
    scene.frame_set(frame)
    for b in arm.pose.bones:
        p = arm.matrix_world @ b.head
        joints[b.name].append([round(p.x, 4), round(p.z, 4), round(-p.y, 4)])
fps = scene.render.fps / scene.render.fps_base
with open(out, "w") as f:
    json.dump({"source": src.split("/")[-1], "blender": bpy.app.version_string, "action": arm.animation_data.action.name,
               "fps": fps, "frames": frames, "joints": joints}, f, separators=(",", ":"))
print(f"{arm.name}: {len(joints)} bones, frames {start}..{end} at {fps} fps, action {arm.animation_data.action.name}")
