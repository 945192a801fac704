"""The shape a slack cloth takes hanging from its attachment points.

The cloth is an inextensible, compression-free net: every mesh edge (grid lines and the
cells' diagonals) may shorten freely — the cloth wrinkles at no cost — but not grow past
its length on the flat cloth; gravity pulls every free vertex down; the attachment vertices
sit at the actuator tops of a level platform. Minimising the potential energy under those
length limits is a convex problem, so the drape is unique and does not depend on how it is
reached (a relaxation in MuJoCo does: its flex also resists compression). It is solved by
position-based dynamics with damping and Gauss-Seidel projection of the length limits
(vectorised over edge classes that share no vertex), over decreasing time steps until the
remaining over-length is below ``still_m``. The shape depends on the geometry and the slack
ratio only, not on any material constant.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from mantagrid.cloth.mesh import ClothMesh, FloatArray
from mantagrid.errors import ConfigError

DRAPE_FORMAT_VERSION = 2
GRAVITY = np.array([0.0, 0.0, -9.81])


@dataclass(frozen=True)
class DrapeSettings:
    """How a drape is computed (every field is part of its cache key)."""

    cells_per_module: int = 16
    time_steps_s: tuple[float, ...] = (0.01, 0.003, 0.001, 0.0003)
    iterations: int = 20
    damping: float = 0.05
    max_steps: int = 3000
    still_m: float = 1e-4
    """A time step's relaxation ends when no vertex moves by more than this x dt."""


DEFAULT_DRAPE = DrapeSettings()


@dataclass(frozen=True)
class DrapeShape:
    """A drape: vertex positions (ny, nx, 3) on its :class:`ClothMesh`, platform frame,
    z relative to the actuator tops of a level platform."""

    mesh: ClothMesh
    positions: FloatArray
    meta: dict[str, float | str] = field(default_factory=dict)

    def resample(self, cells_per_module: int) -> FloatArray:
        """Positions (n_vertices, 3) on the mesh of ``cells_per_module``: exact where this
        drape's grid contains that one, bilinear in material coordinates otherwise (the
        attachment vertices stay exact either way)."""
        fine = self.mesh.cells_per_module
        if fine % cells_per_module == 0:
            step = fine // cells_per_module
            return np.array(self.positions[::step, ::step].reshape(-1, 3))
        target = ClothMesh(
            self.mesh.rows,
            self.mesh.cols,
            cells_per_module,
            self.mesh.pitch_m,
            self.mesh.slack_ratio,
        )
        uv = target.uv() * fine
        p = self.positions
        ix0 = np.clip(np.floor(uv[:, 0]).astype(int), 0, p.shape[1] - 2)
        iy0 = np.clip(np.floor(uv[:, 1]).astype(int), 0, p.shape[0] - 2)
        tx = (uv[:, 0] - ix0)[:, None]
        ty = (uv[:, 1] - iy0)[:, None]
        return np.asarray(
            (1 - tx) * (1 - ty) * p[iy0, ix0]
            + tx * (1 - ty) * p[iy0, ix0 + 1]
            + (1 - tx) * ty * p[iy0 + 1, ix0]
            + tx * ty * p[iy0 + 1, ix0 + 1],
            dtype=np.float64,
        )

    def save(self, path: Path) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.stem}.tmp.npz")
        header = {**asdict(self.mesh), "meta": self.meta, "format": DRAPE_FORMAT_VERSION}
        np.savez_compressed(tmp, positions=self.positions, header=json.dumps(header))
        tmp.replace(path)

    @classmethod
    def load(cls, path: Path) -> DrapeShape:
        with np.load(path) as data:
            head = json.loads(str(data["header"]))
            positions = np.array(data["positions"], dtype=np.float64)
        if head.get("format") != DRAPE_FORMAT_VERSION:
            raise ConfigError(
                f"drape file {path} has format {head.get('format')}, not {DRAPE_FORMAT_VERSION}"
            )
        mesh = ClothMesh(
            head["rows"],
            head["cols"],
            head["cells_per_module"],
            head["pitch_m"],
            head["slack_ratio"],
        )
        return cls(mesh, positions, head["meta"])


