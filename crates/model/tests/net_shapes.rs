//! The whole network and losses at a tiny size: output shapes, gradients reaching every
//! trainable part but not VGG, the edge weights in their own "edges" path, the length state;
//! the converted VGG16 against the numpy fixture; the edge renderer's memory.

use model::bench::ring_rig;
use model::loss::forward::ForwardAverages;
use model::loss::{LossState, Losses};
use model::network::{Bkind3d, FramePair};
use model::vgg16::Vgg16;
use model::volume::cameras::CameraTensors;
use model::volume::edges::edge_maps;
use preset::loss::tap_index;
use preset::loss::{LossConfig, PerceptualScaling, SilhouetteRegion, VggInput};
use preset::model::{
    AbsentViews, BatchNormScale, Bottleneck, ConvInit, CubeMode, DecoderLayout, EdgeInit,
    EncoderConfig, HeadKind, Lifting, ModelConfig, V2vConfig,
};
use std::sync::{Mutex, MutexGuard};
use tch::{nn, Device, Kind, Tensor};

/// libtorch's random generator is one for the process: the tests here, which seed it or draw
/// from it, take this lock so that a test running beside them cannot change their numbers.
fn serial_rng() -> MutexGuard<'static, ()> {
    static RNG: Mutex<()> = Mutex::new(());
    RNG.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

fn config(bottleneck: Bottleneck) -> ModelConfig {
    ModelConfig {
        cube: CubeMode::Room,
        input_size: 64,
        encoder: EncoderConfig::Small {
            widths: vec![8, 8, 16, 16],
            blocks: vec![1, 1, 1, 1],
        },
        recompute_encoder: false,
        head: HeadKind::Fpn,
        head_width: 8,
        heatmap_channels: 4,
        volume_side: 8,
        keypoints: 4,
        v2v: V2vConfig {
            front_kernel: 3,
            front_width: None,
            front_blocks: 1,
            widths: vec![4, 8],
            middle_blocks: 1,
            back_layers: 1,
            recompute: false,
        },
        softargmax_multiplier: 1.0,
        bottleneck,
        lifting: Lifting::Volume,
        absent_views: AbsentViews::LeaveOut,
        edge_variances: vec![0.1, 0.1, 0.01, 0.01, 0.001],
        decoder_widths: vec![16, 16, 8, 8, 4],
        decoder: DecoderLayout::default(),
        edge_init: EdgeInit::Constant(1.0),
        conv_init: ConvInit::Kaiming,
        batch_norm_scale: BatchNormScale::One,
    }
}

fn loss_config() -> LossConfig {
    LossConfig {
        perceptual_layers: vec!["relu1_2".into(), "relu2_2".into()],
        vgg_input: VggInput::Imagenet,
        perceptual_weights: vec![1.0, 0.5],
        pixel_weight: 1.0,
        perceptual_scaling: PerceptualScaling::Fixed,
        w_sep: 1.0,
        sigma_sep: 0.08,
        w_len: 1.0,
        w_silhouette: 0.0,
        w_forward: 0.0,
        forward_share: 1.0,
        silhouette_region: SilhouetteRegion::All,
        length_momentum: 0.99,
        ssim_window: 11,
        ssim_sigma: 1.5,
        blur_sigma: 1.0,
        w_projrecon: 1.0,
        w_reproj: 1.0,
        w_consistency: 1.0,
    }
}

fn cams(views: usize) -> CameraTensors {
    let rig = ring_rig(views, 3.0).unwrap();
    CameraTensors::from_rig(&rig, 64, [0.0; 3], 2.0, Device::Cpu).unwrap()
}

/// The training batch of frames `t`, `tk` seen by `cams`.
fn pair<'a>(t: &'a Tensor, tk: &'a Tensor, cams: &'a CameraTensors) -> FramePair<'a> {
    FramePair {
        t,
        tk,
        cams_t: cams,
        cams_tk: cams,
    }
}

