//! The `paper` preset builds the authors' network layer for layer: the multiply-adds each
//! part runs, counted, equal a count written out from the authors' layer list
//! (`model/resnet_updated.py`, `globalNet.py`, `v2v.py`, the `Decoder` of
//! `unsupervised_model_seg_vol_edge_tree.py`); its initialization is theirs; the VGG16
//! encoder starts from the ImageNet weights, with its frozen blocks out of the optimizer; the
//! heatmaps follow the pixel-centre convention.

use model::flops;
use model::network::decoder::Decoder;
use model::network::encoder::Encoder;
use model::network::head::{shift_maps, GeometryHead, HeadOptions};
use model::network::v2v::V2v;
use model::network::Bkind3d;
use model::vgg16::Vgg16;
use preset::loss::tap_index;
use preset::model::{EncoderConfig, ModelConfig};
use preset::Preset;
use tch::nn::{self, Init};
use tch::{Device, Kind, Tensor};

/// The multiply-add counter is global: the tests of this file run one at a time.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

fn paper() -> ModelConfig {
    Preset::resolve("paper", None, &[]).unwrap().model
}

/// Multiply-adds of `f`'s forward pass (no autograd).
fn counted(f: impl FnOnce() -> Tensor) -> u64 {
    flops::count(|| tch::no_grad(f)).1
}

fn conv(a: u64, b: u64, k: u64, side: u64, dims: u32) -> u64 {
    a * b * k.pow(dims) * side.pow(dims)
}

/// torchvision ResNet-50 v1.5 (stride in the 3x3) on an `s` x `s` image.
fn resnet50_macs(s: u64) -> u64 {
    let mut total = conv(3, 64, 7, s / 2, 2);
    let (mut h, mut c) = (s / 4, 64);
    for (planes, blocks, stride) in [(64, 3, 1), (128, 4, 2), (256, 6, 2), (512, 3, 2)] {
        for b in 0..blocks {
            let out = if b == 0 { h / stride } else { h };
            total += conv(c, planes, 1, h, 2) + conv(planes, planes, 3, out, 2);
            total += conv(planes, 4 * planes, 1, out, 2);
            if b == 0 {
                total += conv(c, 4 * planes, 1, out, 2);
            }
            c = 4 * planes;
            h = out;
        }
    }
    total
}

/// The authors' GlobalNet on the ResNet pyramid of an `s` image, C maps, without the
/// padding of its last 1x1 convolution.
fn globalnet_macs(s: u64, channels: u64) -> u64 {
    let levels = [(2048, s / 32), (1024, s / 16), (512, s / 8), (256, s / 4)];
    let laterals: u64 = levels.iter().map(|&(c, h)| conv(c, 256, 1, h, 2)).sum();
    let upsamples: u64 = levels[1..]
        .iter()
        .map(|&(_, h)| conv(256, 256, 1, h, 2))
        .sum();
    laterals + upsamples + conv(256, 256, 1, s / 4, 2) + conv(256, channels, 1, s / 4, 2)
}

/// The authors' `V2VModel(32, J)` on a `b`^3 volume.
fn v2v_macs(b: u64, j: u64) -> u64 {
    let res = |a: u64, c: u64, side: u64| {
        conv(a, c, 3, side, 3)
            + conv(c, c, 3, side, 3)
            + if a == c { 0 } else { conv(a, c, 1, side, 3) }
    };
    let up = |a: u64, c: u64, coarse: u64| a * c * 8 * coarse.pow(3);
    let front = conv(32, 16, 7, b, 3) + res(16, 32, b) + 2 * res(32, 32, b);
    let encoder = res(32, 32, b)
        + res(32, 64, b / 2)
        + res(64, 64, b / 2)
        + res(64, 128, b / 4)
        + res(128, 128, b / 4)
        + res(128, 128, b / 8)
        + res(128, 128, b / 8)
        + res(128, 128, b / 16)
        + res(128, 128, b / 16)
        + res(128, 128, b / 32);
    let middle = 2 * res(128, 128, b / 32);
    let decoder = up(128, 128, b / 32)
        + res(128, 128, b / 16)
        + up(128, 128, b / 16)
        + res(128, 128, b / 8)
        + up(128, 128, b / 8)
        + res(128, 128, b / 4)
        + up(128, 64, b / 4)
        + res(64, 64, b / 2)
        + up(64, 32, b / 2);
    let back = res(32, 32, b) + 2 * conv(32, 32, 1, b, 3) + conv(32, j, 1, b, 3);
    front + encoder + middle + decoder + back
}

