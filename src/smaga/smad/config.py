"""Schema of the `train-smad` stage (conf/smad/*.yaml). Each ablation of the paper is one field here.

Paper rows -> fields (the defaults are the full model, rows A4 / B4 / C4):
    A0 base (vanilla GNN + pose deformation)  physics_reg=false adaptive_stiffness=false edge_features=false
                                              latent_code=false
    A1 + physical finite-difference reg.      physics_reg=true
    A2 + adaptive spring stiffness k_ij       adaptive_stiffness=true (needs physics_reg)
    A3 + message passing with edge features   edge_features=true
    A4 full (+ latent code z_i)               latent_code=true
    B0 w/o velocity encoding                  tau_v=0;  B1-B4: tau_v in {1, 3, 7, 11}
    C0 w/o SMAD                               deformer=none (canonical nodes driven by the skeleton only)
    C1-C4 node count M                        graph.n_nodes
    MLP autoregressive deformer               deformer=mlp
"""

from __future__ import annotations

from dataclasses import dataclass, field

from smaga.errors import SmagaError

DEFORMERS = ("gnn", "mlp", "none")
INTEGRATORS = ("semi_implicit", "explicit")


@dataclass
class ModelConfig:
    """Sizes of the encode-process-decode network (GNS / MeshGraphNets style)."""

    latent: int = 32  # width of node and edge latents and of every hidden layer
    mlp_layers: int = 2  # hidden layers per MLP
    steps: int = 3  # message-passing (or, for deformer=mlp, residual node-MLP) steps, unshared weights
    pose_window: int = 4  # tau: frames Theta_{t-tau+1..t} embedded into e_i
    pose_latent: int = 16  # width of the pose embedding e_i
    latent_code: int = 16  # width of the learnable per-node code z_i (used when latent_code=true)


@dataclass
class PhysicsConfig:
    """The mass-spring-damper prior of A1/A2 (initial values; all are learned)."""

    frequency_hz: float = 2.0  # initial natural frequency of the pin and edge springs
    damping_ratio: float = 0.3  # initial damping ratio zeta: gamma = 2 zeta omega


@dataclass
class TrainConfig:
    """Truncated backpropagation through rollout windows (HOOD / GNS recipe)."""

    iterations: int = 3100  # optimiser steps in all: warm-up steps (one frame each), then rollout windows
    warmup: float = 0.95  # fraction of `iterations` spent warming up: appearance + skinning, deformer frozen
    window_start: int = 1  # curriculum: window length at the first iteration
    window_end: int = 8  # ... growing linearly to this length
    window_ramp: float = 0.3  # fraction of the dynamics iterations (after warm-up) over which the window grows
    lr: float = 1e-3  # Adam learning rate of the networks
    lr_appearance: float = 5e-3  # Adam learning rate of latent codes and skinning logits
    lr_physics: float = 0.05  # Adam learning rate of the mobility logits and the prior's log stiffness / damping
    lr_colour: float = 2.5e-3  # Adam learning rates of the node Gaussians (smad.learn_gaussians; 3DGS values)
    lr_opacity: float = 0.05
    lr_scale: float = 5e-3
    lr_rotation: float = 1e-3
    lr_position: float = 2e-4  # metres per step scale (3DGS: 1.6e-4 x scene radius, ours about 1 m)
    lr_decay: float = 0.1  # final / initial learning rate (exponential schedule)
    grad_clip: float = 1.0  # max global gradient norm
    # free trajectories (smaga.smad.trajectories): the warm-up fits a residual per training clip, knots every
    # trajectory_knots frames, with the appearance; the windows then learn to reproduce it. 0 = off (r = 0)
    trajectory_knots: int = 0
    lr_trajectory: float = 1e-3  # Adam learning rate of the knots (metres per step scale)
    lambda_traj: float = 1.0  # weight of the windows' trajectory loss (residual error / (max_residual / 3))^2
    noise_std: float = 0.02  # random-walk noise on the velocity history, in units of the velocity std
    checkpoint_every: int = 100  # iterations between checkpoints (resume picks up the latest)
    log_every: int = 10  # iterations between DVCLive log lines


