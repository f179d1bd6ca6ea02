"""The deformer's dynamics: driving motion reproduction, Euler against closed forms, losses, boundedness."""

from __future__ import annotations

import pytest
import torch

from smaga.body.skeleton import skin
import numpy as np

from smaga.smad.driving import make_driving
from smaga.smad.features import random_walk_noise
from smaga.smad.graph_network import GraphNetwork
from smaga.smad.losses import iso_loss
from smaga.smad.rollout import rollout, rollout_sequence
from smaga.smad.simulator import soft_cap
from tests.helpers.smad_scene import PARENTS, REST_JOINTS, make_sim, randomise_outputs, small_config, spin_driving


def test_untrained_core_outputs_zero():
    net = GraphNetwork(5, 4, 8, 2, 2, 3)
    out, h = net(torch.randn(6, 5), torch.randn(4, 4), torch.tensor([0, 1, 2, 3]), torch.tensor([1, 2, 3, 4]),
                 torch.ones(4))
    assert torch.equal(out, torch.zeros(6, 3)) and h.shape == (6, 8)


@pytest.mark.parametrize("edge_in", [4, 0])
def test_messages_equal_the_mlp_of_the_concatenated_edge_input(edge_in):
    """`_message` applies the first layer to the nodes before the gather; the oracle is the message MLP run on
    cat[h_i, h_j, e_ij] per edge, as written in the paper's and MeshGraphNets' equations."""
    g = torch.Generator().manual_seed(0)
    net = GraphNetwork(5, edge_in, 8, 2, 2, 3).double()
    h = torch.randn(6, 8, generator=g, dtype=torch.float64)
    e = torch.randn(9, 8, generator=g, dtype=torch.float64) if edge_in else None
    senders, receivers = torch.randint(6, (9,), generator=g), torch.randint(6, (9,), generator=g)
    for fn in net.message_fns:
        expected = fn(torch.cat([h[receivers], h[senders]] + ([e] if e is not None else []), -1))
        torch.testing.assert_close(net._message(fn, h, e, senders, receivers), expected, rtol=1e-12, atol=1e-12)


def test_zero_initialised_deformer_reproduces_driving_motion():
    sim, drv = make_sim(), spin_driving(20)
    frames = rollout_sequence(sim, drv)
    expected = skin(sim.x_rest, sim.skinning_weights(), drv.transforms)
    torch.testing.assert_close(torch.stack([g.means for g in frames]), expected, rtol=0, atol=1e-6)
    for g in frames:  # appearance = the graph's node Gaussians
        torch.testing.assert_close(g.scales, sim.base_log_scales.exp())


@pytest.mark.parametrize("integrator", ["semi_implicit", "explicit"])
def test_euler_against_closed_form_constant_acceleration(integrator):
    sim = make_sim(small_config(integrator=integrator, max_residual=1e6))
    a, dt, n = torch.tensor([0.3, -0.2, 0.1]), 0.05, 12
    state = sim.initial_state()
    state.u = state.u + torch.tensor([0.1, 0.0, -0.1])
    v0 = state.u[0].clone()
    for _ in range(n):
        state = sim.integrate(state, a.expand_as(state.r), dt)
    # semi-implicit: x_n = v0 n dt + a dt^2 n(n+1)/2 ; explicit: x_n = v0 n dt + a dt^2 n(n-1)/2
    tri = n * (n + 1) / 2 if integrator == "semi_implicit" else n * (n - 1) / 2
    torch.testing.assert_close(state.r[0], v0 * n * dt + a * dt**2 * tri, rtol=1e-5, atol=1e-6)
    torch.testing.assert_close(state.u[0], v0 + a * n * dt, rtol=1e-5, atol=1e-6)
    assert state.frame == n


def test_history_holds_finite_difference_velocities():
    sim = make_sim(small_config(tau_v=3))
    s0 = sim.initial_state()
    s1 = sim.integrate(s0, torch.ones_like(s0.r), 0.1)
    s2 = sim.integrate(s1, torch.ones_like(s0.r), 0.1)
    torch.testing.assert_close(s2.hist[:, 0], (s2.r - s1.r) / 0.1)
    torch.testing.assert_close(s2.hist[:, 1], (s1.r - s0.r) / 0.1)
    assert torch.equal(s2.hist[:, 2], torch.zeros_like(s2.r))


def test_soft_cap_is_identity_at_zero_and_bounded():
    r = torch.tensor([[0.0, 0, 0], [1e-4, 0, 0], [10.0, 5, 0]])
    c = soft_cap(r, 0.3)
    assert torch.equal(c[0], r[0]) and torch.allclose(c[1], r[1], rtol=1e-6)
    assert c.norm(dim=-1).max() <= 0.3


