"""Imports a BVH file in Blender and prints its joint (bone) and frame counts.

Run: blender --background --factory-startup --python tools/blender_import_check.py -- FILE.bvh
Prints one line `bones=<n> frames=<n>` and exits non-zero if the import fails.
"""
import builtins
import sys

import bpy

# Debian's Blender 3.4 runs on Python 3.11, where its BVH importer's `open(path, "rU")` is an
# error; drop the obsolete "U" flag so the importer itself runs unchanged.
_open = builtins.open


def _open_without_u(file, mode="r", *args, **kwargs):
    return _open(file, mode.replace("U", ""), *args, **kwargs)


builtins.open = _open_without_u

path = sys.argv[sys.argv.index("--") + 1]
for obj in list(bpy.data.objects):
    bpy.data.objects.remove(obj)
result = bpy.ops.import_anim.bvh(filepath=path, update_scene_fps=True, update_scene_duration=True)
if "FINISHED" not in result:
    print(f"import failed: {result}")
    sys.exit(1)
arm = next(o for o in bpy.data.objects if o.type == "ARMATURE")
start, end = arm.animation_data.action.frame_range
frames = int(round(end - start)) + 1
print(f"bones={len(arm.data.bones)} frames={frames}")