#[test]
fn forward_train_shapes_and_gradients() {
    let _rng = serial_rng();
    for bottleneck in [Bottleneck::Edge, Bottleneck::Point] {
        let config = config(bottleneck);
        config.validate().unwrap();
        tch::manual_seed(0);
        let vs = nn::VarStore::new(Device::Cpu);
        let net = Bkind3d::new(&vs.root(), &config);
        let cams = cams(3);
        let frames_t = Tensor::rand([2, 3, 3, 64, 64], (Kind::Float, Device::Cpu));
        let frames_tk = Tensor::rand([2, 3, 3, 64, 64], (Kind::Float, Device::Cpu));
        net.check_frames(&frames_t, &cams).unwrap();
        assert!(net.check_frames(&frames_t.narrow(1, 0, 2), &cams).is_err());
        let out = net
            .forward_train(&pair(&frames_t, &frames_tk, &cams))
            .unwrap();
        assert_eq!(out.reconstruction.size(), [2, 3, 1, 64, 64]);
        assert_eq!(out.t.keypoints.size(), [2, 4, 3]);
        assert_eq!(out.tk.normalized.size(), [2, 4, 3]);
        assert_eq!(out.t.keypoints_2d.size(), [2, 3, 4, 2]);
        assert_eq!(out.t.confidence.size(), [2, 4]);
        let pairs = match bottleneck {
            Bottleneck::Edge => 6,
            Bottleneck::Point => 0,
        };
        assert_eq!(out.edge_weights.size(), [pairs as i64]);
        assert_eq!(net.edge_pairs().len(), pairs);
        assert_eq!(config.pairs(), pairs);
        if bottleneck == Bottleneck::Point {
            assert_eq!(net.keep_every_keypoint_drawn(1.0), 0, "no edge to raise");
        }
        let inside = out.t.normalized.abs().le(1.0).all().int64_value(&[]);
        assert_eq!(inside, 1, "soft-argmax leaves the cube");

        let losses = Losses::new(&loss_config(), Device::Cpu).unwrap();
        let mut state = LossState::new(pairs, 4);
        let terms = losses.compute(&out, &frames_t, &frames_tk, None, true, 1.0, &mut state);
        assert!(
            state.lengths.seen.iter().all(|&s| s),
            "every pair starts active"
        );
        if bottleneck == Bottleneck::Point {
            // A second step: with edges its length term would now measure every pair.
            let again = losses.compute(&out, &frames_t, &frames_tk, None, true, 1.0, &mut state);
            assert_eq!(
                again.length.double_value(&[]),
                0.0,
                "points have no length term"
            );
        }
        for value in [
            &terms.total,
            &terms.perceptual,
            &terms.pixel,
            &terms.separation,
        ] {
            assert!(value.double_value(&[]).is_finite() && value.double_value(&[]) > 0.0);
        }
        // The first step sets the averages, so the length term is zero there.
        assert_eq!(terms.length.double_value(&[]), 0.0);
        terms.total.backward();
        let variables = vs.variables();
        let edges = &variables["edges.raw"];
        let encoder = &variables["encoder.stem.conv.weight"];
        assert!(encoder.grad().abs().sum(Kind::Float).double_value(&[]) > 0.0);
        let edge_grad = edges.grad();
        assert_eq!(edge_grad.defined(), bottleneck == Bottleneck::Edge);
        assert!(variables.keys().filter(|k| k.starts_with("edges")).count() == 1);
    }
}

