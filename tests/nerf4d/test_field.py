import torch

from smaga.nerf4d.field import CanonicalField, HexPlane, OffsetVolume


def test_hexplane_starts_static_in_time():
    torch.manual_seed(0)
    p = HexPlane(res=8, time_res=5, features=4)
    x = torch.rand(20, 3) * 2 - 1
    a = p(x, torch.full((20,), -1.0))
    b = p(x, torch.full((20,), 0.7))
    assert a.shape == (20, 4)
    torch.testing.assert_close(a, b)
    p.time.data[:, :, 3] = 2.0  # a change at one time row shows only near that time
    assert not torch.allclose(p(x, torch.full((20,), 0.5)), a)
    torch.testing.assert_close(p(x, torch.full((20,), -1.0)), a)


def test_canonical_field_ranges_and_gradients():
    torch.manual_seed(0)
    f = CanonicalField([8, 16], time_res=4, features=4, hidden=16)
    x = (torch.rand(64, 3) * 2 - 1).requires_grad_()
    sigma, rgb = f(x, torch.rand(64) * 2 - 1)
    assert sigma.shape == (64,) and rgb.shape == (64, 3)
    assert (sigma >= 0).all() and ((rgb > 0) & (rgb < 1)).all()
    (sigma.sum() + rgb.sum()).backward()
    assert x.grad is not None and x.grad.abs().sum() > 0  # the deformation learns through these
    assert all(s.space.grad.abs().sum() > 0 and s.time.grad.abs().sum() > 0 for s in f.scales)


def _time(k, T):
    return torch.full((1,), 2.0 * k / (T - 1) - 1.0)


def test_offset_volume_slices_do_not_bleed():
    T, R = 5, 4
    vol = OffsetVolume(res=R, time_res=T)
    assert vol(torch.zeros(3, 3), torch.zeros(3)).abs().max() == 0  # starts as the pure skeleton warp
    with torch.no_grad():
        v = vol.volume.view(3, R, R, T, R)
        v[:, :, :, 2] = torch.tensor([0.1, -0.2, 0.3])[:, None, None, None]
    for x in (torch.tensor([[-1.0, -1.0, -1.0]]), torch.tensor([[1.0, 1.0, 1.0]]), torch.tensor([[0.3, -0.2, 0.9]])):
        torch.testing.assert_close(vol(x, _time(2, T)), torch.tensor([[0.1, -0.2, 0.3]]))
        torch.testing.assert_close(vol(x, _time(1, T)), torch.zeros(1, 3))
        torch.testing.assert_close(vol(x, _time(3, T)), torch.zeros(1, 3))
        torch.testing.assert_close(vol(x, _time(2.5, T)), torch.tensor([[0.05, -0.1, 0.15]]))


def test_offset_volume_holds_the_canonical_frame_at_zero():
    vol = OffsetVolume(res=4, time_res=3)
    opt = torch.optim.SGD(vol.parameters(), lr=1.0)
    x = torch.rand(50, 3) * 2 - 1
    t = torch.tensor([-1.0, 0.0, 1.0]).repeat_interleave(50)
    loss = (vol(x.repeat(3, 1), t) - 1.0).pow(2).mean()
    loss.backward()
    opt.step()
    assert vol(x, torch.full((50,), -1.0)).abs().max() == 0
    assert vol(x, torch.full((50,), 1.0)).abs().min() > 0
    assert float(vol.tv().detach()) >= 0 and float(vol.time_smoothness().detach()) >= 0
