"""Small synthetic inputs for the SMAD tests: a skirt-like cylinder of node Gaussians on a 3-joint skeleton, and
Gaussians on the ball of `make_ball_subject`."""

from __future__ import annotations

import numpy as np
import torch

from smaga.graph.build import Gaussians, Graph, build_graph
from smaga.smad.config import SmadConfig
from smaga.smad.driving import Driving, make_driving
from smaga.smad.simulator import SH_C0, Smad, Stats

PARENTS = np.array([-1, 0, 0])  # hips, spine (up), leg (down)
REST_JOINTS = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 1.3], [0.0, 0.0, 0.5]])


def skirt_gaussians(n: int = 300, seed: int = 0) -> Gaussians:
    """n Gaussians on a flared cylinder around the hips (z 0.55..1.0)."""
    rng = np.random.default_rng(seed)
    phi, z = rng.uniform(0, 2 * np.pi, n), rng.uniform(0.55, 1.0, n)
    radius = 0.15 + 0.3 * (1.0 - z)
    means = np.stack([radius * np.cos(phi), radius * np.sin(phi), z], 1)
    return Gaussians(means=means, colours_dc=rng.normal(size=(n, 3)).astype(np.float32),
                     opacity_logit=np.full(n, 1.0, np.float32), log_scales=np.full((n, 3), -4.0, np.float32),
                     quats=np.tile(np.array([1.0, 0, 0, 0], np.float32), (n, 1)))


def skirt_graph(n_nodes: int = 80, k: int = 6) -> Graph:
    return build_graph(skirt_gaussians(), n_nodes, k, symmetric=True, rho_a_scale=1.0)


def spin_motion(T: int, fps: float = 30.0, speed: float = 6.0) -> tuple[np.ndarray, np.ndarray]:
    """rotations [T, 3, 3] axis-angle (root spins about z, ramping up then stopping), transl [T, 3] (a sway)."""
    t = np.arange(T) / fps
    ramp = np.clip(t / 0.5, 0, 1) * (t < 0.6 * t[-1] if T > 1 else 1)
    angle = np.cumsum(speed * ramp) / fps
    rot = np.zeros((T, 3, 3))
    rot[:, 0, 2] = angle
    rot[:, 2, 0] = 0.3 * np.sin(3 * t)
    transl = np.stack([0.1 * np.sin(2 * t), np.zeros(T), np.zeros(T)], 1)
    return rot, transl


def spin_driving(T: int, fps: float = 30.0) -> Driving:
    rot, transl = spin_motion(T, fps)
    return make_driving(PARENTS, REST_JOINTS, rot, transl, fps)


def make_sim(cfg: SmadConfig | None = None, graph: Graph | None = None, seed: int = 0) -> Smad:
    """A deformer on the synthetic skirt with bone-distance weights and unit-ish statistics."""
    from smaga.body.bone_weights import bone_weights

    cfg = cfg or small_config()
    graph = graph or skirt_graph()
    x = torch.as_tensor(graph.nodes.means, dtype=torch.float32)
    w = bone_weights(x.double(), torch.as_tensor(REST_JOINTS), PARENTS, k=2, sigma=0.1).float()
    stats = Stats(vel_std=0.5, acc_std=5.0, omega_std=2.0, root_acc_std=2.0,
                  edge_scale=float(np.median(graph.rest_lengths)), extent=0.5)
    torch.manual_seed(seed)
    return Smad(cfg, graph, x, w, stats, torch.Generator().manual_seed(seed))


def small_config(**overrides) -> SmadConfig:
    cfg = SmadConfig()
    cfg.model.latent, cfg.model.steps, cfg.model.pose_latent, cfg.model.latent_code = 16, 2, 8, 4
    cfg.tau_v = 3
    for key, value in overrides.items():
        setattr(cfg, key, value)
    return cfg


def randomise_outputs(sim: Smad, scale: float = 0.5, seed: int = 1) -> None:
    """Give the zero-initialised output layers random weights, so the network's output depends on its inputs."""
    g = torch.Generator().manual_seed(seed)
    with torch.no_grad():
        for seq in (sim.core.decoder, sim.appearance):
            last = [m for m in seq if isinstance(m, torch.nn.Linear)][-1]
            last.weight.copy_(scale * torch.randn(last.weight.shape, generator=g))


def ball_gaussians(n: int = 200) -> Gaussians:
    """Gaussians on the ball of `make_ball_subject` at its first frame (centre (0, 0, 1.1), radius 0.25)."""
    rng = np.random.default_rng(0)
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    stripe = np.floor((d[:, 2] + 1) * 3) % 2
    rgb = np.where(stripe[:, None] > 0, [0.9, 0.3, 0.2], [0.2, 0.4, 0.9])
    return Gaussians(means=np.array([0, 0, 1.1]) + 0.25 * d, colours_dc=((rgb - 0.5) / SH_C0).astype(np.float32),
                     opacity_logit=np.full(n, 2.0, np.float32), log_scales=np.full((n, 3), np.log(0.04), np.float32),
                     quats=np.tile(np.array([1.0, 0, 0, 0], np.float32), (n, 1)))