class _Net:
    """The projection problem: edges in vertex-disjoint classes, their cloth lengths."""

    def __init__(self, mesh: ClothMesh) -> None:
        flat = mesh.flat_positions()
        self.classes = mesh.edge_classes()
        self.lengths = [np.linalg.norm(flat[e[:, 1]] - flat[e[:, 0]], axis=1) for e in self.classes]
        inv_mass = 1.0 / mesh.lumped_area_weights()
        inv_mass[mesh.actuator_vertices] = 0.0
        self.free = inv_mass > 0
        self.weights = [(inv_mass[e[:, 0]], inv_mass[e[:, 1]]) for e in self.classes]

    def project(self, x: FloatArray, iterations: int) -> None:
        """Shorten every over-long edge to its length, in place (Gauss-Seidel per class)."""
        for _ in range(iterations):
            for e, length, (wi, wj) in zip(self.classes, self.lengths, self.weights, strict=True):
                d = x[e[:, 1]] - x[e[:, 0]]
                cur = np.linalg.norm(d, axis=1)
                excess = cur - length
                taut = excess > 0.0
                if not taut.any():
                    continue
                scale = np.where(taut, excess / ((wi + wj) * np.maximum(cur, 1e-12)), 0.0)
                k = scale[:, None] * d
                x[e[:, 0]] += wi[:, None] * k
                x[e[:, 1]] -= wj[:, None] * k

    def strains(self, x: FloatArray) -> FloatArray:
        """Length / cloth length - 1 of every edge."""
        return np.concatenate(
            [
                np.linalg.norm(x[e[:, 1]] - x[e[:, 0]], axis=1) / length - 1.0
                for e, length in zip(self.classes, self.lengths, strict=True)
            ]
        )


def _relax(net: _Net, x: FloatArray, dt: float, settings: DrapeSettings) -> tuple[FloatArray, int]:
    """Damped position-based dynamics at time step ``dt`` until nothing moves."""
    v = np.zeros_like(x)
    for step in range(settings.max_steps):
        xp = x + v * dt
        xp[net.free] += GRAVITY * dt * dt
        net.project(xp, settings.iterations)
        moved = float(np.abs(xp - x).max())
        v = (xp - x) / dt * (1.0 - settings.damping)
        x = xp
        if step > 20 and moved < settings.still_m * dt:
            return x, step + 1
    return x, settings.max_steps


def compute_drape(
    mesh: ClothMesh,
    actuator_xy: FloatArray,
    settings: DrapeSettings = DEFAULT_DRAPE,
    *,
    initial: FloatArray | None = None,
    progress: Callable[[str], None] | None = None,
) -> DrapeShape:
    """The drape of ``mesh`` hanging from attachment points at ``actuator_xy`` ((n, 2),
    z = 0). ``initial`` (n_vertices, 3), for instance a coarser drape resampled, starts the
    relaxation closer to the answer; ``progress`` gets a line per time step."""
    if mesh.cells_per_module != settings.cells_per_module:
        raise ConfigError("the mesh and the drape settings name different resolutions")
    net = _Net(mesh)
    attach = mesh.actuator_vertices
    if initial is None:
        x = mesh.flat_positions() / mesh.slack_ratio
    else:
        x = np.array(initial, dtype=np.float64).reshape(-1, 3)
    x[attach, :2] = actuator_xy
    x[attach, 2] = 0.0
    started = time.perf_counter()
    steps = 0
    for dt in settings.time_steps_s:
        x, n = _relax(net, x, dt, settings)
        steps += n
        if progress is not None:
            progress(
                f"drape {mesh.rows}x{mesh.cols} N={mesh.cells_per_module}: dt {dt:g} s, {n} steps"
            )
    strain = net.strains(x)
    meta: dict[str, float | str] = {
        "method": "inextensible net",
        "steps": steps,
        "wall_s": round(time.perf_counter() - started, 3),
        "max_edge_strain": float(strain.max()),
        "mean_edge_strain": float(strain.mean()),
        "slack_edge_fraction": float((strain < -0.01).mean()),
        "settings": json.dumps(asdict(settings)),
    }
    return DrapeShape(mesh, x.reshape(mesh.ny, mesh.nx, 3), meta)
