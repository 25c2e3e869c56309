"""Times the authors' BKinD-3D training step and inference on the CPU, as `bkind3d bench` does ours.

Run by tools/authors_bench.sh (which makes the Python environment); not part of the build.
It imports the authors' code from a checkout given on the command line (their repository,
neuroethology/BKinD-3D) and runs it unchanged, with three adaptations for a machine without
CUDA, all outside their files: `.cuda()` and `torch.cuda.FloatTensor` map to the CPU, and the
ImageNet weights are not downloaded (random weights, as in our bench; timing does not depend
on the values). The step is their train(): forward of `Model` on every view, `update_loss_4`
(their perceptual loss on VGG19 with its scales, separation and length losses), backward,
gradient clipping of the network at 10, and their two SGD optimizers. Inference is their
evaluation/get_model_kpts.py path: the whole forward under no_grad at their batch size.

Prints one JSON line: seconds per step (median after one warm-up step), CPU seconds per step,
peak resident memory while training, FLOP per step counted by torch's FlopCounterMode
(convolutions and matrix products, forward and backward; and convolutions alone, as our
bench counts), achieved GFLOP/s, and inference seconds per frame set.
"""

import argparse
import gc
import json
import math
import os
import resource
import statistics
import sys
import time


def parse_args():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--authors", required=True, help="checkout of neuroethology/BKinD-3D")
    parser.add_argument("--size", type=int, default=256, help="input size in pixels")
    parser.add_argument("--volume", type=int, default=64, help="voxels per cube side")
    parser.add_argument("--joints", type=int, default=15)
    parser.add_argument("--v2v", type=int, default=32, help="v2v_features (C)")
    parser.add_argument("--cube", type=float, default=500.0, help="cube side (mm)")
    parser.add_argument("--views", type=int, default=4)
    parser.add_argument("--batch", type=int, default=1)
    parser.add_argument("--steps", type=int, default=2, help="timed steps after one warm-up")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument(
        "--profile", action="store_true", help="also print the top operators of one step to stderr"
    )
    return parser.parse_args()


def run_on_cpu(torch):
    """Makes the authors' CUDA calls act on the CPU (their code calls .cuda() unconditionally)."""
    torch.Tensor.cuda = lambda self, *args, **kwargs: self
    torch.nn.Module.cuda = lambda self, *args, **kwargs: self
    torch.cuda.FloatTensor = lambda *size: torch.empty(*size)