#[test]
fn the_baselines_lift_each_view_s_detections() {
    let _rng = serial_rng();
    let cases = [
        (Lifting::Triangulation, Bottleneck::Edge),
        (Lifting::Triangulation, Bottleneck::Point),
        (Lifting::Depth, Bottleneck::Edge),
        (Lifting::Depth, Bottleneck::Point),
    ];
    for (lifting, bottleneck) in cases {
        let depth = lifting == Lifting::Depth;
        let config = ModelConfig {
            lifting,
            heatmap_channels: if depth { 5 } else { 4 },
            ..config(bottleneck)
        };
        config.validate().unwrap();
        let wrong_maps = ModelConfig {
            heatmap_channels: 3,
            ..config.clone()
        };
        assert!(wrong_maps.validate().is_err(), "one heatmap per keypoint");
        tch::manual_seed(0);
        let vs = nn::VarStore::new(Device::Cpu);
        let net = Bkind3d::new(&vs.root(), &config);
        assert!(
            vs.variables().keys().all(|k| !k.starts_with("v2v")),
            "no V2V is built"
        );
        let cams = cams(3);
        let frames_t = Tensor::rand([2, 3, 3, 64, 64], (Kind::Float, Device::Cpu));
        let frames_tk = Tensor::rand([2, 3, 3, 64, 64], (Kind::Float, Device::Cpu));
        if !depth {
            let rig = ring_rig(1, 3.0).unwrap();
            let one_view = CameraTensors::from_rig(&rig, 64, [0.0; 3], 2.0, Device::Cpu).unwrap();
            let refused = net.check_frames(&frames_t.narrow(1, 0, 1), &one_view);
            assert!(refused.unwrap_err().to_string().contains("at least 2"));
        }
        let out = net
            .forward_train(&pair(&frames_t, &frames_tk, &cams))
            .unwrap();
        assert_eq!(out.reconstruction.size(), [2, 3, 1, 64, 64]);
        assert_eq!(out.detected_reconstruction.is_some(), !depth);
        assert_eq!(out.t.keypoints.size(), [2, 4, 3]);
        let detected = out.t.detected.as_ref().expect("per-view detections");
        assert_eq!(detected.size(), [2, 3, 4, 2]);
        assert_eq!(
            detected.abs().le(1.0).all().int64_value(&[]),
            1,
            "inside the image"
        );
        assert_eq!(out.tk.confidence.size(), [2, 4]);
        match &out.t.per_view {
            Some(per_view) => assert_eq!(per_view.size(), [2, 3, 4, 3]),
            None => assert!(!depth, "the depth lifting's views each give 3D keypoints"),
        }

        let losses = Losses::new(&loss_config(), Device::Cpu).unwrap();
        let mut state = LossState::new(config.pairs(), 4);
        let off = losses.compute(&out, &frames_t, &frames_tk, None, false, 1.0, &mut state);
        let terms = losses.compute(&out, &frames_t, &frames_tk, None, true, 1.0, &mut state);
        let value = |t: &Tensor| t.double_value(&[]);
        assert_eq!(value(&terms.projected_recon) > 0.0, !depth);
        assert_eq!(value(&terms.reprojection) > 0.0, !depth);
        assert_eq!(value(&terms.consistency) > 0.0, depth);
        assert_eq!(
            value(&off.total),
            value(&off.recon),
            "before the curriculum: recon only"
        );
        let on = value(&terms.recon)
            + value(&terms.separation)
            + value(&terms.length)
            + value(&terms.projected_recon)
            + value(&terms.reprojection)
            + value(&terms.consistency);
        let total = value(&terms.total);
        assert!((total - on).abs() < 1e-4 * on, "{total} against {on}");
        net.backward(&out, &terms.total);
        let variables = vs.variables();
        let head: f64 = variables
            .iter()
            .filter(|(k, v)| k.starts_with("head") && v.requires_grad())
            .map(|(_, v)| v.grad().abs().sum(Kind::Float).double_value(&[]))
            .sum();
        assert!(head > 0.0, "the head learns through the detections");
    }
}

/// `[N, V]` values of a tensor.
fn values(t: &Tensor) -> Vec<f64> {
    Vec::<f64>::try_from(t.view([-1]).to_kind(Kind::Double)).unwrap()
}

