"""The skinned body: anny's mesh, rig and skinning weights, in smaga's world frame.

anny's native frame is already z up and facing -Y, but its origin sits near the pelvis with the feet about
0.87 m below it. `load_body` translates the rest pose so the lowest vertex touches z = 0 and the root joint
(the pelvis) sits at x = y = 0; a translation changes no rotation, so anny's poses carry over unchanged.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np
import torch

from smaga.errors import SmagaError

PHENOTYPE_KEYS = ("gender", "age", "muscle", "weight", "height", "proportions")
RIGS = ("cmu_mb", "mixamo", "game_engine")  # anny 0.6.2 names "default" but cannot build it


@dataclass(frozen=True)
class BodyModel:
    """A rest-pose body with its skeleton, float32, metres, z up, feet on z = 0, facing -Y."""

    rest_vertices: np.ndarray  # [V, 3] float32
    faces: np.ndarray  # [F, 3] int64 triangles, counter-clockwise seen from outside
    joint_names: list[str]  # [J]
    parents: np.ndarray  # [J] int64, -1 for the root (joint 0), parents before children
    rest_joints: np.ndarray  # [J, 3] float32 joint positions (bone heads) of the rest pose
    weights: np.ndarray  # [V, J] float32 dense skinning weights, rows sum to 1
    rig: str = "cmu_mb"
    phenotype: dict[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        V, J = self.rest_vertices.shape[0], len(self.joint_names)
        assert self.rest_vertices.shape == (V, 3), f"rest_vertices {self.rest_vertices.shape} != [V, 3]"
        assert self.faces.ndim == 2 and self.faces.shape[1] == 3, f"faces {self.faces.shape} != [F, 3]"
        assert self.parents.shape == (J,), f"parents {self.parents.shape} != ({J},)"
        assert self.rest_joints.shape == (J, 3), f"rest_joints {self.rest_joints.shape} != ({J}, 3)"
        assert self.weights.shape == (V, J), f"weights {self.weights.shape} != ({V}, {J})"

    @property
    def height(self) -> float:
        """Rest-pose height in metres (top of the head above the ground)."""
        return float(self.rest_vertices[:, 2].max())

    def joint(self, name: str) -> int:
        """Index of a joint by name; SmagaError if the rig has no such joint."""
        if name not in self.joint_names:
            raise SmagaError(f"rig {self.rig}: unknown joint {name!r}")
        return self.joint_names.index(name)


@functools.lru_cache(maxsize=4)
def _anny_model(rig: str):
    """One anny model per rig and process: building it costs ~0.5 s warm (~60 s the very first time)."""
    import anny  # deferred: importing smaga.body must not pull in warp

    return anny.Anny(rig=rig)


def anny_model(rig: str = "cmu_mb"):
    """The (cached) `anny.Anny` model of a rig, in anny's own frame; for oracles and advanced use."""
    if rig not in RIGS:
        raise SmagaError(f"anny rig {rig!r}: unknown; expected one of {RIGS}")
    return _anny_model(rig)


def _check_phenotype(phenotype: dict[str, float]) -> dict[str, float]:
    unknown = sorted(set(phenotype) - set(PHENOTYPE_KEYS))
    if unknown:
        raise SmagaError(f"phenotype: unknown keys {unknown}; expected a subset of {list(PHENOTYPE_KEYS)}")
    out = {k: float(phenotype.get(k, 0.5)) for k in PHENOTYPE_KEYS}
    bad = {k: v for k, v in out.items() if not 0.0 <= v <= 1.0}
    if bad:
        raise SmagaError(f"phenotype: values must lie in [0, 1], got {bad}")
    return out


def anny_rest(phenotype: dict[str, float], rig: str = "cmu_mb") -> dict[str, torch.Tensor]:
    """anny's rest model for a phenotype in anny's frame: rest_vertices [V, 3], rest_bone_heads [J, 3] (float64)."""
    model = anny_model(rig)
    kwargs = {k: torch.tensor([v], dtype=model.dtype) for k, v in _check_phenotype(phenotype).items()}
    with torch.no_grad():
        out = model(phenotype_kwargs=kwargs)
    return {k: out[k][0] for k in ("rest_vertices", "rest_bone_heads")}


def frame_offset(rest_vertices: np.ndarray, rest_root: np.ndarray) -> np.ndarray:
    """[3] translation from anny's frame to smaga's: lowest vertex to z = 0, root joint to x = y = 0."""
    return np.array([-rest_root[0], -rest_root[1], -rest_vertices[:, 2].min()], np.float64)


def load_body(phenotype: dict[str, float], rig: str = "cmu_mb") -> BodyModel:
    """Build the rest-pose body of a phenotype.

    Args:
        phenotype: anny phenotype values in [0, 1] (keys from PHENOTYPE_KEYS; missing keys default to 0.5).
        rig: anny rig name; smaga's retargeting targets "cmu_mb".
    Returns:
        BodyModel in smaga's world frame (float32).
    """
    pheno = _check_phenotype(phenotype)
    model = anny_model(rig)
    rest = anny_rest(pheno, rig)
    verts = rest["rest_vertices"].cpu().numpy()
    heads = rest["rest_bone_heads"].cpu().numpy()
    offset = frame_offset(verts, heads[0])
    J = model.bone_count
    idx = model.vertex_bone_indices.long().cpu()
    w_sparse = model.vertex_bone_weights.to(torch.float64).cpu()
    # anny keeps up to 7 (bone, weight) pairs per vertex; the dense [V, J] form is what smaga's skin() and the
    # downstream LBS baselines consume. scatter_add sums pairs that name the same bone twice.
    weights = torch.zeros(idx.shape[0], J, dtype=torch.float64).scatter_add_(1, idx, w_sparse).numpy()
    weights /= weights.sum(1, keepdims=True)
    faces = model.get_triangular_faces().cpu().numpy().astype(np.int64)
    return BodyModel(
        rest_vertices=(verts + offset).astype(np.float32),
        faces=faces,
        joint_names=list(model.bone_labels),
        parents=np.asarray(model.bone_parents, np.int64),
        rest_joints=(heads + offset).astype(np.float32),
        weights=weights.astype(np.float32),
        rig=rig,
        phenotype=pheno,
    )
