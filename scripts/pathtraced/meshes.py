"""Furniture meshes made by other people, converted to finepose's model contract.

The meshes come from Debian's `sweethome3d-furniture` package (Sweet Home 3D's extra furniture
libraries: Blend Swap CC-0, Kator Legaz and Scopia, CC-BY 3.0; authors and licences in the
package's copyright file, copied beside the models as LICENSES.txt). Each is an OBJ made in another
tool by another author (other exporters, triangulations, part structures), which is the point:
finepose must not depend on how its own catalog builds meshes.

The contract (src/geometry/camera.rs): metres, +Y up, resting on y = 0, centred on x = z = 0.
Sweet Home 3D gives each model's size in centimetres and an optional rotation to make it Y-up; the
OBJ's own units are arbitrary, so the mesh is scaled to the catalogue's width/depth/height.

    python meshes.py SH3F_DIR OUT_DIR   # writes OUT_DIR/{train,val}/<name>.glb and LICENSES.txt
"""

import re
import sys
import zipfile
from pathlib import Path

import numpy as np
import trimesh

# (file name, library, catalogue id, split). The split decides which scenes may use the mesh:
# "train" meshes appear only in training scenes, "val" meshes only in validation scenes, so the
# validation split also measures meshes no training scene has shown.
MESHES = [
    ("bedside_cc0.glb", "BlendSwap-CC-0", "bedsideTable2", "train"),
    ("bookcase_cc0.glb", "BlendSwap-CC-0", "bookcase", "train"),
    ("filing_cabinet_kl.glb", "KatorLegaz", "filing-cabinet", "train"),
    ("coffee_table_scopia.glb", "Scopia", "coffee_table", "train"),
    ("oak_table_cc0.glb", "BlendSwap-CC-0", "oakTable", "val"),
    ("oak_chair_cc0.glb", "BlendSwap-CC-0", "oakChair", "val"),
    ("shelving_kl.glb", "KatorLegaz", "utility-shelving", "val"),
    ("kids_desk_scopia.glb", "Scopia", "kids_desk_table", "val"),
]

LICENCES = {
    "BlendSwap-CC-0": "CC0 1.0 (Blend Swap contributors; collected by Emmanuel Puybaret, eTeks)",
    "KatorLegaz": "CC-BY 3.0 US, (c) 2003-2008 Andrew Kator & Jennifer Legaz",
    "Scopia": "CC-BY 3.0, (c) 2010-2012 Scopia Visual Interfaces Systems, s.l.",
}


def catalogue(z: zipfile.ZipFile) -> dict:
    """The library's PluginFurnitureCatalog.properties as {id suffix: {key: value}}."""
    rows: dict = {}
    text = z.read("PluginFurnitureCatalog.properties").decode("utf-8", "replace")
    for line in text.splitlines():
        m = re.match(r"(\w+)#(\d+)=(.*)", line.strip())
        if m:
            rows.setdefault(int(m.group(2)), {})[m.group(1)] = m.group(3)
    return {r["id"].split("#")[-1]: r for r in rows.values() if "id" in r}


def load_obj(z: zipfile.ZipFile, model_path: str) -> trimesh.Trimesh:
    """One OBJ of the zip (with its MTL and textures beside it) as a single mesh."""
    folder = model_path.lstrip("/").rsplit("/", 1)[0]
    files = {n.rsplit("/", 1)[-1]: z.read(n) for n in z.namelist() if n.startswith(folder + "/")}
    name = model_path.rsplit("/", 1)[-1]
    scene = trimesh.load(
        trimesh.util.wrap_as_stream(files[name]),
        file_type="obj",
        resolver=trimesh.resolvers.FilePathResolver("/nonexistent"),
        force="scene",
        process=False,
        skip_materials=True,
    )
    mesh = scene.to_geometry() if hasattr(scene, "to_geometry") else scene.dump(concatenate=True)
    return mesh


def to_contract(mesh: trimesh.Trimesh, row: dict) -> trimesh.Trimesh:
    """Rotated Y-up, scaled to the catalogue's size (cm -> m), resting on y = 0, centred."""
    v = np.asarray(mesh.vertices, dtype=np.float64)
    if "modelRotation" in row:
        r = np.array([float(x) for x in row["modelRotation"].split()]).reshape(3, 3)
        v = v @ r.T
    lo, hi = v.min(0), v.max(0)
    size = np.array([float(row["width"]), float(row["height"]), float(row["depth"])]) / 100.0
    v = (v - (lo + hi) / 2) * (size / np.maximum(hi - lo, 1e-9))
    v[:, 1] -= v[:, 1].min()
    out = trimesh.Trimesh(v, np.asarray(mesh.faces), process=True)
    out.remove_unreferenced_vertices()
    return out


def main() -> None:
    src, out = Path(sys.argv[1]), Path(sys.argv[2])
    out.mkdir(parents=True, exist_ok=True)
    notes = []
    for file, lib, ident, split in MESHES:
        with zipfile.ZipFile(src / f"{lib}.sh3f") as z:
            row = catalogue(z)[ident]
            mesh = to_contract(load_obj(z, row["model"]), row)
        (out / split).mkdir(exist_ok=True)
        mesh.export(out / split / file)
        creator = row.get("creator", "?")
        notes.append(f"{file}: '{row.get('name')}' by {creator}, {lib} ({split}); {LICENCES[lib]}")
        print(f"{file}: {len(mesh.faces)} triangles, size {np.ptp(mesh.vertices, 0).round(3)} m")
    text = (
        "Meshes converted from Debian's sweethome3d-furniture package (metres, +Y up, on y = 0).\n"
        + "\n".join(notes)
        + "\n"
    )
    for split in ("train", "val"):
        (out / split / "LICENSES.txt").write_text(text)


if __name__ == "__main__":
    main()