#[test]
fn a_blank_view_is_left_out_of_its_frame_set_in_every_lifting() {
    let _rng = serial_rng();
    for lifting in [Lifting::Volume, Lifting::Triangulation, Lifting::Depth] {
        let config = ModelConfig {
            lifting,
            heatmap_channels: if lifting == Lifting::Depth { 5 } else { 4 },
            ..config(Bottleneck::Edge)
        };
        tch::manual_seed(0);
        let vs = nn::VarStore::new(Device::Cpu);
        let net = Bkind3d::new(&vs.root(), &config);
        let cams = cams(3);
        let frames = Tensor::rand([2, 3, 3, 64, 64], (Kind::Float, Device::Cpu));
        let whole = net.keypoints(&frames, &cams, false);
        assert!(
            whole.present.is_none(),
            "{lifting:?}: every view carries the subject"
        );
        // The same frame set with view 1 of the first blank, black or grey: its keypoints do
        // not depend on what the blank view shows, and differ from those with the view.
        let blank = |grey: f64| {
            let blanked = frames.copy();
            let _ = blanked.get(0).get(1).fill_(grey);
            net.keypoints(&blanked, &cams, false)
        };
        let (black, grey) = (blank(0.0), blank(0.6));
        assert!(
            black.keypoints.equal(&grey.keypoints),
            "{lifting:?}: the blank view's picture reaches the keypoints"
        );
        let moved = (black.keypoints.get(0) - whole.keypoints.get(0))
            .abs()
            .max()
            .double_value(&[]);
        assert!(moved > 0.0, "{lifting:?}: the view made no difference");
        let present = black.present.as_ref().expect("a view is left out");
        assert_eq!(values(present), vec![1.0, 0.0, 1.0, 1.0, 1.0, 1.0]);
        assert_eq!(
            black.drawn.get(0).get(1).any().int64_value(&[]),
            0,
            "{lifting:?}: a left-out view draws no keypoint"
        );
        // The ablation keeps every view: then the blank view's picture reaches them.
        let kept = ModelConfig {
            absent_views: AbsentViews::Keep,
            ..config.clone()
        };
        tch::manual_seed(0);
        let vs = nn::VarStore::new(Device::Cpu);
        let net = Bkind3d::new(&vs.root(), &kept);
        let keep = |grey: f64| {
            let blanked = frames.copy();
            let _ = blanked.get(0).get(1).fill_(grey);
            net.keypoints(&blanked, &cams, false)
        };
        let (black, grey) = (keep(0.0), keep(0.6));
        assert!(black.present.is_none() && !black.keypoints.equal(&grey.keypoints));
    }
}

#[test]
fn reconstruction_terms_average_over_the_views_present_at_both_times() {
    let _rng = serial_rng();
    let config = config(Bottleneck::Edge);
    tch::manual_seed(0);
    let vs = nn::VarStore::new(Device::Cpu);
    let net = Bkind3d::new(&vs.root(), &config);
    let cams = cams(3);
    let frames_t = Tensor::rand([2, 3, 3, 64, 64], (Kind::Float, Device::Cpu));
    let frames_tk = Tensor::rand([2, 3, 3, 64, 64], (Kind::Float, Device::Cpu));
    let _ = frames_t.get(0).get(2).fill_(0.0);
    let _ = frames_tk.get(1).get(0).fill_(0.0);
    let out = net
        .forward_train(&pair(&frames_t, &frames_tk, &cams))
        .unwrap();
    let config = LossConfig {
        perceptual_layers: Vec::new(),
        perceptual_weights: Vec::new(),
        ..loss_config()
    };
    let losses = Losses::new(&config, Device::Cpu).unwrap();
    let mut state = LossState::new(6, 4);
    let terms = losses.compute(&out, &frames_t, &frames_tk, None, false, 1.0, &mut state);
    let target = model::loss::ssim::frame_pair_target(&frames_t, &frames_tk, 11, 1.5, 1.0);
    let errors = values(
        &(&out.reconstruction - &target)
            .square()
            .view([2, 3, -1])
            .mean_dim(-1, false, Kind::Float),
    );
    // Views present at t and t + k: all but (0, 2) and (1, 0); the term is V times their mean.
    let kept = [0, 1, 4, 5];
    let expected = 3.0 * kept.iter().map(|&i| errors[i]).sum::<f64>() / kept.len() as f64;
    let pixel = terms.pixel.double_value(&[]);
    assert!(
        (pixel - expected).abs() < 1e-5 * expected,
        "{pixel} against {expected}"
    );
    let everything = 3.0 * errors.iter().sum::<f64>() / 6.0;
    assert!(
        (pixel - everything).abs() > 1e-4 * everything,
        "the blank views counted"
    );
}