def test_iso_zero_at_rest_and_gradient_by_finite_differences():
    sim = make_sim()
    x = torch.as_tensor(sim.x_rest, dtype=torch.float64)
    args = (sim.senders, sim.receivers, sim.rest_lengths.double(), 0.05)
    assert float(iso_loss(x, *args)) < 1e-12
    y = (x + 0.01 * torch.randn(x.shape, generator=torch.Generator().manual_seed(0), dtype=torch.float64))
    assert torch.autograd.gradcheck(lambda p: iso_loss(p, *args), (y.requires_grad_(),))


def test_iso_saturation_is_geman_mcclure_and_bounded():
    """Closed form on one edge: rho(s) = c^2 s^2 / (s^2 + c^2); s^2 for small strains, never above c^2."""
    senders, receivers, rest = torch.tensor([0]), torch.tensor([1]), torch.tensor([1.0], dtype=torch.float64)
    for length, c in ((1.001, 1.0), (1.5, 1.0), (4.0, 0.5), (101.0, 2.0)):
        y = torch.tensor([[0.0, 0, 0], [length, 0, 0]], dtype=torch.float64)
        s = (length - 1.0) / 0.5
        got = float(iso_loss(y, senders, receivers, rest, 0.5, saturation=c))
        assert got == pytest.approx(c**2 * s**2 / (s**2 + c**2), rel=1e-12)
        assert got <= c**2 and float(iso_loss(y, senders, receivers, rest, 0.5)) == pytest.approx(s**2)
    sim = make_sim()
    x = torch.as_tensor(sim.x_rest, dtype=torch.float64)
    y = x + 0.05 * torch.randn(x.shape, generator=torch.Generator().manual_seed(1), dtype=torch.float64)
    args = (sim.senders, sim.receivers, sim.rest_lengths.double(), 0.05, 1.0)
    assert torch.autograd.gradcheck(lambda p: iso_loss(p, *args), (y.requires_grad_(),))