/// The authors' decoder on an `s` image: per block concatenate 2 drawing channels, upsample,
/// two 3x3 convolutions; then a 1x1 convolution (to 1 channel, theirs 3).
fn decoder_macs(s: u64) -> u64 {
    let mut total = 0;
    let mut c = 2048;
    let mut h = s / 32;
    for w in [1024, 512, 256, 128, 64] {
        h *= 2;
        total += conv(c + 2, w, 3, h, 2) + conv(w, w, 3, h, 2);
        c = w;
    }
    total + conv(64, 1, 1, s, 2)
}

#[test]
fn paper_parts_run_the_authors_multiply_adds() {
    let _serial = serial();
    let config = paper();
    let vs = nn::VarStore::new(Device::Cpu);
    let root = vs.root();
    let s = 64;
    let encoder = Encoder::new(&(&root / "encoder"), &config.encoder).unwrap();
    let images = Tensor::rand([1, 3, s, s], (Kind::Float, Device::Cpu));
    let pyramid = tch::no_grad(|| encoder.forward_t(&images, false));
    assert_eq!(
        counted(|| encoder.forward_t(&images, false).remove(0)),
        resnet50_macs(s as u64)
    );
    let head = GeometryHead::new(
        &(&root / "head"),
        encoder.widths(),
        config.head_width,
        config.heatmap_channels,
        HeadOptions {
            kind: config.head,
            init: Init::Const(0.0),
            stride4_centre: encoder.stride4_centre(),
        },
    );
    let maps = tch::no_grad(|| head.forward_t(&pyramid, false));
    assert_eq!(maps.size(), [1, 32, s / 4, s / 4]);
    assert_eq!(
        counted(|| head.forward_t(&pyramid, false)),
        globalnet_macs(s as u64, 32)
    );
    let b = 32;
    let v2v = V2v::new(&(&root / "v2v"), &config.v2v, 32, 15, config.conv_init);
    let volume = Tensor::rand([1, 32, b, b, b], (Kind::Float, Device::Cpu));
    assert_eq!(
        counted(|| v2v.forward_t(&volume, false)),
        v2v_macs(b as u64, 15)
    );
    let decoder = Decoder::new(
        &(&root / "decoder"),
        2048,
        2,
        &config.decoder_widths,
        &config.decoder,
        Init::Const(0.0),
    );
    let features = Tensor::rand([1, 2048, s / 32, s / 32], (Kind::Float, Device::Cpu));
    let drawings: Vec<Tensor> = (0..5)
        .map(|i| {
            Tensor::rand(
                [1, 2, (s / 32) << i, (s / 32) << i],
                (Kind::Float, Device::Cpu),
            )
        })
        .collect();
    let out = tch::no_grad(|| decoder.forward_t(&features, &drawings, false));
    assert_eq!(out.size(), [1, 1, s, s]);
    assert_eq!(
        counted(|| decoder.forward_t(&features, &drawings, false)),
        decoder_macs(s as u64)
    );
    // At the paper's 256 px: 36.4 GMAC per view (the audit's figure for the authors' 3-channel
    // output is 36.40; one channel saves 9 MMAC), 148.1 GMAC per 64^3 volume.
    assert_eq!(decoder_macs(256) / 10_000_000, 3638);
    assert_eq!(v2v_macs(64, 15) / 10_000_000, 14811);
}