/// Gradients of every trainable variable and every variable's value after one training
/// step's forward and backward passes (every loss on, the forward-motion loss too), by name.
fn step_state(config: &ModelConfig, blank_view: bool) -> Vec<(String, Tensor, Tensor)> {
    tch::manual_seed(0);
    let vs = nn::VarStore::new(Device::Cpu);
    let net = Bkind3d::new(&vs.root(), config);
    let cams = cams(3);
    let frames_t = Tensor::rand([2, 3, 3, 64, 64], (Kind::Float, Device::Cpu));
    if blank_view {
        // A dropped frame: the view is left out of that frame set's volume.
        let _ = frames_t.get(1).get(2).fill_(0.0);
    }
    let frames_tk = Tensor::rand([2, 3, 3, 64, 64], (Kind::Float, Device::Cpu));
    let losses = Losses::new(
        &LossConfig {
            w_forward: 1.0,
            ..loss_config()
        },
        Device::Cpu,
    )
    .unwrap();
    let mut loss_state = LossState::new(config.pairs(), config.keypoints);
    // A convention from an earlier step, so that the forward-motion loss's gradient is in the
    // compared state (it is 0 until the run has one).
    loss_state.forward = ForwardAverages {
        values: (0..config.keypoints)
            .map(|j| if j % 2 == 0 { 1.0 } else { -0.5 })
            .collect(),
        seen: true,
    };
    losses
        .backpropagate(
            &net,
            &pair(&frames_t, &frames_tk, &cams),
            None,
            true,
            1.0,
            &mut loss_state,
        )
        .unwrap();
    let mut state: Vec<(String, Tensor, Tensor)> = vs
        .variables()
        .into_iter()
        .map(|(name, t)| {
            let grad = if t.requires_grad() {
                t.grad().copy()
            } else {
                t.zeros_like()
            };
            (name, t.detach().copy(), grad)
        })
        .collect();
    state.sort_by(|a, b| a.0.cmp(&b.0));
    state
}

/// A step of `recomputed` changes the same variables by the same amounts as one that keeps
/// every activation, and reaches the V2V and the encoder (with a view of one frame set blank
/// when `blank_view`).
fn assert_same_step_as_keeping_activations(recomputed: &ModelConfig, blank_view: bool) {
    let mut kept = recomputed.clone();
    kept.v2v.recompute = false;
    kept.recompute_encoder = false;
    let (a, b) = (
        step_state(&kept, blank_view),
        step_state(recomputed, blank_view),
    );
    assert_eq!(a.len(), b.len());
    let mut v2v_gradients = 0;
    for ((name, value_a, grad_a), (_, value_b, grad_b)) in a.iter().zip(&b) {
        // Running statistics moved once, as without recomputation.
        assert!(value_a.allclose(value_b, 1e-6, 1e-7, false), "{name} value");
        // Recomputation sums in another order: agreement to 1e-4 of the tensor's largest
        // gradient (a single near-zero entry, such as a batch-norm bias, may differ more
        // than 1e-4 of itself from float rounding alone).
        let scale = grad_a.abs().max().double_value(&[]);
        let difference = (grad_a - grad_b).abs().max().double_value(&[]);
        assert!(
            difference <= 1e-4 * scale + 1e-9,
            "{name} gradient differs by {difference:e} (largest {scale:e})"
        );
        if name.starts_with("v2v.") && grad_a.abs().sum(Kind::Float).double_value(&[]) > 0.0 {
            v2v_gradients += 1;
        }
    }
    assert!(
        v2v_gradients > 10,
        "{v2v_gradients} V2V gradients are non-zero"
    );
    for encoder_variable in ["encoder.stem.conv.weight", "head.out.weight"] {
        let (_, _, grad) = b.iter().find(|(n, ..)| n == encoder_variable).unwrap();
        assert!(
            grad.abs().sum(Kind::Float).double_value(&[]) > 0.0,
            "{encoder_variable}"
        );
    }
}

#[test]
fn recomputing_v2v_in_backward_gives_the_same_gradients_and_statistics() {
    let _rng = serial_rng();
    let mut recomputed = config(Bottleneck::Edge);
    recomputed.v2v.recompute = true;
    assert_same_step_as_keeping_activations(&recomputed, false);
    assert_same_step_as_keeping_activations(&recomputed, true);
}