def test_prior_springs_are_the_force_of_the_saturated_iso_energy():
    """The A1 prior's edge springs = -grad of sum_ij A_ij k c^2 rho(e_ij / c) / 2 (autograd as the oracle)."""
    cfg = small_config(physics_reg=True, adaptive_stiffness=False, iso_saturation=0.7)
    sim = make_sim(cfg).double()
    y = sim.x_rest + 0.03 * torch.randn(sim.x_rest.shape, generator=torch.Generator().manual_seed(2),
                                         dtype=torch.float64)
    y.requires_grad_(True)
    d = y[sim.senders] - y[sim.receivers]
    length = d.norm(dim=-1)
    e, c = length - sim.edge_rest_lengths(), cfg.iso_saturation * sim.stats.edge_scale
    k = sim.log_k_edge.exp().detach()
    energy = 0.5 * (sim.adjacency * k * c**2 * e**2 / (e**2 + c**2)).sum()
    (grad,) = torch.autograd.grad(energy, y)
    with torch.no_grad():
        f = sim.adjacency[:, None] * k * sim._spring_extension(length[:, None]) * d / length[:, None]
        springs = torch.zeros_like(y).index_add_(0, sim.receivers, f)
    # the graph is symmetric, so the energy counts every spring twice (i->j and j->i): force = -grad / 2
    torch.testing.assert_close(springs, -0.5 * grad, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("pin_damper", [True, False])
def test_constant_network_bias_settles_on_the_pin_or_drifts_without_it(pin_damper):
    """A network that outputs a constant acceleration b on a motionless skeleton: with the integrated pin-damper
    every node settles at the static equilibrium r = b / k_pin (closed form); without it r grows as b t^2 / 2."""
    cfg = small_config(pin_damper=pin_damper, mobility=False, adaptive_stiffness=False, max_residual=1e4)
    sim = make_sim(cfg)
    b = torch.tensor([0.3, -0.2, 0.1])
    last = [m for m in sim.core.decoder if isinstance(m, torch.nn.Linear)][-1]
    with torch.no_grad():
        last.bias.copy_(b / sim.stats.acc_std)
    still = make_driving(PARENTS, REST_JOINTS, np.zeros((200, 3, 3)), np.zeros((200, 3)), 30.0)
    with torch.no_grad():
        ro = rollout(sim, still, sim.initial_state(0), 200, include_start=True)
    r = ro.state.r
    if pin_damper:
        torch.testing.assert_close(r, (b / sim.log_k_pin.exp()).expand_as(r), rtol=1e-3, atol=1e-6)
    else:
        t = 199 / 30.0  # semi-implicit Euler: r_n = b dt^2 n (n + 1) / 2
        torch.testing.assert_close(r, (b * t * (t + 1 / 30.0) / 2).expand_as(r), rtol=1e-3, atol=1e-6)  # float32 sum


@pytest.mark.parametrize("prior_forces", [True, False])
def test_prior_forces_lag_a_carried_node_behind_an_accelerating_root(prior_forces):
    """A zero network on a skeleton translating with constant acceleration a: with the integrated prior's inertia a
    node of mobility m settles at r = -m a / k_pin (closed form: a damped oscillator under a constant force; the
    graph moves rigidly, so the edge springs stay slack); with only the pin-damper it stays on the driving motion."""
    cfg = small_config(prior_forces=prior_forces, mobility_init=0.5, adaptive_stiffness=False, max_residual=1e4)
    sim = make_sim(cfg)
    a, fps, T = np.array([0.8, -0.3, 0.5]), 30.0, 260
    t = np.arange(T)[:, None] / fps
    drv = make_driving(PARENTS, REST_JOINTS, np.zeros((T, 3, 3)), 0.5 * a * t**2, fps)
    with torch.no_grad():
        ro = rollout(sim, drv, sim.initial_state(0), 240, include_start=True)  # ends before the clamped last frame
    expected = -0.5 * torch.as_tensor(a, dtype=torch.float32) / sim.log_k_pin.exp() if prior_forces else torch.zeros(3)
    torch.testing.assert_close(ro.state.r, expected.expand_as(ro.state.r), rtol=2e-3, atol=1e-5)
    with torch.no_grad():  # integrated: the prior itself (L_fd = 0); not integrated: the pin-damper at rest (0)
        ev = sim.evaluate(drv, ro.state)
        target = sim.fd_target(ro.state, ev) if prior_forces else torch.zeros_like(ev.accel)
        torch.testing.assert_close(ev.accel, target, rtol=0, atol=1e-5)


def test_random_walk_noise_variance():
    n = random_walk_noise((20000, 4, 3), 0.5, torch.Generator().manual_seed(0))
    var = n.var(dim=(0, 2))
    torch.testing.assert_close(var[0], torch.tensor(0.25), rtol=0.05, atol=0)  # newest: std^2
    torch.testing.assert_close(var[3], torch.tensor(0.25 / 4), rtol=0.05, atol=0)  # oldest: one step
    assert torch.equal(random_walk_noise((3, 0, 3), 0.5, torch.Generator()), torch.zeros(3, 0, 3))


def test_long_rollout_stays_finite_and_bounded():
    """300 frames of a fast spin with a randomly (not trained) weighted, large-output network."""
    cfg = small_config(max_residual=0.25)
    sim = make_sim(cfg)
    randomise_outputs(sim, scale=3.0)
    drv = spin_driving(300)
    frames = rollout_sequence(sim, drv)
    means = torch.stack([g.means for g in frames])
    drive = skin(sim.x_rest, sim.skinning_weights(), drv.transforms)
    assert torch.isfinite(means).all()
    assert (means - drive).norm(dim=-1).max() <= 0.25 + 1e-5
    assert (means - drive).norm(dim=-1).max() > 0.01  # it did move off the driving motion


def test_training_window_outputs_frames_after_the_start():
    sim, drv = make_sim(), spin_driving(12)
    start = sim.initial_state(3)
    ro = rollout(sim, drv, start, 4, include_start=False)
    assert ro.frames == [4, 5, 6, 7] and ro.integrated == 4 and len(ro.steps) == 5 and ro.state.frame == 7
    with pytest.raises(AssertionError, match="beyond the sequence"):
        rollout(sim, drv, start, 9, include_start=False)


def test_rest_lengths_follow_the_learned_positions():
    """L_ij = graph rest length + (moved length - initial length), detached: a rigid shift of the learned
    positions keeps every L_ij; moving one node changes exactly the lengths of its edges."""
    sim = make_sim(small_config(learn_positions=True))
    torch.testing.assert_close(sim.edge_rest_lengths(), sim.rest_lengths)
    with torch.no_grad():
        sim.x_offset += torch.tensor([0.1, -0.2, 0.05])
    torch.testing.assert_close(sim.edge_rest_lengths(), sim.rest_lengths, atol=1e-6, rtol=0)
    with torch.no_grad():
        sim.x_offset[0] += torch.tensor([0.03, 0.0, 0.0])
    x = sim.x_nodes()
    expect = sim.rest_lengths + (x[sim.senders] - x[sim.receivers]).norm(dim=-1) - (
        sim.x_rest[sim.senders] - sim.x_rest[sim.receivers]).norm(dim=-1)
    got = sim.edge_rest_lengths()
    touched = (sim.senders == 0) | (sim.receivers == 0)
    torch.testing.assert_close(got, expect.detach(), atol=1e-6, rtol=0)
    assert not got.requires_grad and (got - sim.rest_lengths)[touched].abs().min() > 1e-4
    assert (got - sim.rest_lengths)[~touched].abs().max() < 1e-6