#[test]
fn the_presets_start_batch_norms_at_one_and_the_paper_init_is_the_authors() {
    let _serial = serial();
    for name in ["paper", "fast", "cpu-small", "cpu-small-vgg"] {
        let config = Preset::resolve(name, None, &[]).unwrap().model;
        tch::manual_seed(3);
        let vs = nn::VarStore::new(Device::Cpu);
        let _net = Bkind3d::new(&vs.root(), &config);
        let variables = vs.variables();
        let mut norms = 0;
        for (key, value) in &variables {
            let is_norm = key.contains("bn.") || key.contains("up_bn.");
            if is_norm && key.ends_with(".weight") {
                assert!(value.eq(1.0).all().int64_value(&[]) == 1, "{name} {key}");
                norms += 1;
            }
            if is_norm && key.ends_with(".bias") {
                assert!(value.eq(0.0).all().int64_value(&[]) == 1, "{name} {key}");
            }
        }
        assert!(norms > 10, "{name}: {norms} batch norms");
        if name == "paper" {
            let raw = &variables["edges.raw"];
            assert_eq!(raw.size(), [105]);
            let std = raw.std(true).double_value(&[]);
            let inactive = raw.le(0.0).sum(Kind::Int64).int64_value(&[]);
            assert!(
                (0.7..1.3).contains(&std),
                "N(0, 1) raw edge weights: std {std}"
            );
            assert!(
                (25..80).contains(&inactive),
                "{inactive} of 105 start inactive"
            );
            let head = &variables["head.smooth.conv.weight"];
            let std = head.std(true).double_value(&[]);
            assert!((0.009..0.011).contains(&std), "head conv std {std}");
            // Xavier-normal: the 7^3 front layer 32 -> 16 has std sqrt(2 / (48 * 343)).
            let front = &variables["v2v.front.conv.weight"];
            let want = (2.0f64 / (48.0 * 343.0)).sqrt();
            let std = front.std(true).double_value(&[]);
            assert!(
                (std / want - 1.0).abs() < 0.05,
                "V2V front std {std} vs {want}"
            );
        }
    }
}

#[test]
fn vgg16_encoder_starts_from_the_imagenet_weights_with_frozen_blocks_out_of_training() {
    let _serial = serial();
    let vs = nn::VarStore::new(Device::Cpu);
    let config = EncoderConfig::Vgg16 { frozen_blocks: 2 };
    let encoder = Encoder::new(&vs.root(), &config).unwrap();
    assert_eq!(encoder.widths(), [256, 512, 512, 512]);
    assert_eq!(encoder.stride4_centre(), 1.5);
    let images = Tensor::rand([2, 3, 64, 64], (Kind::Float, Device::Cpu));
    let pyramid = encoder.forward_t(&images, true);
    let sizes: Vec<Vec<i64>> = pyramid.iter().map(Tensor::size).collect();
    assert_eq!(
        sizes,
        [
            vec![2, 256, 16, 16],
            vec![2, 512, 8, 8],
            vec![2, 512, 4, 4],
            vec![2, 512, 2, 2]
        ]
    );
    // The same features as the perceptual loss's frozen copy.
    let vgg = Vgg16::load(Device::Cpu).unwrap();
    let taps: Vec<usize> = ["relu3_3", "relu4_3", "relu5_3"]
        .iter()
        .map(|t| tap_index(t).unwrap())
        .collect();
    let reference = tch::no_grad(|| vgg.features(&images, &taps));
    for (ours, theirs) in pyramid.iter().zip(&reference) {
        assert!(ours.allclose(theirs, 1e-4, 1e-5, false));
    }
    // Blocks 1-2 (4 convolutions) are frozen, blocks 3-5 (9) train.
    let trainable = vs.trainable_variables().len();
    assert_eq!(trainable, 2 * 9);
    assert_eq!(vs.variables().len(), 2 * 13);
    pyramid[3].sum(Kind::Float).backward();
    let variables = vs.variables();
    assert!(!variables["conv2_2.weight"].grad().defined());
    let grad = variables["conv3_1.weight"].grad();
    assert!(grad.abs().sum(Kind::Float).double_value(&[]) > 0.0);
}

#[test]
fn heatmaps_are_resampled_to_the_pixel_centre_convention() {
    let _serial = serial();
    // Encoders centred on 4 i (ResNet, the small CNN) are moved by 1.5 / 4 heatmap pixels.
    let ramp = Tensor::arange(6, (Kind::Double, Device::Cpu)).view([1, 1, 1, 6]);
    let ramp = ramp.expand([1, 1, 6, 6], false) * 2.0;
    let shifted = shift_maps(&ramp, 0.375);
    for i in 0..5 {
        let want = 2.0 * (i as f64 + 0.375);
        assert!((shifted.double_value(&[0, 0, 2, i]) - want).abs() < 1e-12);
    }
    assert_eq!(shifted.double_value(&[0, 0, 2, 5]), 10.0, "edge repeated");
    assert!(shift_maps(&ramp, 0.0).equal(&ramp));
}