#[test]
fn recomputing_a_deep_v2v_piece_by_piece_gives_the_same_gradients_and_statistics() {
    let _rng = serial_rng();
    let mut recomputed = config(Bottleneck::Edge);
    // Every kind of piece: a front layer, two front blocks, a finest level with two coarser
    // levels below it, two back layers. (A 7^3 front layer runs as a 3D convolution without
    // autograd and depth-unfolded with it; that float difference alone moves this tiny
    // network's edge gradients, so the pieces' unit test covers it, on V2V alone.)
    let v2v = &mut recomputed.v2v;
    (v2v.front_width, v2v.front_blocks, v2v.back_layers) = (Some(2), 2, 2);
    v2v.widths = vec![4, 8, 8];
    v2v.recompute = true;
    assert_same_step_as_keeping_activations(&recomputed, false);
}

#[test]
fn recomputing_the_encoder_in_backward_gives_the_same_gradients_and_statistics() {
    let _rng = serial_rng();
    let mut recomputed = config(Bottleneck::Edge);
    recomputed.recompute_encoder = true;
    assert_same_step_as_keeping_activations(&recomputed, false);
}

#[test]
fn recomputing_the_encoder_and_v2v_gives_the_same_gradients_and_statistics() {
    let _rng = serial_rng();
    let mut recomputed = config(Bottleneck::Edge);
    recomputed.recompute_encoder = true;
    recomputed.v2v.recompute = true;
    assert_same_step_as_keeping_activations(&recomputed, false);
}

#[test]
fn length_loss_uses_the_previous_average_then_updates_it() {
    let _rng = serial_rng();
    let config = config(Bottleneck::Edge);
    let vs = nn::VarStore::new(Device::Cpu);
    let net = Bkind3d::new(&vs.root(), &config);
    let cams = cams(2);
    let losses = Losses::new(&loss_config(), Device::Cpu).unwrap();
    let frames = |seed| {
        tch::manual_seed(seed);
        Tensor::rand([1, 2, 3, 64, 64], (Kind::Float, Device::Cpu))
    };
    let (a, b) = (frames(1), frames(2));
    let mut state = LossState::new(6, 4);
    let first = net.forward_train(&pair(&a, &b, &cams)).unwrap();
    let _ = losses.compute(&first, &a, &b, None, false, 1.0, &mut state);
    let after_first = state.lengths.clone();
    let second = net.forward_train(&pair(&b, &a, &cams)).unwrap();
    let terms = losses.compute(&second, &b, &a, None, false, 1.0, &mut state);
    let points = Tensor::cat(&[&second.t.normalized, &second.tk.normalized], 0);
    let mut expected = 0.0;
    for (p, &(m, n)) in second.pairs.iter().enumerate() {
        let l = (points.select(1, m as i64) - points.select(1, n as i64)).norm_scalaropt_dim(
            2.0,
            [1],
            false,
        );
        let diff = l - after_first.values[p];
        expected += diff.square().mean(Kind::Double).double_value(&[]);
        let mean = Vec::<f64>::try_from(l_mean(&points, m, n)).unwrap()[0];
        let updated = 0.99 * after_first.values[p] + 0.01 * mean;
        assert!((state.lengths.values[p] - updated).abs() < 1e-9);
    }
    assert!((terms.length.double_value(&[]) - expected).abs() < 1e-5 * (1.0 + expected));
    // Constraints off: the total is the reconstruction alone.
    assert_eq!(terms.total.double_value(&[]), terms.recon.double_value(&[]));
}

fn l_mean(points: &Tensor, m: usize, n: usize) -> Tensor {
    (points.select(1, m as i64) - points.select(1, n as i64))
        .norm_scalaropt_dim(2.0, [1], false)
        .mean(Kind::Double)
        .view([1])
        .to_kind(Kind::Double)
}

