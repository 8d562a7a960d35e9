"""Print a scene with its [camera] width and height replaced: camera_size.py W H < in.toml."""
import re
import sys

w, h = sys.argv[1], sys.argv[2]
out, in_camera = [], False
for line in sys.stdin.read().splitlines():
    if re.match(r"^\s*\[", line):
        in_camera = line.strip() == "[camera]"
    if in_camera:
        line = re.sub(r"^(\s*width\s*=\s*)\d+", r"\g<1>" + w, line)
        line = re.sub(r"^(\s*height\s*=\s*)\d+", r"\g<1>" + h, line)
    out.append(line)
print("\n".join(out))
