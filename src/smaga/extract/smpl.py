"""SMPL parameters -> the prepared layout's poses, and the user pose-file schema (docs/extract.md#poses).

The SMPL model itself is never shipped (its licence forbids it): the user supplies the model file and we load
it with the `smplx` package only to get the rest joints, J_regressor applied to the shaped template.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from smaga.errors import SmagaError
from smaga.extract.core import SmplParams, load_npz
from smaga.io.subject import Poses

SMPL_JOINTS = [
    "pelvis", "left_hip", "right_hip", "spine1", "left_knee", "right_knee", "spine2", "left_ankle",
    "right_ankle", "spine3", "left_foot", "right_foot", "neck", "left_collar", "right_collar", "head",
    "left_shoulder", "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist", "left_hand",
    "right_hand",
]
SMPL_PARENTS = np.array([-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19, 20, 21])
MODEL_HELP = ("download the SMPL body model (SMPL_NEUTRAL.pkl, or SMPL_MALE/FEMALE.pkl) from "
              "https://smpl.is.tue.mpg.de (its licence forbids shipping it) and pass "
              "extract.poses.smpl_model=/path/to/SMPL_NEUTRAL.pkl")
PREPARED_KEYS = ("joint_names", "parents", "rest_joints", "rotations", "transl")


def load_smpl(model_file: str):
    """The user's SMPL model file loaded with smplx; SmagaError (one line) names a missing or bad file."""
    if not model_file:
        raise SmagaError(f"extract.poses.smpl_model is empty, but these poses are SMPL parameters: {MODEL_HELP}")
    path = Path(model_file)
    if not path.is_file():
        raise SmagaError(f"{path}: SMPL model file not found; {MODEL_HELP}")
    from smplx import SMPL
    from smplx.utils import Struct

    try:
        if path.suffix == ".npz":
            with np.load(path, allow_pickle=True) as z:
                model = SMPL(model_path=str(path), data_struct=Struct(**{k: z[k] for k in z.files}))
        else:
            model = SMPL(model_path=str(path))
    except Exception as err:  # chumpy pickles, truncated files, wrong keys: all bad input naming the file
        raise SmagaError(f"{path}: cannot load as an SMPL model with smplx ({type(err).__name__}: {err}); "
                         f"a pkl saved with chumpy needs `pip install chumpy` or re-saving as plain numpy") from None
    parents = model.parents.numpy()
    if model.J_regressor.shape[0] != 24 or not np.array_equal(parents, SMPL_PARENTS):
        raise SmagaError(f"{path}: not an SMPL model (J_regressor {tuple(model.J_regressor.shape)}, "
                         f"parents {parents.tolist()})")
    return model


def shaped_smpl(model_file: str, betas: np.ndarray) -> dict[str, np.ndarray]:
    """The shaped SMPL body in its rest pose: vertices v_template + shapedirs betas [V, 3], faces [F, 3],
    lbs weights [V, 24] and joints J_regressor @ vertices [24, 3] (float64)."""
    import torch
    from smplx.lbs import blend_shapes, vertices2joints

    model = load_smpl(model_file)
    b = np.zeros(model.num_betas, np.float32)
    n = min(len(betas), model.num_betas)
    b[:n] = np.asarray(betas, np.float32).reshape(-1)[:n]
    with torch.no_grad():
        v = model.v_template[None] + blend_shapes(torch.from_numpy(b)[None], model.shapedirs)
        J = vertices2joints(model.J_regressor, v)[0].numpy().astype(np.float64)
    assert J.shape == (24, 3), J.shape
    return {"vertices": v[0].numpy().astype(np.float64), "faces": np.asarray(model.faces, np.int64),
            "weights": model.lbs_weights.numpy().astype(np.float64), "joints": J}


def rest_joints(model_file: str, betas: np.ndarray) -> np.ndarray:
    """[24, 3] rest-pose joints of the shaped SMPL template: J_regressor @ (v_template + shapedirs @ betas)."""
    return shaped_smpl(model_file, betas)["joints"]


def smpl_shape(cfg_file: str, model_file: str, smpl: SmplParams | None) -> dict | None:
    """What the SMPL template needs, for meta.json: the model file and the betas (from the user pose file when
    one is given and holds SMPL arrays, else the dataset's); None for poses that are not SMPL parameters."""
    if cfg_file:
        d = load_npz(Path(cfg_file), "pose file")
        if all(k in d for k in PREPARED_KEYS):
            return None
        smpl = smpl_from_arrays(d, cfg_file)
    if smpl is None:
        return None
    return {"model": str(model_file), "betas": [float(b) for b in np.asarray(smpl.betas).reshape(-1)]}


