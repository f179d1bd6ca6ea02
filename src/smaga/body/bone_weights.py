"""Skinning weights of arbitrary points from their distance to the bones of a skeleton (no body mesh).

Bone `j` is the rigid part driven by joint `j`'s transform: the segments from joint `j` to each of its
children (a leaf joint's bone is the joint itself, a zero-length segment). A point's weight on bone `j`
falls off with its distance to that bone, `exp(-d_j^2 / (2 sigma^2))`, over its `k` nearest bones only,
normalised to sum to one. Used by the 4D NeRF's skeleton-guided canonicalisation and by the SMAD deformer to
initialise per-node weights, where points (skirt, hair) are far from any template surface.
"""

from __future__ import annotations

import numpy as np
import torch

from smaga.errors import SmagaError


def bone_segments(joints: torch.Tensor, parents: np.ndarray | torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """The segments that make up each bone.

    Args:
        joints: [..., J, 3] joint positions.
        parents: [J] parent index of each joint, -1 for the root (joints in any order).

    Returns:
        starts [..., S, 3], ends [..., S, 3], owner [S] (long): segment s belongs to bone owner[s]; every
        bone owns at least one segment.
    """
    parents = torch.as_tensor(np.asarray(parents), dtype=torch.long)
    J = parents.shape[0]
    assert joints.shape[-2:] == (J, 3), f"joints {tuple(joints.shape)} != [..., {J}, 3]"
    if parents.ndim != 1 or bool(((parents < -1) | (parents >= J)).any()):
        raise SmagaError(f"skeleton parents {parents.tolist()}: expected [J] indices in [-1, {J})")
    child = torch.nonzero(parents >= 0).flatten()
    leaves = torch.tensor([j for j in range(J) if not bool((parents == j).any())], dtype=torch.long)
    owner = torch.cat([parents[child], leaves]).to(joints.device)
    ends_idx = torch.cat([child, leaves]).to(joints.device)
    return joints[..., owner, :], joints[..., ends_idx, :], owner


def bone_distances(points: torch.Tensor, joints: torch.Tensor, parents: np.ndarray | torch.Tensor) -> torch.Tensor:
    """Euclidean distance of points to every bone.

    Args:
        points: [N, 3] (one point against all bones) or [N, J, 3] (point j measured against bone j only:
            the per-bone canonicalised copies of one observed point).
        joints: [J, 3] joint positions in the space of `points`.
        parents: [J] parent indices, -1 for the root.

    Returns:
        [N, J] distances (metres).
    """
    J = joints.shape[0]
    assert joints.shape == (J, 3), f"joints {tuple(joints.shape)} != [J, 3]"
    assert points.ndim in (2, 3) and points.shape[-1] == 3, f"points {tuple(points.shape)} != [N, 3] or [N, J, 3]"
    starts, ends, owner = bone_segments(joints, parents)
    owner = owner.to(points.device)
    starts, ends = starts.to(points), ends.to(points)
    seg = ends - starts  # [S, 3]
    length2 = (seg * seg).sum(-1).clamp_min(1e-12)
    if points.ndim == 3:
        assert points.shape[1] == J, f"points {tuple(points.shape)} != [N, {J}, 3]"
        pa = points[:, owner] - starts  # [N, S, 3]: each segment sees the copy of its own bone
        along = (pa * seg).sum(-1)  # [N, S]
        pa2 = (pa * pa).sum(-1)
    else:
        # one point against every segment: the dot products as matrix products, so no [N, S, 3] buffer is
        # made (the 4D NeRF asks this of every ray sample). About the skeleton's centre, so |p|^2 - 2 p.a + |a|^2
        # cancels on numbers of the body's size, not of its distance from the world origin.
        centre = joints.to(points).mean(0)
        p, a = points - centre, starts - centre
        pdot = p @ torch.cat([a, seg]).T  # [N, 2S]: p.a, p.seg
        along = pdot[:, len(seg):] - (a * seg).sum(-1)
        pa2 = (p * p).sum(-1, keepdim=True) - 2 * pdot[:, : len(seg)] + (a * a).sum(-1)
    s = (along / length2).clamp(0.0, 1.0)  # closest point parameter on each segment
    d2 = (pa2 - 2 * s * along + s * s * length2).clamp_min(0.0)  # |pa - s seg|^2 expanded
    out = torch.full((d2.shape[0], J), float("inf"), dtype=d2.dtype, device=d2.device)
    return out.scatter_reduce(1, owner.expand_as(d2), d2, reduce="amin").sqrt()


def sparse_weights(d: torch.Tensor, k: int, sigma: float) -> tuple[torch.Tensor, torch.Tensor]:
    """Gaussian falloff over the k nearest bones: [N, J] distances -> bone indices [N, k], weights [N, k].

    Weights are non-negative, sum to one per row and decrease with the distance (nearest bone first).
    """
    assert d.ndim == 2, f"distances {tuple(d.shape)} != [N, J]"
    if k < 1 or sigma <= 0:
        raise SmagaError(f"bone weights: k={k} must be >= 1 and sigma={sigma} > 0")
    near, idx = torch.topk(d, min(k, d.shape[1]), dim=1, largest=False)
    # softmax subtracts the nearest bone's logit, so far-away points still get finite, normalised weights
    return idx, torch.softmax(-(near * near) / (2.0 * sigma * sigma), dim=1)


def leg_bones(parents: np.ndarray | torch.Tensor, rest_joints: np.ndarray | torch.Tensor) -> torch.Tensor:
    """[J] bool: the bones of the legs, the subtrees of the root's children that hang below the root.

    Found from the topology and the rest pose alone (no joint names), so any skeleton with a pelvis root works
    (a child subtree whose mean height is below the root's: the hips of a CMU or an SMPL skeleton, never the
    spine). A skeleton whose root has no such child has no legs (all False).
    """
    parents = np.asarray(parents)
    rest = np.asarray(rest_joints, np.float64)
    J = len(parents)
    roots = np.flatnonzero(parents < 0)
    legs = np.zeros(J, bool)
    if len(roots) != 1:
        return torch.as_tensor(legs)
    root = int(roots[0])
    children = [[] for _ in range(J)]
    for j, p in enumerate(parents):
        if p >= 0:
            children[p].append(j)
    for c in children[root]:
        sub, stack = [], [c]
        while stack:
            j = stack.pop()
            sub.append(j)
            stack.extend(children[j])
        if rest[sub, 2].mean() < rest[root, 2]:
            legs[sub] = True
    return torch.as_tensor(legs)


def skirt_weights(
    d: torch.Tensor, k: int, sigma: float, legs: torch.Tensor, root: int, inner: float, outer: float
) -> tuple[torch.Tensor, torch.Tensor]:
    """`sparse_weights` with the legs' share handed to the root for points away from the legs' bones.

    A skirt or a dress hangs from the waist: a point of it between or around the thighs moves with the pelvis
    far more than with the nearer thigh, which only pushes it. The weight a point puts on leg bones moves to
    the root by smoothstep((d_leg - inner) / (outer - inner)), d_leg its distance to the nearest leg bone:
    points on the leg's skin (d_leg <= inner, about a thigh's radius) keep plain bone weights, points beyond
    `outer` follow the root. Distances to bones are preserved by each bone's rigid motion, so the posed and
    the canonical point still get the same weights (up to the blend). Returns bones [N, k + 1] (the last is
    `root`) and weights [N, k + 1] (rows sum to one). outer <= inner or no legs: plain weights, plus a zero.
    """
    assert legs.shape == (d.shape[-1],), f"legs {tuple(legs.shape)} != [{d.shape[-1]}] (one flag per bone)"
    idx, w = sparse_weights(d, k, sigma)
    root_col = torch.full_like(idx[:, :1], root)
    legs = legs.to(d.device)
    if outer <= inner or not bool(legs.any()):
        return torch.cat([idx, root_col], 1), torch.cat([w, torch.zeros_like(w[:, :1])], 1)
    d_leg = d[:, legs].min(1).values
    u = ((d_leg - inner) / (outer - inner)).clamp(0.0, 1.0)
    f = u * u * (3 - 2 * u)  # smoothstep: C1 at both ends
    on_leg = legs[idx].to(w.dtype) * f[:, None]
    moved = (w * on_leg).sum(1, keepdim=True)
    return torch.cat([idx, root_col], 1), torch.cat([w * (1 - on_leg), moved], 1)


def weights_from_distances(d: torch.Tensor, k: int, sigma: float) -> torch.Tensor:
    """Dense form of `sparse_weights`: [N, J] distances -> [N, J] weights (rows sum to 1, k non-zero)."""
    idx, w = sparse_weights(d, k, sigma)
    return torch.zeros_like(d).scatter(1, idx, w)


def bone_weights(
    points: torch.Tensor, rest_joints: torch.Tensor, parents: np.ndarray | torch.Tensor, k: int = 4, sigma: float = 0.05
) -> torch.Tensor:
    """Skinning weights of points from their distance to the bones of a skeleton.

    Args:
        points: [N, 3] points in the same space as `rest_joints`.
        rest_joints: [J, 3] joint positions (any pose, as long as it matches `points`).
        parents: [J] parent index per joint, -1 for the root.
        k: how many nearest bones share a point's weight.
        sigma: falloff length (metres); smaller = stiffer, closer to nearest-bone skinning.

    Returns:
        [N, J] non-negative weights, each row summing to one, at most k non-zero, largest on the nearest bone.
    """
    return weights_from_distances(bone_distances(points, rest_joints, parents), k, sigma)
