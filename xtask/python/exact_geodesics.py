"""Exact polyhedral geodesic distances from a list of source vertices.

Usage::

    VENV/bin/python xtask/python/exact_geodesics.py MESH.(off|obj) SOURCES.txt OUT.npy

* ``SOURCES.txt``: one 0-based vertex id per line (blank lines and lines
  starting with ``#`` are ignored).
* ``OUT.npy``: float64 array of shape ``(n_sources, n_vertices)``; row ``s`` holds
  the exact geodesic distance on the polyhedral surface from source ``s`` to
  every vertex, in the mesh's own length unit (no normalization). Vertices that
  the front cannot reach (another connected component) get ``inf``.

Algorithm: pygeodesic's ``PyGeodesicAlgorithmExact``, i.e. Kirsanov's
implementation of the exact MMP (Mitchell-Mount-Papadimitriou / Surazhsky et
al. 2005) window-propagation algorithm. Each source is propagated separately
(``geodesicDistances`` with several sources returns the minimum over them,
so it is called once per source). Single-threaded.

Progress and timing go to stderr; nothing is printed on stdout except what
pygeodesic itself prints when it rejects its input (we then exit non-zero).
"""

import sys
import time

import numpy as np


def read_mesh(path):
    """Read an OFF or OBJ triangle mesh -> (vertices (n,3) float64, faces (m,3) int)."""
    if path.lower().endswith(".obj"):
        verts, faces = [], []
        with open(path) as f:
            for line in f:
                parts = line.split()
                if not parts:
                    continue
                if parts[0] == "v":
                    verts.append([float(x) for x in parts[1:4]])
                elif parts[0] == "f":
                    idx = [int(p.split("/")[0]) for p in parts[1:]]
                    idx = [i - 1 if i > 0 else len(verts) + i for i in idx]
                    for j in range(1, len(idx) - 1):  # fan-triangulate polygons
                        faces.append([idx[0], idx[j], idx[j + 1]])
        return np.asarray(verts, dtype=np.float64), np.asarray(faces, dtype=np.int64)

    with open(path) as f:
        tokens = []
        for line in f:
            line = line.split("#", 1)[0]
            tokens.extend(line.split())
    if not tokens[0].upper().endswith("OFF"):
        raise ValueError(f"{path}: not an OFF file")
    pos = 1
    if tokens[0].upper() != "OFF":  # e.g. 'OFF5000' glued header is not supported
        raise ValueError(f"{path}: unsupported OFF header {tokens[0]!r}")
    nv, nf = int(tokens[pos]), int(tokens[pos + 1])
    pos += 3
    verts = np.asarray(tokens[pos : pos + 3 * nv], dtype=np.float64).reshape(nv, 3)
    pos += 3 * nv
    faces = []
    for _ in range(nf):
        k = int(tokens[pos])
        idx = [int(t) for t in tokens[pos + 1 : pos + 1 + k]]
        pos += 1 + k
        for j in range(1, k - 1):
            faces.append([idx[0], idx[j], idx[j + 1]])
    return verts, np.asarray(faces, dtype=np.int64)


def exact_geodesics(verts, faces, sources, log_every=0):
    """(n_sources, n_vertices) float64 exact geodesic distances (see module docstring)."""
    import pygeodesic.geodesic as geodesic

    n = verts.shape[0]
    used = np.unique(faces)
    if used[0] != 0 or used[-1] != n - 1 or used.size != n:
        # pygeodesic refuses meshes with unreferenced vertices.
        raise ValueError("mesh has vertices not referenced by any face; pygeodesic cannot handle it")
    algo = geodesic.PyGeodesicAlgorithmExact(verts, faces.astype(np.int32))
    out = np.empty((len(sources), n), dtype=np.float64)
    t0 = time.perf_counter()
    for row, s in enumerate(sources):
        if not 0 <= s < n:
            raise ValueError(f"source {s} out of range [0, {n})")
        d, _ = algo.geodesicDistances(np.array([s], dtype=np.int32), None)
        if d is None:
            raise RuntimeError(f"pygeodesic failed for source {s}")
        # Kirsanov's code marks unreached vertices with GEODESIC_INF (1e100).
        d = np.where(d >= 1e99, np.inf, d)
        out[row] = d
        if log_every and (row + 1) % log_every == 0:
            el = time.perf_counter() - t0
            print(f"  {row + 1}/{len(sources)} sources, {el:.1f}s", file=sys.stderr, flush=True)
    return out


def main(argv):
    if len(argv) != 4:
        print(__doc__, file=sys.stderr)
        return 2
    mesh_path, src_path, out_path = argv[1:4]
    verts, faces = read_mesh(mesh_path)
    sources = []
    with open(src_path) as f:
        for line in f:
            line = line.strip()
            if line and not line.startswith("#"):
                sources.append(int(line))
    t0 = time.perf_counter()
    dist = exact_geodesics(verts, faces, sources, log_every=max(1, len(sources) // 10))
    el = time.perf_counter() - t0
    np.save(out_path, dist)
    print(
        f"exact_geodesics: {len(sources)} sources x {verts.shape[0]} vertices "
        f"in {el:.2f}s ({el / max(1, len(sources)):.3f}s/source) -> {out_path}",
        file=sys.stderr,
    )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
