//! How batch-norm scales start (`model.batch_norm_scale`): at 1 in every preset, as in
//! PyTorch, or drawn from U(0, 1), tch's default, in every batch norm of the network.

use model::network::Bkind3d;
use preset::Preset;
use tch::{nn, Device, Kind};

/// The `cpu-small` network under `overrides`, built from seed 0.
fn cpu_small(overrides: &[&str]) -> (nn::VarStore, Bkind3d) {
    let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let preset = Preset::resolve("cpu-small", None, &overrides).unwrap();
    tch::manual_seed(0);
    let vs = nn::VarStore::new(Device::Cpu);
    let net = Bkind3d::new(&vs.root(), &preset.model);
    (vs, net)
}

/// Every batch-norm scale of the network, flattened.
fn scales(vs: &nn::VarStore) -> Vec<f64> {
    let variables = vs.variables();
    let mut names: Vec<&String> = variables
        .keys()
        .filter(|name| name.ends_with("bn.weight"))
        .collect();
    names.sort();
    assert!(names.len() > 20, "{} batch norms", names.len());
    names
        .iter()
        .flat_map(|name| Vec::<f64>::try_from(variables[*name].to_kind(Kind::Double)).unwrap())
        .collect()
}

#[test]
fn uniform_draws_every_scale_from_u01_and_the_presets_start_them_at_one() {
    let (vs, _) = cpu_small(&["model.batch_norm_scale=\"uniform\""]);
    let uniform = scales(&vs);
    assert!(uniform.iter().all(|&s| (0.0..1.0).contains(&s)));
    let mean = uniform.iter().sum::<f64>() / uniform.len() as f64;
    assert!((mean - 0.5).abs() < 0.05, "mean scale {mean}");
    let (vs, _) = cpu_small(&[]);
    assert!(scales(&vs).iter().all(|&s| s == 1.0));
    for name in preset::preset_names() {
        let preset = Preset::resolve(name, None, &[]).unwrap();
        assert_eq!(
            preset.model.batch_norm_scale,
            preset::model::BatchNormScale::One,
            "{name}"
        );
    }
}
