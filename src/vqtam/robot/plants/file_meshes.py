"""The mesh files a robot file names: STL, Wavefront OBJ and COLLADA DAE, as triangles.

Read for the collision model of a URDF arm (:mod:`vqtam.robot.plants.file_geometry`).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

__all__ = ["read_dae", "read_mesh", "read_obj"]


def read_obj(path) -> np.ndarray:
    """Triangles of a Wavefront OBJ file (``v`` and ``f`` lines; polygons fanned),
    shape (m, 3, 3), file units."""
    verts, faces = [], []
    for line in Path(path).read_text(errors="replace").splitlines():
        parts = line.split()
        if not parts:
            continue
        if parts[0] == "v":
            verts.append([float(x) for x in parts[1:4]])
        elif parts[0] == "f":
            idx = [int(p.split("/")[0]) for p in parts[1:]]
            faces += [(idx[0], idx[k], idx[k + 1]) for k in range(1, len(idx) - 1)]
    if not faces:
        raise ValueError(f"{path} holds no faces")
    v = np.asarray(verts, dtype=float)
    f = np.asarray(faces, dtype=np.int64)
    f = np.where(f < 0, len(v) + f, f - 1)  # OBJ counts from 1; negative: from the end
    return v[f]


def _strip_ns(root: ET.Element) -> None:
    for el in root.iter():
        if isinstance(el.tag, str) and "}" in el.tag:
            el.tag = el.tag.split("}", 1)[1]


def read_dae(path) -> np.ndarray:
    """Triangles of a COLLADA file, shape (m, 3, 3), metres (``<unit meter>`` applied).

    Every ``<triangles>``, ``<polylist>`` and ``<polygons>`` of every ``<geometry>`` (polygons
    fanned), with the ``<matrix>`` of the ``<node>`` that instances it when there is one.
    """
    root = ET.parse(path).getroot()
    _strip_ns(root)
    unit = root.find("asset/unit")
    scale = float(unit.get("meter", "1")) if unit is not None else 1.0
    place: dict[str, np.ndarray] = {}
    for node in root.iter("node"):
        m = node.find("matrix")
        T = np.eye(4) if m is None else np.array(m.text.split(), dtype=float).reshape(4, 4)
        for inst in node.findall("instance_geometry"):
            place[inst.get("url", "").lstrip("#")] = T
    out = []
    for geom in root.iter("geometry"):
        mesh = geom.find("mesh")
        if mesh is None:
            continue
        arrays = {s.get("id"): s.find("float_array") for s in mesh.findall("source")}
        vsrc = {v.get("id"): v.find("input[@semantic='POSITION']") for v in mesh.iter("vertices")}
        T = place.get(geom.get("id", ""), np.eye(4))
        prims = [p for tag in ("triangles", "polylist", "polygons") for p in mesh.findall(tag)]
        for prim in prims:
            inputs = prim.findall("input")
            stride = max(int(i.get("offset", "0")) for i in inputs) + 1
            vin = next(i for i in inputs if i.get("semantic") == "VERTEX")
            pos = vsrc[vin.get("source").lstrip("#")]
            arr = arrays[pos.get("source").lstrip("#")]
            v = np.array(arr.text.split(), dtype=float).reshape(-1, 3)
            v = v @ T[:3, :3].T + T[:3, 3]
            off = int(vin.get("offset", "0"))
            chunks = [p.text for p in prim.findall("p") if p.text]
            if prim.tag == "polylist":
                counts = np.array(prim.find("vcount").text.split(), dtype=int)
                idx = np.array(" ".join(chunks).split(), dtype=np.int64)[off::stride]
                polys = np.split(idx, np.cumsum(counts)[:-1])
            elif prim.tag == "polygons":
                polys = [np.array(c.split(), dtype=np.int64)[off::stride] for c in chunks]
            else:
                idx = np.array(" ".join(chunks).split(), dtype=np.int64)[off::stride]
                polys = list(idx.reshape(-1, 3))
            for p in polys:
                out += [v[[p[0], p[k], p[k + 1]]] for k in range(1, len(p) - 1)]
    if not out:
        raise ValueError(f"{path} holds no triangles")
    return np.asarray(out) * scale


def read_mesh(path) -> np.ndarray:
    """Triangles (m, 3, 3) of an STL, OBJ or DAE file, in its units (DAE: metres).

    Raises
    ------
    ValueError
        Another format, or a file that holds no triangles.
    """
    from .mujoco.geoms import read_stl

    suffix = Path(path).suffix.lower()
    readers = {".stl": read_stl, ".obj": read_obj, ".dae": read_dae}
    if suffix not in readers:
        raise ValueError(f"mesh {path}: the collision model reads STL, OBJ and DAE, not {suffix}")
    return readers[suffix](path)
