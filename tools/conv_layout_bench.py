"""Forward + backward times of the `paper` preset's large convolutions in two alternative layouts,
with PyTorch's CPU kernels (those of libtorch 2.11), 2 threads: the channels-last memory
format against the default one, and a 3x3x3 convolution run as a depth-unfolded 2D one
(as `network/v2v.rs` runs its 7x7x7 front layer) against libtorch's 3D one. Prints the
speed-up of each alternative (> 1: it is faster). Needs torchvision: run it with the
environment tools/authors_bench.sh makes (`target/authors-venv/bin/python`).
"""
import statistics
import time

import torch
import torch.nn as nn
import torch.nn.functional as F
import torchvision


def timed(step, reps=3):
    """Median seconds of `step()` over `reps` runs after one warm-up."""
    times = []
    for _ in range(reps + 1):
        started = time.perf_counter()
        step()
        times.append(time.perf_counter() - started)
    return statistics.median(times[1:])


def layout_speedup(build, shape, layout, reps=3):
    seconds = []
    for memory_format in (torch.contiguous_format, layout):
        module = build().to(memory_format=memory_format)
        x = torch.rand(shape).to(memory_format=memory_format).requires_grad_(True)
        seconds.append(timed(lambda: module(x).mean().backward(), reps))
    return seconds[0] / seconds[1]


def conv3d_depth_unfolded(x, weight):
    n, c, d, h, w = x.shape
    o, k = weight.shape[0], weight.shape[2]
    padded = F.pad(x, (0, 0, 0, 0, k // 2, k // 2))
    columns = torch.stack([padded.narrow(2, i, d) for i in range(k)], 2)
    columns = columns.permute(0, 3, 1, 2, 4, 5).reshape(n * d, c * k, h, w)
    y = F.conv2d(columns, weight.reshape(o, c * k, k, k), padding=k // 2)
    return y.view(n, d, o, h, w).permute(0, 2, 1, 3, 4).contiguous()


def conv_norm_relu(conv, norm):
    return [conv, norm, nn.ReLU()]


def decoder_block():
    return nn.Sequential(
        nn.Upsample(scale_factor=2),
        *conv_norm_relu(nn.Conv2d(130, 64, 3, padding=1), nn.BatchNorm2d(64)),
        *conv_norm_relu(nn.Conv2d(64, 64, 3, padding=1), nn.BatchNorm2d(64)),
    )


def v2v_front():
    return nn.Sequential(
        *conv_norm_relu(nn.Conv3d(32, 16, 7, padding=3), nn.BatchNorm3d(16)),
        *conv_norm_relu(nn.Conv3d(16, 32, 3, padding=1), nn.BatchNorm3d(32)),
        nn.Conv3d(32, 32, 3, padding=1),
    )


def residual_body(in_channels, out_channels):
    return lambda: nn.Sequential(
        *conv_norm_relu(nn.Conv3d(in_channels, out_channels, 3, padding=1), nn.BatchNorm3d(out_channels)),
        nn.Conv3d(out_channels, out_channels, 3, padding=1),
        nn.BatchNorm3d(out_channels),
    )


def main():
    torch.set_num_threads(2)
    torch.manual_seed(0)
    resnet = lambda: nn.Sequential(*list(torchvision.models.resnet50().children())[:-2])
    cases = [
        ("ResNet-50, 8 images of 256 px", resnet, (8, 3, 256, 256), torch.channels_last, 3),
        ("VGG16 features, 4 images of 256 px", lambda: torchvision.models.vgg16().features,
         (4, 3, 256, 256), torch.channels_last, 3),
        ("last decoder block, 4 x 130 x 128^2 -> 256^2", decoder_block, (4, 130, 128, 128),
         torch.channels_last, 3),
        ("V2V front (7^3, two 3^3), 2 x 32 x 64^3", v2v_front, (2, 32, 64, 64, 64),
         torch.channels_last_3d, 2),
    ] + [
        (f"V2V residual body (two 3^3), {n} x {c} -> {o} at {side}^3", residual_body(c, o),
         (n, c, side, side, side), torch.channels_last_3d, 3)
        for n, c, o, side in [(2, 16, 32, 64), (2, 32, 32, 64), (4, 32, 32, 32)]
    ]
    for name, build, shape, layout, reps in cases:
        print(f"channels-last, {name}: {layout_speedup(build, shape, layout, reps):.2f}x", flush=True)
    for n, c, o, side in [(4, 32, 32, 32), (2, 16, 32, 64), (2, 32, 32, 64), (4, 64, 64, 16)]:
        x = torch.rand(n, c, side, side, side, requires_grad=True)
        weight = (torch.randn(o, c, 3, 3, 3) * 0.01).requires_grad_(True)
        native = timed(lambda: F.conv3d(x, weight, padding=1).mean().backward())
        unfolded = timed(lambda: conv3d_depth_unfolded(x, weight).mean().backward())
        print(f"depth-unfolded 3^3, {c} -> {o} at {side}^3 x {n}: {native / unfolded:.2f}x", flush=True)


if __name__ == "__main__":
    main()
