"""Read a BVH file with the PyPI `bvh` package (a parser of another lineage than ours) and
print what it found, one `key value` line each: joints, channels, frames, frame_time, and
`parent JOINT PARENT` and `offset JOINT X Y Z` per joint.

Run by tests/second_parser.rs as `python3 read_bvh.py FILE.bvh`; `.ci/run` installs the
package with pip.
"""

import sys

from bvh import Bvh

with open(sys.argv[1]) as fh:
    mocap = Bvh(fh.read())
names = mocap.get_joints_names()
print("joints", len(names))
print("channels", sum(len(mocap.joint_channels(n)) for n in names))
print("frames", mocap.nframes)
print("frame_time", mocap.frame_time)
for n in names:
    parent = mocap.joint_parent(n)
    print("parent", n, parent.name if parent is not None else "-")
    print("offset", n, *mocap.joint_offset(n))