def load_file(path):
    """Imports one of the authors' files alone (their utils package imports matplotlib)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location(os.path.basename(path)[:-3], path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def ring_cameras(torch, views, size):
    """The cameras of `bkind3d bench`'s ring: radius 900, 600 up, looking at the origin,
    a 60-degree view (focal 110 at 128 px), scaled to `size` pixels."""
    intrinsics, extrinsics = [], []
    scale = size / 128.0
    for i in range(views):
        angle = i * 2.0 * math.pi / views
        eye = torch.tensor([900.0 * math.cos(angle), 900.0 * math.sin(angle), 600.0])
        forward = -eye / eye.norm()
        right = torch.linalg.cross(forward, torch.tensor([0.0, 0.0, 1.0]))
        right = right / right.norm()
        down = torch.linalg.cross(forward, right)
        rotation = torch.stack([right, down, forward])
        extrinsic = torch.eye(4)
        extrinsic[:3, :3] = rotation
        extrinsic[:3, 3] = -rotation @ eye
        extrinsics.append(extrinsic)
        centre = (63.5 + 0.5) * scale - 0.5
        intrinsics.append(
            torch.tensor([[110.0 * scale, 0.0, centre], [0.0, 110.0 * scale, centre], [0.0, 0.0, 1.0]])
        )
    return torch.stack(intrinsics), torch.stack(extrinsics)


def flops(counter):
    """All FLOP that `counter` saw, and those of convolutions alone (what `bkind3d bench` counts)."""
    totals = counter.get_flop_counts().get("Global", {})
    conv = sum(count for op, count in totals.items() if "convolution" in str(op))
    return counter.get_total_flops(), conv


def peak_rss_mib():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def cpu_seconds():
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def main():
    args = parse_args()
    import torch
    from torch.utils.flop_counter import FlopCounterMode

    torch.set_num_threads(args.threads)
    run_on_cpu(torch)
    sys.path.insert(0, os.path.abspath(args.authors))
    import model.resnet_updated as resnet_updated
    import model.vggforLoss as vgg_for_loss

    no_download = lambda build: lambda pretrained=False, **kwargs: build(False, **kwargs)
    resnet_updated.resnetbank50all = no_download(resnet_updated.resnetbank50all)
    vgg_for_loss.vgg19 = no_download(vgg_for_loss.vgg19)
    import model.unsupervised_model_seg_vol_edge_tree as authors_model
    from loss.compute_loss import computeLoss
    Camera = load_file(os.path.join(args.authors, "utils", "triangulation.py")).Camera

    torch.manual_seed(0)
    config = argparse.Namespace(
        gpu=None, nkpts=args.joints, perc_weight=[100.0, 1.6, 2.3, 1.8, 2.8, 100.0]
    )
    net = authors_model.Model(
        args.joints,
        output_shape=(args.size // 4, args.size // 4),
        volume_size=args.volume,
        cuboid_side=args.cube,
        v2v_features=args.v2v,
    )
    loss_module = computeLoss(config)
    lr, momentum, weight_decay = 0.001, 0.9, 0.0001
    optimizer = torch.optim.SGD(net.parameters(), lr, momentum=momentum, weight_decay=weight_decay)
    edges = args.joints * (args.joints - 1) // 2
    edge_weights = torch.randn(edges, requires_grad=True)
    edge_optimizer = torch.optim.SGD(
        [edge_weights], lr * 512, momentum=momentum, weight_decay=weight_decay
    )
    running_average = torch.zeros(edges)

    intrinsics, extrinsics = ring_cameras(torch, args.views, args.size)
    items = {
        "calib_intrinsics": intrinsics.expand(args.batch, -1, -1, -1).contiguous(),
        "calib_extrinsics": extrinsics.expand(args.batch, -1, -1, -1).contiguous(),
        "calib_distortions": torch.zeros(args.batch, args.views, 5),
    }

    def cameras():
        return [
            [
                Camera(
                    items["calib_extrinsics"][b, v, :3, :3],
                    items["calib_extrinsics"][b, v, :3, 3],
                    items["calib_intrinsics"][b, v],
                    items["calib_distortions"][b, v],
                )
                for b in range(args.batch)
            ]
            for v in range(args.views)
        ]

    frames = lambda: [torch.rand(args.batch, 3, args.size, args.size) for _ in range(args.views)]
    inputs, tr_inputs = frames(), frames()
    loss_mask = torch.ones(args.batch, 1, args.size, args.size)

    def train_step():
        nonlocal running_average
        output = net(inputs, tr_inputs, edge_weights, cameras(), items)
        ori_loss, length_loss, _, running_average = loss_module.update_loss_4(
            inputs, tr_inputs, running_average, output["samples"], loss_mask, output, 0, args.joints
        )
        loss = ori_loss + length_loss / 1000000
        optimizer.zero_grad()
        edge_optimizer.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(net.parameters(), 10.0)
        optimizer.step()
        edge_optimizer.step()
        gc.collect()

    net.train()
    devnull = open(os.devnull, "w")
    stdout, sys.stdout = sys.stdout, devnull  # update_loss_4 prints its losses
    counter = FlopCounterMode(display=False)
    with counter:
        train_step()
    step_flop, step_conv_flop = flops(counter)
    wall, cpu = [], []
    for _ in range(args.steps):
        started, cpu_started = time.perf_counter(), cpu_seconds()
        train_step()
        wall.append(time.perf_counter() - started)
        cpu.append(cpu_seconds() - cpu_started)
    peak = peak_rss_mib()
    if args.profile:
        with torch.profiler.profile() as profiler:
            train_step()
        table = profiler.key_averages().table(sort_by="self_cpu_time_total", row_limit=15)
        print(table, file=sys.stderr)

    net.eval()
    inference = []
    with torch.no_grad():
        counter = FlopCounterMode(display=False)
        with counter:
            net(inputs, tr_inputs, edge_weights, cameras(), items)
        inference_flop, _ = flops(counter)
        for _ in range(args.steps):
            started = time.perf_counter()
            net(inputs, tr_inputs, edge_weights, cameras(), items)
            inference.append(time.perf_counter() - started)
    sys.stdout = stdout
    step_seconds = statistics.median(wall)
    inference_seconds = statistics.median(inference)
    print(
        json.dumps(
            {
                "code": "authors",
                "size": args.size,
                "volume": args.volume,
                "joints": args.joints,
                "views": args.views,
                "batch": args.batch,
                "threads": torch.get_num_threads(),
                "step_seconds": step_seconds,
                "step_seconds_all": wall,
                "step_cpu_seconds": statistics.median(cpu),
                "peak_resident_mib": peak,
                "step_gflop": step_flop / 1e9,
                "step_gflops": step_flop / 1e9 / step_seconds,
                "step_conv_gflop": step_conv_flop / 1e9,
                "step_conv_gflops": step_conv_flop / 1e9 / step_seconds,
                "inference_seconds_per_frame_set": inference_seconds / args.batch,
                "inference_gflop_per_frame_set": inference_flop / 1e9 / args.batch,
            }
        )
    )


if __name__ == "__main__":
    main()
