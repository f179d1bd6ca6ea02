"""SMAD's learned simulator: features, normalisation, the GNN core, integration and the node decoder U_psi.

The core (`graph_network.GraphNetwork`) knows graphs only; this module turns a rollout state and the driving
motion into node/edge features, turns the core's normalised output back into an acceleration (the inverse of
the normalisation sits next to the decoder call, as in LTS `learned_simulator.py`), integrates, and decodes the
rendered Gaussians. Frame of the dynamics, base motion and rollout start: docs/smad.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import torch
from torch import Tensor, nn

from smaga.graph import Graph
from smaga.smad.config import SmadConfig
from smaga.smad.driving import Driving, from_root, node_positions, node_rotations, to_root
from smaga.smad.features import PoseEmbedding, pose_window, push_velocity
from smaga.smad.graph_network import GraphNetwork, mlp, zero_last_linear

SH_C0 = 0.28209479177387814  # degree-0 spherical-harmonics constant: rgb = 0.5 + SH_C0 * f_dc
N_GLOBALS = 9  # omega, root acceleration, gravity direction (Driving.globals)
N_APPEARANCE = 11  # decoder outputs: d colour (3), d opacity logit (1), d log-scale (3), d quaternion (4)


@dataclass
class Stats:
    """Normalisation statistics, measured on the driving motion of the training sequences."""

    vel_std: float  # std of node driving velocities, world, in root axes (m/s): velocity history scale
    acc_std: float  # std of node driving accelerations, world, in root axes (m/s^2): input and output scale
    omega_std: float  # std of the root angular velocity (rad/s)
    root_acc_std: float  # std of the root linear acceleration (m/s^2)
    edge_scale: float  # median rest edge length (m)
    extent: float  # radius of the node cloud around its centroid (m)

    def as_dict(self) -> dict[str, float]:
        return {f.name: float(getattr(self, f.name)) for f in fields(self)}


@dataclass
class State:
    """Rollout state at one frame of a sequence, all in the root frame of that frame."""

    r: Tensor  # [M, 3] residual offset from the driving position (m)
    u: Tensor  # [M, 3] residual velocity (m/s)
    hist: Tensor  # [M, tau_v, 3] finite-difference residual velocities, newest first
    frame: int  # frame index within the sequence

    def detach(self) -> "State":
        return replace(self, r=self.r.detach(), u=self.u.detach(), hist=self.hist.detach())


@dataclass
class Evaluation:
    accel: Tensor  # [M, 3] residual acceleration (m/s^2, root frame)
    h: Tensor  # [M, latent] processed node latents h^l_i
    y: Tensor  # [M, 3] node positions in the root frame (driving + residual)
    a_drv: Tensor  # [M, 3] driving acceleration of the nodes in the root frame (constant input)
    free: Tensor | None = None  # [M, 3] gated free forces of the prior, when evaluate integrated them (prior_forces)


@dataclass
class NodeGaussians:
    """Rendered primitives of one frame (world space)."""

    means: Tensor  # [M, 3]
    quats: Tensor  # [M, 4] w x y z
    scales: Tensor  # [M, 3] standard deviations
    opacities: Tensor  # [M] in (0, 1)
    colours: Tensor  # [M, 3] linear RGB of the SH degree-0 term


def soft_cap(r: Tensor, max_norm: float) -> Tensor:
    """Rescale rows of r [M, 3] to norm max_norm * tanh(|r| / max_norm): identity at 0, never beyond the cap."""
    n = r.norm(dim=-1, keepdim=True)
    safe = n.clamp_min(1e-12)
    return torch.where(n > 1e-12, r * (max_norm * torch.tanh(safe / max_norm) / safe), r)


class Smad(nn.Module):
    """The deformer of one subject: graph buffers, statistics, networks, per-node codes and physics parameters."""

    def __init__(self, cfg: SmadConfig, graph: Graph, x_rest: Tensor, init_weights: Tensor, stats: Stats,
                 generator: torch.Generator) -> None:
        super().__init__()
        cfg.check()
        self.cfg, self.stats = cfg, stats
        M, J = init_weights.shape
        assert x_rest.shape == (M, 3), f"x_rest {tuple(x_rest.shape)} != ({M}, 3)"
        assert len(graph.nodes) == M, f"graph has {len(graph.nodes)} nodes, weights {M}"
        f32 = dict(dtype=torch.float32)
        n = graph.nodes
        for name, arr in (("x_rest", x_rest), ("senders", torch.as_tensor(graph.senders)),
                          ("receivers", torch.as_tensor(graph.receivers)),
                          ("adjacency", torch.as_tensor(graph.adjacency, **f32)),
                          ("rest_lengths", torch.as_tensor(graph.rest_lengths, **f32)),
                          ("centre", x_rest.mean(0))):
            self.register_buffer(name, arr.clone())
        x_s, x_r = self.x_rest[self.senders], self.x_rest[self.receivers]
        self.register_buffer("initial_lengths", (x_s - x_r).norm(dim=-1), persistent=False)  # a constant
        # the node Gaussians of the graph: learned per node (3DGS) or fixed, U_psi's deltas act on top
        for name, arr in (("base_dc", n.colours_dc), ("base_opacity", n.opacity_logit),
                          ("base_log_scales", n.log_scales), ("base_quats", n.quats)):
            t = torch.as_tensor(arr, **f32).clone()
            if cfg.learn_gaussians:
                setattr(self, name, nn.Parameter(t))
            else:
                self.register_buffer(name, t)
        # canonical position offsets (rest frame): PGI's centres are a voxel clustering, not the surface itself
        self.x_offset = nn.Parameter(torch.zeros(M, 3)) if cfg.learn_positions else None
        logits = torch.log(init_weights.clamp_min(1e-4))
        self.skin_logits = nn.Parameter(logits) if cfg.learn_skinning else None
        if self.skin_logits is None:
            self.register_buffer("fixed_weights", init_weights.clone())
        m = cfg.model
        self.pose_embed = PoseEmbedding(J, m.pose_window, N_GLOBALS, m.latent, m.pose_latent, m.mlp_layers)
        self.edge_in = (8 + int(cfg.adaptive_stiffness)) if cfg.edge_features else 0
        node_in = 9 + 3 * cfg.tau_v + m.pose_latent
        steps = 0 if cfg.deformer == "none" else m.steps
        self.core = GraphNetwork(node_in, self.edge_in, m.latent, m.mlp_layers, steps, 3,
                                 message_passing=cfg.deformer == "gnn")
        code = m.latent_code if cfg.latent_code else 0
        self.codes = nn.Parameter(0.1 * torch.randn(M, code, generator=generator)) if code else None
        self.appearance = mlp(m.latent + code, m.latent, N_APPEARANCE, m.mlp_layers, layer_norm=False)
        zero_last_linear(self.appearance)
        self._init_physics(cfg, M, len(graph.senders))
        p0 = min(max(cfg.mobility_init, 1e-4), 1 - 1e-4)
        self.mobility_logit = (nn.Parameter(torch.full((M,), math.log(p0 / (1 - p0))))
                               if cfg.mobility and cfg.deformer != "none" else None)

    def _init_physics(self, cfg: SmadConfig, M: int, E: int) -> None:
        """log-stiffness and log-damping of the A1 prior: global scalars, or per node / per edge with A2."""
        if not cfg.physics_reg:
            self.log_k_pin = self.log_gamma = self.log_k_edge = None
            return
        omega = 2 * math.pi * cfg.physics.frequency_hz
        nm, ne = (M, E) if cfg.adaptive_stiffness else (1, 1)
        self.log_k_pin = nn.Parameter(torch.full((nm,), math.log(omega**2)))
        self.log_gamma = nn.Parameter(torch.full((nm,), math.log(2 * cfg.physics.damping_ratio * omega)))
        self.log_k_edge = nn.Parameter(torch.full((ne,), math.log(omega**2)))

    @property
    def n_nodes(self) -> int:
        return self.x_rest.shape[0]

    def network_parameters(self) -> list[nn.Parameter]:
        return list(self.core.parameters()) + list(self.pose_embed.parameters()) + list(self.appearance.parameters())

    def code_parameters(self) -> list[nn.Parameter]:
        """The latent codes z_i (read by U_psi only, so trained in the dynamics phase only)."""
        return [] if self.codes is None else [self.codes]

    def skinning_parameters(self) -> list[nn.Parameter]:
        return [] if self.skin_logits is None else [self.skin_logits]

    def physics_parameters(self) -> list[nn.Parameter]:
        """Mobility logits and the prior's log stiffness and damping (dynamics phase only)."""
        return [p for p in (self.mobility_logit, self.log_k_pin, self.log_gamma, self.log_k_edge) if p is not None]

    def gaussian_parameters(self) -> dict[str, list[nn.Parameter]]:
        """The node Gaussians' colour, opacity, scale, rotation and position by learning-rate group (only the
        learned ones)."""
        groups = {}
        if self.cfg.learn_gaussians:
            groups = {"colour": [self.base_dc], "opacity": [self.base_opacity], "scale": [self.base_log_scales],
                      "rotation": [self.base_quats]}
        if self.x_offset is not None:
            groups["position"] = [self.x_offset]
        return groups

    def x_nodes(self) -> Tensor:
        """[M, 3] the nodes' rest-frame positions: the graph's, plus the learned offsets."""
        return self.x_rest if self.x_offset is None else self.x_rest + self.x_offset

    def edge_rest_lengths(self) -> Tensor:
        """[E] rest lengths L_ij of the current canonical shape: the graph's, changed by what the learned
        offsets changed (detached: the springs follow the shape, they do not pull it back)."""
        if self.x_offset is None:
            return self.rest_lengths
        x = self.x_nodes().detach()
        moved = (x[self.senders] - x[self.receivers]).norm(dim=-1)
        return self.rest_lengths + moved - self.initial_lengths

    def mobility(self) -> Tensor | None:
        """[M, 1] gate m_i in (0, 1) on the residual acceleration, or None (smad.mobility=false)."""
        return None if self.mobility_logit is None else torch.sigmoid(self.mobility_logit)[:, None]

    def skinning_weights(self) -> Tensor:
        """[M, J] rows summing to 1."""
        return torch.softmax(self.skin_logits, -1) if self.skin_logits is not None else self.fixed_weights

    def initial_state(self, frame: int = 0) -> State:
        """The settled rest state: nodes on their driving positions, at rest (docs/smad.md, rollout start)."""
        z = self.x_rest.new_zeros(self.n_nodes, 3)
        return State(r=z, u=z.clone(), hist=self.x_rest.new_zeros(self.n_nodes, self.cfg.tau_v, 3), frame=frame)

    def evaluate(self, drv: Driving, state: State, noise: Tensor | None = None) -> Evaluation:
        """Run the network on a state: residual acceleration and node latents. noise [M, tau_v, 3] or None."""
        s, W, t = self.stats, self.skinning_weights(), state.frame
        frames = torch.clamp(torch.tensor([t - 1, t, t + 1]), 0, drv.n_frames - 1)
        x_nodes = self.x_nodes()
        x3 = node_positions(x_nodes, W, drv, frames)  # [3, M, 3] world
        a_drv = (((x3[2] - 2 * x3[1] + x3[0]) / drv.dt**2) @ drv.root_rot[t]).detach()
        y = to_root(x3[1:2], drv, frames[1:2])[0] + state.r
        hist = state.hist if noise is None else state.hist + noise
        g = drv.globals[t]
        g = torch.cat([g[:3] / s.omega_std, g[3:6] / s.root_acc_std, g[6:]])
        e = self.pose_embed(pose_window(drv.pose6d, t, self.cfg.model.pose_window), g, W)
        res_scale = self.cfg.max_residual / 3  # the cap spans about +-3 normalised units
        nodes = torch.cat([(x_nodes.detach() - self.centre) / s.extent, state.r / res_scale,
                           hist.reshape(self.n_nodes, -1) / s.vel_std, a_drv / s.acc_std, e], -1)
        edges = self._edge_features(y, state.r) if self.edge_in else None
        out, h = self.core(nodes, edges, self.senders, self.receivers, self.adjacency)
        accel = out * s.acc_std  # inverse of the output normalisation, next to the decoder call
        gate = self.mobility()
        if gate is not None:  # rigidly carried parts learn m_i -> 0 and stay on the driving motion
            accel = gate * accel
        ev = Evaluation(accel=accel, h=h, y=y, a_drv=a_drv)
        if self.cfg.prior_forces:  # a node of mobility m_i feels that fraction of the carried frame's inertia
            ev.free = self._gated(self._free_forces(ev))  # kept: fd_target needs the same forces
            ev.accel = ev.accel + ev.free
        if self.cfg.pin_damper:  # the spring-damper is integrated, not only a regulariser's target
            ev.accel = ev.accel + self._pin_damper(state)
        if self.cfg.deformer == "none":
            ev.accel = torch.zeros_like(accel)
        return ev

    def _edge_features(self, y: Tensor, r: Tensor) -> Tensor:
        """[E, 8 (+1)]: displacement, length, strain, residual difference (all / edge_scale) [, log k_ij]."""
        ell = self.stats.edge_scale
        d = y[self.senders] - y[self.receivers]
        length = d.norm(dim=-1, keepdim=True)
        parts = [d / ell, length / ell, (length - self.edge_rest_lengths()[:, None]) / ell,
                 (r[self.senders] - r[self.receivers]) / ell]
        if self.cfg.adaptive_stiffness:
            parts.append((self.log_k_edge - self.log_k_edge.detach().mean())[:, None])
        return torch.cat(parts, -1)

    def integrate(self, state: State, accel: Tensor, dt: float) -> State:
        """One Euler step of the residual (root frame), then the stability cap; history gets the FD velocity."""
        assert accel.shape == state.r.shape, f"accel {tuple(accel.shape)} != {tuple(state.r.shape)}"
        if self.cfg.integrator == "semi_implicit":
            u1 = state.u + dt * accel
            r1 = state.r + dt * u1
        else:
            r1 = state.r + dt * state.u
            u1 = state.u + dt * accel
        capped = soft_cap(r1, self.cfg.max_residual)
        # the displacement the cap removed is removed from the velocity too, so v stays the finite difference
        u1 = u1 + (capped - r1) / dt
        hist = push_velocity(state.hist, (capped - state.r) / dt)
        return State(r=capped, u=u1, hist=hist, frame=state.frame + 1)

    def fd_target(self, state: State, ev: Evaluation) -> Tensor:
        """Acceleration [M, 3] of the mass-spring-damper prior (A1/A2) at a state, root frame.

        a_i = -a_drv_i - k_pin_i r_i - gamma_i v_i + sum_j A_ij k_ij f(|d_ij| - L_ij) d_ij / |d_ij|:
        inertia of the carried frame, a pin spring to the driving position (rigid parts learn a stiff pin),
        damping of the finite-difference velocity, and edge springs toward the rest lengths (f: the force of
        L_iso's saturated energy, `_spring_extension`).
        """
        assert self.log_k_pin is not None, "fd_target needs smad.physics_reg"
        # a node of mobility m_i is a fraction m_i free mass: the prior of a fully free node, gated like the network
        if self.cfg.pin_damper:  # the pin-damper is integrated as it is (evaluate), the gate acts on the rest
            free = ev.free if ev.free is not None else self._gated(self._free_forces(ev))
            return free + self._pin_damper(state)
        return self._gated(self._free_forces(ev) + self._pin_damper(state))

    def _gated(self, a: Tensor) -> Tensor:
        gate = self.mobility()
        return a if gate is None else gate * a

    def _free_forces(self, ev: Evaluation) -> Tensor:
        """[M, 3] -a_drv_i + sum_j A_ij k_ij f(|d_ij| - L_ij) d_ij / |d_ij|: the inertia of the carried frame and
        the edge springs, what a free node of the prior feels besides its pin and damper."""
        d = ev.y[self.senders] - ev.y[self.receivers]
        length = d.norm(dim=-1, keepdim=True).clamp_min(1e-9)
        k_e = self.log_k_edge.exp()[:, None]
        f = self.adjacency[:, None] * k_e * self._spring_extension(length) * d / length
        springs = torch.zeros_like(ev.y).index_add_(0, self.receivers, f)
        return -ev.a_drv + springs

    def _pin_damper(self, state: State) -> Tensor:
        """[M, 3] -k_pin_i r_i - gamma_i v_i: the pull of the pin spring back to the driving position, and damping."""
        k_pin, gamma = self.log_k_pin.exp()[:, None], self.log_gamma.exp()[:, None]
        return -k_pin * state.r - gamma * state.u

    def _spring_extension(self, length: Tensor) -> Tensor:
        """[E, 1] extension of the prior's edge springs: |d| - L, or the force of L_iso's Geman-McClure energy
        (smad.iso_saturation), e c^4 / (e^2 + c^2)^2, which lets go of edges the articulation strains."""
        e = length - self.edge_rest_lengths()[:, None]
        if self.cfg.iso_saturation <= 0:
            return e
        c2 = (self.cfg.iso_saturation * self.stats.edge_scale) ** 2
        return e * c2**2 / (e**2 + c2) ** 2

    def gaussians(self, drv: Driving, state: State, h: Tensor | None) -> NodeGaussians:
        """Decode the rendered Gaussians of the state's frame from node latents h [M, latent] (U_psi).

        h = None renders the node Gaussians without U_psi's deltas (the warm-up phase, no network evaluation).
        """
        W, t = self.skinning_weights(), state.frame
        x_drv = node_positions(self.x_nodes(), W, drv, torch.tensor([t]))[0]
        if h is None:
            delta = self.x_rest.new_zeros(self.n_nodes, N_APPEARANCE)
        else:
            inp = torch.cat([self.codes, h], -1) if self.codes is not None else h
            delta = self.appearance(inp)
        local_q = torch.nn.functional.normalize(self.base_quats + delta[:, 7:11], dim=-1)
        return NodeGaussians(
            means=x_drv + from_root(state.r, drv, t),
            quats=node_rotations(W, drv, t, local_q),
            scales=torch.exp(self.base_log_scales + delta[:, 4:7]),
            opacities=torch.sigmoid(self.base_opacity + delta[:, 3]),
            colours=(0.5 + SH_C0 * (self.base_dc + delta[:, :3])).clamp_min(0.0),
        )
