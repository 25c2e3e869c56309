//! Times each stage of the network alone (forward, then backward of the output's sum) at a
//! preset's size, with the peak memory each adds, to see where a training step goes:
//! `cargo run --release -p bkind3d-model --example stage_time -- paper [key.path=value ..]`.

use model::bench::ring_rig;
use model::network::decoder::Decoder;
use model::network::encoder::Encoder;
use model::network::head::{GeometryHead, HeadOptions};
use model::network::v2v::V2v;
use model::process;
use model::vgg16::Vgg16;
use model::volume::cameras::CameraTensors;
use model::volume::edges::{edge_maps, keypoint_pairs};
use model::volume::softargmax::soft_argmax;
use model::volume::unproject::{aggregate_views, unproject, VoxelGrid};
use preset::loss::VggInput;
use preset::Preset;
use std::time::Instant;
use tch::{nn, Device, Kind, Tensor};

fn time_stage<F: Fn() -> Tensor>(name: &str, f: F) {
    for rep in 0..2 {
        process::reset_peak();
        let base = process::resident_mib().unwrap_or(f64::NAN);
        let start = Instant::now();
        let out = f();
        let fwd = start.elapsed().as_secs_f64();
        let start = Instant::now();
        out.sum(Kind::Float).backward();
        let bwd = start.elapsed().as_secs_f64();
        if rep == 1 {
            let peak = process::peak_resident_mib().unwrap_or(f64::NAN) - base;
            println!("{name:>12}: forward {fwd:7.3} s, backward {bwd:7.3} s, peak +{peak:.0} MiB");
        }
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    process::reexecute_with_runtime_settings();
    process::set_allocator_thresholds();
    let args: Vec<String> = std::env::args().skip(1).collect();
    let name = args.first().map_or("paper", String::as_str);
    let preset = Preset::resolve(name, None, &args[1.min(args.len())..])?;
    let m = &preset.model;
    let d = Device::Cpu;
    let vs = nn::VarStore::new(d);
    let s = m.input_size as i64;
    let views = 4;
    let encoder = Encoder::new(&(vs.root() / "enc"), &m.encoder)?;
    let widths = encoder.widths();
    let init = nn::init::DEFAULT_KAIMING_UNIFORM;
    let head = GeometryHead::new(
        &(vs.root() / "head"),
        widths,
        m.head_width,
        m.heatmap_channels,
        HeadOptions {
            kind: m.head,
            init,
            stride4_centre: encoder.stride4_centre(),
        },
    );
    let v2v = V2v::new(
        &(vs.root() / "v2v"),
        &m.v2v,
        m.heatmap_channels,
        m.keypoints,
        m.conv_init,
    );
    let decoder = Decoder::new(
        &(vs.root() / "dec"),
        widths[3],
        2,
        &m.decoder_widths,
        &m.decoder,
        init,
    );
    let vgg = Vgg16::load_with(d, preset.loss.vgg_input == VggInput::Imagenet)?;
    let images = Tensor::rand([2 * views, 3, s, s], (Kind::Float, d));
    time_stage("encoder", || {
        encoder
            .forward_t(&images, true)
            .iter()
            .map(|t| t.mean(Kind::Float))
            .sum::<Tensor>()
    });
    let pyramid: Vec<Tensor> = encoder
        .forward_t(&images, true)
        .into_iter()
        .map(|t| t.detach().set_requires_grad(true))
        .collect();
    time_stage("head", || head.forward_t(&pyramid, true));
    let b = m.volume_side as i64;
    let vol = Tensor::rand([2, m.heatmap_channels as i64, b, b, b], (Kind::Float, d))
        .set_requires_grad(true);
    time_stage("v2v", || v2v.forward_t(&vol, true));

    let feats = pyramid[3].narrow(0, 0, views);
    let drawings: Vec<Tensor> = (0..5)
        .map(|i| {
            let g = s / (32 >> i);
            Tensor::rand([views, 2, g, g], (Kind::Float, d)).set_requires_grad(true)
        })
        .collect();
    time_stage("decoder", || decoder.forward_t(&feats, &drawings, true));
    let recon = Tensor::rand([views, 1, s, s], (Kind::Float, d)).set_requires_grad(true);
    let taps: Vec<usize> = preset
        .loss
        .perceptual_layers
        .iter()
        .filter_map(|l| preset::loss::tap_index(l))
        .collect();
    time_stage("vgg", || {
        vgg.features(&recon, &taps)
            .iter()
            .map(|t| t.mean(Kind::Float))
            .sum::<Tensor>()
    });
    let cams = CameraTensors::from_rig(
        &ring_rig(views as usize, 900.0)?,
        s as u32,
        [0.0; 3],
        500.0,
        d,
    )?;
    let c = m.heatmap_channels as i64;
    let heat = Tensor::rand([2, views, c, s / 4, s / 4], (Kind::Float, d)).set_requires_grad(true);
    let grid = VoxelGrid::new(&cams, m.volume_side);
    time_stage("unproject", || unproject(&heat, &grid));
    let per_view = Tensor::rand([2, views, c, b, b, b], (Kind::Float, d)).set_requires_grad(true);
    time_stage("aggregate", || aggregate_views(&per_view, None));
    let kv =
        Tensor::rand([2, m.keypoints as i64, b, b, b], (Kind::Float, d)).set_requires_grad(true);
    let centres = cams.voxel_centres(m.volume_side);
    time_stage("softargmax", || soft_argmax(&kv, &centres, 1.0).points);
    let kp = (Tensor::rand([2, views, m.keypoints as i64, 2], (Kind::Float, d)) * 2.0 - 1.0)
        .set_requires_grad(true);
    let pairs = keypoint_pairs(m.keypoints);
    let weights = Tensor::ones([pairs.len() as i64], (Kind::Float, d)).set_requires_grad(true);
    let drawn = Tensor::ones([2, views, m.keypoints as i64], (Kind::Bool, d));
    time_stage("edges", || {
        (0..5)
            .map(|i| {
                let g = s / (32 >> i);
                edge_maps(&kp, &drawn, &pairs, &weights, (g, g), m.edge_variances[i])
                    .mean(Kind::Float)
            })
            .sum::<Tensor>()
    });
    Ok(())
}
