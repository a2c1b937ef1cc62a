"""Persistent pyFM (PyPI ``pyfmaps`` 1.3.1) worker for ``cargo xtask match-bench``.

Start once as ``VENV/bin/python xtask/python/pyfm_bench.py`` (VENV built from
``xtask/python/requirements-pyfm.txt``) and talk to it over stdin/stdout, one
JSON object per line each way. stdout carries only responses (one line each,
flushed); logs go to stderr. EOF on stdin ends the worker.

Request::

    {"mesh_1": "/abs/8_man_01.off", "mesh_2": "/abs/8_gorilla_01.off",
     "landmarks": [[v1, v2], ...], "k": 20, "seed": 0}

``landmarks``: 0-based (vertex of mesh 1, vertex of mesh 2) pairs, exactly
pyFM's ``(p, 2)`` convention (column 0 -> mesh1, column 1 -> mesh2). May be
empty. Optional keys (for experiments only; the defaults below are the
benchmark): ``w_descr``, ``w_lap``, ``w_dcomm``, ``w_orient``,
``zoomout_nit``, ``zoomout_step``, ``k_process``.

Response::

    {"p2p_21": {"fmap": [...], "icp": [...], "zoomout": [...]},
     "seconds": {"fmap": s, "icp": s, "zoomout": s},
     "pyfm_version": "1.3.1"}

``p2p_21[i]`` is the 0-based vertex of mesh 1 matched to vertex ``i`` of mesh 2
(pyFM's own p2p_21: ``FunctionalMapping.get_p2p`` "p2p_21[i] is the index on
mesh1 corresponding to vertex i on mesh2"; FM_12 maps functions on mesh1 to
mesh2, of shape (k2, k1)). On any error: ``{"error": "message"}`` and the
worker keeps serving.

Timing (wall clock, ``time.perf_counter``). Let SHARED be everything a plain
functional map needs, measured from the start of the request:

* reading both OFF files with ``TriMesh.load(..., area_normalize=True,
  center=True)``, deep copies in ``FunctionalMapping(mesh1, mesh2)``,
* ``preprocess``: cotangent Laplacian + lumped (diagonal) mass, ``eigsh`` of
  ``k_process`` = 200 eigenpairs on each mesh (pyFM default), WKS descriptors
  (100 energies, from the first 128 eigenpairs) plus landmark WKS, every 2nd
  column, L2-normalised,
* ``fit``: descriptor-commutativity and orientation operators and the L-BFGS-B solve for the k x k map.

Then
  seconds.fmap    = SHARED + get_p2p(FM_12)
  seconds.icp     = SHARED + icp_refine(FM_12) + get_p2p(FM_icp)
  seconds.zoomout = SHARED + zoomout_refine(FM_12) + get_p2p(FM_zo)
(the fmap's own get_p2p is not part of icp/zoomout: both start from FM_12,
not from its point map). JSON encoding of the answer is not timed. The
three variants are run one after the other in one process; the shared part
is computed once and its duration added to each.

Settings (pyFM 1.3.1 API: ``K`` moved from ``preprocess`` to ``fit``;
``n_ev`` no longer exists, ``preprocess`` always computes
``max(k_process, k_descr)`` = 200 eigenpairs by default):

* meshes: ``TriMesh.load(path, area_normalize=True, center=True)`` -- the
  Quickstart of pyfmaps 1.3.1's README (PyPI description). Default
  Laplacian (cotan, lumped mass; ``robust=False``, ``intrinsic=False``).
* ``preprocess(n_descr=100, descr_type="WKS", landmarks=L, subsample_step=2)``
  -- n_descr=100 is the default and the old example notebook's value,
  descr_type/subsample_step=2 are the 1.3.1 README's, landmarks as in the
  example notebook (``examples/mesh_and_matching/basic_functions.ipynb``);
  k_process=200, k_descr=128 left at their defaults.
* ``fit(K=k, w_descr=1e0, w_lap=1e-1, w_dcomm=1e0, w_orient=1e0)`` -- the
  weights of the Quickstart in pyfmaps 1.3.1's README (its PyPI description,
  which says to keep w_orient > 0 because "w_orient=0 (the default) usually
  returns a symmetry-flipped map"). Everything else at 1.3.1's defaults
  (``optinit="zeros"``, resolvent Laplacian mask gamma=0.5, canonical weight
  normalisation -- only the weights' ratios matter --, factr=1e7, pgtol=1e-5).
  These weights reproduce the issue's fmap/ICP numbers (see the report). The
  older example notebook ``examples/mesh_and_matching/basic_functions.ipynb``
  (pre-1.3 API) used ``w_descr=1e0, w_lap=1e-2, w_dcomm=1e-1, w_orient=0``
  and ``zoomout_refine(nit=15, step=1)``; pass the optional request keys to
  run that variant.
* "fmap": ``model.get_p2p()``.
* "icp": ``model.icp_refine()`` with its defaults (nit=10, tol=1e-10,
  use_adj=False) from FM_12, then ``get_p2p(FM_icp)``.
* "zoomout": ``model.zoomout_refine(FM_12, nit=8, step=5)`` from FM_12 (not
  from ICP): step=5 as in the README's ``zoomout_refine(nit=16, step=5)``, nit
  chosen so that the final size is k + 40 (= 60 for k = 20), i.e.
  nit = 40 // step; then ``get_p2p(FM_zo)``.

Determinism: pyFM's ``pyFM.mesh.laplacian.laplacian_spectrum`` calls
``scipy.sparse.linalg.eigsh(W, k, M=A, sigma=-0.01)`` without ``v0``, so
ARPACK draws its own start vector (not from numpy's RNG, so
``np.random.seed`` would not help). We replace that module function by a copy
that passes ``v0 = np.random.default_rng(seed).uniform(-1, 1, n)`` (ARPACK's
own distribution), with the request's seed, identical otherwise (including
its lobpcg fallback). Nothing else in this pipeline is random
(``optinit="zeros"``, no FPS subsampling in ZoomOut, exact cKDTree nearest
neighbours).

Small fix: pyFM's ``_parse_landmarks`` squeezes its input, so a single
landmark pair ``[[a, b]]`` would be read as "vertex a and b on both meshes";
the worker's subclass only changes that case.

BLAS/OpenMP threads default to 1 (the machine is shared); override by setting
OMP_NUM_THREADS / OPENBLAS_NUM_THREADS in the environment.
"""

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import traceback  # noqa: E402
import warnings  # noqa: E402

