"""What `train-smad` reads from a prepared subject and a graph, turned into driving motions, targets and a model."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch import Tensor

from smaga.body.bone_weights import bone_weights
from smaga.body.rotations import axis_angle_to_matrix
from smaga.body.skeleton import forward_kinematics
from smaga.errors import SmagaError
from smaga.graph import Graph
from smaga.io.subject import Camera, PreparedSubject, Sequence
from smaga.smad.config import SmadConfig
from smaga.smad.driving import Driving, make_driving, node_positions, rest_positions, second_difference
from smaga.smad.simulator import Smad, Stats


@dataclass
class Clip:
    """One sequence as the simulator sees it: consecutive global frames first..last and their driving motion."""

    name: str
    first: int  # global frame index of the rest frame the rollout starts from
    drv: Driving
    outputs: list[int]  # global frames the split lists (a subset of first..first+T-1, e.g. test_view strides)


def clip_of(subject: PreparedSubject, seq: Sequence, device: str) -> Clip:
    """Driving motion over the consecutive range spanned by a split sequence (its first frame is at rest)."""
    if not seq.frames:
        raise SmagaError(f"{subject.root / 'splits.json'}: sequence '{seq.name}' has no frames")
    poses = subject.poses()
    first, last = min(seq.frames), max(seq.frames)
    if last >= poses.rotations.shape[0]:
        raise SmagaError(f"{subject.root / 'poses.npz'}: sequence '{seq.name}' needs frame {last}, "
                         f"poses has {poses.rotations.shape[0]}")
    span = slice(first, last + 1)
    drv = make_driving(poses.parents, poses.rest_joints, poses.rotations[span], poses.transl[span],
                       subject.fps(), device=device)
    return Clip(name=seq.name, first=first, drv=drv, outputs=list(seq.frames))


def load_targets(subject: PreparedSubject, cams: list[str], clip: Clip) -> Tensor:
    """Ground-truth frames [T, C, H, W, 3] (float32 sRGB) of every frame of a clip and camera."""
    T = clip.drv.n_frames
    imgs = [[subject.frame(cam, clip.first + t) for cam in cams] for t in range(T)]
    return torch.from_numpy(np.stack([np.stack(row) for row in imgs]))


def camera_tensors(cams: dict[str, Camera], names: list[str], frames: list[int], device: str
                   ) -> tuple[Tensor, Tensor, int, int]:
    """viewmats [C, 4, 4], Ks [F, C, 3, 3] at the global `frames` and the (shared) width, height of named
    cameras (a camera that crops to the subject has intrinsics per frame: `Camera.K_frames`)."""
    sizes = {(cams[c].width, cams[c].height) for c in names}
    if len(sizes) != 1:
        raise SmagaError(f"cameras {names}: differing image sizes {sorted(sizes)}")
    vm = torch.tensor(np.stack([cams[c].w2c for c in names]), dtype=torch.float32, device=device)
    K = torch.tensor(np.stack([cams[c].Ks(frames) for c in names], axis=1), dtype=torch.float32, device=device)
    (w, h), = sizes
    return vm, K, w, h


def initial_weights(subject: PreparedSubject, x_canon: Tensor, canon: Clip, cfg: SmadConfig) -> Tensor:
    """bone_weights [M, J] at the nodes' canonical positions, against the skeleton posed at the canonical frame."""
    poses = subject.poses()
    local = axis_angle_to_matrix(torch.as_tensor(poses.rotations[canon.first : canon.first + 1], dtype=torch.float64))
    joints, _ = forward_kinematics(poses.parents, torch.as_tensor(poses.rest_joints, dtype=torch.float64), local,
                                   torch.as_tensor(poses.transl[canon.first : canon.first + 1], dtype=torch.float64))
    w = bone_weights(x_canon.double(), joints[0], poses.parents, k=cfg.bone_k, sigma=cfg.bone_sigma)
    return w.float()


def compute_stats(x_rest: Tensor, weights: Tensor, clips: list[Clip], graph: Graph) -> Stats:
    """Velocity / acceleration scales of the nodes' driving motion over the training clips.

    No ground-truth accelerations exist (only images), so the driving motion sets the units: the world
    velocity and acceleration of the nodes in root axes, the inertial input `a_drv` the residual answers to
    (a rigidly carried node has zero motion relative to the root, so root-relative statistics would vanish).
    """
    vel, acc, omega, racc = [], [], [], []
    for c in clips:
        frames = torch.arange(c.drv.n_frames)
        with torch.no_grad():
            x = node_positions(x_rest, weights, c.drv, frames)
        R = c.drv.root_rot[:, None]  # [T, 1, 3, 3]
        if c.drv.n_frames > 1:
            v = (x[1:] - x[:-1]) / c.drv.dt
            vel.append((v[..., None, :] @ R[1:])[..., 0, :].reshape(-1))
        acc.append((second_difference(x, c.drv.dt)[..., None, :] @ R)[..., 0, :].reshape(-1))
        omega.append(c.drv.globals[:, :3].reshape(-1))
        racc.append(c.drv.globals[:, 3:6].reshape(-1))

    def std(parts: list[Tensor]) -> float:
        # a motionless clip would give std 0 and divide by zero; the floor keeps inputs finite and O(1)
        return max(float(torch.cat(parts).std()) if parts and torch.cat(parts).numel() > 1 else 0.0, 1e-3)

    lengths = graph.rest_lengths
    return Stats(vel_std=std(vel), acc_std=std(acc), omega_std=std(omega), root_acc_std=std(racc),
                 edge_scale=float(np.median(lengths)) if len(lengths) else 1.0,
                 extent=max(float((x_rest - x_rest.mean(0)).norm(dim=-1).max()), 1e-3))


def build_model(cfg: SmadConfig, graph: Graph, subject: PreparedSubject, train_clips: list[Clip],
                seed: int, device: str) -> Smad:
    """The deformer of a subject: initial skinning weights, rest positions, statistics, seeded parameters."""
    if not train_clips:
        raise SmagaError(f"{subject.root / 'splits.json'}: no train sequences")
    canon = train_clips[0]  # canonical space = world of the first frame of the first training sequence
    x_canon = torch.as_tensor(graph.nodes.means, dtype=torch.float32)
    w0 = initial_weights(subject, x_canon, canon, cfg)
    x_rest = rest_positions(x_canon, w0, canon.drv, 0)
    stats = compute_stats(x_rest, w0, train_clips, graph)
    gen = torch.Generator().manual_seed(seed)
    torch.manual_seed(seed)  # nn.Linear default init draws from the global generator
    return Smad(cfg, graph, x_rest, w0, stats, gen).to(device)
