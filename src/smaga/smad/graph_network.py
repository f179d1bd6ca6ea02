"""Encode-process-decode graph network (GNS / MeshGraphNets). Knows graphs only: no poses, cameras or physics.

    encode   h_i = E_n(node features), e_ij = E_e(edge features)
    process  m_{j->i} = M_theta(h_i, h_j [, e_ij]);  m_i = sum_j A_ij m_{j->i};  h_i += F_theta(h_i, m_i)
             (edge latents are updated residually too, e_ij += m_{j->i}, as in MeshGraphNets)
    decode   y_i = G_theta(h_i), last layer zero-initialised so an untrained network outputs exactly 0

Message passing is plain `index_add_` over an edge list (no torch-geometric). With `message_passing=False`
the processor is a stack of residual per-node MLPs: the autoregressive MLP deformer of the ablation.
"""

from __future__ import annotations

import torch
from torch import Tensor, nn


def mlp(d_in: int, d_hidden: int, d_out: int, layers: int, layer_norm: bool = True) -> nn.Sequential:
    """`layers` hidden ReLU layers of width d_hidden, then a linear output (+ LayerNorm, GNS style)."""
    mods: list[nn.Module] = []
    d = d_in
    for _ in range(layers):
        mods += [nn.Linear(d, d_hidden), nn.ReLU()]
        d = d_hidden
    mods.append(nn.Linear(d, d_out))
    if layer_norm:
        mods.append(nn.LayerNorm(d_out))
    return nn.Sequential(*mods)


def zero_last_linear(seq: nn.Sequential) -> None:
    """Zero the weights and bias of the last Linear layer of `seq` (its output starts at exactly 0)."""
    last = [m for m in seq if isinstance(m, nn.Linear)][-1]
    nn.init.zeros_(last.weight)
    nn.init.zeros_(last.bias)


class GraphNetwork(nn.Module):
    """Encode-process-decode over a directed graph with weighted sum aggregation.

    Args:
        node_in: node feature width; edge_in: edge feature width (0 = messages see only h_i, h_j).
        latent: latent width; mlp_layers: hidden layers per MLP; steps: processor steps (unshared weights).
        out: decoder output width; message_passing: False turns the processor into per-node MLP steps.
    """

    def __init__(self, node_in: int, edge_in: int, latent: int, mlp_layers: int, steps: int, out: int,
                 message_passing: bool = True) -> None:
        super().__init__()
        self.edge_in, self.message_passing = edge_in, message_passing
        self.node_encoder = mlp(node_in, latent, latent, mlp_layers)
        self.edge_encoder = mlp(edge_in, latent, latent, mlp_layers) if edge_in and message_passing else None
        msg_in = 2 * latent + (latent if self.edge_encoder is not None else 0)
        self.message_fns = nn.ModuleList(
            [mlp(msg_in, latent, latent, mlp_layers) for _ in range(steps)] if message_passing else []
        )
        upd_in = 2 * latent if message_passing else latent
        self.update_fns = nn.ModuleList([mlp(upd_in, latent, latent, mlp_layers) for _ in range(steps)])
        self.decoder = mlp(latent, latent, out, mlp_layers, layer_norm=False)
        zero_last_linear(self.decoder)

    def forward(self, nodes: Tensor, edges: Tensor | None, senders: Tensor, receivers: Tensor,
                weights: Tensor) -> tuple[Tensor, Tensor]:
        """nodes [M, node_in], edges [E, edge_in] or None, senders/receivers [E] long, weights [E] (A_ij).

        Returns (decoded [M, out], final node latents h [M, latent]).
        """
        M, E = nodes.shape[0], senders.shape[0]
        assert receivers.shape == (E,) and weights.shape == (E,), (
            f"senders {tuple(senders.shape)}, receivers {tuple(receivers.shape)}, weights {tuple(weights.shape)}")
        assert (edges is None) == (self.edge_encoder is None), "edge features given iff the network encodes them"
        assert edges is None or edges.shape == (E, self.edge_in), f"edges {tuple(edges.shape)} != ({E}, {self.edge_in})"
        h, e = self._encode(nodes, edges)
        h = self._process(h, e, senders, receivers, weights)
        return self._decode(h), h

    def _encode(self, nodes: Tensor, edges: Tensor | None) -> tuple[Tensor, Tensor | None]:
        e = self.edge_encoder(edges) if self.edge_encoder is not None else None
        return self.node_encoder(nodes), e

    def _process(self, h: Tensor, e: Tensor | None, senders: Tensor, receivers: Tensor, weights: Tensor) -> Tensor:
        for step, update in enumerate(self.update_fns):
            if not self.message_passing:
                h = h + update(h)
                continue
            m = self._message(self.message_fns[step], h, e, senders, receivers)  # [E, latent] m_{j->i}
            agg = torch.zeros_like(h).index_add_(0, receivers, weights[:, None] * m)
            h = h + update(torch.cat([h, agg], -1))
            if e is not None:
                e = e + m
        return h

    @staticmethod
    def _message(fn: nn.Sequential, h: Tensor, e: Tensor | None, senders: Tensor, receivers: Tensor) -> Tensor:
        """fn(cat[h_i, h_j, e_ij]) per edge, with fn's first layer applied to the nodes before the gather:
        W [h_i, h_j, e] = (W_r h)_i + (W_s h)_j + W_e e, so no [E, 3 latent] input is built and the widest
        product runs over the M nodes, not the E edges (about 7 edges a node)."""
        first, d = fn[0], h.shape[1]
        w_nodes = torch.cat([first.weight[:, :d], first.weight[:, d : 2 * d]])  # [2 out, d]: W_r over W_s
        hr, hs = (h @ w_nodes.T).split(first.out_features, -1)
        x = hr[receivers] + hs[senders] + first.bias
        if e is not None:
            x = x + e @ first.weight[:, 2 * d :].T
        return fn[1:](x)

    def _decode(self, h: Tensor) -> Tensor:
        return self.decoder(h)