@dataclass
class SmadConfig:
    """SMAD: GNN deformer over the Gaussian graph with velocity encoding and second-order rollout."""

    method: str = "smad"  # name of this variant's folders: models/<method>/<subject>, data/renders/<subject>/<method>
    deformer: str = "gnn"  # gnn (SMAD) | mlp (autoregressive MLP, no message passing) | none (C0)
    tau_v: int = 11  # velocity history length; 0 = no velocity encoding (B0)
    physics_reg: bool = True  # A1: finite-difference mass-spring-damper regulariser L_fd
    adaptive_stiffness: bool = True  # A2: per-edge k_ij and per-node pin/damping instead of global scalars
    edge_features: bool = True  # A3: messages see relative displacement, rest length, strain (and k_ij)
    latent_code: bool = True  # A4: decoder U_psi(z_i, h_i) with a learnable code z_i per node
    learn_skinning: bool = True  # optimise the nodes' skinning weights of the driving motion
    learn_gaussians: bool = True  # optimise the node Gaussians' colour, opacity, scale, rotation (as 3DGS does)
    learn_positions: bool = True  # optimise the nodes' canonical positions too (3DGS means; PGI's are coarse)
    pin_damper: bool = True  # integrate A1's pin spring and damper (-k_pin r - gamma v); the network adds the rest
    prior_forces: bool = False  # integrate the rest of A1's prior too (inertia, edge springs; gated by mobility)
    mobility: bool = True  # per-node learned gate m_i in (0, 1) on the residual acceleration (and on the prior)
    mobility_init: float = 0.1  # initial m_i of every node
    integrator: str = "semi_implicit"  # semi_implicit (v then x, symplectic) | explicit (x with old v)
    max_residual: float = 0.3  # metres: soft cap on a node's offset from its driving position (stability)
    bone_k: int = 4  # bones per node in the initial skinning weights (smaga.body.bone_weights)
    bone_sigma: float = 0.1  # metres: falloff of the initial skinning weights
    lambda_iso: float = 0.1  # paper's weight of L_iso
    iso_saturation: float = 1.0  # strain (median edge lengths) where L_iso saturates (Geman-McClure); 0 = squared
    lambda_damp: float = 0.01  # paper's weight of L_damp
    lambda_fd: float = 0.01  # weight of the A1 regulariser (ours; the paper gives none)
    model: ModelConfig = field(default_factory=ModelConfig)
    physics: PhysicsConfig = field(default_factory=PhysicsConfig)
    train: TrainConfig = field(default_factory=TrainConfig)

    def check(self) -> None:
        """Raise SmagaError naming the field when a value is outside its domain or switches contradict each
        other (`config.validate` calls it at composition; the model calls it again on configs built in code)."""
        if self.deformer not in DEFORMERS:
            raise SmagaError(f"smad.deformer: '{self.deformer}' is not one of {', '.join(DEFORMERS)}")
        if self.integrator not in INTEGRATORS:
            raise SmagaError(f"smad.integrator: '{self.integrator}' is not one of {', '.join(INTEGRATORS)}")
        if self.tau_v < 0:
            raise SmagaError(f"smad.tau_v: {self.tau_v} < 0")
        if self.adaptive_stiffness and not self.physics_reg:
            raise SmagaError("smad.adaptive_stiffness: needs smad.physics_reg (A2 builds on A1)")
        if self.edge_features and self.deformer != "gnn":
            raise SmagaError(f"smad.edge_features: only the gnn deformer passes messages (deformer={self.deformer})")
        if self.pin_damper and not self.physics_reg:
            raise SmagaError("smad.pin_damper: integrates A1's pin spring and damper, needs smad.physics_reg")
        if self.prior_forces and not self.pin_damper:
            raise SmagaError("smad.prior_forces: integrates the rest of A1's prior on top of the pin-damper, "
                             "needs smad.pin_damper")
        if self.deformer == "none" and (self.physics_reg or self.tau_v):
            raise SmagaError("smad.deformer=none (C0) has no dynamics: set physics_reg=false and tau_v=0")
        if self.max_residual <= 0:
            raise SmagaError(f"smad.max_residual: {self.max_residual} <= 0")
        if self.iso_saturation < 0:
            raise SmagaError(f"smad.iso_saturation: {self.iso_saturation} < 0")
        # values the stage would only trip over minutes in (a shape error, an empty schedule, a log of zero)
        if not self.method:
            raise SmagaError("smad.method: empty; it names the folders models/<method>/ and data/renders/<s>/<method>/")
        if self.bone_k < 1 or self.bone_sigma <= 0:
            raise SmagaError(f"smad.bone_k, smad.bone_sigma: need bone_k >= 1 and bone_sigma > 0, got {self.bone_k},"
                             f" {self.bone_sigma}")
        m = self.model
        for key, least in (("latent", 1), ("pose_window", 1), ("pose_latent", 1), ("latent_code", 1),
                           ("mlp_layers", 0), ("steps", 0)):  # 0 hidden layers: a linear map; 0 steps: no messages
            if getattr(m, key) < least:
                raise SmagaError(f"smad.model.{key}: {getattr(m, key)} < {least}")
        t = self.train
        if t.iterations < 1:
            raise SmagaError(f"smad.train.iterations: {t.iterations} < 1")
        if not 0.0 <= t.warmup <= 1.0:
            raise SmagaError(f"smad.train.warmup: {t.warmup} is not a share of the iterations in [0, 1]")
        if not 1 <= t.window_start <= t.window_end:
            raise SmagaError(f"smad.train.window_start, window_end: need 1 <= window_start <= window_end, got "
                             f"{t.window_start}, {t.window_end}")
        if not 0.0 <= t.window_ramp <= 1.0:
            raise SmagaError(f"smad.train.window_ramp: {t.window_ramp} is not a share of the iterations in [0, 1]")
        if not t.lr_decay > 0:
            raise SmagaError(f"smad.train.lr_decay: {t.lr_decay} is not a ratio > 0")
        if t.trajectory_knots < 0:
            raise SmagaError(f"smad.train.trajectory_knots: {t.trajectory_knots} < 0 (0 = off)")
        if t.checkpoint_every < 1 or t.log_every < 1:
            raise SmagaError(f"smad.train.checkpoint_every, log_every: need >= 1, got {t.checkpoint_every}, "
                             f"{t.log_every}")