def smpl_to_poses(p: SmplParams, model_file: str) -> Poses:
    """Fold the dataset's SMPL convention into (rotations, transl) about the model's own rest joints.

    SMPL places vertex x at R0 (x - j0) + j0 + transl for the root. ZJU-MoCap (EasyMocap) then applies
    x -> Rh x + Th about the origin, so its global orientation is Rh R0 and its translation
    Rh (j0 + transl) + Th - j0; with Rh = Th = 0 this is plain SMPL.
    """
    J = rest_joints(model_file, p.betas)
    T = p.global_orient.shape[0]
    rot = np.concatenate([p.global_orient[:, None], p.body_pose], axis=1).astype(np.float64)
    transl = p.transl.astype(np.float64)
    if p.Rh is not None and p.Th is not None:
        Rh = Rotation.from_rotvec(p.Rh)
        rot[:, 0] = (Rh * Rotation.from_rotvec(rot[:, 0])).as_rotvec()
        transl = Rh.apply(J[0] + transl) + p.Th - J[0]
    assert rot.shape == (T, 24, 3) and transl.shape == (T, 3)
    return Poses(list(SMPL_JOINTS), SMPL_PARENTS.copy(), J, rot, transl)


def smpl_from_arrays(d: dict[str, np.ndarray], where: str) -> SmplParams:
    """SMPL arrays in any of the common spellings (thetas | poses [T,72], or global_orient + body_pose)."""
    pose = d.get("thetas", d.get("poses"))
    if pose is not None:
        pose = np.asarray(pose, np.float64).reshape(len(pose), -1)
        go, bp = pose[:, :3], pose[:, 3:72]
    elif "global_orient" in d and "body_pose" in d:
        go = np.asarray(d["global_orient"], np.float64).reshape(-1, 3)
        bp = np.asarray(d["body_pose"], np.float64).reshape(len(go), -1)
    else:
        raise SmagaError(f"{where}: no SMPL pose (need thetas/poses [T,72] or global_orient + body_pose; "
                         f"has {sorted(d)})")
    T = go.shape[0]
    if bp.shape[1] < 69:
        raise SmagaError(f"{where}: body pose has {bp.shape[1]} values per frame, SMPL needs 69")
    transl = np.asarray(d.get("transl", d.get("trans", np.zeros((T, 3)))), np.float64).reshape(-1, 3)
    if transl.shape[0] != T:
        raise SmagaError(f"{where}: {T} pose rows but {transl.shape[0]} transl rows")
    extra = {k: np.asarray(d[k], np.float64).reshape(T, 3) for k in ("Rh", "Th") if k in d}
    b = d.get("betas", d.get("shapes"))
    # one shape per subject: [B] or [1, B] (PeopleSnapshot), or [T, B] rows of the same betas (ZJU)
    betas = np.zeros(10) if b is None else np.asarray(b, np.float64).reshape(-1, np.shape(b)[-1])[0]
    return SmplParams(go, bp[:, :69].reshape(T, 23, 3), transl, betas, extra.get("Rh"), extra.get("Th"), where)


def read_pose_file(path: Path, input_index: list[int], n_input: int, model_file: str) -> Poses:
    """A user pose npz: the prepared layout's own arrays, or SMPL arrays (then the model file is needed).

    Rows are indexed like the input frames (row i = input frame i), so the file must have n_input rows.
    """
    d = load_npz(path, "pose file")
    prepared = all(k in d for k in PREPARED_KEYS)
    T = len(d["rotations"]) if prepared else None
    if not prepared:
        smpl = smpl_from_arrays(d, str(path))
        T = smpl.global_orient.shape[0]
    if T != n_input:
        raise SmagaError(f"{path}: {T} pose rows but the input has {n_input} frames (row i = input frame i)")
    rows = np.asarray(input_index)
    if prepared:
        try:
            return Poses([str(n) for n in d["joint_names"]], np.asarray(d["parents"], np.int64),
                         np.asarray(d["rest_joints"], np.float64), np.asarray(d["rotations"], np.float64)[rows],
                         np.asarray(d["transl"], np.float64)[rows])
        except AssertionError as err:
            raise SmagaError(f"{path}: {err}") from None
    sub = SmplParams(smpl.global_orient[rows], smpl.body_pose[rows], smpl.transl[rows], smpl.betas,
                     None if smpl.Rh is None else smpl.Rh[rows], None if smpl.Th is None else smpl.Th[rows], str(path))
    return smpl_to_poses(sub, model_file)


def user_cameras(path: Path, input_index: list[int], n_input: int) -> tuple[np.ndarray, np.ndarray,
                                                                            np.ndarray | None] | None:
    """Optional cameras of the user pose file (OpenCV, native resolution): w2c [4, 4] and K, either [3, 3] or
    one per input frame [n_input, 3, 3] (a camera that follows the subject). Returns (K, w2c, K per global
    frame t or None), or None when the file has no camera."""
    d = load_npz(path, "pose file")
    if "K" not in d and "w2c" not in d:
        return None
    K = d.get("K")
    if K is None or "w2c" not in d or d["w2c"].shape != (4, 4) or K.shape not in ((3, 3), (n_input, 3, 3)):
        raise SmagaError(f"{path}: cameras need w2c [4,4] and K [3,3] or [{n_input},3,3] (one per input frame); "
                         f"got {[(k, d[k].shape) for k in ('K', 'w2c') if k in d]}")
    if not (np.isfinite(K).all() and np.isfinite(d["w2c"]).all()):
        raise SmagaError(f"{path}: K or w2c has NaN or inf")
    if K.ndim == 2:
        return K.astype(np.float64), d["w2c"].astype(np.float64), None
    per_t = K.astype(np.float64)[np.asarray(input_index)]
    return per_t[0], d["w2c"].astype(np.float64), per_t
