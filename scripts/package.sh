#!/usr/bin/env bash
# Builds dist/nurbs_atlas-<version>-linux-x86_64.zip from the built add-on: the Python package
# with its native extension and the CAD reader inside, and blender_manifest.toml. The zip
# installs through Preferences › Add-ons › Install in Blender 3.4 and as an extension in 4.2+.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
out="${1:-$root/dist}"
/usr/bin/python3 - "$root/addon/nurbs_atlas" "$out" <<'PY'
import ast, os, re, sys, zipfile

src, out = sys.argv[1], sys.argv[2]
init = open(os.path.join(src, "__init__.py"), encoding="utf-8").read()
bl_info = ast.literal_eval(re.search(r"bl_info = (\{.*?\n\})", init, re.S).group(1))
version = ".".join(str(v) for v in bl_info["version"])
manifest = open(os.path.join(src, "blender_manifest.toml"), encoding="utf-8").read()
found = re.search(r'^version = "([^"]+)"', manifest, re.M).group(1)
if found != version:
    sys.exit(f"package: bl_info's version {version} and blender_manifest.toml's {found} differ")
names = os.listdir(src)
if not any(n.startswith("_native") and n.endswith(".so") for n in names):
    sys.exit(f"package: {src} has no native extension (_native*.so): build first (scripts/build.sh)")
os.makedirs(out, exist_ok=True)
path = os.path.join(out, f"nurbs_atlas-{version}-linux-x86_64.zip")
with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
    for dirpath, dirnames, filenames in os.walk(src):
        dirnames[:] = sorted(d for d in dirnames if d != "__pycache__")
        for f in sorted(filenames):
            if f.endswith((".pyc", ".blend1")):
                continue
            full = os.path.join(dirpath, f)
            info = zipfile.ZipInfo.from_file(full, os.path.join("nurbs_atlas", os.path.relpath(full, src)))
            info.date_time = (2026, 1, 1, 0, 0, 0)  # the same zip for the same files
            with open(full, "rb") as fh:
                z.writestr(info, fh.read(), zipfile.ZIP_DEFLATED)
print(path)
PY
