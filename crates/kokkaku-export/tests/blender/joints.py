"""Import BVH files with Blender's own BVH importer and report joint world positions.

Run by tests/blender.rs as
    blender -b --factory-startup --python joints.py -- OUT.tsv FRAMES FILE.bvh...
FRAMES is a comma-separated list of 0-based BVH frame indices. OUT.tsv has one line per
file, frame and bone: `file<TAB>frame<TAB>bone<TAB>x<TAB>y<TAB>z`, positions in the BVH's
own frame and unit (y up): Blender's world positions of the bone heads turned back from
Blender's z up; and one line `file<TAB>bones<TAB>N` per file.
"""

import builtins
import sys

import bpy

# Debian's Blender 3.4 BVH importer opens files with mode 'rU', which its Python 3.11
# rejects ("invalid mode"); drop the 'U' (universal newlines are the default anyway).
_open = builtins.open


def _open_without_u(file, mode="r", *args, **kwargs):
    if isinstance(mode, str) and "U" in mode:
        mode = mode.replace("U", "")
    return _open(file, mode, *args, **kwargs)


builtins.open = _open_without_u

argv = sys.argv[sys.argv.index("--") + 1 :]
out_path, frames_arg, files = argv[0], argv[1], argv[2:]
frames = [int(f) for f in frames_arg.split(",") if f]
lines = []
for path in files:
    bpy.ops.wm.read_factory_settings(use_empty=True)
    # Defaults of the importer: global scale 1, BVH y up turned to Blender's z up
    # (axis_forward -Z, axis_up Y), first BVH frame at scene frame 1.
    bpy.ops.import_anim.bvh(filepath=path, frame_start=1, update_scene_duration=True)
    obj = next(o for o in bpy.context.scene.objects if o.type == "ARMATURE")
    lines.append("%s\tbones\t%d" % (path, len(obj.pose.bones)))
    for f in frames:
        bpy.context.scene.frame_set(f + 1)
        for pb in obj.pose.bones:
            w = obj.matrix_world @ pb.head
            # Blender (x, y, z) z up = BVH (x, -z, y): back to BVH (x, y, z) = (x, z, -y).
            lines.append("%s\t%d\t%s\t%.6f\t%.6f\t%.6f" % (path, f, pb.name, w.x, w.z, -w.y))
with _open(out_path, "w") as fh:
    fh.write("\n".join(lines) + "\n")
print("kokkaku-blender: %d files" % len(files))