import numpy as np  # noqa: E402
import scipy.sparse as sparse  # noqa: E402
import scipy.sparse.linalg  # noqa: E402,F401

# pyFM prints progress with print() in a few places; keep stdout clean.
_STDOUT = sys.stdout
sys.stdout = sys.stderr

import pyFM  # noqa: E402
import pyFM.mesh.laplacian as _lap  # noqa: E402
from pyFM.functional import FunctionalMapping  # noqa: E402
from pyFM.mesh import TriMesh  # noqa: E402

try:
    from importlib.metadata import version as _pkg_version

    PYFM_VERSION = _pkg_version("pyfmaps")
except Exception:  # pragma: no cover
    PYFM_VERSION = getattr(pyFM, "__version__", "unknown")

DEFAULTS = {
    "w_descr": 1e0,
    "w_lap": 1e-1,
    "w_dcomm": 1e0,
    "w_orient": 1e0,
    "n_descr": 100,
    "subsample_step": 2,
    "k_process": 200,
    "zoomout_step": 5,
    "zoomout_extra": 40,  # final ZoomOut size = k + zoomout_extra
}

_SEED = [0]


def _seeded_laplacian_spectrum(W, A, spectrum_size=200):
    """pyFM.mesh.laplacian.laplacian_spectrum with a seeded ARPACK start vector."""
    n = A.shape[0]
    v0 = np.random.default_rng(_SEED[0]).uniform(-1.0, 1.0, n)
    try:
        eigenvalues, eigenvectors = sparse.linalg.eigsh(
            W, k=spectrum_size, M=A, sigma=-0.01, v0=v0
        )
    except RuntimeError:
        print("Problem during LBO decomposition ! Please check", file=sys.stderr)
        init = np.random.default_rng(_SEED[0]).random((n, spectrum_size))
        eigenvalues, eigenvectors = sparse.linalg.lobpcg(W, init, B=A, largest=False, maxiter=40)
        eigenvalues = np.real(eigenvalues)
        order = np.argsort(eigenvalues)
        eigenvalues = eigenvalues[order]
        eigenvectors = eigenvectors[:, order]
    return eigenvalues, eigenvectors