#[test]
fn vgg16_matches_the_numpy_fixture() {
    let _rng = serial_rng();
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/vgg16_features.json"
    ))
    .unwrap();
    let fixture: serde_json::Value = serde_json::from_str(&text).unwrap();
    let side = fixture["side"].as_i64().unwrap();
    let (c, h, w) = (
        Tensor::arange(3, (Kind::Double, Device::Cpu)).view([3, 1, 1]),
        Tensor::arange(side, (Kind::Double, Device::Cpu)).view([1, side, 1]),
        Tensor::arange(side, (Kind::Double, Device::Cpu)).view([1, 1, side]),
    );
    let phase = &h * 0.37 + &w * (&c + 1.0) * 0.23 + &c * 1.3;
    let image = (phase.sin() * (&h * &w * (0.11 / side as f64)).cos()) * 0.5 + 0.5;
    let image = image.to_kind(Kind::Float).unsqueeze(0);
    let vgg = Vgg16::load(Device::Cpu).unwrap();
    let names = [
        "relu1_2", "relu2_2", "relu3_2", "relu3_3", "relu4_2", "relu4_3", "relu5_2", "relu5_3",
    ];
    let taps: Vec<usize> = names.iter().map(|n| tap_index(n).unwrap()).collect();
    let features = vgg.features(&image, &taps);
    for (name, feature) in names.iter().zip(&features) {
        let expected = &fixture["features"][name];
        let shape: Vec<i64> = expected["shape"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_i64().unwrap())
            .collect();
        assert_eq!(feature.size()[1..], shape[..], "{name}");
        let close = |got: f64, key: &str| {
            let want = expected[key].as_f64().unwrap();
            assert!(
                (got - want).abs() < 1e-4 * (1.0 + want.abs()),
                "{name} {key}: {got} vs {want}"
            );
        };
        let f = feature.to_kind(Kind::Double);
        close(f.mean(Kind::Double).double_value(&[]), "mean");
        close(f.std(false).double_value(&[]), "std");
        close(f.max().double_value(&[]), "max");
        let means = f
            .get(0)
            .narrow(0, 0, 8)
            .mean_dim(&[1i64, 2][..], false, Kind::Double);
        for (k, want) in expected["channel_means_first8"]
            .as_array()
            .unwrap()
            .iter()
            .enumerate()
        {
            let got = means.double_value(&[k as i64]);
            let want = want.as_f64().unwrap();
            assert!(
                (got - want).abs() < 1e-4 * (1.0 + want.abs()),
                "{name} channel {k}: {got} vs {want}"
            );
        }
    }
}

#[test]
fn vgg16_is_frozen_but_passes_input_gradients() {
    let _rng = serial_rng();
    let vgg = Vgg16::load(Device::Cpu).unwrap();
    let input = Tensor::rand([1, 1, 16, 16], (Kind::Float, Device::Cpu)).set_requires_grad(true);
    let features = vgg.features(&input, &[tap_index("relu2_2").unwrap()]);
    features[0].sum(Kind::Float).backward();
    assert!(input.grad().abs().sum(Kind::Float).double_value(&[]) > 0.0);
}

#[test]
fn edge_maps_memory_grows_as_pairs_h_w() {
    let _rng = serial_rng();
    // One pair on a 2048 x 2048 grid: a pairs x H x W x H tensor would be 8.6e9 floats
    // (34 GB); the closed form needs a few pairs x H x W = 4.2e6-float tensors.
    let keypoints = Tensor::from_slice(&[-0.5f32, -0.5, 0.5, 0.25]).view([1, 1, 2, 2]);
    let weights = Tensor::from_slice(&[2.0f32]);
    let seen = Tensor::ones([1, 1, 2], (Kind::Bool, Device::Cpu));
    let map = edge_maps(&keypoints, &seen, &[(0, 1)], &weights, (2048, 2048), 0.001);
    assert_eq!(map.size(), [1, 1, 1, 2048, 2048]);
    // On the segment (its midpoint (0, -0.125) is pixel (1023.5, 895.5)) the map is ~w.
    let on_line = map.double_value(&[0, 0, 0, 895, 1023]);
    assert!((on_line - 2.0).abs() < 0.01, "{on_line}");
    assert!(map.double_value(&[0, 0, 0, 0, 2047]) < 1e-6);
}