_lap.laplacian_spectrum = _seeded_laplacian_spectrum


class _Mapping(FunctionalMapping):
    def _parse_landmarks(self, landmarks):
        lm = np.asarray(landmarks)
        if lm.ndim == 2 and lm.shape[1] == 2:
            return lm[:, 0], lm[:, 1]
        return super()._parse_landmarks(landmarks)


def run(req):
    k = int(req["k"])
    seed = int(req.get("seed", 0))
    _SEED[0] = seed
    p = dict(DEFAULTS)
    for key in ("w_descr", "w_lap", "w_dcomm", "w_orient", "zoomout_step", "k_process"):
        if key in req:
            p[key] = req[key]
    step = int(p["zoomout_step"])
    nit = int(req["zoomout_nit"]) if "zoomout_nit" in req else DEFAULTS["zoomout_extra"] // step
    lms = np.asarray(req.get("landmarks", []), dtype=np.int64).reshape(-1, 2)

    t0 = time.perf_counter()
    mesh1 = TriMesh.load(req["mesh_1"], area_normalize=True, center=True)
    mesh2 = TriMesh.load(req["mesh_2"], area_normalize=True, center=True)
    for name, m, col in (("mesh_1", mesh1, 0), ("mesh_2", mesh2, 1)):
        if lms.size and (lms[:, col].min() < 0 or lms[:, col].max() >= m.n_vertices):
            raise ValueError(f"landmark out of range for {name} ({m.n_vertices} vertices)")
    if k < 1 or k + step * nit > int(p["k_process"]):
        raise ValueError(f"k={k} with ZoomOut to {k + step * nit} needs <= k_process={p['k_process']}")
    model = _Mapping(mesh1, mesh2)
    model.preprocess(
        n_descr=p["n_descr"],
        descr_type="WKS",
        landmarks=lms if lms.size else None,
        subsample_step=p["subsample_step"],
        k_process=int(p["k_process"]),
    )
    model.fit(
        K=k,
        w_descr=float(p["w_descr"]),
        w_lap=float(p["w_lap"]),
        w_dcomm=float(p["w_dcomm"]),
        w_orient=float(p["w_orient"]),
    )
    shared = time.perf_counter() - t0

    t = time.perf_counter()
    p2p_fmap = model.get_p2p()
    s_fmap = shared + time.perf_counter() - t

    t = time.perf_counter()
    fm_icp = model.icp_refine()
    p2p_icp = model.get_p2p(fm_icp)
    s_icp = shared + time.perf_counter() - t

    t = time.perf_counter()
    fm_zo = model.zoomout_refine(model.FM_12, nit=nit, step=step)
    p2p_zo = model.get_p2p(fm_zo)
    s_zo = shared + time.perf_counter() - t

    return {
        "p2p_21": {
            "fmap": [int(x) for x in p2p_fmap],
            "icp": [int(x) for x in p2p_icp],
            "zoomout": [int(x) for x in p2p_zo],
        },
        "seconds": {"fmap": s_fmap, "icp": s_icp, "zoomout": s_zo},
        "pyfm_version": PYFM_VERSION,
    }


def main():
    warnings.simplefilter("ignore", DeprecationWarning)
    print(f"pyfm_bench: pyfmaps {PYFM_VERSION} ready", file=sys.stderr, flush=True)
    for line in sys.stdin:
        line = line.strip()
        if not line:
            continue
        try:
            req = json.loads(line)
            if not isinstance(req, dict):
                raise ValueError("request must be a JSON object")
            resp = run(req)
            print(
                f"pyfm_bench: {os.path.basename(req['mesh_1'])} -> "
                f"{os.path.basename(req['mesh_2'])} k={req['k']}: "
                + ", ".join(f"{a} {b:.2f}s" for a, b in resp["seconds"].items()),
                file=sys.stderr,
                flush=True,
            )
        except Exception as e:  # keep serving
            traceback.print_exc(file=sys.stderr)
            resp = {"error": f"{type(e).__name__}: {e}"}
        _STDOUT.write(json.dumps(resp) + "\n")
        _STDOUT.flush()


if __name__ == "__main__":
    main()
